"""The teach pages: upload a recorded session, see and hear the robot's replay, accept, redo or skip.

The files go into a new private folder under names chosen here (``scenario.yaml``,
``skeleton.csv``, a zipped ROS 2 bag unpacked as ``skeleton/`` ...: :mod:`.uploads`; the
uploaded names are checked, never used as paths), which is then a session folder as
``ingest session`` reads it: :func:`~assistlearn.ingest.session.read_sessions`
reads it, with the same checks and error messages, and the review page shows what it warns
of (:attr:`~.pending.PendingUpload.warnings`). Accepting imports it with
:func:`~assistlearn.labeling.import_labeled`, as ``teach`` does, in one transaction with its
audit entry, and the page says what the activity still lacks
(:func:`~assistlearn.robot.teach.demonstration_gaps`). A redone or skipped recording's folder
is deleted. What waits for accept, redo or skip is a record in the work folder
(:mod:`.pending`): a restarted server lists it again, and an answer that fails leaves it
waiting (its review page says why in one line, next to the accept, redo and skip buttons).
"""

from __future__ import annotations

import shutil
from dataclasses import replace

from fastapi import Depends, Request
from fastapi.responses import FileResponse, HTMLResponse, RedirectResponse, Response
from starlette.concurrency import run_in_threadpool

from ..demonstrations.record import Demonstration
from ..errors import AssistlearnError, UsageError
from ..ingest.recognize import make_recognizer
from ..ingest.session import read_sessions
from ..labeling import import_labeled, transcripts_by_label
from ..repository.site import Account, audited, record_change
from ..robot.teach import demonstration_gaps
from . import media
from .pages import Site, protected, signed_in, site
from .pending import ACCEPTED, DISCARDED, NotWaiting, PendingUpload
from .uploads import as_uploaded, checked_uploads, named_as_uploaded, recording_id, write_session

router = protected("/teach")
ANSWERS = {"accept": "accepted", "redo": "redone", "skip": "skipped"}
"""A caregiver's answers to an upload, and what each makes of it."""


class AlreadyHeld(UsageError):
    """The uploaded recording is a demonstration the repository holds already, or one an upload waits
    with already (the same files uploaded again, or a scenario's id taken): nothing is kept of it."""

    def __init__(self, message: str, link: str) -> None:
        super().__init__(message)
        self.link = link
        """The page of the demonstration (or of the upload) it already is."""


def _teach_page(request: Request, message: str | None = None, status_code: int = 200,
                link: str | None = None) -> HTMLResponse:
    s = site(request)
    missing = [f"{d.number}. {d.text}" for d in s.activity.demonstrations
               if not s.repo.count(activity=s.activity.name, behavior=d.behavior, usable=True, labeled=True)]
    waiting, unreadable = s.uploads.all()
    return s.page(request, "teach.html", status_code, message=message, missing=missing,
                  gaps=demonstration_gaps(s.activity, s.repo), waiting=waiting, unreadable=unreadable,
                  orphans=s.uploads.left_over(), link=link)


@router.get("", response_class=HTMLResponse)
def teach_page(request: Request) -> HTMLResponse:
    return _teach_page(request)


def _check_new(s: Site, demo: Demonstration) -> None:
    """AlreadyHeld if the repository holds ``demo`` (its id, the rule ``ingest session`` and ``teach``
    go by) or an upload waits with it."""
    if s.repo.held([demo.id]):
        raise AlreadyHeld(f"this recording is already in the repository, as the demonstration {demo.id}: "
                          "it was not stored again", f"/demos/{demo.id}")
    if (waiting := s.uploads.of(demo.id)) is not None:
        raise AlreadyHeld(f"this recording already waits for accept, redo or skip, as {demo.id} (uploaded by "
                          f"{waiting.account} at {waiting.uploaded}): it was not stored again", f"/teach/{waiting.token}")


def _ingest(s: Site, files: dict[str, tuple[str, bytes]], account: str, uploaded: dict[str, str]) -> PendingUpload:
    """Ingest the uploaded files into a new folder and keep the upload's record; nothing is left
    (no folder, no record) if any of it fails, or if it is a demonstration held or waiting already
    (:func:`_check_new`). A scenario without an id gets the id of its files' contents
    (:func:`~.uploads.recording_id`): uploaded again, it is the same demonstration. What reading
    it warns of is kept with it, for its review page. An error or a warning names each file as
    uploaded (``uploaded``: the name in the folder -> the name uploaded)."""
    folder = s.uploads.new_folder()
    try:
        folder.mkdir(mode=0o700)
        write_session(folder, files)
        recognizer = None
        if "audio" in files and "transcript" not in files:  # as `ingest session`: caregivers' words train its model
            said = transcripts_by_label(s.repo.demonstrations(activity=s.activity.name))
            recognizer = make_recognizer("pocketsphinx", s.activity, transcripts=said)
        warnings: list[str] = []  # what `ingest session` prints of the same folder, its files named as uploaded

        def warn(line: str) -> None:
            warnings.append(s.told(named_as_uploaded(line, folder, uploaded)))

        [demo] = read_sessions(folder, s.activity, recognizer, warn=warn)
        if demo.id == folder.name:  # the scenario gives no id: read_sessions took the folder's
            demo = replace(demo, id=recording_id(files))
        _check_new(s, demo)
        pending = PendingUpload.new(folder, demo, account, warnings)
        s.uploads.save(pending)
    except BaseException as exc:
        shutil.rmtree(folder, ignore_errors=True)
        if isinstance(exc, AssistlearnError):
            raise as_uploaded(exc, folder, uploaded) from None
        raise
    return pending


@router.post("", response_class=HTMLResponse)
async def upload(request: Request, account: Account = Depends(signed_in)) -> Response:
    s = site(request)
    checked = checked_uploads(await request.form())
    files = {field: (name, await upload.read()) for field, (name, upload) in checked.items()}
    uploaded = {name: upload.filename for name, upload in checked.values()}
    try:
        pending = await run_in_threadpool(_ingest, s, files, account.name, uploaded)
    except AlreadyHeld as exc:
        return _teach_page(request, str(exc), 409, link=exc.link)
    return RedirectResponse(f"/teach/{pending.token}", status_code=303)


def _pending(request: Request, token: str) -> PendingUpload:
    return site(request).uploads.waiting(token)


def _review_page(request: Request, pending: PendingUpload, error: str | None = None,
                 status_code: int = 200) -> HTMLResponse:
    """The upload's replay with its accept, redo and skip buttons, and next to them why an answer failed."""
    return site(request).page(request, "teach_review.html", status_code, pending=pending, demo=pending.demo,
                              error=error)


@router.get("/{token}", response_class=HTMLResponse)
def review(request: Request, token: str) -> HTMLResponse:
    return _review_page(request, _pending(request, token))


@router.get("/{token}/replay.gif")
def review_replay(request: Request, token: str) -> FileResponse:
    pending = _pending(request, token)
    return FileResponse(media.replay(pending.demo, site(request).cache("replay"), f"upload-{token}"),
                        media_type="image/gif")


@router.get("/{token}/speech.wav")
def review_speech(request: Request, token: str) -> Response:
    path = media.speech(_pending(request, token).demo, site(request).cache("speech"), site(request).uploads.recordings)
    return Response(status_code=404) if path is None else FileResponse(path, media_type="audio/wav")


def _accept(s: Site, pending: PendingUpload, who: str) -> Demonstration:
    """Import the upload's demonstration, labeled, and write its audit entry (naming its folder, which
    is kept) in one transaction of the repository: both are committed, or neither is."""
    detail = {"recording": pending.folder.name, "behavior": pending.demo.behavior}
    with audited(s.repo, who, ACCEPTED, pending.demo.id, detail):
        [labeled], _ = import_labeled(s.repo, [pending.demo], activity=s.activity, source=f"web upload by {who}")
        detail.update(speech=labeled.speech_label and labeled.speech_label.value,
                      movement=labeled.movement_label and labeled.movement_label.value)
    return labeled


@router.post("/{token}/{choice}", response_class=HTMLResponse)
def decide(request: Request, token: str, choice: str, account: Account = Depends(signed_in)) -> Response:
    s = site(request)
    if choice not in ANSWERS:
        raise UsageError(f"answer accept, redo or skip, not {choice!r}")
    try:
        # The first answer decides: one at the same time is refused, one after it finds nothing waiting.
        # The record is removed only when the block has committed; if it raises, the upload still waits.
        with s.uploads.take(token) as pending:
            if choice == "accept":
                labeled = _accept(s, pending, account.name)
            else:
                record_change(s.repo, account.name, DISCARDED[choice], pending.demo.id,
                              {"recording": pending.folder.name, "behavior": pending.demo.behavior})
    except NotWaiting:
        raise
    except AssistlearnError as exc:  # the repository refused it (the id is taken, it is busy or read-only)
        error = " ".join(str(exc).split())  # shown on the review page, by the buttons to answer again
        return _review_page(request, pending, f"{pending.demo.id} was not {ANSWERS[choice]} and still waits "
                                              f"(answer again, or redo or skip it): {error}", 400)
    if choice == "accept":
        return RedirectResponse(f"/demos/{labeled.id}", status_code=303)
    shutil.rmtree(pending.folder, ignore_errors=True)
    told = ("upload another recording of this behavior" if choice == "redo" else "skipped")
    return _teach_page(request, f"{pending.demo.id}: {told}.")

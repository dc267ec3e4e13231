"""Uploaded recordings waiting for a caregiver's accept, redo or skip, kept as records so that a
server restart loses none.

An upload is ingested into ``WORK/recordings/web-<hex>/`` (:mod:`.teach`); then its record,
``WORK/uploads/<token>.json`` (0600, written atomically: :mod:`.records`), says which
folder it is, who uploaded it and when, and holds the demonstration as it was ingested
(what the caregiver saw and heard is what accepting imports, even if re-reading the folder
would recognize its speech differently now). The first of accept, redo or skip to take the
upload decides (:meth:`PendingUploads.take`): it holds the upload's lock
(``WORK/uploads/.locks/<token>.lock``, a ``flock``, which dies with its process) while it
imports or audits, and removes the record only once that has committed; a second answer
meanwhile is refused, one after it finds no upload waiting. An answer that fails (the
repository refuses the import, is busy or read-only), or a server killed in the middle,
leaves the record as it was: the upload still waits. An accept is one transaction of the
repository with its ``teach.accept`` audit entry, which names the folder; a redo or skip writes
its ``teach.redo`` or ``teach.skip`` entry, also naming the folder, then removes the record and
deletes the folder. A server killed after that entry and before removing the record leaves a
record the audit log says was answered: :func:`settle`, run when the server starts, removes it
(and deletes the folder of a redone or skipped upload, as the answer would have).

A record is data, never a path: its folder is only a name (:data:`FOLDER`) under
``WORK/recordings``, its token must be its file's name, and a recording its
demonstration names must lie in that folder; any other record is listed as unreadable
and left as it is.

A ``recordings/web-*`` folder that no record names, no utterance of the repository keeps a
recording in and no ``teach.accept`` audit entry names is left by a server that stopped
after ingesting it and before writing its record (or after removing the record of a redone or
skipped upload and before deleting its folder): :func:`orphans` finds them when the server starts
(after :func:`settle`; :func:`start` does both, reading the records once), and the teach page lists
them (docs/web.md, "Teach": they are never removed automatically).

The teach page lists the records on every view (:meth:`PendingUploads.all`); a record whose file
has not changed since the last listing is not parsed again (:func:`_stamp` says what "not changed" is).
"""

from __future__ import annotations

import os
import re
import secrets
import shutil
import time
from collections.abc import Iterable, Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from .._files import exclusive_lock, max_file_bytes, private_folder, write_json
from ..demonstrations.record import Demonstration
from ..errors import DemonstrationError, InUseError, UsageError
from ..repository import Repository
from ..repository.site import audit_log, recording_files
from .records import RecordError, read_record, scan

TOKEN = r"[A-Za-z0-9_-]{16}"
"""An upload's token (``secrets.token_urlsafe(12)``): what names its record and its page."""
FOLDER = r"web-[0-9a-f]{12}"
"""An upload's folder under ``WORK/recordings`` (never a path from a record: only this name)."""
FIELDS = ("token", "folder", "account", "uploaded", "demonstration")
"""A record's fields, all of them, and no other but :data:`WARNINGS`."""
WARNINGS = "warnings"
"""A record's field of what reading the recording warned of (a record written before it has none)."""
ACCEPTED = "teach.accept"
"""The audit action of an accepted upload; its ``recording`` detail names the folder kept."""
DISCARDED = {"redo": "teach.redo", "skip": "teach.skip"}
"""The audit actions of a redone and of a skipped upload; their ``recording`` detail names the folder,
which is deleted."""
MISSING = "no such recording waiting (it was accepted, redone or skipped already)"
BUSY = "this recording is being answered already (another accept, redo or skip of it has not finished)"
SETTLED_NS = 2_000_000_000
"""A record's file changed less than this long ago (ns) is parsed again at every listing: a file
system's clock ticks coarsely (FAT's in 2 s), so a second change in the same tick would leave its
stamp as it was (git re-reads its "racily clean" files for the same reason)."""


class NotWaiting(UsageError):
    """No upload of this token waits for an answer: none was uploaded, it was answered already, or
    another answer to it is under way."""


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _stamp(path: Path) -> tuple[int, ...] | None:
    """What changes whenever the file at ``path`` does (its device, inode, size, and modification and
    change times: an atomic rewrite is a new inode, an edit in place a new mtime, a chmod or a
    ``touch`` back in time a new ctime); ``None`` if there is no file or it changed too recently to
    tell (:data:`SETTLED_NS`)."""
    try:
        info = os.stat(path)
    except OSError:
        return None
    if time.time_ns() - max(info.st_mtime_ns, info.st_ctime_ns) < SETTLED_NS:
        return None
    return info.st_dev, info.st_ino, info.st_size, info.st_mtime_ns, info.st_ctime_ns


@dataclass(frozen=True)
class PendingUpload:
    """An uploaded recording waiting for the caregiver's accept, redo or skip (its record's fields)."""

    token: str
    """What names its record and its page (:data:`TOKEN`)."""
    folder: Path
    """The session folder it was ingested into (``WORK/recordings/web-<hex>``)."""
    demo: Demonstration
    """The demonstration as ingested, unlabeled: what accepting imports."""
    account: str
    """Who uploaded it."""
    uploaded: str = field(default_factory=_now)
    """When, UTC, ISO 8601."""
    warnings: tuple[str, ...] = ()
    """What reading the recording warned of, as ``ingest session`` prints it (the skeleton track's:
    another person, the sides swapped), shown on its review page."""

    @classmethod
    def new(cls, folder: Path, demo: Demonstration, account: str, warnings: Iterable[str] = ()) -> PendingUpload:
        """A new upload of ``demo``, ingested into ``folder`` with ``warnings``, with a new token."""
        return cls(secrets.token_urlsafe(12), folder, demo, account, warnings=tuple(warnings))

    def to_dict(self) -> dict[str, Any]:
        return {"token": self.token, "folder": self.folder.name, "account": self.account,
                "uploaded": self.uploaded, "demonstration": self.demo.to_dict(), WARNINGS: list(self.warnings)}

    @classmethod
    def from_dict(cls, data: Any, recordings: Path, *, file: Path | None = None) -> PendingUpload:
        """The upload of a record (:meth:`to_dict`), its folder in ``recordings``; RecordError naming
        ``file`` and the field if it is not one."""

        def fail(message: str, where: str | None = None) -> RecordError:
            return RecordError(message, file=file, field=where)

        if not isinstance(data, dict) or not set(FIELDS) <= set(data) <= {*FIELDS, WARNINGS}:
            raise fail(f"expected an object with the fields {', '.join(FIELDS)} (and {WARNINGS})")
        warnings = data.get(WARNINGS, [])
        if not isinstance(warnings, list) or not all(isinstance(w, str) for w in warnings):
            raise fail("expected a list of lines", WARNINGS)
        for key, pattern in (("token", TOKEN), ("folder", FOLDER)):
            if not isinstance(data[key], str) or not re.fullmatch(pattern, data[key]):
                raise fail(f"expected a name like {pattern}, got {str(data[key])[:40]!r}", key)
        if not isinstance(data["account"], str) or not data["account"]:
            raise fail("expected an account name", "account")
        try:
            if datetime.fromisoformat(data["uploaded"]).tzinfo is None:
                raise ValueError
        except (TypeError, ValueError):
            raise fail(f"expected a UTC time in ISO 8601, got {str(data['uploaded'])[:40]!r}", "uploaded") from None
        try:
            demo = Demonstration.from_dict(data["demonstration"])
        except DemonstrationError as exc:
            raise fail(exc.message, f"demonstration.{exc.field}" if exc.field else "demonstration") from None
        folder = recordings / data["folder"]
        for i, u in enumerate(demo.utterances):
            if u.audio is not None and not Path(u.audio).resolve().is_relative_to(folder.resolve()):
                raise fail("names a recording outside its upload's folder", f"demonstration.utterances.{i}.audio")
        return cls(data["token"], folder, demo, data["account"], data["uploaded"], tuple(warnings))


class PendingUploads:
    """The pending uploads of a work folder: their records in ``uploads``, their folders in ``recordings``."""

    def __init__(self, uploads: Path, recordings: Path) -> None:
        self.folder = private_folder(uploads)
        self.recordings = Path(recordings).absolute()
        """Absolute, so that the recordings the repository keeps are named wherever the server runs."""
        self.orphans: list[str] = []
        """The folders :func:`orphans` found when the server started (:meth:`left_over`)."""
        self._listed: dict[str, tuple[tuple[int, ...], PendingUpload | None]] = {}
        """What :meth:`all` parsed last, by token, with the stamp its file had before it was read."""

    def _record(self, token: str) -> Path:
        return self.folder / f"{token}.json"

    def new_folder(self) -> Path:
        """A new upload folder's path under :attr:`recordings` (not yet made)."""
        return private_folder(self.recordings) / f"web-{secrets.token_hex(6)}"

    def save(self, upload: PendingUpload) -> None:
        write_json(self._record(upload.token), upload.to_dict())

    def get(self, token: str) -> PendingUpload | None:
        """The upload ``token``, or ``None`` (no such record, or one that cannot be read)."""
        if not re.fullmatch(TOKEN, token):
            return None
        path = self._record(token)
        # A record holds the demonstration's frames: as large as the session it was read from.
        found = read_record(path, lambda d: PendingUpload.from_dict(d, self.recordings, file=path), max_file_bytes())
        return found if found is not None and found.token == token else None

    def waiting(self, token: str) -> PendingUpload:
        """The upload ``token``; NotWaiting if none waits."""
        found = self.get(token)
        if found is None:
            raise NotWaiting(MISSING)
        return found

    def of(self, demo_id: str) -> PendingUpload | None:
        """The upload waiting with the demonstration ``demo_id``, or ``None``."""
        return next((u for u in self.all()[0] if u.demo.id == demo_id), None)

    @contextmanager
    def take(self, token: str) -> Iterator[PendingUpload]:
        """The upload ``token`` for the block to answer, holding its lock: when the block ends its
        record is removed, and if the block raises it is left as it was (the upload still waits).

        NotWaiting if none waits, or another answer holds it (of answers at once, one decides).
        The lock file is removed with the record (one who opens it afterwards finds no record)."""
        record, lock = self._record(token), self.folder / ".locks" / f"{token}.lock"
        if not re.fullmatch(TOKEN, token) or not record.is_file():
            raise NotWaiting(MISSING)
        with ExitStack() as held:
            try:
                held.enter_context(exclusive_lock(lock, f"upload {token}"))
            except InUseError:
                raise NotWaiting(BUSY) from None
            upload = self.get(token)  # read again under the lock: an answer before it may have decided
            if upload is None:
                if not os.path.lexists(record):
                    lock.unlink(missing_ok=True)
                raise NotWaiting(MISSING)
            yield upload
            record.unlink(missing_ok=True)
            lock.unlink(missing_ok=True)

    def all(self) -> tuple[list[PendingUpload], list[str]]:
        """Every pending upload, oldest first, and the names of the records that cannot be read.

        A record (a whole session's frames) whose file has the stamp it had when the last call
        parsed it (:func:`_stamp`) is not parsed again. The stamp is taken before the file is read,
        so a change during the read shows at the next call. What is kept only lists the uploads:
        a review page and an answer read their record again (:meth:`waiting`, :meth:`take`)."""
        before, now = self._listed, {}

        def listed(token: str) -> PendingUpload | None:
            stamp, kept = _stamp(self._record(token)), before.get(token)
            upload = kept[1] if stamp is not None and kept is not None and kept[0] == stamp else self.get(token)
            if stamp is not None:
                now[token] = stamp, upload
            return upload

        found, unreadable = scan(self.folder, TOKEN, listed)
        self._listed = now  # replaced whole: pages listing at once each read a complete one
        return sorted(found, key=lambda u: u.uploaded), unreadable

    def left_over(self) -> list[str]:
        """The :attr:`orphans` whose folders are still there (an admin may have removed some)."""
        return [name for name in self.orphans if (self.recordings / name).is_dir()]


def _folders(repo: Repository, actions: Iterable[str]) -> set[str]:
    """The folders the audit entries of ``repo`` with these actions name (their ``recording`` detail)."""
    return {str(e.detail.get("recording")) for action in actions for e in audit_log(repo, limit=None, action=action)}


def accepted_folders(repo: Repository) -> set[str]:
    """The folders the ``teach.accept`` audit entries of ``repo`` name: the accepted uploads'."""
    return _folders(repo, [ACCEPTED])


def start(store: PendingUploads, repo: Repository) -> None:
    """What the server does with the records when it starts, reading them once: :func:`settle` the
    answers a stopped server left half done, then keep the :func:`orphans` it left in ``store.orphans``."""
    waiting = store.all()[0]
    settled = set(settle(store, repo, waiting))
    store.orphans = orphans(store, repo, [u for u in waiting if u.token not in settled])


def settle(store: PendingUploads, repo: Repository, waiting: Iterable[PendingUpload] | None = None) -> list[str]:
    """Finish the answers a stopped server left half done: remove the records of the uploads whose
    folder an audit entry of ``repo`` says was accepted, redone or skipped (a server stopped after the
    answer's entry was committed and before it removed the record), and delete the folders of the
    redone and skipped ones, as the answer does (an accepted upload's folder is kept). Their tokens;
    one that another answer holds is left to it. Of the uploads ``waiting`` (``store.all()`` if not
    given); an answered one is read again under its lock. Called when the server starts (:func:`start`)."""
    accepted, discarded = accepted_folders(repo), _folders(repo, DISCARDED.values())
    settled = []
    for upload in store.all()[0] if waiting is None else waiting:
        name = upload.folder.name
        if name not in accepted and name not in discarded:
            continue
        try:
            with store.take(upload.token):
                pass
        except NotWaiting:
            continue
        if name not in accepted:  # a folder is only a name under store.recordings (FOLDER), never a path
            shutil.rmtree(upload.folder, ignore_errors=True)
        settled.append(upload.token)
    return settled


def orphans(store: PendingUploads, repo: Repository, waiting: Iterable[PendingUpload] | None = None) -> list[str]:
    """The names of the upload folders in ``store.recordings`` that no record names (of the uploads
    ``waiting``, ``store.all()`` if not given), that hold no recording an utterance of ``repo`` keeps
    and that no accepted upload's audit entry names: a server stopped between ingesting them and
    writing their record (module docstring). Only finds them: it removes nothing (the server calls
    :func:`settle` before it)."""
    accepted = accepted_folders(repo)
    if not store.recordings.is_dir():
        return []
    root = store.recordings.resolve()
    named = {u.folder.name for u in (store.all()[0] if waiting is None else waiting)} | accepted
    for kept in map(Path, recording_files(repo)):
        path = kept.resolve()
        if path.is_relative_to(root) and path != root:
            named.add(path.relative_to(root).parts[0])
    return sorted(p.name for p in store.recordings.iterdir()
                  if re.fullmatch(FOLDER, p.name) and p.is_dir() and p.name not in named)

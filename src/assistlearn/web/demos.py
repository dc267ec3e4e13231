"""The demonstrations pages: the paged, filterable list; one demonstration, its speech and replay;
correcting its labels, marking it unusable, deleting it (admin)."""

from __future__ import annotations

from urllib.parse import urlencode

from fastapi import Depends, Request
from fastapi.responses import FileResponse, HTMLResponse, RedirectResponse, Response

from ..errors import UsageError
from ..repository.review import correct_labels, delete_demonstration, demonstration_page, history, mark_unusable
from ..repository.site import Account
from ..states import ActivityState, FunctioningState, MovementLabel, SpeechLabel
from . import media
from .pages import admin, protected, signed_in, site

router = protected("/demos")

MAX_PAGE = 1_000_000
"""The last page number the list asks for (beyond it SQLite's integers would overflow)."""

FILTERS = ("behavior", "speech", "movement", "demonstrator", "step", "usable")
"""Query parameters of the list, each a filter of ``Repository.demonstrations``."""


def _filters(request: Request) -> dict:
    """The list's filters from the query string; an empty field does not filter."""
    given = {k: request.query_params.get(k, "") for k in FILTERS}
    filters: dict = {k: v for k, v in given.items() if v and k != "usable"}
    if given["usable"] in ("yes", "no"):
        filters["usable"] = given["usable"] == "yes"
    return filters


@router.get("", response_class=HTMLResponse)
def demonstrations(request: Request) -> HTMLResponse:
    s = site(request)
    filters = _filters(request)
    try:  # a page past the last shows no rows; one past any repository's is not asked of the database
        page = min(max(1, int(request.query_params.get("page", "1"))), MAX_PAGE)
    except ValueError:
        page = 1
    size = s.config.page_size
    rows, total = demonstration_page(s.repo, offset=(page - 1) * size, limit=size, **filters)
    query = {k: request.query_params.get(k, "") for k in FILTERS}
    pages = max(1, -(-total // size))
    context = dict(rows=rows, total=total, page=page, pages=pages, query=query,
                   link=lambda p: "/demos?" + urlencode({**query, "page": p}),
                   behaviors=s.repo.behaviors(), demonstrators=s.repo.demonstrators(), steps=s.activity.step_ids,
                   speech_labels=SpeechLabel.names(), movement_labels=MovementLabel.names())
    template = "demos_rows.html" if "hx-request" in request.headers else "demos.html"
    return s.page(request, template, **context)


@router.get("/{demo_id}", response_class=HTMLResponse)
def demonstration(request: Request, demo_id: str) -> HTMLResponse:
    s = site(request)
    demo = s.repo.get(demo_id)
    corrections, marks = history(s.repo, demo_id)
    return s.page(request, "demo.html", demo=demo, corrections=corrections, marks=marks,
                  recording=media.kept_recording(demo, s.work / "recordings") is not None,
                  speech_labels=SpeechLabel.names(), movement_labels=MovementLabel.names(),
                  states=(FunctioningState.names(), ActivityState.names()))


@router.get("/{demo_id}/speech.wav")
def speech(request: Request, demo_id: str) -> Response:
    s = site(request)
    path = media.speech(s.repo.get(demo_id), s.cache("speech"), s.work / "recordings")
    if path is None:
        return Response("this demonstration has no speech\n", status_code=404, media_type="text/plain")
    return FileResponse(path, media_type="audio/wav")


@router.get("/{demo_id}/replay.gif")
def replay(request: Request, demo_id: str) -> FileResponse:
    s = site(request)
    return FileResponse(media.replay(s.repo.get(demo_id), s.cache("replay"), demo_id), media_type="image/gif")


@router.post("/{demo_id}/labels")
async def labels(request: Request, demo_id: str, account: Account = Depends(signed_in)) -> RedirectResponse:
    form = await request.form()
    if "speech" not in form or "movement" not in form:  # "none" is an empty value, never a missing field
        raise UsageError("a label correction gives both labels, speech and movement (reload the page)")
    correct_labels(site(request).repo, demo_id, str(form["speech"]), str(form["movement"]), who=account.name)
    return RedirectResponse(f"/demos/{demo_id}", status_code=303)


@router.post("/{demo_id}/unusable")
async def unusable(request: Request, demo_id: str, account: Account = Depends(signed_in)) -> RedirectResponse:
    form = await request.form()
    mark_unusable(site(request).repo, demo_id, str(form.get("reason", "")), who=account.name)
    return RedirectResponse(f"/demos/{demo_id}", status_code=303)


@router.post("/{demo_id}/delete")
def delete(request: Request, demo_id: str, account: Account = Depends(admin)) -> RedirectResponse:
    delete_demonstration(site(request).repo, demo_id, who=account.name)
    return RedirectResponse("/demos", status_code=303)

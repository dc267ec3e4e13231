"""The live session pages: start a session for a resident, then each turn show or veto, and click
the resident's state (the loop itself is :mod:`.session`)."""

from __future__ import annotations

import re
import threading
from pathlib import Path

from fastapi import Depends, Request
from fastapi.responses import FileResponse, HTMLResponse, RedirectResponse, Response
from starlette.concurrency import run_in_threadpool

from .._files import SAFE_NAME, create_unique, file_stem
from ..agents.learners import DEFAULT_LEARNER, LEARNER_NAMES, learner_config
from ..errors import UsageError
from ..repository.site import Account, check_name, record_change
from ..robot.workspace import Workspace
from ..robot.backends import BACKENDS, make_robot, output_options
from ..robot.session_log import LOG_SUFFIX, OLD_LOG_SUFFIX
from ..states import ActivityState, FunctioningState
from . import media
from .pages import Site, protected, signed_in, site
from .residents import read_log, sessions_folder
from .session import ClickRefused, LiveSession

router = protected("/live")
MAX_TURNS = 200
"""The default turn limit of a live session (``assist``'s is 500, for a simulated user)."""


def _log(s: Site, session_id: str) -> Path | None:
    """The log of the session ``session_id`` (its id is the log's name), if there is one."""
    if not re.fullmatch(SAFE_NAME, session_id):
        return None
    paths = [sessions_folder(s.work) / f"{session_id}{suffix}" for suffix in (LOG_SUFFIX, OLD_LOG_SUFFIX)]
    return next((path for path in paths if path.is_file()), None)


def _session(request: Request, session_id: str) -> LiveSession:
    """The running session ``session_id``; UsageError if it is not running in this server."""
    s = site(request)
    ended = "it has ended: its turns are on the resident's page" if _log(s, session_id) else "no such live session"
    return s.job("live", session_id, f"the session is not running ({ended})")


def _running_or_ended(request: Request, session_id: str) -> LiveSession:
    """The running session ``session_id``, or one that has ended, read back from its log."""
    s = site(request)
    if ("live", session_id) not in s.jobs and (log := _log(s, session_id)) is not None:
        record = read_log(log)
        if record is not None and isinstance(record.get("user"), str):
            return LiveSession.ended(log, record, s.activity)
    return _session(request, session_id)


def _run(s: Site, live: LiveSession, workspace: Workspace, device, **options) -> None:
    """The session's thread: run it, then forget it (its log and the repository keep what it did)."""
    try:
        live.run(workspace, device, **options)
    finally:
        s.jobs.pop(("live", live.id), None)
        if not live.turns and live.log.stat().st_size == 0:
            live.log.unlink()  # it never started (refused, or failed before its first turn): nothing to keep


@router.get("", response_class=HTMLResponse)
def start_page(request: Request) -> HTMLResponse:
    s = site(request)
    running = s.jobs_of("live")
    return s.page(request, "live_start.html", running=running, robots=list(BACKENDS), learners=LEARNER_NAMES,
                  default_learner=DEFAULT_LEARNER, resident=request.query_params.get("resident", ""),
                  max_turns=MAX_TURNS)


@router.post("")
async def start(request: Request, account: Account = Depends(signed_in)) -> Response:
    s = site(request)
    form = await request.form()
    resident = check_name(str(form.get("resident", "")).strip(), "resident's name")
    robot, learner = str(form.get("robot", "console")), str(form.get("learner", DEFAULT_LEARNER))
    if robot not in BACKENDS or learner not in LEARNER_NAMES:
        raise UsageError(f"choose a robot from {', '.join(BACKENDS)} and a learner from {', '.join(LEARNER_NAMES)}")
    try:
        max_turns = int(str(form.get("max_turns", MAX_TURNS)))
        seed = int(str(form.get("seed", "0")))
    except ValueError:
        raise UsageError("the turn limit and the seed are whole numbers") from None
    if not 1 <= max_turns <= 500 or not 0 <= seed < 2**32:
        raise UsageError("the turn limit is 1 to 500 and the seed 0 to 2**32 - 1")
    # A new log, created exclusively, as `assist` makes it: never an earlier session's.
    log = create_unique(sessions_folder(s.work), file_stem(resident), LOG_SUFFIX, "")
    live = LiveSession(resident, account.name, s.activity, robot, log, id=log.stem)
    live.on_turn = lambda turn: record_change(
        s.repo, account.name, "session.veto" if turn.get("vetoed") else "session.turn", resident,
        {"session": live.id, "turn": turn["turn"], "state": turn["state"], "behavior": turn["behavior"],
         "response": turn["response"], "reward": turn["reward"]})
    device = make_robot(robot, **output_options(robot, s.work / "live" / log.stem))
    # The served repository, as `assist --db` takes it; the work folder holds the CART and the logs.
    workspace = Workspace(s.work, s.activity, learner_config(learner), db=s.config.db)
    record_change(s.repo, account.name, "session.start", resident,
                  {"session": live.id, "robot": robot, "learner": learner, "log": log.name})
    s.jobs[("live", live.id)] = live
    thread = threading.Thread(target=_run, args=(s, live, workspace, device),
                              kwargs={"seed": seed, "max_turns": max_turns}, name=f"live-{live.id}", daemon=True)
    thread.start()
    await run_in_threadpool(live.wait_started)
    if live.phase == "failed" and not live.turns:
        await run_in_threadpool(thread.join, 30)  # it has forgotten the session and its empty log
        raise UsageError(f"the session of {resident} could not start: {live.error}")
    return RedirectResponse(f"/live/{live.id}", status_code=303)


def _panel(request: Request, live: LiveSession, full: bool, notice: str | None = None,
           status_code: int = 200) -> HTMLResponse:
    """The session as it is now (the whole page, or its panel for htmx), and above it why a click was refused."""
    return site(request).page(request, "live.html" if full else "live_panel.html", status_code, live=live,
                              functioning=FunctioningState.names(), activity_states=ActivityState.names(),
                              notice=notice)


@router.get("/{session_id}", response_class=HTMLResponse)
def session_page(request: Request, session_id: str) -> HTMLResponse:
    return _panel(request, _running_or_ended(request, session_id), "hx-request" not in request.headers)


@router.post("/{session_id}/{kind}", response_class=HTMLResponse)
async def click(request: Request, session_id: str, kind: str, account: Account = Depends(signed_in)) -> Response:
    live = _session(request, session_id)
    form = await request.form()
    value, turn = str(form.get("state", "")), str(form.get("turn", ""))
    if turn and not re.fullmatch(r"[0-9]{1,6}", turn):
        raise UsageError(f"a click's turn is a whole number, not {turn[:20]!r}")
    try:
        await run_in_threadpool(live.click, kind, value, who=account.name, turn=int(turn) if turn else None)
    except ClickRefused as exc:  # another caregiver's click came first: say so, with the session as it is now
        return _panel(request, live, "hx-request" not in request.headers, str(exc), 409)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if "hx-request" in request.headers:
        return _panel(request, live, False)
    return RedirectResponse(f"/live/{session_id}", status_code=303)


@router.get("/{session_id}/choice.gif")
def choice_replay(request: Request, session_id: str) -> Response:
    live = _session(request, session_id)
    if live.choice is None:
        return Response("no choice yet\n", status_code=404, media_type="text/plain")
    path = media.replay(live.choice, site(request).cache("replay"), "choice")
    return FileResponse(path, media_type="image/gif")

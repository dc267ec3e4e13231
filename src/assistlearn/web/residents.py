"""The residents pages: who has a learned policy or session logs; one resident's policy in words,
the history of their sessions with plots, and the session logs.

The sessions are the logs that ``assist`` and the live session page write (``run_session``'s
record, one file per session in the work folder's ``sessions``, :mod:`~assistlearn.robot.session_log`);
the policy is the one
stored in the repository (:func:`~assistlearn.repository.load_policy`).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from fastapi import Request
from fastapi.responses import HTMLResponse, JSONResponse, Response

from ..activities import Activity
from ..agents.base import TabularAgent
from ..agents.stored import load_stored_agent
from ..repository.review import residents as policy_residents
from ..robot.session_log import is_log, read_log
from ..states import UNDESIRABLE_ACTIVITY, ActivityState, FunctioningState
from .pages import protected, site
from .plots import history_png

router = protected("/residents")
UNDESIRABLE_ACTIVITY_NAMES = frozenset(a.value for a in UNDESIRABLE_ACTIVITY)


@dataclass(frozen=True)
class SessionSummary:
    """One session of a resident, from its log."""

    file: str
    """The log's file name (in the work folder's ``sessions``)."""
    started: str
    n_turns: int
    total_reward: float
    undesirable: int
    """Turns after which the resident was in an undesirable activity state (repeating, incorrect, declining)."""
    completed: bool
    interrupted: bool
    vetoes: int

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def sessions_folder(work: Path) -> Path:
    return work / "sessions"


def session_logs(work: Path, activity: str) -> dict[str, list[tuple[Path, dict]]]:
    """Resident -> their session logs of ``activity``, oldest first (the file names sort by time)."""
    found: dict[str, list[tuple[Path, dict]]] = {}
    folder = sessions_folder(work)
    for path in sorted(p for p in folder.iterdir() if is_log(p)) if folder.is_dir() else []:
        record = read_log(path)
        if record is not None and isinstance(record.get("user"), str) and record.get("activity") == activity:
            found.setdefault(record["user"], []).append((path, record))
    return found


def summarize(path: Path, record: dict) -> SessionSummary:
    turns = [t for t in record["turns"] if isinstance(t, dict)]
    undesirable = sum(t.get("response", {}).get("activity") in UNDESIRABLE_ACTIVITY_NAMES for t in turns)
    return SessionSummary(path.name, path.stem.rsplit("-", 2)[-2] if path.stem.count("-") >= 2 else "",
                          len(turns), float(sum(float(t.get("reward", 0.0)) for t in turns)), undesirable,
                          bool(record.get("completed")), bool(record.get("interrupted")),
                          sum(bool(t.get("vetoed")) for t in turns))


@dataclass(frozen=True)
class PolicyGroup:
    """What the policy shows in one group of states (a step and a functioning state), and how sure it is."""

    step: str
    functioning: str
    behavior: str
    speech: str
    movement: str
    share: float
    """Of the group's states, the share whose greedy choice this is."""
    tries: int
    """Times it was shown in the group's states."""
    helped: int
    """Of those, the times the resident was not left in an undesirable state."""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def policy_in_words(activity: Activity, agent: TabularAgent) -> list[PolicyGroup]:
    """For each step and functioning state, the labeled behavior the policy now shows most,
    with the evidence it has for it there."""
    greedy = agent.greedy_policy()
    groups = []
    for k, step in enumerate(activity.step_ids):
        for f in FunctioningState:
            states = [activity.encode(k, f, ac) for ac in ActivityState]
            action, n = Counter(int(greedy[s]) for s in states).most_common(1)[0]
            names = activity.action_names(action)
            groups.append(PolicyGroup(step, f.value, names["behavior"], names["speech"], names["movement"],
                                      n / len(states), int(agent.counts[states, action].sum()),
                                      int(agent.helped[states, action].sum())))
    return groups


def _resident(request: Request) -> str:
    return request.query_params.get("name", "")


def _history(request: Request, name: str) -> list[SessionSummary]:
    s = site(request)
    return [summarize(p, r) for p, r in session_logs(s.work, s.activity.name).get(name, [])]


@router.get("", response_class=HTMLResponse)
def resident_list(request: Request) -> HTMLResponse:
    s = site(request)
    stored = {p.user: p for p in policy_residents(s.repo, s.activity.name)}
    logs = session_logs(s.work, s.activity.name)
    names = sorted(set(stored) | set(logs))
    rows = [(n, stored.get(n), len(logs.get(n, []))) for n in names]
    return s.page(request, "residents.html", rows=rows)


@router.get("/view", response_class=HTMLResponse)
def resident(request: Request) -> HTMLResponse:
    s = site(request)
    name = _resident(request)
    stored = load_stored_agent(s.repo, name, s.activity.name)
    history = _history(request, name)
    if stored is None and not history:
        return s.page(request, "error.html", 404, message=f"no resident {name!r} (no policy and no session)")
    words = None if stored is None else policy_in_words(s.activity, stored[0])
    return s.page(request, "resident.html", name=name, info=None if stored is None else stored[1], words=words,
                  history=history)


@router.get("/history.png")
def history_plot(request: Request) -> Response:
    name = _resident(request)
    return Response(history_png(_history(request, name), name), media_type="image/png")


@router.get("/log")
def session_log(request: Request) -> Response:
    """One of the resident's logs, chosen by a file name from their own list (never a path)."""
    s = site(request)
    name, file = _resident(request), request.query_params.get("file", "")
    for path, record in session_logs(s.work, s.activity.name).get(name, []):
        if path.name == file:
            return JSONResponse(record)
    return Response("no such session log\n", status_code=404, media_type="text/plain")


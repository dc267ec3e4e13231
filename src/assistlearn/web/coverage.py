"""The coverage page: usable, labeled demonstrations per behavior x labeled variant x step, and per
resident the variants their policy prefers that the repository lacks at a step: what to demonstrate next."""

from __future__ import annotations

from fastapi import Request
from fastapi.responses import HTMLResponse

from ..agents.stored import load_stored_agent
from ..repository.review import coverage, residents
from .pages import protected, site
from .residents import policy_in_words

router = protected("/coverage")


@router.get("", response_class=HTMLResponse)
def coverage_page(request: Request) -> HTMLResponse:
    s = site(request)
    counts = coverage(s.repo, s.activity.name)
    steps = s.activity.step_ids
    variants = sorted({(b, sp, mv) for b, sp, mv, _ in counts}, key=lambda v: (s.activity.behavior_ids.index(v[0])
                                                                               if v[0] in s.activity.behavior_ids else 99, v))
    rows = [(v, [counts.get((*v, step), 0) for step in steps]) for v in variants]
    wanted = {}
    for info in residents(s.repo, s.activity.name):
        stored = load_stored_agent(s.repo, info.user, s.activity.name)
        if stored is None:
            continue
        lacking = {(g.behavior, g.speech, g.movement, g.step) for g in policy_in_words(s.activity, stored[0])
                   if not counts.get((g.behavior, g.speech, g.movement, g.step))}
        if lacking:
            wanted[info.user] = sorted(lacking, key=lambda w: (steps.index(w[3]), w))
    return s.page(request, "coverage.html", rows=rows, steps=steps, wanted=wanted)

"""The study pages: run ``study`` as a background job with a progress bar, then open its report.

The job is :func:`~assistlearn.experiments.pipeline.run_pipeline`, the function of
``assistlearn study``, writing into its own folder of the work folder's ``studies``
(which it builds privately and moves in whole, as the command does). One study runs
at a time: the machine is small.
"""

from __future__ import annotations

import re
import secrets
import threading
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from fastapi import Depends, Request
from fastapi.responses import FileResponse, HTMLResponse, RedirectResponse, Response

from .._files import SAFE_NAME
from ..demonstrations.study import StudyConfig
from ..errors import UsageError
from ..experiments.personalization import PAPER_USERS
from ..experiments.pipeline import PipelineConfig, run_pipeline
from ..repository.site import Account, record_change
from ..users import resolve_users
from .pages import protected, signed_in, site

router = protected("/study")


@dataclass
class StudyJob:
    """A study running (or run) in the background, and how far it has got."""

    config: PipelineConfig
    account: str
    id: str = field(default_factory=lambda: secrets.token_hex(6))
    started: datetime = field(default_factory=lambda: datetime.now(timezone.utc))
    stage: str = "starting"
    done: int = 0
    total: int | None = None
    stages: int = 0
    """Stages finished."""
    status: str = "running"
    """``running``, ``finished`` or ``failed``."""
    error: str | None = None

    def run(self) -> None:
        try:
            run_pipeline(self.config, _Progress(self))
            self.status = "finished"
        except Exception as exc:  # shown on the page
            self.error, self.status = str(exc), "failed"

    @property
    def report(self) -> Path:
        return Path(self.config.out) / "report.html"


class _Progress:
    """The pipeline's Progress protocol, written into the job for its page to show."""

    def __init__(self, job: StudyJob) -> None:
        self.job = job

    def stage(self, description: str, total: int | None = None) -> None:
        job = self.job
        job.stages += job.stage != "starting"
        job.stage, job.done, job.total = description, 0, total

    def advance(self, n: int = 1) -> None:
        self.job.done += n


def _jobs(request: Request) -> list[StudyJob]:
    return site(request).jobs_of("study")


def _job(request: Request, job_id: str) -> StudyJob:
    return site(request).job("study", job_id, "no such study job (a server restart forgets the jobs; their folders stay)")


@router.get("", response_class=HTMLResponse)
def study_page(request: Request) -> HTMLResponse:
    return site(request).page(request, "study.html", jobs=_jobs(request), users=", ".join(PAPER_USERS))


def _number(form, name: str, default: int, low: int, high: int) -> int:
    try:
        value = int(str(form.get(name) or default))
    except ValueError:
        value = low - 1
    if not low <= value <= high:
        raise UsageError(f"{name} must be a whole number from {low} to {high}")
    return value


@router.post("")
async def start(request: Request, account: Account = Depends(signed_in)) -> RedirectResponse:
    s = site(request)
    if any(j.status == "running" for j in _jobs(request)):
        raise UsageError("a study is running already: wait for it to finish")
    form = await request.form()
    users = tuple(resolve_users(str(form.get("users") or ",".join(PAPER_USERS))))
    demonstrators = _number(form, "demonstrators", StudyConfig().n_demonstrators, 2, 100)
    seed = _number(form, "seed", 0, 0, 2**32 - 1)
    config = PipelineConfig(out=s.work / "studies" / f"study-{secrets.token_hex(4)}", seed=seed,
                            activity=s.config.activity, episodes=_number(form, "episodes", 500, 20, 5000),
                            runs=_number(form, "runs", 5, 1, 50), users=users,
                            study=StudyConfig(n_demonstrators=demonstrators, seed=seed))
    job = StudyJob(config, account.name)
    s.jobs[("study", job.id)] = job
    record_change(s.repo, account.name, "study.start", job.id,
                  {"out": str(config.out), "episodes": config.episodes, "runs": config.runs, "users": list(users),
                   "demonstrators": demonstrators, "seed": seed})
    threading.Thread(target=job.run, name=f"study-{job.id}", daemon=True).start()
    return RedirectResponse(f"/study/{job.id}", status_code=303)


@router.get("/{job_id}", response_class=HTMLResponse)
def job_page(request: Request, job_id: str) -> HTMLResponse:
    job = _job(request, job_id)
    template = "study_progress.html" if "hx-request" in request.headers else "study_job.html"
    return site(request).page(request, template, job=job)


@router.get("/{job_id}/report")
def report(request: Request, job_id: str) -> Response:
    job = _job(request, job_id)
    if job.status != "finished" or not job.report.is_file():
        return Response("the report is not written yet\n", status_code=404, media_type="text/plain")
    response = FileResponse(job.report, media_type="text/html")
    # The report is our own file with its own <style>; still no script of any kind.
    response.headers["Content-Security-Policy"] = ("default-src 'self'; img-src 'self' data:; style-src 'self' 'unsafe-inline'; "
                                                   "script-src 'none'")
    return response


@router.get("/{job_id}/figures/{name}")
def figure(request: Request, job_id: str, name: str) -> Response:
    job = _job(request, job_id)
    path = Path(job.config.out) / "figures" / name
    if not re.fullmatch(SAFE_NAME, name) or not name.endswith(".png") or not path.is_file():
        return Response("no such figure\n", status_code=404, media_type="text/plain")
    return FileResponse(path, media_type="image/png")

"""The study pages: run ``study`` as a background job with a progress bar, then open its report.

The job is :func:`~assistlearn.experiments.pipeline.run_pipeline`, the function of
``assistlearn study``, writing into its own folder of the work folder's ``studies``
(which it builds privately and moves in whole, as the command does). Its record is kept
beside it (:mod:`.study_jobs`), so a server restart lists every past job with its report,
and shows a job it stopped as interrupted. One study runs at a time: the machine is small.
"""

from __future__ import annotations

import re
import threading
from pathlib import Path

from fastapi import Depends, Request
from fastapi.responses import FileResponse, HTMLResponse, RedirectResponse, Response

from .._files import SAFE_NAME
from ..demonstrations.study import StudyConfig
from ..errors import UsageError
from ..experiments.personalization import PAPER_USERS
from ..repository.site import Account, record_change
from ..users import resolve_users
from .pages import protected, signed_in, site
from .study_jobs import StudyJob

router = protected("/study")


def _job(request: Request, job_id: str) -> StudyJob:
    job = site(request).studies.get(job_id)
    if job is None:
        raise UsageError("no such study job")
    return job


@router.get("", response_class=HTMLResponse)
def study_page(request: Request) -> HTMLResponse:
    jobs, unreadable = site(request).studies.jobs()
    return site(request).page(request, "study.html", jobs=jobs, unreadable=unreadable, users=", ".join(PAPER_USERS))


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
    form = await request.form()
    job = StudyJob.new(s.studies.folder, account.name, activity=s.config.activity,
                       users=tuple(resolve_users(str(form.get("users") or ",".join(PAPER_USERS)))),
                       episodes=_number(form, "episodes", 500, 20, 5000), runs=_number(form, "runs", 5, 1, 50),
                       demonstrators=_number(form, "demonstrators", StudyConfig().n_demonstrators, 2, 100),
                       seed=_number(form, "seed", 0, 0, 2**32 - 1))
    if any(j.status == "running" for j in s.studies.jobs()[0]):  # no await from here to start: one at a time
        raise UsageError("a study is running already: wait for it to finish")
    s.studies.start(job)
    record_change(s.repo, account.name, "study.start", job.id,
                  {"out": job.out, "episodes": job.episodes, "runs": job.runs, "users": list(job.users),
                   "demonstrators": job.demonstrators, "seed": job.seed})
    threading.Thread(target=s.studies.run, args=(job,), name=f"study-{job.id}", daemon=True).start()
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
    path = Path(job.out) / "figures" / name
    if not re.fullmatch(SAFE_NAME, name) or not name.endswith(".png") or not path.is_file():
        return Response("no such figure\n", status_code=404, media_type="text/plain")
    return FileResponse(path, media_type="image/png")

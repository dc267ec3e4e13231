"""The web app's study jobs, kept as records in the work folder so that a server restart loses none.

A job is ``study`` (:func:`~assistlearn.experiments.pipeline.run_pipeline`) run in a
thread of the server. Each has a record, ``WORK/studies/<id>.json`` (written atomically,
0600), with what it was asked to do, its status, how far it has got, its output folder
``WORK/studies/study-<id>`` and its error; the record is written when the job starts,
at each stage, every :data:`SAVE_EVERY` seconds of progress, and when it ends.

While a job runs, its thread holds an exclusive lock on ``WORK/studies/.locks/<id>.lock``
(``flock``: it dies with the process). A record that says ``running`` but whose lock
nobody holds belongs to a server that died while the job ran: it is rewritten as
``interrupted`` the first time it is read. A server holds in memory only the jobs it is
running; finished ones are read back from their records.
"""

from __future__ import annotations

import re
import secrets
import time
from dataclasses import asdict, dataclass, field, fields
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from .._files import exclusive_lock, private_folder, write_json
from ..demonstrations.study import StudyConfig
from ..errors import InUseError
from ..experiments.pipeline import PipelineConfig, run_pipeline
from .records import read_record, scan

STATUSES = ("running", "finished", "failed", "interrupted")
"""A job's status: ``interrupted`` is a job whose server stopped while it ran."""
JOB_ID = r"[0-9a-f]{12}"
"""A job's id: what names its record, lock and output folder (never a name from a request)."""
SAVE_EVERY = 2.0
"""Seconds between two writes of a running job's progress."""


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


@dataclass
class StudyJob:
    """A study run by the web app: what it was asked, its status and progress (its record's fields)."""

    id: str
    account: str
    """Who started it."""
    out: str
    """Its output folder (``report.html``, ``figures/``, ``results.json`` when finished)."""
    activity: str
    users: tuple[str, ...]
    episodes: int
    runs: int
    demonstrators: int
    seed: int
    started: str = field(default_factory=_now)
    """UTC, ISO 8601."""
    status: str = "running"
    """One of :data:`STATUSES`."""
    stage: str = "starting"
    stages: int = 0
    """Stages finished."""
    done: int = 0
    total: int | None = None
    error: str | None = None
    ended: str | None = None

    @classmethod
    def new(cls, studies: Path, account: str, **asked: Any) -> StudyJob:
        """A new running job whose output folder is in ``studies``."""
        job_id = secrets.token_hex(6)
        return cls(job_id, account, str(studies / f"study-{job_id}"), **asked)

    @property
    def report(self) -> Path:
        return Path(self.out) / "report.html"

    @property
    def started_at(self) -> datetime:
        return datetime.fromisoformat(self.started)

    def pipeline_config(self) -> PipelineConfig:
        return PipelineConfig(out=Path(self.out), seed=self.seed, activity=self.activity, episodes=self.episodes,
                              runs=self.runs, users=self.users,
                              study=StudyConfig(n_demonstrators=self.demonstrators, seed=self.seed))

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "users": list(self.users)}

    @classmethod
    def from_dict(cls, data: Any) -> StudyJob:
        """The job of a record; ValueError if it is not one."""
        names = {f.name for f in fields(cls)}
        if not isinstance(data, dict) or not names >= set(data) or not re.fullmatch(JOB_ID, str(data.get("id"))):
            raise ValueError("not a study job record")
        job = cls(**{**data, "users": tuple(data.get("users") or ())})
        if job.status not in STATUSES or not all(isinstance(getattr(job, k), int) for k in ("episodes", "runs", "done")):
            raise ValueError("not a study job record")
        return job


class JobStore:
    """The study jobs of a work folder: their records, and the ones this server is running."""

    def __init__(self, studies: Path) -> None:
        self.folder = private_folder(studies)
        self.running: dict[str, StudyJob] = {}
        """The jobs this server runs now (their threads update them; the records follow)."""

    def _record(self, job_id: str) -> Path:
        return self.folder / f"{job_id}.json"

    def _lock(self, job_id: str):
        return exclusive_lock(self.folder / ".locks" / f"{job_id}.lock", f"study job {job_id}")

    def save(self, job: StudyJob) -> None:
        write_json(self._record(job.id), job.to_dict())

    def _read(self, path: Path) -> StudyJob | None:
        return read_record(path, StudyJob.from_dict)

    def get(self, job_id: str) -> StudyJob | None:
        """The job ``job_id`` (running here, or from its record), or ``None``; a job whose server died
        running it is marked interrupted (module docstring)."""
        if job_id in self.running:
            return self.running[job_id]
        if not re.fullmatch(JOB_ID, job_id):
            return None
        job = self._read(self._record(job_id))
        if job is None or job.status != "running":
            return job
        try:
            with self._lock(job_id):  # nobody runs it: its server stopped
                job = self._read(self._record(job_id))  # it may have ended just now
                if job is not None and job.status == "running":
                    job.status, job.error = "interrupted", "the server stopped while it ran"
                    self.save(job)
        except InUseError:
            pass  # another server on this work folder runs it
        return job

    def jobs(self) -> tuple[list[StudyJob], list[str]]:
        """Every job, newest first, and the names of the records that cannot be read."""
        found, unreadable = scan(self.folder, JOB_ID, self.get)
        found += [j for j in self.running.values() if j not in found and not self._record(j.id).exists()]
        return sorted(found, key=lambda j: j.started, reverse=True), unreadable

    def start(self, job: StudyJob) -> None:
        """Register ``job`` as running here; :meth:`run` (in its thread) runs it."""
        self.running[job.id] = job

    def run(self, job: StudyJob) -> None:
        """Run the job to its end, its record written as it goes; every outcome is a status."""
        try:
            with self._lock(job.id):
                self.save(job)
                try:
                    run_pipeline(job.pipeline_config(), _Progress(self, job))
                    job.status = "finished"
                except Exception as exc:  # shown on the page
                    job.error, job.status = str(exc), "failed"
                job.ended = _now()
                self.save(job)
        finally:
            self.running.pop(job.id, None)


class _Progress:
    """The pipeline's Progress protocol: written into the job, and its record now and then."""

    def __init__(self, store: JobStore, job: StudyJob) -> None:
        self.store, self.job = store, job
        self.saved = time.monotonic()

    def stage(self, description: str, total: int | None = None) -> None:
        job = self.job
        job.stages += job.stage != "starting"
        job.stage, job.done, job.total = description, 0, total
        self._save()

    def advance(self, n: int = 1) -> None:
        self.job.done += n
        if time.monotonic() - self.saved >= SAVE_EVERY:
            self._save()

    def _save(self) -> None:
        self.store.save(self.job)
        self.saved = time.monotonic()

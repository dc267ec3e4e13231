"""The settings of ``assistlearn serve``."""

from __future__ import annotations

import secrets
from dataclasses import dataclass, field
from pathlib import Path

from .security import SignedOut, Throttle

LOOPBACK = ("127.0.0.1", "localhost", "::1")
"""Addresses only this machine reaches: cookies need no Secure flag there."""


@dataclass
class WebConfig:
    """Settings of ``assistlearn serve``."""

    db: str = "out/study/behaviors.db"
    """The behavior repository: a file or an SQLAlchemy URL."""
    work: Path | None = None
    """Folder for the live sessions' CART and logs, study jobs, uploads and the media cache (the
    repository is ``db``, wherever it is); ``None``: the folder of ``db`` when it is a file."""
    activity: str = "tea-making"
    """The activity taught and assisted: a bundled name or an activity YAML file."""
    host: str = "127.0.0.1"
    """The address to listen on; cookies are marked Secure unless it is the loopback."""
    port: int = 8000
    upload_limit: int = 50_000_000
    """The largest request body, in bytes (a recorded session's files together)."""
    secret: str = field(default_factory=lambda: secrets.token_urlsafe(32), repr=False)
    """Signs the session cookies; a new one per start signs everyone out."""
    throttle: Throttle = field(default_factory=Throttle)
    signed_out: SignedOut = field(default_factory=SignedOut)
    page_size: int = 50
    """Rows per page of the demonstrations list."""

    @property
    def secure_cookies(self) -> bool:
        return self.host not in LOOPBACK

    def work_folder(self) -> Path:
        if self.work is not None:
            return Path(self.work)
        if "://" in self.db:
            return Path("out/web")
        return Path(self.db).expanduser().resolve().parent

"""What an experiment reports while it runs: its stages and how far each has come."""

from __future__ import annotations

from typing import Protocol


class Progress(Protocol):
    """What an experiment reports while it runs (the CLI draws progress bars from it, the web app
    writes it into the study's job)."""

    def stage(self, description: str, total: int | None = None) -> None: ...

    def advance(self, n: int = 1) -> None: ...


class Silent:
    """A :class:`Progress` that reports nothing."""

    def stage(self, description: str, total: int | None = None) -> None:
        pass

    def advance(self, n: int = 1) -> None:
        pass

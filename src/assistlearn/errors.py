"""Named errors for bad files, data, option values and missing extras.

Each error carries where the problem is (file, record, field) so the command line
can print one line and exit non-zero. ``ValueError`` stays for bad arguments to
functions; these classes are for what a *user* gets wrong (their files, their
option values, an extra they did not install). The command line turns these, and
nothing else, into one line: any other exception is a bug and keeps its traceback.
"""

from __future__ import annotations

import importlib
from dataclasses import asdict, dataclass
from pathlib import Path
from types import ModuleType


class AssistlearnError(Exception):
    """Base class of the errors a user can cause with their files or data."""

    def __init__(
        self,
        message: str,
        *,
        file: str | Path | None = None,
        record: str | int | None = None,
        field: str | None = None,
    ) -> None:
        self.message = message
        self.file = None if file is None else str(file)
        self.record = record
        self.field = field
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = []
        if self.file is not None:
            where.append(self.file)
        if self.record is not None:
            where.append(f"record {self.record}")
        if self.field is not None:
            where.append(f"field '{self.field}'")
        return (": ".join(where) + ": " if where else "") + self.message


class ActivityError(AssistlearnError):
    """An activity file is malformed or inconsistent."""


class ProfileError(AssistlearnError):
    """A user profile file is malformed, or its tables are not distributions."""


class DemonstrationError(AssistlearnError):
    """A demonstration record is malformed."""


@dataclass(frozen=True)
class StuckAt:
    """Where a user gets stuck (:class:`UnfinishableError`): the state no labeled behavior the
    robot can show gets them out of, and the labeled behavior that would."""

    user: str
    step: str
    """The step's id."""
    functioning: str
    """The user's functioning state there (``focused``: a step no allowed behavior gets them past)."""
    behavior: str
    """The behavior that helps there, which the repository lacks with ``speech`` and ``movement``."""
    speech: str
    movement: str

    def to_dict(self) -> dict[str, str]:
        return asdict(self)


class UnfinishableError(AssistlearnError):
    """With the labeled behaviors a robot can show, a user can never finish the activity.

    ``stuck`` says where, when it is one state (not a compliance too low to finish at all).
    """

    def __init__(self, message: str, *, file: str | Path | None = None, record: str | int | None = None,
                 field: str | None = None, stuck: StuckAt | None = None) -> None:
        self.stuck = stuck
        super().__init__(message, file=file, record=record, field=field)

    def to_dict(self) -> dict[str, str]:
        """Where the user gets stuck (if one state) and the message, as a results or log record has them."""
        return {**(self.stuck.to_dict() if self.stuck is not None else {}), "message": self.message}


class RepositoryError(AssistlearnError):
    """The behavior repository cannot be opened or is corrupt."""


class InUseError(AssistlearnError):
    """Another process holds the folder or file (two runs at once), so this one is refused."""


class TooLargeError(AssistlearnError):
    """An input or a run would need more than a limit allows (a file's size, memory)."""


class ModelFileError(AssistlearnError):
    """A saved model or policy file cannot be loaded."""


class AudioError(AssistlearnError):
    """An audio recording or its transcript cannot be read, or holds no speech."""


class NoSpeechError(AudioError):
    """A readable recording in which no speech was found (a session keeps it as unusable)."""


class SkeletonError(AssistlearnError):
    """A skeleton track (CSV, Azure Kinect JSON or a ROS4HRI bag) is malformed.

    Names the file, the record (a CSV line, 1 is the header; a JSON path or a
    bag's topic and message) and the field:
    ``skel.csv: line 17: field 'x': 'abc' is not a number``.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | Path | None = None,
        line: int | None = None,
        field: str | None = None,
    ) -> None:
        self.line = line
        super().__init__(message, file=file, record=line, field=field)

    def __str__(self) -> str:
        where = [
            part
            for part in (
                self.file,
                None if self.line is None else f"line {self.line}",
                None if self.field is None else f"field '{self.field}'",
            )
            if part is not None
        ]
        return (": ".join(where) + ": " if where else "") + self.message


class UsageError(AssistlearnError, ValueError):
    """A bad option value: an unknown learner, user kind, behavior or label name.

    Also a ``ValueError``, so a library caller who passes a bad name gets the
    exception the rest of the library raises for bad arguments.
    """


class MissingExtraError(AssistlearnError, ImportError):
    """An optional dependency is not installed: one of an extra's (``video``), or one of the
    dependencies imported only when a command needs it (``extra=None``: a broken install).

    The message fits an 80-column line with a short ``purpose`` (``"video pose"``):
    ``video pose needs the [video] extra: .venv/bin/pip install -e '.[video]'``, the
    command of a checkout (installed from a package index: ``pip install 'assistlearn[video]'``).
    """

    def __init__(self, module: str, extra: str | None, purpose: str) -> None:
        self.module = module
        self.extra = extra
        if extra is None:
            message = f"{purpose} needs {module}: .venv/bin/pip install -e ."
        else:
            message = f"{purpose} needs the [{extra}] extra: .venv/bin/pip install -e '.[{extra}]'"
        super().__init__(message)


def require(module: str, extra: str | None, purpose: str) -> ModuleType:
    """Import ``module``, or raise :class:`MissingExtraError` naming the command that installs it.

    ``extra`` is the package extra that holds it (``None``: a core dependency that is
    imported only when needed); ``purpose`` says what needs it (``"pose from video"``).
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingExtraError(module, extra, purpose) from exc

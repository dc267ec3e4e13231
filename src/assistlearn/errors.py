"""Named errors for bad files and data.

Each error carries where the problem is (file, record, field) so the command line
can print one line and exit non-zero. ``ValueError`` stays for bad arguments to
functions; these classes are for bad *input data*.
"""

from __future__ import annotations

from pathlib import Path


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


class RepositoryError(AssistlearnError):
    """The behavior repository cannot be opened or is corrupt."""


class ModelFileError(AssistlearnError):
    """A saved model or policy file cannot be loaded."""


class AudioError(AssistlearnError):
    """An audio recording or its transcript cannot be read, or holds no speech."""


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

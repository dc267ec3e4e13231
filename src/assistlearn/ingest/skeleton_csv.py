"""The long skeleton CSV, one row per frame and joint, to a skeleton track.

::

    frame,joint,x,y,z[,time]
    0,left_shoulder,0.18,0.45,2.0,0.000
    0,left_elbow,0.19,0.15,2.0,0.000
    ...

``frame`` is an integer, ``x, y, z`` are meters in the sensor frame (x to the
sensor's right, y up, z away from it), ``time`` (optional) is seconds. Joint
names are OpenNI/NiTE's, the demonstrator's own sides: ``left_shoulder``,
``left_elbow``, ``left_hand`` (the wrist) and the same for ``right``. ``torso``
and any other joint (``head``, ``neck``, hips...) are accepted and ignored, as
are extra columns; column and joint names are matched ignoring case and
surrounding spaces. An empty field or ``nan`` is a joint the tracker lost.

The rows are read one at a time (the standard library's ``csv`` reader over the
file's bytes, decoded as they are read) into columns of machine numbers, about
as many bytes as the file has; what involves several rows (a joint given twice
for a frame, times of a frame that disagree) is then checked on the columns,
and the earliest such problem is told, as if the rows had been checked in turn.
"""

from __future__ import annotations

import csv
import difflib
import io
import math
from array import array
from pathlib import Path

import numpy as np

from .._files import decode_text, read_bytes
from ..demonstrations.record import FRAME_RATE_HZ
from ..errors import SkeletonError
from .track import KNOWN_UNUSED_JOINTS, USED_JOINTS, FrameTimes, Samples, SkeletonTrack, build_track

__all__ = ["COLUMNS", "read_skeleton_csv"]

COLUMNS = ("frame", "joint", "x", "y", "z")
"""Required columns; ``time`` is optional."""
_JOINT_INDEX = {joint: k for k, joint in enumerate(USED_JOINTS)}
_TIME_TOLERANCE = 1e-6
"""Seconds two times given for one frame may differ by."""
_MAX_FRAME_NUMBER = 2**63 - 1
"""Frame numbers are held as 64-bit integers: one beyond is refused (beside any other frame, its span
would be more than :data:`~.track.MAX_FRAMES` anyway)."""


class _BadField(Exception):
    """A field of the row being read is wrong: ``message`` and the field's name (None: the row)."""

    def __init__(self, message: str, field: str | None) -> None:
        super().__init__(message)
        self.message, self.field = message, field


def _number(text: str, name: str) -> float:
    s = text.strip()
    if s == "" or s.lower() == "nan":
        return math.nan
    try:
        value = float(s)
    except ValueError:
        raise _BadField(f"{text!r} is not a number", name) from None
    if math.isinf(value):
        raise _BadField(f"{text!r} is not a finite number", name)
    return value


class _Rows:
    """The rows read so far, as columns (``array`` grows in place: no list of row objects)."""

    def __init__(self, with_time: bool) -> None:
        self.frame, self.joint, self.xyz, self.line = array("q"), array("b"), array("d"), array("q")
        self.time = array("d") if with_time else None

    def columns(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
        """Frame, joint (index in USED_JOINTS, -1 if not used), ``(m, 3)`` positions, line, time (or None)."""
        time = None if self.time is None else np.frombuffer(self.time, dtype=np.float64)
        return (np.frombuffer(self.frame, dtype=np.int64), np.frombuffer(self.joint, dtype=np.int8),
                np.frombuffer(self.xyz, dtype=np.float64).reshape(-1, 3), np.frombuffer(self.line, dtype=np.int64),
                time)


def _timed(frame: np.ndarray, time: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The rows that give a time; the frames given one (increasing) and each one's first such row;
    and per row that gives a time, its frame's place among those frames."""
    given = np.flatnonzero(np.isfinite(time)) if time is not None else np.empty(0, np.intp)
    frames, first, which = np.unique(frame[given], return_index=True, return_inverse=True)
    return given, frames, given[first], which


def _time_differs(rows: _Rows) -> tuple[int, int, str, str] | None:
    """The first row whose time differs from the one its frame was given first: (row, 0, message, field)."""
    frame, _, _, line, time = rows.columns()
    given, _, firsts, which = _timed(frame, time)
    differ = np.flatnonzero(np.abs(time[given] - time[firsts[which]]) > _TIME_TOLERANCE) if len(given) else given
    if not len(differ):
        return None
    row, was = int(given[differ[0]]), int(firsts[which[differ[0]]])
    return row, 0, f"{float(time[row])} differs from {float(time[was])} given for frame {frame[row]} on line " \
                   f"{line[was]}", "time"


def _joint_twice(rows: _Rows) -> tuple[int, int, str, str] | None:
    """The first row of a joint already given for its frame: (row, 1, message, field)."""
    frame, joint, _, line, _ = rows.columns()
    used = np.flatnonzero(joint >= 0)
    order = used[np.lexsort((joint[used], frame[used]))]  # stable: each (frame, joint) in file order
    del used
    again = np.flatnonzero((frame[order[1:]] == frame[order[:-1]]) & (joint[order[1:]] == joint[order[:-1]]))
    if not len(again):
        return None
    k = again[np.argmin(order[again + 1])]
    row, was = int(order[k + 1]), int(order[k])
    return row, 1, f"joint {USED_JOINTS[joint[row]]!r} of frame {frame[row]} is also on line {line[was]}", "joint"


def _cross_row_error(path: Path, rows: _Rows) -> SkeletonError | None:
    """The earliest problem between the rows read so far (:func:`_time_differs`, :func:`_joint_twice`;
    on the same row, the time first, as a row is read)."""
    found = [f for f in (_time_differs(rows), _joint_twice(rows)) if f is not None]
    if not found:
        return None
    row, _, message, field = min(found)
    return SkeletonError(message, file=path, line=int(rows.line[row]), field=field)


def _missing_joints_error(path: Path, missing: list[str], unknown: set[str]) -> SkeletonError:
    message = f"no row for joint {', '.join(repr(m) for m in missing)} (needed: {', '.join(USED_JOINTS)})"
    strangers = sorted(unknown - KNOWN_UNUSED_JOINTS)
    if strangers:
        hints = []
        for name in strangers:
            close = difflib.get_close_matches(name, missing, n=1)
            hints.append(f"{name!r} (did you mean {close[0]!r}?)" if close else repr(name))
        message += f"; unknown joint names in the file: {', '.join(hints)}"
    return SkeletonError(message, file=path, field="joint")


def _read_rows(path: Path, reader, rows: _Rows, names: list[str], at: dict[str, int]) -> set[str]:
    """Read every data row into ``rows`` (``names``: the header's; ``at``: the columns' places); return
    the joint names not used. A row's own problem is told after any earlier one between rows
    (:func:`_cross_row_error`), which the caller checks once all are read."""
    unknown: set[str] = set()
    width = len(names)
    i_frame, i_joint, i_x, i_y, i_z = (at[c] for c in COLUMNS)
    i_time = at.get("time")
    line = 0
    try:
        for row in reader:
            line = reader.line_num
            if not row or all(not v.strip() for v in row):
                continue
            if len(row) != width:
                raise _BadField(f"expected {width} fields as in the header, got {len(row)}",
                                names[len(row)] if len(row) < width else None)
            try:
                frame = int(row[i_frame].strip())
            except ValueError:
                raise _BadField(f"{row[i_frame]!r} is not an integer frame number", "frame") from None
            if not -_MAX_FRAME_NUMBER <= frame <= _MAX_FRAME_NUMBER:
                raise _BadField(f"{row[i_frame]!r} is too large a frame number", "frame")
            name = row[i_joint].strip().lower()
            xyz = (_number(row[i_x], "x"), _number(row[i_y], "y"), _number(row[i_z], "z"))
            if i_time is not None:
                rows.time.append(_number(row[i_time], "time"))
            rows.frame.append(frame)
            index = _JOINT_INDEX.get(name, -1)
            if index < 0:
                unknown.add(name)
            rows.joint.append(index)
            rows.xyz.extend(xyz)
            rows.line.append(line)
    except (_BadField, csv.Error) as exc:  # nothing of the failing row was kept
        earlier = _cross_row_error(path, rows)
        if earlier is not None:
            raise earlier from None
        if isinstance(exc, csv.Error):
            raise SkeletonError(f"not a CSV file ({exc})", file=path) from None
        raise SkeletonError(exc.message, file=path, line=line, field=exc.field) from None
    return unknown


def _separated_by(header: list[str]) -> str:
    """Why a header of one column has none of the columns: a spreadsheet's other separator."""
    if len(header) == 1:
        for sep, name in ((";", "semicolons"), ("\t", "tabs"), ("|", "bars")):
            if sep in header[0]:
                return f": the columns are separated by {name}, not commas"
    return ""


def read_skeleton_csv(path: str | Path, *, default_rate_hz: float = FRAME_RATE_HZ) -> SkeletonTrack:
    """Read a skeleton track in the long CSV format (module docstring).

    Parameters
    ----------
    path
        The CSV file.
    default_rate_hz
        The frame rate when the file has no usable ``time`` column.

    Raises
    ------
    SkeletonError
        Naming the file, the line and the field: unreadable or empty file,
        missing column, wrong number of fields, a frame that is not an integer,
        a coordinate or time that is not a number, a joint given twice for one
        frame, times that disagree or go backward, a needed joint absent.
    """
    path = Path(path)
    data = read_bytes(path, error=SkeletonError)
    if not data.isascii():  # told as read_text tells it, before any row; ASCII is UTF-8 already
        decode_text(data, path, error=SkeletonError, encoding="utf-8-sig")
    # BytesIO shares the bytes, and the wrapper decodes a block at a time: the file is in memory once.
    with io.TextIOWrapper(io.BytesIO(data), encoding="utf-8-sig", newline="") as fh:
        reader = csv.reader(fh)
        try:
            header = next(reader, None)
            while header is not None and not header:
                header = next(reader, None)
        except csv.Error as exc:
            raise SkeletonError(f"not a CSV file ({exc})", file=path) from None
        if header is None:
            raise SkeletonError(f"file is empty (expected a header {','.join(COLUMNS)}[,time])", file=path)
        header_line = reader.line_num
        names = [h.strip().lower() for h in header]
        for col in (*COLUMNS, "time"):
            if names.count(col) > 1:
                raise SkeletonError("column given twice", file=path, line=header_line, field=col)
        for col in COLUMNS:
            if col not in names:
                raise SkeletonError(f"missing column{_separated_by(header)} (expected the header "
                                    f"{','.join(COLUMNS)}[,time])", file=path, line=header_line, field=col)
        at = {col: names.index(col) for col in (*COLUMNS, "time") if col in names}
        rows = _Rows(with_time="time" in at)
        unknown = _read_rows(path, reader, rows, names, at)
    del data
    if not len(rows.line):
        raise SkeletonError("no data rows after the header", file=path, line=header_line)
    error = _cross_row_error(path, rows)
    if error is not None:
        raise error
    frame, joint, xyz, line, time = rows.columns()
    _, frames, firsts, _ = _timed(frame, time)
    times = FrameTimes(frames, time[firsts] if time is not None else np.empty(0),
                       lambda i: {"line": int(line[firsts[i]]), "field": "time"})
    track = build_track(path, Samples(frame, joint, xyz), times, default_rate_hz=default_rate_hz,
                        frame_field="frame", ignored_joints=tuple(sorted(unknown)))
    missing = [j for j, n in zip(USED_JOINTS, np.bincount(joint[joint >= 0], minlength=len(USED_JOINTS))) if not n]
    if missing:
        raise _missing_joints_error(path, missing, unknown)
    return track

"""TF transforms recorded in a ROS 2 bag: read them all, then place a frame in a fixed frame at given times.

A bag is a rosbag2 folder (``metadata.yaml`` beside its storage files) or one
storage file (``.mcap`` or ``.db3``), read with the ``rosbags`` library (rclpy
cannot be installed here). :func:`read_tf` reads every ``tf2_msgs/msg/TFMessage``
on ``/tf`` and ``/tf_static`` into a :class:`TfRecord`, whose
:meth:`~TfRecord.locate` composes a frame's chain of transforms up to a fixed
frame, as tf2's ``lookupTransform`` does, but without interpolating between
messages (below).

Transforms
----------
A transform on ``/tf`` holds at its ``header.stamp`` (at the bag's receive time
if the stamp is zero, for a publisher that does not stamp); one on ``/tf_static``
holds at every time, a later one replacing an earlier one of the same frame.
Frame names lose a leading ``/``, as in tf2 (older robot_state_publishers wrote
``/body_x``). Like tf2's ``BufferCore::setTransform``, which refuses them, a
transform with a NaN or infinite value, a quaternion whose squared norm is 0.01
or more away from 1 (tf2's ``QUATERNION_NORMALIZATION_TOLERANCE``), an empty
frame name or a frame that is its own parent is an error here; other
quaternions are normalized. A repeated transform (same frame, same stamp) is
ignored, as tf2 does.

Lookup
------
The position of frame ``f`` in the fixed frame at time ``t`` composes the
transforms from ``f`` up to the fixed frame, each taken at ``t``. For a link on
``/tf`` that is the transform nearest ``t`` if it is at most ``tolerance`` away;
otherwise the link, and so ``f``, is missing at ``t``: a joint the tracker did
not publish is not bridged by interpolation. One exception: a link with the same
parent and transform in every message is a fixed joint republished on ``/tf``
(robot_state_publisher with ``use_tf_static`` false, as hri_fullbody's ROS 1
launch files run it, stamping them 0.5 s ahead, at its own rate); it holds at
every time, as if it were on ``/tf_static`` (tf2 would interpolate it to the
same value, but only after its first stamp). A tracked joint never keeps
exactly the same transform, so only fixed joints are taken so. Whether a frame
was *published* at ``t`` (a link of its chain stamped then, not only static or
fixed links) is told apart, for a tracker whose joints come at a lower rate
than its root frame.
"""

from __future__ import annotations

import math
from array import array
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from rosbags.rosbag2 import Reader, ReaderError
from rosbags.typesys import Stores, get_typestore

from .._files import SQLITE_MAGIC, read_yaml_text
from .._syntax import parse_yaml
from ..errors import SkeletonError

__all__ = ["COMPRESSED_BAG", "MAX_CHAIN", "QUATERNION_TOLERANCE", "TF_TOPICS", "TF_TYPE", "Link", "TfRecord",
           "compressed", "read_tf"]

TF_TOPICS = ("/tf", "/tf_static")
"""The topics read; the first must be in the bag."""
TF_TYPE = "tf2_msgs/msg/TFMessage"
QUATERNION_TOLERANCE = 10e-3
"""tf2 refuses a quaternion whose squared norm is this far from 1 or farther."""
MAX_CHAIN = 1000
"""Links in a chain at most (tf2's ``MAX_GRAPH_DEPTH``): a longer one is a loop."""
_FIELDS = ("translation.x", "translation.y", "translation.z", "rotation.x", "rotation.y", "rotation.z", "rotation.w")
COMPRESSED_BAG = "a compressed bag: decompress it first (ros2 bag decompress), or record it without compression"
"""Why a compressed bag is refused: rosbags unpacks its storage files (or each message) whole, with no bound
on what a small file expands to, and a storage file that is not the zstd its metadata claims is its traceback."""
# TFMessage is the same in every ROS 2 distribution.
_TYPESTORE = get_typestore(Stores.ROS2_HUMBLE)


@dataclass(frozen=True)
class Link:
    """The transforms from one frame to its parent on ``/tf``, by stamp."""

    stamps: np.ndarray
    """Nanoseconds, increasing."""
    parents: np.ndarray
    """The parent frame of each transform (object array of str)."""
    rotations: np.ndarray
    """``(n, 3, 3)``: a vector in the frame -> the same vector in the parent."""
    translations: np.ndarray
    """``(n, 3)``: the frame's origin in the parent, meters."""
    messages: np.ndarray
    """Index of each transform's message on ``/tf`` and of the transform in it, ``(n, 2)``."""
    constant: bool
    """The same parent and transform in every message: a fixed joint (module docstring)."""

    def place(self, i: int) -> str:
        """Where transform ``i`` is in the bag, as a field path: ``/tf[12].transforms[3]``."""
        k, j = self.messages[i]
        return f"{TF_TOPICS[0]}[{k}].transforms[{j}]"


def _rotations(q: np.ndarray) -> np.ndarray:
    """``(n, 3, 3)`` rotation matrices of ``(n, 4)`` quaternions ``x, y, z, w``, normalized here."""
    x, y, z, w = (q / np.linalg.norm(q, axis=1, keepdims=True)).T
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]).transpose(2, 0, 1)


class TfRecord:
    """Every transform of a bag's ``/tf`` and ``/tf_static`` (built by :func:`read_tf`)."""

    def __init__(self, path: Path, moving: dict[str, Link], static: dict[str, tuple[str, np.ndarray, np.ndarray]]):
        self.path = path
        self.moving = moving
        """``{frame: Link}`` for the frames on ``/tf``."""
        self.static = static
        """``{frame: (parent, (3, 3) rotation, (3,) translation)}`` for the frames on ``/tf_static`` only."""

    def frames(self) -> set[str]:
        """Every frame that has a parent."""
        return set(self.moving) | set(self.static)

    def _links_at(self, frame: str, times: np.ndarray, tolerance: int):
        """Per time: whether ``frame``'s link holds, whether by a transform stamped then, its parent,
        rotation and translation."""
        n = len(times)
        link = self.moving.get(frame)
        if link is None:
            if frame not in self.static:
                return np.zeros(n, dtype=bool), np.zeros(n, dtype=bool), None, None, None
            parent, rotation, translation = self.static[frame]
            return (np.ones(n, dtype=bool), np.zeros(n, dtype=bool), np.full(n, parent, dtype=object),
                    np.broadcast_to(rotation, (n, 3, 3)), np.broadcast_to(translation, (n, 3)))
        s = link.stamps
        after = np.clip(np.searchsorted(s, times), 0, len(s) - 1)
        before = np.clip(after - 1, 0, len(s) - 1)
        nearest = np.where(np.abs(times - s[before]) <= np.abs(s[after] - times), before, after)
        stamped = np.abs(s[nearest] - times) <= tolerance
        ok = np.ones(n, dtype=bool) if link.constant else stamped
        return ok, stamped, link.parents[nearest], link.rotations[nearest], link.translations[nearest]

    def locate(self, frame: str, fixed: str, times: np.ndarray, tolerance: int,
               below: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The origin of ``frame`` in ``fixed`` at each time (module docstring, "Lookup").

        Parameters
        ----------
        frame, fixed
            Frame names.
        times
            Nanoseconds, ``(n,)``.
        tolerance
            Nanoseconds: how far from a time a transform on ``/tf`` may be stamped.
        below
            A frame on the chain: only the links below it count for ``published``.

        Returns
        -------
        positions, published
            ``(n, 3)`` meters in ``fixed``, NaN where a link of the chain is missing
            or the chain does not reach ``fixed``; and ``(n,)`` whether a link of
            the chain (below ``below``) has a transform on ``/tf`` stamped then (not
            only static or fixed ones).

        Raises
        ------
        SkeletonError
            If the chain is longer than :data:`MAX_CHAIN` links (a loop).
        """
        times = np.asarray(times, dtype=np.int64)
        out = np.full((len(times), 3), np.nan)
        published = np.zeros(len(times), dtype=bool)
        above = np.zeros(len(times), dtype=bool)
        position = np.zeros((len(times), 3))
        current = np.full(len(times), frame, dtype=object)
        active = np.ones(len(times), dtype=bool)
        for _ in range(MAX_CHAIN):
            arrived = active & (current == fixed)
            out[arrived] = position[arrived]
            active &= ~arrived
            if not active.any():
                return out, published & ~np.isnan(out[:, 0])
            for name in set(current[active]):
                rows = np.flatnonzero(active & (current == name))
                above[rows] |= name == below
                ok, stamped, parents, rotations, translations = self._links_at(name, times[rows], tolerance)
                published[rows] |= stamped & ~above[rows]
                active[rows[~ok]] = False
                if not ok.any():
                    continue
                rows = rows[ok]
                position[rows] = np.einsum("nij,nj->ni", rotations[ok], position[rows]) + translations[ok]
                current[rows] = parents[ok]
        raise SkeletonError(f"the frames above {frame!r} form a loop (more than {MAX_CHAIN} links)",
                            file=self.path, field=TF_TOPICS[0])


class _Collector:
    """Transforms as they are read, stored compactly (a bag may hold millions), then frozen into links."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.names: dict[str, int] = {}
        self.moving: dict[str, tuple[array, array, array, array]] = {}
        self.static: dict[str, tuple[str, np.ndarray, np.ndarray]] = {}

    def add(self, topic: str, k: int, bag_ns: int, message) -> None:
        """Check and store the transforms of message ``k`` on ``topic``."""
        for j, tr in enumerate(message.transforms):
            place = f"{topic}[{k}].transforms[{j}]"

            def fail(text: str, field: str, place: str = place) -> SkeletonError:
                return SkeletonError(text, file=self.path, field=f"{place}.{field}")

            child, parent = tr.child_frame_id.lstrip("/"), tr.header.frame_id.lstrip("/")
            if not child:
                raise fail("empty frame name (tf2 refuses the transform)", "child_frame_id")
            if not parent:
                raise fail(f"empty parent frame name of {child!r} (tf2 refuses the transform)", "header.frame_id")
            if child == parent:
                raise fail(f"{child!r} is its own parent (tf2 refuses the transform)", "header.frame_id")
            t, q = tr.transform.translation, tr.transform.rotation
            values = (t.x, t.y, t.z, q.x, q.y, q.z, q.w)
            for name, value in zip(_FIELDS, values):
                if not math.isfinite(value):
                    raise fail(f"{value} is not a finite number (tf2 refuses the transform)", f"transform.{name}")
            if abs(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1.0) >= QUATERNION_TOLERANCE:
                raise fail(f"quaternion ({q.x:g}, {q.y:g}, {q.z:g}, {q.w:g}) is not of unit length "
                           "(tf2 refuses the transform)", "transform.rotation")
            if topic != TF_TOPICS[0]:
                self.static[child] = (parent, _rotations(np.array([values[3:]]))[0], np.array(values[:3]))
                continue
            stamp = tr.header.stamp.sec * 1_000_000_000 + tr.header.stamp.nanosec or bag_ns
            stamps, parents, numbers, places = self.moving.setdefault(
                child, (array("q"), array("q"), array("d"), array("q")))
            stamps.append(stamp)
            parents.append(self.names.setdefault(parent, len(self.names)))
            numbers.extend(values)
            places.extend((k, j))

    def freeze(self) -> TfRecord:
        names = np.array(list(self.names), dtype=object)
        moving = {}
        for child, (stamps, parents, numbers, places) in self.moving.items():
            s = np.frombuffer(stamps, dtype=np.int64)
            order = np.argsort(s, kind="stable")
            order = order[np.concatenate([[True], np.diff(s[order]) != 0])]  # the first of a repeated stamp
            values = np.frombuffer(numbers, dtype=np.float64).reshape(-1, 7)[order]
            parent = np.frombuffer(parents, dtype=np.int64)[order]
            moving[child] = Link(
                stamps=s[order], parents=names[parent], rotations=_rotations(values[:, 3:]),
                translations=values[:, :3], messages=np.frombuffer(places, dtype=np.int64).reshape(-1, 2)[order],
                constant=bool((values == values[0]).all() and (parent == parent[0]).all()),
            )
        return TfRecord(self.path, moving, {k: v for k, v in self.static.items() if k not in moving})


def compressed(metadata: object) -> bool:
    """Whether a parsed ``metadata.yaml`` says its bag is compressed (by file or by message)."""
    info = metadata.get("rosbag2_bagfile_information") if isinstance(metadata, dict) else None
    return isinstance(info, dict) and str(info.get("compression_mode") or "").lower() not in ("", "none")


def read_tf(path: str | Path) -> TfRecord:
    """Read the TF transforms of a ROS 2 bag (module docstring).

    Parameters
    ----------
    path
        A rosbag2 folder, or a ``.mcap`` or ``.db3`` storage file.

    Raises
    ------
    SkeletonError
        Naming the bag and, as the field, the topic, the message (its index on
        the topic, in the bag's order) and the transform: ``/tf[12].transforms[3].transform.translation.x``.
        For a path that does not exist, is not a bag, has no ``/tf`` or a ``/tf``
        of another type, a message that cannot be decoded, and the transforms
        tf2 refuses (module docstring). A storage file that rosbags cannot read
        (cut short, overwritten) is "a corrupt or truncated bag", with the last
        message read before it and rosbags' own words if short; whatever
        rosbags raises on its bytes is turned into that one line.
    """
    path = Path(path)
    if not path.exists():
        raise SkeletonError("cannot read file (no such file or folder)", file=path)
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise SkeletonError("not a ROS 2 bag: the folder has no metadata.yaml", file=path)
    metadata = None
    if path.is_dir():  # read as every YAML file a user gives is, before rosbags reads it as it trusts
        try:
            metadata = parse_yaml(read_yaml_text(path / "metadata.yaml", error=SkeletonError))
        except yaml.YAMLError as exc:
            raise SkeletonError(f"not a ROS 2 bag: its metadata.yaml is not valid YAML "
                                f"({getattr(exc, 'problem', None) or type(exc).__name__})", file=path) from None
        if compressed(metadata):
            raise SkeletonError(COMPRESSED_BAG, file=path, field="compression_mode")
    storages = _storage_files(path, metadata)
    collector = _Collector(path)
    try:
        reader = _from_rosbags(path, storages, lambda: Reader(path))
        _from_rosbags(path, storages, reader.open)
        try:
            _collect(path, storages, reader, collector)
        finally:
            reader.close()
    except OSError as exc:
        raise SkeletonError(f"cannot read file ({exc.strerror or exc})", file=path) from None
    return collector.freeze()


def _collect(path: Path, storages: list[Path], reader: Reader, collector: _Collector) -> None:
    """Check the open bag's TF topics and hand each of their messages, decoded, to ``collector``."""
    topics = _from_rosbags(path, storages, lambda: reader.topics)
    if TF_TOPICS[0] not in topics:
        raise SkeletonError(f"no {TF_TOPICS[0]} topic in the bag (its topics: "
                            f"{', '.join(sorted(topics)) or 'none'})", file=path, field=TF_TOPICS[0])
    connections = [c for c in reader.connections if c.topic in TF_TOPICS]
    for c in connections:
        if c.msgtype != TF_TYPE:
            raise SkeletonError(f"the topic's type is {c.msgtype}, not {TF_TYPE}", file=path, field=c.topic)
    counts = dict.fromkeys(TF_TOPICS, 0)
    messages = reader.messages(connections=connections)
    last = None
    while (item := _from_rosbags(path, storages, lambda: next(messages, None), after=last)) is not None:
        connection, bag_ns, raw = item
        k = counts[connection.topic]
        counts[connection.topic] += 1
        last = f"{connection.topic}[{k}]"
        try:
            message = _TYPESTORE.deserialize_cdr(raw, TF_TYPE)
        except Exception as exc:  # noqa: BLE001 - rosbags raises whatever its decoder meets on bad bytes
            reason = _reason(exc, storages) or "corrupt bytes"
            raise SkeletonError(f"cannot decode the message as {TF_TYPE} ({reason})", file=path, field=last) from None
        collector.add(connection.topic, k, bag_ns, message)


_MAGIC = {".db3": SQLITE_MAGIC, ".mcap": b"\x89MCAP0\r\n"}
"""How a storage file of each kind begins: one that does is a bag's, and an error reading it means it is
corrupt or cut short, not that it is some other file."""
MAX_REASON = 100
"""rosbags' own text of what it met is kept in the line up to this many characters."""


def _storage_files(path: Path, metadata: object) -> list[Path]:
    """The bag's storage files: ``path`` itself, or those its folder's parsed ``metadata`` lists."""
    if metadata is None:
        return [path]
    info = metadata.get("rosbag2_bagfile_information") if isinstance(metadata, dict) else None
    listed = info.get("relative_file_paths") if isinstance(info, dict) else None
    return [path / str(p) for p in listed] if isinstance(listed, list) else []


def _reason(exc: Exception, storages: list[Path]) -> str:
    """What rosbags said of ``exc``, for the line: the first line of its own errors' (and SQLite's) text,
    without its advice to report an issue to rosbags (a storage file keeps the path it was read by,
    which the web app renames as it renames the bag); "" if longer than :data:`MAX_REASON` (paths of
    ``storages`` counted by their names) or not meant for people (what its decoders let through: a
    ``UnicodeDecodeError``, an ``OverflowError``, a ``MemoryError`` of a size read from the file)."""
    if type(exc).__module__.split(".")[0] not in ("rosbags", "apsw"):
        return ""
    text = (str(exc).strip().splitlines() or [""])[0].replace("; please report issue", "")
    short = text
    for storage in storages:
        short = short.replace(str(storage), storage.name)
    return text if len(short) <= MAX_REASON else ""


def _from_rosbags(path: Path, storages: list[Path], call, *, after: str | None = None):
    """``call()``, a call into rosbags reading the bag at ``path``; what it raises on a file it cannot
    read (rosbags raises whatever its readers meet on bad bytes) as one SkeletonError naming the bag,
    whether it is a bag at all (:data:`_MAGIC`), and the last message read before it (``after``). An
    ``OSError`` (no permission, a read that failed) passes, for the caller to name."""
    try:
        return call()
    except OSError:
        raise
    except Exception as exc:  # noqa: BLE001 - rosbags' readers raise anything on a corrupt file
        reason = _reason(exc, storages)
        said = (f" after the message {after}" if after else "") + (f": {reason}" if reason else "")
        odd = [s.name for s in storages if s.exists() and not _begins_as_storage(s)]
        if not path.is_dir():
            problem = ("not a ROS 2 bag (a rosbag2 folder, .mcap or .db3 file)" if odd
                       else "a corrupt or truncated bag: it cannot be read") + said
        elif odd:
            problem = f"its storage file {odd[0]} is not a bag's .db3 or .mcap file, or is cut short{said}"
        else:  # rosbags reads the folder's metadata.yaml, then its storage files
            problem = f"a rosbag2 folder that rosbags cannot read{said}"
        raise SkeletonError(problem, file=path) from None


def _begins_as_storage(storage: Path) -> bool:
    """Whether ``storage`` begins as a storage file of its suffix does (:data:`_MAGIC`)."""
    magic = _MAGIC.get(storage.suffix.lower())
    try:
        with storage.open("rb") as file:
            return magic is not None and file.read(len(magic)) == magic
    except OSError:
        return False

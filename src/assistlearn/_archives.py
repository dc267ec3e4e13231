"""Zip archives a user gives (a zipped ROS 2 bag, a skops model, an ``.npz`` policy), checked before
and while they are unpacked: a small zip can hold gigabytes.

Up front, from the archive's own records, before a byte is unpacked (:func:`open_checked`):
the member count and the central directory's size from the end record (before
:class:`zipfile.ZipFile` parses the directory, which it would do whole, however many
entries it holds), then the members' declared sizes against
:func:`~assistlearn._files.max_file_bytes` in all and, where asked, each member's
compression ratio (:data:`MAX_RATIO`). Declared sizes can lie, so unpacking is bounded as
well (:func:`copy_member`): a member is copied in blocks of at most its declared size
plus one byte, and refused as soon as it gives more, so what is written never exceeds
what was declared, and that was checked against the limit.
"""

from __future__ import annotations

import contextlib
import io
import struct
import zipfile
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

from ._files import MAX_FILE_MB_VARIABLE, max_file_bytes
from .errors import AssistlearnError

MAX_RATIO = 100
"""The most a member may expand (declared size over compressed size) beyond :data:`RATIO_FREE_BYTES`:
deflate reaches about 1,000 on zeros, the bundled bag's storage file 15."""
RATIO_FREE_BYTES = 1 << 20
"""A member up to this size is never refused for its ratio (a small file of zeros is harmless)."""
MAX_ENTRY_BYTES = 4096
"""Central directory bytes per member at most (an entry is 46 bytes, its name and extra fields)."""
BLOCK = 1 << 20
"""Bytes unpacked at a time."""
_END = b"PK\x05\x06"
_END_SIZE = 22

Fail = Callable[[str], AssistlearnError]


def _end_record(data: bytes) -> tuple[int, int] | None:
    """``(members, central directory bytes)`` from a zip's end record, or None if there is none
    (``zipfile`` then says it is not a zip). A zip64 archive's counts read 0xFFFF / 0xFFFFFFFF,
    which are over every limit here: such an archive is refused."""
    at = data.rfind(_END, max(0, len(data) - _END_SIZE - 0xFFFF))
    if at < 0 or at + _END_SIZE > len(data):
        return None
    members, size = struct.unpack_from("<HI", data, at + 10)
    return members, size


def open_checked(data: bytes, fail: Fail, *, max_members: int | None = None,
                 ratio: bool = False) -> zipfile.ZipFile:
    """The zip archive in ``data``, refused by ``fail(problem)`` (see the module docstring) if it holds
    more than ``max_members`` members, declares more than the size limit unpacked, or (``ratio``) has
    a member that expands more than :data:`MAX_RATIO` times. Not a zip: ``zipfile.BadZipFile``."""
    end = _end_record(data)
    if end is not None and max_members is not None:
        members, directory = end
        if members > max_members:
            raise fail(f"holds {members} members, more than {max_members}")
        if directory > max_members * MAX_ENTRY_BYTES:
            raise fail(f"has a central directory of {directory:,} bytes, too large for {max_members} members")
    archive = zipfile.ZipFile(io.BytesIO(data))
    try:
        check_declared(archive.infolist(), fail, ratio=ratio)
    except BaseException:
        archive.close()
        raise
    return archive


def check_declared(infos: list[zipfile.ZipInfo], fail: Fail, *, ratio: bool = False) -> None:
    """Refuse members whose declared sizes add up to more than the limit, or (``ratio``) one that
    expands more than :data:`MAX_RATIO` times (past :data:`RATIO_FREE_BYTES`)."""
    limit = max_file_bytes()
    size = sum(info.file_size for info in infos)
    if size > limit:
        raise fail(f"unpacks to more than {limit / 2**20:g} MB ({size / 2**20:,.1f} MB by its members' declared "
                   f"sizes; the limit, set by {MAX_FILE_MB_VARIABLE})")
    for info in infos if ratio else ():
        if info.file_size > max(RATIO_FREE_BYTES, MAX_RATIO * info.compress_size):
            raise fail(f"member {info.filename!r} expands {info.file_size / max(info.compress_size, 1):,.0f} "
                       f"times ({info.compress_size:,} bytes to {info.file_size:,}), more than {MAX_RATIO}: "
                       "a zip bomb?")


def copy_member(archive: zipfile.ZipFile, info: zipfile.ZipInfo, out: BinaryIO, fail: Fail) -> int:
    """Unpack one member into ``out``, never more than its declared size: refused (``fail``) if it
    gives more or less, or its data is damaged (a CRC or compression error). Returns the bytes written."""
    written = 0
    with _unpacking(info, fail):
        member = archive.open(info)
    with member:
        while True:
            with _unpacking(info, fail):
                chunk = member.read(min(BLOCK, info.file_size - written + 1))
            if not chunk:
                break
            if written + len(chunk) > info.file_size:
                raise fail(f"member {info.filename!r} unpacks to more than the {info.file_size:,} bytes it declares")
            out.write(chunk)
            written += len(chunk)
    if written != info.file_size:
        raise fail(f"member {info.filename!r} unpacks to {written:,} bytes, not the {info.file_size:,} it declares")
    return written


@contextlib.contextmanager
def _unpacking(info: zipfile.ZipInfo, fail: Fail):
    """Turn zipfile's errors about a member's data into ``fail``: it stops a member at its declared
    size itself, and then finds the CRC wrong."""
    try:
        yield
    except (zipfile.BadZipFile, EOFError, NotImplementedError, zlib.error) as exc:
        raise fail(f"member {info.filename!r} is damaged ({type(exc).__name__}: {exc}), "
                   "or unpacks to another size than it declares") from None


def check_archive_expansion(data: bytes, *, file: str | Path | None, error: type[AssistlearnError]) -> None:
    """Refuse a zip archive (a skops model, an ``.npz`` policy) whose members would unpack to more
    than :func:`~assistlearn._files.max_file_bytes`: a 2 MB zip can hold gigabytes. Their loaders
    unpack each member through :mod:`zipfile`, which stops at its declared size. Not a zip: the
    caller's loader says so."""
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            infos = archive.infolist()
    except (zipfile.BadZipFile, ValueError, OSError):
        return
    check_declared(infos, lambda problem: error(f"archive too large unpacked: it {problem}", file=file))

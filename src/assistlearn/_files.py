"""Reading and writing the files of users and runs: size-limited reads, YAML loaded and validated
(:mod:`._schema`), private atomic writes, locks and the names of files, with one-line errors."""

from __future__ import annotations

import codecs
import contextlib
import errno
import fcntl
import hashlib
import json
import math
import os
import re
import secrets
import stat
import tempfile
import threading
import time
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from ._schema import validate
from ._syntax import MAX_YAML_BYTES, RefusedYAML, parse_yaml
from ._text import printable
from .errors import AssistlearnError, InUseError, TooLargeError, UsageError

MAX_FILE_MB_VARIABLE = "ASSISTLEARN_MAX_FILE_MB"
DEFAULT_MAX_FILE_MB = 512
"""The largest file assistlearn reads (MB), unless ``ASSISTLEARN_MAX_FILE_MB`` says otherwise."""


def max_file_bytes() -> int:
    """The size limit of every file a user gives (``ASSISTLEARN_MAX_FILE_MB``, default 512 MB)."""
    text = os.environ.get(MAX_FILE_MB_VARIABLE, "").strip()
    try:
        mb = float(text) if text else DEFAULT_MAX_FILE_MB
    except ValueError:
        mb = math.nan
    if not (math.isfinite(mb) and mb > 0):
        raise TooLargeError(f"{MAX_FILE_MB_VARIABLE} must be a positive number of megabytes, got {text[:20]!r}")
    return int(mb * 1024 * 1024)


def read_bytes(path: str | Path, *, error: type[AssistlearnError], limit: int | None = None,
               limit_note: str = f"set by {MAX_FILE_MB_VARIABLE}") -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes (:func:`max_file_bytes`), or ``error``.

    A device (``/dev/zero``, ``/dev/urandom``), a FIFO or a folder is refused before a
    byte is read: it is opened non-blocking (a FIFO without a writer would wait for
    ever) and checked with ``fstat``. At most ``limit + 1`` bytes are ever read, so a
    file that grows while it is read cannot exhaust memory either.
    """
    path = Path(path)
    limit = max_file_bytes() if limit is None else limit
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise error(f"cannot read file ({exc.strerror or exc})", file=path) from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise error("cannot read file: not a regular file (a device, FIFO or folder is never read)", file=path)
        if info.st_size > limit:
            raise error(f"file too large ({info.st_size / 2**20:.1f} MB; the limit is {limit / 2**20:g} MB, "
                        f"{limit_note})", file=path)
        os.set_blocking(fd, True)
        with os.fdopen(fd, "rb", closefd=False) as fh:
            # As much as the file holds: read(limit + 1) would allocate a buffer of the whole limit.
            data = fh.read(info.st_size + 1)
            if len(data) > info.st_size:  # it grew since fstat
                data += fh.read(limit + 1 - len(data))
    except OSError as exc:
        raise error(f"cannot read file ({exc.strerror or exc})", file=path) from None
    finally:
        os.close(fd)
    if len(data) > limit:
        raise error(f"file too large (more than the limit of {limit / 2**20:g} MB, {limit_note})", file=path)
    return data


def read_text(path: str | Path, *, error: type[AssistlearnError], encoding: str = "utf-8", **limits) -> str:
    """The text of a regular file within the size limit (see :func:`read_bytes`, which takes ``limits``),
    or ``error``."""
    return decode_text(read_bytes(path, error=error, **limits), path, error=error, encoding=encoding)


def decode_text(data: bytes, path: str | Path, *, error: type[AssistlearnError], encoding: str = "utf-8") -> str:
    """``data``, the bytes of the file ``path``, decoded, or ``error`` naming the first bad byte."""
    try:
        return data.decode(encoding)
    except UnicodeDecodeError as exc:
        # A byte order mark is optional: "utf-8-sig" is the codec's name, not the file's encoding; it
        # counts the bad byte after the mark, and the file's own offset is wanted.
        mark = len(codecs.BOM_UTF8) if encoding == "utf-8-sig" and data.startswith(codecs.BOM_UTF8) else 0
        raise error(f"not {encoding.removesuffix('-sig')} text (byte {exc.start + mark})", file=path) from None


_HELD = threading.local()
"""The locks each thread holds (``keys``): a thread of a server is refused a lock another thread holds."""


@contextlib.contextmanager
def exclusive_lock(path: str | Path, what: str, *, wait: bool = False):
    """Hold an exclusive lock on ``path`` (a folder, or a file created 0600) for the block; if another
    process holds it, wait (``wait``) or raise :class:`~assistlearn.errors.InUseError` at once.

    ``fcntl.flock`` locks die with their process, so a killed run never leaves a
    stale lock; the file itself stays (removing it would race with the next holder).
    A lock this thread already holds is held again at once (the command and the
    library function it calls may both take it); another thread of the process is
    refused it, or waits, as another process is (a ``flock`` belongs to each open file):
    a web server runs each live session in a thread of its own.
    """
    path = Path(path)
    private_folder(path.parent)
    key = str(path.resolve())
    held = _HELD.__dict__.setdefault("keys", set())
    if key in held:
        yield path
        return
    fd = os.open(path, os.O_RDONLY) if path.is_dir() else os.open(path, os.O_RDWR | os.O_CREAT, 0o600)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            raise InUseError(f"in use by another process: {what}; wait for it to end") from None
        held.add(key)
        try:
            yield path
        finally:
            held.discard(key)
    finally:
        os.close(fd)


SAFE_NAME = r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,99}$"
"""A name read from a file that may become part of a file name (a user's, a session's id):
letters, digits and ``_.-``, not starting with a dot, at most 100 characters. Never a path."""


def file_stem(name: str) -> str:
    """A file name made from ``name``, one path component that never leaves its folder.

    ``name`` itself when it is a :data:`SAFE_NAME`; otherwise its safe characters
    and a hash of the whole name, so two names never share a file.
    """
    if re.fullmatch(SAFE_NAME, name):
        return name
    kept = re.sub(r"[^A-Za-z0-9_.-]+", "_", name).lstrip("._-")[:60] or "name"
    return f"{kept}-{hashlib.sha256(name.encode('utf-8', 'surrogatepass')).hexdigest()[:10]}"


def recorded_path(path: str | Path, out: str | Path) -> str:
    """How a results file in the folder ``out`` names ``path``: relative to ``out``, so the folder
    can move and no absolute path (a home folder, a resident's name in it) is copied into it.

    A file shipped with assistlearn is named within the package (``assistlearn/users/...``);
    a database URL is kept, its password hidden.
    """
    text = str(path)
    if "://" in text:
        return re.sub(r"(://[^:/@]*):[^@/]*@", r"\1:***@", text)
    if isinstance(path, str) and os.sep not in text and not Path(text).suffix:
        return text  # a bundled name (user1, tea-making), not a path
    absolute = Path(os.path.abspath(path))
    package = Path(__file__).resolve().parent
    if absolute.resolve().is_relative_to(package):
        return (Path(package.name) / absolute.resolve().relative_to(package)).as_posix()
    return Path(os.path.relpath(absolute, os.path.abspath(out))).as_posix()


def read_yaml_text(path: str | Path, *, error: type[AssistlearnError]) -> str:
    """The text of a YAML file a user gives, within :data:`._syntax.MAX_YAML_BYTES` (or the lower
    :func:`max_file_bytes`), or ``error``."""
    if max_file_bytes() < MAX_YAML_BYTES:
        return read_text(path, error=error)
    return read_text(path, error=error, limit=MAX_YAML_BYTES, limit_note="for a YAML file")


def load_yaml(path: str | Path, schema: dict, *, error: type[AssistlearnError]) -> dict:
    """Load a YAML mapping from ``path`` and validate it against ``schema``."""
    path = Path(path)
    text = read_yaml_text(path, error=error)
    try:
        data = parse_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        if isinstance(exc, RefusedYAML):
            raise error(f"{exc.problem}{where}", file=path) from None
        # PyYAML's own words, as "expected a single document in the stream, but found another document"
        said = ", ".join(printable(str(x)) for x in (getattr(exc, "context", None), getattr(exc, "problem", None)) if x)
        said = said if len(said) <= 100 else said[:97] + "..."
        raise error(f"not valid YAML{where}" + (f" ({said})" if said else ""), file=path) from None
    if not isinstance(data, dict):
        raise error("expected a mapping at the top level", file=path)
    validate(data, schema, file=path, error=error)
    return data


def write_json(path: str | Path, data: Any) -> Path:
    """Write ``data`` as indented JSON to a private file (see :func:`write_private`): every JSON
    file assistlearn writes holds demonstrations, residents' states or what was learned from them."""
    return write_private(path, json.dumps(data, indent=2, sort_keys=False) + "\n")


PRIVATE_FOLDER = 0o700
"""Folders created for health data (demonstrations, residents' policies and logs): the owner's only."""


def _missing_folders(path: Path) -> list[Path]:
    """The folders to make for ``path`` to be one, deepest first; UsageError naming the folder if a
    file is there (or where a folder on the way goes), not a file that would have gone into it."""
    missing = []
    while not path.exists() and path != path.parent:
        missing.append(path)
        path = path.parent
    if not path.is_dir():
        raise UsageError(f"{path}: not a folder (a file is there)")
    return missing


def check_folder(path: str | Path) -> None:
    """UsageError if :func:`private_folder` could not make ``path`` a folder; nothing is created."""
    _missing_folders(Path(path))


def private_folder(path: str | Path) -> Path:
    """``path`` as a folder; each folder created on the way is :data:`PRIVATE_FOLDER` (0700).
    UsageError if a file is in the way (:func:`_missing_folders`)."""
    path = Path(path)
    missing = _missing_folders(path)
    for folder in reversed(missing):
        folder.mkdir(mode=PRIVATE_FOLDER, exist_ok=True)
    return path


SQLITE_MAGIC = b"SQLite format 3\x00"
"""The first 16 bytes of every SQLite 3 database file."""


def _is_database(path: Path) -> bool:
    """Whether ``path`` is a regular file that starts as an SQLite database does: ``repo export
    behaviors.db`` or ``demos simulate behaviors.db`` (the ``--db`` meant) replaced the repository."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError:
        return False
    try:
        return stat.S_ISREG(os.fstat(fd).st_mode) and os.read(fd, len(SQLITE_MAGIC)) == SQLITE_MAGIC
    except OSError:
        return False
    finally:
        os.close(fd)


@contextlib.contextmanager
def open_private(path: str | Path, mode: str = "wb"):
    """A new file ``path`` only its owner can read (0600), written atomically; its folders as :func:`private_folder`.

    The block writes to a temporary file beside ``path`` (``mkstemp`` creates it 0600)
    that replaces ``path`` when the block ends, so a crash leaves either the old file or
    the new one, never half of one; if the block raises, ``path`` is untouched. For
    every writer of health data: JSON, models, figures, the robot's replays.
    """
    path = Path(path)
    private_folder(path.parent)
    if path.is_dir():  # told now, by its name: os.replace would name the hidden temporary file
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(path))
    if path.exists() and not path.is_file():  # os.replace would put the output in place of the node itself
        raise UsageError("not a regular file (a device, a FIFO or a link to one), which no output of assistlearn "
                         "replaces: give a file name", file=path)
    if _is_database(path):
        raise UsageError("is a database (a repository?), which no output of assistlearn replaces: "
                         "give another file name", file=path)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:  # named by the file asked for, not by the hidden temporary one
        raise type(exc)(exc.errno, exc.strerror, str(path)) from None
    try:
        text = {"encoding": "utf-8", "newline": "\n"} if "b" not in mode else {}
        with os.fdopen(fd, mode, **text) as out:
            yield out
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def make_private(path: str | Path) -> Path:
    """Close a folder another library wrote (a ROS 2 bag) to all but its owner: 0700, its files 0600."""
    path = Path(path)
    for folder, _, files in os.walk(path):
        os.chmod(folder, PRIVATE_FOLDER)
        for name in files:
            os.chmod(Path(folder) / name, 0o600)
    return path


def write_private(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` with :func:`open_private` (0600, atomically); return the path."""
    with open_private(path, "w") as out:
        out.write(text)
    return Path(path)


def save_figure(figure, path: str | Path, *, dpi: int) -> Path:
    """Save a matplotlib ``figure`` as PNG to a private file (:func:`open_private`); return the path."""
    with open_private(path) as out:
        figure.savefig(out, dpi=dpi, format="png")
    return Path(path)


def create_unique(folder: str | Path, stem: str, suffix: str, text: str) -> Path:
    """A new file ``folder/stem-<UTC time>-<random>suffix`` holding ``text`` (0600), created
    exclusively: two processes, or a deleted earlier file, never give two writers one name."""
    private_folder(folder)
    folder = Path(folder)
    while True:
        name = f"{stem}-{time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())}-{secrets.token_hex(3)}{suffix}"
        try:
            fd = os.open(folder / name, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        except FileExistsError:
            continue
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as out:
            out.write(text)
        return folder / name


def bundled_names(package: str, folder: str) -> list[str]:
    """Names of the YAML files shipped in ``package/folder``, without the suffix."""
    root = resources.files(package) / folder
    return sorted(p.name[: -len(".yaml")] for p in root.iterdir() if p.name.endswith(".yaml"))


def resolve_data_file(
    name_or_path: str | Path, package: str, folder: str, kind: str, error: type[AssistlearnError]
) -> Path:
    """A YAML file path, or the bundled file of that name; ``error`` naming both otherwise."""
    path = Path(name_or_path)
    empty = not str(name_or_path).strip()  # Path("") is ".", a folder that exists
    if not empty and (path.suffix in {".yaml", ".yml"} or path.exists()):
        return path
    names = bundled_names(package, folder)
    if empty:
        raise error(f"an empty name is no {kind} file or bundled {kind} (bundled: {', '.join(names)})")
    if str(name_or_path) in names:
        return Path(str(resources.files(package) / folder / f"{name_or_path}.yaml"))
    raise error(f"no such {kind} file or bundled {kind} (bundled: {', '.join(names)})", file=str(name_or_path))

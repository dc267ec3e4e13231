"""A run's output folder: built in private, moved in whole, written by one run at a time.

``study``, ``personalize`` and ``compare-learners`` each write several files into one
folder (``--out``). A reader never sees two runs' files mixed, nor half a run:
:func:`staged_outputs` gives the run a private folder inside ``out``
(``.<kind>-*.tmp``, 0700) to write everything into, and moves its outputs into ``out``
only once all are written (``results.json`` and ``compare.json`` last). A run that
fails or is killed leaves the earlier outputs as they were; the next run on the
folder removes what it left. One run writes to a folder at a time: another is
refused with :class:`~assistlearn.errors.InUseError` (a ``flock`` that dies with its
process, so a killed run never leaves a stale lock).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ._files import exclusive_lock, private_folder

KINDS = ("study", "personalize", "compare")
"""The runs that stage their outputs; ``.<kind>-*.tmp`` in an output folder is one of theirs."""
SUFFIX = ".tmp"
COMPLETE = ".complete"
"""Marks a staged folder whose outputs are all written: from then on it is moved in, never removed."""
LAST = ("results.json", "compare.json")
"""Moved in last: a reader who finds the results finds every file they name."""


@contextlib.contextmanager
def staged_outputs(out: str | Path, kind: str) -> Iterator[Path]:
    """Hold ``out`` (created 0700) for one run of ``kind``; yield a private folder inside it to
    write the run's outputs into, moved into ``out`` when the block ends without an error.

    Raises
    ------
    InUseError
        If another run is writing ``out``.
    """
    if kind not in KINDS:
        raise ValueError(f"unknown kind of run {kind!r} (choose from {', '.join(KINDS)})")
    out = Path(out)
    made = _outermost_missing(out)
    private_folder(out)
    try:
        with exclusive_lock(out, f"another run is writing {out}"):
            recover(out)
            try:
                work = Path(tempfile.mkdtemp(prefix=f".{kind}-", suffix=SUFFIX, dir=out))
            except OSError as exc:  # named by the folder asked for, not by the hidden one inside it
                raise type(exc)(exc.errno, exc.strerror, str(out)) from None
            try:
                yield work
                _swap_in(work, out)
            finally:
                shutil.rmtree(work, ignore_errors=True)
    except BaseException:
        if made is not None:  # a run that failed leaves no folder it made either
            _remove_empty(out, made)
        raise


def _outermost_missing(path: Path) -> Path | None:
    """The outermost of ``path`` and its parents that does not exist yet (``None``: ``path`` exists)."""
    if path.exists():
        return None
    while not path.parent.exists() and path.parent != path:
        path = path.parent
    return path


def _remove_empty(path: Path, top: Path) -> None:
    """Remove ``path`` and its parents up to ``top`` while they are empty (another run may have
    put something in one meanwhile: that one and its parents stay)."""
    while True:
        try:
            path.rmdir()
        except OSError:
            return
        if path == top:
            return
        path = path.parent


def recover(out: str | Path) -> None:
    """Remove what killed runs left in ``out``; finish moving in the outputs of one that was
    complete. Only called with ``out`` locked, so no live run owns these folders."""
    out = Path(out)
    for kind in KINDS:
        for stale in out.glob(f".{kind}-*{SUFFIX}"):
            if not stale.is_dir():
                continue
            if (stale / COMPLETE).exists():
                _swap_in(stale, out)  # it was moving its complete outputs in: finish that
            shutil.rmtree(stale, ignore_errors=True)


def _swap_in(work: Path, out: Path) -> None:
    """Move every output of ``work`` into ``out`` (:data:`LAST` last), replacing the old.

    ``work/.complete`` marks the point after which a killed run is rolled forward by
    the next one: from there the moves are repeated until all are done.
    """
    (work / COMPLETE).touch()
    names = sorted((p.name for p in work.iterdir() if not p.name.startswith(".")), key=lambda n: (n in LAST, n))
    for name in names:
        target = out / name
        if (work / name).is_dir() and target.is_dir():  # a folder cannot be renamed over a full one
            os.replace(target, work / f".old-{name}")
        os.replace(work / name, target)

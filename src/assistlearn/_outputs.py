"""A run's output folder: built in private, moved in whole, written by one run at a time.

``study``, ``personalize`` and ``compare-learners`` each write several files into one
folder (``--out``). A reader never sees two runs' files mixed, nor half a run:
:func:`staged_outputs` gives the run a private folder inside ``out``
(``.<kind>-*.tmp``, 0700) to write everything into, and moves its outputs into ``out``
only once all are written (``results.json`` and ``compare.json`` last). A run that
fails or is killed leaves the earlier outputs as they were; the next run on the
folder removes what it left. A subfolder of outputs (``figures/``, ``models/``) that is
already there takes the run's files one by one: a file the user put there stays, and of
the files an earlier run moved in (listed in the subfolder's :data:`MANIFEST`) those
this run did not write are removed. A run replaces only what earlier runs moved in (what
the manifests list): a file of the user's at one of its outputs' names is refused before
anything moves (:func:`refuse_taken`), and before the run computes if it names
its outputs up front. One run writes to a folder at a time: another is
refused with :class:`~assistlearn.errors.InUseError` (a ``flock`` that dies with its
process, so a killed run never leaves a stale lock).
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path, PurePosixPath

from ._files import exclusive_lock, private_folder, read_text, write_json
from ._text import listing
from .errors import UsageError

KINDS = ("study", "personalize", "compare")
"""The runs that stage their outputs; ``.<kind>-*.tmp`` in an output folder is one of theirs."""
SUFFIX = ".tmp"
COMPLETE = ".complete"
"""Marks a staged folder whose outputs are all written: from then on it is moved in, never removed."""
RESULTS = "results.json"
"""The results of a ``study`` or a ``personalize`` run in its output folder."""
COMPARE_RESULTS = "compare.json"
"""The results of a ``compare-learners`` run in its output folder."""
LAST = (RESULTS, COMPARE_RESULTS)
"""Moved in last: a reader who finds the results finds every file they name."""
MANIFEST = ".outputs.json"
"""In each folder of outputs, the files (relative to it) that runs moved in, which a run may replace.
In a subfolder, the last run's: the next run removes those it does not write again, and only those
(the user's stay). In the output folder itself, every run's that is still there, none removed (a
``study``'s repository stays when a ``personalize`` writes beside it), and the files of a folder an
older version wrote before manifests, which runs replaced and never removed (:func:`_earlier`)."""


@contextlib.contextmanager
def staged_outputs(out: str | Path, kind: str, outputs: Iterable[str] = ()) -> Iterator[Path]:
    """Hold ``out`` (created 0700) for one run of ``kind``; yield a private folder inside it to
    write the run's outputs into, moved into ``out`` when the block ends without an error.

    ``outputs`` names the files (relative to ``out``) the run will write, as far as they are
    known before it computes: one in the way (:func:`refuse_taken`) is refused before the block
    runs, not after it. Every file the run wrote is checked again before any moves in.

    Raises
    ------
    InUseError
        If another run is writing ``out``.
    UsageError
        If one of ``outputs`` would replace a file or a folder no earlier run moved in.
    """
    if kind not in KINDS:
        raise ValueError(f"unknown kind of run {kind!r} (choose from {', '.join(KINDS)})")
    out = Path(out)
    made = _outermost_missing(out)
    private_folder(out)
    try:
        with exclusive_lock(out, f"another run is writing {out}"):
            recover(out)
            refuse_taken(out, outputs)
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
    """Move every output of ``work`` into ``out`` (:data:`LAST` last), replacing the old; a
    subfolder already in ``out`` takes the run's files one by one (:func:`_merge_in`).

    ``work/.complete`` marks the point after which a killed run is rolled forward by
    the next one: from there the moves are repeated until all are done. The manifests are
    written before it (a file of the user's in the way is refused then, when nothing has
    moved), so a run rolled forward still knows all its files; ``out``'s own moves in last.
    """
    if not (work / COMPLETE).exists():
        write_json(work / MANIFEST, _manifest(work, out))
        for folder in (p for p in work.iterdir() if p.is_dir() and not p.name.startswith(".")):
            write_json(folder / MANIFEST, sorted(_files_in(folder)))
        (work / COMPLETE).touch()
    names = sorted((p.name for p in work.iterdir() if not p.name.startswith(".")), key=lambda n: (n in LAST, n))
    for name in names:
        target = out / name
        if (work / name).is_dir() and target.is_dir():  # a folder cannot be renamed over a full one
            _merge_in(work / name, target)
        else:
            os.replace(work / name, target)
    if (work / MANIFEST).exists():  # a killed run of an older version wrote none; a rolled-forward one may be in
        os.replace(work / MANIFEST, out / MANIFEST)


def _manifest(work: Path, out: Path) -> list[str]:
    """``out``'s :data:`MANIFEST` once the outputs in ``work`` are in: the files at its top the
    earlier runs moved in and that are still there, and this run's (:func:`refuse_taken` first).
    """
    earlier = _earlier(out)
    folders = [p.name for p in work.iterdir() if p.is_dir() and not p.name.startswith(".")]
    top = {p.name for p in work.iterdir() if not p.is_dir() and not p.name.startswith(".")}
    below = {f"{folder}/{name}" for folder in folders for name in _files_in(work / folder)}
    refuse_taken(out, top | below, folders, earlier)
    kept = earlier[0]
    return sorted({name for name in kept - below if os.path.lexists(out / name)} | top)


def refuse_taken(out: str | Path, files: Iterable[str], folders: Iterable[str] = (),
                 earlier: tuple[set[str], set[str]] | None = None) -> None:
    """Refuse a run that would write ``files`` (relative to ``out``) if one would replace a file or a
    folder no earlier run moved in (:func:`_earlier`, or ``earlier`` as it gives them), or a file
    stands where one of its subfolders (those of ``files``, and ``folders``) goes.

    Raises
    ------
    UsageError
        Naming the first output in the way, and how many more.
    """
    out, files = Path(out), set(files)
    kept, last = earlier if earlier is not None else _earlier(out)
    folders = set(folders) | {PurePosixPath(name).parts[0] for name in files if len(PurePosixPath(name).parts) > 1}
    taken = [name for name in sorted(files)
             if os.path.lexists(out / name) and (name not in kept | last or (out / name).is_dir())]
    taken += [name for name in sorted(folders) if os.path.lexists(out / name) and not (out / name).is_dir()]
    if taken:
        also = f" (also {listing([str(out / name) for name in taken[1:]], 2)})" if len(taken) > 1 else ""
        raise UsageError(f"not among the outputs earlier runs wrote here (listed in {MANIFEST}), which this run "
                         f"would replace: move it away, or give another --out{also}", file=out / taken[0])


def _earlier(out: Path) -> tuple[set[str], set[str]]:
    """The files of ``out`` earlier runs moved in, relative to it: those ``out``'s :data:`MANIFEST`
    lists, and those its subfolders' list (the last run's there).

    A folder without a manifest of its own but with an earlier run's results (:data:`LAST`) is an
    older version's outputs: every file there is taken as its run's, as that version took them (a
    run replaced them, and removed none), but those a subfolder's manifest leaves out (the user's).
    """
    unlisted, last = set(), set()
    for entry in (p for p in out.iterdir() if not p.name.startswith(".")):
        if not entry.is_dir():
            unlisted.add(entry.name)
        elif (listed := _listed(entry)) is None:
            unlisted |= {f"{entry.name}/{name}" for name in _files_in(entry)}
        else:
            last |= {f"{entry.name}/{name}" for name in listed}
    kept = _listed(out)
    if kept is None:
        kept = unlisted if any(_a_runs_results(out / name) for name in LAST) else set()
    return kept, last


def _a_runs_results(path: Path) -> bool:
    """Whether ``path`` holds a run's results (:data:`LAST`): a JSON object with its run's ``config``, as
    every version wrote them. A file of the user's at that name (any other text, one too large to read,
    a FIFO) does not make the folder an older version's, whose files a run would replace."""
    if not path.is_file():
        return False
    try:
        results = json.loads(read_text(path, error=UsageError))
    except (UsageError, ValueError, RecursionError):
        return False
    return isinstance(results, dict) and isinstance(results.get("config"), dict)


def _listed(folder: Path) -> set[str] | None:
    """The names ``folder``'s :data:`MANIFEST` lists; ``None`` without one (one it cannot read lists none)."""
    manifest = folder / MANIFEST
    if not os.path.lexists(manifest):
        return None
    try:
        names = json.loads(read_text(manifest, error=UsageError))
    except (UsageError, ValueError):  # not ours to read (a FIFO, say: never opened to block)
        return set()
    return {name for name in names if isinstance(name, str)} if isinstance(names, list) else set()


def _files_in(folder: Path) -> set[str]:
    """The files under ``folder`` (but its :data:`MANIFEST`), relative to it."""
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")
            if not p.is_dir() and p.relative_to(folder).as_posix() != MANIFEST}


def _merge_in(source: Path, target: Path) -> None:
    """Move the run's files of ``source`` into the folder ``target`` one by one; then remove what the
    earlier run moved in (``target``'s :data:`MANIFEST`) and this one did not write; then the manifest.

    Repeated after a kill, it moves what is left: each step is a rename or a removal that is done
    or not. A folder of a killed run of an older version has no manifest: nothing is removed then.
    """
    manifest = source / MANIFEST
    written = set(json.loads(manifest.read_text(encoding="utf-8"))) if manifest.exists() else None
    for name in sorted(_files_in(source)):
        private_folder((target / name).parent)
        os.replace(source / name, target / name)
    if written is None:
        return
    for name in sorted((_listed(target) or set()) - written):
        if _within(target, name):
            (target / name).unlink(missing_ok=True)
    os.replace(manifest, target / MANIFEST)


def _within(folder: Path, name: str) -> bool:
    """Whether ``name`` from a manifest is a file inside ``folder`` (a manifest edited to name
    ``../x`` or a folder removes nothing)."""
    path = folder / name
    return (not Path(name).is_absolute() and ".." not in Path(name).parts and path.is_file()
            and not path.is_symlink())

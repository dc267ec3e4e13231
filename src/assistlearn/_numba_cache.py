"""Keep Numba's on-disk cache consistent across files.

Numba keys the cache of a compiled function by its own source file only; a
function that calls compiled functions of *other* files (the batched kernel calls
the agents' rules, which call the UCB score) would keep a stale copy of them
after those files change (an upgrade, an edit). :func:`drop_stale` removes the
cache of every compiled module together when any of their sources changed.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numba
from numba.core.caching import _CacheLocator

_ROOT = Path(__file__).parent
COMPILED = (
    "users/step.py", "agents/ucb.py", "agents/rules.py", "agents/blocks.py", "agents/evidence.py", "agents/_kernel.py",
)
"""The modules with cached ``@njit`` functions, in the order they call down."""


def _cache_dir(module: Path, root: str | None) -> Path:
    """Where Numba keeps ``module``'s compiled code: beside it (``root`` None), or under ``NUMBA_CACHE_DIR``.

    The second is Numba's own rule (its locator's subpath for the module's folder), asked, not restated.
    """
    if root is None:
        return module.parent / "__pycache__"
    return Path(root) / _CacheLocator.get_suitable_cache_subpath(str(module))


def drop_stale() -> None:
    """Delete the cached machine code of :data:`COMPILED` if their sources changed since it was written.

    Beside the sources, and under ``NUMBA_CACHE_DIR`` when it is set; each place keeps its own
    stamp, so a cache is judged by the sources it was written from.
    """
    digest = hashlib.sha256()
    for name in COMPILED:
        digest.update((_ROOT / name).read_bytes())
    for root in (None, *([numba.config.CACHE_DIR] if numba.config.CACHE_DIR else [])):
        _drop_stale_in(root, digest.hexdigest())


def _drop_stale_in(root: str | None, digest: str) -> None:
    stamp = _cache_dir(_ROOT / "agents" / "_kernel.py", root) / "numba-sources.sha256"
    try:
        if stamp.exists() and stamp.read_text() == digest:
            return
        for name in COMPILED:
            module = _ROOT / name
            for cached in _cache_dir(module, root).glob(f"{module.stem}.*.nb[ic]"):
                cached.unlink(missing_ok=True)
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # a read-only install: Numba then caches elsewhere, keyed the same way
        pass

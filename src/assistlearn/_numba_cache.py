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

_ROOT = Path(__file__).parent
COMPILED = (
    "users/step.py", "agents/ucb.py", "agents/rules.py", "agents/blocks.py", "agents/evidence.py", "agents/_kernel.py",
)
"""The modules with cached ``@njit`` functions, in the order they call down."""


def drop_stale() -> None:
    """Delete the cached machine code of :data:`COMPILED` if their sources changed since it was written."""
    digest = hashlib.sha256()
    for name in COMPILED:
        digest.update((_ROOT / name).read_bytes())
    stamp = _ROOT / "agents" / "__pycache__" / "numba-sources.sha256"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return
        for name in COMPILED:
            module = _ROOT / name
            for cached in (module.parent / "__pycache__").glob(f"{module.stem}.*.nb[ic]"):
                cached.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:  # a read-only install: Numba then caches elsewhere, keyed the same way
        pass

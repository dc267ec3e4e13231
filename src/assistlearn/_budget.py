"""What a command will need, checked before it starts: too much for this machine is refused
in one line naming the option to change, before any output is touched.

A count a user gives (``--episodes``, ``--runs``, ``--n``, ``--demonstrators``,
``--max-turns``) sizes what the command holds in memory or writes to disk; each
command estimates that from its options and calls :func:`check_memory` or
:func:`check_disk` first, instead of ending in a ``MemoryError`` after hours or
filling a disk.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from .errors import TooLargeError


def _gb(n: float) -> str:
    return f"{n / 2**30:,.1f} GB"


def check_memory(need: int, what: str, advice: str, *, file: str | Path | None = None, field: str | None = None) -> None:
    """Refuse ``what`` ("this study needs about ... for its records (...)") if ``need`` bytes are more
    than half this machine's memory; ``advice`` ("use fewer --episodes or --runs") ends the line,
    ``file`` and ``field`` name what in a user's file asks for that much.

    Raises
    ------
    TooLargeError
        Naming the memory needed and the machine's.
    """
    try:
        have = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError):
        return  # unknown: let the run try
    if need > have // 2:
        raise TooLargeError(f"{what.format(need=_gb(need))}, more than half this machine's {_gb(have)} of memory: {advice}",
                            file=file, field=field)


def check_disk(need: int, folder: str | Path, what: str, advice: str) -> None:
    """Refuse ``what`` if ``need`` bytes are more than the free space where ``folder`` is (or would be)."""
    place = Path(os.path.abspath(folder))
    while not place.exists() and place != place.parent:
        place = place.parent
    free = shutil.disk_usage(place).free
    if need > free:
        raise TooLargeError(f"{what.format(need=_gb(need))}, more than the {_gb(free)} free on {place}: {advice}")

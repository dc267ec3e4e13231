"""Memory measured the one way the tests measure it: tracemalloc's peak (NumPy reports its arrays
to it), never a clock or the resident set, which other tests' allocations move."""

from __future__ import annotations

import tracemalloc
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


def traced_peak(run: Callable[[], T]) -> tuple[T, int]:
    """What ``run()`` returns, and the most bytes allocated at once while it ran."""
    tracemalloc.start()
    try:
        result = run()
        return result, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()

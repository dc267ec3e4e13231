"""The learners a user may choose, by name: light to import (no Numba, no NumPy), so that the
command line checks ``--learner`` as it parses, before any learner is loaded.

:mod:`.learners` maps each name to its config.
"""

from __future__ import annotations

DEFAULT_LEARNER = "pooled"
LEARNER_NAMES = ("pooled", "shared", "paper")
"""Learners a user may choose (``limit`` needs the simulator's ground truth)."""

"""The names of the experiments' methods and the information limit, in one light module.

The command line's help reads these without importing the experiments (Numba,
matplotlib); the experiments write them into their results.
"""

from __future__ import annotations

ORACLE_RL = "oracle_rl"
"""LfD+RL with the activity's ground truth as proposer (an oracle, not learning from demonstration)."""
LFD_RL = "lfd_rl"
"""LfD+RL: the candidates a CART trained on demonstrations proposes."""
RL_ONLY = "rl_only"
"""Every labeled behavior is a candidate."""

LIMIT = "limit"
"""The learner of the information limit (:data:`LIMIT_METHOD`)."""

LIMIT_METHOD = (
    "The information limit ('limit') runs beside the chosen learners: what a learner that knows the user's "
    "preference structure but not the labels needs. It is the pooled learner told, from the simulator, which "
    "states share preferred labels (the user's preference groups, in each phase: its one grouping, with each "
    "state's own evidence on top as in the pooled learner) and the episodes at which a "
    "drifting user changes (it then forgets what it learned), but not which labels the user prefers: it "
    "still has to find them by trying. A learner without that knowledge cannot be expected to do better."
)
"""What the ``limit`` learner is (in the command's help and in compare.json)."""

"""The learners by name, and loading any learner's saved policy.

``paper``: the paper's Q-learning with UCB. ``shared``: the same, with the labels
that helped shared across states (session 2's learner). ``pooled``: pooled
Bayesian evidence with change detection, the default. ``limit``: the pooled
learner told the user's preference structure (which states share preferred
labels) and when the user changes, but not the labels: the information limit
a learner without that knowledge is measured against.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import BinaryIO, Union

from .._archives import check_archive_expansion
from .._files import read_bytes
from ..errors import ModelFileError
from .base import TabularAgent, _read
from .candidates import CandidateSpec
from .names import DEFAULT_LEARNER, LEARNER_NAMES  # noqa: F401  (re-exported: the learners by name)
from .pooled import PooledConfig, PooledLearner
from .qlearning import QLearningConfig, QLearningUCB, shared_labels_config

LearnerConfig = Union[QLearningConfig, PooledConfig]



def learner_config(name: str) -> LearnerConfig:
    """The config of a learner by name; ``ValueError`` naming the choices."""
    configs = {
        "paper": QLearningConfig,
        "shared": shared_labels_config,
        "pooled": PooledConfig,
        "limit": lambda: PooledConfig(levels=("given",), forget_on_change=True),
    }
    if name not in configs:
        raise ValueError(f"unknown learner {name!r} (choose from {', '.join(configs)})")
    return configs[name]()


def learner_name(config: LearnerConfig) -> str:
    """The name of a config made by :func:`learner_config` (``custom`` for any other)."""
    for name in ("paper", "shared", "pooled", "limit"):
        if learner_config(name) == config:
            return name
    return "custom"


def make_agent(spec: CandidateSpec, config: LearnerConfig, seed: int | None = None, groups=None) -> TabularAgent:
    """A new agent of the learner ``config`` describes."""
    if isinstance(config, PooledConfig):
        return PooledLearner(spec, config, seed, groups)
    return QLearningUCB(spec, config, seed)


def load_agent(file: str | Path | BinaryIO, source: str | Path | None = None) -> TabularAgent:
    """Load any learner's saved policy (a path or a binary file object): the file's format names its learner."""
    if isinstance(file, (str, Path)):
        source = file if source is None else source
        if not Path(file).exists():
            raise ModelFileError("no such file", file=source)
        data = read_bytes(file, error=ModelFileError)  # regular files only, size-limited
    else:
        data = file.read()
    check_archive_expansion(data, file=source, error=ModelFileError)
    try:
        fmt = _read(io.BytesIO(data))[1].get("format")
    except Exception:  # noqa: BLE001  the loader below names what is wrong
        fmt = None
    cls = PooledLearner if fmt == PooledLearner.FORMAT else QLearningUCB
    return cls.load(io.BytesIO(data), source)

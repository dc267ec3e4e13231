"""Robot backends: ``console`` (a log), ``audio`` (espeak-ng WAVs), ``sim`` (an animated GIF),
``rosbag`` (a ROS 2 bag of standard messages), made by name with :func:`make_robot`.

Each backend is imported only when it is asked for, so that the ``rosbag`` one's
``rosbags`` dependency is needed only by those who use it.
"""

from __future__ import annotations

from importlib import import_module
from pathlib import Path
from typing import Any

from ...errors import MissingExtraError, UsageError
from ..interface import Robot

BACKENDS = {
    "console": ("console", "ConsoleRobot"),
    "audio": ("audio", "AudioRobot"),
    "sim": ("sim", "SimRobot"),
    "rosbag": ("rosbag", "RosbagRobot"),
}
"""Backend name -> (module, class)."""


OUTPUTS = {"sim": ("path", ".gif"), "rosbag": ("path", "-bag"), "audio": ("out_dir", "-audio")}
"""Backend name -> (the option naming its output, the suffix of its default output); the console has none."""


def output_options(robot: str, stem: Path, out: Path | None = None) -> dict[str, Path]:
    """The output option of backend ``robot``: ``out`` if given, else ``STEM.gif`` (sim),
    ``STEM-bag`` (rosbag) or ``STEM-audio`` (audio); none for the console."""
    if robot not in OUTPUTS:
        return {}
    key, suffix = OUTPUTS[robot]
    return {key: out or stem.with_name(stem.name + suffix)}


def backend_class(name: str) -> type[Robot]:
    """The class of the backend called ``name``."""
    if name not in BACKENDS:
        raise UsageError(f"unknown robot backend {name!r} (choose from {', '.join(BACKENDS)})")
    module, cls = BACKENDS[name]
    try:
        loaded = import_module(f"{__name__}.{module}")
    except ModuleNotFoundError as exc:
        if exc.name is None or exc.name.split(".")[0] == "assistlearn":
            raise  # a missing module of our own is a bug, not an install to fix
        raise MissingExtraError(exc.name.split(".")[0], None, f"the {name} robot backend") from exc
    return getattr(loaded, cls)


def make_robot(name: str, **options: Any) -> Robot:
    """A robot of backend ``name``, built with ``options``.

    ``"console"``: ``stream``, ``timestamps``, ``width``; ``"audio"``: ``out_dir``, ``voice``,
    ``play``; ``"sim"``: ``path``, ``rate_hz``, ``linger``; ``"rosbag"``: ``path``,
    ``distro``, ``storage``, ``namespace``, ``start_time_ns``. All take
    ``max_velocity``, ``smooth_window`` and ``words_per_minute``.

    Examples
    --------
    >>> robot = make_robot("console")
    >>> robot.say("Can you fill the kettle?")
    [say] Can you fill the kettle?
    """
    return backend_class(name)(**options)


def __getattr__(attr: str) -> Any:
    for name, (_, cls) in BACKENDS.items():
        if attr == cls:
            return backend_class(name)
    raise AttributeError(f"module {__name__!r} has no attribute {attr!r}")


__all__ = ["BACKENDS", "OUTPUTS", "backend_class", "make_robot", "output_options"]

"""Populations of simulated users, drawn from documented distributions.

``generate_profiles(activity, kind, n, seed)`` draws ``n`` user profiles of one
kind; ``write_population`` writes them as ``<kind>-<NN>.yaml`` files in the profile
format (``users generate`` on the command line). Pure functions of their
arguments: one ``numpy.random.Generator``, seeded with ``[seed, crc32(kind)]`` (so
that two kinds drawn with the same seed are independent), draws the users one
after the other; the same arguments give the same files, byte for byte, and user
``i`` does not depend on ``n`` (but for the width of the number in its name).

Every user (drawn in this order)
    ``seed`` (of the model's noise) uniform in ``0 .. 2**31 - 1``; ``noise`` uniform
    in [0.05, 0.3]; ``persistence`` uniform in [0.3, 0.7]; ``lapse`` (over distracted,
    memory_lapse, misjudgment, apathetic) from Dirichlet(2, 2, 2, 2). Numbers are
    rounded to 4 decimals (the lapse so that it still sums to 1); ``compliance`` is
    1.0 (experiments set it). A *pair* is a (speech, movement) label pair, one of 9.

``global``
    One pair for every state, uniform over the 9 (the paper's users).
``by-functioning``
    The 5 functioning states split into ``g`` groups, ``g`` uniform in {2, 3}, the
    split uniform over the partitions into ``g`` non-empty groups; the groups get
    distinct pairs, uniform over the ordered choices. ``preferred`` is the focused
    group's pair, each other group an override ``when: {functioning: [...]}``.
``by-step``
    The activity's steps split into ``g`` contiguous segments, ``g`` uniform in
    {2, 3, 4} (at most the number of steps), the ``g - 1`` cut points uniform
    without replacement among the gaps between steps. The first segment's pair is
    uniform over the 9 and ``preferred``; each next segment's is uniform over the 8
    that differ from the segment before, an override ``when: {step: [...]}``.
``graded``
    A ``global`` pair and ``partial_success`` with ``speech_only`` and
    ``movement_only`` each uniform in [0.2, 0.7].
``drifting``
    A ``global`` user, or with probability 1/2 a ``by-functioning`` one, with 1 or 2
    (uniform) ``drift`` entries. The first from an episode uniform in 30 .. 70, the
    second 30 .. 70 (uniform) episodes after the first. Each entry changes
    ``preferred`` to a pair uniform over the 8 others; a by-functioning user's entry
    also draws new distinct pairs for the other groups (same groups) as ``overrides``.
``mixed``
    ``by-step`` segments and a ``by-functioning`` partition at once: in each segment
    the groups get distinct pairs (the focused group's differs from the previous
    segment's), an override ``when: {step: [...], functioning: [...]}`` for every
    (segment, group) but the first segment's focused group (``preferred``). With
    probability 1/2 ``partial_success`` as ``graded``; with probability 1/3 drift as
    ``drifting``, each entry redrawing every pair (same segments and groups).
"""

from __future__ import annotations

import zlib
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .._budget import check_disk
from .._files import write_private
from .._syntax import QuotingDumper
from ..activities import Activity
from ..errors import ActivityError, UsageError
from ..states import N_LABELS, FunctioningState, label_pair

KINDS = ("global", "by-functioning", "by-step", "graded", "drifting", "mixed")
"""The kinds of users :func:`generate_profiles` draws (see the module docstring)."""

BUNDLED_SEED = 2026
"""Seed of the bundled population (10 users of each kind doing tea-making)."""
BUNDLED_USERS_PER_KIND = 10

DIGITS = 4
_LAPSE_STATES = FunctioningState.names()[1:]


def bundled_population() -> Path:
    """The folder of the benchmark population shipped with assistlearn (``<kind>-<NN>.yaml``)."""
    return Path(str(resources.files(__package__) / "population"))


def _round(x: float) -> float:
    return round(float(x), DIGITS)


def _lapse(rng: np.random.Generator) -> dict[str, float]:
    """A Dirichlet(2, 2, 2, 2) draw in units of 10**-DIGITS that still sum to one (largest remainder)."""
    scale = 10**DIGITS
    p = rng.dirichlet(np.full(len(_LAPSE_STATES), 2.0)) * scale
    units = np.floor(p).astype(int)
    short = scale - int(units.sum())
    units[np.argsort(-(p - units), kind="stable")[:short]] += 1
    return {f: int(u) / scale for f, u in zip(_LAPSE_STATES, units)}


def _pair(index: int) -> dict[str, str]:
    speech, movement = label_pair(int(index))
    return {"speech": speech.value, "movement": movement.value}


def _other_pair(rng: np.random.Generator, previous: int | None) -> int:
    """Uniform over the 9 pairs, or over the 8 that differ from ``previous``."""
    if previous is None:
        return int(rng.integers(N_LABELS))
    return int(rng.choice([p for p in range(N_LABELS) if p != previous]))


def _distinct_pairs(rng: np.random.Generator, g: int, avoid_first: int | None = None) -> list[int]:
    """``g`` distinct pairs, uniform over the ordered choices (the first not ``avoid_first``)."""
    first = _other_pair(rng, avoid_first)
    rest = rng.choice([p for p in range(N_LABELS) if p != first], size=g - 1, replace=False)
    return [first, *(int(p) for p in rest)]


def _partition(rng: np.random.Generator) -> list[list[str]]:
    """The functioning states in 2 or 3 non-empty groups, in order of first appearance (focused first)."""
    names = FunctioningState.names()
    g = int(rng.integers(2, 4))
    while True:  # rejection: uniform over the onto assignments, so over the partitions into g groups
        groups = rng.integers(g, size=len(names))
        if len(set(groups.tolist())) == g:
            break
    order = list(dict.fromkeys(groups.tolist()))
    return [[f for f, grp in zip(names, groups) if grp == o] for o in order]


def _segments(rng: np.random.Generator, activity: Activity) -> list[list[str]]:
    """The activity's steps in 2 to 4 contiguous segments."""
    steps = list(activity.step_ids)
    if len(steps) < 2:
        raise ActivityError(f"activity {activity.name!r} has one step: users of kind by-step or mixed, whose "
                            "preferences differ along the steps, cannot be drawn for it", file=activity.source,
                            field="steps")
    g = int(rng.integers(2, min(4, len(steps)) + 1))
    cuts = np.sort(rng.choice(np.arange(1, len(steps)), size=g - 1, replace=False))
    return [steps[a:b] for a, b in zip([0, *cuts.tolist()], [*cuts.tolist(), len(steps)])]


def _override(pair: int, **when: list[str]) -> dict[str, Any]:
    return {"when": dict(when), "preferred": _pair(pair)}


def _drift_episodes(rng: np.random.Generator) -> list[int]:
    episodes = [int(rng.integers(30, 71))]
    if rng.integers(1, 3) == 2:
        episodes.append(episodes[0] + int(rng.integers(30, 71)))
    return episodes


def _drift(rng: np.random.Generator, preferences: Callable[[int | None], dict[str, Any]], base: int) -> list[dict]:
    """Drift entries; ``preferences(previous)`` draws new preferences whose pair is not ``previous``."""
    entries, previous = [], base
    for episode in _drift_episodes(rng):
        prefs = preferences(previous)
        previous = prefs.pop("_pair")
        entries.append({"from_episode": episode, **prefs})
    return entries


def _global(rng: np.random.Generator, avoid: int | None = None) -> dict[str, Any]:
    pair = _other_pair(rng, avoid)
    return {"_pair": pair, "preferred": _pair(pair)}


def _by_functioning(rng: np.random.Generator, groups: list[list[str]], avoid: int | None = None) -> dict[str, Any]:
    pairs = _distinct_pairs(rng, len(groups), avoid)
    overrides = [_override(p, functioning=grp) for p, grp in zip(pairs[1:], groups[1:])]
    return {"_pair": pairs[0], "preferred": _pair(pairs[0]), "overrides": overrides}


def _by_step(rng: np.random.Generator, segments: list[list[str]]) -> dict[str, Any]:
    pairs: list[int] = []
    for _ in segments:
        pairs.append(_other_pair(rng, pairs[-1] if pairs else None))
    overrides = [_override(p, step=seg) for p, seg in zip(pairs[1:], segments[1:])]
    return {"_pair": pairs[0], "preferred": _pair(pairs[0]), "overrides": overrides}


def _mixed(rng: np.random.Generator, segments: list[list[str]], groups: list[list[str]], avoid: int | None = None) -> dict:
    overrides, first = [], None
    for i, seg in enumerate(segments):
        pairs = _distinct_pairs(rng, len(groups), avoid)
        avoid = pairs[0]  # the next segment's focused group differs
        first = pairs[0] if i == 0 else first
        overrides += [_override(p, step=seg, functioning=grp) for j, (p, grp) in enumerate(zip(pairs, groups)) if i or j]
    return {"_pair": first, "preferred": _pair(first), "overrides": overrides}


def _partial(rng: np.random.Generator) -> dict[str, float]:
    return {"speech_only": _round(rng.uniform(0.2, 0.7)), "movement_only": _round(rng.uniform(0.2, 0.7))}


def _structure(rng: np.random.Generator, activity: Activity, kind: str) -> dict[str, Any]:
    """The kind's preferences: ``preferred`` and, as the kind has them, overrides, partial success, drift."""
    if kind == "global":
        return _global(rng)
    if kind == "by-functioning":
        return _by_functioning(rng, _partition(rng))
    if kind == "by-step":
        return _by_step(rng, _segments(rng, activity))
    if kind == "graded":
        return {**_global(rng), "partial_success": _partial(rng)}
    if kind == "drifting":
        if rng.random() < 0.5:
            groups = _partition(rng)
            out = _by_functioning(rng, groups)
            return {**out, "drift": _drift(rng, lambda prev: _by_functioning(rng, groups, prev), out["_pair"])}
        out = _global(rng)
        return {**out, "drift": _drift(rng, lambda prev: _global(rng, prev), out["_pair"])}
    if kind == "mixed":
        segments, groups = _segments(rng, activity), _partition(rng)
        out = _mixed(rng, segments, groups)
        if rng.random() < 0.5:
            out["partial_success"] = _partial(rng)
        if rng.random() < 1 / 3:
            out["drift"] = _drift(rng, lambda prev: _mixed(rng, segments, groups, prev), out["_pair"])
        return out
    raise UsageError(f"unknown kind of user {kind!r} (choose from {', '.join(KINDS)})")


def user_name(kind: str, i: int, n: int) -> str:
    """``<kind>-<NN>``: user ``i`` (1-based) of ``n``, numbered with at least two digits."""
    return f"{kind}-{i:0{max(2, len(str(n)))}d}"


def generate_profiles(activity: Activity, kind: str, n: int, seed: int) -> list[dict[str, Any]]:
    """``n`` user profiles of ``kind`` for ``activity``, as mappings in the profile file format.

    Raises
    ------
    ValueError
        For an unknown kind, ``n < 1`` or a negative seed.
    """
    if kind not in KINDS:
        raise UsageError(f"unknown kind of user {kind!r} (choose from {', '.join(KINDS)})")
    if n < 1:
        raise ValueError(f"n must be at least 1, got {n}")
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    rng = np.random.default_rng([seed, zlib.crc32(kind.encode())])
    profiles = []
    for i in range(1, n + 1):
        common = {
            "seed": int(rng.integers(2**31)),
            "noise": _round(rng.uniform(0.05, 0.3)),
            "persistence": _round(rng.uniform(0.3, 0.7)),
            "lapse": _lapse(rng),
        }
        structure = _structure(rng, activity, kind)
        structure.pop("_pair")
        name = user_name(kind, i, n)
        profiles.append({
            "name": name,
            "kind": kind,
            "description": f"User {i} drawn by assistlearn users generate --kind {kind} --seed {seed} "
                           f"--activity {_activity_option(activity)}",
            **structure,
            "compliance": 1.0,
            **common,
        })  # fmt: skip
    return profiles


def profile_yaml(profile: dict[str, Any]) -> str:
    """A profile mapping as YAML text (keys in their order, short lists inline)."""
    return yaml.dump(profile, Dumper=QuotingDumper, sort_keys=False, default_flow_style=None, width=120, allow_unicode=True)


PROFILE_BYTES = 4096
"""Disk one profile file takes (a block; the files are 1-2 KB)."""


def _activity_option(activity: Activity) -> str:
    """How ``--activity`` names ``activity`` in a description: a bundled one by its name, a file by the
    file's name (not its folders, which may hold a home folder's name)."""
    from ..activities import activity_path, bundled_activities

    if activity.name in bundled_activities() and Path(activity.source) == activity_path(activity.name):
        return activity.name
    return Path(activity.source).name


def write_population(out: str | Path, activity: Activity, kind: str, n: int, seed: int) -> list[Path]:
    """Write :func:`generate_profiles`'s users to ``out/<name>.yaml``; return the paths.

    A file of that name already there is replaced only if it holds the profile drawn now (the same
    command run again); one that differs (edited by hand) is refused before anything is written.
    """
    check_disk(n * PROFILE_BYTES, out, f"{n} profiles need about {{need}}", "use a smaller --n")
    texts = {Path(out) / f"{p['name']}.yaml": profile_yaml(p) for p in generate_profiles(activity, kind, n, seed)}
    for path, text in texts.items():
        if path.is_file() and path.read_text(encoding="utf-8", errors="replace") != text:
            raise UsageError(f"{path}: already there and not the profile drawn now (edited?): it is kept; "
                             "remove it, or give another --out")
    return [write_private(path, text) for path, text in texts.items()]

"""User profiles: the parameters from which a user's cognitive model is built.

A profile is a YAML file (see ``profiles/user1.yaml``). Everything but ``name``
and ``preferred`` has a documented default, so the six paper users differ only
where the paper says they do (preferred labels) plus their own ``seed`` for the
noise that makes each model unique.

A profile may also *drift*: each ``drift`` entry changes the preferred labels,
the overrides or the compliance from one of the user's episodes on (counted from
0 over every episode the user has had). The entries apply cumulatively, in order;
:meth:`Profile.phases` gives the profile of each phase (docs/users.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from .._files import bundled_names, load_yaml, resolve_data_file
from ..activities.model import matches
from ..errors import ProfileError
from ..states import FunctioningState, MovementLabel, SpeechLabel
from .schema import PROFILE_SCHEMA

DEFAULT_LAPSE = {"distracted": 0.35, "memory_lapse": 0.3, "misjudgment": 0.2, "apathetic": 0.15}
"""Where an unhelped user's functioning goes (the undesirable states)."""

DEFAULT_ACTIVITY_RESPONSE = {
    # Completing a step needs focus. Each undesirable functioning state has the
    # activity state the paper's scenarios pair it with (Table 1): a distracted
    # user idles, a forgetful one idles or repeats a step, a misjudging one does a
    # step incorrectly, an apathetic one declines to go on.
    "focused": {"completed": 1.0},
    "distracted": {"idle": 1.0},
    "memory_lapse": {"idle": 0.5, "repeating": 0.5},
    "misjudgment": {"incorrect": 1.0},
    "apathetic": {"declining": 1.0},
}
"""Base rows of ``T_ac``: P(s'_ac | s'_fnc) before persistence and noise."""

SUM_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Override:
    """Preferred labels that differ in some states (e.g. suggestive when asked about milk)."""

    steps: tuple[str, ...]
    functioning: tuple[FunctioningState, ...]
    speech: SpeechLabel | None
    movement: MovementLabel | None
    origin: str | None = field(default=None, compare=False)
    """Where the override is in its file (``overrides.0``, ``drift.1.overrides.0``), for errors."""


@dataclass(frozen=True)
class DriftEntry:
    """A change of the user from one of their episodes on (an entry of a profile's ``drift``).

    Attributes
    ----------
    from_episode
        The user's first episode (0-based, counting every episode the user has had)
        with the change.
    preferred_speech, preferred_movement
        The new preferred labels; ``None`` keeps the one before.
    overrides
        The new overrides (replacing all of them); ``None`` keeps those before.
    compliance
        The new compliance; ``None`` keeps the one before.
    """

    from_episode: int
    preferred_speech: SpeechLabel | None = None
    preferred_movement: MovementLabel | None = None
    overrides: tuple[Override, ...] | None = None
    compliance: float | None = None

    def __post_init__(self) -> None:
        if isinstance(self.from_episode, bool) or not isinstance(self.from_episode, int) or self.from_episode < 0:
            raise ValueError(f"from_episode must be an integer >= 0, got {self.from_episode!r}")
        if self.compliance is not None and not (math.isfinite(self.compliance) and 0.0 <= self.compliance <= 1.0):
            raise ValueError(f"compliance must be in [0, 1], got {self.compliance}")
        if (self.preferred_speech, self.preferred_movement, self.overrides, self.compliance) == (None,) * 4:
            raise ValueError("a drift entry changes at least one of preferred, overrides, compliance")

    def apply(self, profile: Profile) -> Profile:
        """``profile`` as this entry changes it (without drift of its own)."""
        return replace(
            profile,
            preferred_speech=self.preferred_speech or profile.preferred_speech,
            preferred_movement=self.preferred_movement or profile.preferred_movement,
            overrides=profile.overrides if self.overrides is None else self.overrides,
            compliance=profile.compliance if self.compliance is None else self.compliance,
            drift=(),
        )


@dataclass(frozen=True)
class Profile:
    """A user's cognitive profile.

    Attributes
    ----------
    preferred_speech, preferred_movement
        The labels with which the appropriate behavior helps this user.
    compliance
        P(the user follows the appropriate behavior shown with the preferred labels).
        The paper's two cases are 1.0 and 0.9.
    partial_success
        Factor on ``compliance`` when only the speech (``speech_only``) or only the
        movement label (``movement_only``) matches the preference.
    lapse
        Where the functioning state goes when the user is not helped.
    persistence
        P(an undesirable functioning state persists when the user is not helped),
        mixed with ``lapse``.
    activity_response
        Base ``T_ac`` rows: P(s'_ac | s'_fnc).
    activity_persistence
        Weight on keeping the previous activity state while still not focused.
    noise
        Strength of the seeded random perturbation of the undesirable outcomes
        (the unpredictability of dementia); it never changes the probability of the
        desirable outcome, so a compliant user's optimum stays exact.
    seed
        Seed of that perturbation: the same profile always gives the same tables.
    declines
        P(the user declines an optional step when it comes up), by step id.
    overrides
        Preferences that differ by state; the first matching override wins.
    kind
        A free label of the kind of user (``by-step``, ...), by which reports group users.
    drift
        How the user changes over their episodes, in order of ``from_episode``
        (strictly increasing); see :meth:`phases`.
    compliance_origin
        The field of the profile's file that set ``compliance``: ``compliance``, or in a later
        phase (:meth:`phases`) the drift entry's, ``drift.J.compliance``; errors name it.
    """

    name: str
    preferred_speech: SpeechLabel
    preferred_movement: MovementLabel
    description: str = ""
    compliance: float = 1.0
    partial_success: dict[str, float] = field(default_factory=lambda: {"speech_only": 0.0, "movement_only": 0.0})
    lapse: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_LAPSE))
    persistence: float = 0.5
    activity_response: dict[str, dict[str, float]] = field(
        default_factory=lambda: {k: dict(v) for k, v in DEFAULT_ACTIVITY_RESPONSE.items()}
    )
    activity_persistence: float = 0.0
    noise: float = 0.1
    seed: int = 0
    declines: dict[str, float] = field(default_factory=dict)
    overrides: tuple[Override, ...] = ()
    kind: str | None = None
    drift: tuple[DriftEntry, ...] = ()
    source: str | None = field(default=None, compare=False)
    compliance_origin: str = field(default="compliance", compare=False)

    def __post_init__(self) -> None:
        episodes = [d.from_episode for d in self.drift]
        if any(b <= a for a, b in zip(episodes, episodes[1:])):
            raise ValueError(f"drift from_episode values must be strictly increasing, got {episodes}")

    def with_compliance(self, compliance: float) -> Profile:
        if not (math.isfinite(compliance) and 0.0 <= compliance <= 1.0):
            raise ValueError(f"compliance must be in [0, 1], got {compliance}")
        return replace(self, compliance=float(compliance))

    def phases(self) -> tuple[tuple[int, Profile], ...]:
        """``((0, base), (N1, profile after entry 1), ...)``: the profile from each episode on.

        Each phase's profile has no drift; without drift this is ``((0, self),)``.
        An entry at episode 0 shadows the base (in an episode, the last phase whose
        ``from_episode`` is at most it applies).
        """
        current = replace(self, drift=())
        phases = [(0, current)]
        for j, entry in enumerate(self.drift):
            current = entry.apply(current)
            if entry.compliance is not None:
                current = replace(current, compliance_origin=f"drift.{j}.compliance")
            phases.append((entry.from_episode, current))
        return tuple(phases)

    def preferred_for(self, step: str, functioning: FunctioningState) -> tuple[SpeechLabel, MovementLabel]:
        """The preferred (speech, movement) labels in a state."""
        for o in self.overrides:
            if matches(o, step, functioning):
                return o.speech or self.preferred_speech, o.movement or self.preferred_movement
        return self.preferred_speech, self.preferred_movement


def bundled_profiles() -> list[str]:
    """Names of the user profiles shipped with assistlearn (the paper's six users)."""
    return bundled_names(__package__, "profiles")


def profile_path(name_or_path: str | Path) -> Path:
    """Resolve a bundled user name or a profile file to a path."""
    return resolve_data_file(name_or_path, __package__, "profiles", "user profile", ProfileError)


def resolve_users(spec: str) -> list[str | Path]:
    """The users of a comma-separated list: bundled profile names, profile files, or folders.

    A folder gives its ``*.yaml`` files, sorted by name. Bundled names stay names
    (``"user1"``), files and folders' files are paths.

    Raises
    ------
    ProfileError
        For an empty item, a folder without profiles, or an item that is neither a
        file, a folder nor a bundled profile.
    """
    users: list[str | Path] = []
    for item in (part.strip() for part in spec.split(",")):
        path = Path(item)
        if not item:
            raise ProfileError(f"empty item in the list of users {spec!r}")
        if path.is_dir():
            files = sorted(path.glob("*.yaml"))
            if not files:
                raise ProfileError("folder holds no user profiles (*.yaml)", file=item)
            users.extend(files)
        elif path.is_file():
            users.append(path)
        elif item in bundled_profiles():
            users.append(item)
        else:
            raise ProfileError(
                f"no such user profile file, folder or bundled user profile (bundled: {', '.join(bundled_profiles())})",
                file=item,
            )
    return users


def _check_distribution(dist: dict[str, float], file: Path, field_name: str) -> None:
    total = math.fsum(dist.values())
    if abs(total - 1.0) > SUM_TOLERANCE:
        raise ProfileError(f"probabilities sum to {total:.6g}, not 1", file=file, field=field_name)


def load_profile(name_or_path: str | Path | Profile) -> Profile:
    """Load and check a user profile (a bundled name such as ``"user1"`` or a YAML file).

    Raises
    ------
    ProfileError
        If the file is missing or malformed, or a distribution does not sum to one.
    """
    if isinstance(name_or_path, Profile):
        return name_or_path
    path = profile_path(name_or_path)
    data: dict[str, Any] = load_yaml(path, PROFILE_SCHEMA, error=ProfileError)
    defaults = Profile("", SpeechLabel.ASSERTIVE, MovementLabel.HIGH)

    lapse = data.get("lapse", defaults.lapse)
    _check_distribution(lapse, path, "lapse")
    response = {k: dict(v) for k, v in defaults.activity_response.items()}
    response.update(data.get("activity_response", {}))
    for f, row in response.items():
        _check_distribution(row, path, f"activity_response.{f}")
    if response["focused"].get("completed", 0.0) <= 0.0:
        raise ProfileError("a focused user must be able to complete a step", file=path, field="activity_response.focused")
    partial = dict(defaults.partial_success)
    partial.update(data.get("partial_success", {}))
    speech, movement = _labels(data["preferred"])
    return Profile(
        name=data["name"],
        description=data.get("description", "").strip(),
        preferred_speech=speech,
        preferred_movement=movement,
        compliance=_compliance(data.get("compliance", defaults.compliance), path, "compliance"),
        partial_success=partial,
        lapse=dict(lapse),
        persistence=float(data.get("persistence", defaults.persistence)),
        activity_response=response,
        activity_persistence=float(data.get("activity_persistence", defaults.activity_persistence)),
        noise=float(data.get("noise", defaults.noise)),
        seed=int(data.get("seed", defaults.seed)),
        declines=dict(data.get("declines", {})),
        overrides=_overrides(data.get("overrides", ()), path, "overrides"),
        kind=data.get("kind"),
        drift=_drift(data.get("drift", ()), path),
        source=str(path),
    )


def _compliance(value: float, file: Path, field_name: str) -> float:
    # The schema's range check lets NaN through (every comparison with it is false).
    if not math.isfinite(value):
        raise ProfileError(f"{value} is not a finite probability", file=file, field=field_name)
    return float(value)


def _labels(preferred: dict[str, str]) -> tuple[SpeechLabel | None, MovementLabel | None]:
    speech, movement = preferred.get("speech"), preferred.get("movement")
    return (None if speech is None else SpeechLabel(speech)), (None if movement is None else MovementLabel(movement))


def _overrides(items: list[dict[str, Any]], file: Path, where: str) -> tuple[Override, ...]:
    """The overrides of a profile's ``overrides`` or a drift entry's (at ``where`` in ``file``)."""
    overrides = []
    for i, o in enumerate(items):
        when = o["when"]
        steps, fnc = (when.get(key, ()) for key in ("step", "functioning"))
        steps = (steps,) if isinstance(steps, str) else tuple(steps)
        fnc = (fnc,) if isinstance(fnc, str) else tuple(fnc)
        for f in fnc:
            if f not in FunctioningState.names():
                raise ProfileError(f"unknown functioning state {f!r}", file=file, field=f"{where}.{i}.when.functioning")
        functioning = tuple(FunctioningState(f) for f in fnc)
        overrides.append(Override(steps, functioning, *_labels(o["preferred"]), origin=f"{where}.{i}"))
    return tuple(overrides)


MAX_DRIFT = 1000
"""Most ``drift`` entries a profile may have: each is a phase whose tables every command builds
(a 4 MB profile held 80,000, which ``assist`` would have built in about 60 GB and ``personalize`` in hours)."""


def _drift(items: list[dict[str, Any]], file: Path) -> tuple[DriftEntry, ...]:
    if len(items) > MAX_DRIFT:
        raise ProfileError(f"{len(items):,} entries, more than the {MAX_DRIFT:,} allowed (each is a phase whose "
                           "tables every command builds)", file=file, field="drift")
    entries: list[DriftEntry] = []
    for j, d in enumerate(items):
        where = f"drift.{j}"
        if set(d) == {"from_episode"}:
            raise ProfileError("a drift entry changes at least one of preferred, overrides, compliance", file=file, field=where)
        episode = int(d["from_episode"])
        if entries and episode <= entries[-1].from_episode:
            raise ProfileError(
                f"from_episode {episode} is not after the previous entry's {entries[-1].from_episode} "
                "(must be strictly increasing)",
                file=file, field=f"{where}.from_episode",
            )
        compliance = d.get("compliance")
        entries.append(
            DriftEntry(
                episode,
                *_labels(d.get("preferred", {})),
                overrides=_overrides(d["overrides"], file, f"{where}.overrides") if "overrides" in d else None,
                compliance=None if compliance is None else _compliance(compliance, file, f"{where}.compliance"),
            )
        )
    return tuple(entries)


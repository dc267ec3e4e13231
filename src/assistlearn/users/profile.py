"""User profiles: the parameters from which a user's cognitive model is built.

A profile is a YAML file (see ``profiles/user1.yaml``). Everything but ``name``
and ``preferred`` has a documented default, so the six paper users differ only
where the paper says they do (preferred labels) plus their own ``seed`` for the
noise that makes each model unique.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._files import bundled_names, load_yaml, resolve_data_file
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
    source: str | None = field(default=None, compare=False)

    def with_compliance(self, compliance: float) -> Profile:
        if not 0.0 <= compliance <= 1.0:
            raise ValueError(f"compliance must be in [0, 1], got {compliance}")
        from dataclasses import replace

        return replace(self, compliance=float(compliance))

    def preferred_for(self, step: str, functioning: FunctioningState) -> tuple[SpeechLabel, MovementLabel]:
        """The preferred (speech, movement) labels in a state."""
        for o in self.overrides:
            if (not o.steps or step in o.steps) and (not o.functioning or functioning in o.functioning):
                return o.speech or self.preferred_speech, o.movement or self.preferred_movement
        return self.preferred_speech, self.preferred_movement


def bundled_profiles() -> list[str]:
    """Names of the user profiles shipped with assistlearn (the paper's six users)."""
    return bundled_names(__package__, "profiles")


def profile_path(name_or_path: str | Path) -> Path:
    """Resolve a bundled user name or a profile file to a path."""
    return resolve_data_file(name_or_path, __package__, "profiles", "user profile", ProfileError)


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

    overrides = []
    for i, o in enumerate(data.get("overrides", ())):
        when = o["when"]
        steps = when.get("step", ())
        steps = (steps,) if isinstance(steps, str) else tuple(steps)
        fnc = when.get("functioning", ())
        fnc = (fnc,) if isinstance(fnc, str) else tuple(fnc)
        for j, f in enumerate(fnc):
            if f not in FunctioningState.names():
                raise ProfileError(f"unknown functioning state {f!r}", file=path, field=f"overrides.{i}.when.functioning")
        pref = o["preferred"]
        overrides.append(
            Override(
                steps,
                tuple(FunctioningState(f) for f in fnc),
                SpeechLabel(pref["speech"]) if "speech" in pref else None,
                MovementLabel(pref["movement"]) if "movement" in pref else None,
            )
        )
    return Profile(
        name=data["name"],
        description=data.get("description", "").strip(),
        preferred_speech=SpeechLabel(data["preferred"]["speech"]),
        preferred_movement=MovementLabel(data["preferred"]["movement"]),
        compliance=float(data.get("compliance", defaults.compliance)),
        partial_success=partial,
        lapse=dict(lapse),
        persistence=float(data.get("persistence", defaults.persistence)),
        activity_response=response,
        activity_persistence=float(data.get("activity_persistence", defaults.activity_persistence)),
        noise=float(data.get("noise", defaults.noise)),
        seed=int(data.get("seed", defaults.seed)),
        declines=dict(data.get("declines", {})),
        overrides=tuple(overrides),
        source=str(path),
    )


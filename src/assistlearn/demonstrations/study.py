"""A seeded simulator of the paper's demonstration study ("Robot Learning Study").

The paper's recordings are not public. This simulator stands in for them: each
of ``n_demonstrators`` caregivers demonstrates every entry of the activity's
``demonstrations`` once, in a scenario drawn from that entry's allowed steps,
functioning and activity states. Each demonstrator has a style of their own --
how often they word things assertively, suggestively or otherwise, how large
their gestures are, how fast they speak, which hand they point with -- because
"the participants greatly varied in how they provided assistance".

For tea-making that is 15 x 18 = 270 demonstrations. The paper reports 255 =
15 x 17 because its Table 1 lists 17 behaviors; "remind the user of a step"
(Table 3) is not in Table 1 but is in the activity file, so it is simulated too.
Some demonstrations are unusable, as 22 of the paper's 255 (8.6%) were: the
skeleton tracking was lost part way, or no speech was recorded.

Everything random comes from ``numpy`` generators seeded from
:attr:`StudyConfig.seed`, one per demonstrator via ``SeedSequence.spawn``: the
same seed gives the same records, and adding demonstrators leaves the first ones
unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._budget import check_memory
from .._files import file_stem
from ..errors import ActivityError
from ..states import ActivityState, FunctioningState, SpeechLabel
from .gestures import REST_POSE, GestureEvent, gesture_keyframes, render_joints
from .phrases import TEMPLATES, compose_utterance, phrase_kind
from .record import FRAME_RATE_HZ, Demonstration, Utterance

if TYPE_CHECKING:
    from ..activities import Activity, DemonstratedBehavior

_LABELS = (SpeechLabel.ASSERTIVE, SpeechLabel.SUGGESTIVE, SpeechLabel.OTHER)
_GESTURES = ("point", "beckon", "rest")

DEFAULT_SPEECH_BIAS: dict[str, tuple[float, float, float]] = {
    "instruct": (1.0, 1.0, 0.35),
    "invite": (0.5, 1.5, 0.6),
    "ask": (0.15, 1.0, 4.0),
    "social": (0.15, 0.4, 8.0),
    "motivate": (0.8, 1.0, 0.8),
    "reengage": (1.2, 0.8, 0.6),
    "remind": (1.0, 1.0, 0.6),
    "correct": (1.3, 0.8, 0.6),
}
"""Per phrase kind, multipliers of a demonstrator's (assertive, suggestive, other) odds.

Asking about sugar or social talk is mostly a question ("other"); instructions
follow the demonstrator's own assertiveness.
"""

DEFAULT_GESTURE_WEIGHTS: dict[str, tuple[float, float, float]] = {
    "instruct": (0.75, 0.05, 0.20),
    "invite": (0.30, 0.50, 0.20),
    "ask": (0.40, 0.00, 0.60),
    "social": (0.05, 0.05, 0.90),
    "motivate": (0.30, 0.25, 0.45),
    "reengage": (0.35, 0.45, 0.20),
    "remind": (0.60, 0.10, 0.30),
    "correct": (0.70, 0.10, 0.20),
}
"""Per phrase kind, the odds of (pointing, beckoning, resting) arms."""


@dataclass(frozen=True)
class StudyConfig:
    """Settings of the simulated demonstration study."""

    n_demonstrators: int = 15
    """Caregivers demonstrating (the paper had 15)."""
    seed: int = 0
    """Seed of all randomness of the study."""
    p_tracking_lost: float = 0.05
    """Chance that skeleton tracking is lost part way: the track freezes, ``usable=False``."""
    p_no_speech: float = 0.035
    """Chance that no speech was recorded: no utterances, ``usable=False``."""
    speech_style: tuple[float, float, float] = (0.46, 0.42, 0.12)
    """Mean over demonstrators of the chances of assertive, suggestive, other wording."""
    style_concentration: float = 5.0
    """Dirichlet concentration of each demonstrator's wording chances around ``speech_style``; lower is more varied."""
    speech_bias: dict[str, tuple[float, float, float]] = field(default_factory=lambda: dict(DEFAULT_SPEECH_BIAS))
    """Per phrase kind (see :func:`~.phrases.phrase_kind`), multipliers of the wording chances."""
    gesture_weights: dict[str, tuple[float, float, float]] = field(
        default_factory=lambda: dict(DEFAULT_GESTURE_WEIGHTS)
    )
    """Per phrase kind, the odds of pointing, beckoning and resting."""
    amplitude_sigma: float = 0.4
    """Each demonstrator's movement amplitude scale is lognormal with median 1 and this sigma."""
    p_right_handed: float = 0.85
    """Chance that a demonstrator gestures mainly with the right arm."""
    p_second_utterance: float = 0.35
    """Chance of a second, follow-up utterance after a pause."""
    words_per_second: tuple[float, float] = (2.0, 3.0)
    """Range of the demonstrators' speaking rates."""
    lead_in_s: tuple[float, float] = (0.3, 1.5)
    """Range of the time before the first word."""
    pause_s: tuple[float, float] = (1.0, 2.5)
    """Range of the pause between utterances; at least 1 s, where the paper's segmenter splits."""
    tail_s: tuple[float, float] = (0.5, 2.0)
    """Range of the time after the last word or gesture until the recording stops."""
    rate_hz: float = FRAME_RATE_HZ
    """Skeleton tracker frame rate (30 Hz in the paper)."""
    tracker_noise_rad: float = 0.0015
    """Standard deviation of the tracker's white noise on every angle."""
    user_name: str = "Ms. Potts"
    """How demonstrators address the person assisted (the paper's scenario)."""
    p_address_by_name: float = 0.15
    """Chance that an utterance opens with the person's name."""
    p_filler: float = 0.15
    """Chance that an utterance opens with a filler ("Okay, ...")."""

    def __post_init__(self) -> None:
        if not isinstance(self.n_demonstrators, int) or self.n_demonstrators < 1:
            raise ValueError(f"n_demonstrators must be a positive integer, got {self.n_demonstrators!r}")
        for name in ("p_tracking_lost", "p_no_speech", "p_right_handed", "p_second_utterance",
                     "p_address_by_name", "p_filler"):  # fmt: skip
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"{name} must be a probability in [0, 1], got {p!r}")
        if self.p_tracking_lost + self.p_no_speech > 1.0:
            raise ValueError("p_tracking_lost + p_no_speech must not exceed 1")
        triples = {"speech_style": self.speech_style}
        triples.update({f"speech_bias[{k!r}]": v for k, v in self.speech_bias.items()})
        triples.update({f"gesture_weights[{k!r}]": v for k, v in self.gesture_weights.items()})
        for name, v in triples.items():
            if len(v) != 3 or any(x < 0 or not math.isfinite(x) for x in v) or sum(v) <= 0:
                raise ValueError(f"{name} must be 3 non-negative numbers, not all 0, got {v!r}")
        for name in ("words_per_second", "lead_in_s", "pause_s", "tail_s"):
            lo, hi = getattr(self, name)
            if not 0 <= lo <= hi:
                raise ValueError(f"{name} must be a range (low, high) with 0 <= low <= high, got {(lo, hi)!r}")
        if self.words_per_second[0] <= 0:
            raise ValueError("words_per_second must be positive")
        for name in ("style_concentration", "rate_hz"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        if self.amplitude_sigma < 0 or self.tracker_noise_rad < 0:
            raise ValueError("amplitude_sigma and tracker_noise_rad must be non-negative")


@dataclass(frozen=True)
class Demonstrator:
    """One simulated caregiver's style."""

    id: str
    speech_style: tuple[float, float, float]
    """Chances of assertive, suggestive and other wording before the behavior's bias."""
    amplitude: float
    """Movement amplitude scale (1 = typical)."""
    words_per_second: float
    right_handed: bool
    rest: np.ndarray = field(repr=False)
    """Rest pose of both arms, shape (6,)."""


@dataclass(frozen=True)
class DemonstrationTruth:
    """What the generator meant a demonstration to be (for tests; not in the record)."""

    speech: SpeechLabel | None
    """The demonstration's intended speech label; None without speech."""
    utterances: tuple[SpeechLabel, ...]
    """The intended label of each recorded utterance."""
    gesture: str
    """``"point"``, ``"beckon"`` or ``"rest"``."""
    amplitude: float


@dataclass(frozen=True)
class SimulatedStudy:
    """The output of :func:`simulate_study_with_truth`."""

    demonstrations: list[Demonstration]
    demonstrators: list[Demonstrator]
    truth: dict[str, DemonstrationTruth]
    """Per demonstration id."""


def simulate_study(activity: Activity, config: StudyConfig | None = None) -> list[Demonstration]:
    """Simulate the demonstration study of an activity.

    Parameters
    ----------
    activity
        The activity; each entry of ``activity.demonstrations`` is demonstrated
        once by every demonstrator (tea-making: 15 x 18 = 270 records, where the
        paper has 15 x 17 = 255 because its Table 1 omits "remind").
    config
        The settings; the default is ``StudyConfig()``.

    Returns
    -------
    list of Demonstration
        Unlabeled, demonstrator by demonstrator, in the activity's order.
    """
    return simulate_study_with_truth(activity, config).demonstrations


DEMONSTRATOR_BYTES = 2**20
"""Memory one simulated demonstrator's demonstrations take, about (15 take 6.7 MB as JSON Lines)."""


def simulate_study_with_truth(activity: Activity, config: StudyConfig | None = None) -> SimulatedStudy:
    """:func:`simulate_study`, also returning the demonstrators and the intended labels."""
    config = StudyConfig() if config is None else config
    if not activity.demonstrations:
        raise ActivityError(f"activity {activity.name!r} lists no demonstrations to simulate: add them, or give "
                            "recorded demonstrations", file=activity.source, field="demonstrations")
    check_memory(config.n_demonstrators * DEMONSTRATOR_BYTES,
                 f"simulating {config.n_demonstrators} demonstrators needs about {{need}}", "use fewer --demonstrators")
    seqs = np.random.SeedSequence(config.seed).spawn(config.n_demonstrators)
    demos, people, truth = [], [], {}
    for i, seq in enumerate(seqs):
        rng = np.random.default_rng(seq)
        person = _demonstrator(rng, f"d{i + 1:02d}", config)
        people.append(person)
        for entry in activity.demonstrations:
            demo, meant = _demonstrate(rng, activity, entry, person, config)
            demos.append(demo)
            truth[demo.id] = meant
    return SimulatedStudy(demos, people, truth)


def _demonstrator(rng: np.random.Generator, id_: str, config: StudyConfig) -> Demonstrator:
    style = rng.dirichlet(config.style_concentration * np.asarray(config.speech_style) / sum(config.speech_style))
    rest = np.tile(REST_POSE, 2) + rng.normal(0.0, [0.03, 0.08, 0.05] * 2)
    return Demonstrator(
        id=id_,
        speech_style=tuple(float(x) for x in style),
        amplitude=float(rng.lognormal(0.0, config.amplitude_sigma)),
        words_per_second=float(rng.uniform(*config.words_per_second)),
        right_handed=bool(rng.random() < config.p_right_handed),
        rest=rest,
    )


def _choice(rng: np.random.Generator, options: tuple, weights) -> object:
    w = np.asarray(weights, dtype=float)
    return options[rng.choice(len(options), p=w / w.sum())]


def _demonstrate(
    rng: np.random.Generator, activity: Activity, entry: DemonstratedBehavior, person: Demonstrator,
    config: StudyConfig,
) -> tuple[Demonstration, DemonstrationTruth]:  # fmt: skip
    step_id = entry.scenario.steps[rng.integers(len(entry.scenario.steps))]
    functioning: FunctioningState = entry.scenario.functioning[rng.integers(len(entry.scenario.functioning))]
    activity_state: ActivityState = entry.scenario.activity[rng.integers(len(entry.scenario.activity))]
    step = activity.steps[activity.step_index(step_id)]
    phrases = activity.behaviors[activity.behavior_index(entry.behavior)].phrases
    kind = phrase_kind(entry.behavior)
    if kind not in TEMPLATES:  # pragma: no cover - phrase_kind only returns template kinds
        raise ValueError(f"no phrases for behavior {entry.behavior!r}")

    # Speech: the demonstration's label, its first utterance, maybe a follow-up.
    bias = config.speech_bias.get(kind, DEFAULT_SPEECH_BIAS.get(kind, (1.0, 1.0, 1.0)))
    label = _choice(rng, _LABELS, np.multiply(person.speech_style, bias))
    labels = [label]
    if rng.random() < config.p_second_utterance:
        # After a suggestion anything may follow; an assertive or other
        # demonstration keeps its wording, or it would no longer be one.
        labels.append(_choice(rng, _LABELS, person.speech_style) if label is SpeechLabel.SUGGESTIVE else label)
    texts = [
        compose_utterance(rng, kind, lab, step.action, step.objects, phrases=phrases, name=config.user_name,
                          p_name=config.p_address_by_name if j == 0 else 0.0, p_prefix=config.p_filler,
                          follow_up=j > 0)
        for j, lab in enumerate(labels)
    ]  # fmt: skip
    utterances, t = [], rng.uniform(*config.lead_in_s)
    for text in texts:
        length = len(text.split()) / person.words_per_second * rng.uniform(0.85, 1.2)
        utterances.append(Utterance(round(t, 3), round(t + length, 3), text))
        t += length + rng.uniform(*config.pause_s)

    # Gestures: one kind per demonstration, timed with the words.
    weights = config.gesture_weights.get(kind, DEFAULT_GESTURE_WEIGHTS.get(kind, (1.0, 1.0, 1.0)))
    gesture = _choice(rng, _GESTURES, weights)
    dominant = 1 if person.right_handed else 0
    events = []
    if gesture != "rest":
        for j, u in enumerate(utterances):
            if j > 0 and rng.random() < 0.5:
                continue  # a follow-up often comes without a new gesture
            arm = dominant if rng.random() < 0.85 else 1 - dominant
            targets = tuple(rng.permutation(step.objects)[: 1 + (rng.random() < 0.3)]) if step.objects else ()
            events.append(GestureEvent(gesture, arm, max(0.0, u.start + rng.uniform(-0.2, 0.4)), targets))
    keyframes, gesture_end = gesture_keyframes(rng, events, person.amplitude, person.rest)
    duration = max(utterances[-1].end, gesture_end) + rng.uniform(*config.tail_s)
    n_frames = max(2, math.ceil(duration * config.rate_hz))
    joints = render_joints(rng, keyframes, n_frames, config.rate_hz, person.amplitude, config.tracker_noise_rad)

    usable, reason, u = True, None, rng.random()
    if u < config.p_tracking_lost:
        # The tracker loses the skeleton; the exported angles freeze at the last pose.
        lost = int(rng.integers(max(1, n_frames // 5), max(2, 4 * n_frames // 5)))
        joints[lost:] = joints[lost - 1]
        usable, reason = False, "tracking lost"
    elif u < config.p_tracking_lost + config.p_no_speech:
        utterances, labels = [], []
        usable, reason = False, "no speech recorded"
    joints.setflags(write=False)
    demo = Demonstration(
        id=f"{file_stem(activity.name)}-{person.id}-{entry.number:02d}",  # an id to type: no space or emoji
        demonstrator=person.id,
        activity=activity.name,
        number=entry.number,
        behavior=entry.behavior,
        step=step.id,
        functioning=functioning,
        activity_state=activity_state,
        utterances=tuple(utterances),
        joints=joints,
        rate_hz=config.rate_hz,
        usable=usable,
        unusable_reason=reason,
    )
    meant = DemonstrationTruth(label if labels else None, tuple(labels), gesture, person.amplitude)
    return demo, meant

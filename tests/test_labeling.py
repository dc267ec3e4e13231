"""Speech and movement labels: the paper's rules, on our generator and on unseen sentences."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from assistlearn.activities import load_activity
from assistlearn.activities.wording import gerund
from assistlearn.demonstrations.phrases import FOLLOW_UPS, TEMPLATES, compose_utterance
from assistlearn.demonstrations.study import StudyConfig, simulate_study, simulate_study_with_truth
from assistlearn.errors import AssistlearnError
from assistlearn.labeling import (
    DEFAULT_LEXICON,
    PAPER_QUANTILES,
    MovementThresholds,
    SpeechLexicon,
    label_demonstrations,
    label_movement,
    label_speech,
    label_utterance,
    movement_activity,
)
from assistlearn.states import MovementLabel, SpeechLabel

TEA = load_activity("tea-making")
LEX = DEFAULT_LEXICON.for_activity(TEA)
A, S, O = SpeechLabel.ASSERTIVE, SpeechLabel.SUGGESTIVE, SpeechLabel.OTHER


# -- speech: the generator's intended labels ---------------------------------------
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_generated_utterances_get_their_intended_labels(seed: int) -> None:
    study = simulate_study_with_truth(TEA, StudyConfig(seed=seed))
    n = 0
    for d in study.demonstrations:
        truth = study.truth[d.id]
        assert len(truth.utterances) == len(d.utterances)
        for u, meant in zip(d.utterances, truth.utterances):
            assert label_utterance(u.text, LEX) is meant, u.text
            n += 1
        if d.utterances:
            assert label_speech(d.utterances, LEX) is truth.speech, d.text
    assert n > 250


def test_every_template_at_every_step_carries_its_label() -> None:
    own = [(b.id, b.phrases) for b in TEA.behaviors if b.phrases]  # tea-making's own wording, from its file
    assert own
    for step in TEA.steps:
        for kind, banks in [*TEMPLATES.items(), ("follow-up", FOLLOW_UPS), *own]:
            for label, bank in banks.items():
                for template in bank:
                    for obj in step.objects:
                        text = template.format(
                            action=step.action, acting=gerund(step.action), object=obj, name="Ms. Potts"
                        )
                        assert label_utterance(text, LEX) is label, (kind, text)


@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    kind=st.sampled_from(sorted(TEMPLATES)),
    label=st.sampled_from([A, S, O]),
    step=st.sampled_from(TEA.steps),
    follow_up=st.booleans(),
)
def test_composed_utterances_carry_their_label(seed, kind, label, step, follow_up) -> None:
    rng = np.random.default_rng(seed)
    text = compose_utterance(rng, kind, label, step.action, step.objects, p_name=0.3, p_prefix=0.3, follow_up=follow_up)
    assert label_utterance(text, LEX) is label, text


# -- speech: sentences the generator never writes ------------------------------------
UNSEEN = [
    ("Pick up the kettle and bring it to the sink.", A),
    ("Please switch on the kettle.", A),
    ("Okay Ms. Potts, grab a mug from the cupboard.", A),
    ("Don't put the teabag in the kettle.", A),
    ("When the water boils, pour it over the teabag.", A),
    ("Hold the cup steady with your other hand.", A),
    ("Now, stir it a few times.", A),
    ("Wait for the kettle to click off.", A),
    ("Open the fridge and take out the milk.", A),
    ("Great job! Now put the spoon down.", A),
    ("fill the kettle with water", A),
    ("Could you open the cupboard for me?", S),
    ("Maybe we should get the milk out.", S),
    ("Perhaps you'd like to sit down for a moment.", S),
    ("How about a biscuit with your tea?", S),
    ("Why don't we put the kettle on?", S),
    ("If you'd like, I can hold the cup.", S),
    ("Would you mind passing me the spoon?", S),
    ("Let's find the teabags together.", S),
    ("You might want to let it steep a little longer.", S),
    ("Try using the blue mug.", S),
    ("can you turn on the tap", S),
    ("How did you sleep last night?", O),
    ("The kettle is already full.", O),
    ("Do you prefer green tea or black tea?", O),
    ("Is it too hot for you?", O),
    ("Your daughter visited yesterday, didn't she?", O),
    ("I think the water is ready.", O),
    ("Are you feeling tired?", O),
    ("That looks like a lovely cup of tea.", O),
    ("Have you had breakfast yet?", O),
    ("You need to fill the kettle first.", O),  # not imperative: the paper's strict reading
    ("do you take milk", O),
]


@pytest.mark.parametrize("text,label", UNSEEN)
def test_unseen_sentences(text: str, label: SpeechLabel) -> None:
    assert label_utterance(text) is label


def test_unseen_sentences_are_not_from_the_phrase_banks() -> None:
    own = [b.phrases for b in TEA.behaviors]
    bank = {t.lower() for banks in [*TEMPLATES.values(), FOLLOW_UPS, *own] for ts in banks.values() for t in ts}
    assert not {t.lower() for t, _ in UNSEEN} & bank


def test_a_demonstration_is_labeled_as_one_speech() -> None:
    assert label_speech(["Fill the kettle.", "Great!"]) is A  # an interjection has no mood
    assert label_speech(["Fill the kettle.", "Well done, Ms. Potts."]) is A
    assert label_speech(["Fill the kettle.", "Is it heavy?"]) is O  # not exclusively imperative
    assert label_speech(["How are you?", "Maybe add some milk."]) is S  # any cue
    assert label_speech(["Great!"]) is O
    with pytest.raises(ValueError):
        label_speech([])


_VERBS = ["fill", "grab", "open", "check", "pour", "bring", "wipe"]
_OBJECTS = ["kettle", "mug", "lid", "counter", "spoon"]
_LEADS = ["", "now ", "please ", "okay, ", "next, ", "John, ", "Ms. Potts, ", "okay, now "]


@settings(max_examples=150, deadline=None)
@given(lead=st.sampled_from(_LEADS), verb=st.sampled_from(_VERBS), obj=st.sampled_from(_OBJECTS),
       cue=st.sampled_from(["maybe", "perhaps", "if you want,", "you could"]))  # fmt: skip
def test_rule_on_a_small_grammar(lead: str, verb: str, obj: str, cue: str) -> None:
    imperative = f"{lead}{verb} the {obj}."
    assert label_utterance(imperative) is A
    assert label_utterance(f"{lead}{cue} {verb} the {obj}.") is S
    assert label_utterance(f"{imperative} Is the {obj} clean?") is O
    assert label_utterance(f"{lead}do you want the {obj}?") is O


# -- the lexicon --------------------------------------------------------------------
def test_lexicon_for_activity_knows_step_verbs() -> None:
    plain = SpeechLexicon(imperative_verbs=("fill",))
    assert label_utterance("Chat with me while the water boils.", plain) is O
    assert label_utterance("Chat with me while the water boils.", plain.for_activity(TEA)) is A
    assert {"chat", "decide", "stir", "pour", "make"} <= set(plain.for_activity(TEA).imperative_verbs)


def test_lexicon_yaml_round_trip_and_extend(tmp_path: Path) -> None:
    path = tmp_path / "lex.yaml"
    path.write_text(yaml.safe_dump(DEFAULT_LEXICON.to_dict()))
    assert SpeechLexicon.from_yaml(path) == DEFAULT_LEXICON
    path.write_text(yaml.safe_dump({"extend": True, "suggestive_cues": ["at your own pace"]}))
    lex = SpeechLexicon.from_yaml(path)
    assert label_utterance("Fill the kettle at your own pace.", lex) is S
    assert label_utterance("Fill the kettle.", lex) is A
    path.write_text(yaml.safe_dump({"suggestive_cues": ["at your own pace"]}))  # replaces the list
    assert label_utterance("Fill the kettle, perhaps.", SpeechLexicon.from_yaml(path)) is A


def test_bad_lexicon_file_names_the_field(tmp_path: Path) -> None:
    path = tmp_path / "lex.yaml"
    path.write_text("suggestive_cuez: [maybe]\n")
    with pytest.raises(AssistlearnError, match="suggestive_cuez"):
        SpeechLexicon.from_yaml(path)
    path.write_text("imperative_verbs: fill\n")
    with pytest.raises(AssistlearnError, match="imperative_verbs"):
        SpeechLexicon.from_yaml(path)


def test_lexicon_is_broad() -> None:
    assert len(DEFAULT_LEXICON.imperative_verbs) >= 60
    common = "add bring check come fill get go grab hold keep look move open pick place pour put reach start stir"
    for verb in (common + " switch take turn use wait walk").split():
        assert verb in DEFAULT_LEXICON.imperative_verbs


# -- movement -------------------------------------------------------------------------
def test_movement_activity_known_answers() -> None:
    ramp = np.zeros((11, 6))
    ramp[:, 2] = np.arange(11) * 0.06
    assert movement_activity(ramp) == pytest.approx(0.06 / 6)
    assert movement_activity(np.ones((5, 6))) == 0.0
    zigzag = np.zeros((4, 6))
    zigzag[1::2] = 0.1  # every joint moves 0.1 rad every frame
    assert movement_activity(zigzag) == pytest.approx(0.1)
    for bad in (np.zeros((1, 6)), np.zeros(6), np.full((3, 6), np.nan)):
        with pytest.raises(ValueError):
            movement_activity(bad)


def test_one_movement_recorded_at_any_rate_has_one_activity_and_one_label() -> None:
    # A forearm swing, 0.8 rad at 0.5 Hz for 4 s, sampled at 15, 30 and 60 Hz: per frame, the 60 Hz
    # track moved a quarter of the 15 Hz one and was labeled low where the other was high.
    def swing(rate: float, amplitude: float = 0.8) -> np.ndarray:
        t = np.arange(0, 4, 1 / rate)
        joints = np.zeros((len(t), 6))
        joints[:, 3] = amplitude * np.sin(2 * np.pi * 0.5 * t)
        return joints

    at = {rate: movement_activity(swing(rate), rate) for rate in (15.0, 30.0, 60.0)}
    assert at[30.0] == pytest.approx(movement_activity(swing(30.0)))  # 30 Hz: as the paper computes it
    assert at[15.0] == pytest.approx(at[30.0], rel=0.02) and at[60.0] == pytest.approx(at[30.0], rel=0.02)
    cuts = MovementThresholds(movement_activity(swing(30.0, 0.2)), movement_activity(swing(30.0, 0.5)))
    assert {label_movement(movement_activity(swing(r), r), cuts) for r in (15.0, 30.0, 60.0)} == {MovementLabel.HIGH}
    assert {label_movement(movement_activity(swing(r, 0.35), r), cuts) for r in (15.0, 30.0, 60.0)} == \
        {MovementLabel.MEDIUM}


_tracks = hnp.arrays(np.float64, st.tuples(st.integers(2, 40), st.just(6)), elements=st.floats(-3, 3))


@given(joints=_tracks, k=st.floats(1.01, 10.0))
def test_movement_grows_with_amplitude(joints: np.ndarray, k: float) -> None:
    base = movement_activity(joints)
    scaled = movement_activity(joints * k)
    assert scaled == pytest.approx(k * base)
    if base > 1e-9:
        assert scaled > base


@given(values=st.lists(st.floats(0, 1), min_size=1, max_size=50), x=st.floats(0, 1), y=st.floats(0, 1))
def test_movement_label_is_monotone(values: list[float], x: float, y: float) -> None:
    th = MovementThresholds.from_values(values)
    order = {MovementLabel.LOW: 0, MovementLabel.MEDIUM: 1, MovementLabel.HIGH: 2}
    lo, hi = sorted((x, y))
    assert order[label_movement(lo, th)] <= order[label_movement(hi, th)]


def test_thresholds_from_values() -> None:
    values = np.arange(1, 301) / 1000
    counts = Counter(label_movement(v, MovementThresholds.from_values(values)) for v in values)
    assert all(99 <= c <= 101 for c in counts.values())
    paper = Counter(label_movement(v, MovementThresholds.from_values(values, PAPER_QUANTILES)) for v in values)
    assert abs(paper[MovementLabel.LOW] - 121) <= 1 and abs(paper[MovementLabel.HIGH] - 35) <= 1
    th = MovementThresholds(0.002, 0.005)
    assert MovementThresholds.from_dict(th.to_dict()) == th
    assert label_movement(0.002, th) is MovementLabel.LOW and label_movement(0.0051, th) is MovementLabel.HIGH
    for bad in ((0.005, 0.002), (-1.0, 0.1), (float("nan"), 0.1)):
        with pytest.raises(ValueError):
            MovementThresholds(*bad)
    for bad_q in ((0.0, 0.5), (0.7, 0.3), (0.3, 1.0)):
        with pytest.raises(ValueError):
            MovementThresholds.from_values(values, bad_q)
    with pytest.raises(ValueError):
        MovementThresholds.from_values([])


# -- labeling demonstrations ------------------------------------------------------------
def test_label_demonstrations() -> None:
    demos = simulate_study(TEA, StudyConfig(n_demonstrators=4, seed=2, p_tracking_lost=0.1, p_no_speech=0.1))
    labeled, th = label_demonstrations(demos, activity=TEA)
    assert all(d.speech_label is None and d.movement_label is None for d in demos)  # copies
    assert [d.id for d in labeled] == [d.id for d in demos]
    usable = [movement_activity(d.joints) for d in demos if d.usable]
    assert th == MovementThresholds.from_values(usable)  # cut points from usable ones only
    for d in labeled:
        assert d.movement_label is not None
        assert (d.speech_label is None) == (not d.utterances)
    assert any(d.unusable_reason == "tracking lost" and d.speech_label is not None for d in labeled)
    fixed = MovementThresholds(0.0, 0.0)
    again, used = label_demonstrations(demos, thresholds=fixed)
    assert used is fixed and {d.movement_label for d in again} == {MovementLabel.HIGH}


def test_default_study_label_distribution_is_plausible() -> None:
    labeled, _ = label_demonstrations(simulate_study(TEA), activity=TEA)
    usable = [d for d in labeled if d.usable]
    speech = Counter(d.speech_label for d in usable)
    # Table 4: 44% assertive, 41% suggestive, 15% other; not tuned, only plausible.
    assert 0.25 < speech[A] / len(usable) < 0.6
    assert 0.25 < speech[S] / len(usable) < 0.6
    assert 0.04 < speech[O] / len(usable) < 0.3

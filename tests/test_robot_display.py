"""Choosing what the robot displays (this step, composed, another step) and displaying it."""

from __future__ import annotations

import numpy as np
import pytest
from robot_support import RATE, demo

from assistlearn.demonstrations.record import Demonstration, Utterance
from assistlearn.errors import RepositoryError
from assistlearn.repository import Repository
from assistlearn.robot import Choice, DemonstrationChooser, Robot, choose_demonstration, display, prepare_trajectory
from assistlearn.states import MovementLabel, SpeechLabel

A, S, O = SpeechLabel.ASSERTIVE, SpeechLabel.SUGGESTIVE, SpeechLabel.OTHER
HIGH, MEDIUM, LOW = MovementLabel.HIGH, MovementLabel.MEDIUM, MovementLabel.LOW


def ramp(activity: float, n: int = 31) -> np.ndarray:
    """A track whose movement activity (mean |change| per frame and joint) is ``activity``."""
    q = np.zeros((n, 6)) + 0.1
    q[:, 3] += 6 * activity * np.arange(n)
    return q


# -- one step: the rules ------------------------------------------------------------------------
@pytest.fixture
def repo():
    demos = [
        demo("a", ramp(0.004)), demo("b", ramp(0.002)), demo("c", ramp(0.010)),
        demo("d", ramp(0.003)), demo("e", ramp(0.003)),  # the median, twice: "d" wins the tie
        demo("x", ramp(0.003), usable=False, unusable_reason="tracking lost"),
        demo("y", ramp(0.003), movement_label=MovementLabel.HIGH),
        demo("z", ramp(0.003), behavior="ask_sugar", speech_label=SpeechLabel.OTHER),
    ]
    with Repository("sqlite://") as r:
        r.import_demonstrations(demos)
        yield r


def test_typical_is_the_median_movement_ties_by_id(repo):
    chosen = choose_demonstration(repo, "instruct_next_step", "suggestive", "medium", step="fill_kettle")
    assert (chosen.words.id, chosen.gesture.id, chosen.source) == ("d", "d", "this_step")
    assert chosen.ids == ("d",) and chosen.text == "Can you fill the kettle? It is right there."
    assert choose_demonstration(repo, "instruct_next_step", "suggestive", "high", step="fill_kettle").ids == ("y",)


def test_varied_is_uniform_without_immediate_repeats_and_reproducible(repo):
    def run(seed: int) -> list[str]:
        chooser = DemonstrationChooser(repo, rule="varied", rng=np.random.default_rng(seed))
        return [chooser.choose("instruct_next_step", SpeechLabel.SUGGESTIVE, MovementLabel.MEDIUM,
                               step="fill_kettle").words.id for _ in range(150)]

    ids = run(7)
    assert ids == run(7)
    assert set(ids) == {"a", "b", "c", "d", "e"}  # never the unusable one or other labels
    assert all(x != y for x, y in zip(ids, ids[1:]))
    counts = np.array([ids.count(i) for i in "abcde"])
    assert counts.min() > 15  # about 30 each
    only = DemonstrationChooser(repo, rule="varied", rng=np.random.default_rng(0))
    assert [only.choose("instruct_next_step", "suggestive", "high", step="fill_kettle").ids
            for _ in range(3)] == [("y",)] * 3


def test_no_demonstration_is_a_clear_error(repo):
    with pytest.raises(RepositoryError, match="no usable demonstration of behavior 'instruct_next_step' with "
                                              "speech 'assertive' and movement 'low'; it has suggestive/high, "
                                              "suggestive/medium"):
        choose_demonstration(repo, "instruct_next_step", "assertive", "low", step="fill_kettle")
    with pytest.raises(ValueError, match="Generator"):
        choose_demonstration(repo, "instruct_next_step", "suggestive", "medium", step="fill_kettle", rule="varied")
    with pytest.raises(ValueError, match="unknown rule"):
        choose_demonstration(repo, "instruct_next_step", "suggestive", "medium", step="fill_kettle", rule="best")
    with pytest.raises(ValueError, match="unknown source"):
        Choice.of(demo(), "somewhere")


# -- three levels ---------------------------------------------------------------------------------
def remind(id: str, step: str, speech: SpeechLabel, movement: MovementLabel, text: str, n: int = 31,
           activity: float = 0.003) -> Demonstration:
    return demo(id, ramp(activity, n), behavior="remind", step=step, speech_label=speech, movement_label=movement,
                utterances=(Utterance(0.2, 1.0, text), Utterance(0.6, 0.9, "Go on.")))


STIR = "Do you remember to stir the tea?"
FAUCET = "Would you turn the faucet on?"


@pytest.fixture
def steps_repo():
    demos = [
        remind("r1", "stir", S, LOW, STIR, n=31),
        remind("r2", "stir", A, HIGH, "Stir the tea now.", n=61),
        remind("r3", "faucet_on", S, HIGH, FAUCET),
        remind("r4", "faucet_on", A, MEDIUM, "Turn the faucet on."),
        remind("r5", "faucet_on", O, LOW, "The faucet is on your left."),
        remind("r6", "faucet_on", S, MEDIUM, FAUCET, activity=0.002),
        remind("r7", "faucet_on", S, MEDIUM, FAUCET, activity=0.004),
    ]
    with Repository("sqlite://") as r:
        r.import_demonstrations(demos)
        yield r


@pytest.mark.parametrize("speech, movement, words, gesture, source", [
    (S, LOW, "r1", "r1", "this_step"),       # (a) both labels at this step
    (S, HIGH, "r1", "r2", "composed"),       # (b) the gesture at this step too
    (A, MEDIUM, "r2", "r4", "composed"),     # (b) no medium gesture at stir: the faucet's
    (S, MEDIUM, "r1", "r4", "composed"),     # (b) the typical one of the other steps' gestures
    (O, LOW, "r5", "r5", "other_step"),      # (c) no "other" words at stir
])
def test_each_level_is_chosen_when_expected(steps_repo, speech, movement, words, gesture, source):
    choice = choose_demonstration(steps_repo, "remind", speech, movement, step="stir")
    assert (choice.words.id, choice.gesture.id, choice.source) == (words, gesture, source)
    # The behavior shown has exactly the chosen labels: speech from the words, movement from the gesture.
    assert choice.words.speech_label is speech and choice.gesture.movement_label is movement
    if source != "other_step":
        assert choice.words.step == "stir" and "faucet" not in choice.text
    assert choice.ids == ((words,) if words == gesture else (words, gesture))


def test_at_the_step_it_was_demonstrated_the_whole_demonstration_is_shown(steps_repo):
    choice = choose_demonstration(steps_repo, "remind", S, MEDIUM, step="faucet_on")
    assert choice.source == "this_step" and choice.ids == ("r6",)


def test_nothing_to_compose_or_borrow_is_the_clear_error(steps_repo):
    steps_repo.import_demonstrations([demo("w1", behavior="remind", step="stir", activity="hand-washing",
                                           speech_label=O, movement_label=HIGH)])
    with pytest.raises(RepositoryError, match="behavior 'remind' with speech 'other' and movement 'high'; it has "
                                              "assertive/high, assertive/medium, other/low, suggestive/high"):
        choose_demonstration(steps_repo, "remind", O, HIGH, step="stir", activity="tea-making")
    # Another activity's demonstrations count only when no activity is named.
    assert choose_demonstration(steps_repo, "remind", O, HIGH, step="stir").ids == ("w1",)


def test_varied_composes_reproducibly_without_repeating_either_part(steps_repo):
    steps_repo.import_demonstrations([remind("r8", "stir", S, LOW, "Time to stir.")])

    def run(seed: int) -> list[tuple[str, ...]]:
        chooser = DemonstrationChooser(steps_repo, rule="varied", rng=np.random.default_rng(seed))
        return [chooser.choose("remind", S, MEDIUM, step="stir").ids for _ in range(60)]

    shown = run(3)
    assert shown == run(3) and shown != run(4)
    assert {words for words, _ in shown} == {"r1", "r8"} and {g for _, g in shown} == {"r4", "r6", "r7"}
    assert all(x[0] != y[0] and x[1] != y[1] for x, y in zip(shown, shown[1:]))


# -- displaying -----------------------------------------------------------------------------------
class Recorder(Robot):
    """A robot that keeps what it was told."""

    def __init__(self) -> None:
        super().__init__()
        self.said: list[tuple[float, str]] = []
        self.played: list[np.ndarray] = []

    def _say(self, text, when, start):
        self.said.append((when, text))

    def _play(self, trajectory, start):
        self.played.append(trajectory.joints)

    def _head(self, kind, trajectory, start): ...

    def _express(self, expression, start): ...

    def _show(self, text, start): ...

    def _close(self): ...


def test_a_composed_display_says_one_demonstrations_words_with_the_others_gesture(steps_repo):
    choice = choose_demonstration(steps_repo, "remind", S, HIGH, step="stir")
    words, gesture = choice.words, choice.gesture  # r1 (31 frames), r2 (61 frames)
    robot = Recorder()
    sent = display(robot, choice)
    np.testing.assert_array_equal(sent, prepare_trajectory(gesture.joints, RATE))
    assert len(robot.played) == 1 and len(sent) == 61
    assert [text for _, text in robot.said] == [STIR, "Go on."]
    scale = gesture.duration / words.duration
    np.testing.assert_allclose([when for when, _ in robot.said], [0.2 * scale, 0.6 * scale])
    # One demonstration, as a Demonstration or a Choice: its own words at their own times.
    alone = Recorder()
    display(alone, words)
    assert alone.said == [(0.2, STIR), (0.6, "Go on.")]
    np.testing.assert_array_equal(alone.played[0], prepare_trajectory(words.joints, RATE))

"""What the robot says at a step never names another step's objects or action, and keeps its speech label.

Checked over every step of every bundled activity and of a generated activity
with made-up steps and objects, for every usable labeled demonstration the robot
could borrow (:func:`~assistlearn.robot.display.words_for_step`), and through the
chooser for the two cases of issue 11.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from assistlearn.activities import Activity, bundled_activities, load_activity
from assistlearn.activities.wording import gerund, restatements
from assistlearn.demonstrations.study import StudyConfig, simulate_study
from assistlearn.labeling import DEFAULT_LEXICON, label_demonstrations, label_speech, label_utterance
from assistlearn.repository import Repository
from assistlearn.robot.display import NEUTRAL_WORDS, choose_demonstration, words_for_step
from assistlearn.states import SpeechLabel

_VERBS = ("polish", "fold", "water", "sort", "brush", "wind", "rinse", "stack")
_NOUNS = ("fern", "blanket", "goldfish bowl", "clock", "dax", "wug", "tea towel", "marble", "lantern", "basket",
          "jigsaw", "sock", "seed tray", "ribbon", "pebble", "shoebox")  # fmt: skip


def generated_activity(tmp_path, seed: int = 7) -> Activity:
    """A made-up activity: seeded steps "<verb> the <noun> ..." with made-up objects, some of two words."""
    rng = np.random.default_rng(seed)
    nouns = list(rng.permutation(_NOUNS))
    steps, demos = [], []
    for k in range(6):
        first, second = nouns[2 * k], nouns[2 * k + 1]
        action = f"{_VERBS[k]} the {first} near the {second}"
        steps.append(f"  - {{id: s{k}, behavior: do_s{k}, action: {action}, objects: [{first}, {second}]}}")
        demos.append(f"  - {{number: {k + 1}, text: Show step {k}., behavior: do_s{k}, "
                     f"scenario: {{step: s{k}, functioning: focused, activity: completed}}}}")  # fmt: skip
    behaviors = [f"  - {{id: do_s{k}, name: Instruct step {k}}}" for k in range(6)]
    extra = {"remind": "memory_lapse", "correct": "misjudgment", "reengage": "distracted", "motivate": "apathetic"}
    behaviors += [f"  - {{id: {b}, name: {b}}}" for b in extra]
    demos += [f"  - {{number: {7 + i}, text: {b}., behavior: {b}, "
              f"scenario: {{step: any, functioning: {f}, activity: [idle, declining, incorrect]}}}}"
              for i, (b, f) in enumerate(extra.items())]  # fmt: skip
    rules = [f"  - {{when: {{functioning: {f}}}, behavior: {b}}}" for b, f in extra.items()]
    text = "\n".join([
        "name: made-up", "behaviors:", *behaviors, "steps:", *steps, "assistance:", *rules,
        "  - {when: {functioning: focused}, behavior: step}", "start: {step: s0, functioning: focused, activity: idle}",
        "demonstrations:", *demos, "",
    ])  # fmt: skip
    path = tmp_path / "made-up.yaml"
    path.write_text(text, encoding="utf-8")
    return load_activity(path)


@pytest.fixture(scope="module", params=[*bundled_activities(), "made-up"])
def studied(request, tmp_path_factory) -> tuple[Activity, list]:
    """An activity and its simulated study's usable, labeled demonstrations (as a repository labels them)."""
    name = request.param
    activity = generated_activity(tmp_path_factory.mktemp("act")) if name == "made-up" else load_activity(name)
    demos, _ = label_demonstrations(simulate_study(activity, StudyConfig(n_demonstrators=6, seed=1)),
                                    activity=activity)
    return activity, [d for d in demos if d.usable and d.speech_label is not None]


def _normal(text: str) -> str:
    return " " + " ".join(re.findall(r"[a-z]+(?:'[a-z]+)?", text.lower())) + " "


def named_elsewhere(activity: Activity, text: str, step: str) -> list[str]:
    """The test's own reading of "names another step": its action, the action's -ing form, an object not ours."""
    here = next(s for s in activity.steps if s.id == step)
    ours = set(_normal(" ".join((here.action, *here.objects))).split())
    said = _normal(text)
    found = []
    for s in activity.steps:
        if s.id == step:
            continue
        if s.action != here.action and (_normal(s.action) in said or _normal(gerund(s.action)) in said):
            found.append(s.action)
        for obj in s.objects:
            if not set(_normal(obj).split()) <= ours and any(f" {_normal(obj).strip()}{end} " in said
                                                             for end in ("", "s", "es")):
                found.append(obj)
    return found


def test_no_utterance_at_any_state_names_another_step_and_labels_are_kept(studied) -> None:
    activity, demos = studied
    lexicon = DEFAULT_LEXICON.for_activity(activity)
    borrowed = 0
    # The words said in a state depend on its step only (choose_demonstration is given the step),
    # so checking every step checks every state; every demonstration is a candidate for borrowing.
    for step in activity.step_ids:
        for d in demos:
            said, wording = words_for_step(d, step, activity)
            text = " ".join(u.text for u in said)
            assert not named_elsewhere(activity, text, step), (step, d.step, d.text, text)
            assert label_speech(said, lexicon) is d.speech_label, (step, d.text, text)
            assert (wording == "as_demonstrated") == (d.step == step)
            borrowed += d.step != step
    assert borrowed > len(demos)  # every step borrows from the others


def test_restated_words_name_this_step(studied) -> None:
    """Borrowing mostly restates (the neutral sentence is the exception), and a restatement says this step's action."""
    activity, demos = studied
    kinds = {"restated": 0, "neutral": 0}
    for step in activity.steps:
        for d in demos:
            if d.step != step.id and step.action not in d.text:
                said, wording = words_for_step(d, step.id, activity)
                kinds[wording] += 1
                other = next(s for s in activity.steps if s.id == d.step)
                if wording == "restated" and other.action.lower() in d.text.lower():
                    assert step.action.lower() in " ".join(u.text for u in said).lower()
    assert kinds["restated"] > 5 * kinds["neutral"]


@pytest.fixture(scope="module")
def tea_repo(tmp_path_factory):
    tea = load_activity("tea-making")
    demos, _ = label_demonstrations(simulate_study(tea, StudyConfig(seed=0)), activity=tea)
    with Repository(tmp_path_factory.mktemp("repo") / "behaviors.db") as repo:
        repo.import_demonstrations(demos)
        yield tea, repo


@pytest.mark.parametrize("step, behavior, speech, named", [
    ("ask_milk", "remind", "suggestive", "teabag"),
    ("invite", "correct", "assertive", "boiling water"),
])
def test_the_issues_cases_say_this_steps_words(tea_repo, step, behavior, speech, named) -> None:
    tea, repo = tea_repo
    lexicon = DEFAULT_LEXICON.for_activity(tea)
    movements = [m for (b, s, m) in repo.labeled_behaviors(tea.name) if (b, s.value) == (behavior, speech)]
    assert movements
    for movement in movements:
        for rule, rng in (("typical", None), ("varied", np.random.default_rng(3))):
            choice = choose_demonstration(repo, behavior, speech, movement, step=step, activity=tea, rule=rule,
                                          rng=rng)
            assert choice.source == "other_step" and choice.wording in ("restated", "neutral")
            assert named not in choice.text and not named_elsewhere(tea, choice.text, step)
            assert label_speech(choice.said, lexicon).value == speech
    # By name only, the activity's steps are unknown: borrowed words become a neutral sentence.
    by_name = choose_demonstration(repo, behavior, speech, movements[0], step=step, activity=tea.name)
    assert by_name.wording == "neutral" and by_name.text in NEUTRAL_WORDS[SpeechLabel.parse(speech)]


def test_neutral_words_carry_their_label_and_name_no_step() -> None:
    for activity in map(load_activity, bundled_activities()):
        lexicon = DEFAULT_LEXICON.for_activity(activity)
        for label, texts in NEUTRAL_WORDS.items():
            for text in texts:
                assert label_utterance(text, lexicon) is label
                assert not any(named_elsewhere(activity, text, s) for s in activity.step_ids)


def test_restatements_of_the_issues_sentences() -> None:
    tea = load_activity("tea-making")
    assert restatements(tea, "Maybe you forgot to put a teabag in the cup?", "teabag", "ask_milk")[0] == \
        "Maybe you forgot to decide on milk?"
    assert restatements(tea, "Stop, pour the boiling water into the cup instead.", "pour_water", "invite")[0] == \
        "Stop, make a cup of tea instead."
    assert restatements(tea, "How about stirring the tea next?", "stir", "faucet_on")[0] == \
        "How about turning the faucet on next?"
    # A sentence naming other objects is left out; objects are swapped when nothing else works.
    assert restatements(tea, "Don't forget to turn the faucet on. Use the tap.", "faucet_on", "kettle_on")[0] == \
        "Don't forget to turn the kettle on."
    assert restatements(tea, "Maybe you would like some sugar?", "ask_sugar", "ask_milk") == \
        ["Maybe you would like some milk?"]
    assert restatements(tea, "Is that a teabag?", "teabag", "invite") == ["Is that a tea?"]
    assert restatements(tea, "Is that a teabag?", "teabag", "stir") == ["Is that a spoon?"]
    # At its own step a text is said as it is; a third step's objects cannot be restated away.
    assert restatements(tea, "Fill the kettle.", "fill_kettle", "fill_kettle") == ["Fill the kettle."]
    assert restatements(tea, "Put the teabag in the kettle.", "fill_kettle", "ask_milk") == []

"""The simulated caregivers' words come from the activity: its own phrases, or the built-in
templates filled with its steps' actions and objects, never tea-making's words.

Tea-making's wording of its invitation, social talk, motivation and questions about
sugar and milk is in its file (``behaviors[].phrases``); its simulated study says
exactly what it said before that wording moved there.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

import pytest

from assistlearn.activities import Activity, load_activity
from assistlearn.activities.wording import fill_phrase
from assistlearn.demonstrations.phrases import phrase_bank, phrase_kind
from assistlearn.demonstrations.study import StudyConfig, simulate_study, simulate_study_with_truth
from assistlearn.errors import ActivityError
from assistlearn.labeling import DEFAULT_LEXICON, label_demonstrations, label_speech, label_utterance
from assistlearn.states import SpeechLabel
from words_support import OWN_PHRASES, load_dressing

TEA_WORDS = re.compile(
    r"\b(tea|teabags?|kettle|cups?|faucet|tap|water|kitchen|sugar|milk|spoon|fridge|boil(s|ing)?|pour|stir|"
    r"thirsty|drink|while we wait|do you take|add some|when it is ready)\b", re.IGNORECASE)
"""What only tea-making's caregivers say: its steps' objects ("kettle", "sugar") and its own wording around
them ("Are you thirsty?", "while we wait", "Do you take milk?", "when it is ready")."""


@pytest.fixture(scope="module")
def dressing(tmp_path_factory) -> Activity:
    return load_dressing(tmp_path_factory.mktemp("dressing"))


@pytest.fixture(scope="module")
def dressing_own(tmp_path_factory) -> Activity:
    """The dressing activity with its own wording of the question about the jumper."""
    return load_dressing(tmp_path_factory.mktemp("dressing-own"), OWN_PHRASES)


@pytest.fixture(scope="module")
def shoes(tmp_path_factory) -> Activity:
    """The example of docs/activities.md, with the invitation's own wording."""
    page = (Path(__file__).parents[1] / "docs" / "activities.md").read_text(encoding="utf-8")
    path = tmp_path_factory.mktemp("shoes") / "shoes.yaml"
    path.write_text(re.search(r"```yaml\n(.*?)```", page, re.S).group(1), encoding="utf-8")
    return load_activity(path)


def every_phrase(activity: Activity) -> list[tuple[str, SpeechLabel, str]]:
    """``(behavior, label, text)`` of every phrase a simulated caregiver may say: each behavior's bank of
    each label and the follow-ups, filled at each step it is demonstrated at with each of its objects."""
    out = []
    for entry in activity.demonstrations:
        behavior = activity.behaviors[activity.behavior_index(entry.behavior)]
        for step in (activity.steps[activity.step_index(s)] for s in entry.scenario.steps):
            for label in SpeechLabel:
                for follow_up in (False, True):
                    for phrase in phrase_bank(phrase_kind(behavior.id), label, behavior.phrases, follow_up=follow_up):
                        for obj in step.objects or (step.action.split()[-1],):
                            out.append((behavior.id, label, fill_phrase(phrase, step.action, obj, "Ms. Potts")))
    return out


@pytest.mark.parametrize("which", ["dressing", "dressing_own", "shoes"])
def test_every_phrase_of_another_activity_carries_its_label(request, which) -> None:
    activity = request.getfixturevalue(which)
    lexicon = DEFAULT_LEXICON.for_activity(activity)
    phrases = every_phrase(activity)
    assert {label for _, label, _ in phrases} == set(SpeechLabel) and len(phrases) > 100
    assert [(b, label.value, text) for b, label, text in phrases if label_utterance(text, lexicon) is not label] == []


@pytest.mark.parametrize("which", ["dressing", "dressing_own", "shoes"])
def test_another_activity_says_no_tea_words(request, which) -> None:
    # Before, every activity's invitation could be "Good morning, Ms. Potts. Are you thirsty?", its
    # social talk "while we wait", its questions "Do you take jumper?" and "add some jumper".
    activity = request.getfixturevalue(which)
    said = {text for _, _, text in every_phrase(activity)}
    said |= {u.text for seed in range(3) for d in simulate_study(activity, StudyConfig(seed=seed))
             for u in d.utterances}  # fmt: skip
    assert [t for t in sorted(said) if TEA_WORDS.search(t)] == []


def test_an_activity_s_own_phrases_are_said_and_labeled_as_meant(dressing_own) -> None:
    lexicon = DEFAULT_LEXICON.for_activity(dressing_own)
    study = simulate_study_with_truth(dressing_own, StudyConfig(seed=0))
    own = {fill_phrase(p, "decide on a jumper", "jumper", "Ms. Potts").lower(): label
           for label, ps in dressing_own.behaviors[2].phrases.items() for p in ps}  # fmt: skip
    asked = [d for d in study.demonstrations if d.behavior == "ask_jumper" and d.utterances]
    first = [d.utterances[0].text for d in asked]
    assert asked and all(re.sub(r"^(Ms\. Potts|Okay|Alright|Now|So), ", "", t).lower() in own for t in first), first
    for d in study.demonstrations:
        truth = study.truth[d.id]
        assert [label_utterance(u.text, lexicon) for u in d.utterances] == list(truth.utterances), d.text
        if d.utterances:
            assert label_speech(d.utterances, lexicon) is truth.speech


def test_another_activity_s_speech_labels_are_all_learnable(dressing) -> None:
    # What the repository of its study holds: every behavior demonstrated, with each speech label.
    demos, _ = label_demonstrations(simulate_study(dressing, StudyConfig(seed=0)), activity=dressing)
    held = {(d.behavior, d.speech_label) for d in demos if d.usable}
    assert {label for _, label in held} == set(SpeechLabel)
    assert {b for b, _ in held} == set(dressing.behavior_ids)


TEA_STUDY_WORDS = "448ca693c1438fede921b5c9921189742704cfcfea1b9db7172e3c93d0c1e7d4"
"""sha256 of the tea-making study's utterances (seed 0), as ``assistlearn study --seed 0`` stored them before
its own wording moved from the built-in templates into its file. Change it only with a change meant to
change what tea-making's simulated caregivers say."""


def test_the_tea_making_study_says_what_it_said(tea) -> None:
    texts = "\n".join(u.text for d in simulate_study(tea, StudyConfig(seed=0)) for u in d.utterances)
    assert hashlib.sha256(texts.encode()).hexdigest() == TEA_STUDY_WORDS


@pytest.mark.parametrize("phrase,shown", [
    ("Fold the {objects}.", "{objects}"), ("Fold the {object:>9}.", "{object:>9}"),
    ("Fold the {object.", "expected '}'"), ("Fold the } now.", "Single '}'"),
])  # fmt: skip
def test_a_misspelled_placeholder_is_a_user_error(tmp_path, phrase, shown) -> None:
    from cli_support import assert_user_error, run

    with pytest.raises(ActivityError):
        load_dressing(tmp_path, f"  - {{id: ask_jumper, name: Ask, phrases: {{other: [Fine., {phrase!r}]}}}}\n")
    path = tmp_path / "dressing.yaml"
    line = assert_user_error(run("demos", "simulate", tmp_path / "d.jsonl", "--activity", path), path)
    assert "behaviors.2.phrases.other.1" in line and shown in line, line


def test_a_label_given_no_phrase_is_a_user_error(tmp_path) -> None:
    with pytest.raises(ActivityError, match=r"behaviors\.2\.phrases\.other"):
        load_dressing(tmp_path, "  - {id: ask_jumper, name: Ask, phrases: {other: []}}\n")

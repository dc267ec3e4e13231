"""Tests of a profile's overrides against the activity it is used with: one that never applies
(every state it names matched first by the overrides before it) is refused when the user model is
built (``UserModel.build``), as an activity's rule that never applies is."""

from __future__ import annotations

import pytest
import yaml

from assistlearn.activities import load_activity
from assistlearn.errors import ProfileError
from assistlearn.states import FunctioningState, MovementLabel, SpeechLabel
from assistlearn.users import UserModel, load_profile
from cli_support import assert_user_error, run

BASE = {"name": "u", "preferred": {"speech": "assertive", "movement": "high"}}


def _override(preferred: str = "other", **when) -> dict:
    return {"when": when, "preferred": {"speech": preferred}}


EVERY_FUNCTIONING = list(FunctioningState.names())
SHADOWED = {
    "the same when twice": ([_override(step="ask_milk"), _override("suggestive", step="ask_milk")], 1, "overrides.0"),
    "the wider first": ([_override(step="ask_milk"), _override(step="ask_milk", functioning="distracted")],
                        1, "overrides.0"),
    "one for every state first": ([_override(functioning=EVERY_FUNCTIONING), _override(step="stir")], 1, "overrides.0"),
    "every step listed first": ([_override(step=["invite", "faucet_on", "fill_kettle", "kettle_on", "converse",
                                                 "ask_sugar", "add_sugar", "ask_milk", "add_milk", "teabag",
                                                 "pour_water", "stir"]),
                                 _override(functioning="apathetic")], 1, "overrides.0"),
    "covered by two together": ([_override(step="ask_milk", functioning=["focused", "distracted"]),
                                 _override(step="ask_milk", functioning=EVERY_FUNCTIONING[2:]),
                                 _override(step=["ask_milk"])], 2, "overrides.0, overrides.1"),
    "the third of four": ([_override(step="stir"), _override(functioning="apathetic"),
                           _override(step="stir", functioning="apathetic"), _override(step="teabag")],
                          2, "overrides.0, overrides.1"),
    "covered by five, four named": ([*(_override(functioning=f) for f in EVERY_FUNCTIONING), _override(step="stir")],
                                    5, "overrides.0, overrides.1, overrides.2, overrides.3, ... (1 more)"),
}  # fmt: skip


@pytest.mark.parametrize("case", SHADOWED)
def test_an_override_that_never_applies_is_refused_naming_the_overrides_before_it(tmp_path, tea, case):
    overrides, index, by = SHADOWED[case]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({**BASE, "overrides": overrides}), encoding="utf-8")
    profile = load_profile(path)  # the profile alone does not know the activity
    with pytest.raises(ProfileError) as info:
        UserModel.build(tea, profile)
    assert info.value.field == f"overrides.{index}.when"
    assert f"matched first by {by} (" in str(info.value) and "'tea-making'" in str(info.value)
    line = assert_user_error(run("optimum", "--user", path), path, f"field 'overrides.{index}.when'", "never applies")
    assert line.count(str(path)) == 1


@pytest.mark.parametrize("overrides, left", [
    ([_override(step="ask_milk", functioning="distracted"), _override("suggestive", step="ask_milk")],
     ("ask_milk", "focused")),  # the narrower first
    ([_override(functioning="distracted"), _override("suggestive", step="ask_milk")], ("ask_milk", "apathetic")),
    ([_override(step="ask_milk"), _override("suggestive", step=["ask_milk", "ask_sugar"])], ("ask_sugar", "focused")),
])  # fmt: skip
def test_overrides_that_each_decide_some_state_are_kept(tmp_path, tea, overrides, left):
    path = tmp_path / "good.yaml"
    path.write_text(yaml.safe_dump({**BASE, "overrides": overrides}), encoding="utf-8")
    profile = load_profile(path)
    UserModel.build(tea, profile)
    assert profile.preferred_for(left[0], FunctioningState(left[1]))[0] == SpeechLabel.SUGGESTIVE  # the last decides it


THREE_STEPS = """\
name: three
behaviors:
  - {id: do, name: Instruct the step}
  - {id: fix, name: Help a user who is not focused}
steps:
  - {id: a, behavior: do, action: do a}
  - {id: b, behavior: do, action: do b}
  - {id: c, behavior: do, action: do c}
assistance:
  - when: {functioning: focused}
    behavior: step
  - when: {}
    behavior: fix
start: {step: a, functioning: focused, activity: idle}
"""


def test_whether_an_override_can_apply_depends_on_the_activity(tmp_path, tiny_activity):
    # Steps a and b named first: the second override has no state left in a two-step activity,
    # and step c's in a three-step one. So the check is where profile and activity meet.
    path = tmp_path / "u.yaml"
    path.write_text(yaml.safe_dump({**BASE, "overrides": [_override(step=["a", "b"]),
                                                          _override("suggestive", functioning="distracted")]}),
                    encoding="utf-8")
    profile = load_profile(path)
    with pytest.raises(ProfileError, match="every state of 'tiny' it names is matched first by overrides.0"):
        UserModel.build(tiny_activity, profile)
    three = tmp_path / "three.yaml"
    three.write_text(THREE_STEPS, encoding="utf-8")
    act = load_activity(three)
    model = UserModel.build(act, profile)
    assert profile.preferred_for("c", FunctioningState.DISTRACTED) == (SpeechLabel.SUGGESTIVE, MovementLabel.HIGH)
    assert model.T_fnc.shape[1] == 3

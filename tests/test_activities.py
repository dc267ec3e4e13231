"""Tests of assistlearn.activities: the state/action encodings, the ground truth, the loader."""

from __future__ import annotations

import copy
import itertools
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.utils.env_checker import check_env

import assistlearn  # noqa: F401  (registers the environments)
from assistlearn.activities import activity_path, bundled_activities, load_activity
from assistlearn.errors import ActivityError
from assistlearn.states import ActivityState, FunctioningState, MovementLabel, SpeechLabel
from assistlearn.users import load_profile
from assistlearn.users.optimum import solve
from assistlearn.users.model import UserModel

TEA_STEPS = (
    "invite", "faucet_on", "fill_kettle", "kettle_on", "converse", "ask_sugar",
    "add_sugar", "ask_milk", "add_milk", "teabag", "pour_water", "stir",
)  # fmt: skip

SMALL_ACTIVITY = """\
name: watering
description: Water a house plant in three steps.
behaviors:
  - {id: greet, name: Greet the user}
  - {id: instruct, name: Instruct next step}
  - {id: help, name: Help a user who is not focused}
steps:
  - {id: greet, behavior: greet, action: come to the plant}
  - {id: fill_can, behavior: instruct, action: fill the watering can}
  - {id: water, behavior: instruct, action: water the plant}
assistance:
  - when: {functioning: focused}
    behavior: step
  - when: {functioning: [distracted, memory_lapse, misjudgment, apathetic]}
    behavior: help
start: {step: greet, functioning: focused, activity: idle}
"""


@pytest.fixture(scope="module")
def tea_data() -> dict:
    return yaml.safe_load(activity_path("tea-making").read_text(encoding="utf-8"))


# -- the bundled activity -------------------------------------------------------------


def test_tea_making_is_bundled_with_the_papers_sizes(tea):
    assert "tea-making" in bundled_activities()
    assert tea.step_ids == TEA_STEPS
    assert (tea.n_steps, tea.n_behaviors, tea.n_states, tea.n_actions) == (12, 9, 300, 81)
    assert tea.terminal_step == 11
    assert [s.id for s in tea.steps if s.optional] == ["add_sugar", "add_milk"]
    assert tea.start == (0, FunctioningState.FOCUSED, ActivityState.IDLE)


def test_encode_decode_round_trip_for_all_300_states(tea):
    seen = set()
    for k, f, a in itertools.product(range(tea.n_steps), FunctioningState, ActivityState):
        s = tea.encode(k, f, a)
        assert 0 <= s < tea.n_states
        assert tea.decode(s) == (k, f, a)
        # Ids and strings encode to the same integer as indices and members.
        assert tea.encode(tea.step_ids[k], f.value, a.value) == s
        assert tea.state_names(s) == {"step": tea.step_ids[k], "functioning": f.value, "activity": a.value}
        seen.add(s)
    assert seen == set(range(tea.n_states))
    for s in range(tea.n_states):
        assert tea.encode(*tea.decode(s)) == s


def test_encode_decode_round_trip_for_all_81_actions(tea):
    seen = set()
    for b, sp, mv in itertools.product(range(tea.n_behaviors), SpeechLabel, MovementLabel):
        a = tea.encode_action(b, sp, mv)
        assert tea.decode_action(a) == (b, sp, mv)
        assert tea.encode_action(tea.behavior_ids[b], sp.value, mv.value) == a
        assert tea.action_names(a) == {"behavior": tea.behavior_ids[b], "speech": sp.value, "movement": mv.value}
        seen.add(a)
    assert seen == set(range(tea.n_actions))
    # The documented layout: behavior * 9 + speech * 3 + movement.
    assert tea.encode_action("ask_milk", "suggestive", "low") == 3 * 9 + 1 * 3 + 2


@pytest.mark.parametrize("bad", [-1, 300, 10_000])
def test_decode_rejects_out_of_range_states(tea, bad):
    with pytest.raises(ValueError, match=str(bad)):
        tea.decode(bad)


@pytest.mark.parametrize("bad", [-1, 81])
def test_decode_action_rejects_out_of_range_actions(tea, bad):
    with pytest.raises(ValueError, match=str(bad)):
        tea.decode_action(bad)


def test_encode_rejects_unknown_names(tea):
    with pytest.raises(ValueError, match="nope"):
        tea.encode("nope", "focused", "idle")
    with pytest.raises(ValueError, match="sleepy"):
        tea.encode("invite", "sleepy", "idle")
    with pytest.raises(ValueError, match="dance"):
        tea.encode_action("dance", "assertive", "high")
    with pytest.raises(ValueError, match="12"):
        tea.encode(12, "focused", "idle")


def test_tea_making_appropriate_table(tea):
    expected_for = {
        FunctioningState.DISTRACTED: "reengage",
        FunctioningState.MEMORY_LAPSE: "remind",
        FunctioningState.MISJUDGMENT: "correct",
        FunctioningState.APATHETIC: "motivate",
    }
    assert tea.appropriate.shape == (12, 5)
    for k, step in enumerate(tea.steps):
        for f in FunctioningState:
            want = step.behavior if f is FunctioningState.FOCUSED else expected_for[f]
            assert tea.behavior_ids[tea.appropriate[k, f.index]] == want, (step.id, f)
            assert tea.appropriate_behavior(step.id, f.value) == want
    # Spot checks against Table 3: the sugar and milk questions are their own behaviors.
    assert tea.appropriate_behavior("ask_sugar", "focused") == "ask_sugar"
    assert tea.appropriate_behavior("converse", "focused") == "social_conversation"
    assert tea.appropriate_behavior("stir", "focused") == "instruct_next_step"


def test_first_matching_rule_wins(tmp_path, tea_data):
    data = copy.deepcopy(tea_data)
    # A rule for one step, placed first, overrides the general one after it.
    data["assistance"].insert(0, {"when": {"step": "teabag", "functioning": "misjudgment"}, "behavior": "remind"})
    path = tmp_path / "first-rule.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    act = load_activity(path)
    assert act.appropriate_behavior("teabag", "misjudgment") == "remind"
    assert act.appropriate_behavior("pour_water", "misjudgment") == "correct"


# -- a second activity, no code change --------------------------------------------------


def test_a_second_activity_loads_and_builds_an_environment(tmp_path):
    path = tmp_path / "watering.yaml"
    path.write_text(SMALL_ACTIVITY, encoding="utf-8")
    act = load_activity(path)
    assert (act.name, act.n_steps, act.n_states, act.n_actions) == ("watering", 3, 75, 27)
    assert act.appropriate_behavior("fill_can", "focused") == "instruct"
    assert act.appropriate_behavior("greet", "apathetic") == "help"

    env = gym.make("assistlearn/Assistance-v0", activity=str(path), user="user1", compliance=1.0)
    assert env.observation_space.n == 75 and env.action_space.n == 27
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert info == {"step": "greet", "functioning": "focused", "activity": "idle"}
    total, steps, terminated = 0.0, 0, False
    while not terminated:
        k, f, _ = act.decode(obs)
        action = act.encode_action(int(act.appropriate[k, f.index]), "assertive", "high")
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        steps += 1
        assert not truncated and steps <= 3
    assert (steps, total) == (3, 1.0)
    assert info["step"] == "water"



EXAMPLE_ACTIVITIES = sorted((Path(__file__).parents[1] / "examples" / "activities").glob("*.yaml"))


@pytest.mark.parametrize("path", EXAMPLE_ACTIVITIES, ids=lambda p: p.stem)
def test_the_example_activities_load_and_the_optimal_policy_finishes_them(path):
    # docs/personalization.md runs the learners on them ("Other activities").
    act = load_activity(path)
    assert act.n_steps in (5, 20) and not act.demonstrations
    solution = solve(UserModel.build(act, load_profile("user1"), 1.0))
    assert solution.expected_return == pytest.approx(1.0)


def test_the_format_page_example_loads_as_it_says(tmp_path):
    # docs/activities.md: a rule for the focused states, then one for every state left.
    import re

    page = (Path(__file__).parents[1] / "docs" / "activities.md").read_text(encoding="utf-8")
    path = tmp_path / "shoes.yaml"
    path.write_text(re.search(r"```yaml\n(.*?)```", page, re.S).group(1), encoding="utf-8")
    act = load_activity(path)
    assert (act.n_steps, act.n_behaviors, act.n_states, act.n_actions, len(act.demonstrations)) == (2, 3, 50, 27, 3)
    assert [act.appropriate_behavior("tie", f) for f in ("focused", "distracted", "apathetic")] == \
        ["instruct", "reengage", "reengage"]


# -- bad activity files ---------------------------------------------------------------


def _delete(*keys):
    def edit(d):
        *parents, last = keys
        for p in parents:
            d = d[p]
        del d[last]

    return edit


def _set(value, *keys):
    def edit(d):
        *parents, last = keys
        for p in parents:
            d = d[p]
        d[last] = value

    return edit


BAD_FILES = {
    "missing top-level field": (_delete("start"), "start", "missing"),
    "missing field in a step": (_delete("steps", 3, "action"), "steps.3.action", "missing"),
    "unknown behavior in a step": (_set("dance", "steps", 3, "behavior"), "steps.3.behavior", "dance"),
    "unknown step in a rule": (_set("nope", "assistance", 0, "when", "step"), "assistance.0.when.step", "nope"),
    "unknown step in a rule list": (
        _set(["teabag", "nope"], "assistance", 0, "when", "step"), "assistance.0.when.step.1", "nope",
    ),
    "unknown functioning in a rule": (
        _set("sleepy", "assistance", 1, "when", "functioning"), "assistance.1.when.functioning", "sleepy",
    ),
    "unknown behavior in a rule": (_set("dance", "assistance", 2, "behavior"), "assistance.2.behavior", "dance"),
    "duplicate step id": (_set("invite", "steps", 4, "id"), "steps.4.id", "duplicate"),
    "duplicate behavior id": (_set("invite", "behaviors", 2, "id"), "behaviors.2.id", "duplicate"),
    "optional terminal step": (_set(True, "steps", 11, "optional"), "steps.11.optional", "terminal"),
    "wrong type: optional": (_set("yes", "steps", 2, "optional"), "steps.2.optional", "boolean"),
    "wrong type: steps": (_set("abc", "steps"), "steps", "array"),
    "wrong type: name": (_set(3, "name"), "name", "string"),
    "wrong type: demonstration number": (_set("one", "demonstrations", 0, "number"), "demonstrations.0.number", "integer"),
    "unknown top-level field": (_set(1, "colour"), "colour", "unknown field"),
    "unknown start step": (_set("nope", "start", "step"), "start.step", "nope"),
    "unknown start functioning": (_set("sleepy", "start", "functioning"), "start.functioning", "sleepy"),
    "bad id": (_set("Fill Kettle", "steps", 2, "id"), "steps.2.id", "Fill Kettle"),
    "unknown step in a demonstration": (
        _set("nope", "demonstrations", 0, "scenario", "step"), "demonstrations.0.scenario.step", "nope",
    ),
    "no steps": (_set([], "steps"), "steps", "non-empty"),
    "duplicate demonstration number": (_set(1, "demonstrations", 1, "number"), "demonstrations.1.number", "duplicate"),
    "a state no rule covers": (lambda d: d["assistance"].pop(0), "assistance", "invite/distracted"),
    # the first rule that matches decides: a rule for every state first leaves the others unused
    "a rule after a rule for every state": (lambda d: d["assistance"].insert(0, {"when": {}, "behavior": "remind"}),
                                            "assistance.1.when", "never applies"),
    "a rule repeated": (lambda d: d["assistance"].insert(1, copy.deepcopy(d["assistance"][0])), "assistance.1.when",
                        "never applies"),
    "a behavior id that is a rule's keyword": (_set("step", "behaviors", 2, "id"), "behaviors.2.id", "reserved"),
    "a step id that is a rule's keyword": (_set("any", "steps", 4, "id"), "steps.4.id", "reserved"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_bad_activity_file_names_the_file_and_the_field(tmp_path, tea_data, case):
    edit, field, fragment = BAD_FILES[case]
    data = copy.deepcopy(tea_data)
    edit(data)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    with pytest.raises(ActivityError) as info:
        load_activity(path)
    err = info.value
    assert err.file == str(path)
    assert err.field == field
    assert str(path) in str(err)
    assert f"'{field}'" in str(err)
    assert fragment in str(err)


def test_unknown_field_inside_a_step_is_named(tmp_path, tea_data):
    data = copy.deepcopy(tea_data)
    data["steps"][0]["colour"] = "red"
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    with pytest.raises(ActivityError, match=r"steps\.0\.colour.*unknown field"):
        load_activity(path)


def test_the_tea_making_base_loads(tmp_path, tea_data):
    # The bad-file cases start from this data: unedited it must load (so each case fails for its edit).
    path = tmp_path / "good.yaml"
    path.write_text(yaml.safe_dump(tea_data), encoding="utf-8")
    assert load_activity(path).step_ids == TEA_STEPS


@pytest.mark.parametrize(
    "text, fragment",
    [("name: [unclosed\n  steps: : :\n", "not valid YAML"), ("- a\n- b\n", "mapping"), ("", "mapping")],
)
def test_a_file_that_is_not_an_activity_mapping(tmp_path, text, fragment):
    path = tmp_path / "broken.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ActivityError, match=fragment) as info:
        load_activity(path)
    assert str(path) in str(info.value)


def test_missing_file_and_unknown_name(tmp_path):
    missing = tmp_path / "missing.yaml"
    with pytest.raises(ActivityError, match="cannot read") as info:
        load_activity(missing)
    assert str(missing) in str(info.value)
    with pytest.raises(ActivityError, match="tea-making"):
        load_activity("no-such-activity")


def test_activity_path_resolves_bundled_names_and_files(tmp_path):
    assert activity_path("tea-making").name == "tea-making.yaml"
    assert activity_path("tea-making").is_file()
    other = tmp_path / "x.yml"
    assert activity_path(other) == Path(other)


def test_off_focus_the_appropriate_behavior_does_not_depend_on_the_step(tea):
    # appropriate[k, f] must depend on the step's own behavior only when focused.
    instruct = tea.behavior_index("instruct_next_step")
    focused_col = tea.appropriate[:, FunctioningState.FOCUSED.index]
    assert np.array_equal(focused_col == instruct, [s.behavior == "instruct_next_step" for s in tea.steps])
    # Off focus the answer does not depend on the step at all.
    assert (tea.appropriate[:, 1:] == tea.appropriate[:1, 1:]).all()


@pytest.mark.parametrize("command", [["assist", "--user", "user1"], ["study", "--episodes", "20", "--runs", "1"]])
def test_an_activity_without_demonstrations_to_simulate_is_a_user_error(tmp_path, command):
    from cli_support import assert_user_error, run

    text = (Path(assistlearn.__file__).parent / "activities" / "data" / "tea-making.yaml").read_text(encoding="utf-8")
    bare = tmp_path / "bare.yaml"
    bare.write_text(text[: text.index("\ndemonstrations:")] + "\n", encoding="utf-8")
    line = assert_user_error(run(*command, "--activity", bare, "--out", tmp_path / "out"), bare)
    assert "demonstrations" in line


def test_a_demonstration_number_written_as_a_float_is_an_integer(tmp_path, tea_data):
    # YAML's 2.0 passes the schema's "integer"; the simulated study formats numbers with :02d.
    from assistlearn.demonstrations.study import StudyConfig, simulate_study

    data = copy.deepcopy(tea_data)
    data["demonstrations"][1]["number"] = 2.0
    path = tmp_path / "float.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    activity = load_activity(path)
    assert type(activity.demonstrations[1].number) is int
    demos = simulate_study(activity, StudyConfig(n_demonstrators=1))
    assert any(d.id.endswith("-02") for d in demos)


def test_an_activity_named_in_words_gives_ids_one_can_type(tmp_path):
    """The simulated study's ids come from the activity's name: one with spaces and an emoji gives
    safe ids (no space for the console to break a line at, nothing to type but ASCII)."""
    import re

    from assistlearn._files import SAFE_NAME
    from assistlearn.demonstrations.study import StudyConfig, simulate_study

    path = tmp_path / "watering.yaml"
    demonstrations = """demonstrations:
  - {number: 1, text: Let's water the plant., behavior: greet, scenario: {step: greet, functioning: focused, activity: idle}}
  - {number: 2, text: Fill the can now., behavior: instruct, scenario: {step: [fill_can, water], functioning: focused, activity: idle}}
"""
    path.write_text(SMALL_ACTIVITY.replace("name: watering", "name: \"Watering the plants \U0001F331\"", 1)
                    + demonstrations, encoding="utf-8")
    demos = simulate_study(load_activity(path), StudyConfig(seed=0, n_demonstrators=1))
    assert demos and all(re.fullmatch(SAFE_NAME, d.id) for d in demos), demos[0].id
    assert len({d.id for d in demos}) == len(demos)


def test_the_format_page_example_leaves_no_bundled_user_stuck(tmp_path):
    # docs/activities.md's example demonstrated only the invitation: `study` on it refused (every
    # user stuck at a step), `assist` ran to --max-turns. The study's own check, on its own repository.
    import re

    from assistlearn.agents.candidates import available_actions
    from assistlearn.demonstrations.study import StudyConfig, simulate_study
    from assistlearn.labeling import import_labeled
    from assistlearn.repository import Repository

    page = (Path(__file__).parents[1] / "docs" / "activities.md").read_text(encoding="utf-8")
    path = tmp_path / "shoes.yaml"
    path.write_text(re.search(r"```yaml\n(.*?)```", page, re.S).group(1), encoding="utf-8")
    act = load_activity(path)
    with Repository(tmp_path / "behaviors.db") as repo:
        import_labeled(repo, simulate_study(act, StudyConfig(seed=0)), activity=act, source="simulated study")
        available = available_actions(act, repo.labeled_behaviors(activity=act.name))
    mask = np.broadcast_to(available, (act.n_states, act.n_actions))
    for user in [f"user{i}" for i in range(1, 7)]:
        for compliance in (1.0, 0.9):
            solve(UserModel.build(act, load_profile(user), compliance), mask=mask)  # no UnfinishableError

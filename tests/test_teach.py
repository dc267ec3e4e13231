"""The teaching summary: per behavior, the steps at which it was never demonstrated."""

from __future__ import annotations

from robot_support import demo
from session_support import make_session
from typer.testing import CliRunner

from assistlearn.cli import app
from assistlearn.repository import Repository
from assistlearn.robot.teach import demonstration_gaps

INSTRUCTED = ["faucet_on", "fill_kettle", "kettle_on", "add_sugar", "add_milk", "teabag", "pour_water", "stir"]


def test_gaps_are_the_steps_that_may_call_for_a_behavior_without_a_demonstration_there(tea) -> None:
    demos = [
        demo("i1", behavior="invite", step="invite"),
        demo("n1", step="fill_kettle"), demo("n2", step="stir"),
        demo("n3", step="teabag", usable=False, unusable_reason="occluded"),  # the robot cannot show it
        demo("n4", step="kettle_on", speech_label=None),                       # nor an unlabeled one
        demo("m1", behavior="remind", step="stir"),
        demo("o1", behavior="remind", step="faucet_on", activity="hand-washing"),  # another activity
    ]
    with Repository("sqlite://") as repo:
        repo.import_demonstrations(demos)
        gaps = demonstration_gaps(tea, repo)
    assert "invite" not in gaps  # demonstrated at its only step
    assert gaps["instruct_next_step"] == [s for s in INSTRUCTED if s not in ("fill_kettle", "stir")]
    assert gaps["remind"] == [s for s in tea.step_ids if s != "stir"]  # "remind" may be needed anywhere
    assert gaps["ask_milk"] == ["ask_milk"] and gaps["correct"] == list(tea.step_ids)
    assert list(gaps) == [b for b in tea.behavior_ids if b in gaps]


def test_teach_lists_the_gaps(tmp_path) -> None:
    root = tmp_path / "rec"
    make_session(root / "a1", text="Fill the kettle with water.")
    db = tmp_path / "behaviors.db"
    result = CliRunner().invoke(app, ["teach", "--from", str(root), "--db", str(db)], input="a\n")
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    start = lines.index("never demonstrated at these steps (the robot borrows another step's):")
    gap_lines = [x.strip() for x in lines[start + 1:]]
    assert "invite: invite" in gap_lines
    instruct = next(x for x in gap_lines if x.startswith("instruct_next_step: "))
    assert "fill_kettle" not in instruct and "faucet_on, kettle_on" in instruct

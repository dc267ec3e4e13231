"""A drifting user's sessions name the phase of their profile in force, on the console and in the log.

``assistlearn assist`` (in-process, ``cli_support.run``) on a copied working folder, with a profile whose
drift changes the user from their episode 1 and 2 (docs/users.md). Sessions stopped by
``--max-turns`` finish no activity, so ``episodes_before`` (completed activities) stays 0
while ``user_episode`` (sessions with a turn), which drift follows, counts each one.
"""

from __future__ import annotations

import json
from pathlib import Path

from assistlearn.robot.session_log import read_log
from assist_support import work  # noqa: F401 (a fixture)
from cli_support import run

DRIFTER = """\
name: drifter
preferred: {speech: assertive, movement: high}
drift:
  - {from_episode: 1, preferred: {speech: other, movement: low}}
  - {from_episode: 2, compliance: 0.9}
"""


def assist(out: Path, user: str | Path, *more: str):
    """``assist --user USER --out OUT ...`` at 80 columns; its result (``exit_code``, ``stdout``, ``stderr``)."""
    return run("assist", "--user", user, "--out", out, *more, env={"COLUMNS": "80"})


def starts(out: Path) -> list[dict]:
    """The start lines of the sessions' logs, in the order of their sessions."""
    logs = [json.loads(p.read_text().splitlines()[0])["start"] for p in (out / "sessions").glob("*.jsonl")]
    return sorted(logs, key=lambda s: s["user_episode"])


def test_each_session_names_the_drift_phase_in_force(work, tmp_path) -> None:
    profile = tmp_path / "drifter.yaml"
    profile.write_text(DRIFTER)
    done = assist(work, profile, "--sessions", "3", "--max-turns", "2")
    assert done.exit_code == 0, (done.output, done.exception)
    text = " ".join(done.stdout.split())
    for episode, number in ((0, 1), (1, 2), (2, 3)):
        assert (f"drifter: episode {episode} of the user (their earlier sessions with a turn: {episode}); "
                f"in force: drift phase {number} of 3, from episode {episode}") in text
    lines = done.stdout.splitlines()
    shown = [lines[i:i + 2] for i, x in enumerate(lines) if x.startswith("drifter: episode")]
    assert len(shown) == 3 and all(len(x) <= 80 for pair in shown for x in pair), shown  # wrapped at 80
    records = starts(work)
    assert [(r["episodes_before"], r["user_episode"]) for r in records] == [(0, 0), (0, 1), (0, 2)]
    assert [r["phase"] for r in records] == [{"number": n, "of": 3, "from_episode": e} for n, e in ((1, 0), (2, 1), (3, 2))]
    for path in (work / "sessions").glob("*.jsonl"):  # read back as the resident page reads it
        assert read_log(path)["phase"]["of"] == 3


def test_a_user_without_drift_has_no_phase_and_old_logs_still_read(work) -> None:
    done = assist(work, "user4", "--max-turns", "2")
    assert done.exit_code == 0, (done.output, done.exception)
    assert "drift phase" not in done.stdout
    (record,) = starts(work)
    assert "phase" not in record and (record["episodes_before"], record["user_episode"]) == (0, 0)
    # A log written before the phase was recorded (no "phase" in its start) reads as it did.
    old = work / "sessions" / "rose-old.jsonl"
    old.write_text(json.dumps({"start": {"user": "rose", "activity": "tea-making", "session": "s", "robot": None,
                                         "seed": 0, "episodes_before": 3, "user_episode": 5}}) + "\n")
    back = read_log(old)
    assert back["user_episode"] == 5 and back["turns"] == [] and "phase" not in back

"""A run replaces only the files earlier runs moved into its output folder (:mod:`assistlearn._outputs`).

Each folder of outputs lists in ``.outputs.json`` the files runs moved in: a subfolder the last
run's, the output folder itself every run's still there. A file of the user's at one of a run's
outputs' names (listed nowhere) used to be replaced; now the run is refused in one line naming it,
and the folder is left byte for byte. A folder an older version wrote before manifests (its results
there, no ``.outputs.json`` of its own) is still replaced as that version took it: every file there
is its run's, replaced by a run's file of the same name and never removed.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cli_support import RUNNER, assert_ok, assert_user_error, run, snapshot

from assistlearn._outputs import MANIFEST, staged_outputs
from assistlearn.cli import app
from assistlearn.errors import UsageError

SMALL = ("--compliance", "1", "--episodes", "20", "--runs", "1")
COMPARE = ("compare-learners", "--population", "user1,user4", "--learners", "paper", *SMALL)
PERSONALIZE = ("personalize", "--users", "user1", *SMALL)
OLD_RESULTS = json.dumps({"config": {"n_runs": 5}, "records": []})
"""An older version's ``results.json``: a JSON object with its run's ``config``, as every version wrote."""


def write(folder: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_text(text)


def staged(out: Path, files: dict[str, str], kind: str = "study") -> None:
    """A run of ``kind`` that writes ``files`` (relative path -> text) into ``out``."""
    with staged_outputs(out, kind) as work:
        write(work, files)


def refused(out: Path, files: dict[str, str]) -> str:
    """The error of a run writing ``files`` into ``out``; ``out`` is left byte for byte."""
    before = snapshot(out)
    with pytest.raises(UsageError) as info:
        staged(out, files)
    assert snapshot(out) == before
    return str(info.value)


def test_a_users_file_at_an_outputs_name_is_refused_by_every_command(tmp_path) -> None:
    """The user's ``compare.png`` in a folder of theirs, and their ``figures/figure9_steps.png`` beside
    an earlier ``compare-learners``' outputs (which list no such file), used to be replaced."""
    out = tmp_path / "out"
    write(out, {"compare.png": "my chart"})
    before = snapshot(out)
    line = assert_user_error(run(*COMPARE, "--out", out), out / "compare.png", "another --out")
    assert "not among the outputs earlier runs wrote here" in line and snapshot(out) == before
    (out / "compare.png").unlink()
    assert_ok(run(*COMPARE, "--out", out))
    assert json.loads((out / MANIFEST).read_text()) == ["compare.html", "compare.json", "compare.png"]
    assert_ok(run(*COMPARE, "--out", out, "--seed", "1"))  # its own outputs, listed: replaced
    write(out, {"figures/figure9_steps.png": "my steps"})
    before = snapshot(out)
    assert_user_error(run(*PERSONALIZE, "--out", out), out / "figures" / "figure9_steps.png")
    assert snapshot(out) == before


def test_only_the_files_a_manifest_lists_are_replaced(tmp_path) -> None:
    out = tmp_path / "out"
    staged(out, {"results.json": "1", "figures/a.png": "1"})
    assert json.loads((out / MANIFEST).read_text()) == ["results.json"]
    write(out, {"figures/b.png": "mine", "notes.txt": "mine"})
    line = refused(out, {"results.json": "2", "notes.txt": "2", "figures/a.png": "2", "figures/b.png": "2"})
    assert line.startswith(f"{out / 'figures' / 'b.png'}: ") and line.endswith(f"(also {out / 'notes.txt'})")
    staged(out, {"results.json": "2", "figures/a.png": "2", "curves.json": "2"}, "personalize")
    assert (out / "results.json").read_text() == (out / "figures" / "a.png").read_text() == "2"
    assert (out / "figures" / "b.png").read_text() == (out / "notes.txt").read_text() == "mine"
    assert json.loads((out / MANIFEST).read_text()) == ["curves.json", "results.json"]
    staged(out, {"results.json": "3"}, "compare")  # another kind of run: the top's files stay, and stay its
    assert json.loads((out / MANIFEST).read_text()) == ["curves.json", "results.json"]
    staged(out, {"curves.json": "4", "results.json": "4"})
    assert (out / "curves.json").read_text() == "4"


def test_a_file_or_folder_in_the_way_of_a_run_is_refused(tmp_path) -> None:
    """A file where the run's folder goes, a folder where its file goes: refused before anything
    moves (they used to end in an ``OSError`` naming the run's hidden folder, part of the outputs
    moved in)."""
    out = tmp_path / "out"
    staged(out, {"results.json": "1", "figures/a.png": "1"})
    (out / "figures" / "a.png").unlink()
    (out / "figures" / "a.png").mkdir()
    assert refused(out, {"results.json": "2", "figures/a.png": "2"}).startswith(f"{out / 'figures' / 'a.png'}: ")
    other = tmp_path / "other"
    write(other, {"figures": "mine"})
    assert refused(other, {"results.json": "2", "figures/a.png": "2"}).startswith(f"{other / 'figures'}: ")


def test_a_folder_an_older_version_wrote_is_replaced_as_it_was(tmp_path) -> None:
    """No manifest, an earlier run's results: every file is that run's, replaced by the run's file of
    its name, none removed; the new manifest lists them, so the next run of another kind replaces
    them too (``report.html``, ``figures/old.png``). A folder without an earlier run's results is the
    user's: a file of theirs at an output's name is refused."""
    out = tmp_path / "older"
    write(out, {"results.json": OLD_RESULTS, "report.html": "old", "figures/a.png": "old", "figures/old.png": "old",
                "figures/notes.txt": "mine"})
    staged(out, {"results.json": "1", "figures/a.png": "1"}, "personalize")
    assert {name: (out / name).read_text() for name in ("results.json", "report.html", "figures/a.png",
                                                       "figures/old.png", "figures/notes.txt")} == {
        "results.json": "1", "report.html": "old", "figures/a.png": "1", "figures/old.png": "old",
        "figures/notes.txt": "mine"}
    assert json.loads((out / MANIFEST).read_text()) == ["figures/notes.txt", "figures/old.png", "report.html",
                                                        "results.json"]
    staged(out, {"results.json": "2", "report.html": "2", "figures/old.png": "2"})
    assert (out / "report.html").read_text() == (out / "figures" / "old.png").read_text() == "2"
    assert not (out / "figures" / "a.png").exists()  # the last run's, which this one did not write
    assert (out / "figures" / "notes.txt").read_text() == "mine"
    mine = tmp_path / "mine"
    write(mine, {"figures/a.png": "mine"})
    assert refused(mine, {"results.json": "1", "figures/a.png": "1"}).startswith(f"{mine / 'figures' / 'a.png'}: ")


@pytest.mark.parametrize("theirs", ["mine", "{}", '{"config": "mine"}', "[1, 2]", "{" * 10_000])
def test_a_results_file_of_the_users_does_not_make_the_folder_an_older_versions(tmp_path, theirs) -> None:
    """A ``results.json`` that is no run's results (other text, JSON without a run's ``config``) is
    the user's: their files at the run's outputs' names are refused, not replaced (they were)."""
    mine = tmp_path / "mine"
    write(mine, {"results.json": theirs, "figures/a.png": "mine", "report.html": "mine"})
    line = refused(mine, {"results.json": "1", "figures/a.png": "1", "report.html": "1"})  # left byte for byte
    assert line.startswith(f"{mine / 'figures' / 'a.png'}: ") and "also" in line


def test_a_manifest_that_is_no_file_is_read_as_listing_nothing(tmp_path) -> None:
    """A FIFO at ``figures/.outputs.json`` used to block the run for ever (opened to be read)."""
    out = tmp_path / "out"
    write(out, {"results.json": OLD_RESULTS})
    (out / "figures").mkdir()
    os.mkfifo(out / "figures" / MANIFEST)
    code = ("import sys; from assistlearn._outputs import staged_outputs\n"
            "with staged_outputs(sys.argv[1], 'study') as work:\n"
            "    (work / 'figures').mkdir(); (work / 'figures' / 'a.png').write_text('1')\n")
    done = subprocess.run([sys.executable, "-c", code, str(out)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert json.loads((out / "figures" / MANIFEST).read_text()) == ["a.png"]


@pytest.mark.parametrize("command, mine", [(("study",), "figures/figure7_tree.png"),
                                           (PERSONALIZE, "figures/figure9_steps.png"), (COMPARE, "compare.html")])
def test_a_users_file_at_an_outputs_name_is_refused_before_the_run_computes(tmp_path, command, mine) -> None:
    """``study`` used to learn for half a minute before refusing (its outputs' names were known
    once it had), ``personalize`` and ``compare-learners`` to compile their learners first; now
    no stage of the run begins: with the progress shown, the refusal is all there is on stderr."""
    out = tmp_path / "out"
    write(out, {mine: "mine", "notes.txt": "mine"})
    before = snapshot(out)
    start = time.monotonic()
    result = RUNNER.invoke(app, [*command, "--out", str(out)], prog_name="assistlearn", env={"ASSISTLEARN_PROGRESS": "1"})
    elapsed = time.monotonic() - start
    line = assert_user_error(result, out / mine, "another --out")
    assert "not among the outputs earlier runs wrote here" in line and snapshot(out) == before
    assert elapsed < 10 and not (out / "models").exists(), elapsed

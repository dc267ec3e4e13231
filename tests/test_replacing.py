"""``study --out D`` replaces ``D/behaviors.db`` only when a study made it (:mod:`assistlearn.experiments.replacing`).

A repository an earlier study made is replaced, as before. One that holds anything else a
command stored there (residents' policies and turns of ``assist --out D``, demonstrations of
another import, other models or settings) is refused before the study starts, in one line that
names the file and what it holds, and the folder is left byte for byte.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from cli_support import snapshot


def assistlearn(*argv: str | Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("ASSISTLEARN_DEBUG", "ASSISTLEARN_PROGRESS")}
    return subprocess.run([sys.executable, "-m", "assistlearn", *map(str, argv)], capture_output=True, text=True,
                          env=env, timeout=600)


def test_a_study_does_not_replace_the_repository_of_residents_policies(tmp_path) -> None:
    """The tester's case: ``assist --out D`` stored user4's policy in ``D/behaviors.db``; a study on
    ``D`` used to replace it silently, and the next session started user4 over."""
    out = tmp_path / "stE"
    done = assistlearn("assist", "--user", "user4", "--out", out, "--max-turns", "5", "--seed", "0")
    assert done.returncode == 0, done.stderr
    (out / "models").mkdir()
    (out / "models" / "my-notes.txt").write_text("mine")
    before = snapshot(out)
    done = assistlearn("study", "--out", out, "--episodes", "20", "--runs", "1")
    assert done.returncode == 2, done.stderr
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith(f"error: {out / 'behaviors.db'}: ") and "user4 (tea-making)" in line, line
    assert "another --out" in line and "Traceback" not in done.stderr
    assert snapshot(out) == before and not list(out.glob(".study-*"))
    done = assistlearn("assist", "--user", "user4", "--out", out, "--max-turns", "1", "--seed", "0")
    assert done.returncode == 0 and "started a new policy" not in done.stdout + done.stderr, done.stdout


def test_only_what_a_study_wrote_may_be_replaced(study, tmp_path) -> None:
    """The session's study's repository is replaceable; another import, another model or another
    setting stored in a copy of it is named, and the file is refused."""
    from assistlearn.errors import UsageError
    from assistlearn.experiments.replacing import check_replaceable
    from assistlearn.repository import Repository

    check_replaceable(tmp_path / "none.db")  # nothing there: nothing to lose
    check_replaceable(study[0] / "behaviors.db")

    def refused(change) -> str:
        copy = tmp_path / "behaviors.db"
        shutil.copyfile(study[0] / "behaviors.db", copy)
        with Repository(copy, create=False) as repo:
            change(repo)
        before = copy.read_bytes()
        with pytest.raises(UsageError) as info:
            check_replaceable(copy)
        assert info.value.file == str(copy) and copy.read_bytes() == before
        return info.value.message

    def ingest(repo: Repository) -> None:
        demo = repo.demonstrations()[0]
        repo.import_demonstrations([replace(demo, id="anna-invite")], source="sessions_copy/anna-invite")

    assert "demonstrations imported from sessions_copy/anna-invite" in refused(ingest)
    assert "the model 'tree' (elsewhere.skops)" in refused(lambda repo: repo.add_model("tree", "cart", "elsewhere.skops"))
    assert "the setting 'mine'" in refused(lambda repo: repo.set_setting("mine", 1))


def test_a_file_that_is_no_repository_is_not_replaced(tmp_path) -> None:
    """A ``behaviors.db`` that cannot be read as a repository is not the study's to replace either."""
    from assistlearn.errors import UsageError
    from assistlearn.experiments.replacing import check_replaceable

    junk = tmp_path / "behaviors.db"
    junk.write_text("my own database\n")
    with pytest.raises(UsageError) as info:
        check_replaceable(junk)
    assert str(info.value).startswith(f"{junk}: ") and "another --out" in info.value.message

"""``study --out D`` replaces ``D/behaviors.db`` only when a study made it (:mod:`assistlearn.experiments.replacing`).

A repository an earlier study made is replaced, as before. One that holds anything else a
command stored there (residents' policies and turns of ``assist --out D``, demonstrations of
another import, other models or settings) is refused before the study starts, in one line that
names the file and what it holds, and the folder is left byte for byte. The user's own
demonstrations stay theirs when a study learned from them (``study --db``), though its CART
was trained on them: the batches a study made are those it named in the repository it built,
or, in one an older version built, those the first CART was trained on when ``results.json``
beside it says its study built it.
"""

from __future__ import annotations

import json
import shutil
import sqlite3
from dataclasses import replace
from pathlib import Path

import pytest

from cli_support import run, snapshot

from assistlearn.repository import Repository


def assistlearn(*argv: str | Path):
    """``assistlearn ARGV`` in-process (``cli_support.run``); its result says ``exit_code``, ``stdout``, ``stderr``."""
    return run(*argv)


def test_a_study_does_not_replace_the_repository_of_residents_policies(tmp_path) -> None:
    """The tester's case: ``assist --out D`` stored user4's policy in ``D/behaviors.db``; a study on
    ``D`` used to replace it silently, and the next session started user4 over."""
    out = tmp_path / "stE"
    done = assistlearn("assist", "--user", "user4", "--out", out, "--max-turns", "5", "--seed", "0")
    assert done.exit_code == 0, (done.output, done.exception)
    (out / "models").mkdir()
    (out / "models" / "my-notes.txt").write_text("mine")
    before = snapshot(out)
    done = assistlearn("study", "--out", out, "--episodes", "20", "--runs", "1")
    assert done.exit_code == 2, (done.output, done.exception)
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith(f"error: {out / 'behaviors.db'}: ") and "user4 (tea-making)" in line, line
    assert "another --out" in line and "Traceback" not in done.stderr
    assert snapshot(out) == before and not list(out.glob(".study-*"))
    done = assistlearn("assist", "--user", "user4", "--out", out, "--max-turns", "1", "--seed", "0")
    assert done.exit_code == 0 and "started a new policy" not in done.stdout + done.stderr, done.stdout


def test_only_what_a_study_wrote_may_be_replaced(study, tmp_path) -> None:
    """The session's study's repository is replaceable; another import, another model or another
    setting stored in a copy of it is named, and the file is refused."""
    from assistlearn.errors import UsageError
    from assistlearn.experiments.replacing import check_replaceable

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

    def learned_from(repo: Repository) -> None:  # what `study --db` records after the user's import
        ingest(repo)
        repo.add_model("cart", "cart", "learned/models/cart.skops")  # trained on every batch there

    assert "demonstrations imported from sessions_copy/anna-invite" in refused(ingest)
    assert "demonstrations imported from sessions_copy/anna-invite" in refused(learned_from)
    assert "the setting 'study_imports'" in refused(lambda repo: repo.set_setting("study_imports", "all"))
    assert "the model 'tree' (elsewhere.skops)" in refused(lambda repo: repo.add_model("tree", "cart", "elsewhere.skops"))
    assert "the setting 'mine'" in refused(lambda repo: repo.set_setting("mine", 1))


def ingest(repo: Repository) -> None:
    """Import a demonstration of the repository's again, under another id: the user's own import."""
    demo = repo.demonstrations()[0]
    repo.import_demonstrations([replace(demo, id="anna-invite")], source="sessions_copy/anna-invite")


def test_a_study_that_learned_from_the_users_repository_leaves_it_theirs(demos_file, tmp_path) -> None:
    """``study --db D/behaviors.db`` records a CART trained on every batch there, the user's; the
    next ``study --out D`` took them for its own and replaced the user's demonstrations with its
    simulated study's."""
    mine = tmp_path / "mine"
    mine.mkdir()
    done = assistlearn("repo", "import", demos_file, "--db", mine / "behaviors.db")
    assert done.exit_code == 0, (done.output, done.exception)
    done = assistlearn("study", "--db", mine / "behaviors.db", "--out", tmp_path / "learned", "--episodes", "20",
                       "--runs", "1", "--folds", "2")
    assert done.exit_code == 0, (done.output, done.exception)
    before = snapshot(mine)
    done = assistlearn("study", "--out", mine, "--episodes", "20", "--runs", "1")
    assert done.exit_code == 2, (done.output, done.exception)
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith(f"error: {mine / 'behaviors.db'}: ") and f"demonstrations imported from {demos_file}" in line
    assert snapshot(mine) == before and not list(mine.glob(".study-*"))


def test_a_repository_an_older_study_built_is_told_apart_by_its_results(study, tmp_path) -> None:
    """An older version's study named no batch of its own: its repository is still replaced when
    ``results.json`` beside it says that study built it, and its first model, the study's CART, was
    trained on every batch; the user's import after it, or a study that only learned from it, is not."""
    from assistlearn.errors import UsageError
    from assistlearn.experiments.replacing import STUDY_IMPORTS, check_replaceable
    from assistlearn.repository.models import Setting

    results = json.loads((study[0] / "results.json").read_text(encoding="utf-8"))

    def older(name: str, database: str | None = "", change=None) -> Path:
        """A copy of the study's repository without its mark; its folder's results say ``database``
        (``""``: no results there)."""
        copy = tmp_path / name / "behaviors.db"
        copy.parent.mkdir()
        shutil.copyfile(study[0] / "behaviors.db", copy)
        with sqlite3.connect(copy) as db:
            assert db.execute(f"DELETE FROM {Setting.__tablename__} WHERE key = ?", (STUDY_IMPORTS,)).rowcount == 1
        db.close()
        if database != "":
            config = {**results["config"], "database": database}
            (copy.parent / "results.json").write_text(json.dumps({**results, "config": config}))
        if change is not None:
            with Repository(copy, create=False) as repo:
                change(repo)
        return copy

    def refused(path: Path) -> str:
        before = snapshot(path.parent)
        with pytest.raises(UsageError) as info:
            check_replaceable(path)
        assert info.value.file == str(path) and snapshot(path.parent) == before
        return info.value.message

    check_replaceable(older("built", None))
    assert "demonstrations imported from simulated study" in refused(older("no-results"))
    assert "demonstrations imported from simulated study" in refused(older("given", "behaviors.db"))

    def learned_from(repo: Repository) -> None:  # the user's import, then `study --db ... --out x`
        ingest(repo)
        repo.add_model("cart", "cart", "x/models/cart.skops")  # trained on every batch there

    assert "(demonstrations imported from sessions_copy/anna-invite)" in refused(older("learned", None, learned_from))


def test_a_file_that_is_no_repository_is_not_replaced(tmp_path) -> None:
    """A ``behaviors.db`` that cannot be read as a repository is not the study's to replace either."""
    from assistlearn.errors import UsageError
    from assistlearn.experiments.replacing import check_replaceable

    junk = tmp_path / "behaviors.db"
    junk.write_text("my own database\n")
    with pytest.raises(UsageError) as info:
        check_replaceable(junk)
    assert str(info.value).startswith(f"{junk}: ") and "another --out" in info.value.message

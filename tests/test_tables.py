"""Tables (``assistlearn._tables``) and their printing by the commands: 80 columns, ids whole,
``--format table|json|csv``, and progress bars that keep their count and time at 80 columns."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest
from rich.console import Console

from assistlearn._tables import Column, Shown, Table, tables_csv
from assistlearn.cli._common import _Bars, _bars
from assistlearn.cli import app
from cli_support import RUNNER, assert_ok, run

LONG_ID = "session-2026-12-15-caregiver-anna-kitchen-7"


def _table(text: str = "Can you remember the next step? It is to pour the boiling water into the cup.") -> Table:
    columns = (Column("id", "id", "what replay takes", left=True), Column("n", "n", fmt="{:.1f}"),
               Column("text", "text", left=True, wrap=True))
    return Table("a question", columns, ((LONG_ID, 1.25, text), ("b", None, Shown("raw", "shown"))), note="A note.")


def test_two_columns_with_one_header_are_refused() -> None:
    with pytest.raises(ValueError, match="same header"):
        Table("t", (Column("a", "paper"), Column("b", "paper")), ())


def test_text_fits_the_width_and_keeps_ids_whole() -> None:
    text = _table().to_text(70)
    lines = text.splitlines()
    assert max(map(len, lines)) <= 70, text
    assert LONG_ID in text
    assert lines[0] == "a question" and lines[1].split() == ["id", "n", "text"]
    assert "1.2" in lines[2] and lines[-2].split() == ["b", "-", "shown"]
    assert "id: what replay takes." in " ".join(lines) and text.rstrip().endswith("A note.")
    # the wrapped text is all there, in order
    assert "pour the boiling water" in " ".join(" ".join(line.split()) for line in lines)


def test_wide_characters_are_counted_by_the_cells_they_take() -> None:
    # An emoji and CJK characters take two terminal cells each: counted as one, the columns after
    # them slid out of line and a row passed the width.
    from rich.cells import cell_len

    columns = (Column("id", "id", left=True), Column("n", "n"), Column("text", "text", left=True, cut=True),
               Column("more", "more", left=True, wrap=True))
    rows = (("tea ☕-a", 7, "お茶を入れる " * 8, "お茶を入れましょう " * 6), ("plain-b", 22, "short", "short"))
    text = Table("wide", columns, rows).to_text(60)
    lines = text.splitlines()
    assert max(map(cell_len, lines)) <= 60, text
    # the second column ends in the same cell on every row
    ends = {cell_len(line[: line.index(str(n)) + len(str(n))]) for line, n in ((lines[2], 7), (lines[-1], 22))}
    assert len(ends) == 1, text
    assert "…" in lines[2]  # the cut column is cut, the wrapped one all there
    assert "".join("".join(line.split()) for line in lines[2:-1]).count("お茶を入れましょう") == 6


def test_json_and_csv_hold_the_raw_values() -> None:
    data = _table().to_dict()
    assert data["rows"][0] == {"id": LONG_ID, "n": 1.25, "text": _table().rows[0][2]}
    assert data["rows"][1]["text"] == "raw" and data["rows"][1]["n"] is None
    rows = list(csv.DictReader(io.StringIO(tables_csv([_table()]))))
    assert rows[0]["id"] == LONG_ID and rows[0]["n"] == "1.25" and rows[1]["n"] == "-"
    two = list(csv.DictReader(io.StringIO(tables_csv([_table(), Table("other", (Column("x", "x"),), ((1,),))]))))
    assert [r["table"] for r in two] == ["a question", "a question", "other"] and two[2]["x"] == "1"


def test_optimum_prints_json_and_csv_on_stdout_alone() -> None:
    result = run("optimum", "--user", "user1", "--format", "json")
    assert_ok(result)
    tables = json.loads(result.stdout)
    assert tables[0]["rows"][0].keys() >= {"step", "functioning", "activity", "behavior", "speech", "movement"}
    assert "expected cumulative reward" in result.stderr
    assert tables[-1]["title"] == "The optimum of each phase"
    assert tables[-1]["rows"] == [{"from_episode": 0, "expected_return": 1.0, "return_std": 0.0,
                                   "discounted_value": tables[-1]["rows"][0]["discounted_value"]}]
    rows = list(csv.DictReader(io.StringIO(run("optimum", "--user", "user1", "--format", "csv").stdout)))
    assert rows and rows[0]["step"] == "invite"
    bad = run("optimum", "--format", "yaml")
    assert bad.exit_code == 2 and "yaml" in bad.output


def test_repo_list_shows_whole_ids_in_80_columns(demos_file, tmp_path) -> None:
    db = tmp_path / "r.db"
    assert_ok(run("repo", "import", demos_file, "--db", db))
    out = run("repo", "list", "--db", db, env={"COLUMNS": "80"})
    assert_ok(out)
    lines = out.stdout.splitlines()
    assert max(map(len, lines)) <= 80, out.stdout
    listed = json.loads(run("repo", "list", "--db", db, "--format", "json").stdout)[0]["rows"]
    assert listed and all(r["id"] in out.stdout for r in listed)
    # every id is a whole word of some line (never cut to "tea-ma…")
    words = {w for line in lines for w in line.split()}
    assert {r["id"] for r in listed} <= words
    assert "…" not in out.stdout


def test_progress_keeps_its_count_and_time_at_80_columns() -> None:
    buffer = io.StringIO()
    progress = _bars(Console(file=buffer, width=80, force_terminal=True, color_system=None))
    with progress:
        bars = _Bars(progress)
        bars.stage("personalization with all 81 labeled behaviors (the paper's premise)", 60000)
        bars.advance(1234)
        progress.refresh()
        shown = buffer.getvalue()
        bars.close()
    last = [line for line in shown.replace("\r", "\n").splitlines() if "1234" in line][-1]
    assert "1234/60000" in last and "0:00:0" in last, last
    assert "…" in last  # the description is what gives way
    assert "done in" in buffer.getvalue()


def test_columns_close_up_to_one_space_before_going_past_the_width() -> None:
    columns = tuple(Column(f"k{i}", f"header{i}") for i in range(10))  # 10 x 7 characters
    table = Table("t", columns, (tuple(range(10)),))
    assert max(map(len, table.to_text(80).splitlines())) <= 80  # 88 with two spaces, 79 with one
    assert "header0  header1" in table.to_text(100)


def test_a_wrap_column_that_cannot_narrow_enough_leaves_one_space_between_columns() -> None:
    # Two spaces apart only if the table fits once its wrap and cut columns are as narrow as
    # they go: a short one (here 12 cells, under the 16 it may narrow to) cannot make room.
    columns = (Column("kind", "kind", left=True, wrap=True), Column("note", "note", left=True, cut=True),
               *(Column(f"k{i}", f"header{i}") for i in range(7)))
    for first in ("x" * 12, "x" * 40, "a few words of free text, " * 3):
        table = Table("t", columns, ((first, "short", *range(7)),))
        text = table.to_text(80)
        assert max(map(len, text.splitlines())) <= 80, text
    assert "header0  header1" in Table("t", columns, (("x", "y", *range(7)),)).to_text(100)


def test_optimum_keeps_ids_of_255_characters_whole_in_80_columns(tmp_path) -> None:
    # A step and a behavior id as long as an id may be (MAX_NAME): the table was 300 columns wide.
    step, behavior = "tidy_" + "t" * 250, "instruct_" + "i" * 246
    text = (Path(__file__).parents[1] / "examples" / "activities" / "tooth-brushing.yaml").read_text(encoding="utf-8")
    activity = tmp_path / "long.yaml"
    activity.write_text(text.replace("{id: tidy,", f"{{id: {step},").replace("instruct", behavior), encoding="utf-8")
    out = RUNNER.invoke(app, ["optimum", "--user", "user1", "--activity", str(activity)], env={"COLUMNS": "80"})
    assert_ok(out)
    lines = out.stdout.splitlines()
    assert max(map(len, lines)) <= 80, out.stdout
    head = next(i for i, line in enumerate(lines) if line.startswith("step "))
    ends = [lines[head].index(h) for h in ("functioning", "optimal behavior", "speech")]
    steps = "".join(line[:ends[0]].strip() for line in lines[head + 1:])  # each column's lines, joined
    behaviors = "".join(line[ends[1]:ends[2]].strip() for line in lines[head + 1:])
    assert step in steps and behavior in behaviors and "…" not in out.stdout  # broken across lines, whole

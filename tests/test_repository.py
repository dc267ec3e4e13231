"""Tests of the behavior repository: round trips, queries, transactions and refusing foreign files.

On both back ends: the ``new_db`` fixture (conftest.py) gives each test an SQLite file and a
database on the session's own PostgreSQL server. What only an SQLite file can show (its bytes
left untouched, a path without a URL) runs on SQLite alone.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from memory_support import traced_peak
from repository_support import make_demo, same_records, sql
from sqlalchemy import create_engine, delete, event, inspect, text

from assistlearn.demonstrations.record import JOINT_NAMES, Demonstration, Utterance
from assistlearn.errors import DemonstrationError, RepositoryError
from assistlearn.repository import Repository
from assistlearn.repository.models import Base
from assistlearn.repository.store import FRAMES_PER_INSERT
from assistlearn.states import ActivityState, FunctioningState, MovementLabel, SpeechLabel
from names_support import name_characters

# -- building records ---------------------------------------------------------------
# No NUL: PostgreSQL cannot store it in text, so the repository refuses it (a test below); and a
# name or an id holds printable characters only (_text.name_problem: no control or bidi character).
text_characters = st.characters(codec="utf-8", exclude_characters="\x00")
names = st.text(name_characters, min_size=1, max_size=12)
finite = st.floats(allow_nan=False, allow_infinity=False)
utterances = st.builds(
    lambda start, length, text, audio: Utterance(start, start + length, text, audio),
    st.floats(0, 1e4), st.floats(0, 100), st.text(text_characters, max_size=30),
    st.none() | names,
)
demonstrations = st.builds(
    Demonstration,
    id=names,
    demonstrator=names,
    activity=names,
    number=st.integers(0, 10**6),
    behavior=names,
    step=names,
    functioning=st.sampled_from(FunctioningState),
    activity_state=st.sampled_from(ActivityState),
    utterances=st.lists(utterances, max_size=3).map(tuple),
    joints=st.integers(1, 20).flatmap(lambda n: arrays(np.float64, (n, 6), elements=finite)),
    rate_hz=st.floats(1, 1000),
    usable=st.booleans(),
    unusable_reason=st.none() | names,
    speech_label=st.none() | st.sampled_from(SpeechLabel),
    movement_label=st.none() | st.sampled_from(MovementLabel),
)
batches = st.lists(demonstrations, max_size=6, unique_by=lambda d: d.id)


def emptied(repo: Repository) -> Repository:
    """``repo`` with every row deleted (children first), as new: one database serves many examples."""
    with repo._engine.begin() as conn:
        for table in reversed(Base.metadata.sorted_tables):
            if table.name not in ("assistlearn_meta", "alembic_version"):
                conn.execute(delete(table))
    return repo


@pytest.fixture
def repo(new_db):
    with Repository(new_db()) as r:
        yield r


@pytest.fixture
def pair(new_db):
    """Two repositories on the back end of the test, to be emptied by each example (SQLite's in memory)."""
    urls = [new_db(), new_db()]
    urls = ["sqlite://", "sqlite://"] if urls[0].startswith("sqlite") else urls
    with Repository(urls[0]) as first, Repository(urls[1]) as second:
        yield first, second


@pytest.fixture
def stored(repo):
    demos = [
        make_demo("a1", demonstrator="ann", behavior="motivate", speech_label=SpeechLabel.ASSERTIVE,
                  movement_label=MovementLabel.HIGH),
        make_demo("a2", demonstrator="ann", behavior="motivate", speech_label=SpeechLabel.ASSERTIVE,
                  movement_label=MovementLabel.HIGH, functioning=FunctioningState.APATHETIC),
        make_demo("b1", demonstrator="bob", behavior="correct", step="add_sugar",
                  activity_state=ActivityState.INCORRECT, speech_label=SpeechLabel.SUGGESTIVE,
                  movement_label=MovementLabel.LOW),
        make_demo("b2", demonstrator="bob", behavior="correct", usable=False, unusable_reason="occluded",
                  speech_label=SpeechLabel.SUGGESTIVE, movement_label=MovementLabel.LOW),
        make_demo("c1", demonstrator="cy", activity="hand-washing", behavior="motivate"),
    ]
    repo.import_demonstrations(demos, source="study.jsonl")
    return demos


# -- round trips ----------------------------------------------------------------------


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.function_scoped_fixture])
@given(batch=batches)
def test_import_export_import_gives_identical_records(pair, batch):
    first, second = map(emptied, pair)
    assert first.import_demonstrations(batch) == len(batch)
    exported = first.export()
    assert same_records(exported, batch)
    second.import_demonstrations(exported)
    assert same_records(second.export(), exported)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(batch=batches)
def test_dicts_import_like_records(repo, batch):
    emptied(repo).import_demonstrations([d.to_dict() for d in batch])
    assert same_records(repo.export(), batch)


def test_a_nul_character_is_refused_on_every_back_end(repo):
    with pytest.raises(DemonstrationError) as info:
        repo.import_demonstrations([make_demo("x", behavior="moti\x00vate")])
    assert (info.value.record, info.value.field) == ("x", "behavior")
    assert repo.count() == 0


def test_export_keeps_import_order_across_batches(repo):
    repo.import_demonstrations([make_demo("z"), make_demo("m")])
    repo.import_demonstrations([make_demo("a")])
    assert [d.id for d in repo.export()] == ["z", "m", "a"]
    assert [(b.source, b.count) for b in repo.imports()] == [(None, 2), (None, 1)]


def test_a_long_track_is_stored_a_chunk_of_frames_at_a_time(repo):
    """Its frames as rows of Python objects are about 20 times its angles' bytes: made and sent a chunk at
    a time, an import's memory grows with the track by a few copies of the angles only."""
    n = 10 * FRAMES_PER_INSERT

    def peak(frames: int) -> int:
        demo = make_demo(f"long{frames}", joints=np.random.default_rng(frames).uniform(-1.5, 1.5, (frames, 6)))
        _, peak = traced_peak(lambda: repo.import_demonstrations([demo]))
        assert same_records([repo.get(demo.id)], [demo])  # every chunk, in order
        return peak

    peak(FRAMES_PER_INSERT + 1)  # the first import also sets up what every later one reuses
    grown = peak(2 * n) - peak(n)
    assert grown < 4 * n * 6 * 8, f"{n} more frames took {grown / (n * 48):.1f} x their angles' bytes more"


def test_file_path_and_sqlite_url_open_the_same_repository(tmp_path):
    path = tmp_path / "behaviors.db"
    demos = [make_demo("x"), make_demo("y", speech_label=SpeechLabel.OTHER)]
    with Repository(path) as repo:
        repo.import_demonstrations(demos, source="s.jsonl")
        model = repo.add_model("tree", "cart", "models/tree.skops", {"max_depth": 4}, {"accuracy": 0.93})
        repo.set_setting("movement_thresholds", {"high": 0.8, "low": 0.2})
    with Repository(f"sqlite:///{path}", create=False) as repo:
        assert same_records(repo.export(), demos)
        assert [m.id for m in repo.models()] == [model]
        assert repo.get_setting("movement_thresholds") == {"high": 0.8, "low": 0.2}
        assert repo.location == str(path)


def test_joint_frames_are_rows_queryable_in_sql(new_db):
    url = new_db()
    demo = make_demo("x")
    with Repository(url) as repo:
        repo.import_demonstrations([demo])
    engine = create_engine(url)
    columns = [c["name"] for c in inspect(engine).get_columns("joint_frames")][2:]
    engine.dispose()
    (n, mean), = sql(url, "SELECT count(*), avg(left_shoulder) FROM joint_frames")
    assert columns == list(JOINT_NAMES)
    assert n == len(demo.joints)
    assert mean == pytest.approx(demo.joints[:, 0].mean())


# -- queries ----------------------------------------------------------------------------


@pytest.mark.parametrize(("filters", "ids"), [
    ({}, ["a1", "a2", "b1", "b2", "c1"]),
    ({"behavior": "motivate"}, ["a1", "a2", "c1"]),
    ({"speech": "assertive"}, ["a1", "a2"]),
    ({"speech": SpeechLabel.SUGGESTIVE, "movement": "low"}, ["b1", "b2"]),
    ({"movement": MovementLabel.HIGH}, ["a1", "a2"]),
    ({"demonstrator": "bob"}, ["b1", "b2"]),
    ({"demonstrator": ["ann", "cy"]}, ["a1", "a2", "c1"]),
    ({"step": "add_sugar"}, ["b1"]),
    ({"functioning": "apathetic"}, ["a2"]),
    ({"activity_state": ActivityState.INCORRECT}, ["b1"]),
    ({"usable": False}, ["b2"]),
    ({"usable": True, "behavior": "correct"}, ["b1"]),
    ({"activity": "hand-washing"}, ["c1"]),
    ({"labeled": False}, ["c1"]),
    ({"behavior": "nothing-like-it"}, []),
])
def test_each_filter_selects_its_demonstrations(repo, stored, filters, ids):
    found = repo.demonstrations(**filters)
    assert [d.id for d in found] == ids
    assert repo.count(**filters) == len(ids)
    by_id = {d.id: d for d in stored}
    assert all(d == by_id[d.id] for d in found)


@pytest.mark.parametrize("filters", [{"speech": "shouty"}, {"functioning": "asleep"}, {"usable": "yes"},
                                     {"behavior": 3}])
def test_bad_filters_are_value_errors(repo, stored, filters):
    with pytest.raises(ValueError):
        repo.demonstrations(**filters)
    with pytest.raises(ValueError):
        repo.count(**filters)


def test_unknown_filters_are_type_errors(repo):
    with pytest.raises(TypeError):
        repo.demonstrations(colour="red")
    with pytest.raises(TypeError):
        repo.count(colour="red")


def test_a_query_loads_frames_in_one_statement_whatever_the_number_of_demonstrations(repo):
    repo.import_demonstrations([make_demo(f"d{i}") for i in range(40)])
    statements = []
    event.listen(repo._engine, "before_cursor_execute", lambda *args: statements.append(args[2]))
    assert len(repo.demonstrations()) == 40
    assert len(statements) == 3  # demonstrations, utterances, joint frames
    assert sum("joint_frames" in s for s in statements) == 1


def test_get_and_missing_id(repo, stored):
    assert repo.get("b1") == stored[2]
    with pytest.raises(RepositoryError, match="nope"):
        repo.get("nope")


def test_labeled_behaviors_counts_and_demonstrators(repo, stored):
    assert repo.labeled_behaviors() == {
        ("correct", "suggestive", "low"): 1,
        ("motivate", "assertive", "high"): 2,
    }
    assert repo.labeled_behaviors(usable_only=False)[("correct", SpeechLabel.SUGGESTIVE, MovementLabel.LOW)] == 2
    assert repo.labeled_behaviors(activity="hand-washing") == {}
    assert repo.demonstrators() == ["ann", "bob", "cy"]


def test_set_labels_in_one_transaction(repo, stored):
    assert repo.set_labels({"c1": ("other", MovementLabel.MEDIUM), "a1": (None, None)}) == 2
    assert (repo.get("c1").speech_label, repo.get("c1").movement_label) == (SpeechLabel.OTHER, MovementLabel.MEDIUM)
    assert repo.get("a1").speech_label is None
    before = repo.export()
    with pytest.raises(RepositoryError, match="ghost"):
        repo.set_labels({"a2": ("other", "low"), "ghost": ("other", "low")})
    with pytest.raises(DemonstrationError) as info:
        repo.set_labels({"a2": ("other", "wild")})
    assert (info.value.record, info.value.field) == ("a2", "labels.movement")
    assert repo.export() == before


# -- transactions -------------------------------------------------------------------


def _nan_joints() -> np.ndarray:
    joints = np.zeros((5, 6))
    joints[3, 2] = np.nan
    return joints


@pytest.mark.parametrize(("bad", "record", "field"), [
    (make_demo("a1"), "a1", "id"),  # already in the repository
    (make_demo("new", joints=_nan_joints()), "new", "joints.3.left_elbow_yaw"),
    (make_demo("new", joints=np.zeros((5, 4))), "new", "joints"),
    (make_demo("new", joints=np.zeros((0, 6))), "new", "joints"),
    (make_demo("new", speech_label="shouty"), "new", "labels.speech"),
    (make_demo("new", functioning="sleepy"), "new", "scenario.functioning"),
    (make_demo("new", utterances=(Utterance(2.0, 1.0, "backwards"),)), "new", "utterances.0.end"),
    (make_demo("new", number=True), "new", "number"),
    (make_demo("", behavior="x"), 1, "id"),
])
def test_a_bad_record_rejects_the_whole_batch(repo, stored, bad, record, field):
    before, imports = repo.export(), repo.imports()
    with pytest.raises(DemonstrationError) as info:
        repo.import_demonstrations([make_demo("fine"), bad, make_demo("fine-too")], source="more.jsonl")
    assert (info.value.record, info.value.field, info.value.file) == (record, field, "more.jsonl")
    assert same_records(repo.export(), before)
    assert repo.imports() == imports


def test_a_duplicate_within_the_batch_rejects_it(repo):
    with pytest.raises(DemonstrationError, match="twice") as info:
        repo.import_demonstrations([make_demo("x"), make_demo("y"), make_demo("x")])
    assert info.value.record == "x"
    assert repo.export() == [] and repo.imports() == []


def test_held_names_the_ids_an_import_would_refuse_in_the_order_given(repo, stored):
    asked = ["zz", "b1", *(f"new-{i}" for i in range(600)), "a1", "b1"]  # past one query's chunk of ids
    assert repo.held(asked) == ["b1", "a1"] and repo.held([]) == []
    with pytest.raises(DemonstrationError, match="already in the repository") as info:
        repo.import_demonstrations([make_demo("zz"), make_demo("b1")])
    assert info.value.record == "b1"


def test_a_malformed_dict_names_its_field(repo):
    record = make_demo("x").to_dict()
    del record["behavior"]
    with pytest.raises(DemonstrationError) as info:
        repo.import_demonstrations([record])
    assert (info.value.record, info.value.field) == ("x", "behavior")
    with pytest.raises(DemonstrationError):
        repo.import_demonstrations(["not a record"])


def test_import_is_a_handful_of_statements(repo):
    statements = []
    event.listen(repo._engine, "before_cursor_execute", lambda *args: statements.append(args[2]))
    repo.import_demonstrations([make_demo(f"d{i}") for i in range(270)])
    assert len(statements) < 15  # executemany for utterances and frames, not one insert per row


# -- models and settings --------------------------------------------------------------------


def test_models_round_trip(repo, stored):
    repo.import_demonstrations([make_demo("later")])
    batches = [b.id for b in repo.imports()]
    cart = repo.add_model("tree", "cart", "out/tree.skops", {"max_depth": None, "criterion": "gini"},
                          {"accuracy": 0.93, "tpr": {"ask_sugar": 0.417}}, trained_on=batches[:1])
    policy = repo.add_model("user-1", "q_policy", Path("out/q.npz"), {"alpha": 0.3, "gamma": 0.8}, [1, 2])
    models = repo.models()
    assert [m.id for m in models] == [cart, policy]
    assert models[0].params == {"max_depth": None, "criterion": "gini"}
    assert models[0].metrics["tpr"] == {"ask_sugar": 0.417}
    assert models[0].trained_on == tuple(batches[:1])
    assert models[1].trained_on == tuple(batches)  # default: everything imported so far
    assert models[1].uri == "out/q.npz" and models[1].created.tzinfo is not None
    assert [m.name for m in repo.models(kind="q_policy")] == ["user-1"]
    with pytest.raises(ValueError, match="JSON"):
        repo.add_model("bad", "cart", "x", {"nan": float("nan")})
    with pytest.raises(ValueError, match="import batch"):
        repo.add_model("bad", "cart", "x", trained_on=[999])
    assert len(repo.models()) == 2


def test_an_older_studys_curves_are_read_as_learning_curves(new_db):
    # Older studies recorded curves.json as "q_policies" of kind "q_policy"; no policy is in it.
    url = new_db()
    with Repository(url) as repo:
        old = repo.add_model("q_policies", "q_policy", "out/curves.json")
        mine = repo.add_model("user-1", "q_policy", "out/q.npz")  # a policy of that kind stays one
        assert [(m.id, m.kind) for m in repo.models()] == [(old, "learning_curves"), (mine, "q_policy")]
        assert [m.id for m in repo.models("learning_curves")] == [old]
        assert [m.id for m in repo.models("q_policy")] == [mine]
    assert sql(url, "SELECT kind FROM models ORDER BY id") == [("q_policy",), ("q_policy",)]  # rows as written


def test_settings_round_trip(repo):
    assert repo.get_setting("movement_thresholds") is None
    assert repo.get_setting("movement_thresholds", {"high": 1.0}) == {"high": 1.0}
    repo.set_setting("movement_thresholds", {"high": 0.8, "low": 0.2})
    repo.set_setting("movement_thresholds", {"high": 0.7, "low": 0.1})
    repo.set_setting("segmenter", ["webrtcvad", 3])
    assert repo.get_setting("movement_thresholds") == {"high": 0.7, "low": 0.1}
    assert repo.settings() == {"movement_thresholds": {"high": 0.7, "low": 0.1}, "segmenter": ["webrtcvad", 3]}
    with pytest.raises(ValueError):
        repo.set_setting("bad", object())

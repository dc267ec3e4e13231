"""Users' policies in the repository (agents.stored over repository.policies): round trip, replacing,
corrupt bytes, older repositories."""

from __future__ import annotations

import sqlite3

import numpy as np
import pytest

from assistlearn.agents.candidates import CandidateSpec
from assistlearn.agents.qlearning import QLearningUCB
from assistlearn.agents.stored import agent_bytes, load_stored_agent, save_agent
from assistlearn.errors import ModelFileError
from assistlearn.repository import Repository, load_policy, save_policy
from assistlearn.repository.migrating import BASELINE
from assistlearn.repository.opening import upgrade_repository
from assistlearn.users import AssistanceEnv


@pytest.fixture
def agent(tiny_activity, tiny_model) -> QLearningUCB:
    learner = QLearningUCB(CandidateSpec.all_actions(tiny_activity), seed=4)
    learner.learn(AssistanceEnv(tiny_activity, tiny_model(0.9).profile), 3, env_seed=4)
    return learner


def same_agent(a: QLearningUCB, b: QLearningUCB) -> bool:
    # Not the bytes: a zip entry carries the time it was written.
    return ((a.config, a.seed, a.episodes) == (b.config, b.seed, b.episodes)
            and all(np.array_equal(getattr(a, n), getattr(b, n)) for n in ("q", "counts", "helped", "depth", "keys")))


def test_a_policy_round_trips_and_is_replaced(agent, tmp_path) -> None:
    db = tmp_path / "behaviors.db"
    with Repository(db) as repo:
        assert load_stored_agent(repo, "user1", "tiny") is None
        first = save_agent(repo, "user1", "tiny", agent, turns=7, sessions=1)
        agent.q[0, 0] += 1.0
        second = save_agent(repo, "user1", "tiny", agent, turns=9, sessions=2)
        save_agent(repo, "user2", "tiny", QLearningUCB(agent.spec, seed=0), turns=0, sessions=0)
    with Repository(db, create=False) as repo:  # it is in the database, not in memory
        loaded, info = load_stored_agent(repo, "user1", "tiny")
        assert load_stored_agent(repo, "user1", "tea-making") is None
        stored = load_policy(repo, "user2", "tiny")  # the repository's own record: bytes it never reads
        assert (stored.record, stored.info.size) == ("user2/tiny", len(stored.npz))
    assert same_agent(loaded, agent) and loaded.episodes == agent.episodes == 3
    assert (info.user, info.activity, info.turns, info.sessions) == ("user1", "tiny", 9, 2)
    assert info.updated.tzinfo is not None and info.updated >= first.updated and info == second
    assert info.size == len(agent_bytes(agent))  # the same arrays; only the zip times differ
    with sqlite3.connect(db) as conn:
        assert conn.execute("SELECT user, turns FROM policies ORDER BY user").fetchall() == [("user1", 9), ("user2", 0)]
    conn.close()


@pytest.mark.parametrize("kwargs, match", [
    ({"user": ""}, "user"), ({"activity": "x" * 256}, "activity"),
    ({"turns": -1}, "turns"), ({"sessions": 1.5}, "sessions"), ({"npz": "not bytes"}, "npz"),
])
def test_bad_arguments_are_value_errors(agent, kwargs, match) -> None:
    with Repository(":memory:") as repo:
        with pytest.raises(ValueError, match=match):
            save_policy(repo, **({"user": "u", "activity": "a", "npz": agent_bytes(agent), "turns": 0, "sessions": 0}
                                 | kwargs))
        assert load_policy(repo, "u", "a") is None


@pytest.mark.parametrize("blob", [b"", b"PK\x03\x04 not a zip", b"\x93NUMPY pickled"])
def test_corrupt_bytes_name_the_repository_record_and_field(agent, tmp_path, blob) -> None:
    db = tmp_path / "behaviors.db"
    with Repository(db) as repo:
        save_agent(repo, "user1", "tiny", agent, turns=1, sessions=1)
    with sqlite3.connect(db) as conn:
        conn.execute("UPDATE policies SET npz = ?", (blob,))
    conn.close()
    with Repository(db) as repo, pytest.raises(ModelFileError) as info:
        load_stored_agent(repo, "user1", "tiny")
    assert str(info.value).startswith(f"{db}: record user1/tiny: field 'policies.npz': stored policy is corrupt: ")
    assert "\n" not in str(info.value)


def test_a_repository_made_before_the_policies_table_gets_it(agent, tmp_path) -> None:
    db = tmp_path / "older.db"
    Repository(db).close()
    with sqlite3.connect(db) as conn:  # as it was before schema revisions: no alembic_version either
        conn.execute("DROP TABLE policies")
        conn.execute("DROP TABLE alembic_version")
    conn.close()
    assert upgrade_repository(db).before == BASELINE
    with Repository(db, create=False) as repo:
        assert repo.count() == 0
        save_agent(repo, "user1", "tiny", agent, turns=1, sessions=1)
        assert same_agent(load_stored_agent(repo, "user1", "tiny")[0], agent)

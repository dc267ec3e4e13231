"""Users' policies in the repository, on both back ends (``new_db``, conftest.py) (agents.stored over repository.policies): round trip, replacing,
corrupt bytes, older repositories."""

from __future__ import annotations

import numpy as np
import pytest

from assistlearn.agents.candidates import CandidateSpec
from assistlearn.agents.qlearning import QLearningUCB
from assistlearn.agents.stored import agent_bytes, load_stored_agent, save_agent
from assistlearn.errors import ModelFileError
from assistlearn.repository import Repository, load_policy, save_policy
from assistlearn.repository.migrating import BASELINE
from assistlearn.repository.opening import upgrade_repository
from assistlearn.repository.turns import Turn, record_turn, stored_turns, turn_robots
from assistlearn.users import AssistanceEnv
from repository_support import at_baseline, sql


@pytest.fixture
def agent(tiny_activity, tiny_model) -> QLearningUCB:
    learner = QLearningUCB(CandidateSpec.all_actions(tiny_activity), seed=4)
    learner.learn(AssistanceEnv(tiny_activity, tiny_model(0.9).profile), 3, env_seed=4)
    return learner


def same_agent(a: QLearningUCB, b: QLearningUCB) -> bool:
    # Not the bytes: a zip entry carries the time it was written.
    return ((a.config, a.seed, a.episodes) == (b.config, b.seed, b.episodes)
            and all(np.array_equal(getattr(a, n), getattr(b, n)) for n in ("q", "counts", "helped", "depth", "keys")))


def test_a_policy_round_trips_and_is_replaced(agent, new_db) -> None:
    db = new_db()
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
    assert sql(db, 'SELECT "user", turns FROM policies ORDER BY "user"') == [("user1", 9), ("user2", 0)]


@pytest.mark.parametrize("kwargs, match", [
    ({"user": ""}, "user"), ({"activity": "x" * 256}, "activity"),
    ({"turns": -1}, "turns"), ({"sessions": 1.5}, "sessions"), ({"npz": "not bytes"}, "npz"),
])
def test_bad_arguments_are_value_errors(agent, new_db, kwargs, match) -> None:
    with Repository(new_db()) as repo:
        with pytest.raises(ValueError, match=match):
            save_policy(repo, **({"user": "u", "activity": "a", "npz": agent_bytes(agent), "turns": 0, "sessions": 0}
                                 | kwargs))
        assert load_policy(repo, "u", "a") is None


@pytest.mark.parametrize("blob", [b"", b"PK\x03\x04 not a zip", b"\x93NUMPY pickled"])
def test_corrupt_bytes_name_the_repository_record_and_field(agent, new_db, blob) -> None:
    db = new_db()
    with Repository(db) as repo:
        save_agent(repo, "user1", "tiny", agent, turns=1, sessions=1)
    sql(db, "UPDATE policies SET npz = :blob", blob=blob)
    with Repository(db) as repo, pytest.raises(ModelFileError) as info:
        load_stored_agent(repo, "user1", "tiny")
    assert str(info.value).startswith(f"{repo.location}: record user1/tiny: field 'policies.npz': stored policy is corrupt: ")
    assert "\n" not in str(info.value)


def test_a_repository_made_before_the_policies_table_gets_it(agent, new_db) -> None:
    db = new_db()
    at_baseline(db)
    sql(db, "DROP TABLE policies")  # as it was before schema revisions: no alembic_version either
    sql(db, "DROP TABLE alembic_version")
    assert upgrade_repository(db).before == BASELINE
    with Repository(db, create=False) as repo:
        assert repo.count() == 0
        save_agent(repo, "user1", "tiny", agent, turns=1, sessions=1)
        assert same_agent(load_stored_agent(repo, "user1", "tiny")[0], agent)


def test_turns_of_two_robots_are_counted_once_each_and_name_their_robot(agent, new_db) -> None:
    """record_turn learns on the policy as stored: a turn of robot B sees robot A's, and both are kept."""
    seen = []

    def learn(npz):
        seen.append(npz)
        return agent_bytes(agent) if npz is None else npz + b"."  # each turn's bytes: the last ones, one longer

    with Repository(new_db()) as repo:
        for robot, number in (("room1", 1), ("room2", 1), ("room1", 2)):
            info = record_turn(repo, "user1", "tiny", Turn(f"s-{robot}", number, 0, 1, -0.4, 2, False, robot), learn)
        assert seen[0] is None and seen[2] == seen[1] + b"."  # the third turn learned on the second's policy
        assert (info.turns, info.sessions, info.robot) == (3, 2, "room1")
        assert stored_turns(repo) == stored_turns(repo, "user1", "tiny") == 3 and stored_turns(repo, "user2") == 0
        assert turn_robots(repo, "user1", "tiny") == {"room1": 2, "room2": 1}
        assert load_policy(repo, "user1", "tiny").npz == seen[2] + b"."


def test_a_turn_whose_learning_fails_stores_nothing(agent, new_db) -> None:
    def broken(npz):
        raise ModelFileError("stored policy is corrupt")

    with Repository(new_db()) as repo:
        save_agent(repo, "user1", "tiny", agent, turns=4, sessions=1)
        with pytest.raises(ModelFileError):
            record_turn(repo, "user1", "tiny", Turn("s", 1, 0, 1, 0.0, 2, False, "room1"), broken)
        assert stored_turns(repo) == 0 and load_policy(repo, "user1", "tiny").info.turns == 4

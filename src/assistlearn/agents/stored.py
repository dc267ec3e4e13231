"""A user's learned agent kept in the behavior repository.

The repository stores a policy as the bytes of the agent's ``.npz`` file
(:mod:`assistlearn.repository.policies`) and never reads them; this module, in
the layer that knows agents, writes an agent into those bytes
(:meth:`~assistlearn.agents.base.TabularAgent.save`) and reads it back
(:func:`~assistlearn.agents.learners.load_agent`, NumPy arrays and JSON read with
``allow_pickle=False``), so there is one serialization of the agent.
"""

from __future__ import annotations

import io

from ..errors import ModelFileError
from ..repository import PolicyInfo, Repository, load_policy, save_policy
from ..repository.policies import FIELD
from .base import TabularAgent
from .learners import load_agent


def agent_bytes(agent: TabularAgent) -> bytes:
    """The agent's ``.npz`` file (:meth:`TabularAgent.save`) as bytes."""
    buffer = io.BytesIO()
    agent.save(buffer)
    return buffer.getvalue()


def save_agent(repo: Repository, user: str, activity: str, agent: TabularAgent, *, turns: int,
               sessions: int) -> PolicyInfo:
    """Store the user's agent for an activity, replacing the old one, in one transaction.

    ``turns`` and ``sessions`` are the completed turns and sessions it has learned
    from in all; see :func:`~assistlearn.repository.save_policy` for the errors.
    """
    return save_policy(repo, user, activity, agent_bytes(agent), turns=turns, sessions=sessions)


def load_stored_agent(repo: Repository, user: str, activity: str) -> tuple[TabularAgent, PolicyInfo] | None:
    """The user's stored agent for an activity and what is known of it; ``None`` if there is none.

    Raises
    ------
    ModelFileError
        If the stored bytes are not an assistlearn policy, naming the
        repository, the record (``user/activity``) and the field.
    """
    stored = load_policy(repo, user, activity)
    if stored is None:
        return None
    return agent_from_bytes(stored.npz, file=repo.location, record=stored.record), stored.info


def agent_from_bytes(npz: bytes, *, file: str, record: str) -> TabularAgent:
    """The agent whose ``.npz`` file is ``npz``, stored in the repository ``file`` as ``record``.

    Raises
    ------
    ModelFileError
        If the bytes are not an assistlearn policy, naming the file, the record and the field.
    """
    try:
        return load_agent(io.BytesIO(npz), source=file)
    except ModelFileError as exc:
        raise ModelFileError(f"stored policy is corrupt: {exc.message}", file=file, record=record, field=FIELD) from None

"""Shared fixtures: a tiny two-step activity and a user whose optimum is computable by hand."""

from __future__ import annotations

import pytest

from assistlearn.activities import Activity, load_activity
from assistlearn.states import MovementLabel, SpeechLabel
from assistlearn.users import Profile, UserModel

TINY_ACTIVITY = """\
name: tiny
behaviors:
  - {id: do_a, name: Instruct step a}
  - {id: do_b, name: Instruct step b}
  - {id: fix, name: Help a user who is not focused}
steps:
  - {id: a, behavior: do_a, action: do a}
  - {id: b, behavior: do_b, action: do b}
assistance:
  - when: {functioning: focused}
    behavior: step
  - when: {functioning: any}
    behavior: fix
start: {step: a, functioning: focused, activity: idle}
"""


@pytest.fixture(scope="session")
def tiny_activity(tmp_path_factory) -> Activity:
    """Two steps ``a`` -> ``b`` (terminal); 50 states, 27 labeled behaviors.

    The appropriate behavior is the step's own when focused and ``fix`` otherwise.
    """
    path = tmp_path_factory.mktemp("tiny") / "tiny.yaml"
    path.write_text(TINY_ACTIVITY, encoding="utf-8")
    return load_activity(path)


@pytest.fixture(scope="session")
def tiny_model(tiny_activity):
    """``tiny_model(c)``: a noiseless user who complies with probability ``c``.

    Shown the appropriate behavior with assertive speech and high movement, the
    user is focused and completes the step with probability ``c``; with anything
    else, or otherwise, the user gets distracted and idles (reward -0.4). Every
    functioning state of a step is then worth the same, so the optimum has a
    closed form (see ``test_mdp``).
    """

    def build(compliance: float) -> UserModel:
        profile = Profile(
            name="tiny-user",
            preferred_speech=SpeechLabel.ASSERTIVE,
            preferred_movement=MovementLabel.HIGH,
            compliance=compliance,
            partial_success={"speech_only": 0.0, "movement_only": 0.0},
            lapse={"distracted": 1.0, "memory_lapse": 0.0, "misjudgment": 0.0, "apathetic": 0.0},
            persistence=0.0,
            noise=0.0,
        )
        return UserModel.build(tiny_activity, profile)

    return build

"""The optimum over a repository's labeled behaviors when some lapse has no behavior that helps."""

from __future__ import annotations

import numpy as np
import pytest

from assistlearn.errors import UnfinishableError
from assistlearn.states import FunctioningState, label_index
from assistlearn.users import load_profile
from assistlearn.users.mdp import TabularMDP
from assistlearn.users.model import UserModel
from assistlearn.users.optimum import solve


def _mask(tea, profile):
    """Every step's own behavior with the user's labels; the lapses' behaviors only with other labels."""
    focused = {int(b) for b in tea.appropriate[:, FunctioningState.FOCUSED.index]}
    preferred = label_index(*profile.preferred_for(tea.step_ids[0], FunctioningState.FOCUSED))
    allowed = np.zeros(tea.n_actions, bool)
    for a in range(tea.n_actions):
        behavior, label = divmod(a, 9)
        allowed[a] = (label == preferred) == (behavior in focused)
    return np.broadcast_to(allowed, (tea.n_states, tea.n_actions))


def test_a_trap_the_user_never_reaches_does_not_matter(tea):
    # At full compliance the user never lapses, so lapses where nothing helps are never met:
    # the optimum is the activity finished every time (it used to be "complies too rarely").
    profile = load_profile("user1")
    model = UserModel.build(tea, profile, 1.0)
    solution = solve(model, mask=_mask(tea, profile), mdp=TabularMDP.from_model(model))
    assert solution.expected_return == pytest.approx(1.0) and solution.return_std == pytest.approx(0.0)


def test_a_lapse_where_nothing_helps_is_named(tea):
    profile = load_profile("user1")
    model = UserModel.build(tea, profile, 0.9)
    with pytest.raises(UnfinishableError) as info:
        solve(model, mask=_mask(tea, profile))
    message = str(info.value)
    assert "user1 can get stuck at step" in message and "no demonstration of" in message
    assert "(assertive, high)" in message and "complies too rarely" not in message


def _optimum_line(tmp_path, profile_text: str) -> tuple[int, str]:
    """``assistlearn optimum`` on a profile file written with ``profile_text``: exit status and stderr."""
    from cli_support import run

    path = tmp_path / "profile.yaml"
    path.write_text(profile_text, encoding="utf-8")
    done = run("optimum", "--user", path)
    return done.exit_code, done.stderr


def test_a_user_who_seldom_completes_a_step_is_blamed_on_that_field_not_on_compliance(tmp_path):
    # An ordinary compliance and a focused user who almost never completes a step: the line named
    # field 'compliance' ("complies too rarely (compliance 0.9)"), a field that is fine.
    code, stderr = _optimum_line(tmp_path, "name: actresp\npreferred: {speech: suggestive, movement: low}\n"
                                 "compliance: 0.9\nactivity_response:\n"
                                 "  focused: {completed: 1.0e-9, repeating: 0.999999999}\n  apathetic: {completed: 1}\n")
    (line,) = stderr.strip().splitlines()
    assert code == 2 and line.startswith(f"error: {tmp_path / 'profile.yaml'}: field "
                                         "'activity_response.focused.completed': actresp completes a step too rarely")
    assert "compliance" not in line and "almost never finished" in line


def test_a_user_who_seldom_complies_is_still_blamed_on_compliance(tea):
    profile = load_profile("user4")
    with pytest.raises(UnfinishableError) as info:
        solve(UserModel.build(tea, profile, 1e-16))
    assert info.value.field == "compliance" and "complies too rarely (compliance 1e-16)" in info.value.message

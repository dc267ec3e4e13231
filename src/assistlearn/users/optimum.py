"""The optimum of a user model (:mod:`.mdp`'s policy iteration): its policy, values and the
states it reaches, for reports and the convergence criterion; and why there is none when the
activity cannot be finished."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import StuckAt, UnfinishableError
from ..states import N_ACTIVITY, N_FUNCTIONING, ActivityState, FunctioningState
from .drift import Phase, applying_phases
from .mdp import TabularMDP, episode_turns, one_blas_thread, reachable_states
from .model import UserModel
from .profile import Profile


@dataclass(frozen=True)
class OptimalSolution:
    """What the optimum of a user model is, for reports and the convergence criterion."""

    discounted_value: float
    """Optimal expected discounted return from the start state."""
    expected_return: float
    """Expected cumulative (undiscounted) reward per episode of that policy."""
    return_std: float
    """Standard deviation of the cumulative reward per episode of that policy."""
    policy: np.ndarray
    Q: np.ndarray
    optimal_actions: np.ndarray
    """``(S, A)`` bool: the actions within ``1e-9`` of the optimal value in each state."""
    reach: np.ndarray
    """``(S,)`` bool: states reachable from the start when only optimal actions are taken."""
    turns: tuple[float, float]
    """Mean and standard deviation of the turns per episode of that policy (what a simulated episode
    takes, against the simulator's turn limit)."""


def turns_fit(turns: tuple[float, float], max_turns: int, spread: float) -> bool:
    """Whether episodes of ``turns`` (:attr:`OptimalSolution.turns`: mean, standard deviation) fit a
    limit of ``max_turns``: their mean plus ``spread`` deviations (an experiment's episode, a session)."""
    mean, std = turns
    return mean + spread * std <= max_turns


def said_turns(turns: tuple[float, float]) -> str:
    """Episodes of ``turns`` (mean, standard deviation), for a message: ``241 turns on average (std 68)``."""
    mean, std = turns
    return "more turns than a float holds" if math.isinf(mean) else f"{mean:,.0f} turns on average (std {std:,.0f})"


@dataclass(frozen=True)
class Bottleneck:
    """Why even the best help finishes an activity too seldom: the step a user is least likely to get
    past in a turn, and the profile's field that makes it so."""

    step: str
    """The step's id."""
    chance: float
    """The best chance per turn, over the step's states and the allowed labeled behaviors, that the
    user gets past it: focused after the behavior shown, and the step completed."""
    field: str
    """The smaller factor of :attr:`chance`: ``compliance`` (the user seldom follows the behavior
    shown; ``drift.J.compliance`` in a phase whose drift entry set it) or
    ``activity_response.focused.completed`` (a focused user seldom completes the step)."""
    value: float
    """That field's value in the profile."""

    @property
    def by_compliance(self) -> bool:
        """Whether the cause is the compliance (:attr:`field` ``compliance`` or ``drift.J.compliance``)."""
        return self.field.rsplit(".", 1)[-1] == "compliance"

    def said(self, name: str) -> str:
        """The user and the cause, for a message."""
        if self.by_compliance:
            return f"{name} complies too rarely (compliance {self.value:g})"
        return (f"{name} completes a step too rarely even when focused ({self.field} {self.value:g}; with the best "
                f"help, at most {self.chance:.3g} a turn gets them past step {self.step!r})")


def bottleneck(model: UserModel, allowed: np.ndarray) -> Bottleneck:
    """The step the user gets past least often with the best of the ``allowed`` ``(S, A)`` labeled
    behaviors, and which of the two factors of getting past it is the smaller.

    A user gets past a step when, after the behavior shown, they are focused (the compliance, for
    the right behavior and labels) and have completed it (``activity_response.focused.completed``,
    mixed with the profile's noise). Over each step's states the best chance is the one the episode
    leaves it by; the slowest step's smaller factor is the cause.
    """
    act = model.activity
    focus = model.T_fnc[:, :, :, FunctioningState.FOCUSED.index]  # (f, k, a)
    done = model.T_ac[FunctioningState.FOCUSED.index, :, :, ActivityState.COMPLETED.index]  # (ac, k)
    best: dict[int, tuple[float, float, float]] = {}  # step -> (chance, focusing, completing)
    for s in range(act.n_states):
        k, f, ac = act.decode(s)
        pf = float(np.max(focus[f.index, k], where=allowed[s], initial=0.0))
        pc = float(done[ac.index, k])
        if k not in best or pf * pc > best[k][0]:
            best[k] = (pf * pc, pf, pc)
    k = min(best, key=lambda j: best[j][0])
    chance, pf, pc = best[k]
    if pc < pf:
        field = "activity_response.focused.completed"
        return Bottleneck(act.step_ids[k], chance, field, model.profile.activity_response["focused"].get("completed", 0.0))
    return Bottleneck(act.step_ids[k], chance, model.profile.compliance_origin, model.profile.compliance)


def optimal_support(mdp: TabularMDP, Q: np.ndarray, atol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """The optimal actions of ``Q`` and the states an optimal policy can reach."""
    best = Q.max(axis=1, keepdims=True)
    optimal = np.isfinite(Q) & (Q >= best - atol)
    reach = np.zeros(mdp.n_states, dtype=bool)
    reach[mdp.start] = True
    frontier = [mdp.start]
    while frontier:
        s = frontier.pop()
        nxt = np.flatnonzero((mdp.P[s, optimal[s]] > 0).any(axis=0) & ~reach)
        reach[nxt] = True
        frontier.extend(nxt.tolist())
    return optimal, reach


@one_blas_thread
def solve(
    model: UserModel, gamma: float = 0.8, mask: np.ndarray | None = None, mdp: TabularMDP | None = None
) -> OptimalSolution:
    """Optimal policy of a user model over the allowed labeled behaviors ``mask``.

    ``mdp``: the model's tables if the caller already built them (to measure
    greedy policies with :func:`policy_return` against this optimum without
    building them twice); by default they are built here.
    """
    mdp = TabularMDP.from_model(model) if mdp is None else mdp
    _check_finishable(model, mdp, mask)
    V, Q = mdp.policy_iteration(gamma, mask)
    policy = mdp.greedy_policy(Q)
    try:
        mean, std = mdp.evaluate(policy, gamma=1.0, reached=True)
    except ValueError:  # finishable, but so rarely that the expected return is beyond a float's precision
        _check_no_trap(model, mdp, mask, policy)  # or never, from a state the user may lapse into
        slow = bottleneck(model, np.ones(mdp.P_exit.shape, bool) if mask is None else np.asarray(mask, bool))
        raise UnfinishableError(f"{slow.said(model.profile.name)} for the expected return of an episode to be "
                                "computed: the activity is almost never finished", file=model.profile.source,
                                field=slow.field) from None
    optimal, reach = optimal_support(mdp, Q)
    return OptimalSolution(float(V[mdp.start]), float(mean[mdp.start]), float(std[mdp.start]), policy, Q, optimal, reach,
                           episode_turns(mdp, policy))


def check_complies(profile: Profile) -> None:
    """:class:`UnfinishableError` if the user of ``profile`` (one phase's) never follows any behavior
    (compliance 0), and so can never finish, whatever the robot shows and the repository holds; it
    names the profile's field that set the compliance (``compliance``, ``drift.J.compliance``)."""
    if profile.compliance == 0:
        raise UnfinishableError(f"with compliance 0, {profile.name} never follows any behavior and can never "
                                "finish the activity", file=profile.source, field=profile.compliance_origin)


def check_phases_comply(phases: tuple[Phase, ...]) -> None:
    """:func:`check_complies` for each of a user's phases that applies (:func:`.drift.applying_phases`)."""
    for j in applying_phases(phases):
        check_complies(phases[j].model.profile)


def _check_finishable(model: UserModel, mdp: TabularMDP, mask: np.ndarray | None) -> None:
    """:class:`UnfinishableError` naming the first step no allowed behavior gets the user through.

    The activity can be finished when the episode's end is reachable from the start
    through allowed actions; a repository that lacks every variant that helps at
    some step (the user's labels of the step's own behavior) cannot.
    """
    allowed = np.ones(mdp.P_exit.shape, bool) if mask is None else np.asarray(mask, bool)
    step = np.arange(mdp.n_states) // (N_FUNCTIONING * N_ACTIVITY)
    seen = np.zeros(mdp.n_states, bool)
    seen[mdp.start] = True
    frontier = [mdp.start]
    while frontier:
        s = frontier.pop()
        if (mdp.P_exit[s, allowed[s]] > 0).any():
            return
        for s2 in np.flatnonzero((mdp.P[s, allowed[s]] > 0).any(axis=0) & ~seen):
            seen[s2] = True
            frontier.append(int(s2))
    check_complies(model.profile)
    act, k = model.activity, int(step[seen].max())
    behavior = act.appropriate_behavior(k, "focused")
    speech, movement = model.profile.preferred_for(act.step_ids[k], FunctioningState.FOCUSED)
    raise UnfinishableError(
        f"with the labeled behaviors available, {model.profile.name} can never get past step "
        f"{act.step_ids[k]!r}: no demonstration of {behavior!r} with the labels that help there "
        f"({speech.value}, {movement.value}); demonstrate it, or use more demonstrations",
        file=model.profile.source,
        stuck=StuckAt(model.profile.name, act.step_ids[k], FunctioningState.FOCUSED.value, behavior, speech.value,
                      movement.value),
    )


def _check_no_trap(model: UserModel, mdp: TabularMDP, mask: np.ndarray | None, policy: np.ndarray) -> None:
    """:class:`UnfinishableError` naming a state ``policy`` reaches from which no allowed behavior ever
    leads to the end: a lapse where the repository lacks every variant that helps (the user stays lapsed)."""
    allowed = np.ones(mdp.P_exit.shape, bool) if mask is None else np.asarray(mask, bool)
    finishes = ((mdp.P_exit > 0) & allowed).any(axis=1)
    while True:  # the states from which the end can be reached, growing backwards to a fixpoint
        more = finishes | (((mdp.P[:, :, finishes] > 0).any(axis=2)) & allowed).any(axis=1)
        if (more == finishes).all():
            break
        finishes = more
    for s in reachable_states(mdp, policy):
        if not finishes[s]:
            act = model.activity
            k, f, _ = act.decode(int(s))
            behavior = act.behavior_ids[act.appropriate[k, f.index]]
            speech, movement = model.profile.preferred_for(act.step_ids[k], f)
            raise UnfinishableError(
                f"with the labeled behaviors available, {model.profile.name} can get stuck at step "
                f"{act.step_ids[k]!r} when {f.value.replace('_', ' ')}: no demonstration of {behavior!r} with the "
                f"labels that help there ({speech.value}, {movement.value}), and from there the activity is never "
                "finished; demonstrate it, or use more demonstrations",
                file=model.profile.source,
                stuck=StuckAt(model.profile.name, act.step_ids[k], f.value, behavior, speech.value, movement.value),
            )

"""The users of a personalization experiment, each at each compliance, with their exact optima.

A :class:`UserCase` is one user at one compliance: the phases the user goes
through within the experiment's episodes (one for a user who does not drift).
:func:`solve_case` gives it its yardstick, a :class:`SolvedCase`: each phase's
dense tables (:class:`~assistlearn.users.mdp.TabularMDP`), exact optimum
(:func:`~assistlearn.users.optimum.solve`) and, for the information limit, the
user's preference groups. The tables are built once per phase and serve both the
optimum before learning and the exact return of the greedy policies after it;
since they hold 58 MB each on tea-making, :func:`chunks` splits an experiment's
cases so that only a few of them are alive at once, and a :class:`TablePool`
gives the memory of one chunk's tables to the next. :func:`unfinishable_cases` finds, before
any learning, the cases whose activity cannot be finished with the labeled behaviors allowed.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np

from .._budget import check_memory
from ..activities import Activity
from ..agents.batched import RunSpec
from ..agents.candidates import CandidateSpec
from ..errors import ProfileError, UnfinishableError
from ..users import Phase, Profile, UserModel, applying_phases, build_phases, phase_at, phases_met, preference_groups
from ..users.mdp import TabularMDP, policy_return, table_bytes
from ..users.optimum import OptimalSolution, bottleneck, said_turns, solve, turns_fit

TABLE_MEMORY = 16 * 300 * 81 * 300 * 8
"""Bytes of dense tables that may be alive at once: 16 phases of tea-making (about 0.9 GB)."""


def phase_budget(activity: Activity) -> int:
    """Phases of ``activity`` whose tables fit in :data:`TABLE_MEMORY` (at least one).

    The tables grow with the square of the steps: 16 of tea-making's take 0.9 GB, 16 of
    a 40-step activity with 12 behaviors would take 14 GB.
    """
    return max(1, TABLE_MEMORY // table_bytes(activity))


@dataclass(frozen=True, eq=False)
class UserCase:
    """One user at one compliance, as an experiment meets them."""

    user_index: int
    """Position of the user in the experiment's list (seeds derive from it)."""
    compliance_index: int
    """Position of the compliance in the experiment's list (seeds derive from it)."""
    compliance: float
    profile: Profile
    phases: tuple[Phase, ...]
    """The phases in force in at least one of the experiment's episodes: ``from_episode``
    strictly increasing, the first 0 (a phase shadowed by a later one from the same
    episode, or starting after the last episode, is left out)."""
    phase_ids: tuple[int, ...]
    """Index of each phase among all of the profile's phases (:func:`build_phases`)."""

    @classmethod
    def build(cls, activity: Activity, profile: Profile, user_index: int, compliance_index: int, compliance: float,
              n_episodes: int) -> UserCase:
        check_phase_memory(activity, profile, n_episodes)
        every = build_phases(activity, profile, compliance)
        ids = applying_phases(every, n_episodes)
        return cls(user_index, compliance_index, compliance, profile, tuple(every[j] for j in ids), ids)

    def phase_ends(self, n_episodes: int) -> list[int]:
        """The episode after the last of each phase."""
        return [p.from_episode for p in self.phases[1:]] + [n_episodes]

    def phase_at(self, episode: int) -> int:
        """The phase in force in ``episode`` (the last if it is past the experiment's end)."""
        return phase_at(self.phases, episode)


def check_phase_memory(activity: Activity, profile: Profile, n_episodes: int) -> None:
    """Refuse ``profile`` in one line naming its ``drift`` (:class:`~assistlearn.errors.TooLargeError`) if
    the dense tables of its phases met within ``n_episodes`` cannot be in memory at once: a case's
    phases are solved and measured together (:func:`chunks` never splits a case), so a drift entry
    in every episode would need a phase's tables per episode. Counted before any table is built."""
    n = phases_met(profile, n_episodes)
    check_memory(n * table_bytes(activity),
                 f"the exact tables of {profile.name}'s {n:,} phases within {n_episodes:,} episodes (activity "
                 f"{activity.name!r}) need about {{need}} at once", "use fewer --episodes or fewer drift entries",
                 file=profile.source, field="drift")


def build_cases(activity: Activity, profiles: Sequence[Profile], compliances: Sequence[float],
                n_episodes: int) -> list[UserCase]:
    """Every (user, compliance) of an experiment, users outer; a ProfileError if two users have one name
    (each record is named by its user)."""
    named: dict[str, Profile] = {}
    for profile in profiles:
        if profile.name in named:
            first = named[profile.name].source
            again = "is given twice" if first == profile.source else f"is also the name of {first}"
            raise ProfileError(f"the user name {profile.name!r} {again}: each result is named by its user",
                               file=profile.source, field="name")
        named[profile.name] = profile
    return [UserCase.build(activity, profile, ui, ci, c, n_episodes)
            for ui, profile in enumerate(profiles) for ci, c in enumerate(compliances)]


def chunks(cases: Sequence[UserCase], budget: int | None = None, first: int = 4) -> Iterator[list[UserCase]]:
    """Consecutive runs of ``cases`` with at most ``budget`` phases each (a case is never split).

    By default ``budget`` is the :func:`phase_budget` of the cases' activity.

    The first has at most ``first``: learning, and with it a progress bar, starts
    after a few tables are built rather than a chunk's worth.
    """
    if budget is None:
        budget = phase_budget(cases[0].phases[0].model.activity) if cases else 1
    chunk: list[UserCase] = []
    limit = min(first, budget)
    for case in cases:
        if chunk and sum(len(c.phases) for c in chunk) + len(case.phases) > limit:
            yield chunk
            chunk, limit = [], budget
        chunk.append(case)
    if chunk:
        yield chunk


@dataclass(frozen=True, eq=False)
class SolvedCase:
    """A case with every phase's tables and optimum: what its learners are measured against."""

    case: UserCase
    mdps: list[TabularMDP]
    """Each phase's tables (emptied when a :class:`TablePool` takes their memory back)."""
    optima: tuple[OptimalSolution, ...]
    groups: tuple[np.ndarray, ...]
    """Each phase's preference groups (empty unless asked for: only the information limit is told them)."""
    _returns: dict = field(default_factory=dict, repr=False)

    def run_spec(self, candidates: CandidateSpec, env_seed: int, agent_seed: int) -> RunSpec:
        """One learning run of this case (the optima tracked, the groups given)."""
        return RunSpec(
            self.case.phases[0].model, candidates, env_seed, agent_seed,
            phases=self.case.phases,
            phase_optima=tuple((o.optimal_actions, o.reach) for o in self.optima),
            groups=self.groups,
        )

    def greedy_return(self, policies: np.ndarray, episode: int, horizon: int) -> float:
        """Mean over ``policies`` (``(n_runs, n_states)``) of their exact return in the phase of ``episode``.

        ``horizon`` is the episode's safety limit (:func:`~assistlearn.users.mdp.policy_return`).
        Runs often agree on a policy, so each distinct one is evaluated once.
        """
        p = self.case.phase_at(episode)
        values = []
        for policy in np.asarray(policies):
            key = (p, horizon, policy.tobytes())
            if key not in self._returns:
                self._returns[key] = policy_return(self.mdps[p], policy, horizon)
            values.append(self._returns[key])
        return float(np.mean(values))


class TablePool:
    """Memory for dense tables, handed from the cases of one chunk to those of the next.

    Memory fresh from the system costs ten times building the tables in it
    (:meth:`TabularMDP.from_model`); one chunk's memory serves the next.
    """

    def __init__(self) -> None:
        self._free: list[np.ndarray] = []

    def tables(self, model: UserModel) -> TabularMDP:
        return TabularMDP.from_model(model, self._free.pop() if self._free else None)

    def release(self, solved: Iterable[SolvedCase]) -> None:
        """Take back the memory of ``solved``'s tables: they can measure no policy after this."""
        for s in solved:
            self._free.extend(m.P for m in s.mdps)
            s.mdps.clear()


TURN_SPREAD = 6
"""With the best help an episode's turns, their mean plus this many standard deviations, stay within
the simulator's turn limit (:func:`check_fits`). An episode is a sum of each step's geometric
number of tries; one geometric number of mean ``m`` (and deviation about ``m``) exceeds
``7 m`` in ``e**-7`` (1 in 1,100) of the episodes, a sum of several far more rarely: the returns
the limit cuts short do not move a measurement."""


def check_fits(case: UserCase, phase: int, solution: OptimalSolution, max_turns: int, mask: np.ndarray) -> None:
    """UnfinishableError if, in ``case``'s phase ``phase``, even the optimum's episodes over the
    allowed ``mask`` do not fit the simulator's limit of ``max_turns`` turns (:data:`TURN_SPREAD`):
    it stops an episode there, and the returns of episodes cut short are not comparable with the
    optimum (a learner's would read above it, and converge at once). It names the profile's field
    that makes the slowest step slow (:func:`~assistlearn.users.optimum.bottleneck`)."""
    if turns_fit(solution.turns, max_turns, TURN_SPREAD):
        return
    p = case.phases[phase]
    where = f" from episode {p.from_episode}" if len(case.phases) > 1 else ""
    slow = bottleneck(p.model, mask)
    cause = "" if slow.by_compliance else f" (step {slow.step!r}: {slow.field} {slow.value:g})"
    raise UnfinishableError(
        f"{case.profile.name} at compliance {case.compliance:g}{where}{cause}: even with the best help an episode "
        f"takes {said_turns(solution.turns)}, too many for the simulator's limit of {max_turns:,} per episode: their "
        "returns would be cut short (`assistlearn optimum` gives the optimum)", file=case.profile.source,
        field=slow.field)


def solve_case(case: UserCase, gamma: float, mask: np.ndarray, optima_cache: dict | None = None,
               with_groups: bool = False, pool: TablePool | None = None, max_turns: int | None = None) -> SolvedCase:
    """Build each phase's tables (in ``pool``'s memory), solve it (or take its optimum from ``optima_cache``).

    ``optima_cache`` keeps optima across calls, keyed by the user's file (or name),
    the compliance, the phase, ``gamma`` and the allowed labeled behaviors ``mask``.
    ``with_groups``: also the preference groups of each phase. ``max_turns``: the simulator's turn
    limit per episode, which the optimum's episodes must fit (:func:`check_fits`).
    """
    pool = pool or TablePool()
    mdps, optima = [], []
    source = case.profile.source or case.profile.name
    for j, phase in zip(case.phase_ids, case.phases):
        mdp = pool.tables(phase.model)
        key = (source, case.compliance, j, gamma, np.asarray(mask)[0].tobytes())
        solution = None if optima_cache is None else optima_cache.get(key)
        if solution is None:
            solution = solve(phase.model, gamma, mask, mdp=mdp)
            if optima_cache is not None:
                optima_cache[key] = solution
        if max_turns is not None:
            check_fits(case, len(optima), solution, max_turns, mask)
        mdps.append(mdp)
        optima.append(solution)
    activity = case.phases[0].model.activity
    groups = tuple(preference_groups(activity, p.model.profile) for p in case.phases) if with_groups else ()
    return SolvedCase(case, mdps, tuple(optima), groups)


def unfinishable_cases(cases: Sequence[UserCase], gamma: float, mask: np.ndarray, optima_cache: dict | None = None,
                       max_turns: int | None = None) -> list[tuple[UserCase, UnfinishableError]]:
    """The cases with a phase whose optimum over ``mask`` does not exist (or, given ``max_turns``, does
    not fit the simulator's turn limit: :func:`check_fits`), each with the
    :class:`~assistlearn.errors.UnfinishableError` that says why (where the user gets stuck).

    Each phase is solved as :func:`solve_case` solves it, its optimum kept in ``optima_cache``
    for the runs that follow; the tables are built one phase at a time and dropped.
    """
    pool, found = TablePool(), []
    for case in cases:
        try:
            pool.release([solve_case(case, gamma, mask, optima_cache, pool=pool, max_turns=max_turns)])
        except UnfinishableError as exc:
            found.append((case, exc))
    return found

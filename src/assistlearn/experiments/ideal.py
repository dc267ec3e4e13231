"""The idealised searcher (``compare-learners --ideal``): how fast the labels can be found, as a yardstick.

It is told what no learner is: the user's preference groups in each phase (which
states share preferred labels, :func:`~assistlearn.users.model.preference_groups`),
when the user changes (it then starts afresh), and which help came from the
preferred labels (a half-matching label that helps a graded user now and then does
not mislead it). What is left is what every learner has to do: find each group's
labels by showing them, in the states the user happens to be in. The behavior is the
activity's answer, so only the labels are searched. In each group it shows the labels
it has not shown there, in an order drawn at random per group, again in that order
once all nine failed, and from a help of the preferred labels on it shows them.

Its greedy policy after ``n`` episodes shows the found labels where they were found and
the next label it would try elsewhere, and is measured like a learner's: the exact
return (:func:`~assistlearn.users.mdp.policy_return`) in the phase in force.

It is not a bound. A learner may guess a group's labels from another group's, which a
real user may or may not reward; and a searcher that makes the user lapse less meets
the rare states less often. What it says is how much of a learner's shortfall after a
few episodes the search itself costs, with the structure known.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from .._text import percent, plural
from ..states import N_ACTIVITY, N_FUNCTIONING, N_LABELS, FunctioningState, label_index
from .cases import SolvedCase
from .compare_report import KindSummary, kind_name, within

FOCUSED = FunctioningState.FOCUSED.index


@dataclass(frozen=True)
class IdealRecord:
    """The idealised searcher on one user at one compliance (means over the runs)."""

    user: str
    kind: str | None
    compliance: float
    greedy_return_at: dict[int, float]
    optimal_at: dict[int, float]
    undesirable_at: dict[int, float]
    """Undesirable user states (turns of negative reward) met in the first ``n`` episodes."""

    def to_dict(self) -> dict:
        return {"user": self.user, "kind": self.kind, "compliance": self.compliance,
                **{name: {str(e): v for e, v in getattr(self, name).items()}
                   for name in ("greedy_return_at", "optimal_at", "undesirable_at")}}


class _Search:
    """The search state of one phase: per group a label order, how far it got, and the label found (-1: none)."""

    def __init__(self, groups: np.ndarray, rng: np.random.Generator) -> None:
        self.groups = groups
        n = int(groups.max()) + 1
        self.order = np.argsort(rng.random((n, N_LABELS)), axis=1)
        self.tried = np.zeros(n, dtype=np.int64)
        self.found = np.full(n, -1, dtype=np.int64)

    def label(self, state: int, advance: bool) -> int:
        g = self.groups[state]
        if self.found[g] >= 0:
            return int(self.found[g])
        label = int(self.order[g, self.tried[g] % N_LABELS])
        self.tried[g] += advance
        return label


def _answers(solved: SolvedCase, phase: int) -> tuple[np.ndarray, np.ndarray]:
    """Each state's first action of the activity's answer (its label 0) and the phase's preferred label."""
    model = solved.case.phases[phase].model
    act = model.activity
    base = np.empty(act.n_states, dtype=np.int64)
    preferred = np.empty(act.n_states, dtype=np.int64)
    for s in range(act.n_states):
        k, f, _ = act.decode(s)
        base[s] = act.appropriate[k, f.index] * N_LABELS
        preferred[s] = label_index(*model.profile.preferred_for(act.step_ids[k], f))
    return base, preferred


def ideal_search(solved: SolvedCase, n_runs: int, seed: int, episodes: tuple[int, ...], horizon: int) -> IdealRecord:
    """Run the idealised searcher ``n_runs`` times on ``solved``'s user; its greedy returns after ``episodes``.

    ``solved`` must hold the preference groups (``solve_case(..., with_groups=True)``).
    ``horizon``: the episode's safety limit, as for the learners.
    """
    case = solved.case
    if not solved.groups:
        raise ValueError("the idealised searcher needs the preference groups of the case")
    answers = [_answers(solved, j) for j in range(len(case.phases))]
    policies: dict[int, list[np.ndarray]] = {e: [] for e in episodes}
    undesirable: dict[int, list[int]] = {e: [] for e in episodes}
    for run in range(n_runs if episodes else 0):  # no episode to measure after: nothing to run
        rng = np.random.default_rng([seed, case.user_index, case.compliance_index, run])
        env = gym.make("assistlearn/Assistance-v0", activity=case.phases[0].model.activity, user=case.profile,
                       compliance=case.compliance, max_episode_steps=horizon)
        phase, search, bad = -1, None, 0
        for episode in range(max(episodes)):
            if case.phase_at(episode) != phase:
                phase = case.phase_at(episode)
                search = _Search(solved.groups[phase], rng)
            base, preferred = answers[phase]
            state, _ = env.reset(seed=int(rng.integers(2**32)) if episode == 0 else None)
            done = False
            while not done:
                label = search.label(state, advance=True)
                nxt, reward, terminated, truncated, _ = env.step(int(base[state] + label))
                bad += reward < 0
                helped = terminated or (nxt // N_ACTIVITY) % N_FUNCTIONING == FOCUSED
                if helped and label == preferred[state]:
                    search.found[search.groups[state]] = label
                state, done = nxt, terminated or truncated
            if episode + 1 in policies:
                undesirable[episode + 1].append(bad)
                p = case.phase_at(episode + 1)
                if p != phase:  # measured in a phase the searcher has not met: it knows nothing of it yet
                    search_p, base_p = _Search(solved.groups[p], rng), answers[p][0]
                else:
                    search_p, base_p = search, base
                states = np.arange(base_p.shape[0])
                policies[episode + 1].append(base_p + np.array([search_p.label(s, advance=False) for s in states]))
        env.close()
    return IdealRecord(
        case.profile.name, case.profile.kind, case.compliance,
        {e: solved.greedy_return(np.array(policies[e]), e, horizon) for e in episodes},
        {e: solved.optima[case.phase_at(e)].expected_return for e in episodes},
        {e: float(np.mean(undesirable[e])) for e in episodes},
    )


IDEAL_LEGEND = (
    "ideal: the idealised searcher, told the user's preference groups, the change points and which help "
    "is the preferred labels' (a yardstick, not a bound: docs/personalization.md); each column: users of "
    "the kind whose greedy return after that many episodes is within 0.1 of their optimum."
)


def ideal_table(records: list[IdealRecord], summaries: list[KindSummary], compliance: float,
                episode: int) -> tuple[tuple[str, ...], list[tuple[str, ...]]]:
    """Header and rows per kind: users within 0.1 after ``episode`` episodes, the searcher's beside each learner's."""
    chosen = [r for r in records if r.compliance == compliance and episode in r.greedy_return_at]
    learners = list(dict.fromkeys(s.learner for s in summaries if s.compliance == compliance))
    rows = []
    for kind in dict.fromkeys(kind_name(r.kind) for r in chosen):
        mine = [r for r in chosen if kind_name(r.kind) == kind]
        ok = sum(within(r.greedy_return_at[episode], r.optimal_at[episode]) for r in mine)
        theirs = {s.learner: s for s in summaries if s.compliance == compliance and s.kind == kind}
        others = tuple(f"{theirs[n].within_01[episode]}/{theirs[n].users}"
                       if n in theirs and episode in theirs[n].within_01 else "-" for n in learners)
        rows.append((kind, f"{ok}/{len(mine)}", *others))
    return ("kind", "ideal", *learners), rows


def ideal_tables(records: list[IdealRecord], summaries: list[KindSummary]) -> list[tuple[str, tuple[str, ...], list[tuple[str, ...]]]]:
    """Every :func:`ideal_table` there is (title, header, rows): per compliance, after 10 and 30 episodes."""
    tables = []
    for c in sorted({r.compliance for r in records}, reverse=True):
        for e in (10, 30):
            header, rows = ideal_table(records, summaries, c, e)
            if rows:
                tables.append((f"{percent(c)} compliance: users within 0.1 after {plural(e, 'episode')}", header, rows))
    return tables

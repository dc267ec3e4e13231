"""The compiled inner loop of the batched trainer (Numba).

Each run is independent, so runs are spread over cores with ``prange``; within a
run every turn is the plain agent's ``act`` + the environment's ``step`` + the
agent's ``update``, made of the same rule functions (:mod:`.rules`,
:mod:`.evidence`). A run stops early when its block of uniforms runs low; the
caller refills the block from the run's generator and calls again, so the random
stream is the one the environment would draw.

The arguments travel in four named tuples: the ``World`` (the user models'
tables and each run's phases), the ``Cands`` (candidate specs), the ``Learned``
arrays of every run and the ``Outputs``.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit, prange

from ..users.step import user_step
from . import blocks, evidence, rules

Q_LEARNING = 0
POOLED = 1

World = namedtuple("World", "cdf_fnc cdf_ac cdf_step reward start phase_start phase_model phase_optimal")
"""Stacked tables of the distinct user models; ``phase_start[r, p]`` (padded with a huge
number), ``phase_model[r, p]`` and ``phase_optimal[r, p]`` (index into ``Outputs.optimal``)."""
Cands = namedtuple("Cands", "rank_pos available initial_depth spec_of")
Learned = namedtuple(
    "Learned", "q counts helped visits depth keys label_helped open_lab succ fail cusum score remap cells cells_of"
)
"""Per-run arrays; ``cells`` is stacked and ``cells_of[r, p]`` picks a run's (per phase)."""
Outputs = namedtuple("Outputs", "steps returns bad term greedy_ok optimal reach")
Stream = namedtuple("Stream", "ubuf upos uend state episode t_in ep_ret ep_bad")


@njit(cache=True)
def _phase(world, r, e):
    p = 0
    while p + 1 < world.phase_start.shape[1] and world.phase_start[r, p + 1] <= e:
        p += 1
    return p


@njit(cache=True)
def _greedy(kind, lr, r, cells, s, cand, ks, state_level):
    if kind == Q_LEARNING:
        return rules.argmax_keys(lr.q[r, s], cand, lr.keys[r, s])
    return evidence.choose(cells, lr.remap[r], lr.succ[r], lr.fail[r], lr.score[r], s, cand, lr.keys[r, s], ks, state_level,
                           0.0, True)


@njit(cache=True)
def _greedy_is_optimal(kind, cands, lr, out, r, c, p_opt, cells, narrow, ks, state_level, cand):
    # The greedy action is optimal in every state the optimal policy can reach:
    # then the greedy policy earns the optimal return.
    for s in range(lr.q.shape[1] if kind == Q_LEARNING else lr.counts.shape[1]):
        if not out.reach[p_opt, s]:
            continue
        rules.candidates(cands.rank_pos[c, s], cands.available[c], lr.depth[r, s], narrow, lr.label_helped[r],
                         lr.open_lab[r, s], cand)
        act = _greedy(kind, lr, r, cells, s, cand, ks, state_level)
        if act < 0 or not out.optimal[p_opt, s, act]:
            return False
    return True


@njit(cache=True, parallel=True)
def run_kernel(target, max_steps, kind, qp, pp, world, cands, lr, stream, out):  # pragma: no cover - compiled
    """Advance every run to ``target`` episodes (or until its uniforms run low).

    ``qp = (gamma, alpha, alpha_power, lam, fallback_after, narrow)``;
    ``pp = (kappa_state, rho, z, threshold, state_level, forget_on_change)``.
    The loop over runs is all that is parallel: a run's turns are :func:`_run`.
    """
    for r in prange(lr.counts.shape[0]):
        _run(r, target, max_steps, kind, qp, pp, world, cands, lr, stream, out)


@njit(cache=True, parallel=True)
def greedy_policies(kind, narrow, ks, state_level, world, cands, lr, stream, policy):  # pragma: no cover - compiled
    """``policy[r]``: run ``r``'s greedy action in every state now (the pooled learner with the
    cells of the phase its next episode is in), by the plain agents' rules; runs over cores."""
    for r in prange(policy.shape[0]):
        c = cands.spec_of[r]
        table = rules.candidate_table(cands.rank_pos[c], cands.available[c], lr.depth[r], narrow, lr.label_helped[r],
                                      lr.open_lab[r])
        if kind == POOLED:
            cells = lr.cells[lr.cells_of[r, _phase(world, r, stream.episode[r])]]
            policy[r] = evidence.greedy_table(cells, lr.remap[r], lr.succ[r], lr.fail[r], lr.score[r], table, lr.keys[r],
                                              ks, state_level)
        else:
            policy[r] = rules.greedy_table(lr.q[r], table, lr.keys[r])


@njit(cache=True)
def _run(r, target, max_steps, kind, qp, pp, world, cands, lr, stream, out):  # pragma: no cover - compiled
    gamma, alpha, alpha_power, lam, fallback_after, narrow = qp
    ks, rho, z, threshold, state_level, forget_on_change, sf_offset, blocks_offset, n_steps = pp
    A = lr.counts.shape[2]
    track = out.optimal.shape[0] > 0
    c = cands.spec_of[r]
    cand = np.zeros(A, dtype=np.bool_)
    cand2 = np.zeros(A, dtype=np.bool_)
    p = _phase(world, r, stream.episode[r])
    mo = world.phase_model[r, p]
    cells = lr.cells[lr.cells_of[r, p]]
    while stream.episode[r] < target and stream.upos[r] + 4 <= stream.uend[r]:
        s = stream.state[r]
        rules.admit(cands.rank_pos[c, s], cands.available[c], lr.depth[r], lr.open_lab[r], s, narrow,
                    lr.label_helped[r], lr.counts[r, s], lr.helped[r, s], fallback_after, cand)
        if kind == Q_LEARNING:
            act = rules.ucb_choose(lr.q[r, s], lr.counts[r, s], lr.visits[r, s], lam, cand, lr.keys[r, s])
        else:
            act = evidence.choose(cells, lr.remap[r], lr.succ[r], lr.fail[r], lr.score[r], s, cand, lr.keys[r, s],
                                  ks, state_level, evidence.optimism(z, lr.visits[r, s]), False)
        u = stream.upos[r]
        s2, rew, term = user_step(world.cdf_fnc[mo], world.cdf_ac[mo], world.cdf_step[mo], world.reward, s, act,
                                        stream.ubuf[r, u], stream.ubuf[r, u + 1], stream.ubuf[r, u + 2])
        stream.upos[r] = u + 3
        if kind == Q_LEARNING:
            rules.candidates(cands.rank_pos[c, s2], cands.available[c], lr.depth[r, s2], narrow, lr.label_helped[r],
                             lr.open_lab[r, s2], cand2)
            rules.record(lr.counts[r], lr.helped[r], lr.visits[r], lr.label_helped[r], s, act, rew)
            rules.q_update(lr.q[r], lr.counts[r], s, act, rew, s2, term, cand2, gamma, alpha, alpha_power)
        else:
            rules.record(lr.counts[r], lr.helped[r], lr.visits[r], lr.label_helped[r], s, act, rew)
            prop = rules.proposed(cands.rank_pos[c, s], cands.initial_depth[c], act)
            evidence.update(cells, lr.remap[r], lr.succ[r], lr.fail[r], lr.cusum[r], lr.score[r], s, act, rew >= 0,
                            prop, ks, state_level, rho, threshold)
            if blocks.due(lr.succ[r], lr.fail[r], sf_offset, s, rew >= 0, prop, term):
                blocks.relearn(lr.remap[r], lr.succ[r], lr.fail[r], lr.cusum[r], sf_offset, blocks_offset, n_steps)
        stream.t_in[r] += 1
        stream.ep_ret[r] += rew
        if rew < 0:
            stream.ep_bad[r] += 1
        stream.state[r] = s2
        if term or stream.t_in[r] >= max_steps:
            e = stream.episode[r]
            out.steps[r, e] = stream.t_in[r]
            out.returns[r, e] = stream.ep_ret[r]
            out.bad[r, e] = stream.ep_bad[r]
            out.term[r, e] = term
            if track:
                out.greedy_ok[r, e] = _greedy_is_optimal(kind, cands, lr, out, r, c, world.phase_optimal[r, p], cells,
                                                         narrow, ks, state_level, cand2)
            stream.episode[r] = e + 1
            stream.t_in[r] = 0
            stream.ep_ret[r] = 0.0
            stream.ep_bad[r] = 0
            stream.state[r] = world.start
            stream.upos[r] += 1  # the reset's uniform
            p2 = _phase(world, r, e + 1)
            if p2 != p:
                p = p2
                mo = world.phase_model[r, p]
                cells = lr.cells[lr.cells_of[r, p]]
                if forget_on_change and kind == POOLED:
                    evidence.forget(lr.succ[r], lr.fail[r], lr.cusum[r], lr.score[r])

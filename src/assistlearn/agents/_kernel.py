"""The compiled inner loop of the batched trainer (Numba).

Each run is independent, so runs are spread over cores with ``prange``; within a
run every turn is exactly :meth:`QLearningUCB.act` + ``AssistanceEnv.step`` +
:meth:`QLearningUCB.update`. A run stops early when its block of uniforms runs
low; the caller refills the block from the run's generator and calls again, so
the random stream is the one the environment would draw.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

N_F = 5
N_AC = 5
N_LAB = 9
FOCUSED = 0
COMPLETED = 0


@njit(cache=True, inline="always")
def _sample(cdf, u):
    n = cdf.shape[0]
    i = 0
    for j in range(n):
        if cdf[j] <= u:
            i += 1
    return min(i, n - 1)


@njit(cache=True, inline="always")
def _is_cand(rank_pos, available, c, s, a, d, lab_ok, all_s):
    # lab_ok: the run's helpful labels (all True unless share_labels); all_s: the state takes every label.
    return rank_pos[c, s, a // N_LAB] < d and available[c, a] and (all_s or lab_ok[a % N_LAB])


@njit(cache=True, inline="always")
def _all_labels(rank_pos, available, c, s, d, lab_ok, open_s):
    # Every label: the state opened them, or none of its admitted variants has a helpful one
    # (QLearningUCB.candidate_mask).
    if open_s:
        return True
    for a in range(available.shape[1]):
        if rank_pos[c, s, a // N_LAB] < d and available[c, a] and lab_ok[a % N_LAB]:
            return False
    return True


@njit(cache=True)
def _greedy_is_optimal(q, keys, rank_pos, available, depth, lab_ok, open_lab, optimal_actions, reach, r, c):
    # The greedy action (ties by key, as QLearningUCB.greedy_policy) is optimal in
    # every state the optimal policy can reach: then the greedy policy's return is
    # the optimal return.
    A = q.shape[2]
    for s in range(q.shape[1]):
        if not reach[r, s]:
            continue
        d = depth[r, s]
        all_s = _all_labels(rank_pos, available, c, s, d, lab_ok[r], open_lab[r, s])
        best = -np.inf
        best_key = -1.0
        act = -1
        for a in range(A):
            if not _is_cand(rank_pos, available, c, s, a, d, lab_ok[r], all_s):
                continue
            v = q[r, s, a]
            if v > best or (v == best and keys[r, s, a] > best_key):
                best = v
                best_key = keys[r, s, a]
                act = a
        if act < 0 or not optimal_actions[r, s, act]:
            return False
    return True


@njit(cache=True, parallel=True)
def run_kernel(
    n_episodes, max_steps, gamma, alpha, alpha_power, lam, fallback_after, share,
    cdf_fnc, cdf_ac, cdf_step, reward, start,
    model_of, spec_of, rank_pos, available,
    q, counts, helped, visits, depth, keys, label_helped, lab_ok, open_lab,
    ubuf, upos, uend,
    state, episode, t_in, ep_ret, ep_bad,
    steps_out, returns_out, bad_out, term_out,
    optimal_actions, reach, greedy_ok_out,
):  # pragma: no cover - compiled; tested through train_batch
    R = q.shape[0]
    A = q.shape[2]
    M = reward.shape[0]
    B = rank_pos.shape[2]
    for r in prange(R):
        mo = model_of[r]
        c = spec_of[r]
        while episode[r] < n_episodes and upos[r] + 4 <= uend[r]:
            s = state[r]
            # Widen the candidate set while it is empty or has never helped:
            # the next ranked behavior, or every label (share_labels) when no
            # behavior is left (QLearningUCB._admit).
            while True:
                d = depth[r, s]
                all_s = _all_labels(rank_pos, available, c, s, d, lab_ok[r], open_lab[r, s])
                n_cand = 0
                tries = 0
                all_tried = True
                ever_helped = False
                for a in range(A):
                    if _is_cand(rank_pos, available, c, s, a, d, lab_ok[r], all_s):
                        n_cand += 1
                        tries += counts[r, s, a]
                        if counts[r, s, a] == 0:
                            all_tried = False
                        if helped[r, s, a] > 0:
                            ever_helped = True
                if n_cand > 0 and not (all_tried and tries >= fallback_after * n_cand and not ever_helped):
                    break
                if share and not open_lab[r, s] and d >= B:
                    open_lab[r, s] = True
                elif d < B:
                    depth[r, s] = d + 1
                else:
                    break
            # d and all_s are the state's as the loop left them: it only breaks right after computing them.
            # UCB choice with tie-break keys.
            total = max(float(visits[r, s]), 1.0)
            logn = math.log(total)
            best = -np.inf
            best_key = -1.0
            act = 0
            for a in range(A):
                if not _is_cand(rank_pos, available, c, s, a, d, lab_ok[r], all_s):
                    continue
                n = counts[r, s, a]
                if n == 0:
                    score = np.inf
                else:
                    score = q[r, s, a] + lam * math.sqrt(logn / n)
                if score > best or (score == best and keys[r, s, a] > best_key):
                    best = score
                    best_key = keys[r, s, a]
                    act = a
            # The environment's step.
            p = upos[r]
            u0 = ubuf[r, p]
            u1 = ubuf[r, p + 1]
            u2 = ubuf[r, p + 2]
            upos[r] = p + 3
            k = s // (N_F * N_AC)
            rest = s % (N_F * N_AC)
            f = rest // N_AC
            ac = rest % N_AC
            f2 = _sample(cdf_fnc[mo, f, k, act], u0)
            ac2 = _sample(cdf_ac[mo, f2, ac, k], u1)
            rew = reward[k, f2, ac2]
            success = f2 == FOCUSED and ac2 == COMPLETED
            term = success and k == M - 1
            k2 = k
            if success and not term:
                k2 = _sample(cdf_step[mo, k], u2)
            s2 = (k2 * N_F + f2) * N_AC + ac2
            # The Q-learning update.
            if term:
                target = rew
            else:
                d2 = depth[r, s2]
                all_s2 = _all_labels(rank_pos, available, c, s2, d2, lab_ok[r], open_lab[r, s2])
                nb = -np.inf
                for a in range(A):
                    if _is_cand(rank_pos, available, c, s2, a, d2, lab_ok[r], all_s2) and q[r, s2, a] > nb:
                        nb = q[r, s2, a]
                target = rew + gamma * nb
            counts[r, s, act] += 1
            step_size = alpha if alpha_power == 0.0 else alpha * counts[r, s, act] ** (-alpha_power)
            q[r, s, act] += step_size * (target - q[r, s, act])
            if rew >= 0:
                helped[r, s, act] += 1
                label_helped[r, act % N_LAB] += 1
                if share:  # the helpful labels are now those that helped
                    for lab in range(N_LAB):
                        lab_ok[r, lab] = label_helped[r, lab] > 0
            visits[r, s] += 1
            t_in[r] += 1
            ep_ret[r] += rew
            if rew < 0:
                ep_bad[r] += 1
            state[r] = s2
            if term or t_in[r] >= max_steps:
                e = episode[r]
                steps_out[r, e] = t_in[r]
                returns_out[r, e] = ep_ret[r]
                bad_out[r, e] = ep_bad[r]
                term_out[r, e] = term
                if optimal_actions.shape[0] > 0:
                    greedy_ok_out[r, e] = _greedy_is_optimal(
                        q, keys, rank_pos, available, depth, lab_ok, open_lab, optimal_actions, reach, r, c
                    )
                episode[r] = e + 1
                t_in[r] = 0
                ep_ret[r] = 0.0
                ep_bad[r] = 0
                state[r] = start
                upos[r] += 1  # the reset's uniform

"""The one convergence criterion, used for every method and every number reported.

An experiment's episodes converge from the first episode ``e`` such that, from
``e`` on, the mean over runs of the cumulative reward per episode, averaged over
every window of ``window`` consecutive episodes, stays within ``tolerance`` of
the optimal policy's expected cumulative reward (computed exactly from the user
model by :func:`assistlearn.users.optimum.solve`).

The tolerance is ``max(floor, z * sigma / sqrt(n_runs * window))``, where
``sigma`` is the standard deviation of the optimal policy's cumulative reward
(also exact). So a learner counts as converged when its windows are as close to
the optimum as the optimal policy itself would be, ``z`` standard errors: a
fully compliant user (``sigma = 0``) gets the ``floor``; a user who complies
90% of the time, whose episodes vary even under the best policy, gets a wider
band. With the defaults, the optimal policy itself is judged converged at
episode 0 in all but a fraction of a percent of seeds (a test checks this).

A drifting user changes during an experiment, and with it the optimum. Each
phase (from the episode of a change to the next one) has its own optimal return
and spread, and :meth:`ConvergenceCriterion.recovery` applies the same criterion
to the phase alone: the episodes after the change until the learner is within
tolerance of the new optimum for the rest of the phase (``None`` if never, or
if the phase is shorter than one window).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ConvergenceCriterion:
    """Parameters of the criterion (see the module docstring)."""

    window: int = 20
    """Episodes per window."""
    z: float = 4.0
    """Standard errors of the optimal policy's own noise allowed."""
    floor: float = 0.05
    """Smallest tolerance (cumulative reward)."""

    def tolerance(self, optimal_std: float, n_runs: int) -> float:
        return max(self.floor, self.z * optimal_std / np.sqrt(n_runs * self.window))

    def episode(self, returns: np.ndarray, optimal_return: float, optimal_std: float) -> int | None:
        """First converged episode (0-based) of ``returns`` (shape ``(n_runs, n_episodes)``), or ``None``.

        ``None`` means the learner was not within tolerance for good by the last
        full window: it did not converge within the episodes run.
        """
        returns = np.atleast_2d(np.asarray(returns, dtype=np.float64))
        n_runs, n_episodes = returns.shape
        if n_episodes < self.window:
            raise ValueError(f"need at least {self.window} episodes, got {n_episodes}")
        mean = returns.mean(axis=0)
        windows = np.convolve(mean, np.ones(self.window) / self.window, mode="valid")  # windows[e] = mean[e:e+w]
        tol = self.tolerance(optimal_std, n_runs)
        outside = np.flatnonzero(np.abs(windows - optimal_return) > tol + 1e-12)
        if outside.size == 0:
            return 0
        first = int(outside[-1]) + 1
        return first if first < windows.size else None

    def recovery(self, returns: np.ndarray, start: int, end: int, optimal_return: float, optimal_std: float) -> int | None:
        """Episodes after ``start`` until the phase ``start..end-1`` of ``returns`` converges, or ``None``.

        ``returns`` has shape ``(n_runs, n_episodes)``; the phase's optimum is
        ``optimal_return`` (spread ``optimal_std``). This is :meth:`episode` on the
        phase's episodes alone, so the learner must stay within tolerance until the
        phase ends. ``None`` too when the phase has fewer than ``window`` episodes.
        """
        returns = np.atleast_2d(np.asarray(returns, dtype=np.float64))
        n_episodes = returns.shape[1]
        if not 0 <= start <= end <= n_episodes:
            raise ValueError(f"need 0 <= start <= end <= {n_episodes}, got start={start}, end={end}")
        if end - start < self.window:
            return None
        return self.episode(returns[:, start:end], optimal_return, optimal_std)

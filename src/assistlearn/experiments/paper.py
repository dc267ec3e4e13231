"""The numbers the paper reports (its Tables 1-4 and Figures 8-9), to stand beside ours in every report."""

from __future__ import annotations

PAPER_ACTIVITY = "tea-making"
"""The activity of the paper's study: its numbers are of this activity alone."""

PAPER_USERS = ("user1", "user2", "user3", "user4", "user5", "user6")
"""The paper's six simulated users (bundled profiles)."""

PAPER_LFD = {
    "n_demonstrations": 255,
    "n_usable": 233,
    "n_demonstrators": 15,
    "cv_accuracy": 0.93,
}

PAPER_LABELS = {
    "speech": {"assertive": 103, "suggestive": 95, "other": 35},
    "movement": {"high": 30, "medium": 122, "low": 101},
}
"""Table 4 (counts; the paper's percentages are of 233)."""

PAPER_PERSONALIZATION = {
    # (method, compliance): convergence episodes mean (min, max); first-episode steps mean.
    ("lfd_rl", 1.0): {"convergence_episode": 10, "min": 2, "max": 17, "first_episode_steps": 53},
    ("lfd_rl", 0.9): {"convergence_episode": 30, "min": 21, "max": 45, "first_episode_steps": 57},
    ("rl_only", 1.0): {"convergence_episode": 78, "min": 72, "max": 85, "first_episode_steps": 676},
    ("rl_only", 0.9): {"convergence_episode": 251, "min": 184, "max": 330, "first_episode_steps": 1203},
}
"""Section "LfD and Q-Learning Results" and "Comparison of LfD and RL with Only RL"."""


def paper_activity(results: dict) -> bool:
    """Whether a study's ``results`` are of the paper's activity, so the paper's demonstration,
    label and per-behavior numbers may stand beside ours."""
    return results.get("activity") == PAPER_ACTIVITY


def paper_users(results: dict) -> bool:
    """Whether a study's ``results`` are of the paper's activity and its six users, so the
    paper's convergence and first-episode numbers may stand beside ours."""
    return paper_activity(results) and tuple(results.get("config", {}).get("users", ())) == PAPER_USERS

"""The table of ``assistlearn optimum``: the optimal labeled behavior in every state an optimal policy reaches.

Apart from :mod:`.tables`, whose study tables import the LfD and the summaries, so that
``optimum`` reads its user and activity (and tells a mistake in them) within a second.
"""

from __future__ import annotations

from .._tables import Column, Table


def optimal_behavior_table(activity, solution, title: str) -> Table:
    """The optimal labeled behavior in every state an optimal policy reaches (``assistlearn optimum``)."""
    rows = []
    for s in range(activity.n_states):
        if solution.reach[s]:
            names = activity.state_names(s)
            action = activity.action_names(int(solution.policy[s]))
            rows.append((names["step"], names["functioning"], names["activity"], *action.values()))
    keys = tuple(activity.action_names(0))
    columns = (Column("step", "step", left=True, fold=True), Column("functioning", "functioning", left=True),
               Column("activity", "activity", left=True),
               *(Column(k, k if k != "behavior" else "optimal behavior", left=True, fold=k == "behavior") for k in keys))
    return Table(title, columns, tuple(rows))

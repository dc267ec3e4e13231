"""Labeling whole demonstrations: the speech and the movement of each, with one set of cut points."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

from ..activities.lexicon import DEFAULT_LEXICON, SpeechLexicon
from .._text import plural
from ..errors import DemonstrationError
from .movement import MovementThresholds, label_movement, movement_activity
from .speech import label_speech

if TYPE_CHECKING:
    from ..activities import Activity
    from ..demonstrations import Demonstration


def label_demonstrations(
    demos: Iterable[Demonstration],
    lexicon: SpeechLexicon | None = None,
    thresholds: MovementThresholds | None = None,
    *,
    activity: Activity | None = None,
) -> tuple[list[Demonstration], MovementThresholds]:
    """Label the speech and movement of demonstrations.

    Every demonstration is labeled from what it has, usable or not: a speech
    label if it has at least one utterance, a movement label if it has at least
    two frames; otherwise that label is left ``None`` (e.g. "no speech
    recorded"). Unusable demonstrations are labeled so that a repository shows
    what they were, but they do not shape the cut points, and the learners
    leave them out by their ``usable`` flag.

    Parameters
    ----------
    demos
        The demonstrations; they are not changed.
    lexicon
        Speech word lists; :data:`DEFAULT_LEXICON` if None.
    thresholds
        Movement cut points; if None, :meth:`MovementThresholds.from_values`
        (tertiles) of the usable demonstrations' movement activities, or of all
        demonstrations if none is usable.
    activity
        If given, the lexicon also takes the activity's step verbs
        (:meth:`SpeechLexicon.for_activity`).

    Returns
    -------
    labeled : list of Demonstration
        Copies with ``speech_label`` and ``movement_label`` set, in order.
    thresholds : MovementThresholds
        The cut points used.

    Raises
    ------
    DemonstrationError
        If thresholds are to be computed and no demonstration has two frames, or a
        demonstration's joint angles change by more than a float holds.
    """
    demos = list(demos)
    lexicon = DEFAULT_LEXICON if lexicon is None else lexicon
    if activity is not None:
        lexicon = lexicon.for_activity(activity)
    with np.errstate(over="ignore", invalid="ignore"):  # angles of 1e300 move by inf: told below
        values = [movement_activity(d.joints, d.rate_hz) if len(d.joints) >= 2 else None for d in demos]
    for d, v in zip(demos, values):
        if v is not None and not math.isfinite(v):
            raise DemonstrationError("its joint angles change between frames by more than a number can hold",
                                     record=d.id, field="joints")
    if thresholds is None:
        usable = [v for d, v in zip(demos, values) if v is not None and d.usable]
        pool = usable or [v for v in values if v is not None]
        if not pool:
            raise DemonstrationError(f"no demonstration has two frames or more ({plural(len(demos), 'demonstration')}), "
                                     "so there is no movement to set the movement labels' cut points by (import them "
                                     "unlabeled, or with demonstrations that move)")
        thresholds = MovementThresholds.from_values(pool)
    labeled = [
        d.with_labels(
            label_speech(d.utterances, lexicon) if d.utterances else None,
            None if v is None else label_movement(v, thresholds),
        )
        for d, v in zip(demos, values)
    ]
    return labeled, thresholds

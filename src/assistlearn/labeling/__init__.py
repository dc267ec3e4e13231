"""Speech and movement labels of demonstrations (paper, "Speech Labeling", "Gesture Labeling").

A labeled behavior is ``(behavior, speech, movement)``: speech wording is
suggestive, assertive or other (:mod:`.speech`), arm motion is high, medium or
low movement activity (:mod:`.movement`). :mod:`.label` labels whole demonstrations
with one set of cut points; :mod:`.store` adds them to a repository labeled so. The
speech rule's word lists (:class:`SpeechLexicon`) live in :mod:`assistlearn.activities.lexicon`,
which the recognizer shares.
"""

from __future__ import annotations

from ..activities.lexicon import DEFAULT_LEXICON, SpeechLexicon
from .label import label_demonstrations
from .movement import (
    PAPER_QUANTILES,
    TERTILES,
    MovementThresholds,
    label_movement,
    movement_activity,
)
from .speech import (
    LabeledUtterance,
    label_speech,
    label_utterance,
    label_utterances,
    transcripts_by_label,
    write_utterances,
)
from .store import PROVISIONAL, THRESHOLDS_SETTING, cut_points_kept, import_labeled

__all__ = [
    "DEFAULT_LEXICON",
    "LabeledUtterance",
    "PAPER_QUANTILES",
    "TERTILES",
    "MovementThresholds",
    "SpeechLexicon",
    "PROVISIONAL",
    "THRESHOLDS_SETTING",
    "cut_points_kept",
    "import_labeled",
    "label_demonstrations",
    "label_movement",
    "label_speech",
    "label_utterance",
    "label_utterances",
    "movement_activity",
    "transcripts_by_label",
    "write_utterances",
]

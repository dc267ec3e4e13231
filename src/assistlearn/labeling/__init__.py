"""Speech and movement labels of demonstrations (paper, "Speech Labeling", "Gesture Labeling").

A labeled behavior is ``(behavior, speech, movement)``: speech wording is
suggestive, assertive or other (:mod:`.speech`), arm motion is high, medium or
low movement activity (:mod:`.movement`). :mod:`.label` labels whole demonstrations
with one set of cut points; :mod:`.store` adds them to a repository labeled so.
"""

from __future__ import annotations

from .label import label_demonstrations
from .movement import (
    PAPER_QUANTILES,
    TERTILES,
    MovementThresholds,
    label_movement,
    movement_activity,
)
from .speech import DEFAULT_LEXICON, SpeechLexicon, label_speech, label_utterance
from .store import THRESHOLDS_SETTING, import_labeled

__all__ = [
    "DEFAULT_LEXICON",
    "PAPER_QUANTILES",
    "TERTILES",
    "MovementThresholds",
    "SpeechLexicon",
    "THRESHOLDS_SETTING",
    "import_labeled",
    "label_demonstrations",
    "label_movement",
    "label_speech",
    "label_utterance",
    "movement_activity",
]

"""Adding demonstrations to a repository, labeled the way the repository labels them."""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

from ..activities.lexicon import SpeechLexicon
from ..errors import DemonstrationError
from .label import label_demonstrations
from .movement import MovementThresholds

if TYPE_CHECKING:
    from ..activities import Activity
    from ..demonstrations import Demonstration
    from ..repository import Repository

THRESHOLDS_SETTING = "movement_thresholds"
"""The repository setting that holds the movement cut points (``MovementThresholds.to_dict``)."""


def labeled_from(
    demos: list[Demonstration], source: str | None, lexicon: SpeechLexicon | None = None,
    thresholds: MovementThresholds | None = None, *, activity: Activity | None = None,
) -> tuple[list[Demonstration], MovementThresholds]:
    """:func:`.label_demonstrations`, its errors naming the file ``source`` the demonstrations came from."""
    try:
        return label_demonstrations(demos, lexicon, thresholds, activity=activity)
    except DemonstrationError as exc:
        raise DemonstrationError(exc.message, file=exc.file or source, record=exc.record, field=exc.field) from None


def import_labeled(
    repo: Repository,
    demos: Iterable[Demonstration],
    *,
    activity: Activity | None = None,
    lexicon: SpeechLexicon | None = None,
    source: str | None = None,
) -> tuple[list[Demonstration], MovementThresholds]:
    """Label demonstrations and import them into ``repo`` in one transaction.

    The movement cut points are the repository's stored ones, so a demonstration
    added later is labeled like those before it. A repository without them gets
    cut points computed from its usable demonstrations together with the new
    ones. They are stored after the import succeeds (a failed import changes
    nothing), once they tell the three levels apart
    (:attr:`~.movement.MovementThresholds.separates`). Until then every import
    computes them afresh from all the demonstrations, and the earlier ones'
    movement labels are set again with them: a first import of still recordings
    (or one web upload) does not fix cut points that would call every later
    movement high or low. The cut points are written last, so a run killed
    before it leaves a repository that the next import relabels.
    """
    demos = list(demos)
    stored = repo.get_setting(THRESHOLDS_SETTING)
    thresholds = MovementThresholds.from_dict(stored) if stored else None
    earlier: list[Demonstration] = []
    if thresholds is None:
        earlier = repo.demonstrations()
        _, thresholds = labeled_from([d for d in earlier if d.usable] + demos, source, lexicon, activity=activity)
    labeled, thresholds = labeled_from(demos, source, lexicon, thresholds, activity=activity)
    repo.import_demonstrations(labeled, source=source)
    if not stored:
        _relabel_movement(repo, earlier, thresholds, lexicon, activity)
        if thresholds.separates:
            repo.set_setting(THRESHOLDS_SETTING, thresholds.to_dict())
    return labeled, thresholds


def _relabel_movement(repo: Repository, demos: list[Demonstration], thresholds: MovementThresholds,
                      lexicon: SpeechLexicon | None, activity: Activity | None) -> None:
    """Set the movement labels of ``demos`` that have one by ``thresholds`` (their speech labels stay)."""
    labeled = [d for d in demos if d.movement_label is not None]
    if not labeled:
        return
    again, _ = labeled_from(labeled, repo.location, lexicon, thresholds, activity=activity)
    changed = {d.id: (d.speech_label, new.movement_label) for d, new in zip(labeled, again)
               if new.movement_label != d.movement_label}
    if changed:
        repo.set_labels(changed)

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
    ones, stored after the import succeeds (a failed import changes nothing).
    """
    demos = list(demos)
    stored = repo.get_setting(THRESHOLDS_SETTING)
    thresholds = MovementThresholds.from_dict(stored) if stored else None
    if thresholds is None:
        _, thresholds = labeled_from(repo.demonstrations(usable=True) + demos, source, lexicon, activity=activity)
    labeled, thresholds = labeled_from(demos, source, lexicon, thresholds, activity=activity)
    repo.import_demonstrations(labeled, source=source)
    if not stored:
        repo.set_setting(THRESHOLDS_SETTING, thresholds.to_dict())
    return labeled, thresholds

"""Adding demonstrations to a repository, labeled the way the repository labels them."""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

from ..activities.lexicon import SpeechLexicon
from ..errors import DemonstrationError
from ..repository.transactions import exclusive
from .label import label_demonstrations
from .movement import SETTLED_PER_LEVEL, MovementThresholds, settled

if TYPE_CHECKING:
    from ..activities import Activity
    from ..demonstrations import Demonstration
    from ..repository import Repository

THRESHOLDS_SETTING = "movement_thresholds"
"""The repository setting that holds the movement cut points (``MovementThresholds.to_dict``)."""

PROVISIONAL = (f"movement labels are provisional until each of low, medium and high holds {SETTLED_PER_LEVEL} "
               "usable demonstrations: every import until then sets them again")
"""What a command says after an import into a repository that has not kept its cut points yet."""


def cut_points_kept(repo: Repository) -> bool:
    """Whether ``repo`` has kept its movement cut points (:func:`import_labeled`)."""
    return repo.get_setting(THRESHOLDS_SETTING) is not None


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
    """Label demonstrations and import them into ``repo``, all in one transaction.

    The movement cut points are the repository's stored ones, so a demonstration
    added later is labeled like those before it. A repository without them gets
    cut points computed from its usable demonstrations together with the new
    ones, and keeps them once every level holds enough of its demonstrations
    (:func:`~.movement.settled`). Until then every import computes them afresh,
    and the earlier demonstrations' movement labels are set again with them
    (their speech labels stay): a first import of still recordings, one web
    upload or a first teaching run does not fix cut points that would label
    every later movement high, or none medium.

    The transaction holds the repository's write lock from its start
    (:func:`~assistlearn.repository.transactions.exclusive`): two imports at
    once take turns, so both label by the same cut points, and a failed or
    killed import changes nothing.
    """
    demos = list(demos)
    with exclusive(repo, "importing the demonstrations"):
        stored = repo.get_setting(THRESHOLDS_SETTING)
        if stored:
            thresholds = MovementThresholds.from_dict(stored)
            labeled, _ = labeled_from(demos, source, lexicon, thresholds, activity=activity)
            repo.import_demonstrations(labeled, source=source)
            return labeled, thresholds
        earlier = repo.demonstrations()
        every, thresholds = labeled_from(earlier + demos, source, lexicon, activity=activity)
        labeled = every[len(earlier):]
        repo.import_demonstrations(labeled, source=source)
        changed = {d.id: (d.speech_label, new.movement_label) for d, new in zip(earlier, every)
                   if d.movement_label is not None and new.movement_label != d.movement_label}
        if changed:
            repo.set_labels(changed)
        if settled(d.movement_label for d in every if d.usable):
            repo.set_setting(THRESHOLDS_SETTING, thresholds.to_dict())
    return labeled, thresholds

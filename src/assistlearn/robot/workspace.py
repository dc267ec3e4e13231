"""The assistance folder of ``assist`` (and of the web app's live sessions): the behavior
repository with the users' policies, a CART per activity, the locks of its sessions.

The folder holds ``behaviors.db`` and ``cart-<activity>.skops``; on first use of the
folder, or of an activity its repository has no demonstration of, the simulated study
of the activity fills the repository, and the CART is trained on it. A ``--db``
repository of the user's is only filled when it is empty.

A workspace is prepared once: :meth:`Workspace.prepare` opens the repository and loads the
tree, and gives the same open ones again until :meth:`Workspace.close` (``assist --sessions 5``
opens and loads them once, not six times); a tree file is read once however often it is asked for.
"""

from __future__ import annotations

import os
from contextlib import nullcontext
from dataclasses import dataclass, field
from pathlib import Path

from .._files import exclusive_lock, file_stem, private_folder
from ..activities import Activity
from ..agents.base import TabularAgent
from ..agents.candidates import CandidateSpec, available_actions
from ..agents.learners import DEFAULT_LEARNER, LearnerConfig, learner_config, learner_name, make_agent
from ..agents.stored import load_stored_agent
from ..errors import DemonstrationError
from ..lfd import CARTPolicy, state_features
from ..lfd.proposer import CARTProposer
from ..repository import PolicyInfo, Repository
from ..repository.locations import exists as repository_exists
from ..repository.site import check_name


@dataclass
class Workspace:
    """The assistance folder: the repository (with the users' policies) and the tree."""

    folder: Path
    activity: Activity
    learner: LearnerConfig = field(default_factory=lambda: learner_config(DEFAULT_LEARNER))
    """The learner of a user's new policy (a stored policy keeps its own): the pooled learner by
    default, which meets far fewer undesirable user states than the paper's (docs/personalization.md)."""
    notes: list[str] = field(default_factory=list)
    db: str | None = None
    """The repository, a file or a database URL (``assist --db``); ``None``: ``behaviors.db`` in the folder,
    built from the simulated study on first use."""
    robot_id: str | None = None
    """The robot running the sessions (``assist --robot-id``), named by each stored turn and by the policy.
    With one, several robots may assist one user at once (each turn is a locked read-modify-write of
    the policy, :func:`~assistlearn.repository.turns.record_turn`); without, a second session of a
    user in the same folder is refused."""

    _prepared: tuple[Repository, CARTPolicy] | None = field(default=None, init=False, repr=False)
    _loaded: dict[Path, tuple[tuple[int, int, int], CARTPolicy]] = field(default_factory=dict, init=False, repr=False)
    """The trees read, by file, with the file's (inode, size, modification time) when it was read."""

    def __post_init__(self) -> None:
        if self.robot_id is not None:
            check_name(self.robot_id, "a robot id")

    @property
    def repository(self) -> Path:
        return self.folder / "behaviors.db"

    @property
    def ready(self) -> bool:
        """Whether the repository and the CART are there (else :meth:`prepare` builds them first)."""
        if self.db is None and not self.repository.exists():
            return False
        return self.cart_file.exists() or self._stored_cart()[1] is not None

    @property
    def prepared(self) -> bool:
        """Whether :meth:`prepare` has opened the repository (and it is open still)."""
        return self._prepared is not None and not self._prepared[0].closed

    def prepare(self, seed: int = 0) -> tuple[Repository, CARTPolicy]:
        """Open the repository and the CART, building both on first use (and saying so); once prepared,
        the same open repository and tree again, until :meth:`close` (or the repository's own close)."""
        if not self.prepared:
            self._prepared = self._prepare(seed)
        return self._prepared

    def close(self) -> None:
        """Close the repository :meth:`prepare` opened; the next :meth:`prepare` opens it again."""
        if self._prepared is not None:
            self._prepared[0].close()
            self._prepared = None

    def __enter__(self) -> Workspace:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _prepare(self, seed: int) -> tuple[Repository, CARTPolicy]:
        private_folder(self.folder)  # the repository, residents' policies and session logs
        # One process at a time builds (the others wait, then find it built): a repository
        # replaced under a session that has it open would lose that session's turns.
        with exclusive_lock(self.folder / ".locks" / "prepare.lock", "the working folder is being prepared", wait=True):
            # From a killed first run: a half-built repository, a CART's temporary file (written under this lock).
            for stale in (*self.folder.glob("behaviors.db.building*"), *self.folder.glob(".cart*.skops.*.tmp")):
                stale.unlink(missing_ok=True)
            if self.db is None and not self.repository.exists():
                self._build_repository(seed)
            return self._open(seed)

    def _build_repository(self, seed: int) -> None:
        building = self.folder / f"behaviors.db.building-{os.getpid()}"
        try:
            with Repository(building) as repo:
                self._add_simulated_study(repo, seed)
            os.replace(building, self.repository)
        finally:
            building.unlink(missing_ok=True)
        self.notes.append(f"built the default behavior repository from the simulated study: {self.repository}")

    def _open(self, seed: int) -> tuple[Repository, CARTPolicy]:
        # A --db file is never made here (a mistyped one would start every resident over, unseen); an
        # empty database that exists (a site's new server database) gets its tables.
        repo = Repository(self.repository if self.db is None else self.db,
                          create=self.db is not None and repository_exists(self.db))
        name = self.activity.name
        if repo.count(activity=name, usable=True) == 0:
            # A new database given by --db, or the folder's own repository built for another activity:
            # filled with this activity's simulated study, as a new folder is. A database of the user's
            # with demonstrations of other activities only is theirs: nothing is added to it.
            empty = repo.count() == 0
            if self.db is not None and not empty:
                raise DemonstrationError(f"no usable demonstration of {name!r} to show or learn from (`assistlearn "
                                         f"repo import FILE --db` adds demonstrations)", file=repo.location)
            self._add_simulated_study(repo, seed)
            self.notes.append(f"{'filled the empty repository' if empty else 'added to the repository'} "
                              f"{repo.location} the simulated study of {name!r}")
        cart_path, cart = self._stored_cart()
        if cart is not None and cart.mismatch(self.activity) is not None:  # the activity's steps changed since
            self.notes.append(f"the CART {cart_path} was learned for another version of {name!r}: learned again")
            cart = None
        if cart is None:
            X, y = state_features(self.activity, repo.demonstrations(activity=name, usable=True))
            cart = CARTPolicy.for_activity(self.activity, random_state=seed).fit(X, y)
            cart.save(cart_path)
            repo.add_model("cart", "cart", str(cart_path))
            self.notes.append(f"trained the CART on the repository: {cart_path}")
        return repo, cart

    def _add_simulated_study(self, repo: Repository, seed: int) -> None:
        from ..demonstrations.study import StudyConfig, simulate_study
        from ..labeling import import_labeled

        import_labeled(repo, simulate_study(self.activity, StudyConfig(seed=seed)), activity=self.activity,
                       source="simulated study")

    @property
    def cart_file(self) -> Path:
        """This activity's CART in the folder, ``cart-<activity>.skops``: a folder may serve several activities."""
        return self.folder / f"cart-{file_stem(self.activity.name)}.skops"

    def _stored_cart(self) -> tuple[Path, CARTPolicy | None]:
        """Where this activity's CART is, and the tree if there is one: :attr:`cart_file`, or the
        ``cart.skops`` of a folder made before if it was learned for this activity."""
        own, legacy = self.cart_file, self.folder / "cart.skops"
        if own.exists():
            return own, self._load_cart(own)
        if legacy.exists() and (cart := self._load_cart(legacy)).mismatch(self.activity) is None:
            return legacy, cart
        return own, None

    def _load_cart(self, path: Path) -> CARTPolicy:
        """The tree in ``path``, read once: again only if the file changed since (:attr:`ready` read
        it, then :meth:`prepare` asks for it; or another process learned it again meanwhile)."""
        stat = path.stat()
        signature = (stat.st_ino, stat.st_size, stat.st_mtime_ns)
        known = self._loaded.get(path)
        if known is None or known[0] != signature:
            known = self._loaded[path] = (signature, CARTPolicy.load(path))
        return known[1]

    def session_lock(self, user: str):
        """The lock of ``user``'s sessions of this activity, held for a whole session: a second
        session at the same time is refused (:class:`~assistlearn.errors.InUseError`), so the
        stored policy counts every completed turn of both (never last writer wins)."""
        if self.robot_id is not None:
            return nullcontext()  # robots at once: the policy's row lock keeps every turn
        name = f"{file_stem(user)}.{file_stem(self.activity.name)}.lock"
        return exclusive_lock(self.folder / ".locks" / name,
                              f"a session of {user} for {self.activity.name} is running in {self.folder}")

    def agent(self, user: str, repo: Repository, cart: CARTPolicy, seed: int) -> tuple[TabularAgent, PolicyInfo | None]:
        """The user's stored policy for this activity and what is known of it, or a new one (and ``None``)."""
        stored = load_stored_agent(repo, user, self.activity.name)
        if stored is not None:
            agent, info = stored
            if agent.config != self.learner:
                self.notes.append(f"{user}'s stored policy keeps its own learner ({learner_name(agent.config)})")
            return stored
        available = available_actions(self.activity, repo.labeled_behaviors(activity=self.activity.name))
        self.notes.append(f"started a new policy for {user} (learner {learner_name(self.learner)})")
        spec = CandidateSpec.from_proposer(self.activity, CARTProposer(cart), available)
        return make_agent(spec, self.learner, seed=seed), None

"""Commands of the robot side: replay, teach, assist."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .._text import hanging, plural
from ._common import (DB_HELP, INTERRUPTED, app, console, db_option, err, learners, one_of, print_warning, robot_backends,
                      robot_output, seed_option, user_errors)

MAX_TURNS = 10_000
"""The most turns a session may take: a session is one episode, and an episode of the
experiments stops there too (``PersonalizationConfig.max_episode_steps``)."""


@app.command()
@user_errors
def replay(
    demo_id: str = typer.Argument(..., help="Id of a demonstration in the repository."),
    db: str = db_option(),
    robot: str = typer.Option("console", callback=one_of("robot backend", robot_backends), help="Robot backend: console, audio, sim or rosbag."),
    out: Optional[Path] = typer.Option(None, help="Output: the GIF (sim), the bag folder (rosbag) or the WAV folder (audio)."),
) -> None:
    """Show one demonstration on the robot: its words and its gesture."""
    from .._files import file_stem
    from ..repository import Repository
    from ..robot import display
    from ..robot.backends import make_robot
    from ..robot.display import playable

    with Repository(db, create=False) as repo:
        demo = repo.get(demo_id)
    shown = playable(demo, repo.location)  # before the robot starts its output
    if not demo.usable:  # shown all the same: a caregiver may want to see why
        print_warning(f"{demo_id} is unusable ({demo.unusable_reason}); the robot never imitates it, "
                      "this replay shows what was recorded")
    options = robot_output(robot, Path(file_stem(demo_id)), out)
    with make_robot(robot, **options) as casper:
        display(casper, shown)
    for note in casper.notes:  # a long demonstration's GIF shows some of its frames
        err.print(note, highlight=False, soft_wrap=True)
    if options:
        console.print(f"{demo_id} ({demo.behavior}, {demo.speech_label.value if demo.speech_label else '-'} speech, "
                      f"{demo.movement_label.value if demo.movement_label else '-'} movement) -> {next(iter(options.values()))}",
                      highlight=False)


@app.command()
@user_errors
def teach(
    sessions: Path = typer.Option(..., "--from", help="A folder of recorded session folders (see `ingest session`)."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    db: str = db_option(help=DB_HELP + " The accepted demonstrations go there."),
    robot: str = typer.Option("console", callback=one_of("robot backend", robot_backends), help="Robot backend that replays each recording: console, audio, sim or rosbag."),
    out: Path = typer.Option(Path("out/teach"), help="Folder for the replays: OUT/<demonstration id>.gif (sim), "
                             "-bag (rosbag) or -audio (audio), each written before its question."),
    recognizer: str = typer.Option("pocketsphinx", help="Speech recognizer for sessions without a transcript."),
) -> None:
    """The study's teaching loop: the robot replays each recording; accept, redo with another, or skip."""
    from .._files import file_stem
    from ..activities import load_activity
    from ..ingest.recognize import make_recognizer
    from ..labeling import transcripts_by_label
    from ..repository import Repository
    from ..robot.backends import make_robot
    from ..robot.teach import teach as run_teach

    act = load_activity(activity)

    def replay_on(demo):  # a robot per replay, closed before its question: the caregiver judges a GIF that exists
        return make_robot(robot, **robot_output(robot, out / file_stem(demo.id)))

    with Repository(db) as repo:
        said = transcripts_by_label(repo.demonstrations(activity=act.name))  # trains the recognizer's model too
        result = run_teach(act, sessions, repo, replay_on, recognizer=make_recognizer(recognizer, act, transcripts=said),
                           ask=_answer,
                           tell=lambda text: console.print(text, highlight=False, soft_wrap=True))
    console.print(f"accepted {plural(len(result.accepted), 'demonstration')} into {repo.location}; redone or skipped: {len(result.rejected)}")
    if result.missing:
        console.print("still without a demonstration:")
        for title in result.missing:
            console.print(hanging(title, console.width, 6, "  "), highlight=False, soft_wrap=True)
    if result.gaps:
        console.print("never demonstrated at these steps (the robot borrows another step's):")
        for behavior, steps in result.gaps.items():  # the steps wrap under the first, whole names on each line
            console.print(hanging(f"{behavior}: {', '.join(steps)}", console.width, 4, "  "), highlight=False,
                          soft_wrap=True)


def _answer(prompt: str) -> str:
    """The caregiver's answer; the end of input (or Ctrl-C at the question) as :class:`EOFError`, as ``input``
    gives it, so that teaching stops and keeps what was accepted."""
    try:
        return typer.prompt(prompt.strip(), default="a", show_default=False)
    except typer.Abort:
        raise EOFError from None


@app.command()
@user_errors
def assist(
    user: str = typer.Option(..., help="Bundled user name (user1..user6) or profile YAML file."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    robot: str = typer.Option("console", callback=one_of("robot backend", robot_backends), help="Robot backend: console, audio, sim or rosbag."),
    interactive: bool = typer.Option(False, "--interactive", help="A person types the user's state each turn instead of the simulated user."),
    seed: int = seed_option("Seed of the simulated user and of the demonstration choice."),
    out: Path = typer.Option(Path("out/assist"), help="Working folder: repository, CART, policies, session logs."),
    max_turns: int = typer.Option(500, min=1, max=MAX_TURNS, help=f"Stop a session after this many turns (at most {MAX_TURNS:,}: one episode's limit)."),
    learner: str = typer.Option("pooled", callback=one_of("learner", learners), help="Learner of a new policy: pooled (the default), shared or paper; a stored policy keeps its own."),
    db: Optional[str] = db_option(None, DB_HELP + " Default: OUT/behaviors.db, built from the simulated study on first use."),
    robot_id: Optional[str] = typer.Option(None, "--robot-id", help="This robot's name, stored with each turn and the "
                                           "policy; with one, several robots may assist one user at once."),
    sessions: int = typer.Option(1, min=1, max=10_000, help="Run this many sessions one after the other."),
) -> None:
    """Run one assistance session; the user's policy keeps learning across sessions."""
    from .._files import check_folder, create_unique, file_stem
    from ..activities import load_activity
    from ..robot.workspace import Workspace
    from ..robot.session_log import LOG_SUFFIX
    from ..users import build_phases, load_profile
    from ..users.optimum import check_phases_comply

    from ..agents.learners import learner_config

    act = load_activity(activity)
    profile = load_profile(user)
    phases = build_phases(act, profile)  # a profile that does not fit the activity is told before any folder, log or work
    if not interactive:  # and so is a simulated user who never follows any behavior, in any phase
        check_phases_comply(phases)
    check_folder(out / "sessions")  # and so is a file where the logs' folder goes
    workspace = Workspace(out, act, learner_config(learner), db=db, robot_id=robot_id)
    # A second session of this user now is refused (without --robot-id); the repository and the CART,
    # prepared once, serve every session.
    with workspace.session_lock(profile.name), workspace:
        if not workspace.ready:  # said before the first question: the first session waits for it
            what = "the behavior repository and the CART" if db is None else "the CART of the --db repository"
            console.print(f"building {what} in {workspace.folder} (the first session only) ...", highlight=False)
        workspace.prepare(seed)  # a repository or CART that cannot serve is told before any log or robot
        warned: set[str] = set()  # a warning is said once for the run's sessions, a new one (a drift phase's) again
        for done in range(sessions):
            # A new name, created exclusively: never an earlier session's (a name from a file is never a path).
            log = create_unique(out / "sessions", file_stem(profile.name), LOG_SUFFIX, "")
            try:
                record = _assist(workspace, profile, act, robot, interactive, seed, max_turns, out, log, warned)
            except KeyboardInterrupt as exc:  # Ctrl-C: what was kept, then the shell's status for SIGINT
                _interrupted(exc, profile.name, log, done)
                raise typer.Exit(INTERRUPTED) from None
            _summary(record, profile.name, log)
            workspace.notes.clear()  # said once, not again after the next session


def _assist(workspace, profile, act, robot: str, interactive: bool, seed: int, max_turns: int, out: Path,
            log: Path, warned: set[str]) -> dict:
    from ..robot.assist import run_session
    from ..robot.responders import SimulatedUser, TypedUser
    from ..robot.backends import make_robot

    person = TypedUser(act, tell=console.print) if interactive else SimulatedUser(act, profile, seed)
    options = robot_output(robot, out / log.stem)

    def show(turn: dict) -> None:
        s, b, r = turn["state"], turn["behavior"], turn["response"]
        shown = turn["words"] if turn["words"] == turn["gesture"] else f"words {turn['words']}, gesture {turn['gesture']}"
        text = (f"turn {turn['turn']:3d}  {s['step']}/{s['functioning']}/{s['activity']} -> "
                f"{b['behavior']} ({b['speech']}, {b['movement']}): \"{turn['utterance']}\" [{turn['source']}: {shown}] -> "
                f"{r['functioning']}/{r['activity']} ({turn['reward']:+.1f})")
        # Wrapped under the turn's number at the terminal's width, ids and states never split;
        # the session log has every turn as one JSON line.
        console.print(hanging(text, console.width, 10), highlight=False, soft_wrap=True)

    def start(record: dict) -> None:
        # The simulated user may never finish with this repository, or not within --max-turns: said, then run.
        for why in ("unfinishable", "beyond_max_turns"):
            if why in record and record[why]["message"] not in warned:
                warned.add(record[why]["message"])
                err.print(hanging(f"warning: {record[why]['message']}", console.width, 2), highlight=False,
                          soft_wrap=True)
        if "phase" in record:  # a drifting user: which of their profile's phases answers this session
            phase = record["phase"]
            console.print(hanging(f"{profile.name}: episode {record['user_episode']} of the user (their earlier sessions "
                                  f"with a turn: {record['user_episode']}); in force: drift phase {phase['number']} of "
                                  f"{phase['of']}, from episode {phase['from_episode']}", console.width, 2),
                          highlight=False, soft_wrap=True)

    with make_robot(robot, **options) as casper:
        record = run_session(workspace, profile.name, person, casper, seed=seed, max_turns=max_turns, log=log,
                             on_turn=show, on_start=start)
    for note in casper.notes:  # a long session's GIF shows some of its frames
        err.print(note, highlight=False, soft_wrap=True)
    return record


def _summary(record: dict, name: str, log: Path) -> None:
    """The session's notes, then its line: how it ended, its turns and reward, where its policy and log are;
    and, for a session stopped at --max-turns where its start said the user may get stuck, why."""
    from ..robot.assist import stuck_at_the_end

    for note in record["notes"]:
        err.print(note)
    if record["interrupted"]:
        status = "interrupted (Ctrl-C)"
    elif record["completed"]:
        status = "completed the activity"
    elif "ended" in record:
        status = f"ended at the keyboard ({record['ended']})"
    else:
        status = "stopped at --max-turns"  # ("stopped after 4 turns in 4 turns" said it twice)
    stuck = stuck_at_the_end(record)
    policy = record["policy"]
    who = name if record["robot"] is None else f"{name} (robot {record['robot']})"
    # Wrapped at the terminal's width, a path never split.
    console.print(hanging(f"{who}: {status} in {plural(record['n_turns'], 'turn')}, reward {record['total_reward']:+.1f}; "
                          f"policy in {policy['repository']} ({plural(policy['turns'], 'turn')} over "
                          f"{plural(policy['sessions'], 'session')}); log {log}", console.width, 2),
                  highlight=False, soft_wrap=True)
    if stuck is not None:  # why it never finished, said after the line that says it did not
        console.print(hanging(f"why: {stuck}", console.width, 2), highlight=False, soft_wrap=True)


def _interrupted(exc: KeyboardInterrupt, name: str, log: Path, before: int) -> None:
    """What a Ctrl-C kept: the session's completed turns, in its policy and its log (none if it had
    not started), and the ``before`` sessions of this run that ended before it."""
    from ..robot.assist import SessionInterrupted
    from ..robot.session_log import read_log

    # The session's record; or, for a Ctrl-C outside its loop (a second one while the robot closes),
    # what its log on the disk says was kept.
    record = exc.record if isinstance(exc, SessionInterrupted) else read_log(log)
    kept = []
    if record is None:
        if log.exists() and log.stat().st_size == 0:  # stopped before the session's first line
            log.unlink()
    else:
        if "policy" in record:  # a log cut short by the signal has no end line
            _summary(record, name, log)
        if n := record["n_turns"]:
            kept.append(f"the {plural(n, 'completed turn')} of this session")
    if before:
        kept.append(f"the {plural(before, 'session')} of this run before it")
    said = (f"{' and '.join(kept)}, in the policy and {'their logs' if before else 'the log'}; the next assist of "
            f"{name} continues from there" if kept else
            f"nothing of this session (no turn was completed); the next assist of {name} continues from the policy "
            "as it was")
    console.print(hanging(f"kept: {said}", console.width, 2), highlight=False, soft_wrap=True)

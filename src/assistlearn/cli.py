"""The ``assistlearn`` command: thin commands over the library.

Each command parses its options, calls one library function and prints. Errors a
user can cause (bad files, unknown names, a corrupt database) print one line
and exit with status 2; set ``ASSISTLEARN_DEBUG=1`` for the traceback.
"""

from __future__ import annotations

import functools
import os
import sys
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from .errors import AssistlearnError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Learn assistive robot behaviors from caregiver demonstrations and personalize them to one user. "
    "Start with `assistlearn study`.",
)
demos_app = typer.Typer(no_args_is_help=True, help="Demonstration files: simulate, check.")
repo_app = typer.Typer(no_args_is_help=True, help="The behavior repository: import, export, list.")
ingest_app = typer.Typer(no_args_is_help=True, help="Recordings to demonstration parts: skeleton tracks, audio.")
app.add_typer(demos_app, name="demos")
app.add_typer(ingest_app, name="ingest")
app.add_typer(repo_app, name="repo")
# Markup off: file names, ids and texts from the user's data are printed as they are
# (a '[/]' in a record must neither vanish nor crash the error message).
console = Console(markup=False)
err = Console(stderr=True, markup=False)


def user_errors(func):
    """Turn user errors into one line on stderr and exit status 2."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except (AssistlearnError, ValueError, FileNotFoundError) as exc:
            if os.environ.get("ASSISTLEARN_DEBUG"):
                raise
            err.print(f"[bold red]error:[/] {escape(str(exc))}", markup=True, highlight=False, soft_wrap=True)
            raise typer.Exit(2) from None
        except KeyboardInterrupt:
            err.print("interrupted")
            raise typer.Exit(130) from None

    return wrapper


class _Bars:
    """The pipeline's progress as rich progress bars."""

    def __init__(self, progress: Progress) -> None:
        self.progress = progress
        self.task = None

    def stage(self, description: str, total: int | None = None) -> None:
        if self.task is not None:
            t = self.progress.tasks[self.task]
            self.progress.update(self.task, completed=t.total or 1, total=t.total or 1)
        self.task = self.progress.add_task(description, total=total)

    def advance(self, n: int = 1) -> None:
        if self.task is not None:
            self.progress.advance(self.task, n)

    def close(self) -> None:
        self.stage("done", 1)
        self.advance(1)


def _bars() -> Progress:
    return Progress(
        TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        console=err, transient=False, disable=not err.is_terminal and not os.environ.get("ASSISTLEARN_PROGRESS"),
    )


def _print_table(title: str, header, rows) -> None:
    table = Table(title=title, title_justify="left")
    for h in header:
        table.add_column(h)
    for row in rows:
        table.add_row(*[str(c) for c in row])
    console.print(table)


@app.command()
@user_errors
def study(
    out: Path = typer.Option(Path("out/study"), help="Folder for the repository, models, results, figures, report."),
    seed: int = typer.Option(0, help="Root seed of the simulated study and of every learning run."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    demos: Optional[Path] = typer.Option(None, help="Demonstrations (JSON Lines) instead of the simulated study."),
    database: Optional[str] = typer.Option(None, help="Repository file or SQLAlchemy URL to use instead of OUT/behaviors.db."),
    episodes: int = typer.Option(500, min=20, help="Learning episodes per run."),
    runs: int = typer.Option(5, min=1, help="Learning runs per method, user and compliance."),
    alpha_power: float = typer.Option(0.0, min=0.0, help="Step size alpha * n(s,a)^-p; 0 is the paper's constant 0.3."),
    lam: float = typer.Option(0.1, min=0.0, help="UCB exploration weight lambda."),
) -> None:
    """Run the whole study: demonstrations, repository, labels, CART, personalization, report."""
    from .agents.qlearning import QLearningConfig
    from .experiments import report
    from .experiments.pipeline import PipelineConfig, run_pipeline

    config = PipelineConfig(
        out=out, seed=seed, activity=activity, demos=demos, database=database, episodes=episodes, runs=runs,
        learner=QLearningConfig(alpha_power=alpha_power, lam=lam),
    )
    with _bars() as bars:
        progress = _Bars(bars)
        results = run_pipeline(config, progress)
        progress.close()
    _print_table("Learning from demonstration (ours vs the paper)", ("quantity", "ours", "paper"), report.lfd_rows(results))
    _print_table("Per-behavior rates, 10-fold CV", ("behavior", "TPR", "FPR", "paper TPR", "paper FPR"), report.behavior_rows(results))
    _print_table(
        f"Personalization over the repository's {results['available_labeled_behaviors']} labeled behaviors",
        report.PERSONALIZATION_HEADER, report.personalization_rows(results["summary"], episodes),
    )
    _print_table(
        "Personalization with all 81 labeled behaviors (the paper's premise)",
        report.PERSONALIZATION_HEADER, report.personalization_rows(results["all_labels"]["summary"], episodes),
    )
    _print_table(
        "Ablation: lambda = 0, all 81 labeled behaviors",
        report.PERSONALIZATION_HEADER, report.personalization_rows(results["ablation_lambda0_all_labels"]["summary"], episodes),
    )
    for name, key in (("repository labels", "speedup"), ("all labels", None), ("lambda 0, all labels", "ablation")):
        block = results["speedup"] if key == "speedup" else (results["all_labels"]["speedup"] if key is None else results["ablation_lambda0_all_labels"]["speedup"])
        for line in report.speedup_lines(block):
            console.print(f"{line} ({name})")
    console.print(f"results: {out / 'results.json'}")
    console.print(f"figures: {out / 'figures'}")
    console.print(f"report:  {out / 'report.html'}")


@app.command()
@user_errors
def personalize(
    out: Path = typer.Option(Path("out/personalize"), help="Folder for results.json and the figures."),
    tree: Optional[Path] = typer.Option(None, help="A saved CART (.skops) as proposer; without it the activity's ground truth is used and labeled 'oracle'."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    seed: int = typer.Option(0, help="Root seed."),
    episodes: int = typer.Option(500, min=20, help="Episodes per run."),
    runs: int = typer.Option(5, min=1, help="Runs per method, user and compliance."),
    alpha_power: float = typer.Option(0.0, min=0.0, help="Step size alpha * n(s,a)^-p; 0 is the paper's constant 0.3."),
    lam: float = typer.Option(0.1, min=0.0, help="UCB exploration weight lambda."),
) -> None:
    """The personalization experiment alone (Figures 8 and 9), every labeled behavior available."""
    from ._files import write_json
    from .activities import load_activity
    from .agents.candidates import GroundTruthProposer
    from .agents.qlearning import QLearningConfig
    from .experiments import report
    from .experiments.figures import plot_cumulative_reward, plot_steps
    from .experiments.personalization import PersonalizationConfig, run_personalization, speedups, summarize

    act = load_activity(activity)
    if tree is None:
        name, proposer = "oracle_rl", GroundTruthProposer()
    else:
        from .lfd import CARTPolicy
        from .lfd.proposer import CARTProposer

        name, proposer = "lfd_rl", CARTProposer(CARTPolicy.load(tree))
    config = PersonalizationConfig(n_runs=runs, n_episodes=episodes, seed=seed, learner=QLearningConfig(alpha_power=alpha_power, lam=lam))
    total = len(config.users) * len(config.compliances) * 2 * runs * episodes
    with _bars() as bars:
        task = bars.add_task("Q-learning with UCB", total=total)
        result = run_personalization(act, {name: proposer, "rl_only": None}, config, None, lambda n: bars.advance(task, n))
    summary = summarize(result.records)
    data = {**result.to_dict(), "summary": summary, "speedup": {f"{c:g}": v for c, v in speedups(summary, name).items()}}
    write_json(out / "results.json", data)
    plot_cumulative_reward(data, out / "figures" / "figure8_cumulative_reward.png")
    plot_steps(data, out / "figures" / "figure9_steps.png")
    _print_table("Personalization", report.PERSONALIZATION_HEADER, report.personalization_rows(summary, episodes))
    for line in report.speedup_lines(data["speedup"]):
        console.print(line.replace("LfD+RL", "oracle+RL") if tree is None else line)
    console.print(f"results: {out / 'results.json'}\nfigures: {out / 'figures'}")


@app.command()
@user_errors
def optimum(
    user: str = typer.Option("user1", help="Bundled user name or profile YAML file."),
    compliance: Optional[float] = typer.Option(None, help="Override the profile's compliance."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
) -> None:
    """The exact optimum of a user model (value iteration): return, spread, and the optimal path."""
    from .activities import load_activity
    from .users import UserModel, load_profile
    from .users.mdp import solve

    act = load_activity(activity)
    sol = solve(UserModel.build(act, load_profile(user), compliance))
    console.print(f"expected cumulative reward {sol.expected_return:.4f} (std {sol.return_std:.4f}); "
                  f"discounted value {sol.discounted_value:.4f}")
    rows = [(act.state_names(s)["step"], act.state_names(s)["functioning"], act.state_names(s)["activity"],
             " / ".join(act.action_names(int(sol.policy[s])).values())) for s in range(act.n_states) if sol.reach[s]]
    _print_table("Optimal behavior in the states an optimal policy reaches", ("step", "functioning", "activity", "labeled behavior"), rows)


@app.command("list")
def list_bundled() -> None:
    """The bundled activities and user profiles."""
    from .activities import bundled_activities
    from .users import bundled_profiles

    console.print("activities: " + ", ".join(bundled_activities()))
    console.print("users: " + ", ".join(bundled_profiles()))


@app.command()
@user_errors
def explain(tree: Path = typer.Argument(..., help="A saved CART (.skops), e.g. out/study/models/cart.skops.")) -> None:
    """Print a saved CART's rules in words."""
    from .lfd import CARTPolicy

    console.print(CARTPolicy.load(tree).explain(), highlight=False)


@demos_app.command("simulate")
@user_errors
def demos_simulate(
    out: Path = typer.Argument(..., help="JSON Lines file to write."),
    seed: int = typer.Option(0, help="Seed of the simulated study."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    demonstrators: int = typer.Option(15, min=1, help="Number of simulated demonstrators."),
) -> None:
    """Simulate the paper's demonstration study and write it as JSON Lines."""
    from .activities import load_activity
    from .demonstrations.jsonl import write_jsonl
    from .demonstrations.study import StudyConfig, simulate_study

    demos = simulate_study(load_activity(activity), StudyConfig(seed=seed, n_demonstrators=demonstrators))
    write_jsonl(out, demos)
    console.print(f"{len(demos)} demonstrations ({sum(d.usable for d in demos)} usable) -> {out}")


@demos_app.command("check")
@user_errors
def demos_check(
    file: Path = typer.Argument(..., help="JSON Lines file of demonstrations."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
) -> None:
    """Validate a demonstrations file against the schema and the activity."""
    from .activities import load_activity
    from .demonstrations.jsonl import read_jsonl

    demos = read_jsonl(file, activity=load_activity(activity))
    console.print(f"{file}: {len(demos)} demonstrations, all valid")


@repo_app.command("import")
@user_errors
def repo_import(
    file: Path = typer.Argument(..., help="JSON Lines file of demonstrations."),
    db: str = typer.Option("behaviors.db", help="Repository file or SQLAlchemy URL."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    label: bool = typer.Option(True, help="Label speech and movement before importing."),
) -> None:
    """Import demonstrations in one transaction: a bad record rejects the whole file."""
    from .activities import load_activity
    from .demonstrations.jsonl import read_jsonl
    from .labeling import label_demonstrations
    from .repository import Repository

    act = load_activity(activity)
    demos = read_jsonl(file, activity=act)
    if label and demos:
        demos, _ = label_demonstrations(demos, activity=act)
    with Repository(db) as repo:
        n = repo.import_demonstrations(demos, source=str(file))
        total = repo.count()
    console.print(f"imported {n} demonstrations into {db} ({total} in all)")


@repo_app.command("export")
@user_errors
def repo_export(
    out: Path = typer.Argument(..., help="JSON Lines file to write."),
    db: str = typer.Option("behaviors.db", help="Repository file or SQLAlchemy URL."),
) -> None:
    """Export every demonstration as JSON Lines, in import order."""
    from .demonstrations.jsonl import write_jsonl
    from .repository import Repository

    with Repository(db, create=False) as repo:
        demos = repo.export()
    write_jsonl(out, demos)
    console.print(f"{len(demos)} demonstrations -> {out}")


@repo_app.command("list")
@user_errors
def repo_list(
    db: str = typer.Option("behaviors.db", help="Repository file or SQLAlchemy URL."),
    behavior: Optional[str] = typer.Option(None, help="Only this behavior."),
    speech: Optional[str] = typer.Option(None, help="Only this speech label."),
    movement: Optional[str] = typer.Option(None, help="Only this movement label."),
    demonstrator: Optional[str] = typer.Option(None, help="Only this demonstrator."),
) -> None:
    """List demonstrations, filtered by behavior, label or demonstrator."""
    from .repository import Repository

    with Repository(db, create=False) as repo:
        demos = repo.demonstrations(behavior=behavior, speech=speech, movement=movement, demonstrator=demonstrator)
    rows = [(d.id, d.demonstrator, d.behavior, f"{d.step}/{d.functioning.value}/{d.activity_state.value}",
             d.speech_label.value if d.speech_label else "-", d.movement_label.value if d.movement_label else "-",
             "yes" if d.usable else f"no ({d.unusable_reason})", d.text[:60]) for d in demos]
    _print_table(f"{len(rows)} demonstrations", ("id", "demonstrator", "behavior", "scenario", "speech", "movement", "usable", "text"), rows)


@ingest_app.command("skeleton")
@user_errors
def ingest_skeleton_cmd(
    file: Path = typer.Argument(..., help="Skeleton track: long CSV 'frame,joint,x,y,z' (optional 'time'), meters, OpenNI names."),
    out: Optional[Path] = typer.Option(None, help="JSON file for the robot joint track (default: FILE with .json)."),
    mirror: bool = typer.Option(False, help="Mirror the demonstrator (their right arm drives the robot's left)."),
    max_gap: int = typer.Option(10, min=0, help="Longest tracking gap (frames) filled by interpolation."),
    max_lost: float = typer.Option(0.3, min=0.0, max=1.0, help="Lost-frame fraction above which the track is unusable."),
) -> None:
    """Map a demonstrator's skeleton track to Casper's arm angles (Eqs 8-12)."""
    from .ingest.skeleton import ingest_skeleton, write_joint_track_json
    from .labeling import movement_activity

    result = ingest_skeleton(file, mirror=mirror, max_gap=max_gap, max_lost_fraction=max_lost)
    target = out or file.with_suffix(".json")
    write_joint_track_json(result, target)
    status = "usable" if result.usable else f"unusable: {result.unusable_reason}"
    console.print(
        f"{len(result.joints)} frames at {result.rate_hz:g} Hz, {result.filled_frames} filled, "
        f"movement activity {movement_activity(result.joints):.4f} rad/frame, {status} -> {target}"
    )
    for warning in result.warnings:
        err.print(f"warning: {warning}")


@ingest_app.command("audio")
@user_errors
def ingest_audio_cmd(
    file: Path = typer.Argument(..., help="A WAV recording (any common rate, mono or stereo)."),
    out: Optional[Path] = typer.Option(None, help="JSON file for the utterances (default: FILE with .json)."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file (its vocabulary)."),
    transcript: Optional[Path] = typer.Option(None, help="Use this transcript ('start end text' lines, or JSON) instead of recognition."),
    recognizer: str = typer.Option("pocketsphinx", help="Speech recognizer: pocketsphinx (domain language model) or pocketsphinx-general."),
    min_silence: float = typer.Option(1.0, min=0.1, help="Silence (s) that separates two utterances."),
) -> None:
    """Split a recording into utterances at silences, recognize them offline and label their speech."""
    from .activities import load_activity
    from .errors import AudioError
    from .ingest.audio import ingest_audio, ingest_transcript, write_utterances
    from .ingest.recognize import make_recognizer

    act = load_activity(activity)
    if transcript is not None:
        records = ingest_transcript(transcript, activity=act)
    else:
        records = ingest_audio(file, activity=act, recognizer=make_recognizer(recognizer, act), min_silence=min_silence)
    if not records:
        raise AudioError("no utterance was recognized", file=file)
    target = out or file.with_suffix(".json")
    write_utterances(records, target)
    for r in records:
        console.print(f"{r['start']:7.2f}-{r['end']:7.2f}  {r['speech_label']:<10}  {r['text']}", highlight=False)
    console.print(f"{len(records)} utterances -> {target}")


@ingest_app.command("video")
@user_errors
def ingest_video_cmd(
    file: Path = typer.Argument(..., help="A video of the demonstrator facing the camera."),
    out: Optional[Path] = typer.Option(None, help="Skeleton CSV to write (default: FILE with .csv)."),
    mirrored: bool = typer.Option(False, help="The video is mirrored (selfie view)."),
    min_visibility: float = typer.Option(0.5, min=0.0, max=1.0, help="Landmarks less visible than this count as lost."),
) -> None:
    """Pose from video with MediaPipe (the [video] extra), written as a skeleton CSV for `ingest skeleton`."""
    from .ingest.video import video_to_skeleton_csv

    target = out or file.with_suffix(".csv")
    n = video_to_skeleton_csv(file, target, mirrored=mirrored, min_visibility=min_visibility)
    console.print(f"{n} frames -> {target}")


@ingest_app.command("session")
@user_errors
def ingest_session_cmd(
    folder: Path = typer.Argument(..., help="A session folder (scenario.yaml, audio.wav or transcript, skeleton.csv) or a folder of them."),
    db: str = typer.Option("behaviors.db", help="Repository file or SQLAlchemy URL."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    recognizer: str = typer.Option("pocketsphinx", help="Speech recognizer for sessions without a transcript."),
) -> None:
    """Turn recording sessions into labeled demonstrations in the repository, in one transaction."""
    from .activities import load_activity
    from .ingest.recognize import make_recognizer
    from .ingest.session import read_sessions
    from .labeling import MovementThresholds, label_demonstrations
    from .repository import Repository

    act = load_activity(activity)
    demos = read_sessions(folder, act, make_recognizer(recognizer, act))
    with Repository(db) as repo:
        stored = repo.get_setting("movement_thresholds")
        thresholds = MovementThresholds.from_dict(stored) if stored else None
        if thresholds is None and len([d for d in demos if d.usable]) < 3:
            existing = repo.demonstrations(usable=True)
            _, thresholds = label_demonstrations(existing + demos, activity=act)
        labeled, thresholds = label_demonstrations(demos, thresholds=thresholds, activity=act)
        n = repo.import_demonstrations(labeled, source=str(folder))
        if not stored:
            repo.set_setting("movement_thresholds", thresholds.to_dict())
    for d in labeled:
        status = "usable" if d.usable else f"unusable ({d.unusable_reason})"
        console.print(f"{d.id}: {d.behavior}, {d.speech_label.value if d.speech_label else '-'} speech, "
                      f"{d.movement_label.value if d.movement_label else '-'} movement, {status}", highlight=False)
    console.print(f"imported {n} demonstrations into {db}")


@app.command()
@user_errors
def replay(
    demo_id: str = typer.Argument(..., help="Id of a demonstration in the repository."),
    db: str = typer.Option("out/study/behaviors.db", help="Repository file or SQLAlchemy URL."),
    robot: str = typer.Option("console", help="Robot backend: console, audio, sim or rosbag."),
    out: Optional[Path] = typer.Option(None, help="Output: the GIF (sim), the bag folder (rosbag) or the WAV folder (audio)."),
) -> None:
    """Show one demonstration on the robot: its words and its gesture."""
    from .repository import Repository
    from .robot import display
    from .robot.backends import make_robot

    with Repository(db, create=False) as repo:
        demo = repo.get(demo_id)
    options = {}
    if robot in ("sim", "rosbag", "audio"):
        default = {"sim": Path(f"{demo_id}.gif"), "rosbag": Path(f"{demo_id}-bag"), "audio": Path(f"{demo_id}-audio")}[robot]
        options = {"out_dir" if robot == "audio" else "path": out or default}
    with make_robot(robot, **options) as casper:
        display(casper, demo)
    if options:
        console.print(f"{demo_id} ({demo.behavior}, {demo.speech_label.value if demo.speech_label else '-'} speech, "
                      f"{demo.movement_label.value if demo.movement_label else '-'} movement) -> {next(iter(options.values()))}",
                      highlight=False)


@app.command()
@user_errors
def teach(
    sessions: Path = typer.Option(..., "--from", help="A folder of recorded session folders (see `ingest session`)."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    db: str = typer.Option("behaviors.db", help="Repository file or SQLAlchemy URL for the accepted demonstrations."),
    robot: str = typer.Option("console", help="Robot backend that replays each recording: console or sim."),
    out: Path = typer.Option(Path("out/teach"), help="Folder for the sim backend's GIF."),
    recognizer: str = typer.Option("pocketsphinx", help="Speech recognizer for sessions without a transcript."),
) -> None:
    """The study's teaching loop: the robot replays each recording; accept, redo with another, or skip."""
    from .activities import load_activity
    from .ingest.recognize import make_recognizer
    from .repository import Repository
    from .robot.backends import make_robot
    from .robot.teach import teach as run_teach

    act = load_activity(activity)
    options = {"path": out / "teach.gif"} if robot == "sim" else {}
    with Repository(db) as repo, make_robot(robot, **options) as casper:
        result = run_teach(act, sessions, repo, casper, recognizer=make_recognizer(recognizer, act),
                           ask=lambda prompt: typer.prompt(prompt.strip(), default="a", show_default=False),
                           tell=lambda text: console.print(text, highlight=False))
    console.print(f"accepted {len(result.accepted)} demonstrations into {db}; redone or skipped: {len(result.rejected)}")
    if result.missing:
        console.print("still without a demonstration:")
        for title in result.missing:
            console.print(f"  {title}", highlight=False)


@app.command()
@user_errors
def assist(
    user: str = typer.Option(..., help="Bundled user name (user1..user6) or profile YAML file."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    robot: str = typer.Option("console", help="Robot backend: console, audio, sim or rosbag."),
    interactive: bool = typer.Option(False, help="A person types the user's state each turn instead of the simulated user."),
    seed: int = typer.Option(0, help="Seed of the simulated user and of the demonstration choice."),
    out: Path = typer.Option(Path("out/assist"), help="Working folder: repository, CART, policies, session logs."),
    max_turns: int = typer.Option(500, min=1, help="Stop a session after this many turns."),
) -> None:
    """Run one assistance session; the user's policy keeps learning across sessions."""
    from .activities import load_activity
    from .robot.assist import SimulatedUser, TypedUser, Workspace, run_session
    from .robot.backends import make_robot
    from .users import load_profile

    act = load_activity(activity)
    profile = load_profile(user)
    workspace = Workspace(out, act)
    logs = out / "sessions"
    n = len(list(logs.glob(f"{profile.name}-*.json"))) if logs.exists() else 0
    log = logs / f"{profile.name}-{n + 1:03d}.json"
    person = TypedUser(act, tell=console.print) if interactive else SimulatedUser(act, profile, seed)
    options = {"sim": {"path": out / f"{profile.name}-{n + 1:03d}.gif"},
               "rosbag": {"path": out / f"{profile.name}-{n + 1:03d}-bag"},
               "audio": {"out_dir": out / f"{profile.name}-{n + 1:03d}-audio"}}.get(robot, {})

    def show(turn: dict) -> None:
        s, b, r = turn["state"], turn["behavior"], turn["response"]
        console.print(
            f"turn {turn['turn']:3d}  {s['step']}/{s['functioning']}/{s['activity']} -> "
            f"{b['behavior']} ({b['speech']}, {b['movement']}): \"{turn['utterance']}\" -> "
            f"{r['functioning']}/{r['activity']} ({turn['reward']:+.1f})", highlight=False,
        )

    with make_robot(robot, **options) as casper:
        record = run_session(workspace, profile.name, person, casper, seed=seed, max_turns=max_turns, log=log, on_turn=show)
    for note in record["notes"]:
        err.print(note)
    status = "completed the activity" if record["completed"] else f"stopped after {max_turns} turns"
    console.print(f"{profile.name}: {status} in {record['n_turns']} turns, reward {record['total_reward']:+.1f}; "
                  f"policy {workspace.policy_path(profile.name)}; log {log}")


def main() -> None:
    """Console entry point."""
    app(prog_name="assistlearn")


if __name__ == "__main__":
    main()

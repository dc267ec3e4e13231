"""Commands on data: demonstrations, the repository, ingesting recordings."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .._text import plural
from ..errors import UsageError
from ._common import (console, db_option, demos_app, err, ingest_app, number_option, print_warning, repo_app, seed_option,
                      user_errors)
from ._tables import demonstration_tables, format_option, print_tables, say


@demos_app.command("simulate")
@user_errors
def demos_simulate(
    out: Path = typer.Argument(..., help="JSON Lines file to write."),
    seed: int = seed_option("Seed of the simulated study."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    demonstrators: int = typer.Option(15, min=1, help="Number of simulated demonstrators."),
) -> None:
    """Simulate the paper's demonstration study and write it as JSON Lines."""
    from ..activities import load_activity
    from ..demonstrations.jsonl import write_jsonl
    from ..demonstrations.study import StudyConfig, simulate_study

    act = load_activity(activity)
    _not_an_input(out, str(out), act.source, advice="give another file")
    demos = simulate_study(act, StudyConfig(seed=seed, n_demonstrators=demonstrators))
    write_jsonl(out, demos)
    console.print(f"{plural(len(demos), 'demonstration')} ({sum(d.usable for d in demos)} usable) -> {out}")


@demos_app.command("check")
@user_errors
def demos_check(
    file: Path = typer.Argument(..., help="JSON Lines file of demonstrations."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    every: bool = typer.Option(False, "--all", help="List every bad record (one line each), not only the first."),
) -> None:
    """Validate a demonstrations file against the schema and the activity.

    A joint beyond Casper's limits is a warning: the robot clips it."""
    from ..activities import load_activity
    from ..demonstrations.jsonl import check_jsonl

    demos, errors, warnings = check_jsonl(file, activity=load_activity(activity), every=every)
    for warning in warnings:
        print_warning(warning)
    for error in errors:
        err.print(f"error: {error}", highlight=False, soft_wrap=True)
    if errors:
        err.print(f"{file}: {plural(len(errors), 'bad record')} of {len(demos) + len(errors)}", highlight=False, soft_wrap=True)
        raise typer.Exit(2)
    beyond = f" ({plural(len(warnings), 'joint')} beyond Casper's limits, clipped by the robot)" if warnings else ""
    console.print(f"{file}: {plural(len(demos), 'demonstration')}, all valid{beyond}", highlight=False, soft_wrap=True)


def _refused_before_made(db: str, demos: list, source: str, act, label: bool = True) -> None:
    """What a new repository would refuse of the batch (its labels, its records), told before one is
    made for it: a failed import into a new --db leaves no empty repository behind."""
    from ..labeling.store import labeled_from
    from ..repository.locations import exists
    from ..repository.queries import check_records

    if demos and not exists(db):
        if label:
            labeled_from(demos, source, activity=act)
        check_records(demos, source)


@repo_app.command("import")
@user_errors
def repo_import(
    file: Path = typer.Argument(..., help="JSON Lines file of demonstrations."),
    db: str = db_option(),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    label: bool = typer.Option(True, help="Label speech and movement before importing."),
) -> None:
    """Import demonstrations in one transaction: a bad record rejects the whole file.

    A joint beyond Casper's limits is a warning, as in `demos check`: the robot clips it."""
    from ..activities import load_activity
    from ..demonstrations.jsonl import check_jsonl
    from ..labeling import PROVISIONAL, cut_points_kept, import_labeled
    from ..repository import Repository

    act = load_activity(activity)
    demos, _, warnings = check_jsonl(file, activity=act, every=False)  # the first bad record raises
    for warning in warnings:
        print_warning(warning)
    _refused_before_made(db, demos, str(file), act, label)
    with Repository(db) as repo:
        if label and demos:
            n = len(import_labeled(repo, demos, activity=act, source=str(file))[0])
        else:
            n = repo.import_demonstrations(demos, source=str(file))
        total = repo.count()
        provisional = label and demos and not cut_points_kept(repo)
    console.print(f"imported {plural(n, 'demonstration')} into {repo.location} ({total} in all)")
    if provisional:
        console.print(PROVISIONAL, highlight=False)


@repo_app.command("export")
@user_errors
def repo_export(
    out: Path = typer.Argument(..., help="JSON Lines file to write."),
    db: str = db_option(),
) -> None:
    """Export every demonstration as JSON Lines, in import order."""
    from ..demonstrations.jsonl import write_jsonl
    from ..repository import Repository
    from ..repository.locations import database_file

    _not_an_input(out, str(out), database_file(db), advice="give another file")  # a folder: open_private says so
    with Repository(db, create=False) as repo:
        demos = repo.export()
    write_jsonl(out, demos)
    console.print(f"{plural(len(demos), 'demonstration')} -> {out}")


@repo_app.command("upgrade")
@user_errors
def repo_upgrade(db: str = db_option()) -> None:
    """Bring a repository to this assistlearn's schema in one transaction (creating it if new)."""
    from ..repository.opening import upgrade_repository

    info = upgrade_repository(db)
    if info.before is None:
        console.print(f"created the repository {info.location} at schema revision {info.after}", highlight=False)
    elif info.before == info.after:
        console.print(f"{info.location} is at schema revision {info.after}: nothing to upgrade", highlight=False)
    else:
        console.print(f"upgraded {info.location} from schema revision {info.before} to {info.after}", highlight=False)


@repo_app.command("list")
@user_errors
def repo_list(
    db: str = db_option(),
    behavior: Optional[str] = typer.Option(None, help="Only this behavior."),
    speech: Optional[str] = typer.Option(None, help="Only this speech label."),
    movement: Optional[str] = typer.Option(None, help="Only this movement label."),
    demonstrator: Optional[str] = typer.Option(None, help="Only this demonstrator."),
    format: str = format_option(),
) -> None:
    """List demonstrations, filtered by behavior, label or demonstrator."""
    from ..repository import Repository

    with Repository(db, create=False) as repo:
        demos = repo.demonstrations(behavior=behavior, speech=speech, movement=movement, demonstrator=demonstrator)
        # A name the repository does not hold is a typo, as an unknown label is (labels have a vocabulary).
        for option, value, held in (("behavior", behavior, repo.behaviors), ("demonstrator", demonstrator, repo.demonstrators)):
            if value is not None and not demos and value not in (names := held()):
                raise UsageError(f"unknown {option} {value!r} in {repo.location} (choose from {', '.join(names) or 'none: it is empty'})")
    say(format).print(plural(len(demos), "demonstration"), highlight=False)
    print_tables(demonstration_tables(demos, by_behavior=format == "table"), format)


def _not_an_input(out: Path, said: str, *inputs: str | Path | None, advice: str = "give another --out") -> None:
    """Refuse to write ``out`` (``said`` names it) over one of the command's ``inputs`` (a recording, a
    transcript, the repository, the activity file): written over, it would be lost."""
    for given in inputs:
        if given is not None and out.resolve() == Path(given).resolve():
            raise UsageError(f"{said} would overwrite the input {given}: {advice}")


def _output(out: Path | None, file: Path, suffix: str, *inputs: Path | None) -> Path:
    """Where an ingest command writes: ``out``, else ``file`` with ``suffix``. Refused before any work
    if it is one of the command's ``inputs`` (the recording, a transcript: written over, it would be
    lost) or a folder."""
    said = f"--out {out}"
    if out is None:
        named = file if file.name not in ("", ".", "..") else file.resolve()
        if not named.name:
            raise UsageError(f"{file}: give --out (there is no file name to write beside)")
        out = named.with_name(named.name + suffix) if named.is_dir() else named.with_suffix(suffix)
        said = f"the output {out} (FILE with {suffix}, as no --out was given)"
    _not_an_input(out, said, file, *inputs)
    if out.is_dir():
        raise UsageError(f"--out {out} is a folder: give a file")
    return out


@ingest_app.command("skeleton")
@user_errors
def ingest_skeleton_cmd(
    file: Path = typer.Argument(..., help="Skeleton track: long CSV 'frame,joint,x,y,z' (optional 'time'), meters, "
                                "OpenNI names; Azure Kinect body tracking JSON (.json, offline_processor output); "
                                "or a ROS 2 bag of ROS4HRI body tracking (/tf): its folder, .mcap or .db3."),
    out: Optional[Path] = typer.Option(None, help="JSON file for the robot joint track (default: FILE with .json; "
                                       "FILE.joints.json for a .json FILE; FOLDER.json beside a bag folder)."),
    format: str = typer.Option("auto", "--format", help="auto (a folder, .mcap or .db3 is ros4hri, .json "
                               "azure-kinect, anything else csv), csv, azure-kinect or ros4hri."),
    body_id: Optional[str] = typer.Option(None, help="Azure Kinect or ROS4HRI: the body to use (a Kinect body_id; "
                                          "the <id> of a bag's body_<id> frame); default: the one in most frames."),
    mirror: bool = typer.Option(False, help="Mirror the demonstrator (their right arm drives the robot's left)."),
    max_gap: int = typer.Option(10, min=0, help="Longest tracking gap (frames) filled by interpolation."),
    max_lost: float = number_option(0.3, min=0.0, max=1.0, help="Lost-frame fraction above which the track is unusable."),
) -> None:
    """Map a demonstrator's skeleton track to Casper's arm angles (Eqs 8-12)."""
    from ..ingest.skeleton import ingest_skeleton, write_joint_track_json
    from ..labeling import movement_activity

    # A bag folder's name may hold dots (with_suffix would cut them): _output puts .json after it.
    target = _output(out, file, ".json" if file.suffix.lower() != ".json" or file.is_dir() else ".joints.json")
    result = ingest_skeleton(file, mirror=mirror, max_gap=max_gap, max_lost_fraction=max_lost, format=format,
                             body_id=body_id)
    write_joint_track_json(result, target)
    status = "usable" if result.usable else f"unusable: {result.unusable_reason}"
    activity = (f"{movement_activity(result.joints, result.rate_hz):.4f} rad/frame at 30 Hz" if len(result.joints) >= 2
                else "none (one frame)")
    # Two lines: at 80 columns one line would break inside the path it ends with.
    console.print(f"{plural(len(result.joints), 'frame')} at {result.rate_hz:g} Hz, {result.filled_frames} filled, "
                  f"movement activity {activity}")
    console.print(f"{status} -> {target}", highlight=False)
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
    min_silence: float = number_option(1.0, min=0.1, max=60.0, help="Silence (s) that separates two utterances, in [0.1, 60]."),
) -> None:
    """Split a recording into utterances at silences, recognize them offline and label their speech."""
    from ..activities import load_activity
    from ..activities.lexicon import DEFAULT_LEXICON
    from ..errors import AudioError
    from ..ingest.audio import ingest_audio, read_wav
    from ..ingest.recognize import check_within, make_recognizer, read_transcript
    from ..labeling import label_utterances, write_utterances

    act = load_activity(activity)
    target = _output(out, file, ".json", transcript)
    if transcript is not None:  # the recording is read all the same: it must be there, and the transcript its own
        heard = read_transcript(transcript)
        check_within(heard, read_wav(file).duration, transcript=transcript, recording=file)
    else:
        heard = ingest_audio(file, activity=act, recognizer=make_recognizer(recognizer, act), min_silence=min_silence)
    if not heard:
        raise AudioError("no utterance was recognized" if transcript is None else "the transcript holds no utterance",
                         file=file if transcript is None else transcript)
    records = label_utterances(heard, DEFAULT_LEXICON.for_activity(act))
    write_utterances(records, target)
    for r in records:
        console.print(f"{r.start:7.2f}-{r.end:7.2f}  {r.speech_label.value:<10}  {r.text}", highlight=False)
    console.print(f"{plural(len(records), 'utterance')} -> {target}")


@ingest_app.command("video")
@user_errors
def ingest_video_cmd(
    file: Path = typer.Argument(..., help="A video of the demonstrator facing the camera."),
    out: Optional[Path] = typer.Option(None, help="Skeleton CSV to write (default: FILE with .csv)."),
    mirrored: bool = typer.Option(False, help="The video is mirrored (selfie view)."),
    min_visibility: float = number_option(0.5, min=0.0, max=1.0, help="Landmarks at least this visible are seen; "
                                         "shoulders less visible are lost."),
    keep_estimated: bool = typer.Option(True, "--keep-estimated/--drop-estimated", help="Elbows and wrists MediaPipe cannot see keep its estimate "
                                        "(reported as estimated); --drop-estimated: they are lost."),
    format: str = format_option(),
) -> None:
    r"""Pose from video with MediaPipe (the \[video] extra), written as a skeleton CSV for `ingest skeleton`."""
    # (\[ : the help is rich markup, where a bare [video] is a style tag and vanishes.)
    from .._tables import Column, Table
    from ..ingest.video import video_to_skeleton_csv

    target = _output(out, file, ".csv")
    poses = video_to_skeleton_csv(file, target, mirrored=mirrored, min_visibility=min_visibility,
                                  keep_estimated=keep_estimated)
    report = poses.report()
    rows = tuple((joint, *(s[k] for k in ("seen", "estimated", "lost"))) for joint, s in report["joints"].items())
    columns = (Column("joint", "joint", left=True),
               *(Column(k, k, f"share of frames {k}" if k == "seen" else "", fmt="{:.0%}") for k in ("seen", "estimated", "lost")))
    print_tables([Table(f"{plural(poses.n_frames, 'frame')} -> {target}", columns, rows)], format)
    for advice in report["advice"]:
        err.print(f"note: {advice}")


@ingest_app.command("session")
@user_errors
def ingest_session_cmd(
    folder: Path = typer.Argument(..., help="A session folder (scenario.yaml, audio.wav or transcript, skeleton.csv, .json, .mcap, .db3 or a bag folder skeleton/) or a folder of them."),
    db: str = db_option(),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    recognizer: str = typer.Option("pocketsphinx", help="Speech recognizer for sessions without a transcript."),
) -> None:
    """Turn recording sessions into labeled demonstrations in the repository, in one transaction."""
    from ..activities import load_activity
    from ..errors import RepositoryError
    from ..ingest.recognize import make_recognizer
    from ..ingest.session import read_sessions
    from ..labeling import PROVISIONAL, cut_points_kept, import_labeled, transcripts_by_label
    from ..repository import Repository

    act = load_activity(activity)
    try:  # what caregivers said in the repository also trains the recognizer's model
        with Repository(db, create=False) as repo:
            said = transcripts_by_label(repo.demonstrations(activity=act.name))
    except RepositoryError:  # none yet (or unreadable: said below, before anything is written)
        said = None
    demos = read_sessions(folder, act, make_recognizer(recognizer, act, transcripts=said), warn=print_warning)
    _refused_before_made(db, demos, str(folder), act)
    with Repository(db) as repo:
        labeled, _ = import_labeled(repo, demos, activity=act, source=str(folder))
        provisional = not cut_points_kept(repo)
    for d in labeled:
        status = "usable" if d.usable else f"unusable ({d.unusable_reason})"
        console.print(f"{d.id}: {d.behavior}, {d.speech_label.value if d.speech_label else '-'} speech, "
                      f"{d.movement_label.value if d.movement_label else '-'} movement, {status}", highlight=False)
    console.print(f"imported {plural(len(labeled), 'demonstration')} into {repo.location}")
    if provisional:
        console.print(PROVISIONAL, highlight=False)



"""Recording sessions to demonstration records.

A session is a folder holding one demonstration::

    session/
      scenario.yaml     demonstrator, behavior (or Table 1 number), step, functioning, activity
      audio.wav         the caregiver's speech (or transcript.txt / transcript.json instead)
      skeleton.csv      the caregiver's skeleton track (see assistlearn.ingest.skeleton),
                        or skeleton.json from the Azure Kinect Body Tracking SDK (assistlearn.ingest.kinect),
                        or a ROS 2 bag of ROS4HRI body frames (assistlearn.ingest.ros4hri): its storage
                        file skeleton.mcap or skeleton.db3, or its rosbag2 folder named skeleton/

``scenario.yaml`` may also give ``id``; otherwise the folder name is the id
(either a safe name, :data:`~assistlearn._files.SAFE_NAME`: it may name files). A
folder of such folders is many sessions. Every file read is a regular file inside
its session folder (a bag folder's too): a link that leads out of it is refused. :func:`read_sessions` turns them into
:class:`~assistlearn.demonstrations.Demonstration` records (unlabeled); the CLI
labels them and imports them into the repository in one transaction.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from .._files import SAFE_NAME, load_yaml
from .._schema import NAME_FORMAT
from ..activities import Activity
from ..demonstrations.jsonl import check_activity
from ..demonstrations.record import Demonstration
from ..errors import DemonstrationError, NoSpeechError
from ..states import ActivityState, FunctioningState
from .audio import check_audio, ingest_audio
from .recognize import Recognizer, read_transcript
from .skeleton import ingest_skeleton

SCENARIO_FILE = "scenario.yaml"
TRANSCRIPTS = ("transcript.txt", "transcript.json")
BAG_FOLDER = "skeleton"
"""A session's skeleton as a rosbag2 folder (``metadata.yaml`` beside its storage files)."""
UNREAD_AUDIO = (".mp3", ".m4a", ".aac", ".ogg", ".oga", ".opus", ".flac", ".wma", ".aif", ".aiff", ".webm", ".amr",
                ".3gp", ".caf")
"""Suffixes of sound recordings that are not WAV: a session holding one and no speech file did record its
speech, so it is refused, naming the file, rather than kept as a session without speech."""
SKELETONS = ("skeleton.csv", "skeleton.json", "skeleton.mcap", "skeleton.db3", BAG_FOLDER)
"""A session's skeleton track: exactly one of these (read by :func:`.skeleton.read_skeleton`'s ``auto``)."""

SCENARIO_SCHEMA: dict = {
    "type": "object",
    "required": ["demonstrator", "step", "functioning", "activity"],
    "anyOf": [{"required": ["behavior"]}, {"required": ["number"]}],
    "additionalProperties": False,
    "properties": {
        "id": {"type": "string", **NAME_FORMAT, "pattern": SAFE_NAME},
        "demonstrator": {"type": "string", **NAME_FORMAT, "minLength": 1},
        "behavior": {"type": "string"},
        "number": {"type": "integer", "minimum": 1},
        "step": {"type": "string"},
        "functioning": {"enum": list(FunctioningState.names())},
        "activity": {"enum": list(ActivityState.names())},
    },
}


def session_folders(folder: str | Path) -> list[Path]:
    """The session folders under ``folder``: itself if it is one, else its sub-folders that are."""
    folder = Path(folder)
    if not folder.is_dir():
        raise DemonstrationError("not a folder", file=folder)
    if (folder / SCENARIO_FILE).exists():
        return [folder]
    found = sorted(p for p in folder.iterdir() if (p / SCENARIO_FILE).exists())
    if not found:
        raise DemonstrationError(f"no session here (a session folder holds {SCENARIO_FILE})", file=folder)
    return found


def _number(activity: Activity, behavior: str, step: str, file: Path) -> int:
    """The activity's demonstrated behavior a session belongs to: same class, the step allowed if possible."""
    entries = [d for d in activity.demonstrations if d.behavior == behavior]
    if not entries:
        raise DemonstrationError(f"the activity has no demonstrated behavior {behavior!r}", file=file, field="behavior")
    for d in entries:
        if step in d.scenario.steps:
            return d.number
    return entries[0].number


def _own_file(folder: Path, path: Path) -> Path:
    """``path``, if it is a regular file inside ``folder`` once links are followed."""
    try:
        target = path.resolve(strict=True)
    except (OSError, RuntimeError):
        raise DemonstrationError("cannot read file (a broken or looping link)", file=path) from None
    if not target.is_relative_to(folder.resolve()):
        raise DemonstrationError("links outside its session folder: refused", file=path)
    if not target.is_file():
        raise DemonstrationError("not a regular file", file=path)
    return path


def _own_skeleton(folder: Path, path: Path) -> Path:
    """``path``, a skeleton file, or the bag folder whose every entry is a regular file inside ``folder``."""
    if path.name != BAG_FOLDER:
        return _own_file(folder, path)
    if path.is_symlink() or not path.is_dir():
        raise DemonstrationError("must be a ROS 2 bag's folder (rosbag2: metadata.yaml beside its storage "
                                 "files), not a link or a file", file=path)
    for entry in sorted(path.iterdir()):
        _own_file(folder, entry)
    return path


def _no_unread_speech(folder: Path) -> None:
    """Refuse a session whose speech is in a file of a name or format not read (:data:`UNREAD_AUDIO`,
    ``Transcript.TXT``): stored, it would read as a session in which nothing was said."""
    for path in sorted(folder.iterdir()):
        if path.suffix.lower() in UNREAD_AUDIO or (path.name.lower() in TRANSCRIPTS and path.name not in TRANSCRIPTS):
            raise DemonstrationError(f"a recording of the speech that is not read: speech is a WAV file "
                                     f"(audio.wav), {' or '.join(TRANSCRIPTS)}", file=path)


def read_session(
    folder: str | Path, activity: Activity, recognizer: Recognizer | None = None, *, min_silence: float = 1.0,
    warn: Callable[[str], None] | None = None,
) -> Demonstration:
    """One session folder to an unlabeled demonstration record; ``warn`` is told what the skeleton
    track's reading warns of (another person, two bodies, sides swapped), naming the file.

    Raises
    ------
    DemonstrationError, AudioError, SkeletonError, ActivityError
        Naming the file (and field) that is wrong.
    """
    return _recognized(_checked(Path(folder), activity, warn), activity, recognizer, min_silence)


@dataclass(frozen=True)
class _Checked:
    """A session folder read and checked whole but for the recognition of its recording."""

    demo: Demonstration
    """The record, with the transcript's utterances (none yet if the speech is a recording)."""
    recording: Path | None
    """The WAV file still to recognize."""
    track_problem: str | None
    """Why the skeleton track is unusable, if it is."""


def _checked(folder: Path, activity: Activity, warn: Callable[[str], None] | None) -> _Checked:
    """Every check :func:`read_session` makes, the recording's header included, without recognizing it."""
    scenario_file = _own_file(folder, folder / SCENARIO_FILE)
    sc = load_yaml(scenario_file, SCENARIO_SCHEMA, error=DemonstrationError)
    if "id" not in sc and not re.fullmatch(SAFE_NAME, folder.name):
        raise DemonstrationError(f"the folder's name is not a safe id ({SAFE_NAME}): give one as id",
                                 file=scenario_file, field="id")
    if "behavior" in sc and sc["behavior"] not in activity.behavior_ids:
        raise DemonstrationError(
            f"unknown behavior {sc['behavior']!r} (choose from {', '.join(activity.behavior_ids)})",
            file=scenario_file, field="behavior",
        )
    if sc["step"] not in activity.step_ids:
        raise DemonstrationError(
            f"unknown step {sc['step']!r} (choose from {', '.join(activity.step_ids)})", file=scenario_file, field="step"
        )
    if "number" in sc:  # with a behavior too, check_activity below tells whether the two agree
        number = sc["number"]
        behavior = sc.get("behavior") or next((d.behavior for d in activity.demonstrations if d.number == number), "")
    else:
        behavior = sc["behavior"]
        number = _number(activity, behavior, sc["step"], scenario_file)

    # A link that leads nowhere is a transcript that cannot be read, not a session without speech.
    speech = [_own_file(folder, folder / t) for t in TRANSCRIPTS if (folder / t).exists() or (folder / t).is_symlink()]
    speech += [_own_file(folder, w) for w in sorted(folder.iterdir()) if w.suffix.lower() == ".wav"]
    if not speech:
        _no_unread_speech(folder)
    if len(speech) > 1:  # which one was the session's? Neither is dropped in silence.
        raise DemonstrationError(f"a session holds one recording or transcript of its speech, found "
                                 f"{' and '.join(p.name for p in speech)}", file=folder)
    recording = speech[0] if speech and speech[0].suffix.lower() == ".wav" else None
    if recording is not None:
        check_audio(recording)
    utterances = tuple(read_transcript(speech[0])) if speech and recording is None else ()

    skeletons = [folder / name for name in SKELETONS if (folder / name).exists() or (folder / name).is_symlink()]
    if len(skeletons) != 1:
        names = [f"{BAG_FOLDER}/" if p.name == BAG_FOLDER else p.name for p in skeletons]
        found = (("both " if len(names) == 2 else "") + " and ".join(names) if names
                 else f"no {', '.join(SKELETONS[:-1])} or {BAG_FOLDER}/")
        raise DemonstrationError(f"a session holds one skeleton track, found {found}", file=folder)
    skeleton = _own_skeleton(folder, skeletons[0])
    track = ingest_skeleton(skeleton)
    for warning in track.warnings if warn is not None else ():
        warn(f"{skeleton}: {warning}")
    demo = Demonstration(
        id=str(sc.get("id", folder.name)),
        demonstrator=sc["demonstrator"],
        activity=activity.name,
        number=int(number),
        behavior=behavior,
        step=sc["step"],
        functioning=FunctioningState(sc["functioning"]),
        activity_state=ActivityState(sc["activity"]),
        utterances=utterances,
        joints=track.joints,
        rate_hz=track.rate_hz,
    )
    check_activity(demo, activity, file=scenario_file)
    return _Checked(demo, recording, None if track.usable else track.unusable_reason)


def _recognized(checked: _Checked, activity: Activity, recognizer: Recognizer | None, min_silence: float) -> Demonstration:
    """The checked session's record with its recording recognized, and whether it is usable."""
    utterances = checked.demo.utterances
    if checked.recording is not None:
        try:
            utterances = tuple(ingest_audio(checked.recording, activity=activity, recognizer=recognizer,
                                            min_silence=min_silence))
        except NoSpeechError:  # a silent recording is a session without speech, as an empty transcript is
            utterances = ()
    reasons = [checked.track_problem] if checked.track_problem else []
    if not utterances:
        reasons.append("no speech recorded")
    return replace(checked.demo, utterances=utterances, usable=not reasons, unusable_reason="; ".join(reasons) or None)


def read_sessions(
    folder: str | Path, activity: Activity, recognizer: Recognizer | None = None, *, min_silence: float = 1.0,
    warn: Callable[[str], None] | None = None,
) -> list[Demonstration]:
    """Every session under ``folder`` (see :func:`session_folders`); all are read before any is used.
    Every file of every session is checked before any recording is recognized, which takes seconds
    each: a mistake in the last session is told at once, not after the others were heard."""
    folders = session_folders(folder)
    checked = [_checked(f, activity, warn) for f in folders]
    seen: set[str] = set()
    for c, f in zip(checked, folders):
        if c.demo.id in seen:
            raise DemonstrationError(f"duplicate id {c.demo.id!r}", file=f / SCENARIO_FILE, field="id")
        seen.add(c.demo.id)
    return [_recognized(c, activity, recognizer, min_silence) for c in checked]

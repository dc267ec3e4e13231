"""Recording sessions -> demonstrations -> repository (assistlearn ingest session)."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
from session_support import make_bag_session, make_session, write_kinect_skeleton, write_skeleton
from typer.testing import CliRunner

from assistlearn.cli import app
from assistlearn.errors import AudioError, DemonstrationError, SkeletonError
from assistlearn.ingest.session import read_session, read_sessions, session_folders
from assistlearn.repository import Repository

RUNNER = CliRunner(env={"ASSISTLEARN_DEBUG": None})


def test_one_session_becomes_one_demonstration(tea, tmp_path) -> None:
    demo = read_session(make_session(tmp_path / "s1"), tea)
    assert demo.id == "s1" and demo.behavior == "instruct_next_step" and demo.step == "fill_kettle"
    assert demo.number == 3  # Table 1: "Instruct the senior to fill the kettle."
    assert demo.text == "Can you fill the kettle?" and demo.usable
    assert demo.joints.shape == (45, 6) and np.isfinite(demo.joints).all()


def test_a_number_and_a_behavior_that_disagree_are_refused_not_one_dropped(tea, tmp_path) -> None:
    folder = make_session(tmp_path / "s1")  # behavior: instruct_next_step
    scenario = folder / "scenario.yaml"
    scenario.write_text(scenario.read_text() + "number: 1\n")  # Table 1's 1 is "invite"
    with pytest.raises(DemonstrationError, match="field 'behavior': demonstration 1 is behavior 'invite', not "
                                                 "'instruct_next_step'"):
        read_session(folder, tea)
    scenario.write_text(scenario.read_text().replace("number: 1", "number: 3"))  # the two agree
    assert read_session(folder, tea).number == 3


def test_a_session_with_an_azure_kinect_skeleton(tea, tmp_path) -> None:
    folder = make_session(tmp_path / "s1")
    csv_demo = read_session(folder, tea)
    (folder / "skeleton.csv").unlink()
    write_kinect_skeleton(folder / "skeleton.json", wave=0.5)
    demo = read_session(folder, tea)
    assert demo.usable and demo.rate_hz == 30.0
    np.testing.assert_allclose(demo.joints, csv_demo.joints, atol=1e-9)
    write_skeleton(folder / "skeleton.csv")
    with pytest.raises(DemonstrationError, match="one skeleton track, found both skeleton.csv and skeleton.json"):
        read_session(folder, tea)
    for name in ("skeleton.csv", "skeleton.json"):
        (folder / name).unlink()
    with pytest.raises(DemonstrationError, match="found no skeleton.csv, skeleton.json, .* or skeleton/"):
        read_session(folder, tea)


def test_a_session_with_a_ros2_bag_folder_or_storage_file(tea, tmp_path) -> None:
    folder = make_bag_session(tmp_path / "s1")
    demo = read_session(folder, tea)
    assert demo.usable and demo.joints.shape[1] == 6 and len(demo.joints) > 30 and np.isfinite(demo.joints).all()
    one_file = read_session(make_bag_session(tmp_path / "s2", as_file=True), tea)
    np.testing.assert_array_equal(one_file.joints, demo.joints)
    outside = tmp_path / "elsewhere.db3"
    (folder / "skeleton" / "recording.db3").rename(outside)
    (folder / "skeleton" / "recording.db3").symlink_to(outside)
    with pytest.raises(DemonstrationError, match="links outside its session folder"):
        read_session(folder, tea)
    write_skeleton(folder / "skeleton.csv")
    with pytest.raises(DemonstrationError, match="found both skeleton.csv and skeleton/"):
        read_session(folder, tea)


def test_cli_imports_a_session_with_a_ros2_bag(tmp_path) -> None:
    make_bag_session(tmp_path / "bagged", id_="bagged-1")
    db = tmp_path / "behaviors.db"
    result = RUNNER.invoke(app, ["ingest", "session", str(tmp_path / "bagged"), "--db", str(db)])
    assert result.exit_code == 0, result.output
    with Repository(db) as repo:
        demo = repo.get("bagged-1")
    assert demo.usable and demo.movement_label is not None and len(demo.joints) > 30
    (tmp_path / "bagged" / "skeleton" / "metadata.yaml").write_text("rosbag2_bagfile_information: [\n")
    bad = RUNNER.invoke(app, ["ingest", "session", str(tmp_path / "bagged"), "--db", str(db)])
    assert bad.exit_code == 2 and "Traceback" not in bad.output and "skeleton" in bad.output
    assert len(bad.output.strip().splitlines()) == 1, bad.output


def test_a_session_without_speech_is_kept_but_unusable(tea, tmp_path) -> None:
    demo = read_session(make_session(tmp_path / "s1", text=None), tea)
    assert not demo.usable and "no speech" in demo.unusable_reason


@pytest.mark.parametrize("target", ["missing.txt", "transcript.txt"])
def test_a_transcript_link_that_leads_nowhere_is_refused_not_taken_for_silence(tea, tmp_path, target) -> None:
    folder = make_session(tmp_path / "s1", text=None)
    (folder / "transcript.txt").symlink_to(folder / target)  # broken, or a loop onto itself
    with pytest.raises(DemonstrationError, match="a broken or looping link") as info:
        read_session(folder, tea)
    assert info.value.file == str(folder / "transcript.txt")


def test_a_folder_of_sessions(tea, tmp_path) -> None:
    for name in ("b", "a"):
        make_session(tmp_path / "all" / name)
    assert [p.name for p in session_folders(tmp_path / "all")] == ["a", "b"]
    assert [d.id for d in read_sessions(tmp_path / "all", tea)] == ["a", "b"]


@pytest.mark.parametrize(
    "kwargs, field",
    [({"behavior": "dance"}, "behavior"), ({"step": "boil_egg"}, "step")],
)
def test_a_bad_scenario_names_the_file_and_field(tea, tmp_path, kwargs, field) -> None:
    with pytest.raises(DemonstrationError) as info:
        read_session(make_session(tmp_path / "s1", **kwargs), tea)
    assert "scenario.yaml" in str(info.value) and f"field '{field}'" in str(info.value)


def test_duplicate_ids_are_refused(tea, tmp_path) -> None:
    make_session(tmp_path / "all" / "a", id_="same")
    make_session(tmp_path / "all" / "b", id_="same")
    with pytest.raises(DemonstrationError, match="duplicate id"):
        read_sessions(tmp_path / "all", tea)


def test_cli_imports_labeled_sessions_in_one_transaction(tmp_path) -> None:
    make_session(tmp_path / "all" / "a", text="Fill the kettle with water.", wave=0.8)
    make_session(tmp_path / "all" / "b", text="Maybe you could fill the kettle.", wave=0.0)
    make_session(tmp_path / "all" / "c", text="How are you doing today?", wave=0.3)
    db = tmp_path / "behaviors.db"
    result = RUNNER.invoke(app, ["ingest", "session", str(tmp_path / "all"), "--db", str(db)])
    assert result.exit_code == 0, result.output
    with Repository(db) as repo:
        demos = {d.id: d for d in repo.export()}
    assert [demos[k].speech_label.value for k in "abc"] == ["assertive", "suggestive", "other"]
    assert demos["a"].movement_label.value == "high" and demos["b"].movement_label.value == "low"

    before = db.read_bytes()
    make_session(tmp_path / "more" / "d")
    make_session(tmp_path / "more" / "e", behavior="dance")
    bad = RUNNER.invoke(app, ["ingest", "session", str(tmp_path / "more"), "--db", str(db)])
    assert bad.exit_code == 2 and "Traceback" not in bad.output
    assert "field 'behavior'" in bad.output and "scenario.yaml" in bad.output
    assert db.read_bytes() == before


def test_what_reading_the_track_warns_of_is_said_by_ingest_session(tmp_path) -> None:
    # The tracker switched to someone a metre to the side at frame 20: `ingest skeleton` warns of it,
    # and so does `ingest session` now (it kept it to itself).
    import csv

    from session_support import skeleton_frames

    folder = make_session(tmp_path / "s1")
    with (folder / "skeleton.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["frame", "joint", "x", "y", "z"])
        for f, joints in enumerate(skeleton_frames(45)):
            for name, (x, y, z) in joints.items():
                w.writerow([f, name, x + (1.0 if f >= 20 else 0.0), y, z])
    result = RUNNER.invoke(app, ["ingest", "session", str(folder), "--db", str(tmp_path / "b.db")])
    assert result.exit_code == 0, result.output
    assert f"warning: {folder / 'skeleton.csv'}: the shoulders jump" in result.stderr  # one line: the path whole


def test_a_session_with_recorded_audio(tea, tmp_path) -> None:
    folder = make_session(tmp_path / "s1", text=None)
    subprocess.run(["espeak-ng", "-v", "en-us", "-w", str(folder / "audio.wav"), "Now turn the kettle on."], check=True)
    demo = read_session(folder, tea)
    assert demo.usable and len(demo.utterances) == 1
    assert "kettle" in demo.text.lower() and demo.utterances[0].audio.endswith("audio.wav")


def test_a_session_with_two_recordings_of_its_speech_is_refused(tea, tmp_path) -> None:
    # Exactly one of audio.wav, transcript.txt, transcript.json: the others were dropped in silence.
    folder = make_session(tmp_path / "s1")  # transcript.txt
    (folder / "transcript.json").write_text('[{"start": 0.2, "end": 1.8, "text": "Fill the kettle."}]')
    with pytest.raises(DemonstrationError, match="found transcript.txt and transcript.json"):
        read_session(folder, tea)
    (folder / "transcript.json").unlink()
    subprocess.run(["espeak-ng", "-w", str(folder / "audio.wav"), "Fill the kettle."], check=True)
    with pytest.raises(DemonstrationError, match="found transcript.txt and audio.wav") as info:
        read_session(folder, tea)
    assert info.value.file == str(folder)


@pytest.mark.parametrize("name", ["audio.mp3", "speech.M4A", "Transcript.TXT"])
def test_speech_in_a_file_not_read_is_refused_not_kept_as_no_speech(tea, tmp_path, name) -> None:
    folder = make_session(tmp_path / "s1", text=None)
    (folder / name).write_bytes(b"ID3\x03" + bytes(100))
    with pytest.raises(DemonstrationError) as info:  # was stored as unusable, "no speech recorded"
        read_session(folder, tea)
    assert str(info.value) == (f"{folder / name}: a recording of the speech that is not read: speech is a WAV file "
                               "(audio.wav), transcript.txt or transcript.json")
    (folder / name).unlink()
    (folder / "notes.txt").write_text("a caregiver's notes are no speech")
    assert read_session(folder, tea).unusable_reason == "no speech recorded"


def test_a_wav_of_an_upper_case_suffix_is_the_sessions_recording(tea, tmp_path) -> None:
    from audio_support import write_wav

    folder = make_session(tmp_path / "s1")
    write_wav(folder / "AUDIO.WAV", np.zeros(16000), 16000)
    with pytest.raises(DemonstrationError, match="found transcript.txt and AUDIO.WAV"):  # was ignored
        read_session(folder, tea)


def test_a_silent_recording_is_a_session_without_speech_not_a_refused_batch(tea, tmp_path) -> None:
    from audio_support import write_wav

    folder = make_session(tmp_path / "s1", text=None)
    write_wav(folder / "audio.wav", np.zeros(16000 * 2), 16000)
    demo = read_session(folder, tea)
    assert not demo.usable and demo.unusable_reason == "no speech recorded"


def test_teach_accepts_redoes_and_skips(tea, tmp_path) -> None:
    import io

    from assistlearn.robot.backends import make_robot
    from assistlearn.robot.teach import teach

    root = tmp_path / "rec"
    make_session(root / "a1", text="Fill the kettle with water.")                      # number 3
    make_session(root / "a2", text="Can you fill the kettle?")                         # number 3 again
    make_session(root / "b1", behavior="invite", step="invite", text="Would you like to make a cup of tea?")
    answers = iter(["s", "r", "x", "a"])  # in Table 1 order: b1 skip; a1 redo; a2 a typo, then accept
    told: list[str] = []
    with Repository(tmp_path / "behaviors.db") as repo, make_robot("console", stream=io.StringIO()) as robot:
        result = teach(tea, root, repo, robot, ask=lambda prompt: next(answers), tell=told.append)
        stored = [d.id for d in repo.export()]
    assert [d.id for d in result.accepted] == ["a2"] and stored == ["a2"]
    assert result.rejected == ["b1", "a1"]
    assert any("please answer" in t for t in told)
    assert "1. Invite the senior to make tea." in result.missing
    assert len(result.missing) == len(tea.demonstrations) - 1



class _Heard:
    """A recognizer that counts what it was asked to hear (the point is when, not what)."""

    def __init__(self) -> None:
        self.calls = 0

    def transcribe(self, audio_16k) -> str:
        self.calls += 1
        return "fill the kettle"


@pytest.mark.parametrize("spoil", ["recording", "skeleton", "id"])
def test_every_session_is_checked_before_any_recording_is_heard(tea, tmp_path, spoil) -> None:
    """A mistake in the last of many sessions used to be told only after every recording before it
    was recognized (33 sessions, a fake WAV last: 16.5 s); now every file is checked first."""
    for name in ("a", "b", "c"):
        folder = make_session(tmp_path / "all" / name, text=None)
        subprocess.run(["espeak-ng", "-w", str(folder / "audio.wav"), "Fill the kettle."], check=True)
    heard = _Heard()
    assert [d.id for d in read_sessions(tmp_path / "all", tea, heard)] == ["a", "b", "c"]
    assert heard.calls >= 3
    last = tmp_path / "all" / "c"
    if spoil == "recording":
        (last / "audio.wav").write_text("not a recording")
        expected = AudioError
    elif spoil == "skeleton":
        (last / "skeleton.csv").write_text("frame,time\n1,x\n")
        expected = SkeletonError
    else:
        for name in ("b", "c"):
            scenario = tmp_path / "all" / name / "scenario.yaml"
            scenario.write_text(scenario.read_text() + "id: same\n")
        expected = DemonstrationError
    heard = _Heard()
    with pytest.raises(expected) as info:
        read_sessions(tmp_path / "all", tea, heard)
    assert str(last) in str(info.value) and heard.calls == 0

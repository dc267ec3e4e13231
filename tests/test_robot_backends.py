"""The robot's four backends: console, audio, the simulator's GIF and the ROS 2 bag.

The model and trajectory preparation are tested in ``test_robot.py``.
"""

from __future__ import annotations

import io
import wave

import numpy as np
import pytest
from PIL import Image
from robot_support import RATE, demo, wave_track
from rosbags.rosbag2 import Reader

from assistlearn.robot import (
    ARM_JOINT_NAMES,
    NECK_JOINT_NAMES,
    Expression,
    RobotError,
    arm_points,
    display,
    make_robot,
)
from assistlearn.robot.backends import BACKENDS, backend_class
from assistlearn.robot.backends.sim import HAND_COLORS, SimRobot
from assistlearn.robot.model import NOD_DEPTH_RAD


def test_console_log_reads_like_the_session():
    out = io.StringIO()
    robot = make_robot("console", stream=out)
    display(robot, demo())
    robot.nod()
    robot.show("Fill the kettle")
    robot.close()
    lines = out.getvalue().splitlines()
    assert lines[0] == "[face] neutral"
    assert lines[1].startswith("[arms] 60 frames over 2.0 s, peak right shoulder 1.1 rad")
    assert "slowed" not in lines[1]
    assert lines[2:] == ["[say] Can you fill the kettle?", "[say] It is right there.", "[face] happy",
                         "[head] nod, 1.2 s", "[tablet] Fill the kettle", lines[-1]]
    assert lines[-1].startswith("[end] ")
    with pytest.raises(RobotError, match="closed"):
        robot.say("again")


def test_console_says_when_a_gesture_is_slowed_and_timestamps():
    out = io.StringIO()
    robot = make_robot("console", stream=out, timestamps=True)
    fast = np.zeros((7, 6))
    fast[:, 3] = np.linspace(0.0, 1.5, 7)
    robot.play(fast, RATE, speech=[(0.1, "Look.")])
    first, wrapped, second = out.getvalue().splitlines()
    # 90 characters on one line: wrapped at 80 (a StringIO is no terminal), under the text after [arms].
    assert first == "  0.00 s [arms] 24 frames over 0.8 s, peak right shoulder 1.5 rad (was 0.2 s:"
    assert wrapped == " " * 16 + "slowed to 2 rad/s)"
    assert second == "  0.38 s [say] Look."  # with the pose of 0.1 s: all steps slowed alike, x23/6


def test_console_wraps_at_the_width_under_the_tag_words_whole(monkeypatch):
    said = "Can you fill the kettle now? It is on the counter, next to the sink, under-the-window side."
    out = io.StringIO()
    robot = make_robot("console", stream=out, width=40)
    robot.say(said)
    robot.show("x" * 50)  # longer than a line: overflows it whole, never cut
    lines = out.getvalue().splitlines()
    say = lines[:-1]
    assert say[0].startswith("[say] Can you")
    assert all(line.startswith(" " * 6) and line[6] != " " for line in say[1:])  # under the words, not the tag
    assert all(len(line) <= 40 for line in say) and len(say) == 3
    assert " ".join(line.strip() for line in say) == "[say] " + said  # the same words, none split
    assert lines[-1] == "[tablet] " + "x" * 50
    out = io.StringIO()
    make_robot("console", stream=out, width=20).say("Pour in 250 ml.")  # "250" fits line 1, not "250 ml."
    assert out.getvalue().splitlines() == ["[say] Pour in", "      250 ml."]  # a number keeps its unit
    # Without a width: COLUMNS when set (as in a terminal), else 80 for a stream that is no terminal.
    monkeypatch.setenv("COLUMNS", "30")
    out = io.StringIO()
    make_robot("console", stream=out).say(said)
    assert max(map(len, out.getvalue().splitlines())) <= 30
    monkeypatch.delenv("COLUMNS")
    out = io.StringIO()
    make_robot("console", stream=out).say(said)
    assert out.getvalue().splitlines()[0] == "[say] " + said[:said.index(" under")]


def test_audio_robot_writes_a_wav_per_utterance(tmp_path):
    robot = make_robot("audio", out_dir=tmp_path / "speech")
    display(robot, demo())
    path = robot.say("-- starts with a dash")
    robot.close()
    assert robot.paths[-1] == path and len(robot.paths) == 3
    assert [p.name for p in robot.paths] == ["000-can-you-fill-the-kettle.wav", "001-it-is-right-there.wav",
                                             "002-starts-with-a-dash.wav"]
    seconds = []
    for p in robot.paths:
        with wave.open(str(p)) as w:
            assert w.getnframes() > 0 and w.getsampwidth() == 2
            seconds.append(w.getnframes() / w.getframerate())
    assert all(0.3 < s < 5 for s in seconds)


def test_sim_robot_renders_fk_positions_into_the_gif(tmp_path):
    robot = SimRobot(tmp_path / "casper.gif", linger=0.0)
    sent = robot.play(wave_track(30), RATE)  # 1 s: slowed down to 2 rad/s
    robot.express("happy")
    neck = robot.nod()
    robot.close()
    with Image.open(robot.path) as gif:
        assert gif.n_frames == len(sent) + len(neck) == len(robot.frames)
        images = []
        for i in (0, 15, 29, len(sent) + 5):
            gif.seek(i)
            images.append((i, np.asarray(gif.convert("RGB")).astype(int)))
    assert robot.frames[0].expression is Expression.NEUTRAL and robot.frames[-1].expression is Expression.HAPPY
    np.testing.assert_allclose(robot.frames[len(sent) + 10].neck, neck[10])
    # The documented projection: front view horizontal = robot y, side view = robot x.
    hanging = arm_points(np.zeros(6))[0, 2]  # left hand, arm down
    np.testing.assert_allclose(SimRobot.to_pixels(hanging, "front"), [(0.19 + 0.8) * 200, 400 - 50 - 0.45 * 200])
    for i, frame in enumerate(robot.frames[: len(sent)]):
        points = arm_points(sent[i])
        np.testing.assert_allclose(frame.front, SimRobot.to_pixels(points, "front"), atol=0.5)
        np.testing.assert_allclose(frame.side, SimRobot.to_pixels(points, "side"), atol=0.5)
    # And they are where the hand markers are in the image.
    for i, rgb in images:
        frame = robot.frames[i]
        for arm, view in ((1, "front"), (0, "front"), (1, "side")):
            col, row = getattr(frame, view)[arm, 2]
            color = np.array([int(HAND_COLORS[arm][k: k + 2], 16) for k in (1, 3, 5)])
            r0, c0 = int(row) - 15, int(col) - 15
            window = rgb[r0: r0 + 31, c0: c0 + 31]
            rows, cols = np.nonzero(np.abs(window - color).sum(axis=2) == 0)
            assert len(rows) > 10, (i, arm, view)
            np.testing.assert_allclose([cols.mean() + c0 + 0.5, rows.mean() + r0 + 0.5], [col, row], atol=1.5)


def test_sim_robot_refuses_a_folder_as_its_gif_before_drawing(tmp_path):
    with pytest.raises(RobotError) as info:  # was "<parent>/.<name>.<random>.tmp: is a directory", once drawn
        SimRobot(tmp_path, linger=0.0)
    assert str(info.value) == f"{tmp_path}: is a folder: give the GIF's file name"


def test_sim_robot_holds_for_speech_and_shows_captions(tmp_path):
    robot = SimRobot(tmp_path / "talk.gif", linger=0.2, words_per_minute=240)
    robot.say("Would you like some sugar?")  # 5 words: 1.25 s
    robot.close()
    assert len(robot.frames) == round(1.45 * 30)
    assert robot.frames[0].caption == "Would you like some sugar?" and robot.frames[-1].caption == ""


def test_a_long_timeline_gives_a_gif_of_at_most_max_frames_sampled_evenly_in_the_robots_time(tmp_path, monkeypatch):
    monkeypatch.setattr(SimRobot, "MAX_FRAMES", 50, raising=False)  # 900 by default: rendering 50 is quicker
    robot = SimRobot(tmp_path / "long.gif", linger=0.0)
    sent = robot.play(np.repeat(wave_track(30), 10, axis=0), RATE)  # 300 frames
    robot.close()
    with Image.open(robot.path) as gif:
        assert gif.n_frames == len(robot.frames) == 50
        seconds = sum((gif.seek(i), gif.info["duration"])[1] for i in range(gif.n_frames)) / 1000
    times = [f.time for f in robot.frames]
    assert times[0] == 0.0 and times[-1] == pytest.approx((len(sent) - 1) / RATE) and np.all(np.diff(times) > 0)
    np.testing.assert_allclose(robot.frames[-1].joints, sent[-1])  # the first and the last pose are shown
    assert seconds == pytest.approx(robot.clock, abs=0.3)  # it plays in the robot's time
    assert robot.notes == [f"{robot.path}: the robot's {len(sent)} frames are more than a GIF holds here: it "
                           f"shows 50 of them, sampled evenly (one in {len(sent) / 50:.3g})"]


def test_a_timeline_of_days_renders_in_bounded_time(tmp_path, monkeypatch):
    monkeypatch.setattr(SimRobot, "MAX_FRAMES", 20)
    robot = SimRobot(tmp_path / "days.gif", linger=0.0)
    robot.play(wave_track(30), RATE, speech=[(1e6, "Still there?")])  # waits 11.6 days: 3e7 frames held
    robot.close()
    assert len(robot.frames) == 20 and robot.frames[-1].time > 1e6
    with Image.open(robot.path) as gif:  # the wait's frame lasts as long as a GIF frame can: 655.35 s
        assert gif.n_frames == 20 and max((gif.seek(i), gif.info["duration"])[1] for i in range(20)) == 655_350


def test_an_ordinary_demonstration_shows_every_frame(tmp_path):
    robot = SimRobot(tmp_path / "d.gif")
    display(robot, demo())
    robot.close()
    assert not robot.notes and len(robot.frames) == round((robot.clock + robot.linger) * RATE)
    assert [round(f.time * RATE, 6) for f in robot.frames] == list(range(len(robot.frames)))  # one per 1/30 s


def test_sim_robot_leaves_out_a_character_its_font_lacks_without_a_warning(tmp_path):
    import warnings

    robot = SimRobot(tmp_path / "shoes.gif", linger=0.0, words_per_minute=240)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # matplotlib warned of the emoji on every frame, 130 columns each
        robot.say("Put on your shoes \U0001f45f")
        robot.close()
    assert robot.frames[0].caption == "Put on your shoes \U0001f45f"


def test_rosbag_reads_back_with_the_same_points_and_utterances(tmp_path):
    t0 = 1_700_000_000 * 10**9
    robot = make_robot("rosbag", path=tmp_path / "bag", start_time_ns=t0)
    sent = display(robot, demo(), tablet=True)
    neck = robot.nod()
    fast = np.zeros((7, 6))
    fast[:, 3] = np.linspace(0.0, 1.5, 7)
    start_fast = robot.clock
    fast_sent = robot.play(fast, RATE, speech=[(0.1, "Look.")])
    robot.close()
    messages: dict[str, list] = {}
    with Reader(tmp_path / "bag") as reader:
        assert {c.msgtype for c in reader.connections} == {"trajectory_msgs/msg/JointTrajectory",
                                                           "std_msgs/msg/String"}
        for conn, stamp, raw in reader.messages():
            messages.setdefault(conn.topic, []).append((stamp - t0, robot.typestore.deserialize_cdr(raw, conn.msgtype)))
    arms = messages["/casper/arm_controller/joint_trajectory"]
    assert [stamp for stamp, _ in arms] == [0, round(start_fast * 1e9)]
    for (_, msg), expected in zip(arms, (sent, fast_sent)):
        assert msg.joint_names == list(ARM_JOINT_NAMES)
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (0, 0)
        np.testing.assert_array_equal([p.positions for p in msg.points], expected)
        times = [p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in msg.points]
        np.testing.assert_allclose(times, np.arange(len(expected)) / RATE, atol=1e-9)
    (_, head), = messages["/casper/head_controller/joint_trajectory"]
    assert head.joint_names == list(NECK_JOINT_NAMES)
    np.testing.assert_array_equal([p.positions for p in head.points], neck)
    assert neck[0, 0] == neck[-1, 0] == 0 and neck[:, 0].max() == pytest.approx(NOD_DEPTH_RAD, rel=0.05)
    assert not neck[:, 1].any()
    stretch = (len(fast_sent) - 1) / 6  # a ramp: every step slowed alike
    speech = [(stamp, m.data) for stamp, m in messages["/casper/speech"]]
    assert speech == [(0, "Can you fill the kettle?"), (900_000_000, "It is right there."),
                      (round((start_fast + 0.1 * stretch) * 1e9), "Look.")]
    happy = round(len(sent) / RATE * 1e9)
    assert [(s, m.data) for s, m in messages["/casper/face/expression"]] == [(0, "neutral"), (happy, "happy")]
    assert [s for s, _ in messages["/casper/tablet/text"]] == [0, happy]
    assert [m.data for _, m in messages["/casper/tablet/text"]] == ["Can you fill the kettle? It is right there.", ""]
    with make_robot("rosbag", path=tmp_path / "bag") as again:  # its own replay: replaced (teach after a skip)
        again.say("Again.")
    with Reader(tmp_path / "bag") as reader:  # was WriterError's "exists already, not overwriting"
        assert [again.typestore.deserialize_cdr(raw, c.msgtype).data for c, _, raw in reader.messages()] == ["Again."]
    (tmp_path / "bag" / "notes.txt").write_text("someone's")  # anything else there is refused
    with pytest.raises(RobotError, match="bag: exists already, and is not a bag this robot wrote: not overwritten$"):
        make_robot("rosbag", path=tmp_path / "bag")
    with pytest.raises(RobotError, match="exists"):
        make_robot("rosbag", path=tmp_path / "bag", namespace="/other")


def test_make_robot_knows_the_four_backends():
    assert list(BACKENDS) == ["console", "audio", "sim", "rosbag"]
    assert [backend_class(n).__name__ for n in BACKENDS] == ["ConsoleRobot", "AudioRobot", "SimRobot", "RosbagRobot"]
    with pytest.raises(ValueError, match="unknown robot backend 'nao'.*console, audio, sim, rosbag"):
        make_robot("nao")

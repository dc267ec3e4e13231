"""The long skeleton CSV (read_skeleton_csv): round trips, names, and one-line errors naming the file, the
line and the field."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from memory_support import traced_peak
from skeleton_support import FORWARD, GOOD, PI, pose, raising, stack, write_csv

from assistlearn.demonstrations.record import JOINT_NAMES
from assistlearn.errors import SkeletonError
from assistlearn.ingest.retarget import retarget
from assistlearn.ingest.skeleton import ingest_skeleton, read_skeleton_csv, write_joint_track_json


@pytest.mark.parametrize("with_time", [False, True])
def test_csv_round_trip(tmp_path, with_time):
    frames = raising(40)
    times = 5.0 + np.arange(40) / 15.0 if with_time else None
    path = write_csv(tmp_path / "skel.csv", frames, times=times, shuffle=np.random.default_rng(0))
    result = ingest_skeleton(path)
    np.testing.assert_allclose(result.joints, retarget(stack(frames)), atol=1e-12)
    assert result.joints.shape == (40, 6)
    assert result.rate_hz == (15.0 if with_time else 30.0)
    np.testing.assert_allclose(result.times, times if with_time else np.arange(40) / 30.0, atol=1e-9)
    assert result.usable and result.lost_frames == 0 and result.gaps == ()
    assert result.ignored_joints == ("head", "torso")
    out = tmp_path / "skel.json"
    write_joint_track_json(result, out)
    data = json.loads(out.read_text())
    assert data["joint_names"] == list(JOINT_NAMES) and data["rate_hz"] == result.rate_hz
    np.testing.assert_allclose(data["joints"], result.joints)
    assert data["report"]["lost_fraction"] == 0.0 and data["usable"] is True


@pytest.mark.parametrize(("period", "rate"), [(1000.0, "0.001"), (1e-4, "10000")])
def test_times_giving_a_rate_no_tracker_has_name_the_file_and_rate_hz(tmp_path, period, rate):
    # Times in milliseconds read as seconds, or the other way round: the replay's timing would follow them.
    path = write_csv(tmp_path / "skel.csv", raising(5), times=np.arange(5) * period)
    with pytest.raises(SkeletonError, match=rf"skel.csv: field 'rate_hz': the times \(line 2 to line \d+\): "
                                            rf"expected a frame rate of 1 to 1000 Hz .*got {rate}"):
        ingest_skeleton(path)


@pytest.mark.parametrize("rate", [1.0, 1000.0])
def test_times_at_the_lowest_and_highest_rate_are_read(tmp_path, rate):
    # The least-squares slope of times 0, 1, 2, ... s gives 0.9999999999999998 Hz: checked before it
    # was rounded to a thousandth of a hertz, a 1 Hz track was refused as "got 1".
    path = write_csv(tmp_path / "skel.csv", raising(30), times=np.arange(30) / rate)
    assert ingest_skeleton(path).rate_hz == rate


def test_times_of_a_clock_coarser_than_the_frames_are_read(tmp_path):
    # A 120 Hz tracker writing its times in hundredths of a second gives consecutive frames one time:
    # refused as "0.03 is not after 0.03", the whole recording lost for its clock's resolution.
    times = np.round(np.arange(240) / 120, 2)
    assert (np.diff(times) == 0).any()
    result = ingest_skeleton(write_csv(tmp_path / "skel.csv", raising(240), times=times))
    assert abs(result.rate_hz - 120.0) < 0.01 and result.usable  # least squares over the rounding: 119.994
    np.testing.assert_array_equal(result.times, times)
    with pytest.raises(SkeletonError, match=r"skel.csv: line \d+: field 'time': 0.5 is not after 0.51 of frame"):
        ingest_skeleton(write_csv(tmp_path / "skel.csv", raising(240), times=np.where(np.arange(240) == 62, 0.5, times)))
    with pytest.raises(SkeletonError, match=r"skel.csv: field 'rate_hz': the times \(line 2 to line \d+\): "
                                            r"expected a frame rate of 1 to 1000 Hz .*got inf"):
        ingest_skeleton(write_csv(tmp_path / "skel.csv", raising(5), times=np.zeros(5)))  # they never advance


def test_a_joint_at_the_sensor_itself_is_a_lost_joint(tmp_path):
    # A tracker's exporter writes (0, 0, 0) for a joint it lost: read as a position, every such frame
    # swung the hand to the sensor and back, and the movement label came out high.
    frames = raising(40)
    lost = [{**f, "left_hand": np.zeros(3) if i % 7 == 0 else f["left_hand"]} for i, f in enumerate(frames)]
    unknown = [{**f, "left_hand": np.full(3, np.nan) if i % 7 == 0 else f["left_hand"]} for i, f in enumerate(frames)]
    got = ingest_skeleton(write_csv(tmp_path / "zero.csv", lost))
    want = ingest_skeleton(write_csv(tmp_path / "nan.csv", unknown))
    np.testing.assert_array_equal(got.joints, want.joints)
    assert got.lost_frames == want.lost_frames == 6 and not want.warnings
    assert got.warnings == ("6 joint positions at exactly (0, 0, 0), the sensor itself (the first: 'left_hand' at "
                            "frame 0), taken as lost (no depth sensor sees a body at its own center; trackers write "
                            "it for a joint they lost)",)


def test_names_ignore_case_spaces_extra_columns_and_the_torso(tmp_path):
    lines = ["Frame , JOINT,x,y,z,confidence"]
    for joint, p in pose(left=(FORWARD, FORWARD)).items():
        if joint != "torso":
            lines.append(f"0, {joint.upper()} ,{p[0]},{p[1]},{p[2]},1")
    (tmp_path / "s.csv").write_text("\n".join(lines) + "\n")
    np.testing.assert_allclose(ingest_skeleton(tmp_path / "s.csv").joints[0], [PI / 2, 0, 0, 0, 0, 0], atol=1e-9)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("", "skel.csv: file is empty"),
        ("frame,joint,x,y,z\n", "skel.csv: line 1: no data rows"),
        ("frame,joint,x,y\n0,left_hand,1,2\n", "skel.csv: line 1: field 'z': missing column"),
        (GOOD.replace(",", ";"), "skel.csv: line 1: field 'frame': missing column: the columns are separated by "
                                 "semicolons, not commas (expected the header frame,joint,x,y,z[,time])"),
        (GOOD.replace(",", "\t"), "field 'frame': missing column: the columns are separated by tabs, not commas"),
        (GOOD + "1,left_hand,abc,0,2\n", "skel.csv: line 9: field 'x': 'abc' is not a number"),
        (GOOD + "1,left_hand,0,0,inf\n", "skel.csv: line 9: field 'z': 'inf' is not a finite number"),
        (GOOD + "1.5,left_hand,0,0,2\n", "skel.csv: line 9: field 'frame': '1.5' is not an integer"),
        (GOOD + "1,left_hand,0,0\n", "skel.csv: line 9: field 'z': expected 5 fields"),
        (GOOD + "0,left_hand,0,0,2\n", "skel.csv: line 9: field 'joint': joint 'left_hand' of frame 0 is also on line"),
        (GOOD.replace("left_elbow", "left_elbw"), "skel.csv: field 'joint': no row for joint 'left_elbow'"),
        ("frame,joint,x,y,z,time\n0,left_hand,0,0,2,1.0\n1,left_hand,0,0,2,0.5\n", "skel.csv: line 3: field 'time'"),
        ("frame,joint,x,y,z,time\n0,left_hand,0,0,2,1.0\n0,head,0,0,2,2.0\n", "line 3: field 'time': 2.0 differs"),
    ],
)
def test_bad_csv_names_file_line_and_field(tmp_path, text, expected):
    path = tmp_path / "skel.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SkeletonError) as info:
        read_skeleton_csv(path)
    message = str(info.value)
    assert "\n" not in message
    assert expected.replace("skel.csv", str(path)) in message


def test_a_file_not_in_utf8_names_the_encoding_as_utf8(tmp_path):
    path = tmp_path / "skel.csv"
    path.write_bytes(GOOD.replace("left_hand", "left_hand_\u00e9").encode("latin-1"))
    with pytest.raises(SkeletonError) as info:  # was "not utf-8-sig text", the codec's name
        read_skeleton_csv(path)
    assert str(info.value) == f"{path}: not utf-8 text (byte {GOOD.index('left_hand') + 10})"
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())  # after a byte order mark: the file's own offset
    with pytest.raises(SkeletonError) as info:  # the codec counted from after the mark
        read_skeleton_csv(path)
    assert str(info.value) == f"{path}: not utf-8 text (byte {GOOD.index('left_hand') + 13})"


def test_misspelt_joint_message_suggests_the_right_name(tmp_path):
    path = tmp_path / "skel.csv"
    path.write_text(GOOD.replace("left_elbow", "left_elbw"), encoding="utf-8")
    hint = r"unknown joint names in the file: 'left_elbw' \(did you mean 'left_elbow'\?\)"
    with pytest.raises(SkeletonError, match=hint):
        ingest_skeleton(path)


TIMED = "frame,joint,x,y,z,time\n"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        # What involves several rows is checked once all are read; the earliest line is told all the same.
        (GOOD + "0,left_hand,0,0,2\n1,left_hand,abc,0,2\n",
         "line 9: field 'joint': joint 'left_hand' of frame 0 is also on line 5"),
        (GOOD + "1,left_hand,abc,0,2\n0,left_hand,0,0,2\n", "line 9: field 'x': 'abc' is not a number"),
        (TIMED + "0,left_hand,0,0,2,1.0\n0,left_hand,0,0,2,2.0\n",  # one row, two problems: its time first
         "line 3: field 'time': 2.0 differs from 1.0 given for frame 0 on line 2"),
        (TIMED + "0,left_hand,0,0,2,1.0\n0,left_hand,0,0,2,1.0\n0,head,0,0,2,5\n",
         "line 3: field 'joint': joint 'left_hand' of frame 0 is also on line 2"),
        (TIMED + "0,left_hand,0,0,2,1.0\n0,head,0,0,2,2.0\n0,left_hand,0,0,2,1.0\n",
         "line 3: field 'time': 2.0 differs"),
        # Frames in the order they first appear, frame 5 before frame 3.
        ("frame,joint,x,y,z\n5,left_hand,0,0,2\n3,left_hand,0,0,2\n3,right_hand,0,0,300\n5,right_hand,0,0,200\n",
         "field 'frame': joint 'right_hand' at frame 5 is more than 100 m from the sensor"),
        (GOOD + "99999999999999999999999,left_hand,0,0,2\n",
         "line 9: field 'frame': '99999999999999999999999' is too large a frame number"),
        # A quoted field over two lines: lines are the file's.
        (GOOD.replace("\n", ",ok\n").replace("frame,joint,x,y,z,ok", "frame,joint,x,y,z,note")
         + '1,left_hand,0,0,2,"two\nlines"\n1,right_hand,abc,0,2,ok\n', "line 11: field 'x': 'abc' is not a number"),
    ],
)
def test_the_earliest_problem_of_a_file_is_told(tmp_path, text, expected):
    path = tmp_path / "skel.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SkeletonError, match=re.escape(f"{path}: {expected}") if expected.startswith("line")
                       else re.escape(expected)):
        read_skeleton_csv(path)


@pytest.mark.parametrize("newline, bom", [("\r\n", ""), ("\r", ""), ("\n", "\ufeff")])
def test_line_endings_and_a_byte_order_mark_read_as_the_plain_file(tmp_path, newline, bom):
    plain = write_csv(tmp_path / "plain.csv", raising(12), times=np.arange(12) / 25.0)
    other = tmp_path / "other.csv"
    other.write_bytes((bom + plain.read_text().replace("\n", newline)).encode())
    want, got = read_skeleton_csv(plain), read_skeleton_csv(other)
    assert np.array_equal(got.frames, want.frames) and np.array_equal(got.times, want.times)
    assert all(np.array_equal(got.positions[j], want.positions[j], equal_nan=True) for j in want.positions)
    bad = tmp_path / "bad.csv"
    bad.write_bytes((bom + plain.read_text().replace("\n", newline) + "3,left_hand,0,x,0,0.12" + newline).encode())
    with pytest.raises(SkeletonError, match=f"line {12 * 8 + 2}: field 'y'"):
        read_skeleton_csv(bad)


def test_reading_a_long_csv_needs_under_three_times_its_size(tmp_path):
    """Rows become columns of machine numbers as they are read (about the file's size again: 2.2 x in all), not a
    dictionary of small arrays per frame (over ten times it)."""
    path = tmp_path / "long.csv"
    rng = np.random.default_rng(0)
    lines = ["frame,joint,x,y,z,time"]
    for f, frame in enumerate(raising(3000)):
        for joint, p in frame.items():
            x, y, z = p + rng.normal(0, 0.005, 3)
            lines.append(f"{f},{joint},{x:.6f},{y:.6f},{z:.6f},{f / 30:.4f}")
    path.write_text("\n".join(lines) + "\n")
    size = path.stat().st_size
    track, peak = traced_peak(lambda: read_skeleton_csv(path))
    assert len(track.frames) == 3000 and track.rate_hz == 30.0
    assert peak < 3 * size, f"read_skeleton_csv's peak was {peak / size:.1f} x the file's size"

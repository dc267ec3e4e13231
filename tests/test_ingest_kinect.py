"""Azure Kinect Body Tracking JSON -> skeleton track -> Casper's arm angles: axes, sides, bodies, errors, CLI.

The files are built here by hand in the SDK's own frame (millimeters, x to the
camera's right, y DOWN, z away from the camera), so the tests pin the
conversion, not a round trip through it.
"""

from __future__ import annotations

import copy
import json
import math
import re

import numpy as np
import pytest
from kinect_support import DOWN, FORWARD, LEFT, POSES, UP
from typer.testing import CliRunner

from assistlearn.cli import app
from assistlearn.errors import SkeletonError
from assistlearn.ingest.kinect import AZURE_KINECT_JOINTS, read_azure_kinect_json
from assistlearn.ingest.skeleton import ingest_skeleton, read_skeleton

PI = math.pi
RUNNER = CliRunner(env={"ASSISTLEARN_DEBUG": None})
INDEX = {name: i for i, name in enumerate(AZURE_KINECT_JOINTS)}


def body(body_id: int = 1, *, left=(DOWN, DOWN), right=(DOWN, DOWN), at=(0.0, 0.0, 2000.0)) -> dict:
    """A body facing the camera at ``at`` (mm), arms given as (upper arm, forearm) directions."""
    centre = np.asarray(at, dtype=float)
    positions = [list(centre)] * len(AZURE_KINECT_JOINTS)
    for side, sx, (upper, fore) in (("LEFT", 1, left), ("RIGHT", -1, right)):
        shoulder = centre + [sx * 180.0, -450.0, 0.0]
        elbow = shoulder + 300.0 * np.asarray(upper) / np.linalg.norm(upper)
        wrist = elbow + 250.0 * np.asarray(fore) / np.linalg.norm(fore)
        for joint, p in (("SHOULDER", shoulder), ("ELBOW", elbow), ("WRIST", wrist)):
            positions[INDEX[f"{joint}_{side}"]] = [float(v) for v in p]
    return {"body_id": body_id, "joint_positions": positions,
            "joint_orientations": [[1.0, 0.0, 0.0, 0.0]] * len(AZURE_KINECT_JOINTS)}


def kinect(frames: list[list[dict]], *, frame_ids=None) -> dict:
    """The offline_processor's file for per-frame lists of bodies, 30 Hz device timestamps."""
    out = []
    for i, bodies in enumerate(frames):
        frame = {"timestamp_usec": 1_000_000 + 33_333 * i, "num_bodies": len(bodies), "bodies": copy.deepcopy(bodies)}
        if frame_ids is not False:
            frame["frame_id"] = i if frame_ids is None else frame_ids[i]
        out.append(frame)
    return {"k4abt_sdk_version": "1.1.2", "source_file": "rec.mkv", "joint_names": list(AZURE_KINECT_JOINTS),
            "bone_list": [["PELVIS", "SPINE_NAVEL"]], "frames": out}


def write(path, data) -> object:
    path.write_text(json.dumps(data, indent=1), encoding="utf-8")
    return path


# -- axes and sides ----------------------------------------------------------------------

@pytest.mark.parametrize("arm", ["left", "right"])
@pytest.mark.parametrize("name", list(POSES))
def test_exact_geometry_and_the_same_side(tmp_path, arm, name):
    directions, expected = POSES[name]
    path = write(tmp_path / "k.json", kinect([[body(**{arm: directions})]] * 3))
    result = ingest_skeleton(path)
    this, other = (slice(0, 3), slice(3, 6)) if arm == "left" else (slice(3, 6), slice(0, 3))
    # The demonstrator's left arm drives the robot's left arm: no side swapped, nothing mirrored.
    np.testing.assert_allclose(result.joints[:, this], [expected] * 3, atol=1e-9)
    np.testing.assert_allclose(result.joints[:, other], 0.0, atol=1e-9)
    assert result.warnings == () and result.usable


def test_mirror_true_gives_the_other_arm(tmp_path):
    path = write(tmp_path / "k.json", kinect([[body(left=(DOWN, LEFT))]]))
    np.testing.assert_allclose(ingest_skeleton(path, mirror=True).joints[0], [0, 0, 0, 0, PI / 2, -PI / 2], atol=1e-9)


def test_units_axes_times_and_names(tmp_path):
    path = write(tmp_path / "k.json", kinect([[body()]] * 4))
    track = read_azure_kinect_json(path)
    # millimeters, y down -> meters, y up; x and z kept.
    np.testing.assert_allclose(track.positions["left_shoulder"][0], [0.18, 0.45, 2.0])
    np.testing.assert_allclose(track.positions["right_hand"][0], [-0.18, -0.1, 2.0])
    assert track.rate_from_time and track.rate_hz == 30.0
    np.testing.assert_allclose(track.times, 1.0 + 0.033333 * np.arange(4))
    assert "torso" in track.ignored_joints and "HANDTIP_LEFT" in track.ignored_joints
    assert "SPINE_NAVEL" not in track.ignored_joints and "left_hand" not in track.ignored_joints
    assert read_skeleton(path).positions.keys() == track.positions.keys()  # .json: this reader


def test_sides_named_from_the_cameras_view_are_warned_about(tmp_path):
    data = kinect([[body()]] * 3)
    for frame in data["frames"]:
        p = frame["bodies"][0]["joint_positions"]
        for joint in ("SHOULDER", "ELBOW", "WRIST"):
            left, right = INDEX[f"{joint}_LEFT"], INDEX[f"{joint}_RIGHT"]
            p[left], p[right] = p[right], p[left]
    result = ingest_skeleton(write(tmp_path / "k.json", data))
    assert any("camera's point of view" in w for w in result.warnings)


# -- frames and bodies ---------------------------------------------------------------------
def test_missing_frame_ids_and_frames_without_a_body_are_lost(tmp_path):
    frames = [[body()], [body()], [], [body()], [body()]]
    result = ingest_skeleton(write(tmp_path / "k.json", kinect(frames, frame_ids=[0, 1, 2, 4, 5])))
    assert result.frames.tolist() == [0, 1, 2, 3, 4, 5]
    assert result.lost.tolist() == [False, False, True, True, False, False]
    assert [(g.first_frame, g.n_frames, g.filled) for g in result.gaps] == [(2, 2, "interpolated")]
    without_ids = ingest_skeleton(write(tmp_path / "n.json", kinect(frames, frame_ids=False)))
    assert without_ids.frames.tolist() == [0, 1, 2, 3, 4]


def test_the_body_in_most_frames_is_used_and_the_others_reported(tmp_path):
    demonstrator = body(1, left=(FORWARD, FORWARD))
    passer_by = body(2, right=(UP, UP), at=(900.0, 0.0, 1500.0))  # nearer, but in fewer frames
    frames = [[demonstrator]] * 3 + [[passer_by, demonstrator]] * 2 + [[passer_by]] + [[demonstrator]] * 4
    path = write(tmp_path / "k.json", kinect(frames))
    result = ingest_skeleton(path)
    assert result.lost.tolist() == [i == 5 for i in range(10)]
    np.testing.assert_allclose(result.joints[0], [PI / 2, 0, 0, 0, 0, 0], atol=1e-9)
    (warning,) = result.warnings
    assert "2 bodies in the file: used body 1 (the one in most frames; 9 frames, 2.0 m away)" in warning
    assert "also seen: body 2 (3 frames, 1.5 m)" in warning and "--body-id" in warning
    chosen = ingest_skeleton(path, body_id=2)
    assert chosen.lost.tolist() == [i not in (3, 4, 5) for i in range(10)]
    np.testing.assert_allclose(chosen.joints[3], [0, 0, 0, PI, 0, 0], atol=1e-9)
    with pytest.raises(ValueError, match=r"no body 7 in the recording \(bodies seen: 1, 2; --body-id chooses one\)"):
        ingest_skeleton(path, body_id=7)


def test_equally_frequent_bodies_the_nearest_is_used(tmp_path):
    far, near = body(3, at=(0.0, 0.0, 3000.0)), body(8, left=(UP, UP), at=(100.0, 0.0, 1800.0))
    result = ingest_skeleton(write(tmp_path / "k.json", kinect([[far, near]] * 4)))
    np.testing.assert_allclose(result.joints[:, 0], PI, atol=1e-9)
    assert "used body 8 (the one in most frames, nearest the sensor" in result.warnings[0]


def test_a_jump_of_the_shoulders_is_a_possible_identity_switch(tmp_path):
    frames = [[body()]] * 3 + [[body(at=(700.0, 0.0, 2400.0))]] * 3
    result = ingest_skeleton(write(tmp_path / "k.json", kinect(frames)))
    assert any("from frame 2 to 3" in w and "someone else" in w for w in result.warnings)


# -- bad files -------------------------------------------------------------------------------
def _set(path, value):
    """A function setting ``data[path...] = value`` (or deleting it if value is ...)."""

    def apply(data):
        *keys, last = path
        target = data
        for key in keys:
            target = target[key]
        if value is ...:
            del target[last]
        else:
            target[last] = value
        return data

    return apply


LW = INDEX["WRIST_LEFT"]
BAD = [
    (_set(["joint_names", 6], "ELBOW_LEFTT"),
     "field 'joint_names[6]': unknown Azure Kinect joint 'ELBOW_LEFTT' (did you mean 'ELBOW_LEFT'?)"),
    (_set(["joint_names", 7], "ELBOW_LEFT"), "field 'joint_names[7]': 'ELBOW_LEFT' is also joint_names[6]"),
    (_set(["joint_names"], [n for n in AZURE_KINECT_JOINTS if n != "WRIST_LEFT"]),
     "field 'joint_names': no WRIST_LEFT"),
    (_set(["joint_names"], ...), "field 'joint_names': missing"),
    (_set(["frames"], ...), "field 'frames': missing"),
    (_set(["frames"], []), "field 'frames': no frames"),
    (_set(["frames", 2, "bodies", 0, "joint_positions", LW, 1], "abc"),
     f"field 'frames[2].bodies[0].joint_positions[{LW}][1]': \"abc\" is not a number"),
    (_set(["frames", 2, "bodies", 0, "joint_positions", LW, 0], True), "is not a number"),
    (_set(["frames", 2, "bodies", 0, "joint_positions", LW], [1, 2]),
     f"field 'frames[2].bodies[0].joint_positions[{LW}]': expected [x, y, z] for left_hand"),
    (_set(["frames", 1, "bodies", 0, "joint_positions"], [[0, 0, 0]] * 31), "31 positions for 32 joint_names"),
    (_set(["frames", 1, "timestamp_usec"], ...), "field 'frames[1].timestamp_usec': missing"),
    (_set(["frames", 1, "timestamp_usec"], "soon"), "field 'frames[1].timestamp_usec': expected microseconds"),
    (_set(["frames", 2, "timestamp_usec"], 5), "field 'frames[2].timestamp_usec': 5e-06 is not after"),
    (_set(["frames", 1, "bodies"], ...), "field 'frames[1].bodies': missing"),
    (_set(["frames", 1, "bodies", 0, "body_id"], ...), "field 'frames[1].bodies[0].body_id': missing"),
    (_set(["frames", 1, "bodies", 0, "body_id"], "one"), "field 'frames[1].bodies[0].body_id': expected an integer"),
    (_set(["frames", 2, "frame_id"], 1), "field 'frames[2].frame_id': frame_id 1 is also frames[1]'s"),
    (_set(["frames", 1], "frame"), "field 'frames[1]': expected an object"),
]


@pytest.mark.parametrize(("change", "expected"), BAD, ids=[e for _, e in BAD])
def test_bad_json_names_file_frame_and_field(tmp_path, change, expected):
    path = write(tmp_path / "skel.json", change(kinect([[body()]] * 3)))
    with pytest.raises(SkeletonError) as info:
        read_azure_kinect_json(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: ")
    assert expected in message


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ('{"joint_names": [\n', "line 2: not valid JSON"),
        ("[1, 2]", "field '(top level)': expected an object"),
        ('{"joint_names": [], "frames": [], "joints": [], "report": {}}', "robot joint track"),
        (json.dumps(kinect([[body()]])).replace("450.0", "Infinity", 1), "is not a finite number"),
    ],
)
def test_not_an_azure_kinect_file(tmp_path, text, expected):
    path = tmp_path / "skel.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SkeletonError, match=re.escape(expected)):
        read_azure_kinect_json(path)
    with pytest.raises(SkeletonError, match="cannot read file"):
        read_azure_kinect_json(tmp_path / "missing.json")


def test_a_body_twice_in_a_frame(tmp_path):
    path = write(tmp_path / "k.json", kinect([[body(4), body(4)]]))
    with pytest.raises(SkeletonError, match=r"field 'frames\[0\].bodies\[1\].body_id': body_id 4 is twice"):
        read_azure_kinect_json(path)


# -- command line ----------------------------------------------------------------------------
def test_cli_reads_json_by_extension_or_format(tmp_path):
    frames = [[body(1, left=(FORWARD, FORWARD))]] * 4 + [[body(1), body(2, at=(0.0, 0.0, 3500.0))]]
    path = write(tmp_path / "skel.json", kinect(frames))
    ok = RUNNER.invoke(app, ["ingest", "skeleton", str(path)])
    assert ok.exit_code == 0, ok.output
    out = json.loads((tmp_path / "skel.joints.json").read_text())  # not over the input
    assert out["joints"][0][0] == pytest.approx(PI / 2) and out["usable"] is True
    assert "warning: 2 bodies in the file: used body 1" in ok.output
    renamed = tmp_path / "skel.track"
    renamed.write_text(path.read_text())
    assert RUNNER.invoke(app, ["ingest", "skeleton", str(renamed), "--format", "azure-kinect",
                               "--body-id", "2", "--out", str(tmp_path / "b2.json")]).exit_code == 0
    assert json.loads((tmp_path / "b2.json").read_text())["report"]["lost_frames"] == 4


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--format", "csv"], "skel.json: line 1: field 'frame': missing column"),
        (["--body-id", "9"], "skel.json: no body 9 in the recording"),
        (["--body-id", "one"], "an Azure Kinect body_id is a whole number, got 'one'"),
        (["--format", "openni"], "unknown skeleton format 'openni'"),
        (["--out", "{path}"], "would overwrite the input"),
    ],
)
def test_cli_errors_are_one_line_without_traceback(tmp_path, args, expected):
    path = write(tmp_path / "skel.json", kinect([[body()]]))
    bad = RUNNER.invoke(app, ["ingest", "skeleton", str(path), *[a.format(path=path) for a in args]])
    assert bad.exit_code == 2 and "Traceback" not in bad.output
    assert expected in bad.output.replace("\n", "")
    broken = write(tmp_path / "broken.json", _set(["joint_names", 0], 3)(kinect([[body()]])))
    bad = RUNNER.invoke(app, ["ingest", "skeleton", str(broken)])
    assert bad.exit_code == 2 and "field 'joint_names[0]': expected a joint name" in bad.output.replace("\n", "")

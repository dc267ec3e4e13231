"""ROS4HRI body tracking in a ROS 2 bag -> skeleton track -> Casper's arm angles: axes, sides, bodies, errors, CLI.

The bags are written here with rosbags' Writer as a ROS4HRI tracker and its
robot_state_publisher would: ``body_<id>`` under the camera's frame on /tf at
each image stamp, the moving links of the human URDF (human_description) on
/tf with the same stamp, its fixed joints (torso, wrists, head) on /tf_static.
Each arm link is rotated so that its -z runs along the limb, as in the URDF, so
the chains are composed for real. The body's axes are written out in each
camera convention by hand, so the tests pin the conversion, not a round trip.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from scipy.spatial.transform import Rotation
from kinect_support import POSES as KINECT_POSES
from typer.testing import CliRunner

from assistlearn.cli import app
from assistlearn.errors import SkeletonError
from assistlearn.ingest.ros4hri import read_ros4hri_bag
from assistlearn.ingest.skeleton import ingest_skeleton, read_skeleton

PI = math.pi
RUNNER = CliRunner(env={"ASSISTLEARN_DEBUG": None})
TS = get_typestore(Stores.ROS2_HUMBLE)
T = TS.types
TF = "tf2_msgs/msg/TFMessage"
T0, PERIOD = 1_700_000_000 * 10**9, 33_333_333  # ROS time of sample 0; 30 Hz
# Limb directions in the body frame (REP-155/REP-103: x out of the body's front, y its left, z up).
DOWN, UP, FORWARD = (0.0, 0.0, -1.0), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0)
LEFT = (0.0, 1.0, 0.0)  # the demonstrator's own left
OPTICAL, LINK = "camera_color_optical_frame", "camera_link"
# A body facing the camera, its axes (columns: forward = towards the camera, left, up) in each parent frame.
AXES = {
    OPTICAL: np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]).T,  # x right, y down, z forward
    LINK: np.array([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]).T,  # x forward, y left, z up
}


def hips(parent: str, right: float, distance: float) -> tuple[float, float, float]:
    """The hips' midpoint 0.3 m below the camera, ``right`` m to its right, ``distance`` m ahead."""
    return (right, 0.3, distance) if parent == OPTICAL else (distance, -right, -0.3)


def along(direction) -> np.ndarray:
    """A rotation whose -z is ``direction`` (a URDF limb link)."""
    z = -np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    a = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = a - (a @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def tfs(parent: str, child: str, stamp: int, xyz=(0.0, 0.0, 0.0), rotation=np.eye(3)):
    x, y, z, w = Rotation.from_matrix(rotation).as_quat()
    return T["geometry_msgs/msg/TransformStamped"](
        header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=stamp // 10**9,
                                        nanosec=stamp % 10**9), frame_id=parent),
        child_frame_id=child,
        transform=T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2])),
            rotation=T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w)))


def body(left=(DOWN, DOWN), right=(DOWN, DOWN), *, at=(0.0, 2.0), heading=0.0, drop=()) -> dict:
    """A body facing the camera (turned ``heading`` rad to its left), arms as (upper arm, forearm) directions;
    ``drop``: links not published at this stamp."""
    return {"left": left, "right": right, "at": at, "heading": heading, "drop": drop}


def transforms(bid: str, spec: dict, parent: str, stamp: int) -> tuple[list, list, list]:
    """(tracker's, robot_state_publisher's moving, fixed) transforms of one body at one stamp."""
    turn = Rotation.from_euler("z", spec["heading"]).as_matrix()
    tracker = [tfs(parent, f"body_{bid}", stamp, hips(parent, *spec["at"]), AXES[parent] @ turn)]
    moving = [tfs(f"body_{bid}", f"waist_{bid}", stamp)]
    fixed = [tfs(f"waist_{bid}", f"torso_{bid}", stamp, (0.0, 0.0, 0.6)),
             tfs(f"torso_{bid}", f"head_{bid}", stamp, (0.0, 0.0, 0.3))]
    for s, sign in (("l", 1.0), ("r", -1.0)):
        upper, fore = (along(d) for d in spec["left" if s == "l" else "right"])
        moving += [tfs(f"torso_{bid}", f"{s}_y_shoulder_{bid}", stamp, (0.0, sign * 0.18, 0.0)),
                   tfs(f"{s}_y_shoulder_{bid}", f"{s}_p_shoulder_{bid}", stamp),
                   tfs(f"{s}_p_shoulder_{bid}", f"{s}_shoulder_{bid}", stamp, rotation=upper),
                   tfs(f"{s}_shoulder_{bid}", f"{s}_elbow_{bid}", stamp, (0.0, 0.0, -0.3), upper.T @ fore)]
        fixed.append(tfs(f"{s}_elbow_{bid}", f"{s}_wrist_{bid}", stamp, (0.0, 0.0, -0.25)))
    drop = {f"{name}_{bid}" for name in spec["drop"]}
    return tracker, [m for m in moving if m.child_frame_id not in drop], fixed


def write_bag(path, samples: list[dict], *, parent=OPTICAL, static=True, joints_every=1,
              storage=StoragePlugin.SQLITE3, extra=(), edit=None):
    """A bag of ``samples`` (per 30 Hz stamp, ``{body id: body(...)}``); ``static=False`` publishes the fixed
    joints on /tf at every stamp, 0.5 s ahead (ROS 1's robot_state_publisher); ``joints_every``: the moving
    joints at every n-th stamp only (publish_frequency); ``extra``: more (time, transforms) on /tf;
    ``edit(messages)`` may change the /tf messages before writing."""
    tf, fixed = [], {}
    for k, bodies in enumerate(samples):
        stamp = T0 + k * PERIOD
        for bid, spec in bodies.items():
            tracker, moving, still = transforms(bid, spec, parent, stamp)
            tf.append((stamp + 1_000_000, tracker))
            if k % joints_every == 0:
                tf.append((stamp + 2_000_000, moving))
            if static:
                fixed.update({x.child_frame_id: x for x in still})
            else:
                tf.append((stamp + 3_000_000, transforms(bid, spec, parent, stamp + 500_000_000)[2]))
    tf += list(extra)
    if edit is not None:
        edit(tf)
    with Writer(path, version=8, storage_plugin=storage) as writer:
        on_tf = writer.add_connection("/tf", TF, typestore=TS)
        if fixed:
            on_static = writer.add_connection("/tf_static", TF, typestore=TS)
            writer.write(on_static, T0 - 10**6, TS.serialize_cdr(T[TF](transforms=list(fixed.values())), TF))
        for time, xs in sorted(tf, key=lambda item: item[0]):
            writer.write(on_tf, time, TS.serialize_cdr(T[TF](transforms=xs), TF))
    return path


# -- axes and sides ----------------------------------------------------------------------
def in_body(direction) -> tuple[float, float, float]:
    """A direction in the Azure Kinect tests' camera frame (x right, y down, z away; the demonstrator facing
    it) in the body frame."""
    x, y, z = direction
    return (-z, x, -y)


# The Azure Kinect tests' poses and angles: both readers must agree.
POSES = {name: (tuple(in_body(d) for d in arm), angles) for name, (arm, angles) in KINECT_POSES.items()}


@pytest.mark.parametrize("parent", [OPTICAL, LINK])
@pytest.mark.parametrize("arm", ["left", "right"])
@pytest.mark.parametrize("name", list(POSES))
def test_exact_geometry_and_the_same_side(tmp_path, parent, arm, name):
    directions, expected = POSES[name]
    path = write_bag(tmp_path / "bag", [{"b1": body(**{arm: directions})}] * 3, parent=parent)
    result = ingest_skeleton(path)
    this, other = (slice(0, 3), slice(3, 6)) if arm == "left" else (slice(3, 6), slice(0, 3))
    # The demonstrator's left arm (l_...) drives the robot's left arm: no side swapped, nothing mirrored.
    np.testing.assert_allclose(result.joints[:, this], [expected] * 3, atol=1e-9)
    np.testing.assert_allclose(result.joints[:, other], 0.0, atol=1e-9)
    assert result.warnings == () and result.usable


@pytest.mark.parametrize("parent", [OPTICAL, LINK])
def test_positions_in_the_sensor_frame_times_and_names(tmp_path, parent):
    path = write_bag(tmp_path / "bag", [{"b1": body(at=(0.5, 2.0))}] * 4, parent=parent)
    track = read_ros4hri_bag(path)
    # x to the sensor's right, y up, z away; the left shoulder on the camera's right (larger x).
    np.testing.assert_allclose(track.positions["left_shoulder"][0], [0.68, 0.3, 2.0], atol=1e-12)
    np.testing.assert_allclose(track.positions["right_hand"][0], [0.32, -0.25, 2.0], atol=1e-12)
    assert track.rate_from_time and track.rate_hz == 30.0
    np.testing.assert_allclose(track.times - track.times[0], PERIOD * np.arange(4) / 1e9, atol=1e-6)
    assert track.times[0] == pytest.approx(T0 / 1e9)
    assert {"torso", "head", "waist", "l_y_shoulder"} <= set(track.ignored_joints)
    assert "l_wrist" not in track.ignored_joints and "body" not in track.ignored_joints


def test_turned_body_and_mirror(tmp_path):
    path = write_bag(tmp_path / "bag", [{"b1": body(left=(DOWN, LEFT), heading=0.6)}] * 2)
    np.testing.assert_allclose(ingest_skeleton(path).joints[0], [0, PI / 2, PI / 2, 0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(ingest_skeleton(path, mirror=True).joints[0], [0, 0, 0, 0, PI / 2, -PI / 2], atol=1e-9)


def test_storage_files_mcap_and_slashed_frame_names(tmp_path):
    def slash(messages):
        for _, xs in messages:
            for x in xs:
                x.child_frame_id, x.header.frame_id = "/" + x.child_frame_id, "/" + x.header.frame_id

    write_bag(tmp_path / "m", [{"b1": body(left=(FORWARD, FORWARD))}] * 3, storage=StoragePlugin.MCAP, edit=slash)
    (mcap,) = (tmp_path / "m").glob("*.mcap")
    np.testing.assert_allclose(ingest_skeleton(mcap).joints[:, 0], PI / 2, atol=1e-9)  # .mcap: a bag, by extension
    write_bag(tmp_path / "d", [{"b1": body(left=(FORWARD, FORWARD))}] * 3)
    (db3,) = (tmp_path / "d").glob("*.db3")
    assert read_skeleton(db3).positions.keys() == read_skeleton(tmp_path / "d").positions.keys()


# -- samples, gaps and fixed joints ---------------------------------------------------------------
def raising(k: int, drop=()) -> dict:
    """Sample ``k`` of a left arm raising forward, 0.1 rad a frame, the elbow bending as much."""
    a = 0.1 * k
    return {"b1": body(left=((math.sin(a), 0.0, -math.cos(a)), (math.sin(2 * a), 0.0, -math.cos(2 * a))), drop=drop)}


def test_a_gap_in_time_and_a_joint_missing_at_one_stamp(tmp_path):
    samples = [raising(k, drop=("l_elbow",) if k == 10 else ()) if not 5 <= k <= 7 else {} for k in range(13)]
    result = ingest_skeleton(write_bag(tmp_path / "bag", samples))
    assert result.frames.tolist() == list(range(13)) and result.rate_hz == 30.0
    assert result.lost.tolist() == [k in (5, 6, 7, 10) for k in range(13)]
    assert [(g.first_frame, g.n_frames, g.filled) for g in result.gaps] == [(5, 3, "interpolated"),
                                                                            (10, 1, "interpolated")]
    np.testing.assert_allclose(result.joints[:, 0], 0.1 * np.arange(13), atol=1e-9)  # linear: filled exactly
    np.testing.assert_allclose(result.joints[:, 1], 0.1 * np.arange(13), atol=1e-9)
    assert result.missing_joints["left_elbow"] == pytest.approx(4 / 13)


def test_joints_throttled_by_robot_state_publisher_are_a_slower_track_not_lost_frames(tmp_path):
    samples = [raising(k) for k in range(12)]  # 30 Hz images, joints at 15 Hz (publish_frequency 20 Hz)
    result = ingest_skeleton(write_bag(tmp_path / "bag", samples, joints_every=2))
    assert result.rate_hz == 15.0 and len(result.frames) == 6 and not result.lost.any()
    np.testing.assert_allclose(result.joints[:, 0], 0.2 * np.arange(6), atol=1e-9)


def test_fixed_joints_republished_on_tf_ahead_of_time(tmp_path):
    result = ingest_skeleton(write_bag(tmp_path / "bag", [raising(k) for k in range(6)], static=False))
    assert not result.lost.any()
    np.testing.assert_allclose(result.joints[:, 0], 0.1 * np.arange(6), atol=1e-9)


# -- several bodies --------------------------------------------------------------------------------
def test_the_body_in_most_frames_is_used_and_the_others_reported(tmp_path):
    demonstrator = body(left=(FORWARD, FORWARD))
    passer_by = body(right=(UP, UP), at=(0.9, 1.5))  # nearer, but in fewer frames
    both = {"a1b2c": demonstrator, "zz9": passer_by}
    samples = [{"a1b2c": demonstrator}] * 3 + [both] * 3 + [{"a1b2c": demonstrator}] * 4
    path = write_bag(tmp_path / "bag", samples)
    result = ingest_skeleton(path)
    assert len(result.frames) == 10 and not result.lost.any()
    np.testing.assert_allclose(result.joints[0], [PI / 2, 0, 0, 0, 0, 0], atol=1e-9)
    (warning,) = result.warnings
    assert "2 bodies in the file: used body a1b2c (the one in most frames; 10 frames, 2.0 m away)" in warning
    assert "also seen: body zz9 (3 frames, 1.5 m)" in warning and "--body-id" in warning
    chosen = ingest_skeleton(path, body_id="zz9")  # sampled at its own stamps
    assert len(chosen.frames) == 3 and chosen.times[0] == pytest.approx((T0 + 3 * PERIOD) / 1e9)
    np.testing.assert_allclose(chosen.joints, [[0, 0, 0, PI, 0, 0]] * 3, atol=1e-9)
    with pytest.raises(ValueError, match=r"no body 7 in the recording \(bodies seen: a1b2c, zz9;"):
        ingest_skeleton(path, body_id=7)


def test_equally_frequent_bodies_the_nearest_is_used(tmp_path):
    far, near = body(at=(0.0, 3.0)), body(left=(UP, UP), at=(0.1, 1.8))
    result = ingest_skeleton(write_bag(tmp_path / "bag", [{"b": far, "a": near}] * 4))
    np.testing.assert_allclose(result.joints[:, 0], PI, atol=1e-9)
    assert "used body a (the one in most frames, nearest the sensor" in result.warnings[0]


# -- bad bags --------------------------------------------------------------------------------------
def other_topic_bag(path, topic: str, msgtype: str):
    with Writer(path, version=8) as writer:
        c = writer.add_connection(topic, msgtype, typestore=TS)
        writer.write(c, T0, TS.serialize_cdr(T[msgtype](data="hello"), msgtype))
    return path


def other_camera(bid: str) -> list:
    """A body ``bid`` under another camera, published after sample 0."""
    tracker, moving, fixed = transforms(bid, body(), LINK, T0)
    return [(T0 + 5_000_000, tracker), (T0 + 6_000_000, moving + fixed)]


def set_value(index: int, field: str, value: float):
    """An ``edit`` setting ``transform.<field>`` of transform 0 of the ``index``-th /tf message."""
    def edit(messages):
        messages.sort(key=lambda item: item[0])
        target = messages[index][1][0].transform
        part, axis = field.split(".")
        setattr(getattr(target, part), axis, value)
    return edit


def test_not_a_bag(tmp_path):
    with pytest.raises(SkeletonError, match="cannot read file"):
        read_ros4hri_bag(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(SkeletonError, match="not a ROS 2 bag: the folder has no metadata.yaml"):
        ingest_skeleton(tmp_path / "empty")
    (tmp_path / "x.db3").write_text("garbage")
    with pytest.raises(SkeletonError, match=r"x.db3: not a ROS 2 bag \(a rosbag2 folder, .mcap or .db3 file\)"):
        ingest_skeleton(tmp_path / "x.db3")
    (tmp_path / "s.csv").write_text("frame,joint,x,y,z\n")
    with pytest.raises(SkeletonError, match="not a ROS 2 bag"):
        ingest_skeleton(tmp_path / "s.csv", format="ros4hri")


BAD = [
    (lambda p: other_topic_bag(p, "/chatter", "std_msgs/msg/String"),
     "field '/tf': no /tf topic in the bag (its topics: /chatter)"),
    (lambda p: other_topic_bag(p, "/tf", "std_msgs/msg/String"),
     "field '/tf': the topic's type is std_msgs/msg/String, not tf2_msgs/msg/TFMessage"),
    (lambda p: write_bag(p, [], extra=[(T0, [tfs(LINK, OPTICAL, T0)])]),
     f"field '/tf': no body frame (body_<id>) on /tf; the frames there: '{OPTICAL}'"),
    (lambda p: write_bag(p, [{"b1": body()}] * 2, edit=set_value(2, "translation.y", math.nan)),
     "field '/tf[2].transforms[0].transform.translation.y': nan is not a finite number (tf2 refuses"),
    (lambda p: write_bag(p, [{"b1": body()}] * 2, edit=set_value(1, "rotation.w", 0.5)),
     "field '/tf[1].transforms[0].transform.rotation': quaternion (0, 0, 0, 0.5) is not of unit length"),
    (lambda p: write_bag(p, [{"b1": body(drop=("r_elbow", "r_shoulder"))}] * 2),
     "field '/tf': no TF frame 'r_shoulder_b1', 'r_elbow_b1' for body b1 (needed: l_shoulder_b1, "),
    (lambda p: write_bag(p, [{"b1": body()}], extra=other_camera("b2")),
     "field '/tf[2].transforms[0].header.frame_id': 'body_b2' hangs off 'camera_link' here but off "
     f"'{OPTICAL}' in /tf[0].transforms[0]"),
    (lambda p: write_bag(p, [{"b1": body(drop=("waist",))}] * 2),
     f"field '/tf': no arm frame of body b1 can be placed in '{OPTICAL}' at a stamp of body_b1"),
    (lambda p: write_bag(p, [{"b1": body()}], extra=[(T0 + 5, [tfs("l_shoulder_b1", "l_p_shoulder_b1", T0)])]),
     "field '/tf': the frames above 'l_shoulder_b1' form a loop"),
]


@pytest.mark.parametrize(("make", "expected"), BAD, ids=[e.split(": ", 1)[-1][:40] for _, e in BAD])
def test_bad_bags_name_file_message_and_field(tmp_path, make, expected):
    path = make(tmp_path / "bag")
    with pytest.raises(SkeletonError) as info:
        read_ros4hri_bag(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: ")
    assert expected in message


def test_unknown_frame_names_are_hinted_and_can_be_configured(tmp_path):
    stickman = {"l_shoulder": "left_shoulder", "l_elbow": "left_elbow", "l_wrist": "left_wrist",
                "r_shoulder": "right_shoulder", "r_elbow": "right_elbow", "r_wrist": "right_wrist"}

    def rename(messages):
        for _, xs in messages:
            for x in xs:
                for rep, ours in stickman.items():
                    x.child_frame_id = x.child_frame_id.replace(f"{rep}_", f"{ours}_")
                    x.header.frame_id = x.header.frame_id.replace(f"{rep}_", f"{ours}_")

    path = write_bag(tmp_path / "bag", [{"b1": body(left=(FORWARD, FORWARD))}] * 2, static=False, edit=rename)
    with pytest.raises(SkeletonError, match=r"field '/tf': no TF frame 'l_shoulder_b1', .*"
                       r"'left_shoulder_b1' \(did you mean 'l_shoulder_b1'\?\)"):
        read_ros4hri_bag(path)
    names = {"left_shoulder": "left_shoulder_{id}", "left_elbow": "left_elbow_{id}", "left_hand": "left_wrist_{id}",
             "right_shoulder": "right_shoulder_{id}", "right_elbow": "right_elbow_{id}",
             "right_hand": "right_wrist_{id}"}
    track = read_ros4hri_bag(path, frame_names=names)
    np.testing.assert_allclose(track.positions["left_hand"][0], [0.18, 0.3, 1.45], atol=1e-12)
    with pytest.raises(ValueError, match="must hold '{id}' once"):
        read_ros4hri_bag(path, frame_names={"body": "body"})


# -- command line -----------------------------------------------------------------------------------
def test_cli_reads_a_bag_folder_by_default_and_chooses_a_body(tmp_path):
    samples = [{"a1": body(left=(FORWARD, FORWARD))}] * 4 + [{"a1": body(), "b2": body(at=(0.0, 3.5))}] * 2
    path = write_bag(tmp_path / "rec.2024", samples)
    ok = RUNNER.invoke(app, ["ingest", "skeleton", str(path)])
    assert ok.exit_code == 0, ok.output
    out = json.loads((tmp_path / "rec.2024.json").read_text())  # beside the folder, its name kept whole
    assert out["joints"][0][0] == pytest.approx(PI / 2) and out["usable"] is True and out["rate_hz"] == 30.0
    assert "warning: 2 bodies in the file: used body a1" in ok.output
    picked = RUNNER.invoke(app, ["ingest", "skeleton", str(path), "--format", "ros4hri", "--body-id", "b2",
                                 "--out", str(tmp_path / "b2.json")])
    assert picked.exit_code == 0, picked.output
    assert len(json.loads((tmp_path / "b2.json").read_text())["joints"]) == 2


@pytest.mark.parametrize(
    ("args", "expected"),
    [([], "field '/tf[1].transforms[0].transform.translation.x': inf is not a finite number"),
     (["--body-id", "nobody"], "no body nobody in the recording (bodies seen: b1; --body-id chooses one)"),
     (["--format", "csv"], "cannot read file")],
)
def test_cli_errors_are_one_line_without_traceback_and_write_nothing(tmp_path, args, expected):
    edit = set_value(1, "translation.x", math.inf) if not args else None
    path = write_bag(tmp_path / "bag", [{"b1": body()}] * 2, edit=edit)
    bad = RUNNER.invoke(app, ["ingest", "skeleton", str(path), *args])
    assert bad.exit_code == 2 and "Traceback" not in bad.output
    assert expected in bad.output.replace("\n", "")
    assert not (tmp_path / "bag.json").exists()

"""A corrupt, truncated or odd ROS 2 bag is one line naming the bag (and the message where it broke), never
what rosbags raises on its bytes: the example bag (``examples/recording``) and an MCAP copy of it, written
with rosbags, cut short, overwritten in place and edited with SQLite."""

from __future__ import annotations

import shutil
import sqlite3

import pytest
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from session_support import EXAMPLE_BAG
from typer.testing import CliRunner

from assistlearn.cli import app
from assistlearn.errors import SkeletonError
from assistlearn.ingest.tfbag import read_tf

RUNNER = CliRunner(env={"ASSISTLEARN_DEBUG": None})


@pytest.fixture(scope="module")
def storage_files(tmp_path_factory) -> dict[str, bytes]:
    """The example bag's storage file, and the same messages in an MCAP file, by suffix."""
    folder = tmp_path_factory.mktemp("bags")
    with Reader(EXAMPLE_BAG) as reader, Writer(folder / "mcap", version=8, storage_plugin=StoragePlugin.MCAP) as w:
        ours = {c.id: w.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, rihs01=c.digest)
                for c in reader.connections}
        for connection, stamp, raw in reader.messages():
            w.write(ours[connection.id], stamp, raw)
    return {".db3": (EXAMPLE_BAG / "recording.db3").read_bytes(), ".mcap": (folder / "mcap" / "mcap.mcap").read_bytes()}


def _refused(path) -> str:
    """The one line ``read_tf(path)`` refuses the bag with (the bag named first)."""
    with pytest.raises(SkeletonError) as info:
        read_tf(path)
    line = str(info.value)
    assert "\n" not in line and line.startswith(f"{path}: "), line
    return line.removeprefix(f"{path}: ")


@pytest.mark.parametrize("suffix", [".db3", ".mcap"])
def test_every_cut_and_overwrite_of_a_storage_file_is_read_or_one_line(tmp_path, storage_files, suffix):
    """Was: an apsw ``CorruptError``, a ``UnicodeDecodeError``, an ``OverflowError`` or a ``MemoryError`` of
    rosbags' readers for about one in twenty of these (a traceback, as a bug of ours), and rosbags' own
    texts (``please report issue``) for the rest."""
    data = storage_files[suffix]
    step = max(64, len(data) // 100)
    for at in range(0, len(data), step):
        for kind, damaged in (("cut", data[:at]), ("flip", data[:at] + bytes(b ^ 0xFF for b in data[at:at + 16])
                                                               + data[at + 16:])):
            path = tmp_path / f"{kind}{at}{suffix}"
            path.write_bytes(damaged)
            try:
                read_tf(path)
            except SkeletonError as exc:
                assert "\n" not in str(exc) and str(exc).startswith(f"{path}: "), str(exc)


@pytest.mark.parametrize("suffix", [".db3", ".mcap"])
def test_a_truncated_storage_file_is_named_as_a_corrupt_bag(tmp_path, storage_files, suffix):
    path = tmp_path / f"cut{suffix}"
    path.write_bytes(storage_files[suffix][: len(storage_files[suffix]) // 2])
    assert _refused(path).startswith("a corrupt or truncated bag: it cannot be read")
    other = tmp_path / f"notes{suffix}"
    other.write_text("not a bag at all\n")
    assert _refused(other).startswith("not a ROS 2 bag (a rosbag2 folder, .mcap or .db3 file)")


def test_a_bag_folder_rosbags_cannot_read_says_so_without_its_advice_to_report_an_issue(tmp_path):
    bag = shutil.copytree(EXAMPLE_BAG, tmp_path / "bag")
    metadata = (bag / "metadata.yaml").read_text()
    (bag / "metadata.yaml").write_text(metadata.replace("version: 8", "version: 99"))
    assert _refused(bag) == "a rosbag2 folder that rosbags cannot read: Rosbag2 version 99 not supported."
    (bag / "metadata.yaml").write_text(metadata)
    (bag / "recording.db3").write_bytes(b"x" * 100)
    assert _refused(bag).startswith("its storage file recording.db3 is not a bag's .db3 or .mcap file, or is cut")


def test_a_message_that_is_not_a_tf_message_names_the_message(tmp_path):
    """Was: ``cannot decode the message (TypeError: string argument without an encoding)``."""
    path = shutil.copy(EXAMPLE_BAG / "recording.db3", tmp_path / "bag.db3")
    with sqlite3.connect(path) as db:
        [[topic]] = db.execute("SELECT id FROM topics WHERE name = '/tf'").fetchall()
        [[third]] = db.execute("SELECT id FROM messages WHERE topic_id = ? ORDER BY timestamp LIMIT 1 OFFSET 2",
                               (topic,)).fetchall()
        db.execute("UPDATE messages SET data = 'hello' WHERE id = ?", (third,))
    db.close()
    assert _refused(path) == "field '/tf[2]': cannot decode the message as tf2_msgs/msg/TFMessage (corrupt bytes)"
    with sqlite3.connect(path) as db:
        db.execute("UPDATE messages SET data = x'00010000deadbeef' WHERE id = ?", (third,))
    db.close()
    assert _refused(path) == ("field '/tf[2]': cannot decode the message as tf2_msgs/msg/TFMessage "
                              "(Invalid sequence length 4022250974 at offset 4.)")


def test_on_the_command_line_a_corrupt_bag_is_one_line_and_exit_2(tmp_path, storage_files):
    for suffix, data in storage_files.items():
        path = tmp_path / f"cut{suffix}"
        path.write_bytes(data[: len(data) // 3])
        result = RUNNER.invoke(app, ["ingest", "skeleton", str(path)])
        assert result.exit_code == 2 and "Traceback" not in result.output, result.output
        assert "a corrupt or truncated bag: it cannot be read" in result.output.replace("\n", " ")
        assert not (tmp_path / f"cut{suffix}.json").exists()

"""Zip bombs: refused from the archive's own records before a byte is unpacked, and, when a member's
declared size lies, stopped at that size, never past it (``assistlearn._archives``, as the web
app's bag uploads use it: ``web.uploads.unpack_bag``).

How much is unpacked is measured as the bytes written into the session folder (every file the
unpacking opens is wrapped), never with a clock.
"""

from __future__ import annotations

import io
import struct
import zipfile

import pytest
from session_support import EXAMPLE_BAG

from assistlearn import _archives
from assistlearn.errors import UsageError
from assistlearn.web import uploads

METADATA = (EXAMPLE_BAG / "metadata.yaml").read_text()
MB = 1 << 20


def _zip(members: list[tuple[str, bytes]]) -> bytes:
    data = io.BytesIO()
    with zipfile.ZipFile(data, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, content in members:
            archive.writestr(name, content)
    return data.getvalue()


def _declare(data: bytes, name: str, size: int) -> bytes:
    """The archive with ``name``'s uncompressed size set to ``size`` in its local header and its
    central directory entry: a member whose declared size lies."""
    out = bytearray(data)
    for signature, name_length_at, size_at, header in ((b"PK\x03\x04", 26, 22, 30), (b"PK\x01\x02", 28, 24, 46)):
        at = out.find(signature)
        while at >= 0:
            n = struct.unpack_from("<H", out, at + name_length_at)[0]
            if out[at + header : at + header + n] == name.encode():
                struct.pack_into("<I", out, at + size_at, size)
            at = out.find(signature, at + 1)
    return bytes(out)


@pytest.fixture
def written(monkeypatch):
    """The bytes unpack_bag writes, counted as they are written."""
    counted = [0]
    real = uploads.open_private

    class Counting:
        def __init__(self, opened):
            self.opened, self.out = opened, opened.__enter__()

        def write(self, chunk):
            counted[0] += len(chunk)
            return self.out.write(chunk)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return self.opened.__exit__(*exc)

    monkeypatch.setattr(uploads, "open_private", lambda *a, **k: Counting(real(*a, **k)))
    return counted


def _refused(data: bytes, tmp_path) -> str:
    with pytest.raises(UsageError) as caught:
        uploads.unpack_bag(data, tmp_path / "skeleton")
    message = str(caught.value)
    assert "\n" not in message and message.endswith(": refused")
    return message


def test_a_member_of_high_ratio_is_refused_before_a_byte_is_unpacked(tmp_path, written) -> None:
    bomb = _zip([("metadata.yaml", METADATA), ("recording.db3", bytes(64 * MB))])  # 64 MB of zeros in 64 kB
    assert len(bomb) < 100_000
    message = _refused(bomb, tmp_path)
    assert "'recording.db3' expands 1,0" in message and "more than 100: a zip bomb?" in message
    assert written[0] == 0


def test_declared_sizes_over_the_limit_are_refused_up_front(tmp_path, written, monkeypatch) -> None:
    monkeypatch.setenv("ASSISTLEARN_MAX_FILE_MB", "1")
    message = _refused(_zip([("metadata.yaml", METADATA), ("recording.db3", bytes(3 * MB))]), tmp_path)
    assert "unpacks to more than 1 MB (3.0 MB by its members' declared sizes" in message
    assert written[0] == 0


@pytest.mark.parametrize("declared", [1000, 512 * 1024])
def test_a_member_that_unpacks_to_more_than_it_declares_stops_at_its_declared_size(tmp_path, written,
                                                                                    declared) -> None:
    # 64 MB of zeros declared as 1000 bytes or 512 kB: under every up-front check.
    bomb = _declare(_zip([("metadata.yaml", METADATA), ("recording.db3", bytes(64 * MB))]), "recording.db3", declared)
    assert zipfile.ZipFile(io.BytesIO(bomb)).getinfo("recording.db3").file_size == declared
    message = _refused(bomb, tmp_path)
    assert "member 'recording.db3' is damaged" in message and "another size than it declares" in message
    assert written[0] <= declared
    assert not (tmp_path / "skeleton" / "0.db3").exists() or (tmp_path / "skeleton" / "0.db3").stat().st_size <= declared


def test_a_member_that_unpacks_to_less_than_it_declares_is_refused(tmp_path, written) -> None:
    bag = (EXAMPLE_BAG / "recording.db3").read_bytes()
    short = _declare(_zip([("metadata.yaml", METADATA), ("recording.db3", bag)]), "recording.db3", len(bag) + 10)
    message = _refused(short, tmp_path)
    assert f"unpacks to {len(bag):,} bytes, not the {len(bag) + 10:,} it declares" in message
    assert written[0] == len(bag)


def test_many_members_are_refused_from_the_end_record(tmp_path, written) -> None:
    many = _zip([("metadata.yaml", METADATA)] + [(f"f{i}.db3", b"") for i in range(5000)])
    assert "holds 5001 members, more than 64: refused" in _refused(many, tmp_path)
    # The end record's count can lie too: the central directory's size gives it away.
    end = many.rfind(b"PK\x05\x06")
    lying = many[: end + 8] + struct.pack("<HH", 2, 2) + many[end + 12 :]
    assert "has a central directory of " in _refused(lying, tmp_path)
    assert written[0] == 0


def test_the_bundled_bag_zipped_is_unpacked_whole(tmp_path) -> None:
    bag = (EXAMPLE_BAG / "recording.db3").read_bytes()
    uploads.unpack_bag(_zip([("recording/metadata.yaml", METADATA), ("recording/recording.db3", bag)]),
                       tmp_path / "skeleton")
    assert (tmp_path / "skeleton" / "0.db3").read_bytes() == bag


def test_a_small_file_of_zeros_is_not_refused_for_its_ratio() -> None:
    data = _zip([("zeros.bin", bytes(_archives.RATIO_FREE_BYTES))])
    with _archives.open_checked(data, UsageError, max_members=2, ratio=True) as archive:
        assert archive.getinfo("zeros.bin").file_size == _archives.RATIO_FREE_BYTES

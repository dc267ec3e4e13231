"""An uploaded recorded session, checked and written as a session folder under names chosen here.

The teach page's form has one file field per part of a session (:data:`FILES`). An
uploaded file's name only chooses, by its extension, the name it gets in the session
folder (``skeleton.csv``, ``skeleton.db3`` ...); a name that is not a plain file name
(``../../x``) is refused before anything is written.

A ROS 2 bag comes as its one storage file (``.mcap`` or ``.db3``), or, for a rosbag2
folder (``metadata.yaml`` beside its storage files), as a ``.zip`` of the folder: what a
browser can send, and what a caregiver makes with "Compress" or "Send to > Compressed
folder". The archive is unpacked by :func:`unpack_bag` into the session's ``skeleton/``,
its storage files renamed ``0.db3``, ``1.db3`` ... and ``metadata.yaml`` rewritten to name
them. Refused, naming the member: a name that is not plain (absolute, ``..``, a backslash),
more than one folder level, a link, an encrypted member, a member the metadata does not
list (a Mac's ``__MACOSX/`` is skipped), a storage file the metadata lists but the archive
lacks, a compressed bag (rosbags would unpack it unbounded), and a zip bomb
(:mod:`assistlearn._archives`): more than :data:`MAX_MEMBERS` members, more than
:func:`~assistlearn._files.max_file_bytes` declared unpacked, a member that expands more
than :data:`~assistlearn._archives.MAX_RATIO` times, all refused before a byte is
unpacked; and a member that unpacks to more than it declares, refused before the excess
is written.
"""

from __future__ import annotations

import hashlib
import io
import re
import stat
import zipfile
from pathlib import Path, PurePosixPath

import yaml
from starlette.datastructures import UploadFile

from .._archives import copy_member, open_checked
from .._files import SAFE_NAME, open_private
from .._syntax import QuotingDumper, parse_yaml
from ..errors import AssistlearnError, UsageError
from ..ingest.session import BAG_FOLDER
from ..ingest.tfbag import COMPRESSED_BAG, compressed

FILES = {
    "scenario": {".yaml": "scenario.yaml", ".yml": "scenario.yaml"},
    "skeleton": {".csv": "skeleton.csv", ".json": "skeleton.json", ".mcap": "skeleton.mcap", ".db3": "skeleton.db3",
                 ".zip": BAG_FOLDER},
    "audio": {".wav": "audio.wav"},
    "transcript": {".txt": "transcript.txt", ".json": "transcript.json"},
}
"""Form field -> allowed extension -> the name the file gets in the session folder (a ``.zip`` is
a rosbag2 folder, unpacked there)."""
REQUIRED = ("scenario", "skeleton")
MAX_MEMBERS = 64
"""Members of a bag archive at most (a split bag has a storage file per split)."""
METADATA = "metadata.yaml"
STORAGE_SUFFIXES = (".db3", ".mcap")


def target(field: str, upload: UploadFile) -> str:
    """The session folder's name for an uploaded file; UsageError for a name that is not a plain file name."""
    name = upload.filename or ""
    if not re.fullmatch(SAFE_NAME, name) or ".." in name:
        raise UsageError(f"the {field} file's name {name!r} is not a plain file name (letters, digits, _.-): refused")
    suffix = Path(name).suffix.lower()
    if suffix not in FILES[field]:
        raise UsageError(f"the {field} file must end in {' or '.join(FILES[field])}, got {name!r}")
    return FILES[field][suffix]


def checked_uploads(form) -> dict[str, tuple[str, UploadFile]]:
    """The form's files by field, each with its name in the session folder; checked before anything is written."""
    found = {}
    for field in FILES:
        upload = form.get(field)
        if isinstance(upload, UploadFile) and (upload.filename or upload.size):
            found[field] = (target(field, upload), upload)
        elif field in REQUIRED:
            raise UsageError(f"a recorded session needs its {field} file")
    return found


def recording_id(files: dict[str, tuple[str, bytes]]) -> str:
    """The demonstration id of an upload whose scenario gives none: ``web-`` and 16 hex digits of the
    SHA-256 of its files (each named as in the session folder, with its length), so the same
    recording uploaded again (a network hiccup, a second tab) is the same demonstration, which the
    repository already holds or an upload already waits with (:mod:`.teach`)."""
    digest = hashlib.sha256()
    for name, data in sorted(files.values()):
        digest.update(f"{name}\0{len(data)}\0".encode())
        digest.update(data)
    return f"web-{digest.hexdigest()[:16]}"


def named_as_uploaded(text: str, folder: Path, uploaded: dict[str, str]) -> str:
    """``text`` (an error or a warning of reading the session ``folder``) with each of its files named
    as the caregiver uploaded it (``uploaded``: name in the folder -> name uploaded; a bag's members as
    the archive's), not by the app's own path of it, and the folder itself as "the upload"."""
    for place in dict.fromkeys((folder.resolve(), folder.absolute(), folder)):
        for stored in sorted(uploaded, key=len, reverse=True):
            text = text.replace(str(place / stored), uploaded[stored])
        text = text.replace(str(place), "the upload")
    return text


def as_uploaded(exc: AssistlearnError, folder: Path, uploaded: dict[str, str]) -> AssistlearnError:
    """``exc``, raised reading the session ``folder``, with its files named as uploaded
    (:func:`named_as_uploaded`)."""
    exc.message = named_as_uploaded(exc.message, folder, uploaded)
    exc.file = None if exc.file is None else named_as_uploaded(exc.file, folder, uploaded)
    exc.args = (str(exc),)
    return exc


def write_session(folder: Path, files: dict[str, tuple[str, bytes]]) -> None:
    """Write the checked uploads into the new session ``folder`` (a bag archive unpacked)."""
    for name, data in files.values():
        if name == BAG_FOLDER:
            unpack_bag(data, folder / BAG_FOLDER)
        else:
            with open_private(folder / name) as out:
                out.write(data)


def _refuse(member: str, why: str) -> UsageError:
    return UsageError(f"the skeleton archive's member {member!r} {why}: refused")


def _members(archive: zipfile.ZipFile) -> dict[str, zipfile.ZipInfo]:
    """The archive's files by plain name (at its top, or all in one folder), checked."""
    infos = archive.infolist()
    found: dict[str, zipfile.ZipInfo] = {}
    tops = set()
    for info in infos:
        name = info.filename
        parts = PurePosixPath(name).parts
        if parts and parts[0] == "__MACOSX":
            continue  # the Finder's resource forks beside every file: not the bag's
        if "\\" in name or name.startswith("/") or not 1 <= len(parts) <= 2 or any(
                not re.fullmatch(SAFE_NAME, p) or ".." in p for p in parts):
            raise _refuse(name, "is not a plain file name, or a file in one folder")
        mode = info.external_attr >> 16
        if stat.S_ISLNK(mode):
            raise _refuse(name, "is a link")
        if info.flag_bits & 0x1:
            raise _refuse(name, "is encrypted")
        if info.is_dir():
            continue
        if len(parts) == 2:
            tops.add(parts[0])
        if parts[-1] in found:
            raise _refuse(name, "is there twice")
        found[parts[-1]] = info
    if len(tops) > 1 or (tops and any(len(PurePosixPath(i.filename).parts) == 1 for i in found.values())):
        raise UsageError("the skeleton archive holds more than one folder: zip the bag's folder alone")
    return found


def _metadata(archive: zipfile.ZipFile, found: dict[str, zipfile.ZipInfo]) -> dict:
    if METADATA not in found:
        raise UsageError(f"the skeleton archive has no {METADATA}: zip a ROS 2 bag's folder (rosbag2), "
                         "or upload its .mcap or .db3 file alone")
    if found[METADATA].file_size > 1_000_000:
        raise _refuse(found[METADATA].filename, "is too large for a bag's metadata")
    try:
        data = parse_yaml(archive.read(found[METADATA]).decode("utf-8"))
        info = data["rosbag2_bagfile_information"]
        listed = [PurePosixPath(str(p)).name for p in info["relative_file_paths"]]
    except (yaml.YAMLError, TypeError, KeyError, zipfile.BadZipFile, UnicodeDecodeError) as exc:
        raise _refuse(found[METADATA].filename, f"is not a rosbag2 {METADATA} ({type(exc).__name__})") from None
    if compressed(data):
        raise UsageError(f"the skeleton archive holds {COMPRESSED_BAG}")
    for name in listed:
        if name not in found or Path(name).suffix not in STORAGE_SUFFIXES:
            raise UsageError(f"the skeleton archive's {METADATA} lists {name!r}, which the archive lacks: refused")
    for name, member in found.items():
        if name != METADATA and name not in listed:
            raise _refuse(member.filename, f"is not a file of the bag (its {METADATA} does not list it)")
    return data


def _archive_refused(problem: str) -> UsageError:
    return UsageError(f"the skeleton archive {problem}: refused")


def unpack_bag(data: bytes, folder: Path) -> None:
    """Unpack a zipped rosbag2 folder into the new ``folder`` (module docstring); UsageError if refused.
    The caller deletes ``folder`` if this raises."""
    try:
        archive = open_checked(data, _archive_refused, max_members=MAX_MEMBERS, ratio=True)
    except UsageError:
        raise
    except (zipfile.BadZipFile, ValueError):
        raise UsageError("the skeleton file ends in .zip but is not a zip archive") from None
    with archive:
        found = _members(archive)
        metadata = _metadata(archive, found)
        info = metadata["rosbag2_bagfile_information"]
        listed = info["relative_file_paths"]
        names = {PurePosixPath(str(p)).name: f"{i}{Path(str(p)).suffix}" for i, p in enumerate(listed)}
        folder.mkdir(mode=0o700)
        for old, new in names.items():
            with open_private(folder / new) as out:
                copy_member(archive, found[old], out, _archive_refused)
        info["relative_file_paths"] = list(names.values())
        for entry in info.get("files") or ():
            if isinstance(entry, dict) and "path" in entry:
                entry["path"] = names.get(PurePosixPath(str(entry["path"])).name, entry["path"])
        with open_private(folder / METADATA, "w") as out:
            yaml.dump(metadata, out, Dumper=QuotingDumper, sort_keys=False)

"""Teaching by upload over a real repository: ingest, replay, accept (one transaction, audited), redo and
skip; foreign file names and uploads over the limit are refused with nothing written."""

from __future__ import annotations

import zipfile

import pytest
from audio_support import synthesize
from session_support import EXAMPLE_BAG, make_bag_session, make_session
from starlette.testclient import TestClient

from assistlearn.ingest.session import read_session
from assistlearn.repository import Repository
from assistlearn.repository.site import audit_log
from assistlearn.web import create_app
from web_support import build_repository, config, sign_in


@pytest.fixture
def db(tmp_path):
    return build_repository(tmp_path / "site")


@pytest.fixture
def session(tmp_path):
    return make_session(tmp_path / "recorded", id_="kettle-web-1")


def _files(folder, **names):
    names = {"scenario": "scenario.yaml", "skeleton": "skeleton.csv", "transcript": "transcript.txt", **names}
    real = {"scenario": "scenario.yaml", "skeleton": "skeleton.csv", "transcript": "transcript.txt"}
    return {field: (name, (folder / real[field]).read_bytes(), "application/octet-stream") for field, name in names.items()}


def _written(db) -> list:
    return sorted(p.name for p in (db.parent / "recordings").glob("*")) if (db.parent / "recordings").exists() else []


def test_an_uploaded_session_is_replayed_and_accepted(db, session):
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        assert 'id="upload"' in client.get("/teach").text
        response = client.post("/teach", data={"csrf": csrf}, files=_files(session), follow_redirects=False)
        assert response.status_code == 303, response.text
        review = client.get(response.headers["location"]).text
        assert "kettle-web-1" in review and "Can you fill the kettle?" in review
        assert client.get(response.headers["location"] + "/replay.gif").content[:6] == b"GIF89a"
        accepted = client.post(response.headers["location"] + "/accept", data={"csrf": csrf}, follow_redirects=False)
        assert accepted.headers["location"] == "/demos/kettle-web-1"
    with Repository(db) as repo:
        demo = repo.get("kettle-web-1")
        assert demo.speech_label is not None and demo.movement_label is not None and demo.usable
        assert [e.action for e in audit_log(repo, target="kettle-web-1")] == ["teach.accept"]


def test_an_uploaded_recording_is_recognized_kept_and_played(db, tmp_path):
    folder = make_session(tmp_path / "spoken", id_="kettle-spoken", text=None)
    synthesize("Now turn the kettle on.", folder / "talk.wav")
    files = {"scenario": ("scenario.yaml", (folder / "scenario.yaml").read_bytes(), "text/yaml"),
             "skeleton": ("track.csv", (folder / "skeleton.csv").read_bytes(), "text/csv"),
             "audio": ("talk.wav", (folder / "talk.wav").read_bytes(), "audio/wav")}
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        response = client.post("/teach", data={"csrf": csrf}, files=files, follow_redirects=False)
        assert response.status_code == 303, response.text
        client.post(response.headers["location"] + "/accept", data={"csrf": csrf})
        page = client.get("/demos/kettle-spoken").text
        assert "kettle" in page.lower() and "The recording" in page
        assert client.get("/demos/kettle-spoken/speech.wav").content == (folder / "talk.wav").read_bytes()


def test_redo_and_skip_keep_nothing(db, session):
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        for choice in ("redo", "skip"):
            response = client.post("/teach", data={"csrf": csrf}, files=_files(session), follow_redirects=False)
            page = client.post(response.headers["location"] + f"/{choice}", data={"csrf": csrf}).text
            assert "kettle-web-1" in page
    assert _written(db) == []
    with Repository(db) as repo:
        assert not repo.demonstrations(demonstrator="drecorded")
        assert [e.action for e in audit_log(repo, target="kettle-web-1")] == ["teach.skip", "teach.redo"]


def test_a_bad_session_shows_the_ingest_error(db, session):
    (session / "scenario.yaml").write_text("demonstrator: x\nbehavior: dance\nstep: fill_kettle\n"
                                           "functioning: focused\nactivity: completed\n")
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        response = client.post("/teach", data={"csrf": csrf}, files=_files(session))
        assert response.status_code == 400 and "scenario.yaml: field &#39;behavior&#39;" in response.text
    assert _written(db) == []


@pytest.mark.parametrize("field, name", [("skeleton", "../../x"), ("scenario", "..\\x.yaml"),
                                         ("skeleton", "/etc/x.csv"), ("skeleton", "x.exe")])
def test_a_foreign_file_name_is_refused_and_nothing_written(db, session, field, name):
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        response = client.post("/teach", data={"csrf": csrf}, files=_files(session, **{field: name}))
        assert response.status_code == 400 and ("refused" in response.text or "must end in" in response.text)
    assert _written(db) == [] and not (db.parent.parent / "x").exists()


def test_an_upload_over_the_limit_is_refused_and_nothing_written(db, session):
    with TestClient(create_app(config(db, upload_limit=20_000))) as client:
        csrf = sign_in(client)
        files = _files(session)
        files["audio"] = ("audio.wav", b"RIFF" + bytes(30_000), "audio/wav")
        response = client.post("/teach", data={"csrf": csrf}, files=files)
        assert response.status_code == 413
    assert _written(db) == []


def test_a_session_with_a_ros2_bag_file_is_accepted(db, session, tmp_path, tea):
    files = {**_files(session), "skeleton": ("rec_2024.db3", (EXAMPLE_BAG / "recording.db3").read_bytes(), "x/y")}
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        response = client.post("/teach", data={"csrf": csrf}, files=files, follow_redirects=False)
        assert response.status_code == 303, response.text
        client.post(response.headers["location"] + "/accept", data={"csrf": csrf})
    expected = read_session(make_bag_session(tmp_path / "bagged", as_file=True), tea)
    with Repository(db) as repo:
        demo = repo.get("kettle-web-1")
    assert demo.usable and (demo.joints == expected.joints).all()


def _archive(path, members) -> bytes:
    """A zip of ``(name, bytes, unix mode or None)`` members."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data, mode in members:
            info = zipfile.ZipInfo(name)
            info.compress_type = zipfile.ZIP_DEFLATED
            if mode is not None:
                info.external_attr = mode << 16
            archive.writestr(info, data)
    return path.read_bytes()


METADATA = (EXAMPLE_BAG / "metadata.yaml").read_text()
STORAGE = (EXAMPLE_BAG / "recording.db3").read_bytes()
HOSTILE = {
    "traversal": ([("../../x.db3", STORAGE, None), ("metadata.yaml", METADATA, None)], "not a plain file name"),
    "absolute": ([("/tmp/x.db3", STORAGE, None)], "not a plain file name"),
    "link": ([("bag/metadata.yaml", METADATA, None), ("bag/recording.db3", "/etc/passwd", 0o120777)], "is a link"),
    "unlisted": ([("bag/metadata.yaml", METADATA, None), ("bag/recording.db3", STORAGE, None),
                  ("bag/run.sh", "rm -rf /", None)], "does not list it"),
    "bomb": ([("metadata.yaml", METADATA, None), ("recording.db3", bytes(3 << 20), None)], "unpacks to more than"),
    "not a zip": (None, "not a zip archive"),
}


@pytest.mark.parametrize("kind", HOSTILE)
def test_a_hostile_bag_archive_is_refused_and_nothing_written(db, session, tmp_path, monkeypatch, kind):
    members, message = HOSTILE[kind]
    monkeypatch.setenv("ASSISTLEARN_MAX_FILE_MB", "1")  # the bomb's 3 MB of zeros zip to 3 kB
    data = b"PK\x03\x04 not really" if members is None else _archive(tmp_path / "bag.zip", members)
    files = {**_files(session), "skeleton": ("recording.zip", data, "application/zip")}
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        response = client.post("/teach", data={"csrf": csrf}, files=files)
        assert response.status_code == 400 and message in response.text, response.text
    assert _written(db) == [] and not (db.parent.parent / "x.db3").exists() and not (tmp_path / "x.db3").exists()

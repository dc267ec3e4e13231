"""Teaching by upload over a real repository: ingest, replay, accept (one transaction with its audit entry),
redo and skip; an answer the repository refuses or cannot take (busy), or a bug, leaves the upload waiting
(a refused one says why on the upload's review page, by its buttons); foreign file names and uploads over the limit are refused with nothing written."""

from __future__ import annotations

import html
import re
import sqlite3
import zipfile
from pathlib import Path

import pytest
from audio_support import synthesize
from cli_support import assert_ok, run
from session_support import EXAMPLE_BAG, make_bag_session, make_session
from starlette.testclient import TestClient

from assistlearn.ingest.session import read_session
from assistlearn.labeling import import_labeled
from assistlearn.repository import Repository
from assistlearn.repository import site as site_tables
from assistlearn.repository.review import delete_demonstration
from assistlearn.repository.site import audit_log
from assistlearn.web import create_app, teach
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


def _waiting(client, csrf, session) -> tuple[str, Path, Path]:
    """Upload ``session``: its review page's address, its record and its folder."""
    uploaded = client.post("/teach", data={"csrf": csrf}, files=_files(session), follow_redirects=False)
    review = uploaded.headers["location"]
    token, uploads = review.rsplit("/", 1)[1], client.app.state.site.uploads
    return review, uploads.folder / f"{token}.json", uploads.get(token).folder


def _still_waiting(client, review, record, folder):
    """The upload is still listed, its replay still shown, its record and folder as they were."""
    assert record.is_file() and folder.is_dir()
    assert f'<a href="{review}">kettle-web-1</a>' in client.get("/teach").text
    assert "kettle-web-1" in client.get(review).text


def _one_line(response) -> str:
    return " ".join(response.text.split())


def _refused_on_its_review_page(refused, review, choice) -> str:
    """``refused`` is the upload's review page (400), its error just before the accept, redo and skip
    buttons, which answer the same upload again; not the Teach page. The error's text."""
    assert refused.status_code == 400
    page = _one_line(refused)
    assert 'id="upload"' not in page and 'role="status"' not in page  # not the Teach page's status line
    error = page.index('<p class="error" role="alert" id="answer-error">')
    buttons = page.index('<div class="buttons">')
    assert error < buttons and page.index("</p>", error) < buttons
    for answer in ("accept", "redo", "skip"):
        assert f'action="{review}/{answer}"' in page[buttons:]
    assert f"kettle-web-1 was not {teach.ANSWERS[choice]} and still waits" in page[error:buttons]
    return page[error:buttons]


def test_an_accept_the_repository_refuses_keeps_the_upload_waiting_to_accept_again(db, session, tea):
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        review, record, folder = _waiting(client, csrf, session)
        with Repository(db) as repo:  # imported meanwhile, from the command line
            import_labeled(repo, [read_session(session, tea)], activity=tea, source="imported meanwhile")
        refused = client.post(f"{review}/accept", data={"csrf": csrf})
        assert "id is already in the repository" in _refused_on_its_review_page(refused, review, "accept")
        _still_waiting(client, review, record, folder)
        with Repository(db) as repo:
            delete_demonstration(repo, "kettle-web-1", who="ada")  # the cause removed
        accepted = client.post(f"{review}/accept", data={"csrf": csrf}, follow_redirects=False)
        assert accepted.headers["location"] == "/demos/kettle-web-1"
    assert not record.exists() and folder.is_dir()
    with Repository(db) as repo:
        entry = audit_log(repo, target="kettle-web-1")[0]
        assert repo.count(demonstrator="drecorded") == 1
    assert entry.action == "teach.accept" and entry.detail["recording"] == folder.name


def _told_held(response, link: str) -> str:
    """``response`` is the Teach page (409) saying the recording is held already, linking to ``link``."""
    assert response.status_code == 409 and 'id="upload"' in response.text, response.text
    assert f'<a href="{link}" id="held">' in response.text
    return _one_line(response)


def test_the_same_recording_uploaded_again_is_not_stored_twice(db, tmp_path):
    # No id in its scenario: the id is its files' contents, so a re-upload after a network hiccup is the same one.
    session = make_session(tmp_path / "again")
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        review, record, folder = _waiting(client, csrf, session)
        demo_id = client.app.state.site.uploads.get(record.stem).demo.id
        assert demo_id.startswith("web-") and demo_id != folder.name
        again = client.post("/teach", data={"csrf": csrf}, files=_files(session), follow_redirects=False)
        told = _told_held(again, review)
        assert f"already waits for accept, redo or skip, as {demo_id} (uploaded by cara at" in told
        assert _written(db) == [folder.name] and len(list(record.parent.glob("*.json"))) == 1
        accepted = client.post(f"{review}/accept", data={"csrf": csrf}, follow_redirects=False)
        assert accepted.headers["location"] == f"/demos/{demo_id}"
        again = client.post("/teach", data={"csrf": csrf}, files=_files(session), follow_redirects=False)
        told = _told_held(again, f"/demos/{demo_id}")
        assert f"already in the repository, as the demonstration {demo_id}: it was not stored again" in told
        assert _written(db) == [folder.name] and not list(record.parent.glob("*.json"))
        # Another recording (other words) is another demonstration.
        (session / "transcript.txt").write_text("0.2 1.8 Please fill the kettle.\n")
        other = client.post("/teach", data={"csrf": csrf}, files=_files(session), follow_redirects=False)
        assert other.status_code == 303
        assert client.app.state.site.uploads.get(other.headers["location"].rsplit("/", 1)[1]).demo.id != demo_id
    with Repository(db) as repo:
        assert repo.count(demonstrator="dagain") == 1
        assert [e.action for e in audit_log(repo, target=demo_id)] == ["teach.accept"]


def test_a_recording_whose_id_the_repository_holds_is_told_on_upload(db, session, tea):
    with Repository(db) as repo:
        import_labeled(repo, [read_session(session, tea)], activity=tea, source="ingest session")
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        refused = client.post("/teach", data={"csrf": csrf}, files=_files(session), follow_redirects=False)
        assert "already in the repository, as the demonstration kettle-web-1" in _told_held(refused, "/demos/kettle-web-1")
    assert _written(db) == []
    with Repository(db) as repo:
        assert repo.count(demonstrator="drecorded") == 1


@pytest.mark.parametrize("choice", ["accept", "skip"])
def test_an_answer_while_the_repository_is_busy_keeps_the_upload_waiting(db, session, monkeypatch, choice):
    monkeypatch.setenv("ASSISTLEARN_DB_TIMEOUT", "0.2")
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        review, record, folder = _waiting(client, csrf, session)
        other = sqlite3.connect(db, isolation_level=None)
        other.execute("BEGIN IMMEDIATE")  # another process writing: the repository is locked
        try:
            refused = client.post(f"{review}/{choice}", data={"csrf": csrf})
            assert "in use by another process" in _refused_on_its_review_page(refused, review, choice)
            _still_waiting(client, review, record, folder)
        finally:
            other.rollback()
            other.close()
        assert client.post(f"{review}/{choice}", data={"csrf": csrf}, follow_redirects=False).status_code in (200, 303)
    assert not record.exists() and folder.is_dir() == (choice == "accept")
    with Repository(db) as repo:
        assert [e.action for e in audit_log(repo, target="kettle-web-1")] == [f"teach.{choice}"]


def test_a_bug_in_accepting_leaves_the_upload_waiting(db, session, monkeypatch):
    with TestClient(create_app(config(db)), raise_server_exceptions=False) as client:
        csrf = sign_in(client)
        review, record, folder = _waiting(client, csrf, session)
        with monkeypatch.context() as patched:
            patched.setattr(teach, "import_labeled", lambda *a, **k: 1 / 0)
            assert client.post(f"{review}/accept", data={"csrf": csrf}).status_code == 500
        _still_waiting(client, review, record, folder)
        assert client.post(f"{review}/accept", data={"csrf": csrf}, follow_redirects=False).status_code == 303


def test_an_accept_and_its_audit_entry_are_one_transaction(db, session, monkeypatch):
    def no_entry(**_):
        raise RuntimeError("the audit entry cannot be written")

    with TestClient(create_app(config(db)), raise_server_exceptions=False) as client:
        csrf = sign_in(client)
        review, record, folder = _waiting(client, csrf, session)
        with monkeypatch.context() as patched:
            patched.setattr(site_tables, "AuditRow", no_entry)
            assert client.post(f"{review}/accept", data={"csrf": csrf}).status_code == 500
        with Repository(db) as repo:
            assert not repo.count(demonstrator="drecorded")  # the import was rolled back with the entry
        _still_waiting(client, review, record, folder)
        assert client.post(f"{review}/accept", data={"csrf": csrf}, follow_redirects=False).status_code == 303


def test_repository_calls_inside_an_audited_block_are_its_transaction(db, session, tea):
    demo = read_session(session, tea)
    with Repository(db) as repo:
        with pytest.raises(RuntimeError), site_tables.audited(repo, "cara", "x.test", demo.id, {}):
            import_labeled(repo, [demo], activity=tea)
            assert repo.count(demonstrator="drecorded") == 1  # seen inside the transaction
            raise RuntimeError("after the import")
        assert not repo.count(demonstrator="drecorded") and not audit_log(repo, target=demo.id)
        with site_tables.audited(repo, "cara", "x.test", demo.id, {}):
            import_labeled(repo, [demo], activity=tea)
        assert repo.count(demonstrator="drecorded") == 1 and [e.action for e in audit_log(repo, target=demo.id)] == ["x.test"]


def test_a_bad_session_shows_the_ingest_error(db, session):
    (session / "scenario.yaml").write_text("demonstrator: x\nbehavior: dance\nstep: fill_kettle\n"
                                           "functioning: focused\nactivity: completed\n")
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        response = client.post("/teach", data={"csrf": csrf}, files=_files(session))
        assert response.status_code == 400 and "scenario.yaml: field &#39;behavior&#39;" in response.text
    assert _written(db) == []


@pytest.mark.parametrize("field, bad, words", [
    ("scenario", "demonstrator: x\nbehavior: dance\n", "missing required field"),
    ("skeleton", "frame,joint\n1,head\n", "missing column"),
])
def test_an_upload_error_names_the_file_as_uploaded(db, session, field, bad, words):
    uploaded = {"scenario": "kettle_take3.yaml", "skeleton": "arm-track_2.csv"}
    (session / {"scenario": "scenario.yaml", "skeleton": "skeleton.csv"}[field]).write_text(bad)
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        response = client.post("/teach", data={"csrf": csrf}, files=_files(session, **uploaded))
        told = html.unescape(re.search(r'role="alert">(.*?)</p>', response.text, re.S)[1])
    assert response.status_code == 400 and told.startswith(f"{uploaded[field]}: ") and words in told, told
    assert "recordings" not in told and "uploads" not in told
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


def test_a_truncated_bag_file_is_refused_naming_it_as_uploaded(db, session):
    """Was ``not a ROS 2 bag`` (it is one, cut short); a cut or an overwrite on which rosbags' readers
    raise their own exceptions (``test_ingest_tfbag``) was a server error."""
    files = {**_files(session), "skeleton": ("kitchen.db3", STORAGE[: len(STORAGE) // 2], "application/octet-stream")}
    with TestClient(create_app(config(db))) as client:
        response = client.post("/teach", data={"csrf": sign_in(client)}, files=files)
    assert response.status_code == 400 and "skeleton.db3" not in response.text and "recordings/" not in response.text
    assert "kitchen.db3: a corrupt or truncated bag: it cannot be read: Cannot open database kitchen.db3" in \
        html.unescape(response.text)
    assert _written(db) == []


def test_what_reading_an_upload_warns_of_is_on_its_review_page(db, session):
    """``ingest session`` of a folder whose skeleton names left and right from the camera's point of
    view prints a warning; its upload used to show none. Now the review page shows the same line, also
    once the server has restarted, naming the file as uploaded (it named the app's own
    ``recordings/<id>/skeleton.csv``, as an error once did)."""
    skeleton = session / "skeleton.csv"
    skeleton.write_text(skeleton.read_text().replace("left_", "L_").replace("right_", "left_").replace("L_", "right_"))
    said = run("ingest", "session", session, "--db", db.parent / "elsewhere.db")
    assert_ok(said)
    [line] = [w for w in said.stderr.splitlines() if w.startswith("warning: ")]
    assert line.startswith(f"warning: {skeleton}: the shoulders face away from the sensor")
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        response = client.post("/teach", data={"csrf": csrf}, files=_files(session, skeleton="kitchen_take2.csv"),
                               follow_redirects=False)
        review = response.headers["location"]
    shown = f"warning: kitchen_take2.csv: {line.split(': ', 2)[2]}"
    with TestClient(create_app(config(db))) as client:
        sign_in(client)
        page = client.get(review).text
    assert html.unescape(re.search(r'<ul class="warning" role="status" id="warnings"><li>(.*?)</li></ul>', page)[1]) == shown

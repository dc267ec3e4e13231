"""Uploads waiting for accept, redo or skip (web/pending.py): a record's exact round trip, records that
are not one (garbage, hostile, too large, another upload's token) listed as unreadable and never used
as a path, the first answer winning (and one that raises leaving the upload waiting), the records of
uploads accepted, redone or skipped by a server killed before removing them (settle), and the orphan
folders a stopped server leaves (orphans, which only finds them)."""

from __future__ import annotations

import json
import os
import stat
import threading

import pytest
from audio_support import synthesize
from session_support import make_session
from starlette.testclient import TestClient

from assistlearn.errors import UsageError
from assistlearn.ingest.recognize import PocketSphinxRecognizer
from assistlearn.ingest.session import read_sessions
from assistlearn.labeling import DEFAULT_LEXICON, import_labeled
from assistlearn.repository import Repository
from assistlearn.repository.site import record_change
from assistlearn.web import create_app
from assistlearn.web.pending import ACCEPTED, DISCARDED, NotWaiting, PendingUpload, PendingUploads, orphans, settle
from web_support import build_repository, config, sign_in, upload_files

TOKEN = "AbCdEfGhIjKlMn_-"
OTHER = "zYxWvUtSrQpOnM-_"


@pytest.fixture
def store(tmp_path):
    return PendingUploads(tmp_path / "work" / "uploads", tmp_path / "work" / "recordings")


@pytest.fixture(scope="module")
def recognizer(tea) -> PocketSphinxRecognizer:
    """The recognizer an upload's recording gets by default (``ingest_audio``), built once: building
    its language model is most of the time of reading a recording (2-3 s), and it is the same model."""
    return PocketSphinxRecognizer(tea, DEFAULT_LEXICON.for_activity(tea))


def _upload(store, tea, name="web-0123456789ab", *, recognizer=None, token=TOKEN) -> PendingUpload:
    """A session ingested into ``recordings/name`` as the teach page does, its record kept; spoken
    (a recording, no transcript) when given the ``recognizer`` to hear it with."""
    spoken = recognizer is not None
    folder = make_session(store.recordings / name, id_=f"kettle-{name}", text=None if spoken else "Fill the kettle.")
    if spoken:
        synthesize("Now turn the kettle on.", folder / "talk.wav")
    [demo] = read_sessions(folder, tea, recognizer)
    upload = PendingUpload(token, folder, demo, "cara")
    store.save(upload)
    return upload


@pytest.mark.parametrize("spoken", [False, True], ids=["transcript", "recording"])
def test_a_record_reads_back_exactly_what_was_ingested(store, tea, recognizer, spoken):
    upload = _upload(store, tea, recognizer=recognizer if spoken else None)
    record = store.folder / f"{TOKEN}.json"
    assert stat.S_IMODE(record.stat().st_mode) == 0o600 and stat.S_IMODE(store.folder.stat().st_mode) == 0o700
    back = store.get(TOKEN)
    assert back == upload and back.folder == store.recordings / "web-0123456789ab"
    assert back.demo.to_dict() == upload.demo.to_dict()
    assert back.demo.joints.dtype == upload.demo.joints.dtype
    assert back.demo.joints.tobytes() == upload.demo.joints.tobytes()  # the same floats, bit for bit
    assert back.demo.utterances == upload.demo.utterances
    assert (back.demo.utterances[0].audio is not None) == spoken
    assert store.all() == ([back], [])


def _take(store, token):
    with store.take(token) as upload:
        return upload


def test_take_removes_the_record_and_a_second_take_finds_nothing(store, tea):
    upload = _upload(store, tea)
    assert _take(store, TOKEN) == upload and not (store.folder / f"{TOKEN}.json").exists()
    with pytest.raises(NotWaiting, match="no such recording waiting"):
        _take(store, TOKEN)
    assert store.all() == ([], []) and not any((store.folder / ".locks").iterdir())


def test_an_answer_that_raises_leaves_the_upload_waiting_and_one_meanwhile_is_refused(store, tea):
    upload = _upload(store, tea)
    record = (store.folder / f"{TOKEN}.json").read_bytes()
    meanwhile = []

    def another_request() -> None:
        try:
            meanwhile.append(_take(store, TOKEN))
        except NotWaiting as exc:
            meanwhile.append(str(exc))

    with pytest.raises(RuntimeError, match="a bug of ours"), store.take(TOKEN):
        thread = threading.Thread(target=another_request)
        thread.start()
        thread.join()
        raise RuntimeError("a bug of ours")
    assert len(meanwhile) == 1 and "being answered already" in meanwhile[0]
    assert (store.folder / f"{TOKEN}.json").read_bytes() == record and store.all() == ([upload], [])
    assert _take(store, TOKEN) == upload


def test_of_answers_at_once_exactly_one_takes_the_upload(store, tea):
    _upload(store, tea)
    start, outcomes = threading.Barrier(8), []

    def answer() -> None:
        start.wait()
        try:
            outcomes.append(_take(store, TOKEN).token)
        except UsageError:
            outcomes.append("refused")

    threads = [threading.Thread(target=answer) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(outcomes) == sorted([TOKEN] + ["refused"] * 7)


def _edit(key, value):
    return lambda data, folder: {**data, key: value}


def _edit_demo(key, value):
    return lambda data, folder: {**data, "demonstration": {**data["demonstration"], key: value}}


def _audio(path):
    def edit(data, folder):
        utterances = data["demonstration"]["utterances"]
        utterances[0] = {**utterances[0], "audio": path.format(folder=folder)}
        return data
    return edit


EDITS = {
    "parent folder": _edit("folder", "../x"),
    "absolute folder": _edit("folder", "/tmp/x"),
    "folder then parent": _edit("folder", "web-0123456789ab/../../x"),
    "another token": _edit("token", OTHER),
    "a number as token": _edit("token", 1234567890123456),
    "an extra field": _edit("path", "/etc"),
    "no account": _edit("account", ""),
    "not a time": _edit("uploaded", "yesterday"),
    "a time without zone": _edit("uploaded", "2024-05-01T10:00:00"),
    "not a demonstration": _edit("demonstration", []),
    "a non-finite angle": _edit_demo("joints", [[float("nan")] * 6]),
    "an unknown state": _edit_demo("scenario", {"step": "fill_kettle", "functioning": "dancing", "activity": "done"}),
    "a recording outside": _audio("/etc/passwd"),
    "a recording through the parent": _audio("{folder}/../web-aaaaaaaaaaaa/talk.wav"),
    "a relative recording": _audio("talk.wav"),
}


@pytest.mark.parametrize("kind", EDITS)
def test_a_record_that_is_not_one_is_unreadable_and_left_as_it_is(store, tea, recognizer, kind):
    upload = _upload(store, tea, recognizer=recognizer)
    record = store.folder / f"{TOKEN}.json"
    record.write_text(json.dumps(EDITS[kind](json.loads(record.read_text()), upload.folder)))
    _assert_unreadable(store, record)


def _assert_unreadable(store, record):
    before = record.read_bytes() if record.is_file() and not record.is_symlink() else None
    assert store.all() == ([], [record.name])
    assert store.get(record.stem) is None
    with pytest.raises(UsageError):
        _take(store, record.stem)
    assert os.path.lexists(record)
    if before is not None:
        assert record.read_bytes() == before


@pytest.mark.parametrize("data", [b"not json", b'{"token": "AbCdEfGhIjKlMn_-", "folder"', b"[]", b"null", b"",
                                  b"[" * 100_000 + b"]" * 100_000, b"\xff\xfe\x00\xd8 not text"],
                         ids=["text", "cut off", "a list", "null", "empty", "nested too deep", "not UTF-8"])
def test_garbage_is_unreadable(store, data):
    record = store.folder / f"{TOKEN}.json"
    record.write_bytes(data)
    _assert_unreadable(store, record)


def test_a_record_over_the_size_limit_is_not_read(store, tea, monkeypatch):
    _upload(store, tea)
    monkeypatch.setenv("ASSISTLEARN_MAX_FILE_MB", "0.001")  # 1 kB: less than any record holding frames
    _assert_unreadable(store, store.folder / f"{TOKEN}.json")


@pytest.mark.parametrize("kind", ["fifo", "device", "folder"])
def test_a_record_that_is_no_regular_file_is_never_opened_for_reading(store, kind):
    record = store.folder / f"{TOKEN}.json"
    {"fifo": lambda: os.mkfifo(record), "device": lambda: record.symlink_to("/dev/zero"),
     "folder": lambda: record.mkdir()}[kind]()
    _assert_unreadable(store, record)  # a FIFO without a writer, or /dev/zero, would hang the page


def test_a_record_name_that_is_no_token_is_unreadable_and_never_a_path(store, tea):
    upload = _upload(store, tea)
    (store.folder / "not-a-token.json").write_text(json.dumps(upload.to_dict()))
    assert store.all() == ([upload], ["not-a-token.json"])
    for token in ("not-a-token", "../uploads/" + TOKEN, ""):
        assert store.get(token) is None
        with pytest.raises(UsageError):
            _take(store, token)


def test_the_app_never_deletes_a_folder_a_record_names_as_a_path(tmp_path, tea):
    db = build_repository(tmp_path / "site")
    outside = tmp_path / "site" / "x"
    outside.mkdir()
    (outside / "keep.txt").write_text("not the app's")
    store = PendingUploads(tmp_path / "site" / "uploads", tmp_path / "site" / "recordings")
    upload = _upload(store, tea)
    data = {**upload.to_dict(), "folder": "../x"}
    (store.folder / f"{TOKEN}.json").write_text(json.dumps(data))
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        page = client.get("/teach").text
        assert 'id="unreadable"' in page and f"{TOKEN}.json" in page and 'id="waiting"' not in page
        assert client.get(f"/teach/{TOKEN}").status_code == 400
        for choice in ("skip", "redo", "accept"):
            response = client.post(f"/teach/{TOKEN}/{choice}", data={"csrf": csrf})
            assert response.status_code == 400 and "no such recording waiting" in response.text
    assert (outside / "keep.txt").read_text() == "not the app's" and upload.folder.is_dir()
    assert json.loads((store.folder / f"{TOKEN}.json").read_text()) == data


def test_accepting_twice_imports_once(tmp_path, tea):
    db = build_repository(tmp_path / "site")
    session = make_session(tmp_path / "recorded", id_="kettle-twice")
    files = upload_files(session)
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        review = client.post("/teach", data={"csrf": csrf}, files=files, follow_redirects=False).headers["location"]
        assert 'id="waiting"' in client.get("/teach").text
        first = client.post(f"{review}/accept", data={"csrf": csrf}, follow_redirects=False)
        second = client.post(f"{review}/accept", data={"csrf": csrf}, follow_redirects=False)
        assert first.headers["location"] == "/demos/kettle-twice"
        assert second.status_code == 400 and "no such recording waiting" in second.text
        assert 'id="waiting"' not in client.get("/teach").text
    with Repository(db) as repo:
        assert repo.get("kettle-twice").usable and repo.count(demonstrator="drecorded") == 1


def test_orphans_are_ingested_folders_nobody_waits_for_or_keeps(tmp_path, tea):
    recordings = tmp_path / "site" / "recordings"
    kept = recordings / "web-000000000004"
    db = build_repository(tmp_path / "site", audio=kept / "talk.wav")  # an utterance keeps its recording there
    store = PendingUploads(tmp_path / "site" / "uploads", recordings)
    _upload(store, tea, "web-000000000001")  # waiting
    for name in ("web-000000000002", "web-000000000003", "web-000000000004", "web-0000000000zz", "other"):
        (recordings / name).mkdir()
    (recordings / "web-000000000005").write_text("a file, not a folder")
    with Repository(db) as repo:
        record_change(repo, "cara", ACCEPTED, "kettle-3", {"recording": "web-000000000003"})
        assert orphans(store, repo) == ["web-000000000002"]
    with TestClient(create_app(config(db))) as client:
        sign_in(client)
        page = client.get("/teach").text
        assert 'id="orphans"' in page and "web-000000000002" in page and "web-000000000004" not in page
        (recordings / "web-000000000002").rmdir()  # as an admin would
        assert 'id="orphans"' not in client.get("/teach").text
    assert sorted(p.name for p in recordings.iterdir()) == [
        "other", "web-000000000001", "web-000000000003", "web-000000000004", "web-000000000005", "web-0000000000zz"]


def test_a_repository_recording_kept_deeper_in_a_folder_keeps_it(tmp_path):
    recordings = tmp_path / "site" / "recordings"
    db = build_repository(tmp_path / "site", audio=recordings / "web-00000000000a" / "audio" / "talk.wav")
    (recordings / "web-00000000000a" / "audio").mkdir(parents=True)
    (recordings / "web-00000000000b").mkdir()
    store = PendingUploads(tmp_path / "site" / "uploads", recordings)
    with Repository(db) as repo:
        assert orphans(store, repo) == ["web-00000000000b"]


def test_an_upload_whose_record_cannot_be_written_leaves_nothing(tmp_path, monkeypatch):
    db = build_repository(tmp_path / "site")
    session = make_session(tmp_path / "recorded", id_="kettle-unsaved")
    files = upload_files(session)

    def fail(self, upload):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(PendingUploads, "save", fail)
    with TestClient(create_app(config(db)), raise_server_exceptions=False) as client:
        csrf = sign_in(client)
        assert client.post("/teach", data={"csrf": csrf}, files=files).status_code == 500
    recordings = tmp_path / "site" / "recordings"
    assert not recordings.exists() or not any(recordings.iterdir())
    assert not any((tmp_path / "site" / "uploads").iterdir())


def test_a_record_of_an_upload_the_audit_log_says_was_accepted_is_removed_at_start(tmp_path, tea):
    db = build_repository(tmp_path / "site")
    store = PendingUploads(tmp_path / "site" / "uploads", tmp_path / "site" / "recordings")
    accepted = _upload(store, tea, "web-000000000001")
    waiting = _upload(store, tea, "web-000000000002", token=OTHER)
    with Repository(db) as repo:  # a server killed after the accept's commit, before removing its record
        import_labeled(repo, [accepted.demo], activity=tea)
        record_change(repo, "cara", ACCEPTED, accepted.demo.id, {"recording": accepted.folder.name})
    with TestClient(create_app(config(db))) as client:
        sign_in(client)
        page = client.get("/teach").text
        assert f'href="/teach/{OTHER}"' in page and f'href="/teach/{TOKEN}"' not in page and 'id="orphans"' not in page
    assert store.all() == ([waiting], []) and accepted.folder.is_dir()


THIRD = "Qq0123456789-_Zz"


@pytest.mark.parametrize("choice", ["redo", "skip"])
def test_a_record_of_an_upload_the_audit_log_says_was_redone_or_skipped_is_removed_at_start(tmp_path, tea, choice):
    db = build_repository(tmp_path / "site")
    store = PendingUploads(tmp_path / "site" / "uploads", tmp_path / "site" / "recordings")
    answered = _upload(store, tea, "web-000000000001")
    waiting = _upload(store, tea, "web-000000000002", token=OTHER)
    with Repository(db) as repo:  # a server killed after the redo's or skip's audit entry, before removing its record
        record_change(repo, "cara", DISCARDED[choice], answered.demo.id,
                      {"recording": answered.folder.name, "behavior": answered.demo.behavior})
    with TestClient(create_app(config(db))) as client:
        sign_in(client)
        page = client.get("/teach").text
        assert f'href="/teach/{OTHER}"' in page and f'href="/teach/{TOKEN}"' not in page and 'id="orphans"' not in page
        assert client.get(f"/teach/{TOKEN}").status_code == 400
    # its folder deleted, as the redo or skip would have; the upload still waiting is left as it was
    assert store.all() == ([waiting], []) and not answered.folder.exists() and waiting.folder.is_dir()
    with Repository(db) as repo:
        assert answered.demo.id not in {d.id for d in repo.demonstrations()}  # nothing imported


def test_settle_removes_only_answered_records_and_orphans_only_finds(tmp_path, tea):
    db = build_repository(tmp_path / "site")
    store = PendingUploads(tmp_path / "site" / "uploads", tmp_path / "site" / "recordings")
    accepted = _upload(store, tea, "web-000000000001")
    skipped = _upload(store, tea, "web-000000000002", token=OTHER)
    waiting = _upload(store, tea, "web-000000000003", token=THIRD)
    (store.recordings / "web-000000000004").mkdir()  # an orphan
    with Repository(db) as repo:
        import_labeled(repo, [accepted.demo], activity=tea)
        record_change(repo, "cara", ACCEPTED, accepted.demo.id, {"recording": accepted.folder.name})
        record_change(repo, "cara", DISCARDED["skip"], skipped.demo.id, {"recording": skipped.folder.name})
        before = sorted(p.name for p in store.folder.iterdir())
        assert orphans(store, repo) == ["web-000000000004"]
        assert sorted(p.name for p in store.folder.iterdir()) == before  # orphans() removed nothing
        assert len(store.all()[0]) == 3
        assert sorted(settle(store, repo)) == sorted([TOKEN, OTHER])
        assert store.all() == ([waiting], []) and accepted.folder.is_dir() and not skipped.folder.exists()
        assert settle(store, repo) == []  # nothing left to settle
        assert orphans(store, repo) == ["web-000000000004"]

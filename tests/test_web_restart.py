"""A server restart loses no study job and no upload waiting for an answer: `assistlearn serve` as a real
process, killed while a study runs or an upload waits, then started again; the finished job is listed with
its report, the killed one as interrupted, and the upload is listed and can be accepted."""

from __future__ import annotations

import json
import time

import httpx
from session_support import make_session
from starlette.testclient import TestClient

from assistlearn.ingest.session import read_session
from assistlearn.repository import Repository
from assistlearn.repository.site import audit_log
from assistlearn.web import create_app
from web_support import build_repository, config, serve_process, sign_in, upload_files

HX = {"HX-Request": "true"}
QUICK = {"users": "user1", "episodes": "20", "runs": "1", "demonstrators": "2"}


def _until(check, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not check():
        assert time.monotonic() < deadline, "not yet after the timeout"
        time.sleep(0.2)


def test_a_restart_keeps_the_study_jobs_and_shows_the_killed_one_interrupted(tmp_path):
    db = build_repository(tmp_path / "site")
    studies = tmp_path / "site" / "studies"
    with serve_process(db) as (url, server), httpx.Client(base_url=url, timeout=30, follow_redirects=True) as client:
        csrf = sign_in(client)
        finished = client.post("/study", data={**QUICK, "csrf": csrf}).url.path
        _until(lambda: 'id="done"' in client.get(finished, headers=HX).text)
        killed = client.post("/study", data={**QUICK, "episodes": "5000", "csrf": csrf}).url.path
        record = studies / f"{killed.rsplit('/', 1)[1]}.json"
        _until(lambda: record.exists())
        assert json.loads(record.read_text())["status"] == "running"
        server.kill()  # as a crash would: the job's thread dies with it
        server.wait(timeout=30)
    with serve_process(db) as (url, _), httpx.Client(base_url=url, timeout=30, follow_redirects=True) as client:
        sign_in(client)
        listed = client.get("/study").text
        for path, status in ((finished, "finished"), (killed, "interrupted")):
            assert f'<li data-status="{status}"><a href="{path}">' in listed
        report = client.get(f"{finished}/report")
        assert report.status_code == 200 and "<html" in report.text.lower()
        assert 'id="interrupted"' in client.get(killed).text
    assert json.loads(record.read_text())["status"] == "interrupted"


def test_a_job_record_that_cannot_be_read_is_named_and_left_as_it_is(tmp_path):
    db = build_repository(tmp_path / "site")
    bad = tmp_path / "site" / "studies" / "0123456789ab.json"
    bad.parent.mkdir()
    bad.write_text('{"id": "0123456789ab", "status": "running"')
    with TestClient(create_app(config(db))) as client:
        sign_in(client)
        page = client.get("/study").text
        assert "cannot be read" in page and "0123456789ab.json" in page
        assert client.get("/study/0123456789ab").status_code == 400
        assert client.get("/study/..%2F..%2Fbehaviors").status_code in (400, 404)
    assert bad.read_text() == '{"id": "0123456789ab", "status": "running"'


def test_a_restart_keeps_an_upload_waiting_and_accepting_it_then_imports_it(tmp_path, tea):
    db = build_repository(tmp_path / "site")
    session = make_session(tmp_path / "recorded", id_="kettle-restart")
    files = upload_files(session)
    with serve_process(db) as (url, server), httpx.Client(base_url=url, timeout=30) as client:
        csrf = sign_in(client)
        uploaded = client.post("/teach", data={"csrf": csrf}, files=files)
        assert uploaded.status_code == 303, uploaded.text
        review = uploaded.headers["location"]
        assert "kettle-restart" in client.get(review).text
        server.kill()  # before the caregiver answers
        server.wait(timeout=30)
    [record] = (tmp_path / "site" / "uploads").glob("*.json")
    [folder] = (tmp_path / "site" / "recordings").iterdir()
    with serve_process(db) as (url, _), httpx.Client(base_url=url, timeout=30) as client:
        csrf = sign_in(client)
        page = client.get("/teach").text
        assert f'<a href="{review}">kettle-restart</a>' in page and 'id="orphans"' not in page
        assert client.get(f"{review}/replay.gif").content[:6] == b"GIF89a"
        accepted = client.post(f"{review}/accept", data={"csrf": csrf})
        assert accepted.status_code == 303 and accepted.headers["location"] == "/demos/kettle-restart"
        assert 'id="waiting"' not in client.get("/teach").text
        assert client.post(f"{review}/skip", data={"csrf": csrf}).status_code == 400
    assert not record.exists() and folder.is_dir()
    expected = read_session(session, tea)
    with Repository(db) as repo:
        demo = repo.get("kettle-restart")
        [entry] = audit_log(repo, target="kettle-restart")
    assert demo.usable and demo.speech_label is not None and demo.movement_label is not None
    assert demo.text == expected.text and (demo.joints == expected.joints).all()
    assert entry.action == "teach.accept" and entry.detail["recording"] == folder.name

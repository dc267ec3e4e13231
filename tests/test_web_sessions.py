"""Signing out, made-up names, and the edges of the demonstrations pages (session 16's sweep of the web app)."""

from __future__ import annotations

import pytest
from starlette.testclient import TestClient

from assistlearn.web import create_app
from assistlearn.web.security import Throttle
from web_support import CAREGIVER, build_repository, config, sign_in, token


@pytest.fixture(scope="module")
def db(tmp_path_factory):
    return build_repository(tmp_path_factory.mktemp("web"))


@pytest.fixture
def client(db):
    with TestClient(create_app(config(db))) as c:
        yield c


def _first_demo(client) -> str:
    return client.get("/demos").text.split('href="/demos/')[1].split('"')[0]


def test_signing_out_ends_the_session_for_a_copy_of_its_cookie_too(client):
    csrf = sign_in(client)
    copy = dict(client.cookies)
    assert client.get("/demos", follow_redirects=False).status_code == 200
    assert client.post("/logout", data={"csrf": csrf}, follow_redirects=False).status_code == 303
    client.cookies.clear()
    client.cookies.update(copy)  # the cookie saved before signing out, on a shared computer
    page = client.get("/demos", follow_redirects=False)
    assert page.status_code == 303 and page.headers["location"] == "/login"
    sign_in(client)  # signing in again is a new session
    assert client.get("/demos", follow_redirects=False).status_code == 200


def test_a_name_no_account_can_have_is_refused_unkept_and_not_shown_again(client):
    csrf = token(client.get("/login").text)
    throttle = client.app.state.site.config.throttle
    for name in ("x" * 300, "tab\there", " padded"):
        page = client.post("/login", data={"name": name, "password": "whatever-1", "csrf": csrf})
        assert page.status_code == 401 and "Wrong name or password." in page.text
        assert name not in page.text and throttle.wait(name) == 0
    assert not throttle._failures


def test_the_throttle_waits_after_three_failures_and_forgets_made_up_names_past_its_size():
    throttle = Throttle(free=3, base=60.0, most=4)
    for _ in range(3):
        throttle.failed("cara")
    assert throttle.wait("cara") > 59  # the fourth attempt waits, as the docs say
    for i in range(10):
        throttle.failed(f"made-up-{i}")
    assert len(throttle._failures) <= 4 and throttle.wait("cara") > 59  # a pending wait is never forgotten


def test_a_page_number_past_any_repository_shows_an_empty_page_not_an_error(client):
    sign_in(client)
    for page in ("99999999999999999999", "9223372036854775807", "-1", "abc"):
        assert client.get(f"/demos?page={page}").status_code == 200, page


def test_a_label_correction_must_give_both_labels_and_change_something(client):
    csrf = sign_in(client)
    demo = _first_demo(client)
    missing = client.post(f"/demos/{demo}/labels", data={"csrf": csrf}, follow_redirects=False)
    assert missing.status_code == 400 and "gives both labels" in missing.text
    assert client.post(f"/demos/{demo}/labels", data={"csrf": csrf, "speech": "assertive", "movement": "high"},
                       follow_redirects=False).status_code in (303, 400)
    same = client.post(f"/demos/{demo}/labels", data={"csrf": csrf, "speech": "assertive", "movement": "high"},
                       follow_redirects=False)
    assert same.status_code == 400 and "nothing to correct" in same.text
    assert "assertive" in client.get(f"/demos/{demo}").text  # the refused forms cleared nothing


def test_an_unusable_reason_over_the_forms_limit_is_refused(client):
    csrf = sign_in(client)
    demo = _first_demo(client)
    page = client.post(f"/demos/{demo}/unusable", data={"csrf": csrf, "reason": "x" * 501}, follow_redirects=False)
    assert page.status_code == 400 and "at most 500 characters" in page.text


def test_an_error_page_names_no_folder_of_the_servers_disk(client):
    sign_in(client)
    work = client.app.state.site.work
    page = client.get("/demos/a%00b")
    assert page.status_code in (400, 404)
    assert str(work.resolve()) not in page.text and "\x00" not in page.text

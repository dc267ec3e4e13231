"""The web app refuses what it must: no session, no CSRF token, wrong passwords, foreign uploads, caregivers on
admin pages; and shows data as text (real repository, the real app through Starlette's test client)."""

from __future__ import annotations

import time
from datetime import datetime, timezone

import pytest
from starlette.testclient import TestClient

from assistlearn.repository import Repository
from assistlearn.repository.site import AccountRow, accounts, audit_log
from assistlearn.web import create_app
from assistlearn.web.app import routers
from assistlearn.web.security import Throttle, hash_password
from web_support import ADMIN, CAREGIVER, SCRIPT, build_repository, config, sign_in, token


@pytest.fixture(scope="module")
def db(tmp_path_factory):
    return build_repository(tmp_path_factory.mktemp("web"))


@pytest.fixture
def client(db):
    with TestClient(create_app(config(db))) as c:
        yield c


def _routes():
    for router in routers()[1:]:  # every router but the sign-in's
        for route in router.routes:
            for method in route.methods:
                yield method, route.path.replace("{demo_id}", "x").replace("{", "").replace("}", "")


def test_every_route_is_refused_without_a_session(client):
    routes = list(_routes())
    assert len(routes) > 10
    for method, path in routes:
        response = client.request(method, path, follow_redirects=False)
        if method == "GET":
            assert response.status_code == 303 and response.headers["location"] == "/login", (method, path)
        else:
            assert response.status_code == 401, (method, path)


def test_a_form_without_its_csrf_token_is_refused_and_changes_nothing(client, db):
    good = sign_in(client)
    demo = client.get("/demos").text.split('href="/demos/')[1].split('"')[0]
    for data in ({"speech": "assertive", "movement": "high"}, {"speech": "assertive", "movement": "high", "csrf": "x" + good}):
        response = client.post(f"/demos/{demo}/labels", data=data, follow_redirects=False)
        assert response.status_code == 403
    with Repository(db) as repo:
        assert not [e for e in audit_log(repo) if e.action == "labels.correct" and e.target == demo]
    assert client.post(f"/demos/{demo}/unusable", data={"reason": "blurred", "csrf": good},
                       follow_redirects=False).status_code == 303


def test_the_session_cookie_is_httponly_and_samesite_strict(client, db):
    page = client.get("/login")
    cookie = page.headers["set-cookie"].lower()
    assert "httponly" in cookie and "samesite=strict" in cookie and "secure" not in cookie
    with TestClient(create_app(config(db, host="0.0.0.0"))) as remote:
        assert "secure" in remote.get("/login").headers["set-cookie"].lower()


def test_a_wrong_password_is_refused_and_repeated_failures_slowed(client):
    page = client.get("/login")
    csrf = token(page.text)
    name, _, password = CAREGIVER
    statuses = [client.post("/login", data={"name": name, "password": "wrong-password", "csrf": csrf}).status_code
                for _ in range(3)]
    assert statuses == [401, 401, 401]
    # Past the free failures even the right password must wait.
    slowed = client.post("/login", data={"name": name, "password": password, "csrf": csrf})
    assert slowed.status_code == 429 and "try again in" in slowed.text
    assert client.get("/demos", follow_redirects=False).status_code == 303


def test_an_unknown_name_costs_the_same_hash(client):
    csrf = token(client.get("/login").text)
    times = {}
    for name in ("nobody-at-all", ADMIN[0]):
        start = time.perf_counter()
        assert client.post("/login", data={"name": name, "password": "not-it-at-all", "csrf": csrf}).status_code == 401
        times[name] = time.perf_counter() - start
    assert times["nobody-at-all"] > 0.3 * times[ADMIN[0]]


def test_an_utterance_with_a_script_tag_is_shown_as_text(client):
    sign_in(client)
    listing = client.get("/demos").text
    assert SCRIPT not in listing and "&lt;script&gt;alert(" in listing
    row = next(r for r in listing.split("<tr") if "&lt;script&gt;" in r)
    demo = row.split('href="/demos/')[1].split('"')[0]
    page = client.get(f"/demos/{demo}").text
    assert "<script>alert" not in page and "&lt;script&gt;alert(" in page
    assert "default-src 'self'" in client.get(f"/demos/{demo}").headers["content-security-policy"]


def test_a_caregiver_cannot_reach_admin_pages(client):
    csrf = sign_in(client, CAREGIVER)
    assert client.get("/admin/accounts").status_code == 403
    assert client.get("/admin/audit").status_code == 403
    response = client.post("/admin/accounts", data={"name": "mallory", "role": "admin", "password": "x" * 12,
                                                    "csrf": csrf})
    assert response.status_code == 403
    demo = client.get("/demos").text.split('href="/demos/')[1].split('"')[0]
    assert client.post(f"/demos/{demo}/delete", data={"csrf": csrf}).status_code == 403
    assert "Accounts" not in client.get("/demos").text.split("<main>")[0]


def test_an_admin_adds_an_account_and_it_is_audited(client, db):
    csrf = sign_in(client, ADMIN)
    assert client.post("/admin/accounts", data={"name": "dora", "role": "caregiver", "password": "dora-password",
                                                "csrf": csrf}, follow_redirects=False).status_code == 303
    assert "dora" in client.get("/admin/accounts").text
    audit = client.get("/admin/audit").text
    assert "account.add" in audit and "dora" in audit


def test_a_name_in_another_case_signs_in_as_its_account_and_shares_its_throttle(client):
    csrf = token(client.get("/login").text)
    signed = client.post("/login", data={"name": "CARA", "password": CAREGIVER[2], "csrf": csrf}, follow_redirects=False)
    assert signed.status_code == 303
    assert "cara (caregiver)" in client.get("/demos").text  # the account's own name, as stored
    client.post("/logout", data={"csrf": token(client.get("/demos").text)})
    csrf = token(client.get("/login").text)
    for name in ("Cara", "cArA", "CARA"):  # one name whatever its case: not three free failures each
        assert client.post("/login", data={"name": name, "password": "wrong-password", "csrf": csrf}).status_code == 401
    assert client.post("/login", data={"name": "cara", "password": CAREGIVER[2], "csrf": csrf}).status_code == 429
    client.app.state.site.config.throttle.succeeded("cara")


def test_an_admin_cannot_add_a_name_taken_in_another_case(client, db):
    csrf = sign_in(client, ADMIN)
    refused = client.post("/admin/accounts", data={"name": "Cara", "role": "admin", "password": "mallory-password",
                                                   "csrf": csrf})
    assert refused.status_code == 400 and "already an account &#39;cara&#39;" in refused.text
    with Repository(db) as repo:
        assert "Cara" not in [a.name for a in accounts(repo)]


def test_two_names_an_older_repository_holds_that_differ_only_by_case_still_sign_in(tmp_path):
    # Made before names were unique whatever their case: both kept, each signs in by its own name.
    db = build_repository(tmp_path)
    with Repository(db) as repo, repo._transaction("adding an account as an older version did") as s:
        s.add(AccountRow(name="CARA", role="admin", password_hash=hash_password("shouting-password"),
                         created=datetime.now(timezone.utc)))
    with TestClient(create_app(config(db))) as other:
        for name, password, shown in (("cara", CAREGIVER[2], "cara (caregiver)"), ("CARA", "shouting-password", "CARA (admin)")):
            csrf = token(other.get("/login").text)
            assert other.post("/login", data={"name": name, "password": password, "csrf": csrf},
                              follow_redirects=False).status_code == 303
            assert shown in other.get("/demos").text
            other.post("/logout", data={"csrf": token(other.get("/demos").text)})
        # Another case names neither of the two: refused as an unknown name is, not a server error.
        csrf = token(other.get("/login").text)
        refused = other.post("/login", data={"name": "Cara", "password": CAREGIVER[2], "csrf": csrf})
        assert refused.status_code == 401 and "Wrong name or password." in refused.text


# -- session 16's sweep of the web app: signing out, made-up names, the demonstrations pages' edges --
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

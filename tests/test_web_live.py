"""A live session by clicks, over a real repository and `assist`'s own loop: show, veto, states, the log,
the policy saved after every turn, and the resident's page with its plots after two sessions."""

from __future__ import annotations

import re
import threading
import time

import pytest
from starlette.testclient import TestClient

from assistlearn.activities import load_activity
from assistlearn.agents.stored import load_stored_agent
from assistlearn.repository import Repository
from assistlearn.repository.site import audit_log
from assistlearn.robot.session_log import read_log
from assistlearn.web import create_app
from assistlearn.web.session import VETO_REWARD
from web_support import ADMIN, build_repository, config, fill_repository, sign_in

HX = {"HX-Request": "true"}


@pytest.fixture
def db(tmp_path):
    return build_repository(tmp_path)


def _run(client, csrf: str, resident: str, *, veto_first: bool) -> tuple[str, str]:
    """Start a session and click it to the end of the activity; return its address and last panel."""
    started = client.post("/live", data={"resident": resident, "robot": "console", "learner": "pooled",
                                         "max_turns": "60", "csrf": csrf}, follow_redirects=False)
    assert started.status_code == 303, started.text
    url = started.headers["location"]
    headers = {**HX, "X-CSRF-Token": csrf}
    page = client.get(url, headers=HX).text
    vetoed = not veto_first
    for _ in range(60):
        if 'id="finished"' in page or 'id="failed"' in page:
            break
        assert 'data-phase="proposed"' in page, page
        if not vetoed:
            page = client.post(f"{url}/veto", headers=headers).text
            vetoed = True
            continue
        page = client.post(f"{url}/show", headers=headers).text
        assert 'data-phase="shown"' in page and 'data-state="focused completed"' in page
        page = client.post(f"{url}/state", data={"state": "focused completed"}, headers=headers).text
    assert 'id="finished"' in page and "the activity was completed" in page, page
    return url, page


def test_a_live_session_by_clicks_with_a_veto_saves_every_turn(db, tmp_path):
    tea = load_activity("tea-making")
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        url, page = _run(client, csrf, "Mrs <b>Rose</b>", veto_first=True)
        assert "vetoed" in page and "&lt;b&gt;Rose" in client.get("/residents").text
        # Ended, the session is out of the server's memory; its page is read back from its log.
        jobs = client.app.state.site.jobs
        deadline = time.monotonic() + 10
        while jobs and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not jobs
        again = client.get(url).text
        assert 'id="finished"' in again and "vetoed" in again and "&lt;b&gt;Rose" in again
        assert "has ended" in client.post(f"{url}/show", headers={**HX, "X-CSRF-Token": csrf}).text
    # One turn per step, and the veto before them; the policy counts every completed turn.
    with Repository(db) as repo:
        agent, info = load_stored_agent(repo, "Mrs <b>Rose</b>", tea.name)
        assert (info.turns, info.sessions) == (tea.n_steps + 1, 1)
        assert sum(e.action == "session.turn" for e in audit_log(repo)) == tea.n_steps
        veto = next(e for e in audit_log(repo) if e.action == "session.veto")
    assert veto.detail["reward"] == VETO_REWARD and veto.detail["state"] == veto.detail["response"]
    logs = list((tmp_path / "sessions").glob("*.jsonl"))
    record = read_log(logs[0])
    assert record["completed"] and record["turns"][0]["vetoed"] and not record["turns"][1].get("vetoed")
    assert record["turns"][0]["reward"] == VETO_REWARD
    # The vetoed try counts as a failed one for the learner, in the state it was proposed in.
    first = record["turns"][0]
    state = tea.encode(tea.step_ids.index(first["state"]["step"]), first["state"]["functioning"],
                       first["state"]["activity"])
    b = first["behavior"]
    action = tea.encode_action(tea.behavior_ids.index(b["behavior"]), b["speech"], b["movement"])
    assert agent.counts[state, action] >= 1 and agent.helped[state, action] == 0


def test_the_resident_page_after_two_sessions(db):
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        for _ in range(2):
            _run(client, csrf, "rose", veto_first=False)
        page = client.get("/residents/view?name=rose").text
        assert page.count("activity completed") == 2 and "The policy in words" in page
        assert re.search(r"helped \d+ of \d+ tries", page)
        plot = client.get("/residents/history.png?name=rose")
        assert plot.status_code == 200 and plot.content[:8] == b"\x89PNG\r\n\x1a\n"
        log = re.search(r'href="(/residents/log\?[^"]+)"', page).group(1).replace("&amp;", "&")
        assert client.get(log).json()["user"] == "rose"
        assert client.get("/residents/log?name=rose&file=../behaviors.db").status_code == 404


def test_a_live_session_runs_on_the_repository_serve_was_given(new_db, tmp_path):
    # Any repository, as `assist --db` takes it: a file elsewhere than the work folder, or PostgreSQL.
    db, work = fill_repository(new_db()), tmp_path / "work"
    tea = load_activity("tea-making")
    with TestClient(create_app(config(db, work=work))) as client:
        _run(client, sign_in(client), "rose", veto_first=False)
    with Repository(db) as repo:
        _, info = load_stored_agent(repo, "rose", tea.name)
        assert (info.turns, info.sessions) == (tea.n_steps, 1)
    assert not (work / "behaviors.db").exists() and len(list((work / "sessions").glob("rose-*.jsonl"))) == 1


def test_a_second_session_of_a_resident_is_refused_and_leaves_no_log(db, tmp_path):
    with TestClient(create_app(config(db))) as client:
        csrf = sign_in(client)
        form = {"resident": "ivy", "robot": "console", "learner": "pooled", "csrf": csrf}
        first = client.post("/live", data=form, follow_redirects=False).headers["location"]
        refused = client.post("/live", data=form)
        assert refused.status_code == 400 and "could not start" in refused.text and "in use" in refused.text
        assert len(list((tmp_path / "sessions").glob("ivy-*.jsonl"))) == 1
        client.post(f"{first}/stop", data={"csrf": csrf})
        assert 'id="finished"' in client.get(first).text


def _two_caregivers(client, resident: str):
    """A session started by cara, and ada signed in on another client of the same server: both pages
    at turn 1. The session's address, each one's htmx headers, and ada's client."""
    csrf = sign_in(client)
    started = client.post("/live", data={"resident": resident, "robot": "console", "learner": "pooled",
                                         "csrf": csrf}, follow_redirects=False)
    url = started.headers["location"]
    other = TestClient(client.app)
    other_csrf = sign_in(other, ADMIN)
    for each in (client, other):
        assert 'data-phase="proposed" data-turn="1"' in each.get(url, headers=HX).text
    return url, {**HX, "X-CSRF-Token": csrf}, other, {**HX, "X-CSRF-Token": other_csrf}


def _refused(response, words: str) -> str:
    """``response`` is the session's panel (409) as it is now, saying why the click was not used."""
    assert response.status_code == 409, response.text
    notice = re.search(r'<p class="error" role="alert" id="click-refused">([^<]*)</p>', response.text)
    assert notice and words in notice.group(1), response.text
    return notice.group(1)


def test_a_second_caregivers_click_for_a_turn_answered_already_is_told_and_not_used(db):
    with TestClient(create_app(config(db))) as client:
        url, mine, other, theirs = _two_caregivers(client, "iris")
        client.post(f"{url}/show", data={"turn": "1"}, headers=mine)
        client.post(f"{url}/state", data={"turn": "1", "state": "focused completed"}, headers=mine)
        # ada's page still shows turn 1's proposal: her veto would have shown turn 2's, which she never saw.
        for kind, data in (("veto", {"turn": "1"}), ("show", {"turn": "1"}),
                           ("state", {"turn": "1", "state": "apathetic idle"})):
            page = other.post(f"{url}/{kind}", data=data, headers=theirs)
            told = _refused(page, "turn 1 was answered already by cara")
            yours = {"veto": "Veto", "show": "Show it", "state": "the state apathetic idle"}[kind]
            assert f"your click ({yours}) was not used; the session is at turn 2, waiting for Show it or Veto" in told
            assert 'data-phase="proposed" data-turn="2"' in page.text  # the session as it is now
        assert "Show it)" in _refused(other.post(f"{url}/veto", data={"turn": "1"}, headers=theirs), "by cara")
        live = client.app.state.site.jobs[("live", url.rsplit("/", 1)[1])]
        assert (live.phase, live.proposal.turn, len(live.turns)) == ("proposed", 2, 1)
        assert not live.turns[0].get("vetoed") and live.turns[0]["response"]["functioning"] == "focused"
        # Her click for the turn her page now shows is taken.
        assert 'data-phase="shown"' in other.post(f"{url}/show", data={"turn": "2"}, headers=theirs).text
        client.post(f"{url}/stop", data={"csrf": mine["X-CSRF-Token"]})
    with Repository(db) as repo:
        assert [e.who for e in audit_log(repo, action="session.turn", target="iris")] == ["cara"]


def test_a_second_caregivers_click_while_the_first_is_handled_is_told_and_not_used(db):
    with TestClient(create_app(config(db))) as client:
        url, mine, other, theirs = _two_caregivers(client, "ivy")
        client.post(f"{url}/show", data={"turn": "1"}, headers=mine)
        live = client.app.state.site.jobs[("live", url.rsplit("/", 1)[1])]
        audit, saving, saved = live.on_turn, threading.Event(), threading.Event()

        def slow_turn(turn):  # the loop saving cara's turn (policy, log, audit entry) takes a while
            saving.set()
            saved.wait(30)
            audit(turn)

        live.on_turn = slow_turn
        first = threading.Thread(target=client.post, args=(f"{url}/state",),
                                 kwargs={"data": {"turn": "1", "state": "focused completed"}, "headers": mine})
        first.start()
        assert saving.wait(30)
        answers = []
        second = threading.Thread(target=lambda: answers.append(other.post(
            f"{url}/state", data={"turn": "1", "state": "apathetic idle"}, headers=theirs)))
        second.start()
        second.join(5)  # refused at once; before, it waited in the queue (and was dropped there)
        saved.set()
        first.join(30)
        second.join(30)
        told = _refused(answers[0], "turn 1 was answered already by cara (the state focused completed), which is being handled")
        assert told.endswith("your click (the state apathetic idle) was not used")
        assert len(live.turns) == 1 and live.turns[0]["response"]["functioning"] == "focused"
        assert 'data-phase="proposed" data-turn="2"' in client.get(url, headers=HX).text
        client.post(f"{url}/stop", data={"csrf": mine["X-CSRF-Token"]})

"""The web app in a real Chromium (Playwright) against a real server and a real SQLite repository:
sign in, filter and play, correct a label, upload a session with a ROS 2 bag and accept it, an accept the
repository refuses shown by the buttons to answer again, a live session by clicks with a veto,
the resident's plots after two sessions, a study job and its report."""

from __future__ import annotations

import time
from urllib.parse import urlsplit

import pytest
from session_support import make_session, zip_bag

from assistlearn.activities import load_activity
from assistlearn.agents.candidates import available_actions
from assistlearn.ingest.session import read_session
from assistlearn.labeling import import_labeled
from assistlearn.repository import Repository
from web_support import CAREGIVER, build_repository, chromium, config, running_server

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    folder = tmp_path_factory.mktemp("browser")
    db = build_repository(folder / "site")
    with running_server(config(db)) as url, chromium() as browser:
        context = browser.new_context(base_url=url)
        page = context.new_page()
        page.set_default_timeout(60_000)
        yield page, db, folder
        context.close()


def _until(page, script: str, timeout: float = 60.0) -> None:
    """Wait until ``script`` is true in the page (Playwright's wait_for_function evaluates strings,
    which the app's Content-Security-Policy forbids, rightly)."""
    deadline = time.monotonic() + timeout
    while not page.evaluate(f"() => Boolean({script})"):
        assert time.monotonic() < deadline, f"still false after {timeout} s: {script}"
        time.sleep(0.1)


def _loaded(page, selector: str) -> None:
    _until(page, f"document.querySelector({selector!r}) && document.querySelector({selector!r}).complete "
                 f"&& document.querySelector({selector!r}).naturalWidth > 0")


def _sign_in(page) -> None:
    page.goto("/demos")
    if "/login" in page.url:
        page.fill("input[name=name]", CAREGIVER[0])
        page.fill("input[name=password]", CAREGIVER[2])
        page.click("form[action='/login'] button")
        page.wait_for_url("**/demos")


def test_sign_in_filter_and_play(site):
    page, db, _ = site
    page.goto("/demos")
    assert "/login" in page.url  # every page but the sign-in needs an account
    _sign_in(page)
    with Repository(db) as repo:
        behavior = repo.behaviors()[0]
        wanted = repo.count(behavior=behavior, usable=True)
    page.select_option("select[name=usable]", "yes")
    page.select_option("select[name=behavior]", behavior)  # htmx replaces the rows
    _until(page, f"document.querySelector('#count').textContent.startsWith('{wanted} demonstration')")
    assert f"behavior={behavior}" in page.url
    page.click("#rows tbody tr:first-child a")
    page.wait_for_selector("#replay")
    _loaded(page, "#replay")
    played = page.evaluate("""async () => { const a = document.querySelector('#speech'); await a.play();
        await new Promise(r => setTimeout(r, 300)); return [a.duration, a.currentTime, a.paused]; }""")
    assert played[0] > 0.3 and played[1] > 0 and not played[2]


def test_correct_a_label_and_the_next_training_uses_it(site):
    page, db, _ = site
    _sign_in(page)
    tea = load_activity("tea-making")
    with Repository(db) as repo:
        demo = next(d for d in repo.demonstrations(usable=True, labeled=True) if d.speech_label.value == "assertive")
    page.goto(f"/demos/{demo.id}")
    page.select_option("#labels select[name=speech]", "suggestive")
    page.click("text=Correct the labels")
    page.wait_for_selector(f"text=corrected the labels from assertive/{demo.movement_label.value}")
    with Repository(db) as repo:
        assert repo.get(demo.id).speech_label.value == "suggestive"
        labeled = repo.labeled_behaviors()
    spec = available_actions(tea, labeled)
    assert spec[tea.encode_action(tea.behavior_ids.index(demo.behavior), "suggestive", demo.movement_label)]


def test_upload_a_session_with_a_zipped_ros2_bag_and_accept_it(site):
    page, db, folder = site
    _sign_in(page)
    session = make_session(folder / "recorded", id_="browser-kettle")
    page.goto("/teach")
    page.set_input_files("input[name=scenario]", str(session / "scenario.yaml"))
    page.set_input_files("input[name=skeleton]", str(zip_bag(folder / "recording.zip")))  # the bag's folder, zipped
    page.set_input_files("input[name=transcript]", str(session / "transcript.txt"))
    page.click("text=Upload and replay")
    _loaded(page, "#replay")
    page.click("#accept")
    page.wait_for_url("**/demos/browser-kettle")
    with Repository(db) as repo:
        demo = repo.get("browser-kettle")
    assert demo.speech_label is not None and demo.usable and len(demo.joints) > 30


def test_a_refused_accept_is_shown_by_the_buttons_and_the_upload_can_be_skipped(site):
    page, db, folder = site
    _sign_in(page)
    session = make_session(folder / "taken", id_="browser-taken")
    page.goto("/teach")
    for field, name in (("scenario", "scenario.yaml"), ("skeleton", "skeleton.csv"), ("transcript", "transcript.txt")):
        page.set_input_files(f"input[name={field}]", str(session / name))
    page.click("text=Upload and replay")
    page.wait_for_selector("#accept")
    review = urlsplit(page.url).path
    with Repository(db) as repo:  # a demonstration of that id imported meanwhile (`ingest session`)
        tea = load_activity("tea-making")
        import_labeled(repo, [read_session(session, tea)], activity=tea)
    page.click("#accept")
    error = page.wait_for_selector("#answer-error")
    assert "browser-taken was not accepted and still waits" in error.inner_text()
    assert "id is already in the repository" in error.inner_text()
    assert urlsplit(page.url).path == f"{review}/accept" and page.is_visible("#redo") and page.is_visible("#skip")
    below, buttons = error.bounding_box(), page.query_selector(".buttons").bounding_box()
    assert 0 <= buttons["y"] - (below["y"] + below["height"]) < 50  # just above the buttons
    page.click("#skip")
    page.wait_for_selector("text=browser-taken: skipped.")
    assert f'href="{review}"' not in page.content()  # no longer waiting


def _first_gesture_only(route) -> None:
    # Each turn's gesture is an animation the sim robot renders (seconds of CPU): the first
    # turn's is drawn and checked, the others are not asked of the small test machine.
    if route.request.url.endswith("turn=1"):
        route.continue_()
    else:
        route.abort()


def _session_by_clicks(page, resident: str, *, veto: bool) -> None:
    page.route("**/choice.gif?turn=*", _first_gesture_only)
    page.goto(f"/live?resident={resident}")
    page.select_option("select[name=robot]", "console")
    page.click("text=Start the session")
    vetoed = not veto
    for _ in range(40):
        page.wait_for_selector("#proposal[data-phase=proposed], #finished, #failed")
        if page.query_selector("#finished, #failed"):
            break
        turn = page.get_attribute("#proposal", "data-turn")
        if turn == "1":
            _loaded(page, "#proposal img")
        if not vetoed:
            page.click("#veto")
            vetoed = True
        else:
            page.click("#show")
            page.click("button[data-state='focused completed']")
        page.wait_for_selector(f"#proposal:not([data-turn='{turn}']), #finished, #failed")
    assert page.query_selector("#finished"), page.content()
    page.unroute("**/choice.gif?turn=*")


def test_a_live_session_by_clicks_with_a_veto(site):
    page, db, _ = site
    _sign_in(page)
    _session_by_clicks(page, "rose", veto=True)
    assert "the activity was completed" in page.inner_text("#finished")
    assert "vetoed" in page.inner_text("#turns")


def test_a_click_another_page_answered_first_is_told_on_the_page(site):
    page, _, _ = site
    _sign_in(page)
    other = page.context.new_page()  # a second tab (or a colleague's computer) on the same session
    try:
        for each in (page, other):
            each.route("**/choice.gif?turn=*", lambda route: route.abort())
        page.goto("/live?resident=una")
        page.select_option("select[name=robot]", "console")
        page.click("text=Start the session")
        page.wait_for_selector("#proposal[data-phase=proposed][data-turn='1']")
        other.goto(page.url)
        other.wait_for_selector("#proposal[data-phase=proposed][data-turn='1']")
        page.click("#show")
        page.wait_for_selector("#proposal[data-phase=shown]")
        other.click("#veto")  # its page still asks Show it or Veto
        told = other.wait_for_selector("#click-refused").inner_text()
        assert "turn 1 was answered already by cara (Show it)" in told and "your click (Veto) was not used" in told
        assert other.get_attribute("#proposal", "data-phase") == "shown"  # the panel as the session is now
        page.click("#stop")
        page.wait_for_selector("#finished")
    finally:
        other.close()
        page.unroute("**/choice.gif?turn=*")


def test_the_resident_page_plots_after_two_sessions(site):
    page, _, _ = site
    _sign_in(page)
    _session_by_clicks(page, "rose", veto=False)
    page.goto("/residents/view?name=rose")
    _loaded(page, "#history")
    assert page.inner_text("body").count("activity completed") == 2
    assert page.query_selector("#policy")


def test_a_study_job_and_its_report(site):
    page, _, _ = site
    _sign_in(page)
    page.goto("/study")
    for name, value in (("users", "user1"), ("episodes", "20"), ("runs", "1"), ("demonstrators", "3")):
        page.fill(f"#study input[name={name}]", value)
    page.click("text=Start the study")
    page.wait_for_selector("#bar")
    page.wait_for_selector("#report", timeout=240_000)
    job = page.url
    page.click("#report")
    _until(page, "[...document.images].length > 3 && [...document.images].every(i => i.complete && i.naturalWidth > 0)")
    assert page.request.get(f"{job}/figures/..%2Fresults.json").status == 404

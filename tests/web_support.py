"""What the web app's tests share: a small real repository with two accounts, the app, signing in."""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import socket
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

from assistlearn.activities import load_activity
from assistlearn.demonstrations.study import StudyConfig, simulate_study
from assistlearn.labeling import import_labeled
from assistlearn.repository import Repository
from assistlearn.web import WebConfig
from assistlearn.web.security import Throttle, create_account

ADMIN = ("ada", "admin", "ada-password-1")
CAREGIVER = ("cara", "caregiver", "cara-password-1")
SCRIPT = "<script>alert('x')</script> Fill the kettle"


_BUILT: dict[int, bytes] = {}
"""The bytes of a repository :func:`build_repository` filled without ``audio``, by number of demonstrators."""


def build_repository(folder: Path, n_demonstrators: int = 3, audio: Path | None = None) -> Path:
    """``folder/behaviors.db`` filled by :func:`fill_repository`.

    Without ``audio`` the file is a copy of the one this process filled first (an SQLite file names
    no path of its own; the simulated study is seeded): filling one takes a second, and the web
    tests ask for dozens."""
    folder.mkdir(parents=True, exist_ok=True)
    db = folder / "behaviors.db"
    if audio is not None:
        return fill_repository(db, n_demonstrators, audio)
    if n_demonstrators not in _BUILT:
        fill_repository(db, n_demonstrators)
        _BUILT[n_demonstrators] = db.read_bytes()
        return db
    fd = os.open(db, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)  # private, as the repository makes it
    with os.fdopen(fd, "wb") as file:
        file.write(_BUILT[n_demonstrators])
    return db


def fill_repository(db, n_demonstrators: int = 3, audio: Path | None = None):
    """The repository ``db`` (a file or a URL) with the simulated study of ``n_demonstrators``
    caregivers, labeled, and an admin and a caregiver account; one utterance holds a ``<script>``
    tag (and ``audio``, if given, as its recording). Returns ``db``."""
    tea = load_activity("tea-making")
    demos = simulate_study(tea, StudyConfig(n_demonstrators=n_demonstrators, seed=0))
    i = next(i for i, d in enumerate(demos) if d.utterances and d.usable)
    u = demos[i].utterances[0]
    u = replace(u, text=SCRIPT, audio=None if audio is None else str(audio))
    demos[i] = replace(demos[i], utterances=(u, *demos[i].utterances[1:]))
    with Repository(db) as repo:
        import_labeled(repo, demos, activity=tea, source="simulated study")
        for name, role, password in (ADMIN, CAREGIVER):
            create_account(repo, name, role, password, who="test")
    return db


SESSION_FILES = (("scenario", "scenario.yaml"), ("skeleton", "skeleton.csv"), ("transcript", "transcript.txt"))
"""The Teach form's fields and the files of a session folder (``session_support.make_session``) they send."""


def upload_files(folder: Path) -> dict[str, tuple[str, bytes]]:
    """The session ``folder``'s files as the Teach page's form sends them, by field."""
    return {field: (name, (folder / name).read_bytes()) for field, name in SESSION_FILES}


def config(db: Path, **options) -> WebConfig:
    """Settings for a test: sign-in waits short enough to test, long enough to see."""
    options.setdefault("throttle", Throttle(free=3, base=60.0))
    return WebConfig(db=str(db), **options)


def token(html: str) -> str:
    """The CSRF token in a page's form."""
    return re.search(r'name="csrf" value="([^"]+)"', html).group(1)


def sign_in(client, account=CAREGIVER) -> str:
    """Sign ``client`` in; return the new session's CSRF token."""
    page = client.get("/login")
    response = client.post("/login", data={"name": account[0], "password": account[2], "csrf": token(page.text)},
                           follow_redirects=False)
    assert response.status_code == 303, response.text
    return token(client.get("/demos").text)


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@contextlib.contextmanager
def serve_process(db: Path, *options: str):
    """``assistlearn serve --db DB`` as a real process on a free loopback port; yields (its base URL,
    the process) once it answers. The test may kill it; it is stopped at the end if it still runs."""
    import httpx

    port = _free_port()
    command = [str(Path(sys.executable).with_name("assistlearn")), "serve", "--db", str(db), "--port", str(port),
               *options]
    env = {k: v for k, v in os.environ.items() if not k.startswith("ASSISTLEARN_")}
    server = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                httpx.get(f"{url}/login", timeout=2)
                break
            except httpx.TransportError:
                if time.monotonic() > deadline or server.poll() is not None:
                    raise RuntimeError("the web app's server did not start") from None
                time.sleep(0.1)
        yield url, server
    finally:
        if server.poll() is None:
            server.terminate()
            server.wait(timeout=30)


@contextlib.contextmanager
def running_server(web_config: WebConfig):
    """The app served by a real uvicorn on a free loopback port, in a thread; yields its base URL."""
    import uvicorn

    from assistlearn.web import create_app

    port = _free_port()
    server = uvicorn.Server(uvicorn.Config(create_app(web_config), host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not server.started:
        if time.monotonic() > deadline or not thread.is_alive():
            raise RuntimeError("the web app's server did not start")
        time.sleep(0.05)
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(timeout=30)


@contextlib.contextmanager
def chromium():
    """Debian's chromium driven by Playwright (never Playwright's own browser download)."""
    from playwright.sync_api import sync_playwright

    executable = shutil.which("chromium")
    if executable is None:
        raise RuntimeError("chromium is not installed: `make system-deps` installs it")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=executable,
                                    args=["--no-sandbox", "--autoplay-policy=no-user-gesture-required"])
        try:
            yield browser
        finally:
            browser.close()

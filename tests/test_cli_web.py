"""`assistlearn accounts add` and `assistlearn serve` as real processes: passwords from the environment,
standard input or twice at the prompt; one-line errors; a server that answers and listens on the loopback."""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx

from assistlearn.repository import Repository
from assistlearn.repository.site import accounts, audit_log
from assistlearn.web.security import verify

COMMAND = [str(Path(sys.executable).with_name("assistlearn"))]


def _run(*args, input: str | None = None, **env) -> subprocess.CompletedProcess:
    environment = {k: v for k, v in os.environ.items() if not k.startswith("ASSISTLEARN_")}
    return subprocess.run([*COMMAND, *map(str, args)], input=input, capture_output=True, text=True, timeout=120,
                          env={**environment, **env})


def test_accounts_add_from_the_environment_stdin_and_the_prompt(tmp_path):
    db = tmp_path / "behaviors.db"
    assert _run("accounts", "add", "ada", "--role", "admin", "--db", db, ASSISTLEARN_PASSWORD="ada-password").returncode == 0
    done = _run("accounts", "add", "cara", "--role", "caregiver", "--db", db, "--password-stdin", input="cara-password\n")
    assert done.returncode == 0 and "added caregiver account cara" in done.stdout
    # Asked twice: two different answers are asked again.
    typed = _run("accounts", "add", "dora", "--role", "caregiver", "--db", db,
                 input="dora-password\nsomething-else\ndora-password\ndora-password\n")
    assert typed.returncode == 0, typed.stderr
    with Repository(db) as repo:
        assert [(a.name, a.role) for a in accounts(repo)] == [("ada", "admin"), ("cara", "caregiver"), ("dora", "caregiver")]
        assert verify(repo, "dora", "dora-password") and not verify(repo, "dora", "something-else")
        assert {e.action for e in audit_log(repo)} == {"account.add"}
        # Only a hash is stored.
        stored = repo._engine.connect().exec_driver_sql("SELECT password_hash FROM accounts").scalars().all()
    assert all(h.startswith("$argon2id$") and "password" not in h for h in stored)


def test_accounts_add_errors_are_one_line(tmp_path):
    db = tmp_path / "behaviors.db"
    _run("accounts", "add", "ada", "--role", "admin", "--db", db, ASSISTLEARN_PASSWORD="ada-password")
    for args, env, words in (
        (("ada", "--role", "admin"), {"ASSISTLEARN_PASSWORD": "ada-password"}, "already an account 'ada'"),
        (("bob", "--role", "nurse"), {"ASSISTLEARN_PASSWORD": "bob-password"}, "unknown role 'nurse'"),
        (("bob", "--role", "admin"), {"ASSISTLEARN_PASSWORD": "short"}, "at least 8 characters"),
    ):
        done = _run("accounts", "add", *args, "--db", db, **env)
        assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
        assert len(done.stderr.strip().splitlines()) == 1 and words in done.stderr
    for role, password in (("nurse", "bob-password"), ("admin", "short")):  # told before a repository is made for it
        done = _run("accounts", "add", "bob", "--role", role, "--db", tmp_path / "new.db", ASSISTLEARN_PASSWORD=password)
        assert done.returncode == 2 and not (tmp_path / "new.db").exists(), done.stderr


def test_serve_answers_on_the_loopback(tmp_path):
    db = tmp_path / "behaviors.db"
    Repository(db).close()
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    args = ("serve", "--db", str(db), "--port", str(port))
    server = subprocess.Popen([*COMMAND, *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                page = httpx.get(f"http://127.0.0.1:{port}/demos", follow_redirects=False, timeout=2)
                break
            except httpx.TransportError:
                assert time.monotonic() < deadline and server.poll() is None, "the server did not start"
                time.sleep(0.2)
        assert page.status_code == 303 and page.headers["location"] == "/login"
        login = httpx.get(f"http://127.0.0.1:{port}/login", timeout=5)
        assert re.search(r'name="csrf" value="[^"]+"', login.text) and "secure" not in login.headers["set-cookie"]
    finally:
        server.terminate()
        server.wait(timeout=30)

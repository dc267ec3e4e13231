"""`assistlearn accounts add` and `assistlearn serve`: passwords from the environment or standard input
(in-process, ``cli_support.run``), or twice at the prompt of a terminal of its own; one-line errors, the
one for no terminal at all from a process without one; a server (a real process) that answers and
listens on the loopback."""

from __future__ import annotations

import os
import pty
import re
import select
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx

from cli_support import run

from assistlearn.repository import Repository
from assistlearn.repository.site import accounts, audit_log
from assistlearn.web.security import verify

COMMAND = [str(Path(sys.executable).with_name("assistlearn"))]


def _run(*args, input: str | None = None, **env):
    """``assistlearn ARGS`` in-process, with no password in the environment unless ``env`` gives one."""
    return run(*args, input=input, env={"ASSISTLEARN_PASSWORD": None, **env})


def _on_a_terminal(args, answers: list[str]) -> tuple[int, str]:
    """Run the command on a pseudo-terminal of its own (its controlling terminal, where getpass asks),
    typing each answer after each ``password`` prompt; (exit status, what the terminal showed)."""
    pid, fd = pty.fork()
    if pid == 0:  # the child: the command, with the pty as its terminal
        environment = {k: v for k, v in os.environ.items() if not k.startswith("ASSISTLEARN_")}
        os.execve(COMMAND[0], [*COMMAND, *map(str, args)], environment)
    shown, deadline = b"", time.monotonic() + 120
    while True:
        ready, _, _ = select.select([fd], [], [], max(deadline - time.monotonic(), 0))
        assert ready, shown  # the command waits for nothing we did not type
        try:
            chunk = os.read(fd, 1024)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        shown += chunk
        # click shows "password:" itself, then getpass turns the echo off (dropping what was typed) and
        # shows the last " ": answered after that, the answer is neither lost nor echoed.
        if answers and shown.endswith(b": "):
            os.write(fd, answers.pop(0).encode() + b"\n")
    return os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]), shown.decode(errors="replace")


def test_accounts_add_from_the_environment_stdin_and_the_prompt(tmp_path):
    db = tmp_path / "behaviors.db"
    Repository(db).close()  # `repo upgrade` or the study made it
    assert _run("accounts", "add", "ada", "--role", "admin", "--db", db, ASSISTLEARN_PASSWORD="ada-password").exit_code == 0
    done = _run("accounts", "add", "cara", "--role", "caregiver", "--db", db, "--password-stdin", input="cara-password\n")
    assert done.exit_code == 0 and "added caregiver account cara" in done.stdout
    # Asked twice on the terminal: two different answers are asked again.
    status, shown = _on_a_terminal(("accounts", "add", "dora", "--role", "caregiver", "--db", db),
                                   ["dora-password", "something-else", "dora-password", "dora-password"])
    assert status == 0 and "added caregiver account dora" in shown, shown
    assert "dora-password" not in shown  # not echoed
    with Repository(db) as repo:
        assert [(a.name, a.role) for a in accounts(repo)] == [("ada", "admin"), ("cara", "caregiver"), ("dora", "caregiver")]
        assert verify(repo, "dora", "dora-password") and not verify(repo, "dora", "something-else")
        assert {e.action for e in audit_log(repo)} == {"account.add"}
        # Only a hash is stored.
        stored = repo._engine.connect().exec_driver_sql("SELECT password_hash FROM accounts").scalars().all()
    assert all(h.startswith("$argon2id$") and "password" not in h for h in stored)


def test_accounts_add_errors_are_one_line(tmp_path):
    db = tmp_path / "behaviors.db"
    Repository(db).close()
    _run("accounts", "add", "ada", "--role", "admin", "--db", db, ASSISTLEARN_PASSWORD="ada-password")
    for args, env, words in (
        (("ada", "--role", "admin"), {"ASSISTLEARN_PASSWORD": "ada-password"}, "already an account 'ada'"),
        (("bob", "--role", "nurse"), {"ASSISTLEARN_PASSWORD": "bob-password"}, "unknown role 'nurse'"),
        (("bob", "--role", "admin"), {"ASSISTLEARN_PASSWORD": "short"}, "at least 8 characters"),
    ):
        done = _run("accounts", "add", *args, "--db", db, **env)
        assert done.exit_code == 2 and "Traceback" not in done.stderr, done.stderr
        assert len(done.stderr.strip().splitlines()) == 1 and words in done.stderr
    for role, password in (("nurse", "bob-password"), ("admin", "short"), ("admin", "bob-password")):
        done = _run("accounts", "add", "bob", "--role", role, "--db", tmp_path / "new.db", ASSISTLEARN_PASSWORD=password)
        assert done.exit_code == 2 and not (tmp_path / "new.db").exists(), done.stderr
    # A mistyped repository is told, with how to make one, and none is made.
    assert "no such repository (`assistlearn repo upgrade --db" in done.stderr
    # No password given and no terminal to ask it on (a script, a service): one line naming both ways.
    done = subprocess.run([*COMMAND, "accounts", "add", "bob", "--role", "admin", "--db", str(db)], input="",
                          capture_output=True, text=True, timeout=120, start_new_session=True,
                          env={k: v for k, v in os.environ.items() if not k.startswith("ASSISTLEARN_")})
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert "--password-stdin or ASSISTLEARN_PASSWORD" in done.stderr and "Warning" not in done.stderr


def test_accounts_add_refuses_a_name_taken_in_another_case(tmp_path):
    db = tmp_path / "behaviors.db"
    Repository(db).close()
    _run("accounts", "add", "ada", "--role", "admin", "--db", db, ASSISTLEARN_PASSWORD="ada-password")
    for name in ("ADA", "Ada"):
        # Refused before the password is asked: no terminal, no password given, and still this error.
        done = _run("accounts", "add", name, "--role", "caregiver", "--db", db)
        assert done.exit_code == 2 and "Traceback" not in done.stderr, done.stderr
        assert len(done.stderr.strip().splitlines()) == 1 and "already an account 'ada'" in done.stderr, done.stderr
        assert "whatever their case" in done.stderr
    with Repository(db) as repo:
        assert [a.name for a in accounts(repo)] == ["ada"] and len(audit_log(repo)) == 1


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


def test_serve_refuses_a_missing_repository_and_warns_of_one_nobody_can_sign_in_to(tmp_path, monkeypatch):
    import assistlearn.web
    from cli_support import assert_user_error, run

    monkeypatch.setattr(assistlearn.web, "serve", lambda config: None)  # what `serve` says before it serves
    missing = tmp_path / "behavoirs.db"
    assert_user_error(run("serve", "--db", missing), missing, "no such repository", "repo upgrade")
    assert not missing.exists()
    db = tmp_path / "behaviors.db"
    Repository(db).close()
    started = run("serve", "--db", db)
    assert started.exit_code == 0 and "warning: no account can sign in yet" in started.stderr, started.output
    assert _run("accounts", "add", "ada", "--role", "admin", "--db", db, ASSISTLEARN_PASSWORD="ada-password").exit_code == 0
    assert "warning" not in run("serve", "--db", db).stderr

"""A real PostgreSQL server of the tests' own: initdb and pg_ctl in a temporary folder, on a free port.

Debian's ``postgresql`` package (``make system-deps`` installs it) puts the server's
programs in ``/usr/lib/postgresql/VERSION/bin``. ``initdb`` refuses to run as root,
and CI runs as root: then the server runs as Debian's unprivileged ``postgres``
account (``runuser -u postgres --``) in a folder it owns. Connections go over TCP
to 127.0.0.1 with a password (scram-sha-256), as a site's robots would connect,
so a wrong password is refused as it would be there.
"""

from __future__ import annotations

import glob
import os
import pwd
import shutil
import socket
import subprocess
import tempfile
from pathlib import Path

import psycopg

USER, PASSWORD = "assistlearn", "robots-at-the-site"


def _bin_folder() -> Path:
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/pg_ctl"), key=lambda p: int(Path(p).parts[-3]))
    if found:
        return Path(found[-1]).parent
    on_path = shutil.which("pg_ctl")
    if on_path is None:
        raise RuntimeError("PostgreSQL's server is not installed: `make system-deps` installs Debian's postgresql")
    return Path(on_path).resolve().parent


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class PostgresServer:
    """One PostgreSQL server in a temporary folder; :meth:`url` names a database on it."""

    def __init__(self) -> None:
        self.bin = _bin_folder()
        self.folder = Path(tempfile.mkdtemp(prefix="assistlearn-pg-"))
        self.data = self.folder / "data"
        self.port = _free_port()
        self._as_postgres = os.geteuid() == 0
        self._databases = 0
        if self._as_postgres:  # the server's account owns its folder
            account = pwd.getpwnam("postgres")
            os.chown(self.folder, account.pw_uid, account.pw_gid)
        (self.folder / "pw").write_text(PASSWORD)
        if self._as_postgres:
            os.chown(self.folder / "pw", account.pw_uid, account.pw_gid)
        self._run("initdb", "-D", str(self.data), "-U", USER, f"--pwfile={self.folder / 'pw'}",
                  "--auth-host=scram-sha-256", "--auth-local=trust", "-E", "UTF8", "--no-sync")
        self.start()

    def _run(self, program: str, *args: str) -> None:
        argv = [str(self.bin / program), *args]
        if self._as_postgres:
            argv = ["runuser", "-u", "postgres", "--", *argv]
        result = subprocess.run(argv, capture_output=True, text=True, timeout=120)
        if result.returncode != 0:
            raise RuntimeError(f"{program} failed: {result.stdout}{result.stderr}")

    def start(self) -> None:
        """Start (or start again) the server and wait until it accepts connections."""
        # fsync off: the tests kill clients and the server, never the machine, and what a commit
        # wrote is in the system's cache. Commits stay synchronous: a server killed right after
        # saying "committed" must still have it.
        options = (f"-p {self.port} -c listen_addresses=127.0.0.1 -k {self.folder} -c fsync=off "
                   "-c full_page_writes=off -c max_connections=200")
        self._run("pg_ctl", "start", "-D", str(self.data), "-w", "-t", "60", "-l", str(self.folder / "log"),
                  "-o", options)

    def stop(self, mode: str = "fast") -> None:
        """Stop the server (``immediate``: as if it crashed)."""
        self._run("pg_ctl", "stop", "-D", str(self.data), "-w", "-m", mode)

    def restart(self) -> None:
        """Stop the server at once, as a crash would, and start it again."""
        self.stop("immediate")
        self.start()

    def url(self, database: str, password: str = PASSWORD) -> str:
        """The SQLAlchemy URL of ``database`` on this server."""
        return f"postgresql+psycopg://{USER}:{password}@127.0.0.1:{self.port}/{database}"

    def new_database(self) -> str:
        """Create an empty database; return its URL."""
        self._databases += 1
        name = f"t{self._databases}"
        with psycopg.connect(host="127.0.0.1", port=self.port, user=USER, password=PASSWORD, dbname="postgres",
                             autocommit=True) as conn:
            conn.execute(f"CREATE DATABASE {name}")
        return self.url(name)

    def close(self) -> None:
        try:
            self.stop("immediate")
        except RuntimeError:
            pass  # already down (a test stopped it)
        shutil.rmtree(self.folder, ignore_errors=True)

"""Commands of the web app: serve, accounts add."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Optional

import typer

from ..errors import UsageError
from ._common import app, console, db_option, print_warning, user_errors

accounts_app = typer.Typer(no_args_is_help=True, help="Accounts of the web app (`assistlearn serve`).")
app.add_typer(accounts_app, name="accounts")
PASSWORD_VARIABLE = "ASSISTLEARN_PASSWORD"


@app.command()
@user_errors
def serve(
    db: str = db_option(),
    host: str = typer.Option("127.0.0.1", help="Address to listen on; 0.0.0.0 for the care home's network "
                             "(cookies are then sent over HTTPS only: put a TLS proxy in front)."),
    port: int = typer.Option(8000, min=1, max=65535, help="Port to listen on."),
    activity: str = typer.Option("tea-making", help="Bundled activity name or activity YAML file."),
    work: Optional[Path] = typer.Option(None, help="Folder for live sessions, study jobs and media; "
                                        "default: the repository's folder."),
    upload_limit: int = typer.Option(50, min=1, max=2000, help="Largest upload, in MB."),
) -> None:
    """The caregivers' web app over the repository: teach, review, residents, live sessions, the study."""
    from ..repository import Repository
    from ..repository.site import accounts
    from ..web import WebConfig, serve as run

    with Repository(db, create=False) as repo:  # a mistyped path is told, not served as a new empty repository
        location, nobody = repo.location, not accounts(repo)
    console.print(f"assistlearn web app on http://{host}:{port}/ over {location} (Ctrl-C stops it)",
                  highlight=False)
    if nobody:
        print_warning(f"no account can sign in yet: add one with `assistlearn accounts add NAME --role admin "
                      f"--db {location}`")
    run(WebConfig(db=db, work=work, activity=activity, host=host, port=port, upload_limit=upload_limit * 1_000_000))


@accounts_app.command("add")
@user_errors
def accounts_add(
    name: str = typer.Argument(..., help="The account's name, used to sign in."),
    role: str = typer.Option(..., help="caregiver (teach, review, run sessions) or admin (also accounts and deleting data)."),
    db: str = db_option(),
    password_stdin: bool = typer.Option(False, "--password-stdin", help="Read the password from standard input "
                                        f"(else {PASSWORD_VARIABLE}, else it is asked twice)."),
) -> None:
    """Add an account to the web app; the password is stored as an argon2id hash only."""
    from ..repository import Repository
    from ..repository.site import add_account, check_name, check_new_name, check_role
    from ..web.security import hash_password

    check_name(name)
    check_role(role)
    with Repository(db, create=False) as repo:  # a mistyped path is told before the password is asked
        check_new_name(repo, name)  # and a name taken (in any case), too
        if password_stdin:
            password = sys.stdin.readline().rstrip("\r\n")
        elif os.environ.get(PASSWORD_VARIABLE):
            password = os.environ[PASSWORD_VARIABLE]
        elif _has_terminal():
            password = typer.prompt("password", hide_input=True, confirmation_prompt=True)
        else:
            raise UsageError(f"no terminal to ask the password on: give it with --password-stdin or {PASSWORD_VARIABLE}")
        password_hash = hash_password(password)
        account = add_account(repo, name, role, password_hash, who=f"command line ({os.environ.get('USER', 'unknown')})")
    console.print(f"added {account.role} account {account.name} to {repo.location}", highlight=False)


def _has_terminal() -> bool:
    # Where the prompt asks (getpass reads the controlling terminal, not standard input).
    try:
        open("/dev/tty", "rb").close()
    except OSError:
        return False
    return True

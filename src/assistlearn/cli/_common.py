"""The app, its sub-apps, consoles, the user-error wrapper (and its twin for a mistyped command
line, at the app's root) and progress bars."""

from __future__ import annotations

import contextlib
import errno
import functools
import logging
import math
import os
import sys
import traceback
from difflib import get_close_matches
from pathlib import Path
from typing import NoReturn

import typer
from typer.core import TyperGroup
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, ProgressColumn, TextColumn, TimeElapsedColumn
from rich.table import Column
from rich.text import Text

from .._environment import DB_VARIABLE
from .._text import printable
from ..errors import AssistlearnError


# Markup off: file names, ids and texts from the user's data are printed as they are
# (a '[/]' in a record must neither vanish nor crash the error message).
class _Console(Console):
    """A console that writes the control characters of a text (an ANSI escape in a recorded
    utterance, a file name) as escapes: data from files never drives the terminal."""

    def print(self, *objects, **kwargs) -> None:
        super().print(*(printable(o, keep="\n\t") if isinstance(o, str) else o for o in objects), **kwargs)


console = _Console(markup=False)
err = _Console(stderr=True, markup=False)


def print_error(message: str) -> None:
    """``error: message`` as one line on stderr (``message`` as it is: a '[/]' in it is no markup)."""
    err.print(f"[bold red]error:[/] {escape(message)}", markup=True, highlight=False, soft_wrap=True)


def print_warning(message: object) -> None:
    """``warning: message`` as one line on stderr, never wrapped (the file and field it names stay whole)."""
    err.print(f"warning: {message}", highlight=False, soft_wrap=True)


# click's UsageError, the base of every mistake in a command line. typer (0.26 on) vendors click in a
# private module, so it is reached through typer's public BadParameter, one of its subclasses.
_UsageError = next(c for c in typer.BadParameter.__mro__ if c.__name__ == "UsageError")


def _suggestions(option: str, possibilities: list[str]) -> list[str]:
    """The options close to a mistyped one, compared without their dashes: with them, difflib counts the
    shared '--' as a match, and '--nosuch' came out close to '--out'."""
    names = {p.lstrip("-"): p for p in possibilities}
    return [names[n] for n in get_close_matches(option.lstrip("-"), names)]


def usage_line(exc) -> str:
    """A click usage error as one line: click's message (a bad value's after the option it is for,
    ``--compliance: ...``), then where the command's help is (unless click left the error without its
    command, as for an option given no value: a guess could name the wrong one)."""
    ctx = exc.ctx
    param = getattr(exc, "param", None)
    if isinstance(exc, typer.BadParameter) and param is not None and type(exc).__name__ != "MissingParameter":
        name = param.human_readable_name if param.param_type_name == "argument" else " / ".join(param.opts)
        message = f"{name}: {exc.message}"
    else:
        if getattr(exc, "possibilities", None):  # NoSuchOption
            exc.possibilities = _suggestions(exc.option_name, exc.possibilities)
        message = exc.format_message()
    message = " ".join(message.split()).rstrip(".")  # a choice's "Choose from:\n\t..." on the line too
    if ctx is not None and ctx.command.get_help_option(ctx) is not None:
        message += f" (see '{ctx.command_path} {ctx.help_option_names[0]}')"
    return message


@contextlib.contextmanager
def _usage_errors_in_one_line():
    try:
        yield
    except _UsageError as exc:
        if type(exc).__name__ == "NoArgsIsHelpError":  # a group run bare: its help, as typer prints it
            raise
        print_error(usage_line(exc))
        raise typer.Exit(2) from None


class _App(TyperGroup):
    """The ``assistlearn`` group: a mistake in the command line of any command (a bad option value, an
    unknown option or command, a missing or extra argument) is one ``error:`` line and exit status 2,
    as a user error is, instead of click's usage, hint and boxed message. Every subcommand's line is
    parsed inside the root's ``make_context`` or ``invoke``, whether from the console script or from
    typer's ``CliRunner``, so the two catch them all. ``--help`` is untouched."""

    def make_context(self, *args, **kwargs):
        with _usage_errors_in_one_line():
            return super().make_context(*args, **kwargs)

    def invoke(self, ctx):
        with _usage_errors_in_one_line():
            return super().invoke(ctx)


SQLALCHEMY_LOGGER = "sqlalchemy"
"""SQLAlchemy reports what it catches through its own loggers. With none configured, Python's
logging prints an error record and its traceback to stderr (its last resort): a Ctrl-C during a
query made SQLAlchemy log "Error closing cursor" with a traceback, though the interrupt itself
was then handled and summarised. The exception that matters propagates either way; its log is
not for the person at the console."""
logging.getLogger(SQLALCHEMY_LOGGER).addHandler(logging.NullHandler())


app = typer.Typer(
    cls=_App,
    add_completion=False,
    no_args_is_help=True,
    help="Learn assistive robot behaviors from caregiver demonstrations and personalize them to one user. "
    "Start with `assistlearn study`.",
)
demos_app = typer.Typer(no_args_is_help=True, help="Demonstration files: simulate, check.")
repo_app = typer.Typer(no_args_is_help=True, help="The behavior repository: import, export, list, upgrade.")
ingest_app = typer.Typer(no_args_is_help=True, help="Recordings to demonstrations: skeleton tracks, audio, video, "
                         "recorded sessions.")
users_app = typer.Typer(no_args_is_help=True, help="Simulated users: generate populations of user profiles.")


def _print_version(value: bool) -> None:
    if value:
        from .. import __version__

        typer.echo(f"assistlearn {__version__}")
        raise typer.Exit()


@app.callback()
def _options(
    version: bool = typer.Option(False, "--version", callback=_print_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    """Options of `assistlearn` itself (its help is the app's)."""


app.add_typer(demos_app, name="demos")
app.add_typer(ingest_app, name="ingest")
app.add_typer(repo_app, name="repo")
app.add_typer(users_app, name="users")


MAX_SEED = 2**32 - 1
"""The largest seed an option takes (seeds are non-negative)."""


def _number_parser(min: float | None, max: float | None, above: float | None):
    low = f"({above:g}" if above is not None else f"[{min:g}" if min is not None else "(-inf"
    high = f"{max:g}]" if max is not None else "inf)"

    def parse(value) -> float:
        # Every check here, not in typer's min/max: a nan failed those with "should be less than or
        # equal to 1" (every comparison with nan is false). Now nan, inf, 2 and 'x' read the same.
        try:
            number = float(value)
        except (TypeError, ValueError):
            number = math.nan
        if not (math.isfinite(number) and (min is None or number >= min) and (max is None or number <= max)
                and (above is None or number > above)):
            raise typer.BadParameter(f"{value} is not a number in {low}, {high}")
        return number

    return parse


def _distinct(values):
    """A repeated option's values, refused if one is given twice (it would be run, and counted, twice)."""
    for i, value in enumerate(values or ()):
        if value in values[:i]:
            raise typer.BadParameter(f"{value:g} given twice")
    return values


def number_option(default, *names: str, min: float | None = None, max: float | None = None,
                  above: float | None = None, help: str):
    """A float option (or a repeated one, each value once): finite, within ``[min, max]`` and more
    than ``above`` (a compliance of 0 is no user), checked as it is parsed. ``min`` and ``max`` are
    given to typer too, for the range its help shows (typer does not check a value a parser reads),
    unless there is an ``above``, which typer cannot show: such a range belongs in ``help``."""
    shown = {"min": min, "max": max} if above is None else {}
    return typer.Option(default, *names, **shown, parser=_number_parser(min, max, above), help=help,
                        callback=_distinct if isinstance(default, list) else None)


DEFAULT_DB = "behaviors.db"
"""Where every command's repository is when neither ``--db`` nor ``ASSISTLEARN_DB`` says."""


DB_HELP = "Repository: an SQLite file or a SQLAlchemy database URL (a postgresql+psycopg URL for PostgreSQL)."
"""No word of it may be wider than the narrowest help column at 80 columns (``assist``'s, 19
characters): rich cuts a longer word with an ellipsis (a whole URL example did)."""


def db_option(default: str | None = DEFAULT_DB, help: str = DB_HELP, *aliases: str):
    """The ``--db`` option every command takes: ``ASSISTLEARN_DB`` if set, else ``default``
    (:data:`DEFAULT_DB`; a command with a working folder defaults to the folder's ``behaviors.db``)."""
    return typer.Option(default, "--db", *aliases, envvar=DB_VARIABLE, show_envvar=True, help=help)


def one_of(what: str, choices):
    """A typer callback refusing a value not among ``choices()``, as the option is parsed, so the
    option is named: ``--learner: unknown learner 'x' (choose from ...)``. ``choices`` is called
    then, so the module that knows them is imported only when the option is used."""

    def check(value):
        if value is not None and value not in (names := tuple(choices())):
            raise typer.BadParameter(f"unknown {what} {value!r} (choose from {', '.join(names)})")
        return value

    return check


def learners(limit: bool = False):
    """The learners ``--learner`` takes (with the information limit's ``limit``, where a run may be told
    the user's preference structure)."""
    from ..agents.names import LEARNER_NAMES

    return (*LEARNER_NAMES, "limit") if limit else LEARNER_NAMES


def robot_backends():
    """The robot backends ``--robot`` takes."""
    from ..robot.backends import BACKENDS

    return tuple(BACKENDS)


def seed_option(help: str):
    """A seed option: an integer in ``[0, MAX_SEED]``, checked as it is parsed."""
    return typer.Option(0, min=0, max=MAX_SEED, help=help)


USER_ERRORS = (AssistlearnError, FileNotFoundError, IsADirectoryError, NotADirectoryError, PermissionError)
"""What a user can cause: the project's named errors, and an input path that is missing or
unreadable. Anything else is a bug in assistlearn and keeps its traceback."""

PLACE_ERRNOS = frozenset({errno.EROFS, errno.ENOSPC, errno.EDQUOT, errno.ENAMETOOLONG, errno.ELOOP, errno.EXDEV})
"""Operating-system errors of the place a user chose, not of assistlearn: a read-only file system,
a full disk or quota, a name too long, a link loop, a move across file systems."""

BUG_REPORT = (
    "this is a bug in assistlearn, not a mistake in your input: please report it to the maintainers "
    "(the project's issue tracker) with the command you ran and the traceback above"
)


INTERRUPTED = 130
"""The exit status after Ctrl-C: 128 + SIGINT, as a shell reports a command the signal stopped."""


def _user_message(exc: BaseException) -> str:
    """A user error's line; an operating system's error as ``PATH: what is wrong`` (not Python's
    ``[Errno 20] Not a directory: 'PATH'``)."""
    if isinstance(exc, OSError) and exc.filename is not None and exc.strerror:
        return f"{exc.filename}: {exc.strerror[0].lower()}{exc.strerror[1:]}"
    return str(exc)


def user_errors(func):
    """Turn user errors into one line on stderr and exit status 2; a bug into its traceback,
    a line saying it is one, and exit status 1."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except (*USER_ERRORS, OSError) as exc:
            if os.environ.get("ASSISTLEARN_DEBUG"):
                raise
            if not (isinstance(exc, USER_ERRORS) or exc.errno in PLACE_ERRNOS):
                _report_bug()
            print_error(_user_message(exc))
            raise typer.Exit(2) from None
        except KeyboardInterrupt:
            err.print("interrupted")
            raise typer.Exit(INTERRUPTED) from None
        except (typer.Exit, typer.Abort, typer.TyperException):
            raise  # typer's own: a usage error or an exit a command asked for
        except Exception:
            if os.environ.get("ASSISTLEARN_DEBUG"):
                raise
            _report_bug()

    return wrapper


def _report_bug() -> NoReturn:
    """The traceback of the exception being handled, a line saying it is a bug, exit status 1."""
    traceback.print_exc(file=sys.stderr)
    err.print(BUG_REPORT, highlight=False, soft_wrap=True)
    raise typer.Exit(1) from None


class _Bars:
    """The pipeline's progress as one live bar: each stage replaces the last, which is kept as a
    line saying how long it took (so the bar never shrinks to make room for earlier stages)."""

    def __init__(self, progress: Progress) -> None:
        self.progress = progress
        self.task = None

    def _finish(self) -> None:
        if self.task is not None:
            t = self.progress.tasks[self.task]
            self.progress.update(self.task, visible=False)
            if not self.progress.disable:
                self.progress.console.print(f"{t.description}: done in {t.elapsed or 0:.0f} s", highlight=False,
                                            soft_wrap=True)
            self.task = None

    def stage(self, description: str, total: int | None = None) -> None:
        self._finish()
        self.task = self.progress.add_task(description, total=total)

    def advance(self, n: int = 1) -> None:
        if self.task is not None:
            self.progress.advance(self.task, n)

    def close(self) -> None:
        self._finish()


class _Count(ProgressColumn):
    """``done/total``, or nothing for a stage of unknown length (its bar pulses, its time runs)."""

    def render(self, task) -> Text:
        return Text(f"{task.completed:.0f}/{task.total:.0f}" if task.total is not None else "", style="progress.download")


def _bars(console: Console | None = None) -> Progress:
    """Progress bars on stderr (or ``console``) that fit 80 columns: the description is cut (with an
    ellipsis) before the bar, the count or the time is."""
    return Progress(
        TextColumn("{task.description}", table_column=Column(no_wrap=True, overflow="ellipsis", max_width=40)),
        BarColumn(bar_width=16), _Count(table_column=Column(no_wrap=True, min_width=11, justify="right")),
        TimeElapsedColumn(table_column=Column(no_wrap=True, min_width=7)),
        console=console or err, transient=False,
        disable=not (console or err).is_terminal and not os.environ.get("ASSISTLEARN_PROGRESS"),
    )


def robot_output(robot: str, stem: Path, out: Path | None = None) -> dict:
    """A robot backend's output option (:func:`~assistlearn.robot.backends.output_options`)."""
    from ..robot.backends import output_options  # imported when a command needs it: a fast --help

    return output_options(robot, stem, out)

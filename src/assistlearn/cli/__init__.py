"""The ``assistlearn`` command: thin commands over the library.

Each command parses its options, calls one library function and prints. Errors a
user can cause (bad files, unknown names, a corrupt database, a mistyped option or
command) print one line and exit with status 2; set ``ASSISTLEARN_DEBUG=1`` for the
traceback.
"""

from __future__ import annotations

from . import compare, data, robot, study, users, web  # noqa: F401  (registering the commands)
from ._common import app, console, err, user_errors

__all__ = ["app", "console", "err", "main", "user_errors"]


def main() -> None:
    """Console entry point."""
    app(prog_name="assistlearn")


if __name__ == "__main__":
    main()


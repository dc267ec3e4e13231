"""Environment variables that stand for an option of every command, named once: the command line
reads them, and a message may refer to one (this module imports nothing, so the CLI starts light)."""

DB_VARIABLE = "ASSISTLEARN_DB"
"""Names the repository of every command (``--db``'s default); a message refers to it instead of
writing out a URL whose password it hides."""

"""Alembic's scripts for the repository's schema: ``env.py``, the template and ``versions/``.

Package data, read by :mod:`assistlearn.repository.migrating` through Alembic's
``script_location = assistlearn.repository:migrations``; nothing here is imported
by the package itself. docs/repository.md says how to add a table.
"""

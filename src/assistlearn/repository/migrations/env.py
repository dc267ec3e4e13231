"""Alembic's environment: run the revisions on the connection that assistlearn hands over.

assistlearn never runs Alembic from an ``alembic.ini``: :mod:`assistlearn.repository.migrating`
builds the configuration and puts its open connection in ``config.attributes``, so
the revisions run in that connection's transaction (one transaction for the whole
upgrade on PostgreSQL, whose DDL is transactional).
"""

from alembic import context

from assistlearn.repository.models import Base

connection = context.config.attributes["connection"]
# Batch mode: SQLite cannot ALTER most of a table, so Alembic copies it instead.
context.configure(connection=connection, target_metadata=Base.metadata, render_as_batch=True)
with context.begin_transaction():
    context.run_migrations()

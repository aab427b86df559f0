"""Alembic environment: migrations run on the connection the library hands over (never a URL from a file)."""

from alembic import context

from curation.storage.tables import metadata

connection = context.config.attributes["connection"]
context.configure(connection=connection, target_metadata=metadata, render_as_batch=True)
with context.begin_transaction():
    context.run_migrations()

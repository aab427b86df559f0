"""The only place that speaks SQL. Everything goes through SQLAlchemy so PostgreSQL works as well as SQLite."""

from curation.storage.database import Database

__all__ = ["Database"]

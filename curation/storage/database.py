"""The database handle: engine set-up, read and write transactions, schema migrations."""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from alembic import command
from alembic.config import Config as AlembicConfig
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import Connection, Engine, create_engine, event
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.exc import OperationalError, SQLAlchemyError

from curation.errors import CurationError, SchemaVersionError

MIGRATIONS_DIR = Path(__file__).resolve().parent.parent / "migrations"
_WRITE_FLAG = "maction_write"


def _alembic_config(connection: Connection) -> AlembicConfig:
    cfg = AlembicConfig()
    cfg.set_main_option("script_location", str(MIGRATIONS_DIR))
    cfg.attributes["connection"] = connection
    return cfg


def _configure_sqlite(engine: Engine, busy_timeout_ms: int) -> None:
    """WAL, a busy timeout, foreign keys, and ``BEGIN IMMEDIATE`` for writers.

    pysqlite's own transaction handling is switched off so SQLAlchemy's ``begin`` decides; a write
    transaction takes the write lock at its start, so two writers never deadlock on a lock upgrade.
    """

    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_connection: sqlite3.Connection, _record: Any) -> None:
        dbapi_connection.isolation_level = None
        cursor = dbapi_connection.cursor()
        cursor.execute(f"PRAGMA busy_timeout = {int(busy_timeout_ms)}")
        cursor.execute("PRAGMA journal_mode = WAL")
        cursor.execute("PRAGMA synchronous = NORMAL")
        cursor.execute("PRAGMA foreign_keys = ON")
        cursor.close()

    @event.listens_for(engine, "begin")
    def _on_begin(connection: Connection) -> None:
        write = connection.info.get(_WRITE_FLAG, False)
        connection.exec_driver_sql("BEGIN IMMEDIATE" if write else "BEGIN")


class Database:
    """Owns the engine. ``read()`` and ``write()`` give a connection inside one transaction."""

    def __init__(self, url: str, *, busy_timeout_ms: int = 30000) -> None:
        self.url = url
        self.is_sqlite = url.startswith("sqlite")
        kwargs: dict[str, Any] = {}
        if self.is_sqlite:
            kwargs["connect_args"] = {"timeout": busy_timeout_ms / 1000, "check_same_thread": False}
        else:
            kwargs["pool_pre_ping"] = True
        try:
            self.engine = create_engine(url, **kwargs)
        except (SQLAlchemyError, ImportError, ValueError) as e:
            raise CurationError(f"cannot use database URL {self.safe_url}: {e}") from e
        if self.is_sqlite:
            _configure_sqlite(self.engine, busy_timeout_ms)

    @property
    def safe_url(self) -> str:
        """The URL with any password masked, for messages."""
        from sqlalchemy.engine import make_url

        try:
            return make_url(self.url).render_as_string(hide_password=True)
        except Exception:
            return "<unparseable URL>"

    @contextmanager
    def read(self) -> Iterator[Connection]:
        with self.engine.connect() as connection, connection.begin():
            yield connection

    @contextmanager
    def write(self) -> Iterator[Connection]:
        """A transaction that holds the write lock from its first statement (SQLite ``BEGIN IMMEDIATE``)."""
        with self.engine.connect() as connection:
            connection.info[_WRITE_FLAG] = True
            try:
                with connection.begin():
                    yield connection
            finally:
                connection.info.pop(_WRITE_FLAG, None)

    # ------------------------------------------------------------------------------------------ schema
    def head_revision(self) -> str | None:
        return ScriptDirectory(str(MIGRATIONS_DIR)).get_current_head()

    def current_revision(self) -> str | None:
        with self.engine.connect() as connection:
            return MigrationContext.configure(connection).get_current_revision()

    def migrate(self) -> bool:
        """Bring the schema to the newest revision. Returns True when anything was applied."""
        try:
            current = self.current_revision()
            head = self.head_revision()
            known = {rev.revision for rev in ScriptDirectory(str(MIGRATIONS_DIR)).walk_revisions()}
            if current is not None and current not in known:
                raise SchemaVersionError(
                    f"the database schema ({current}) is newer than this version of maction understands; "
                    "upgrade maction-curation"
                )
            if current == head:
                return False
            with self.write() as connection:
                command.upgrade(_alembic_config(connection), "head")
            return True
        except OperationalError as e:
            raise CurationError(f"cannot open database {self.safe_url}: {e.orig}") from e

    def dispose(self) -> None:
        self.engine.dispose()


def upsert(conn: Connection, table: Any, values: dict[str, Any], keys: list[str], update_cols: list[str]) -> None:
    """INSERT … ON CONFLICT DO UPDATE for SQLite and PostgreSQL."""
    dialect = conn.dialect.name
    module: Any = postgresql if dialect == "postgresql" else sqlite
    stmt = module.insert(table).values(**values)
    stmt = stmt.on_conflict_do_update(index_elements=keys, set_={c: stmt.excluded[c] for c in update_cols})
    conn.execute(stmt)

"""User rows: names, roles and password hashes."""

from __future__ import annotations

from datetime import UTC, datetime

from sqlalchemy import Connection, insert, select, update

from curation.storage.tables import users
from schemas.annotation import Role, User


def _roles_text(roles: frozenset[Role]) -> str:
    return ",".join(sorted(r.value for r in roles))


def _row_to_user(row) -> User:  # type: ignore[no-untyped-def]
    roles = frozenset(Role(r) for r in row.roles.split(",") if r) if row.active else frozenset()
    return User(name=row.name, roles=roles, has_password=bool(row.password_hash) and row.active)


def get_user(conn: Connection, name: str) -> User | None:
    row = conn.execute(select(users).where(users.c.name == name)).first()
    return _row_to_user(row) if row else None


def get_password_hash(conn: Connection, name: str) -> str | None:
    row = conn.execute(select(users.c.password_hash, users.c.active).where(users.c.name == name)).first()
    return row.password_hash if row and row.active else None


def list_users(conn: Connection) -> list[User]:
    rows = conn.execute(select(users).where(users.c.active.is_(True)).order_by(users.c.name))
    return [_row_to_user(r) for r in rows]


def user_exists(conn: Connection, name: str) -> bool:
    return conn.execute(select(users.c.name).where(users.c.name == name)).first() is not None


def insert_user(conn: Connection, name: str, roles: frozenset[Role], password_hash: str | None) -> None:
    conn.execute(
        insert(users).values(
            name=name,
            roles=_roles_text(roles),
            password_hash=password_hash,
            active=True,
            created_at=datetime.now(UTC),
        )
    )


def update_user(
    conn: Connection,
    name: str,
    *,
    roles: frozenset[Role] | None = None,
    password_hash: str | None = None,
    active: bool | None = None,
) -> None:
    values: dict[str, object] = {}
    if roles is not None:
        values["roles"] = _roles_text(roles)
    if password_hash is not None:
        values["password_hash"] = password_hash
    if active is not None:
        values["active"] = active
        if not active:
            values["password_hash"] = None
    if values:
        conn.execute(update(users).where(users.c.name == name).values(**values))

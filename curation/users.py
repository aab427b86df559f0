"""User management: annotators, adjudicators and maintainers, with hashed passwords."""

from __future__ import annotations

import re
from collections.abc import Iterable

from curation.errors import UserError
from curation.passwords import hash_password, verify_password
from curation.project import Project
from curation.storage import users as user_rows
from schemas.annotation import Role, User

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.@-]{0,63}$")


def _check_name(name: str) -> str:
    if not _NAME.match(name):
        raise UserError(
            f"invalid user name {name!r}: use 1-64 letters, digits, '_', '.', '@' or '-', "
            "starting with a letter or digit"
        )
    return name


def parse_roles(roles: Iterable[str | Role]) -> frozenset[Role]:
    parsed = set()
    for role in roles:
        for part in str(getattr(role, "value", role)).split(","):
            part = part.strip()
            if not part:
                continue
            try:
                parsed.add(Role(part))
            except ValueError as e:
                valid = ", ".join(r.value for r in Role)
                raise UserError(f"unknown role {part!r} (valid: {valid})") from e
    if not parsed:
        raise UserError("a user needs at least one role")
    return frozenset(parsed)


def add_user(project: Project, name: str, roles: Iterable[str | Role], password: str | None = None) -> User:
    """Create a user. A user without a password exists for history (e.g. imported) but cannot log in."""
    name = _check_name(name)
    role_set = parse_roles(roles)
    hashed = hash_password(password) if password else None
    with project.db.write() as conn:
        if user_rows.user_exists(conn, name):
            existing = user_rows.get_user(conn, name)
            if existing is not None and existing.roles:
                raise UserError(f"user {name!r} already exists")
            user_rows.update_user(conn, name, roles=role_set, active=True)
            if hashed:
                user_rows.update_user(conn, name, password_hash=hashed)
        else:
            user_rows.insert_user(conn, name, role_set, hashed)
        user = user_rows.get_user(conn, name)
    assert user is not None
    return user


def _require_active(conn, name: str) -> User:  # type: ignore[no-untyped-def]
    user = user_rows.get_user(conn, name)
    if user is None or not user.roles:
        raise UserError(f"no user named {name!r}")
    return user


def ensure_annotator(conn, name: str) -> None:  # type: ignore[no-untyped-def]
    """Inside a write transaction: create ``name`` as a password-less annotator if unknown (imports)."""
    if not user_rows.user_exists(conn, _check_name(name)):
        user_rows.insert_user(conn, name, frozenset({Role.ANNOTATOR}), None)


def list_users(project: Project) -> list[User]:
    with project.db.read() as conn:
        return user_rows.list_users(conn)


def get_user(project: Project, name: str) -> User:
    with project.db.read() as conn:
        user = user_rows.get_user(conn, name)
    if user is None or not user.roles:
        raise UserError(f"no user named {name!r}")
    return user


def set_password(project: Project, name: str, password: str) -> None:
    hashed = hash_password(password)
    with project.db.write() as conn:
        _require_active(conn, name)
        user_rows.update_user(conn, name, password_hash=hashed)


def set_roles(project: Project, name: str, roles: Iterable[str | Role]) -> User:
    role_set = parse_roles(roles)
    with project.db.write() as conn:
        _require_active(conn, name)
        user_rows.update_user(conn, name, roles=role_set)
        updated = user_rows.get_user(conn, name)
    assert updated is not None
    return updated


def remove_user(project: Project, name: str) -> None:
    """Deactivate: the user can no longer log in and holds no role, but their annotations stay (history)."""
    with project.db.write() as conn:
        _require_active(conn, name)
        user_rows.update_user(conn, name, active=False)


def authenticate(project: Project, name: str, password: str) -> User | None:
    """The user when the password matches, else None. Unknown users cost the same time (no user probing)."""
    with project.db.read() as conn:
        stored = user_rows.get_password_hash(conn, name)
        user = user_rows.get_user(conn, name)
    ok = verify_password(password, stored or _DUMMY_HASH)
    return user if ok and stored and user is not None and user.roles else None


_DUMMY_HASH = "scrypt$16384$8$1$AAAAAAAAAAAAAAAAAAAAAA==$AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA="

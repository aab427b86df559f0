"""Users, roles and password storage."""

from __future__ import annotations

import pytest
from sqlalchemy import select

from curation.errors import UserError
from curation.passwords import hash_password, verify_password
from curation.project import Project
from curation.storage.tables import users
from curation.users import add_user, authenticate, list_users, remove_user, set_password, set_roles
from schemas import Role


@pytest.fixture
def project(tmp_path):
    p = Project.init(tmp_path / "proj")
    yield p
    p.close()


def test_password_hash_is_salted_scrypt_and_verifies():
    first, second = hash_password("s3cret"), hash_password("s3cret")
    assert first.startswith("scrypt$") and first != second
    assert verify_password("s3cret", first)
    assert not verify_password("wrong", first)
    assert not verify_password("s3cret", None)
    assert not verify_password("s3cret", "garbage")


def test_add_list_authenticate(project):
    add_user(project, "alice", ["annotator"], "pw-alice")
    add_user(project, "bob", ["adjudicator,maintainer"], "pw-bob")
    assert [(u.name, sorted(r.value for r in u.roles)) for u in list_users(project)] == [
        ("alice", ["annotator"]),
        ("bob", ["adjudicator", "maintainer"]),
    ]
    assert authenticate(project, "alice", "pw-alice").name == "alice"
    assert authenticate(project, "alice", "pw-bob") is None
    assert authenticate(project, "nobody", "pw-alice") is None


def test_password_never_stored_in_plain_text(project):
    add_user(project, "alice", ["annotator"], "pw-alice")
    with project.db.read() as conn:
        stored = conn.execute(select(users.c.password_hash)).scalar_one()
    assert "pw-alice" not in stored
    assert (project.root / "maction.db").read_bytes().find(b"pw-alice") == -1


def test_errors(project):
    add_user(project, "alice", ["annotator"], "pw")
    with pytest.raises(UserError, match="already exists"):
        add_user(project, "alice", ["annotator"], "pw")
    with pytest.raises(UserError, match="unknown role 'boss'"):
        add_user(project, "carol", ["boss"], "pw")
    with pytest.raises(UserError, match="invalid user name"):
        add_user(project, "bad name", ["annotator"], "pw")
    with pytest.raises(UserError, match="no user named"):
        set_password(project, "nobody", "pw")


def test_passwd_roles_remove(project):
    add_user(project, "alice", ["annotator"], "old")
    set_password(project, "alice", "new")
    assert authenticate(project, "alice", "old") is None
    assert authenticate(project, "alice", "new") is not None
    assert set_roles(project, "alice", ["adjudicator"]).roles == {Role.ADJUDICATOR}
    remove_user(project, "alice")
    assert authenticate(project, "alice", "new") is None
    assert list_users(project) == []
    add_user(project, "alice", ["annotator"], "again")  # a removed name can come back
    assert authenticate(project, "alice", "again") is not None


def test_user_without_password_cannot_log_in(project):
    add_user(project, "imported", ["annotator"], None)
    assert authenticate(project, "imported", "") is None
    assert not list_users(project)[0].has_password

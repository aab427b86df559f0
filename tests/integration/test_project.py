"""Project directories, configuration and schema migrations."""

from __future__ import annotations

import pytest
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext
from sqlalchemy import text

from curation.config import default_config_text, load_config
from curation.errors import ConfigError, ProjectExists, ProjectNotFound, SchemaVersionError
from curation.project import Project
from curation.storage.tables import metadata
from schemas import ProjectConfig, iter_settings


def test_init_creates_layout_and_wal_database(tmp_path):
    project = Project.init(tmp_path / "p")
    assert (tmp_path / "p" / "maction.toml").is_file()
    assert (tmp_path / "p" / "media").is_dir()
    assert (tmp_path / "p" / "maction.db").is_file()
    with project.db.read() as conn:
        assert conn.exec_driver_sql("PRAGMA journal_mode").scalar() == "wal"
        assert conn.exec_driver_sql("PRAGMA busy_timeout").scalar() == 30000
    assert project.db.current_revision() == project.db.head_revision()
    project.close()


def test_init_refuses_existing_project_and_open_needs_one(tmp_path):
    Project.init(tmp_path / "p").close()
    with pytest.raises(ProjectExists):
        Project.init(tmp_path / "p")
    with pytest.raises(ProjectNotFound, match="maction init"):
        Project.open(tmp_path / "missing")


def test_migrations_match_table_definitions(tmp_path):
    project = Project.init(tmp_path / "p")
    with project.db.engine.connect() as c:
        diff = compare_metadata(MigrationContext.configure(c), metadata)
    assert diff == []
    project.close()


def test_database_from_a_newer_version_is_refused(tmp_path):
    project = Project.init(tmp_path / "p")
    with project.db.write() as conn:
        conn.execute(text("UPDATE alembic_version SET version_num = '9999'"))
    project.close()
    with pytest.raises(SchemaVersionError, match="newer"):
        Project.open(tmp_path / "p")


def test_config_file_documents_every_setting_and_round_trips(tmp_path):
    text_ = default_config_text()
    for _section, key, _default, description in iter_settings():
        assert f"{key} =" in text_
        assert description in text_
    (tmp_path / "maction.toml").write_text(text_)
    assert load_config(tmp_path, environ={}) == ProjectConfig()


def test_environment_overrides_and_validation(tmp_path):
    (tmp_path / "maction.toml").write_text(default_config_text())
    config = load_config(
        tmp_path, environ={"MACTION_ASSIGNMENT_OVERLAP": "3", "MACTION_PROTOCOL_TRAFFIC_SIDE": "keep_left"}
    )
    assert config.assignment.overlap == 3
    assert config.protocol.traffic_side.value == "keep_left"
    with pytest.raises(ConfigError, match=r"assignment\.overlap"):
        load_config(tmp_path, environ={"MACTION_ASSIGNMENT_OVERLAP": "0"})
    (tmp_path / "maction.toml").write_text("[assignment\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(tmp_path, environ={})


def test_upgrade_from_first_schema_keeps_data(tmp_path):
    """A database made at revision 0001 is brought to head on open, with its rows intact."""
    from alembic import command

    from curation.storage.database import Database, _alembic_config

    root = tmp_path / "old"
    root.mkdir()
    (root / "maction.toml").write_text(default_config_text())
    db = Database(f"sqlite:///{root / 'maction.db'}")
    with db.write() as conn:
        command.upgrade(_alembic_config(conn), "0001")
        conn.execute(
            text(
                "INSERT INTO users (name, roles, password_hash, active, created_at) VALUES ('old', 'annotator', NULL, 1, '2026-01-01')"
            )
        )
    assert db.current_revision() == "0001"
    db.dispose()
    project = Project.open(root)
    assert project.db.current_revision() == project.db.head_revision() != "0001"
    with project.db.read() as conn:
        assert conn.execute(text("SELECT name FROM users")).scalar_one() == "old"
        assert conn.execute(text("SELECT count(*) FROM splits")).scalar_one() == 0
    project.close()

"""A project directory: ``maction.toml``, the database, ``media/`` and ``exports/``."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from curation.config import CONFIG_FILE, default_config_text, load_config
from curation.errors import ProjectExists, ProjectNotFound
from curation.storage import Database
from schemas.config import ProjectConfig

DATABASE_FILE = "maction.db"


@dataclass
class Project:
    """Everything an operation needs: where the files are, the settings and the open database."""

    root: Path
    config: ProjectConfig
    db: Database

    @property
    def media_dir(self) -> Path:
        return self.root / "media"

    @property
    def display_dir(self) -> Path:
        """Display-size copies for the app (derived, can be rebuilt)."""
        return self.root / "cache" / "display"

    @property
    def exports_dir(self) -> Path:
        return self.root / "exports"

    @classmethod
    def init(cls, root: Path, config: ProjectConfig | None = None) -> Project:
        """Create a new project. Refuses a directory that already has a ``maction.toml``."""
        root = Path(root)
        if (root / CONFIG_FILE).exists():
            raise ProjectExists(f"{root} already holds a project ({CONFIG_FILE} exists)")
        root.mkdir(parents=True, exist_ok=True)
        for sub in ("media", "exports"):
            (root / sub).mkdir(exist_ok=True)
        tmp = root / f".{CONFIG_FILE}.tmp"
        tmp.write_text(default_config_text(config), encoding="utf-8")
        os.replace(tmp, root / CONFIG_FILE)
        return cls.open(root)

    @classmethod
    def open(cls, root: Path) -> Project:
        """Open an existing project, bringing its database schema up to date."""
        root = Path(root)
        if not (root / CONFIG_FILE).is_file():
            raise ProjectNotFound(f"{root} is not a maction project (no {CONFIG_FILE}); run `maction init {root}`")
        config = load_config(root)
        url = config.database.url or f"sqlite:///{(root / DATABASE_FILE).resolve()}"
        db = Database(url, busy_timeout_ms=config.database.busy_timeout_ms)
        db.migrate()
        return cls(root=root, config=config, db=db)

    def close(self) -> None:
        self.db.dispose()

    def __enter__(self) -> Project:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

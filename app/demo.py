"""``maction demo``: a ready-to-try project of synthetic scenes with demo users, served offline.

The demo project is built once (synthetic scenes rendered by ``curation.synth``, ingested with their metadata)
and reused afterwards; each run gives the demo users fresh random passwords, so the credentials can always be
printed again without ever being stored in plain text.
"""

from __future__ import annotations

import secrets
import tempfile
from pathlib import Path

from curation.config import CONFIG_FILE
from curation.errors import CurationError, UserError
from curation.ingest import ingest
from curation.project import Project
from curation.synth import synthesize
from curation.users import add_user, get_user, set_password, set_roles
from schemas.config import ProjectConfig

DEMO_USERS: dict[str, tuple[str, ...]] = {
    "annotator1": ("annotator",),
    "annotator2": ("annotator",),
    "adjudicator": ("adjudicator",),
    "maintainer": ("maintainer",),
}


class DemoError(CurationError):
    """The demo directory exists but is not a demo project this tool can reuse."""


def _new_password() -> str:
    return secrets.token_urlsafe(9)


def _create(directory: Path, n: int, seed: int) -> Project:
    if directory.exists() and any(directory.iterdir()):
        raise DemoError(f"{directory} is not empty and holds no project; choose another demo directory")
    config = ProjectConfig()
    config.project.name = "maction-demo"
    project = Project.init(directory, config)
    with tempfile.TemporaryDirectory(prefix=".scenes-", dir=directory) as scratch:
        scenes = Path(scratch) / "scenes"
        summary = synthesize(scenes, n, seed)
        ingest(project, [scenes / "images"], metadata=summary.metadata, source="synthetic")
    return project


def prepare_demo(directory: Path, n: int = 40, seed: int = 7) -> dict[str, str]:
    """Create (or reuse) the demo project in ``directory``; returns each demo user's new password."""
    directory = Path(directory)
    exists = (directory / CONFIG_FILE).is_file()
    project = Project.open(directory) if exists else _create(directory, n, seed)
    credentials: dict[str, str] = {}
    with project:
        for name, roles in DEMO_USERS.items():
            password = _new_password()
            try:
                get_user(project, name)
            except UserError:
                add_user(project, name, roles, password)
            else:
                set_roles(project, name, roles)
                set_password(project, name, password)
            credentials[name] = password
    return credentials


def format_credentials(credentials: dict[str, str]) -> str:
    width = max(len(name) for name in credentials)
    lines = ["Demo users (new passwords on every start):"]
    lines += [
        f"  {name:<{width}}  {password}  ({', '.join(DEMO_USERS[name])})" for name, password in credentials.items()
    ]
    return "\n".join(lines)


def run_demo(directory: Path, port: int | None = None, host: str | None = None) -> None:
    """Prepare the demo project, print the credentials once, and serve it until interrupted."""
    from app.server import serve

    credentials = prepare_demo(directory)
    print(format_credentials(credentials), flush=True)
    serve(Path(directory), host=host, port=port)

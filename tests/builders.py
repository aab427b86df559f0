"""Builders of small realistic projects shared by the tests."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from curation.project import Project
from curation.storage import items as item_rows
from curation.users import add_user
from schemas import ACTIONS, Action, Judgement, Submission
from schemas.annotation import Item, SceneAttributes

PASSWORD = "correct horse battery staple"


def fake_item(index: int, *, seed: str = "item", **overrides: Any) -> Item:
    """An item row without a media file (for tests that never look at pixels); any field can be overridden."""
    sha = hashlib.sha256(f"{seed}-{index}".encode()).hexdigest()
    fields: dict[str, Any] = {
        "id": sha[:16],
        "sha256": sha,
        "file_name": f"scene_{index:05d}.jpg",
        "media_path": f"{sha[:2]}/{sha}.jpg",
        "width": 640,
        "height": 480,
        "source": "synthetic",
        "sequence_id": f"seq_{index // 5:04d}",
        "frame_index": index % 5,
    }
    return Item(**(fields | overrides))


def project_with_items(root: Path, n_items: int, annotators: int = 2, **config: Any) -> Project:
    project = Project.init(root)
    for section, values in config.items():
        for key, value in values.items():
            setattr(getattr(project.config, section), key, value)
    with project.db.write() as conn:
        item_rows.insert_items(conn, [fake_item(i) for i in range(n_items)])
    for k in range(1, annotators + 1):
        add_user(project, f"annotator{k}", ["annotator"], PASSWORD)
    return project


def judgements(**overrides: str) -> dict[Action, Judgement]:
    """All actions comfortable except Stop (not needed), then the given overrides by enum member name."""
    result = {a: Judgement.COMFORTABLE for a in ACTIONS}
    result[Action.STOP] = Judgement.EXCLUDED
    for name, value in overrides.items():
        result[Action[name.upper()]] = Judgement(value)
    return result


def submission(text: str = "a walkway", **overrides: str) -> Submission:
    return Submission(
        scene_description=f"{text}: scene",
        motion_prediction=f"{text}: motion",
        judgements=judgements(**overrides),
        attributes=SceneAttributes(environment="outdoor", route_options=1, influential_pedestrians=0),
    )

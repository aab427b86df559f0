"""What the maintainer's dashboard shows: progress, annotator pace, agreement, tiers and distributions.

Only maintainers may read it (checked here, not only in the app): it aggregates everyone's annotations.
"""

from __future__ import annotations

import statistics
from collections import Counter
from typing import Any

from curation.agreement_report import project_agreement
from curation.errors import PermissionDenied
from curation.project import Project
from curation.resolution import consensus_tier_counts, resolved_records
from curation.status import project_status
from curation.storage import annotations as annotation_rows
from curation.storage import curation as curation_rows
from curation.storage import users as user_rows
from schemas.actions import ACTION_NAMES
from schemas.annotation import Role
from schemas.records import DIFFICULTY_LEVELS


def require_maintainer(project: Project, user: str) -> None:
    with project.db.read() as conn:
        found = user_rows.get_user(conn, user)
    if found is None or Role.MAINTAINER not in found.roles:
        raise PermissionDenied(f"{user!r} is not a maintainer")


def dashboard_summary(project: Project, user: str, *, bootstrap: int = 200) -> dict[str, Any]:
    """Everything on the dashboard as plain data (JSON-ready). ``bootstrap`` is kept small: it is redrawn on
    every refresh; `maction agreement` gives the full-precision interval."""
    require_maintainer(project, user)
    status = project_status(project)
    with project.db.read() as conn:
        submitted = annotation_rows.submitted_annotations(conn)
        tags = curation_rows.list_difficulty(conn)
    seconds: dict[str, list[float]] = {}
    for annotation in submitted:
        if annotation.active_seconds is not None:
            seconds.setdefault(annotation.annotator, []).append(annotation.active_seconds)
    annotators = [
        {
            "annotator": name,
            "submitted": count,
            "median_seconds": statistics.median(seconds[name]) if seconds.get(name) else None,
        }
        for name, count in status["annotators"].items()
    ]
    actions = Counter(a.value for annotation in submitted if annotation.ranking for a in annotation.ranking)
    set_sizes = Counter(len(annotation.ranking) for annotation in submitted if annotation.ranking)
    difficulty = Counter(tag["level"] for tag in tags.values())
    report = project_agreement(project, bootstrap=bootstrap)
    return {
        "status": status,
        "annotators": annotators,
        "agreement": report.to_json(),
        "consensus": consensus_tier_counts(project)
        | {"resolved": len(resolved_records(project, with_tags=False))},
        "difficulty": {level: difficulty.get(level, 0) for level in DIFFICULTY_LEVELS},
        "actions": {name: actions.get(name, 0) for name in ACTION_NAMES},
        "set_sizes": {str(size): set_sizes.get(size, 0) for size in range(1, 7)},
        "_report": report,
    }

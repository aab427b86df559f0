"""Rule-based, explainable difficulty tags (SPEC §5): three factors from the paper, counted.

road network: route_options ≥ threshold; pedestrians: influential_pedestrians ≥ threshold;
environment: static_obstacles in the configured levels. 0 factors → easy, 1 → medium, ≥ 2 → difficult.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from curation.errors import CurationError
from curation.project import Project
from curation.storage import curation as curation_rows
from schemas.annotation import SceneAttributes
from schemas.config import DifficultySection
from schemas.records import DIFFICULTY_LEVELS, DifficultyLevel

ROAD_NETWORK = "road_network"
PEDESTRIANS = "pedestrians"
ENVIRONMENT = "environment"
FACTORS = (ROAD_NETWORK, PEDESTRIANS, ENVIRONMENT)


@dataclass(frozen=True)
class DifficultyTag:
    level: DifficultyLevel
    factors: tuple[str, ...]  # the factors that fired
    unknown: tuple[str, ...] = ()  # factors that could not be judged (attribute missing)


def level_for(factor_count: int) -> DifficultyLevel:
    if factor_count <= 0:
        return DifficultyLevel.EASY
    return DifficultyLevel.MEDIUM if factor_count == 1 else DifficultyLevel.DIFFICULT


def tag_difficulty(attributes: SceneAttributes, rules: DifficultySection | None = None) -> DifficultyTag:
    """The difficulty of one scene from its consensus attributes. Missing attributes do not fire a factor
    and are reported as unknown."""
    rules = rules or DifficultySection()
    fired: list[str] = []
    unknown: list[str] = []
    checks = [
        (ROAD_NETWORK, attributes.route_options, lambda v: v >= rules.min_route_options),
        (PEDESTRIANS, attributes.influential_pedestrians, lambda v: v >= rules.min_influential_pedestrians),
        (
            ENVIRONMENT,
            attributes.static_obstacles,
            lambda v: getattr(v, "value", v) in rules.obstacle_levels,
        ),
    ]
    for name, value, fires in checks:
        if value is None:
            unknown.append(name)
        elif fires(value):
            fired.append(name)
    return DifficultyTag(level_for(len(fired)), tuple(fired), tuple(unknown))


class DifficultyError(CurationError):
    """A difficulty override names an unknown item or level."""


def tag_all(project: Project) -> dict[str, Any]:
    """Tag every resolved item by the rules, keeping maintainer overrides. Returns the SPEC §5 JSON."""
    from curation.resolution import resolved_records

    records = resolved_records(project, with_tags=False)
    now = datetime.now(UTC)
    rules = project.config.difficulty
    items = []
    with project.db.write() as conn:
        existing = curation_rows.list_difficulty(conn)
        for record in records:
            previous = existing.get(record.item.id)
            if previous and previous["origin"] == "override":
                level, factors = previous["level"], previous["factors"]
            else:
                tag = tag_difficulty(record.attributes, rules)
                level, factors = tag.level.value, list(tag.factors)
                curation_rows.put_difficulty(conn, record.item.id, level, factors, origin="rules", now=now)
            items.append({"item": record.item.id, "level": level, "factors": factors})
    counts = Counter(entry["level"] for entry in items)
    return {**{level: counts.get(level, 0) for level in DIFFICULTY_LEVELS}, "items": items}


def override_difficulty(project: Project, item_id: str, level: str, *, by: str, reason: str = "") -> None:
    """A maintainer's tag, kept over the rules on every later run."""
    try:
        parsed = DifficultyLevel(level)
    except ValueError as e:
        raise DifficultyError(f"unknown level {level!r} (valid: {', '.join(DIFFICULTY_LEVELS)})") from e
    from curation.storage import items as item_rows

    with project.db.write() as conn:
        if item_rows.get_item(conn, item_id) is None:
            raise DifficultyError(f"no item {item_id!r}")
        curation_rows.put_difficulty(
            conn, item_id, parsed.value, [], origin="override", now=datetime.now(UTC), set_by=by, reason=reason
        )


def format_difficulty(result: dict[str, Any]) -> str:
    total = sum(result[level] for level in DIFFICULTY_LEVELS) or 1
    lines = ["difficulty   items   share"]
    for level in DIFFICULTY_LEVELS:
        lines.append(f"{level:<12} {result[level]:>5}   {100 * result[level] / total:5.1f}%")
    return "\n".join(lines)

"""From two annotations to one ground truth: running consensus, recording human decisions, adjudication
queue, and the resolved records that exports consume.

A computed consensus may be recomputed at any time; human decisions are append-only and always win, so
re-running consensus never overwrites one.
"""

from __future__ import annotations

import getpass
import json
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from curation.consensus import AnnotationView, ConsensusThresholds, build_consensus
from curation.errors import CurationError, PermissionDenied, ValidationFailed
from curation.importer import resolve_item_id
from curation.project import Project
from curation.storage import annotations as annotation_rows
from curation.storage import curation as curation_rows
from curation.storage import items as item_rows
from curation.storage import users as user_rows
from schemas.annotation import SCENE_ATTRIBUTE_NAMES, Annotation, Role, SceneAttributes
from schemas.ranking import Ranking, parse_ranking
from schemas.records import ConsensusTier, DecisionKind, ResolvedRecord

TIER_ORDER = (ConsensusTier.ADJUDICATE.value, ConsensusTier.REVIEW.value)


def default_operator() -> str:
    """The operating-system user, recorded as the decider of bulk CLI decisions."""
    try:
        return getpass.getuser()
    except (KeyError, OSError):
        return "unknown"


def _thresholds(project: Project) -> ConsensusThresholds:
    c = project.config.consensus
    return ConsensusThresholds(
        min_jaccard=c.min_jaccard, max_kendall=c.max_kendall, max_symmetric_difference=c.max_symmetric_difference
    )


def _pairs(conn: Any) -> dict[str, list[Annotation]]:
    """Items with at least two submitted annotations → the first two by submission time (slots A, B)."""
    by_item: dict[str, list[Annotation]] = {}
    for annotation in annotation_rows.submitted_annotations(conn):
        by_item.setdefault(annotation.item_id, []).append(annotation)
    return {
        item: sorted(found, key=lambda a: (a.submitted_at or datetime.min.replace(tzinfo=UTC), a.id))[:2]
        for item, found in by_item.items()
        if len(found) >= 2
    }


def run_consensus(
    project: Project,
    *,
    accept_review: bool = False,
    by: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Compute consensus for every doubly-annotated item (SPEC §4) and return the SPEC JSON.

    With ``accept_review`` every ``review`` item without a human decision gets the suggestion as a recorded
    bulk decision by ``by`` (default: the operating-system user).
    """
    now = datetime.now(UTC)
    decider = by or default_operator()
    thresholds = _thresholds(project)
    tie_side = project.config.protocol.traffic_side
    out_items = []
    with project.db.write() as conn:
        pairs = _pairs(conn)
        decisions = curation_rows.current_decisions(conn)
        for done, (item_id, (first, second)) in enumerate(sorted(pairs.items()), start=1):
            result = build_consensus(
                AnnotationView.from_annotation(first),
                AnnotationView.from_annotation(second),
                tie_order=tie_side,
                thresholds=thresholds,
            )
            values = result.to_json() | {
                "ranking": [a.value for a in result.ranking],
                "sources": [[first.id, first.revision], [second.id, second.revision]],
            }
            curation_rows.put_consensus(conn, item_id, values, now)
            decision = decisions.get(item_id)
            if accept_review and decision is None and result.tier is ConsensusTier.REVIEW:
                decision_values = {
                    "kind": DecisionKind.BULK_REVIEW.value,
                    "ranking": values["ranking"],
                    "scene_description": result.scene_description,
                    "motion_prediction": result.motion_prediction,
                    "attributes": values["attributes"],
                    "reason": "review suggestion accepted in bulk (--accept-review)",
                    "decided_by": decider,
                }
                curation_rows.add_decision(conn, item_id, decision_values, now)
                decision = decision_values
            out_items.append(
                {
                    "item": item_id,
                    "tier": result.tier.value,
                    "consensus": values["ranking"],
                    "reasons": result.reasons,
                    "resolved": decision is not None or result.tier is ConsensusTier.AUTO,
                    "decision": decision["kind"] if decision else None,
                }
            )
            if progress:
                progress(done, len(pairs))
    tiers = Counter(entry["tier"] for entry in out_items)
    return {
        "auto": tiers.get("auto", 0),
        "review": tiers.get("review", 0),
        "adjudicate": tiers.get("adjudicate", 0),
        "resolved": sum(1 for entry in out_items if entry["resolved"]),
        "items": out_items,
    }


def format_consensus(result: dict[str, Any]) -> str:
    pending = len(result["items"]) - result["resolved"]
    return "\n".join(
        [
            f"items with two annotations: {len(result['items'])}",
            f"  auto        {result['auto']:>6}",
            f"  review      {result['review']:>6}",
            f"  adjudicate  {result['adjudicate']:>6}",
            f"resolved: {result['resolved']}, waiting for an adjudicator: {pending}",
        ]
    )


# ------------------------------------------------------------------------------------------------ decisions
def _require_decider(conn: Any, name: str) -> None:
    user = user_rows.get_user(conn, name)
    if user is None or not ({Role.ADJUDICATOR, Role.MAINTAINER} & user.roles):
        raise PermissionDenied(f"{name!r} is not an adjudicator")


def _decision_values(
    consensus: dict[str, Any] | None, data: dict[str, Any], kind: DecisionKind, by: str
) -> dict[str, Any]:
    """Validate a decision like the app does: a non-empty ranking, a reason, texts (falling back to the
    suggestion's), attributes (ditto)."""
    parsed = parse_ranking(data.get("ranking"))
    if parsed.issues:
        raise ValidationFailed(f"ranking: {'; '.join(parsed.issues)}")
    ranking = Ranking(parsed.actions)
    reason = str(data.get("reason") or "").strip()
    if not reason:
        raise ValidationFailed("a decision needs a reason")
    fallback = consensus or {}
    texts = {}
    for key in ("scene_description", "motion_prediction"):
        value = str(data.get(key) or fallback.get(key) or "").strip()
        if not value:
            raise ValidationFailed(f"{key} is required")
        texts[key] = value
    attributes = dict(fallback.get("attributes") or {})
    attributes.update(data.get("attributes") or {})
    attributes.update({k: data[k] for k in SCENE_ATTRIBUTE_NAMES if data.get(k) not in (None, "")})
    try:
        checked = SceneAttributes.model_validate(attributes)
    except ValidationError as e:
        first = e.errors()[0]
        raise ValidationFailed(f"{'.'.join(str(p) for p in first['loc'])}: {first['msg']}") from e
    return {
        "kind": kind.value,
        "ranking": ranking.names,
        **texts,
        "attributes": checked.model_dump(mode="json"),
        "reason": reason,
        "decided_by": by,
    }


def record_decision(
    project: Project,
    item_id: str,
    data: dict[str, Any],
    *,
    kind: DecisionKind | str,
    by: str,
    require_role: bool = True,
    expected_decisions: int | None = None,
) -> dict[str, Any]:
    """Store a human decision for one item (the app checks the adjudicator role; so does this).

    ``expected_decisions`` is how many decisions the item had when the decider looked at it; if someone
    decided meanwhile, nothing is stored (checked inside the write transaction, so two people deciding at
    once cannot both win silently).
    """
    kind = DecisionKind(kind)
    now = datetime.now(UTC)
    with project.db.write() as conn:
        if require_role:
            _require_decider(conn, by)
        if not annotation_rows.lock_item(conn, item_id):
            raise ValidationFailed(f"no item {item_id!r}")
        if expected_decisions is not None:
            current = len(curation_rows.decision_history(conn, item_id))
            if current != expected_decisions:
                raise ValidationFailed("someone decided this item meanwhile; open it again")
        values = _decision_values(curation_rows.get_consensus(conn, item_id), data, kind, by)
        curation_rows.add_decision(conn, item_id, values, now)
    return values | {"decided_at": now}


@dataclass
class AdjudicationReport:
    decided: int = 0
    skipped: list[tuple[int, str]] = field(default_factory=list)
    errors: list[tuple[int, str]] = field(default_factory=list)

    def summary(self) -> str:
        return f"decided {self.decided}, skipped {len(self.skipped)}, failed {len(self.errors)}"


def adjudicate_from_file(project: Project, path: Path, *, by: str, override: bool = False) -> AdjudicationReport:
    """Bulk offline decisions (SPEC §4). Lines for items that are already resolved (auto or decided) are
    skipped unless ``override``; items without two annotations are skipped. A bad line stores nothing."""
    try:
        lines = Path(path).read_text(encoding="utf-8-sig").splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise CurationError(f"cannot read {path}: {e}") from e
    report = AdjudicationReport()
    now = datetime.now(UTC)
    with project.db.write() as conn:
        consensus = curation_rows.list_consensus(conn)
        decisions = curation_rows.current_decisions(conn)
        for number, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            try:
                data = json.loads(line)
                if not isinstance(data, dict):
                    raise ValidationFailed("expected a JSON object")
                item_id = resolve_item_id(conn, data)
                current = consensus.get(item_id)
                if current is None:
                    report.skipped.append((number, "item has fewer than two submitted annotations"))
                    continue
                resolved = item_id in decisions or current["tier"] == ConsensusTier.AUTO.value
                if resolved and not override:
                    report.skipped.append((number, "already resolved"))
                    continue
                values = _decision_values(current, data, DecisionKind.OFFLINE, by)
            except json.JSONDecodeError as e:
                report.errors.append((number, f"invalid JSON: {e.msg}"))
                continue
            except CurationError as e:
                report.errors.append((number, str(e)))
                continue
            curation_rows.add_decision(conn, item_id, values, now)
            decisions[item_id] = values
            report.decided += 1
    return report


# ---------------------------------------------------------------------------------------- adjudication view
def _require_adjudicator(conn: Any, name: str) -> None:
    user = user_rows.get_user(conn, name)
    if user is None or Role.ADJUDICATOR not in user.roles:
        raise PermissionDenied(f"{name!r} is not an adjudicator")


def adjudication_queue(project: Project, user: str) -> list[dict[str, Any]]:
    """Items waiting for a person: ``adjudicate`` first, then ``review``, each in ingest order."""
    with project.db.read() as conn:
        _require_adjudicator(conn, user)
        consensus = curation_rows.list_consensus(conn)
        decided = curation_rows.current_decisions(conn)
        listed = item_rows.list_items(conn)
    positions = {i.id: i.position for i in listed}
    names = {i.id: i.file_name for i in listed}
    waiting = [
        c | {"file_name": names.get(item, "")}
        for item, c in consensus.items()
        if c["tier"] in TIER_ORDER and item not in decided
    ]
    waiting.sort(key=lambda c: (TIER_ORDER.index(c["tier"]), positions.get(c["item"], 0)))
    return waiting


def adjudication_case(project: Project, user: str, item_id: str) -> dict[str, Any]:
    """Everything an adjudicator sees for one item: the item, both annotations, the suggestion, history."""
    with project.db.read() as conn:
        _require_adjudicator(conn, user)
        item = item_rows.get_item(conn, item_id)
        pair = _pairs(conn).get(item_id)
        if item is None or pair is None:
            raise ValidationFailed(f"item {item_id!r} has no two annotations to adjudicate")
        return {
            "item": item,
            "a": pair[0],
            "b": pair[1],
            "consensus": curation_rows.get_consensus(conn, item_id),
            "decisions": curation_rows.decision_history(conn, item_id),
        }


# ------------------------------------------------------------------------------------------ resolved records
def resolved_records(project: Project, *, with_tags: bool = True) -> list[ResolvedRecord]:
    """Every item with a final label — a human decision, else an ``auto`` consensus — in ingest order."""
    with project.db.read() as conn:
        items = item_rows.list_items(conn)
        consensus = curation_rows.list_consensus(conn)
        decisions = curation_rows.current_decisions(conn)
        tags = curation_rows.list_difficulty(conn) if with_tags else {}
        split_of = curation_rows.list_splits(conn) if with_tags else {}
        pairs = _pairs(conn)
    records = []
    for item in items:
        current = consensus.get(item.id)
        decision = decisions.get(item.id)
        if decision is not None:
            source, kind, decided_by = decision, DecisionKind(decision["kind"]), decision["decided_by"]
        elif current is not None and current["tier"] == ConsensusTier.AUTO.value and current["ranking"]:
            source, kind, decided_by = current, DecisionKind.AUTO, None
        else:
            continue
        tag = tags.get(item.id)
        records.append(
            ResolvedRecord(
                item=item,
                ranking=Ranking.of(source["ranking"]),
                scene_description=source["scene_description"],
                motion_prediction=source["motion_prediction"],
                attributes=SceneAttributes.model_validate(source["attributes"]),
                tier=ConsensusTier(current["tier"]) if current else ConsensusTier.ADJUDICATE,
                decision=kind,
                decided_by=decided_by,
                annotators=tuple(a.annotator for a in pairs.get(item.id, [])),
                difficulty=tag["level"] if tag else None,
                difficulty_factors=tuple(tag["factors"]) if tag else (),
                split=split_of.get(item.id),
            )
        )
    return records


def consensus_tier_counts(project: Project) -> dict[str, int]:
    """How many items the last consensus run put in each tier."""
    with project.db.read() as conn:
        tiers = Counter(c["tier"] for c in curation_rows.list_consensus(conn).values())
    return {tier.value: tiers.get(tier.value, 0) for tier in ConsensusTier}


def unresolved_count(project: Project) -> int:
    """Items without a final label (not yet annotated twice, or waiting for an adjudicator)."""
    with project.db.read() as conn:
        total = item_rows.count_items(conn)
    return total - len(resolved_records(project, with_tags=False))

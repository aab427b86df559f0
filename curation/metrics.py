"""The paper's five evaluation metrics for ranked multi-action predictions, and their dataset means.

For one sample with predicted list â (parsed, duplicates dropped keeping the first) and gold set a:

- Pred@1 = 1[â₁ ∈ a]
- Pred@n = (1/|â|) Σᵢ (1[âᵢ ∈ a] − 1[âᵢ ∉ a])          in [−1, 1]
- APG    = 1[every âᵢ ∈ a]
- MAA    = (1/|a|) Σ_{i ≤ min(|â|,6)} wᵢ·1[âᵢ ∈ a], w = [6,5,4,3,2,1]; 0 when |â| > |a|   in [0, (13 − |a|)/2]
- ER     = (1/|â|) Σᵢ 1[âᵢ ∉ a]                          in [0, 1]

An empty prediction scores Pred@1 0, Pred@n −1, APG 0, MAA 0, ER 1, so Pred@n = 1 − 2·ER always holds.
Everything here is pure: no files except in ``load_predictions_jsonl``, no database.
"""

from __future__ import annotations

import json
import math
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from curation.errors import CurationError
from schemas import Action, parse_ranking

MAA_WEIGHTS: tuple[int, ...] = (6, 5, 4, 3, 2, 1)
DIFFICULTY_LEVELS: tuple[str, ...] = ("easy", "medium", "difficult")
GROUPINGS: tuple[str, ...] = ("difficulty",)
METRIC_KEYS: tuple[str, ...] = ("pred@1", "pred@n", "apg", "maa", "er")
_TABLE_HEADERS: tuple[str, ...] = ("Pred@1 ↑", "Pred@n ↑", "APG ↑", "MAA ↑", "ER ↓")


class EvaluationError(CurationError, ValueError):
    """Predictions or gold data that cannot be evaluated as given."""


class InvalidPredictionRecord(EvaluationError):
    """A prediction record without an id, or with neither a usable ``prediction`` nor ``actions``."""


class UnknownPredictionId(EvaluationError):
    """A prediction names a sample id that the gold data does not contain."""

    def __init__(self, sample_id: str) -> None:
        super().__init__(f"prediction for unknown id {sample_id!r}: it is not in the gold data")
        self.sample_id = sample_id


class DuplicatePredictionId(EvaluationError):
    """Two predictions for the same sample id: which one counts would be a guess."""

    def __init__(self, sample_id: str, location: str | None = None) -> None:
        message = f"more than one prediction for id {sample_id!r}"
        super().__init__(f"{location}: {message}" if location else message)
        self.sample_id = sample_id


# --------------------------------------------------------------------------------------------- one sample


@dataclass(frozen=True)
class SampleScores:
    """The five metrics of one sample (APG and Pred@1 are 0.0 or 1.0)."""

    pred_at_1: float
    pred_at_n: float
    apg: float
    maa: float
    er: float

    def as_dict(self) -> dict[str, float]:
        return dict(zip(METRIC_KEYS, (self.pred_at_1, self.pred_at_n, self.apg, self.maa, self.er), strict=True))


EMPTY_PREDICTION_SCORES = SampleScores(pred_at_1=0.0, pred_at_n=-1.0, apg=0.0, maa=0.0, er=1.0)


def _distinct(actions: Iterable[Action | str]) -> tuple[Action, ...]:
    seen: dict[Action, None] = {}
    for a in actions:
        seen.setdefault(Action(a), None)
    return tuple(seen)


def score_sample(predicted: Sequence[Action], gold: Collection[Action]) -> SampleScores:
    """Score one ranked prediction against the gold action set (SPEC §8, the paper's definitions).

    ``predicted`` is normally already parsed; duplicates are dropped here too (first occurrence kept) so that a
    repeated action can neither earn weight twice nor make |â| exceed six. Raises ``ValueError`` for an empty
    gold set, on which MAA (1/|a|) is undefined.
    """
    gold_set = frozenset(Action(a) for a in gold)
    if not gold_set:
        raise ValueError("the gold action set is empty: every gold sample needs at least one action")
    pred = _distinct(predicted)
    if not pred:
        return EMPTY_PREDICTION_SCORES
    hits = [a in gold_set for a in pred]
    n_hit = sum(hits)
    n_miss = len(pred) - n_hit
    if len(pred) > len(gold_set):
        maa = 0.0
    else:
        maa = sum(w for w, hit in zip(MAA_WEIGHTS, hits, strict=False) if hit) / len(gold_set)
    return SampleScores(
        pred_at_1=float(hits[0]),
        pred_at_n=(n_hit - n_miss) / len(pred),
        apg=float(n_miss == 0),
        maa=maa,
        er=n_miss / len(pred),
    )


# ------------------------------------------------------------------------------------------ predictions


@dataclass(frozen=True)
class ParsedPrediction:
    """What a prediction record said: the recognised actions in order, and what could not be read.

    ``unparsed`` means nothing was recognised; such a prediction is scored as empty.
    """

    actions: tuple[Action, ...]
    issues: tuple[str, ...] = ()

    @property
    def unparsed(self) -> bool:
        return not self.actions


def _record_id(record: Any) -> str:
    if not isinstance(record, dict):
        raise InvalidPredictionRecord(f"a prediction record must be a JSON object, not {type(record).__name__}")
    sample_id = record.get("id")
    if isinstance(sample_id, bool) or not isinstance(sample_id, str | int) or sample_id == "":
        raise InvalidPredictionRecord('a prediction record needs an "id" (string)')
    return str(sample_id)


def parse_prediction(record: dict[str, Any]) -> ParsedPrediction:
    """Read the actions of one prediction record.

    ``"prediction"`` holds the raw model text and is read with ``schemas.parse_ranking``; otherwise
    ``"actions"`` holds a list of action names. When both are present the raw text wins, so every model is
    scored through the same parser. A ``null`` value is an empty prediction (unparsed), not a malformed record.
    """
    if "prediction" in record:
        value = record["prediction"]
        if value is not None and not isinstance(value, str):
            raise InvalidPredictionRecord('"prediction" must be the model\'s text (a string) or null')
    elif "actions" in record:
        value = record["actions"]
        if value is not None and (not isinstance(value, list) or not all(isinstance(v, str) for v in value)):
            raise InvalidPredictionRecord('"actions" must be a list of action names or null')
    else:
        raise InvalidPredictionRecord('a prediction record needs "prediction" (text) or "actions" (list of names)')
    result = parse_ranking(value)
    return ParsedPrediction(actions=result.actions, issues=tuple(result.issues))


def load_predictions_jsonl(path: str | Path) -> list[dict[str, Any]]:
    """Read a predictions file: one ``{"id", "prediction" | "actions"}`` object per line; blank lines skipped.

    Integer ids are accepted and read as their decimal text.
    Every problem is reported as one line naming the line number, before anything is scored.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as e:
        raise EvaluationError(f"cannot read predictions {path}: {e}") from e
    records: list[dict[str, Any]] = []
    first_line: dict[str, int] = {}
    # split on newlines only: str.splitlines() would also break at U+2028 and friends, legal inside JSON strings
    for number, line in enumerate(text.split("\n"), start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as e:
            raise InvalidPredictionRecord(f"{path} line {number}: invalid JSON ({e.msg})") from e
        try:
            sample_id = _record_id(record)
            parse_prediction(record)
        except InvalidPredictionRecord as e:
            raise InvalidPredictionRecord(f"{path} line {number}: {e}") from e
        if sample_id in first_line:
            raise DuplicatePredictionId(sample_id, f"{path} line {number} (first on line {first_line[sample_id]})")
        first_line[sample_id] = number
        records.append(record)
    return records


# ----------------------------------------------------------------------------------------------- dataset


@dataclass(frozen=True)
class GoldSample:
    """The reference answer for one sample: its consensus action set (rank order kept) and difficulty tag."""

    id: str
    actions: tuple[Action, ...]
    difficulty: str | None = None

    def __post_init__(self) -> None:
        actions = _distinct(self.actions)
        if not actions:
            raise EvaluationError(f"gold sample {self.id!r} has no actions")
        if self.difficulty is not None and self.difficulty not in DIFFICULTY_LEVELS:
            raise EvaluationError(
                f"gold sample {self.id!r} has difficulty {self.difficulty!r}; expected one of "
                + ", ".join(DIFFICULTY_LEVELS)
            )
        object.__setattr__(self, "actions", actions)


@dataclass(frozen=True)
class ScoredSample:
    """One gold sample's outcome: its scores and how its prediction was read."""

    id: str
    difficulty: str | None
    scores: SampleScores
    missing: bool
    unparsed: bool
    issues: tuple[str, ...] = ()


@dataclass(frozen=True)
class GroupSummary:
    """Means over a group of samples; metrics are ``None`` for an empty group (never NaN)."""

    n: int
    pred_at_1: float | None
    pred_at_n: float | None
    apg: float | None
    maa: float | None
    er: float | None
    unparsed: int
    missing: int

    @classmethod
    def of(cls, samples: Sequence[ScoredSample]) -> GroupSummary:
        n = len(samples)

        def mean(values: Iterable[float]) -> float | None:
            return math.fsum(values) / n if n else None

        return cls(
            n=n,
            pred_at_1=mean(s.scores.pred_at_1 for s in samples),
            pred_at_n=mean(s.scores.pred_at_n for s in samples),
            apg=mean(s.scores.apg for s in samples),
            maa=mean(s.scores.maa for s in samples),
            er=mean(s.scores.er for s in samples),
            unparsed=sum(s.unparsed for s in samples),
            missing=sum(s.missing for s in samples),
        )

    @property
    def metrics(self) -> tuple[float | None, ...]:
        return (self.pred_at_1, self.pred_at_n, self.apg, self.maa, self.er)

    def to_json(self) -> dict[str, Any]:
        return {
            "n": self.n,
            **dict(zip(METRIC_KEYS, self.metrics, strict=True)),
            "unparsed": self.unparsed,
            "missing": self.missing,
        }


@dataclass(frozen=True)
class EvaluationReport:
    """Dataset means overall and, when asked for, per difficulty level (all three levels, empty ones n=0)."""

    overall: GroupSummary
    by_difficulty: Mapping[str, GroupSummary] | None = None
    samples: tuple[ScoredSample, ...] = field(default=(), repr=False)

    def to_json(self) -> dict[str, Any]:
        """The ``maction evaluate --json`` object; safe for ``json.dumps(..., allow_nan=False)``."""
        out: dict[str, Any] = {"overall": self.overall.to_json()}
        if self.by_difficulty is not None:
            out["by_difficulty"] = {level: group.to_json() for level, group in self.by_difficulty.items()}
        return out

    def to_table(self) -> str:
        """A plain-text table in the paper's layout (three decimals), then the sample counts."""
        rows: list[tuple[str, GroupSummary]] = [("Overall", self.overall)]
        if self.by_difficulty is not None:
            rows += [(level.capitalize(), group) for level, group in self.by_difficulty.items()]
        header = ("", *_TABLE_HEADERS, "n")
        body = [
            (label, *("-" if v is None else f"{v:.3f}" for v in group.metrics), str(group.n))
            for label, group in rows
        ]
        widths = [max(len(row[i]) for row in (header, *body)) for i in range(len(header))]
        lines = [
            "  ".join(
                cell.ljust(w) if i == 0 else cell.rjust(w)
                for i, (cell, w) in enumerate(zip(row, widths, strict=True))
            )
            for row in (header, *body)
        ]
        lines.insert(1, "-" * len(lines[0]))
        o = self.overall
        lines.append(f"n = {o.n}, unparsed = {o.unparsed}, missing = {o.missing}")
        return "\n".join(lines)


def evaluate(
    predictions: Iterable[dict[str, Any]], gold: Mapping[str, GoldSample], *, by: str | None = None
) -> EvaluationReport:
    """Score every gold sample and average (SPEC §8).

    A gold id without a prediction is scored as an empty prediction and counted as ``missing``; a prediction
    whose id is not in ``gold`` raises ``UnknownPredictionId``, a repeated id ``DuplicatePredictionId``.
    ``by="difficulty"`` adds per-level means; every gold sample then needs a difficulty tag.
    """
    if by is not None and by not in GROUPINGS:
        raise ValueError(f"unknown grouping {by!r}; expected one of: {', '.join(GROUPINGS)}")
    for key, sample in gold.items():
        if key != sample.id:
            raise EvaluationError(f"gold mapping key {key!r} differs from its sample id {sample.id!r}")
    parsed: dict[str, ParsedPrediction] = {}
    for record in predictions:
        sample_id = _record_id(record)
        if sample_id not in gold:
            raise UnknownPredictionId(sample_id)
        if sample_id in parsed:
            raise DuplicatePredictionId(sample_id)
        parsed[sample_id] = parse_prediction(record)

    samples: list[ScoredSample] = []
    for sample_id, sample in gold.items():
        prediction = parsed.get(sample_id)
        actions = prediction.actions if prediction is not None else ()
        samples.append(
            ScoredSample(
                id=sample_id,
                difficulty=sample.difficulty,
                scores=score_sample(actions, sample.actions),
                missing=prediction is None,
                unparsed=prediction is not None and prediction.unparsed,
                issues=prediction.issues if prediction is not None else (),
            )
        )

    by_difficulty: dict[str, GroupSummary] | None = None
    if by == "difficulty":
        untagged = [s.id for s in samples if s.difficulty is None]
        if untagged:
            raise EvaluationError(
                f"{len(untagged)} gold sample(s) have no difficulty tag (first: {untagged[0]!r}); "
                "tag difficulty before grouping by it"
            )
        by_difficulty = {
            level: GroupSummary.of([s for s in samples if s.difficulty == level]) for level in DIFFICULTY_LEVELS
        }
    return EvaluationReport(overall=GroupSummary.of(samples), by_difficulty=by_difficulty, samples=tuple(samples))

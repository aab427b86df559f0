"""Ranked subsets of actions: the validated type, its text form, a forgiving parser and the protocol.

The text form is ``1.Move forward 2.Move forward-left 3.Stop``. ``parse_ranking`` reads what people and
models actually write and says what it could not read instead of guessing silently.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from pydantic import RootModel, model_validator

from schemas.actions import ACTIONS, Action, Judgement, TrafficSide, default_tie_order


class RankingError(ValueError):
    """A ranking or a set of judgements that breaks the protocol's rules."""


class Ranking(RootModel[tuple[Action, ...]]):
    """1–6 distinct actions in priority order (best first). Serialises as a list of canonical names."""

    model_config = {"frozen": True}

    @model_validator(mode="after")
    def _check(self) -> Ranking:
        actions = self.root
        if not actions:
            raise ValueError("a ranking needs at least one action")
        if len(set(actions)) != len(actions):
            raise ValueError("a ranking cannot list an action twice")
        return self

    @classmethod
    def of(cls, actions: Iterable[Action | str]) -> Ranking:
        return cls(tuple(Action(a) for a in actions))

    def __iter__(self) -> Iterator[Action]:  # type: ignore[override]
        return iter(self.root)

    def __len__(self) -> int:
        return len(self.root)

    def __getitem__(self, index: int) -> Action:
        return self.root[index]

    @property
    def top(self) -> Action:
        return self.root[0]

    @property
    def actions(self) -> tuple[Action, ...]:
        return self.root

    @property
    def names(self) -> list[str]:
        return [a.value for a in self.root]

    def as_set(self) -> frozenset[Action]:
        return frozenset(self.root)

    def format(self) -> str:
        return format_ranking(self.root)


def format_ranking(actions: Iterable[Action | str]) -> str:
    """``1.Move forward 2.Stop`` — the exact turn-3 text of the dataset."""
    return " ".join(f"{i}.{Action(a).value}" for i, a in enumerate(actions, start=1))


# ----------------------------------------------------------------------------------------------- parsing

# Phrases as word tuples after normalisation (lower case, hyphens and underscores read as spaces).
_PHRASES: dict[tuple[str, ...], Action] = {}
for _action, _variants in {
    Action.MOVE_FORWARD: ["move forward", "forward", "go forward", "move straight", "go straight", "straight"],
    Action.MOVE_FORWARD_LEFT: ["move forward left", "forward left", "go forward left", "move left forward"],
    Action.MOVE_FORWARD_RIGHT: ["move forward right", "forward right", "go forward right", "move right forward"],
    Action.TURN_LEFT: ["turn left", "left turn", "rotate left"],
    Action.TURN_RIGHT: ["turn right", "right turn", "rotate right"],
    Action.STOP: ["stop", "halt", "wait"],
}.items():
    for _v in _variants:
        _PHRASES[tuple(_v.split())] = _action
_LONGEST = max(len(p) for p in _PHRASES)
_FILLERS = {"and", "then", "or", "action", "actions", "the", "robot", "should"}
# "1." "1)" "1:" "1 -" "(1)" "#1" as list markers; a bare number standing alone is a marker too.
_NUMBERING = re.compile(r"(?:(?<=\s)|^)[(#]?\d{1,2}\s*(?:[.):\]]|\s-(?=\s)|-(?=\s)|(?=\s)|$)")
_SEPARATORS = re.compile(r"[,;\n\r|]+")
_WORD_CLEAN = re.compile(r"[^a-z\s]")


@dataclass
class ParseResult:
    """What ``parse_ranking`` read: the actions in order, and every problem it noticed on the way."""

    actions: tuple[Action, ...]
    issues: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return bool(self.actions) and not self.issues

    @property
    def ranking(self) -> Ranking:
        """The parsed ranking; raises ``RankingError`` when nothing was recognised."""
        if not self.actions:
            raise RankingError("; ".join(self.issues) or "no action recognised")
        return Ranking(self.actions)


def _segments(text: str) -> list[str]:
    text = text.replace("\u2013", "-").replace("\u2014", "-")
    text = re.sub(r"(\d)\.(?=[A-Za-z])", r"\1. ", text)  # "1.Move" -> "1. Move"
    parts: list[str] = []
    for chunk in _SEPARATORS.split(text):
        parts.extend(p for p in _NUMBERING.split(" " + chunk + " ") if p.strip())
    return parts


def _scan(segment: str) -> tuple[list[Action], list[str]]:
    words = _WORD_CLEAN.sub(" ", segment.lower().replace("-", " ").replace("_", " ")).split()
    found: list[Action] = []
    unknown: list[str] = []
    pending: list[str] = []
    i = 0
    while i < len(words):
        for n in range(min(_LONGEST, len(words) - i), 0, -1):
            action = _PHRASES.get(tuple(words[i : i + n]))
            if action is not None:
                break
        else:
            if words[i] not in _FILLERS:
                pending.append(words[i])
            elif pending:
                unknown.append(" ".join(pending))
                pending = []
            i += 1
            continue
        if pending:
            unknown.append(" ".join(pending))
            pending = []
        found.append(action)
        i += n
    if pending:
        unknown.append(" ".join(pending))
    return found, unknown


def parse_ranking(value: str | Sequence[str | Action] | None) -> ParseResult:
    """Read a ranking from ranked text (``1.Move forward 2.Stop``) or a list of names.

    Accepts numbering ``1.``, ``1)``, ``1 -`` or none; commas, semicolons or newlines between items; any case;
    ``forward left`` / ``forward-left`` / ``move forward left``; trailing punctuation. Unknown phrases and
    duplicates are reported as issues; duplicates keep their first occurrence.
    """
    if value is None:
        return ParseResult((), ["empty ranking"])
    items: list[str]
    if isinstance(value, str):
        items = _segments(value)
    else:
        items = [v.value if isinstance(v, Action) else str(v) for v in value]
    actions: list[Action] = []
    issues: list[str] = []
    for item in items:
        found, unknown = _scan(item)
        issues.extend(f"unknown phrase {u!r}" for u in unknown)
        for action in found:
            if action in actions:
                issues.append(f"duplicate {action.value!r} ignored")
            else:
                actions.append(action)
    if not actions:
        issues.append("no action recognised")
    return ParseResult(tuple(actions), issues)


# ---------------------------------------------------------------------------------------------- protocol

_COMFORT_RANK = {Judgement.COMFORTABLE: 0, Judgement.UNCOMFORTABLE: 1}


def full_tie_order(
    tie_order: Sequence[Action | str] | None, traffic_side: TrafficSide | str = TrafficSide.KEEP_RIGHT
) -> tuple[Action, ...]:
    """Complete a (possibly partial) tie order: the given actions first, the traffic-side default after."""
    given = [Action(a) for a in (tie_order or ())]
    if len(set(given)) != len(given):
        raise RankingError("the tie order lists an action twice")
    return tuple(given) + tuple(a for a in default_tie_order(traffic_side) if a not in given)


def _check_judgements(judgements: Mapping[Any, Any]) -> dict[Action, Judgement]:
    checked = {Action(a): Judgement(j) for a, j in judgements.items()}
    missing = [a.value for a in ACTIONS if a not in checked]
    if missing:
        raise RankingError(f"no judgement for {', '.join(missing)}")
    return checked


def protocol_key(action: Action, judgement: Judgement, tie_position: int) -> tuple[int, int, int]:
    """Sort key of the protocol: comfort class, then efficiency tier, then the tie order."""
    return (_COMFORT_RANK[judgement], action.tier, tie_position)


def derive_ranking(
    judgements: Mapping[Any, Any],
    tie_order: Sequence[Action | str] | None = None,
    traffic_side: TrafficSide | str = TrafficSide.KEEP_RIGHT,
) -> Ranking:
    """The ranking the protocol implies: excluded actions out, comfortable before uncomfortable, then
    efficiency tier, then the tie order (the annotator's, else the traffic side's default)."""
    checked = _check_judgements(judgements)
    order = full_tie_order(tie_order, traffic_side)
    position = {a: i for i, a in enumerate(order)}
    kept = [a for a in ACTIONS if checked[a] is not Judgement.EXCLUDED]
    if not kept:
        raise RankingError("every action is excluded: mark Stop as needed when nothing else is feasible")
    kept.sort(key=lambda a: protocol_key(a, checked[a], position[a]))
    return Ranking(tuple(kept))


def protocol_deviations(ranking: Ranking | Sequence[Action | str], judgements: Mapping[Any, Any]) -> list[str]:
    """What in ``ranking`` contradicts the judgements (empty when it follows the protocol).

    Orders within one comfort class and efficiency tier are free (tie-breaks), so only the set and the
    class/tier order are checked.
    """
    checked = _check_judgements(judgements)
    actions = [Action(a) for a in ranking]
    problems = [f"{a.value} is ranked but judged excluded" for a in actions if checked[a] is Judgement.EXCLUDED]
    feasible = {a for a, j in checked.items() if j is not Judgement.EXCLUDED}
    problems += [f"{a.value} is feasible but not ranked" for a in ACTIONS if a in feasible and a not in actions]
    ranked = [a for a in actions if a in feasible]
    for before, after in itertools.pairwise(ranked):
        kb = protocol_key(before, checked[before], 0)[:2]
        ka = protocol_key(after, checked[after], 0)[:2]
        if kb > ka:
            problems.append(f"{after.value} should rank above {before.value}")
    return problems

"""Two simulated annotators who start from the protocol answer and make human-like slips.

Slips are likelier where the call is close (a person just inside or outside comfort distance) than where it is
clear-cut, so disagreement concentrates on genuinely ambiguous scenes the way it does with people. Each
annotator's ranking is derived from its own judgements, so every answer passes protocol validation.
"""

from __future__ import annotations

import math
import random
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from curation.synth.protocol import TRAFFIC_SIDE, ActionOutcome
from schemas import (
    ACTIONS,
    Action,
    CrowdDensity,
    Judgement,
    Ranking,
    SceneAttributes,
    StaticObstacles,
    TrafficSide,
    default_tie_order,
    derive_ranking,
)

ANNOTATORS = ("sim_annotator_a", "sim_annotator_b")
"""Names of the simulated annotators; annotator k writes with wording k + 1."""


@dataclass(frozen=True)
class SceneAnswer:
    """The protocol's answer for one scene, plus how clear-cut each judgement is."""

    outcomes: Mapping[Action, ActionOutcome]
    ranking: Ranking
    attributes: SceneAttributes
    scene_description: str
    motion_prediction: str

    @property
    def judgements(self) -> dict[Action, Judgement]:
        return {action: outcome.judgement for action, outcome in self.outcomes.items()}


@dataclass(frozen=True)
class SimulatedAnnotation:
    """One simulated annotator's answer, shaped like a line of an annotation import file."""

    annotator: str
    judgements: Mapping[Action, Judgement]
    tie_order: tuple[Action, ...]
    ranking: Ranking
    attributes: SceneAttributes
    scene_description: str
    motion_prediction: str
    active_seconds: float

    def record(self, file_name: str) -> dict[str, Any]:
        return {
            "annotator": self.annotator,
            "file_name": file_name,
            "ranking": self.ranking.names,
            "judgements": {action.value: self.judgements[action].value for action in ACTIONS},
            "tie_order": [action.value for action in self.tie_order],
            "scene_description": self.scene_description,
            "motion_prediction": self.motion_prediction,
            **self.attributes.model_dump(mode="json"),
            "active_seconds": self.active_seconds,
        }


def _slip_weight(margin: float) -> float:
    """About 2 for a borderline call, falling to 0.3 for a clear-cut one (margin in metres)."""
    return 0.3 + 1.7 * math.exp(-max(margin, 0.0) / 0.3)


def _judge_like_a_person(
    outcomes: Mapping[Action, ActionOutcome], noise: float, rng: random.Random
) -> dict[Action, Judgement]:
    judgements = {}
    for action, outcome in outcomes.items():
        judgement = outcome.judgement
        p = min(1.0, noise * _slip_weight(outcome.margin))
        if action is Action.STOP:
            if judgement is Judgement.EXCLUDED and rng.random() < noise * 0.35:
                judgement = Judgement.UNCOMFORTABLE  # adds Stop as a fallback nobody needed
            elif judgement is not Judgement.EXCLUDED and rng.random() < p * 0.5:
                judgement = (
                    Judgement.COMFORTABLE if judgement is Judgement.UNCOMFORTABLE else Judgement.UNCOMFORTABLE
                )
        elif judgement is Judgement.COMFORTABLE and rng.random() < p * 0.6:
            judgement = Judgement.EXCLUDED if rng.random() < 0.12 else Judgement.UNCOMFORTABLE
        elif judgement is Judgement.UNCOMFORTABLE and rng.random() < p * 0.6:
            judgement = Judgement.COMFORTABLE if rng.random() < 0.6 else Judgement.EXCLUDED
        elif judgement is Judgement.EXCLUDED:
            share = 0.4 if outcome.cause == "pedestrian" else 0.15
            if rng.random() < p * share:
                judgement = Judgement.UNCOMFORTABLE
        judgements[action] = judgement
    moves = [judgements[a] for a in ACTIONS if a is not Action.STOP]
    if judgements[Action.STOP] is Judgement.EXCLUDED and Judgement.COMFORTABLE not in moves:
        everything_out = all(j is Judgement.EXCLUDED for j in moves)
        judgements[Action.STOP] = Judgement.COMFORTABLE if everything_out else Judgement.UNCOMFORTABLE
    return judgements


def _shift(values: list[Any], current: Any, rng: random.Random) -> Any:
    i = values.index(current)
    j = i + rng.choice((-1, 1))
    return values[min(max(j, 0), len(values) - 1)]


def _observe_like_a_person(attributes: SceneAttributes, noise: float, rng: random.Random) -> SceneAttributes:
    """Counting people and routes is where annotators differ most; the environment is never misread."""
    changed: dict[str, Any] = {}
    if rng.random() < noise * 0.8:
        changed["influential_pedestrians"] = max(
            0, (attributes.influential_pedestrians or 0) + rng.choice((-1, 1))
        )
    if rng.random() < noise * 0.4:
        changed["crowd_density"] = _shift(list(CrowdDensity), attributes.crowd_density, rng)
    if rng.random() < noise * 0.3:
        changed["static_obstacles"] = _shift(list(StaticObstacles), attributes.static_obstacles, rng)
    if rng.random() < noise * 0.25:
        changed["route_options"] = max(1, (attributes.route_options or 1) + rng.choice((-1, 1)))
    return attributes.model_copy(update=changed)


def simulate_annotation(
    annotator: int, answer: SceneAnswer, texts: tuple[str, str], noise: float, rng: random.Random
) -> SimulatedAnnotation:
    """Annotator number ``annotator`` (0 or 1) answering one scene; with ``noise`` 0 it equals the reference."""
    judgements = _judge_like_a_person(answer.outcomes, noise, rng)
    other_side = TrafficSide.KEEP_LEFT if TRAFFIC_SIDE is TrafficSide.KEEP_RIGHT else TrafficSide.KEEP_RIGHT
    tie_order = default_tie_order(other_side if rng.random() < noise * 0.5 else TRAFFIC_SIDE)
    attributes = _observe_like_a_person(answer.attributes, noise, rng)
    effort = 1.0 + 0.12 * (attributes.influential_pedestrians or 0) + 0.1 * ((attributes.route_options or 1) - 1)
    seconds = round(24.0 * effort * rng.lognormvariate(0.0, 0.35), 1)
    return SimulatedAnnotation(
        annotator=ANNOTATORS[annotator],
        judgements=judgements,
        tie_order=tie_order,
        ranking=derive_ranking(judgements, tie_order, TRAFFIC_SIDE),
        attributes=attributes,
        scene_description=texts[0],
        motion_prediction=texts[1],
        active_seconds=seconds,
    )

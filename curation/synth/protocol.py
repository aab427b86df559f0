"""The protocol answer a scene's geometry implies: swept action corridors, judgements, scene attributes.

Feasibility (collision, leaving walkable ground) and comfort (distance kept from people, with their predicted
motion) are measured along each action's swept path, then ``derive_ranking`` orders the actions exactly as the
annotation protocol does.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from curation.difficulty import tag_difficulty
from curation.synth.scene import Scene
from schemas import (
    ACTIONS,
    Action,
    CrowdDensity,
    Judgement,
    Ranking,
    SceneAttributes,
    StaticObstacles,
    TrafficSide,
    derive_ranking,
)

ROBOT_RADIUS = 0.35
PEDESTRIAN_RADIUS = 0.25
COLLISION_DISTANCE = ROBOT_RADIUS + PEDESTRIAN_RADIUS + 0.05
"""Centre distance below which the robot's swept corridor touches a person (infeasible)."""
COLLISION_HORIZON = 2.0
"""Seconds ahead in which a predicted contact makes an action infeasible; later conflicts people resolve
themselves by giving way, so they only make the action uncomfortable."""
REACTION_SECONDS = 1.2
"""People walk on unchanged for about this long before they react to the robot (for feasibility only)."""
COMFORT_DISTANCE = 1.25
"""Centre distance below which passing a person is feasible but socially uncomfortable."""
INFLUENCE_DISTANCE = 1.8
"""A person who comes this close to any candidate corridor influences the action choice."""
GROUND_MARGIN = 0.25
"""The robot centre must stay this far inside walkable ground (the rest of its body may overhang a curb)."""
TRAFFIC_SIDE = TrafficSide.KEEP_RIGHT


# ------------------------------------------------------------------------------------------ action corridors


@dataclass(frozen=True)
class PathPoint:
    t: float
    x: float
    z: float


def _swept_path(
    turn: float, radius: float, straight: float, speed: float, step: float = 0.2
) -> tuple[PathPoint, ...]:
    """Robot centre over time for an arc of ``turn`` radians (negative left) followed by a straight run."""
    arc = abs(turn) * radius
    total = arc + straight
    points = []
    for i in range(int(total / step) + 1):
        s = i * step
        if s <= arc and turn:
            angle = s / radius
            x, z, heading = radius * (1 - math.cos(angle)), radius * math.sin(angle), angle
        else:
            heading = abs(turn)
            x0, z0 = (radius * (1 - math.cos(heading)), radius * math.sin(heading)) if turn else (0.0, 0.0)
            rest = s - arc
            x, z = x0 + rest * math.sin(heading), z0 + rest * math.cos(heading)
        points.append(PathPoint(s / speed, math.copysign(x, turn) if turn else 0.0, z))
    return tuple(points)


ACTION_PATHS: Mapping[Action, tuple[PathPoint, ...]] = MappingProxyType(
    {
        Action.MOVE_FORWARD: _swept_path(0.0, 1.0, 3.2, 1.0),
        Action.MOVE_FORWARD_LEFT: _swept_path(-math.radians(30), 2.0, 2.0, 1.0),
        Action.MOVE_FORWARD_RIGHT: _swept_path(math.radians(30), 2.0, 2.0, 1.0),
        Action.TURN_LEFT: _swept_path(-math.radians(80), 1.2, 1.2, 0.8),
        Action.TURN_RIGHT: _swept_path(math.radians(80), 1.2, 1.2, 0.8),
    }
)
"""Where the robot's centre goes during each moving action (3–3.6 s at walking pace)."""
STOP_SECONDS = tuple(i * 0.25 for i in range(13))


@dataclass(frozen=True)
class ActionOutcome:
    """The protocol's verdict on one action and why; ``margin`` (m) says how clear-cut the verdict is."""

    action: Action
    judgement: Judgement
    cause: str  # clear | pedestrian | obstacle | ground | not needed | waiting
    clearance: float  # closest approach to any pedestrian over the horizon (inf without people)
    pedestrian: int | None  # index of the pedestrian that decided it
    obstacle: int | None
    margin: float


def _closest_pedestrian(
    scene: Scene, path: tuple[PathPoint, ...], until: float = math.inf, walking: float = math.inf
) -> tuple[float, int | None]:
    """Closest approach of any person to the robot following ``path`` up to ``until`` seconds; people walk
    on for ``walking`` seconds and then wait."""
    best, who = math.inf, None
    for index, person in enumerate(scene.pedestrians):
        for p in path:
            if p.t > until:
                break
            px, pz = person.at(min(p.t, walking))
            d = math.hypot(p.x - px, p.z - pz)
            if d < best:
                best, who = d, index
    return best, who


def _judge_move(scene: Scene, action: Action) -> ActionOutcome:
    path = ACTION_PATHS[action]
    ground = min(scene.ground_slack(p.x, p.z) for p in path) - GROUND_MARGIN
    obstacle_gap, blocker = math.inf, None
    for index, thing in enumerate(scene.obstacles):
        gap = min(thing.distance_to(p.x, p.z) for p in path) - ROBOT_RADIUS
        if gap < obstacle_gap:
            obstacle_gap, blocker = gap, index
    clearance, person = _closest_pedestrian(scene, path)
    contact, in_the_way = _closest_pedestrian(scene, path, COLLISION_HORIZON, REACTION_SECONDS)
    if ground < 0:
        return ActionOutcome(action, Judgement.EXCLUDED, "ground", clearance, None, None, -ground)
    if obstacle_gap < 0:
        return ActionOutcome(action, Judgement.EXCLUDED, "obstacle", clearance, None, blocker, -obstacle_gap)
    physical = min(ground, obstacle_gap)
    if contact < COLLISION_DISTANCE:
        margin = min(COLLISION_DISTANCE - contact, physical)
        return ActionOutcome(action, Judgement.EXCLUDED, "pedestrian", contact, in_the_way, None, margin)
    if clearance < COMFORT_DISTANCE:
        margin = min(contact - COLLISION_DISTANCE, COMFORT_DISTANCE - clearance, physical)
        return ActionOutcome(action, Judgement.UNCOMFORTABLE, "pedestrian", clearance, person, None, margin)
    margin = min(clearance - COMFORT_DISTANCE, physical)
    return ActionOutcome(action, Judgement.COMFORTABLE, "clear", clearance, person, None, margin)


def stationary_clearance(scene: Scene) -> tuple[float, int | None]:
    """Closest any pedestrian comes to the robot if it stays where it is."""
    return _closest_pedestrian(scene, tuple(PathPoint(t, 0.0, 0.0) for t in STOP_SECONDS))


def judge_actions(scene: Scene) -> dict[Action, ActionOutcome]:
    """Protocol steps 1–2 from geometry: feasibility, then comfort; Stop only when needed or as fallback."""
    outcomes = {action: _judge_move(scene, action) for action in ACTION_PATHS}
    moves = list(outcomes.values())
    if any(o.judgement is Judgement.COMFORTABLE for o in moves):
        best = max(o.margin for o in moves if o.judgement is Judgement.COMFORTABLE)
        outcomes[Action.STOP] = ActionOutcome(
            Action.STOP, Judgement.EXCLUDED, "not needed", math.inf, None, None, best
        )
    else:
        clearance, person = stationary_clearance(scene)
        comfortable = clearance >= COMFORT_DISTANCE or all(o.judgement is Judgement.EXCLUDED for o in moves)
        judgement = Judgement.COMFORTABLE if comfortable else Judgement.UNCOMFORTABLE
        margin = abs(clearance - COMFORT_DISTANCE) if math.isfinite(clearance) else 1.0
        outcomes[Action.STOP] = ActionOutcome(Action.STOP, judgement, "waiting", clearance, person, None, margin)
    return {action: outcomes[action] for action in ACTIONS}


def reference_ranking(judgements: Mapping[Action, Judgement]) -> Ranking:
    return derive_ranking(judgements, traffic_side=TRAFFIC_SIDE)


# ----------------------------------------------------------------------------------------- scene attributes


def influential_pedestrians(scene: Scene) -> tuple[int, ...]:
    """Indices of the people who come near any candidate corridor (or the robot standing still)."""
    corridors = [*ACTION_PATHS.values(), tuple(PathPoint(t, 0.0, 0.0) for t in STOP_SECONDS)]
    chosen = []
    for index, person in enumerate(scene.pedestrians):
        for path in corridors:
            if any(math.dist((p.x, p.z), person.at(p.t)) < INFLUENCE_DISTANCE for p in path):
                chosen.append(index)
                break
    return tuple(chosen)


def crowd_density(people: int) -> CrowdDensity:
    if people == 0:
        return CrowdDensity.NONE
    if people <= 2:
        return CrowdDensity.SPARSE
    if people <= 5:
        return CrowdDensity.MODERATE
    return CrowdDensity.DENSE


def static_obstacle_level(count: int) -> StaticObstacles:
    if count == 0:
        return StaticObstacles.NONE
    return StaticObstacles.SOME if count <= 2 else StaticObstacles.CLUTTERED


def scene_attributes(scene: Scene) -> SceneAttributes:
    return SceneAttributes(
        environment=scene.environment,
        crowd_density=crowd_density(len(scene.pedestrians)),
        route_options=scene.route_options(),
        influential_pedestrians=len(influential_pedestrians(scene)),
        static_obstacles=static_obstacle_level(len(scene.obstacles)),
    )


def difficulty_factors(attributes: SceneAttributes) -> tuple[str, ...]:
    """The paper's difficulty factors that fire (default thresholds); used to steer the generated mix."""
    return tag_difficulty(attributes).factors


def difficulty_level(attributes: SceneAttributes) -> str:
    return tag_difficulty(attributes).level.value

"""Templated turn-1 (scene observation) and turn-2 (motion prediction) answers, written from the geometry.

Several wordings exist so that two simulated annotators describe the same scene in their own words while
saying the same things; wording 0 is the reference.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from curation.synth.protocol import ActionOutcome, influential_pedestrians
from curation.synth.scene import Motion, Pedestrian, Scene
from schemas import Action, Environment, Judgement


@dataclass(frozen=True)
class Wording:
    """One annotator's way of putting things."""

    person: str
    people: str
    visible: str  # "{count} {people} {visible}:"
    motions: Mapping[Motion, str]
    close: str
    medium: str
    far: str
    outdoor: str
    indoor: str
    no_people: str
    no_obstacles: str
    unaffected: str  # "{count} ... will not affect the robot."


WORDINGS: tuple[Wording, ...] = (
    Wording(
        person="pedestrian",
        people="pedestrians",
        visible="are visible",
        motions={
            Motion.TOWARD: "walking toward the robot",
            Motion.AWAY: "walking away",
            Motion.CROSSING_LEFT: "crossing from right to left",
            Motion.CROSSING_RIGHT: "crossing from left to right",
            Motion.STANDING: "standing still",
        },
        close="close",
        medium="at medium distance",
        far="far",
        outdoor="Outdoor paved walkway between lawns",
        indoor="Indoor corridor",
        no_people="No pedestrians are visible.",
        no_obstacles="No static obstacles are on the walkway.",
        unaffected="will not affect the robot",
    ),
    Wording(
        person="person",
        people="people",
        visible="can be seen",
        motions={
            Motion.TOWARD: "approaching the robot",
            Motion.AWAY: "heading away from the robot",
            Motion.CROSSING_LEFT: "walking across to the left",
            Motion.CROSSING_RIGHT: "walking across to the right",
            Motion.STANDING: "standing",
        },
        close="near",
        medium="a few metres away",
        far="in the distance",
        outdoor="An outdoor footpath across a lawn",
        indoor="A corridor inside a building",
        no_people="There are no people in view.",
        no_obstacles="The walkway is free of obstacles.",
        unaffected="will not get in the way",
    ),
    Wording(
        person="pedestrian",
        people="pedestrians",
        visible="in view",
        motions={
            Motion.TOWARD: "coming toward us",
            Motion.AWAY: "moving away from us",
            Motion.CROSSING_LEFT: "crossing the path leftward",
            Motion.CROSSING_RIGHT: "crossing the path rightward",
            Motion.STANDING: "not moving",
        },
        close="nearby",
        medium="in the middle distance",
        far="far away",
        outdoor="Outdoor walkway through a park",
        indoor="Indoor hallway",
        no_people="Nobody is around.",
        no_obstacles="Nothing is blocking the walkway.",
        unaffected="should not interfere",
    ),
)

_NUMBERS = (
    "no",
    "one",
    "two",
    "three",
    "four",
    "five",
    "six",
    "seven",
    "eight",
    "nine",
    "ten",
    "eleven",
    "twelve",
)
_OBSTACLE_NAMES = {
    "bin": "bin",
    "bench": "bench",
    "bollard": "bollard",
    "planter": "planter",
    "cone": "traffic cone",
    "crate": "box",
    "wet_floor_sign": "wet-floor sign",
    "trolley": "trolley",
}


def _count(n: int) -> str:
    return _NUMBERS[n] if n < len(_NUMBERS) else str(n)


def _side(x: float) -> str:
    return "on the left" if x < -0.6 else "on the right" if x > 0.6 else "directly ahead"


def _where(x: float, z: float, words: Wording) -> str:
    distance = words.close if z < 4 else words.medium if z < 9 else words.far
    return f"{distance} {_side(x)}"


def _routes(scene: Scene) -> str:
    surface = "path" if scene.environment is Environment.OUTDOOR else "corridor"
    sides = [("left" if b.heading < 0 else "right", abs(b.heading) < 1.0) for b in scene.visible_branches()]
    ahead = scene.main_continues()
    if not sides:
        return f"a single route straight ahead along the {surface}"
    kinds = {side: ("branch" if fork else f"side {surface}") for side, fork in sides}
    metres = max(1, round(min(b.z for b in scene.visible_branches())))
    if not ahead:
        if len(kinds) == 2:
            return f"a T-junction about {metres} m ahead with routes to the left and right"
        side = next(iter(kinds))
        return f"the {surface} turning {side} about {metres} m ahead"
    if len(kinds) == 2:
        return f"three routes: straight ahead, and side {surface}s to the left and right about {metres} m ahead"
    side, kind = next(iter(kinds.items()))
    return f"two routes: straight ahead, or a {kind} to the {side} about {metres} m ahead"


def _people(scene: Scene, words: Wording) -> str:
    if not scene.pedestrians:
        return words.no_people
    groups: dict[tuple[str, str], int] = {}
    for person in sorted(scene.pedestrians, key=lambda p: p.z):
        key = (_where(person.x, person.z, words), words.motions[person.motion])
        groups[key] = groups.get(key, 0) + 1
    parts = [f"{_count(n)} {where} {motion}" for (where, motion), n in groups.items()]
    total = len(scene.pedestrians)
    noun = words.person if total == 1 else words.people
    verb = words.visible.replace("are ", "is ") if total == 1 else words.visible
    return f"{_count(total).capitalize()} {noun} {verb}: {'; '.join(parts)}."


def _obstacles(scene: Scene, words: Wording) -> str:
    if not scene.obstacles:
        return words.no_obstacles
    main = scene.main
    parts = []
    for thing in sorted(scene.obstacles, key=lambda o: o.z):
        across = (thing.x - main.x) * math.cos(main.heading) - (thing.z - main.z) * math.sin(main.heading)
        if abs(across) > main.width / 2 - 0.75:
            place = "on the left edge" if across < 0 else "on the right edge"
        else:
            side = "on the left" if across < 0 else "on the right"
            place = "in the middle of the walkway" if abs(across) < 0.5 else f"{side} of the walkway"
        name = _OBSTACLE_NAMES.get(thing.kind, thing.kind)
        article = "an" if name[0] in "aeiou" else "a"
        parts.append(f"{article} {name} {place} about {max(1, round(thing.z))} m ahead")
    noun = "Static obstacle" if len(parts) == 1 else "Static obstacles"
    return f"{noun}: {', '.join(parts)}."


def describe_scene(scene: Scene, wording: int = 0) -> str:
    """Turn 1: where the walkway goes, who is where doing what, and what stands in the way."""
    words = WORDINGS[wording % len(WORDINGS)]
    opening = words.outdoor if scene.environment is Environment.OUTDOOR else words.indoor
    return f"{opening} with {_routes(scene)}. {_people(scene, words)} {_obstacles(scene, words)}"


def _forecast(person: Pedestrian, words: Wording) -> str:
    motion = person.motion
    if motion is Motion.TOWARD:
        seconds = person.z / max(-person.vz, 0.1)
        x_then = person.x + person.vx * seconds
        if abs(x_then) < 0.8:
            return (
                f"is {words.motions[motion]} head-on and will reach the robot in about {max(1, round(seconds))} s"
            )
        side = "left" if x_then < 0 else "right"
        return (
            f"is {words.motions[motion]} and will pass on the robot's {side} in about {max(1, round(seconds))} s"
        )
    if motion is Motion.AWAY:
        if person.vz < 0.9:
            return f"is {words.motions[motion]} more slowly than the robot, which would catch up"
        return f"is {words.motions[motion]} and will stay ahead of the robot"
    if motion in (Motion.CROSSING_LEFT, Motion.CROSSING_RIGHT):
        seconds = -person.x / person.vx
        if seconds > 0:
            return (
                f"is {words.motions[motion]} and will cross the robot's path in about {max(1, round(seconds))} s"
            )
        side = "left" if person.vx < 0 else "right"
        return f"has already crossed the robot's path and is moving off to the {side}"
    return f"is {words.motions[motion]} and will probably stay where they are"


def predict_motion(scene: Scene, outcomes: Mapping[Action, ActionOutcome], wording: int = 0) -> str:
    """Turn 2: what the people who matter will do next, and what that means for going straight ahead."""
    words = WORDINGS[wording % len(WORDINGS)]
    if not scene.pedestrians:
        return f"{words.no_people} Nothing is expected to move into the robot's path."
    chosen = sorted(
        influential_pedestrians(scene), key=lambda i: math.hypot(scene.pedestrians[i].x, scene.pedestrians[i].z)
    )
    sentences = []
    for index in chosen:
        person = scene.pedestrians[index]
        subject = f"The {words.person} {_where(person.x, person.z, words)}"
        sentences.append(f"{subject} {_forecast(person, words)}.")
    others = len(scene.pedestrians) - len(chosen)
    if not chosen and others == 1:
        sentences.append(f"The only {words.person} is not expected to come near the robot's path.")
    elif not chosen:
        sentences.append(f"None of the {_count(others)} {words.people} is expected to come near the robot's path.")
    elif others == 1:
        sentences.append(f"The other {words.person} {words.unaffected}.")
    elif others:
        sentences.append(f"The other {_count(others)} {words.people} {words.unaffected}.")
    forward = outcomes[Action.MOVE_FORWARD]
    if forward.cause == "pedestrian" and forward.judgement is Judgement.EXCLUDED:
        sentences.append("The way straight ahead will be blocked by people.")
    elif forward.judgement is Judgement.UNCOMFORTABLE:
        sentences.append("Going straight ahead would pass uncomfortably close to someone.")
    return " ".join(sentences)

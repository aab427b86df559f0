"""Random but plausible walkway layouts, played forward as short camera sequences.

A sequence is one place (layout, colours, people) seen from a robot that creeps forward while people walk, so
consecutive frames are near-duplicates — which is why real datasets split by sequence. Each sequence first
draws a difficulty plan (which of the paper's three factors should fire) so the generated mix resembles the
paper's; the layout is redrawn until its first frame matches the plan.
"""

from __future__ import annotations

import math
import random
from collections.abc import Mapping
from dataclasses import dataclass

from curation.difficulty import ENVIRONMENT, PEDESTRIANS, ROAD_NETWORK
from curation.synth.protocol import difficulty_factors, judge_actions, scene_attributes
from curation.synth.scene import Camera, Decoration, Obstacle, Pedestrian, Scene, SceneStyle, Strip
from schemas import Action, Environment, Judgement

DIFFICULTY_SHARES = {"easy": 0.37, "medium": 0.37, "difficult": 0.26}
"""Target mix of difficulty levels, as in the paper's test set (29 easy, 29 medium, 21 difficult of 79)."""
ALL_FACTORS_SHARE = 0.27
"""Share of difficult sequences that show all three factors rather than two."""
FRAME_SECONDS = 0.5
ROBOT_STEP = 0.35
OUTDOOR_SHARE = 0.65
_PLAN_ATTEMPTS = 40
_FACTORS = (ROAD_NETWORK, PEDESTRIANS, ENVIRONMENT)

Color = tuple[int, int, int]


def _jitter(rng: random.Random, color: Color, amount: int = 14) -> Color:
    r, g, b = (max(0, min(255, c + rng.randint(-amount, amount))) for c in color)
    return r, g, b


def _style(rng: random.Random, environment: Environment) -> SceneStyle:
    if environment is Environment.OUTDOOR:
        path = rng.choice([(150, 150, 146), (112, 112, 116), (164, 110, 92), (190, 176, 146), (140, 132, 120)])
        return SceneStyle(
            sky=(_jitter(rng, (96, 150, 214)), _jitter(rng, (206, 224, 240))),
            ground=_jitter(rng, rng.choice([(88, 138, 62), (104, 146, 70), (120, 140, 72)])),
            path=_jitter(rng, path, 10),
            edge=_jitter(rng, (196, 194, 186), 10),
            wall=(0, 0, 0),
            ceiling=(0, 0, 0),
            backdrop=rng.choice(["trees", "buildings", "mixed"]),
            texture_seed=rng.getrandbits(32),
        )
    wall = rng.choice([(214, 206, 188), (190, 204, 214), (222, 222, 216), (200, 190, 170), (176, 196, 180)])
    floor = rng.choice([(150, 140, 128), (120, 124, 130), (176, 160, 130), (132, 112, 92), (168, 170, 172)])
    return SceneStyle(
        sky=((0, 0, 0), (0, 0, 0)),
        ground=_jitter(rng, floor, 10),
        path=_jitter(rng, floor, 10),
        edge=_jitter(rng, (90, 84, 80), 10),
        wall=_jitter(rng, wall, 10),
        ceiling=_jitter(rng, (232, 232, 228), 8),
        backdrop=rng.choice(["tiles", "plain"]),
        texture_seed=rng.getrandbits(32),
    )


def _walkway(rng: random.Random, environment: Environment, with_routes: bool) -> tuple[Strip, ...]:
    outdoor = environment is Environment.OUTDOOR
    width = rng.uniform(2.6, 5.2) if outdoor else rng.uniform(2.4, 3.8)
    centre = rng.uniform(-0.22, 0.22) * width
    heading = rng.uniform(-0.05, 0.05)
    if not with_routes:
        return (Strip(centre, -5.0, heading, 90.0, width),)
    layouts = ["side", "cross", "t_junction"] + (["fork", "fork"] if outdoor else [])
    layout = rng.choice(layouts)
    branch_width = width * rng.uniform(0.75, 1.0)
    junction = rng.uniform(3.5, 11.0)
    sides = {"cross": (-1, 1), "t_junction": (-1, 1)}.get(layout, (rng.choice((-1, 1)),))
    if layout == "fork":
        angles = [s * rng.uniform(0.45, 0.8) for s in sides]
    else:
        angles = [s * rng.uniform(1.35, math.pi / 2) for s in sides]
    length = 90.0 if layout != "t_junction" else junction + 5.0 + branch_width / 2
    main = Strip(centre, -5.0, heading, length, width)
    jx, jz = main.point(junction + 5.0)
    branches = tuple(Strip(jx, jz, a, 40.0, branch_width) for a in angles)
    return (main, *branches)


def _person(rng: random.Random, x: float, z: float, vx: float, vz: float) -> Pedestrian:
    skin = rng.choice([(236, 200, 170), (210, 164, 124), (170, 120, 84), (116, 80, 56), (246, 214, 190)])
    hair = rng.choice([(40, 30, 24), (90, 60, 36), (20, 20, 20), (180, 150, 90), (140, 140, 140)])
    shirt = (rng.randint(20, 235), rng.randint(20, 235), rng.randint(20, 235))
    trousers = rng.choice([(40, 44, 70), (30, 30, 34), (90, 80, 66), (60, 80, 110), (120, 110, 100)])
    return Pedestrian(x, z, vx, vz, rng.uniform(1.55, 1.9), shirt, trousers, skin, hair, rng.uniform(0, math.tau))


def _walker(rng: random.Random, main: Strip, near: bool) -> Pedestrian:
    """A pedestrian on the main path; near ones are placed where they can matter to the robot."""
    usable = max(main.width / 2 - 0.4, 0.3)
    kind = rng.choices(["toward", "away", "crossing", "standing"], weights=[0.36, 0.26, 0.24, 0.14])[0]
    along = rng.uniform(2.0, 9.0) if near else rng.uniform(12.0, 34.0)
    speed = rng.uniform(0.8, 1.4)
    # People keep to their right: oncoming walkers mostly pass on the robot's left, others walk on the right.
    inner = min(0.45, usable)
    keep_right = rng.uniform(inner, usable) if rng.random() < 0.72 else rng.uniform(-usable, inner)
    if kind == "toward":
        x, z = main.point(along + 5.0, -keep_right)
        return _person(rng, x, z, rng.uniform(-0.12, 0.12), -speed)
    if kind == "away":
        x, z = main.point(along + 5.0, keep_right)
        return _person(rng, x, z, rng.uniform(-0.12, 0.12), speed * 0.8)
    if kind == "crossing":
        direction = rng.choice((-1, 1))
        x, z = main.point(along + 5.0, -direction * rng.uniform(0.3, usable + 0.6))
        return _person(rng, x, z, direction * speed, rng.uniform(-0.1, 0.1))
    x, z = main.point(along + 5.0, rng.choice((-1, 1)) * usable * rng.uniform(0.4, 1.0))
    return _person(rng, x, z, 0.0, 0.0)


_OBSTACLE_KINDS = {
    Environment.OUTDOOR: ("bin", "bench", "bollard", "planter", "cone", "crate"),
    Environment.INDOOR: ("crate", "bin", "wet_floor_sign", "trolley", "planter"),
}
_OBSTACLE_SHAPES: dict[str, tuple[float, float, float, tuple[Color, ...]]] = {
    # kind: half width, half depth, height, colours
    "bin": (0.27, 0.27, 0.95, ((46, 84, 56), (70, 70, 74), (40, 64, 120))),
    "bench": (0.28, 0.85, 0.85, ((128, 84, 50), (104, 70, 44))),
    "bollard": (0.09, 0.09, 0.95, ((90, 90, 94), (200, 160, 40))),
    "planter": (0.45, 0.45, 0.55, ((150, 146, 138), (120, 96, 80))),
    "cone": (0.18, 0.18, 0.7, ((236, 110, 30),)),
    "crate": (0.32, 0.3, 0.6, ((170, 128, 80), (150, 110, 66))),
    "wet_floor_sign": (0.2, 0.16, 0.62, ((240, 206, 40),)),
    "trolley": (0.35, 0.5, 0.95, ((90, 96, 110), (70, 110, 140))),
}


def _obstacle(rng: random.Random, environment: Environment, main: Strip) -> Obstacle:
    kind = rng.choice(_OBSTACLE_KINDS[environment])
    half_w, half_d, height, colors = _OBSTACLE_SHAPES[kind]
    scale = rng.uniform(0.9, 1.1)
    along = rng.uniform(7.0, 19.0)
    room = main.width / 2 - half_w - 0.05
    if kind in ("bench", "planter", "bin", "trolley") and rng.random() < 0.7:
        across = rng.choice((-1, 1)) * room * rng.uniform(0.85, 1.0)
    else:
        across = rng.uniform(-room, room) * 0.8
    x, z = main.point(along, across)
    return Obstacle(kind, x, z, half_w * scale, half_d * scale, height * scale, rng.choice(colors))


def _decorations(
    rng: random.Random, environment: Environment, walkway: tuple[Strip, ...]
) -> tuple[Decoration, ...]:
    main = walkway[0]
    items = []
    if environment is Environment.OUTDOOR:
        for _ in range(rng.randint(6, 16)):
            side = rng.choice((-1, 1))
            x, z = main.point(rng.uniform(6.0, 70.0), side * (main.width / 2 + rng.uniform(1.2, 9.0)))
            if all(s.slack(x, z) < -1.0 for s in walkway):
                tone = rng.choice([(46, 96, 40), (60, 110, 48), (38, 80, 44), (84, 120, 52)])
                items.append(Decoration("tree", x, z, rng.uniform(2.2, 4.5), tone))
        side = rng.choice((-1, 1))
        spacing = rng.uniform(9.0, 15.0)
        for k in range(1, 7):
            x, z = main.point(k * spacing, side * (main.width / 2 + 0.5))
            if all(s.slack(x, z) < -0.3 for s in walkway):
                items.append(Decoration("lamp", x, z, 3.6, (60, 62, 66)))
        return tuple(items)
    spacing = rng.uniform(3.0, 4.5)
    for k in range(1, 14):
        x, z = main.point(k * spacing + 4.0)
        items.append(Decoration("light", x, z, 0.5, (250, 250, 240)))
    for _ in range(rng.randint(2, 6)):
        side = rng.choice((-1, 1))
        z = rng.uniform(3.0, 30.0)
        color = rng.choice([(120, 84, 56), (150, 150, 156), (96, 110, 140)])
        items.append(Decoration("door", float(side), z, rng.uniform(0.9, 1.4), color))
    return tuple(items)


@dataclass(frozen=True)
class _Place:
    """One sequence's world before the robot moves; frames are views of it at later times."""

    environment: Environment
    camera: Camera
    walkway: tuple[Strip, ...]
    pedestrians: tuple[Pedestrian, ...]
    obstacles: tuple[Obstacle, ...]
    decorations: tuple[Decoration, ...]
    style: SceneStyle

    def frame(self, seconds: float, travelled: float) -> Scene:
        people = tuple(p.advanced(seconds, travelled) for p in self.pedestrians)
        things = tuple(o.shifted(-travelled) for o in self.obstacles)
        cam = self.camera
        return Scene(
            environment=self.environment,
            camera=cam,
            walkway=tuple(s.shifted(-travelled) for s in self.walkway),
            pedestrians=tuple(p for p in people if cam.sees(p.x, p.z, 0.3, p.height)),
            obstacles=tuple(
                o for o in things if o.z - o.half_depth > 0.6 and cam.sees(o.x, o.z, o.half_width, o.height)
            ),
            decorations=tuple(d.shifted(-travelled) for d in self.decorations),
            style=self.style,
            odometer=travelled,
        )


def _place(rng: random.Random, factors: frozenset[str]) -> _Place:
    environment = Environment.OUTDOOR if rng.random() < OUTDOOR_SHARE else Environment.INDOOR
    camera = Camera(
        focal=rng.uniform(400, 470), horizon=rng.uniform(185, 225), mount_height=rng.uniform(0.95, 1.3)
    )
    walkway = _walkway(rng, environment, ROAD_NETWORK in factors)
    main = walkway[0]
    near = rng.randint(3, 6) if PEDESTRIANS in factors else rng.choices([0, 1, 2], weights=[0.4, 0.35, 0.25])[0]
    far = rng.choices([0, 1, 2, 3, 4], weights=[0.3, 0.25, 0.2, 0.15, 0.1])[0]
    people: list[Pedestrian] = []
    for is_near in [True] * near + [False] * far:
        for _ in range(10):
            person = _walker(rng, main, is_near)
            if all(math.dist((person.x, person.z), (p.x, p.z)) > 0.7 for p in people):
                people.append(person)
                break
    things: list[Obstacle] = []
    if ENVIRONMENT in factors:
        count = rng.randint(1, 2) if rng.random() < 0.65 else rng.randint(3, 5)
        for _ in range(count * 10):
            if len(things) == count:
                break
            thing = _obstacle(rng, environment, main)
            clear_of_people = all(thing.distance_to(p.x, p.z) > 0.5 for p in people)
            if clear_of_people and all(math.dist((thing.x, thing.z), (o.x, o.z)) > 1.4 for o in things):
                things.append(thing)
    return _Place(
        environment,
        camera,
        walkway,
        tuple(people),
        tuple(things),
        _decorations(rng, environment, walkway),
        _style(rng, environment),
    )


def next_difficulty(produced: Mapping[str, int], upcoming: int, rng: random.Random) -> str:
    """The level the next sequence should have: the one furthest below its target share (quota sampling,
    so the mix stays close to the target for any number of scenes); a little jitter breaks ties."""
    total = sum(produced.values()) + upcoming
    deficit = {level: share * total - produced.get(level, 0) for level, share in DIFFICULTY_SHARES.items()}
    return max(deficit, key=lambda level: deficit[level] + rng.uniform(0.0, 1.0))


def plan_factors(rng: random.Random, level: str) -> frozenset[str]:
    """Which difficulty factors a sequence of ``level`` should show."""
    if level in ("easy", "medium"):
        count = 0 if level == "easy" else 1
    else:
        count = 3 if rng.random() < ALL_FACTORS_SHARE else 2
    return frozenset(rng.sample(_FACTORS, count))


def _play(place: _Place, frames: int) -> list[Scene]:
    """The frames of a place; the robot advances only while moving forward is feasible."""
    scenes = []
    travelled = 0.0
    for k in range(frames):
        scene = place.frame(k * FRAME_SECONDS, travelled)
        scenes.append(scene)
        if judge_actions(scene)[Action.MOVE_FORWARD].judgement is not Judgement.EXCLUDED:
            travelled += ROBOT_STEP
    return scenes


def _fits(scenes: list[Scene], factors: frozenset[str]) -> bool:
    """Most frames show the planned factors, and nobody starts on top of the robot."""
    if any(math.hypot(p.x, p.z) < 1.2 for p in scenes[0].pedestrians):
        return False
    matching = sum(frozenset(difficulty_factors(scene_attributes(s))) == factors for s in scenes)
    return matching >= max(1, math.ceil(0.75 * len(scenes)))


def generate_sequence(rng: random.Random, frames: int, level: str) -> list[Scene]:
    """``frames`` consecutive views of one place that (mostly) has difficulty ``level``."""
    factors = plan_factors(rng, level)
    scenes = _play(_place(rng, factors), frames)
    for _ in range(_PLAN_ATTEMPTS):
        if _fits(scenes, factors):
            break
        scenes = _play(_place(rng, factors), frames)
    return scenes

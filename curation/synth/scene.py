"""Geometry of one synthetic scene: camera, walkable ground, people, obstacles and scenery.

The robot stands at the origin looking along +z (metres, x to the right, heights y up). Everything an annotator
would judge from the picture is known exactly here, so ``protocol`` can compute the reference answer instead of
asking anyone's opinion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import StrEnum

from schemas import Environment


@dataclass(frozen=True)
class Camera:
    """A level pinhole camera on the robot; the horizon row is where the ground plane vanishes."""

    width: int = 640
    height: int = 480
    focal: float = 420.0
    horizon: float = 200.0
    mount_height: float = 1.1

    def project(self, x: float, y: float, z: float) -> tuple[float, float]:
        """Image position of the world point (x, y, z); z must be positive."""
        return self.width / 2 + self.focal * x / z, self.horizon + self.focal * (self.mount_height - y) / z

    def sees(self, x: float, z: float, half_width: float, height: float) -> bool:
        """True when an upright object standing at (x, z) shows in the picture."""
        if z < 0.8:
            return False
        left, _ = self.project(x - half_width, 0.0, z)
        right, foot = self.project(x + half_width, 0.0, z)
        _, top = self.project(x, height, z)
        return right > 0 and left < self.width and top < self.height and foot > 0


@dataclass(frozen=True)
class Strip:
    """A straight piece of walkable ground: a rectangle from a start point along a heading.

    Heading is in radians from straight ahead, negative to the left.
    """

    x: float
    z: float
    heading: float
    length: float
    width: float

    def _local(self, x: float, z: float) -> tuple[float, float]:
        dx, dz = x - self.x, z - self.z
        sin_h, cos_h = math.sin(self.heading), math.cos(self.heading)
        return dx * sin_h + dz * cos_h, dx * cos_h - dz * sin_h

    def slack(self, x: float, z: float) -> float:
        """Signed distance from (x, z) to the strip's border, positive inside."""
        along, across = self._local(x, z)
        return min(along, self.length - along, self.width / 2 - abs(across))

    def point(self, along: float, across: float = 0.0) -> tuple[float, float]:
        sin_h, cos_h = math.sin(self.heading), math.cos(self.heading)
        return self.x + along * sin_h + across * cos_h, self.z + along * cos_h - across * sin_h

    def corners(self) -> list[tuple[float, float]]:
        half = self.width / 2
        return [
            self.point(0, -half),
            self.point(self.length, -half),
            self.point(self.length, half),
            self.point(0, half),
        ]

    def shifted(self, dz: float) -> Strip:
        return replace(self, z=self.z + dz)


class Motion(StrEnum):
    """How a pedestrian moves relative to the robot; decides the wording of both texts."""

    TOWARD = "toward"
    AWAY = "away"
    CROSSING_LEFT = "crossing_left"
    CROSSING_RIGHT = "crossing_right"
    STANDING = "standing"


@dataclass(frozen=True)
class Pedestrian:
    """A person walking at constant velocity (m/s); colours and gait phase are for drawing only."""

    x: float
    z: float
    vx: float
    vz: float
    height: float
    shirt: tuple[int, int, int]
    trousers: tuple[int, int, int]
    skin: tuple[int, int, int]
    hair: tuple[int, int, int]
    gait_phase: float

    def at(self, t: float) -> tuple[float, float]:
        return self.x + self.vx * t, self.z + self.vz * t

    @property
    def motion(self) -> Motion:
        if math.hypot(self.vx, self.vz) < 0.15:
            return Motion.STANDING
        if abs(self.vx) > abs(self.vz):
            return Motion.CROSSING_LEFT if self.vx < 0 else Motion.CROSSING_RIGHT
        return Motion.TOWARD if self.vz < 0 else Motion.AWAY

    def advanced(self, seconds: float, robot_dz: float) -> Pedestrian:
        x, z = self.at(seconds)
        return replace(self, x=x, z=z - robot_dz, gait_phase=self.gait_phase + seconds * 1.7)


@dataclass(frozen=True)
class Obstacle:
    """A static object with a rectangular footprint standing on the ground."""

    kind: str
    x: float
    z: float
    half_width: float
    half_depth: float
    height: float
    color: tuple[int, int, int]

    def distance_to(self, x: float, z: float) -> float:
        dx = max(abs(x - self.x) - self.half_width, 0.0)
        dz = max(abs(z - self.z) - self.half_depth, 0.0)
        return math.hypot(dx, dz)

    def shifted(self, dz: float) -> Obstacle:
        return replace(self, z=self.z + dz)


@dataclass(frozen=True)
class Decoration:
    """Scenery off the walkway (trees, lamps, doors, lights): drawn, never judged."""

    kind: str
    x: float
    z: float
    size: float
    color: tuple[int, int, int]

    def shifted(self, dz: float) -> Decoration:
        return replace(self, z=self.z + dz)


@dataclass(frozen=True)
class SceneStyle:
    """Colours and texture seed of a sequence, so consecutive frames look like one place."""

    sky: tuple[tuple[int, int, int], tuple[int, int, int]]
    ground: tuple[int, int, int]
    path: tuple[int, int, int]
    edge: tuple[int, int, int]
    wall: tuple[int, int, int]
    ceiling: tuple[int, int, int]
    backdrop: str
    texture_seed: int


@dataclass(frozen=True)
class Scene:
    """One camera frame: the walkway (main strip first), the people and things on it, and how it looks."""

    environment: Environment
    camera: Camera
    walkway: tuple[Strip, ...]
    pedestrians: tuple[Pedestrian, ...]
    obstacles: tuple[Obstacle, ...]
    decorations: tuple[Decoration, ...]
    style: SceneStyle
    odometer: float = 0.0

    @property
    def main(self) -> Strip:
        return self.walkway[0]

    @property
    def branches(self) -> tuple[Strip, ...]:
        return self.walkway[1:]

    def ground_slack(self, x: float, z: float) -> float:
        return max(strip.slack(x, z) for strip in self.walkway)

    def main_continues(self) -> bool:
        """The main path runs on beyond every junction (else it is the stem of a T)."""
        far_end = self.main.point(self.main.length)[1]
        return not self.branches or far_end > max(b.z for b in self.branches) + 6.0

    def visible_branches(self) -> tuple[Strip, ...]:
        """Branches whose ground shows in the picture (a junction already passed is not a route any more)."""
        near = self.camera.focal * self.camera.mount_height / (self.camera.height - self.camera.horizon)
        return tuple(b for b in self.branches if b.point(b.width)[1] > near - 0.5)

    def route_options(self) -> int:
        return max(1, int(self.main_continues()) + len(self.visible_branches()))

"""Pillow rendering of a scene as a first-person robot camera frame.

Ground-plane shapes are clipped at a near plane and projected through the scene camera; upright things are
drawn back to front. A shared grain tile and vignette add sensor-like texture cheaply, so hundreds of frames
render in seconds. Output depends only on the scene and the grain offsets, never on global state.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageChops, ImageDraw

from curation.synth.figures import Color, draw_decoration, draw_obstacle, draw_pedestrian, shade
from curation.synth.scene import Camera, Scene, Strip
from schemas import Environment

_NEAR = 0.3
CEILING_HEIGHT = 2.7

Point3 = tuple[float, float, float]


@dataclass(frozen=True)
class Grain:
    """Per-run sensor texture: a few noise tiles with the lens vignette baked in, added to every frame.

    Pixel values are ``frame + tile - 128``; tiles are made once per run so each frame costs one image add.
    """

    tiles: tuple[Image.Image, ...]

    @classmethod
    def make(cls, rng: np.random.Generator, width: int = 640, height: int = 480, count: int = 4) -> Grain:
        ys, xs = np.mgrid[0:height, 0:width]
        r2 = ((xs - width / 2) / (width / 2)) ** 2 + ((ys - height / 2) / (height / 2)) ** 2
        darkening = 22.0 * r2
        tiles = []
        for _ in range(count):
            luminance = 4.0 * rng.standard_normal((height, width, 1), dtype=np.float32)
            chroma = 1.5 * rng.standard_normal((height, width, 3), dtype=np.float32)
            value = np.clip(np.round(128 + luminance + chroma - darkening[:, :, None]), 0, 255).astype(np.uint8)
            tiles.append(Image.fromarray(value, "RGB"))
        return cls(tuple(tiles))


def _clip_near(points: list[Point3]) -> list[Point3]:
    """Sutherland–Hodgman against the plane z = near: what of a polygon lies in front of the camera."""
    out: list[Point3] = []
    for i, cur in enumerate(points):
        prev = points[i - 1]
        cur_in, prev_in = cur[2] >= _NEAR, prev[2] >= _NEAR
        if cur_in != prev_in:
            t = (_NEAR - prev[2]) / (cur[2] - prev[2])
            out.append(tuple(p + t * (c - p) for p, c in zip(prev, cur, strict=True)))  # type: ignore[arg-type]
        if cur_in:
            out.append(cur)
    return out


def _polygon(draw: ImageDraw.ImageDraw, cam: Camera, points: list[Point3], fill: Color | tuple[int, ...]) -> None:
    clipped = _clip_near(points)
    if len(clipped) >= 3:
        draw.polygon([cam.project(*p) for p in clipped], fill=fill)


def _ground(strip: Strip, widen: float = 0.0, y: float = 0.0, start: float = 0.0) -> list[Point3]:
    half = strip.width / 2 + widen
    corners = [(start, -half), (strip.length, -half), (strip.length, half), (start, half)]
    return [(x, y, z) for x, z in (strip.point(a, c) for a, c in corners)]


def _wall(strip: Strip, across: float, along: tuple[float, float], y: tuple[float, float]) -> list[Point3]:
    (x0, z0), (x1, z1) = strip.point(along[0], across), strip.point(along[1], across)
    return [(x0, y[0], z0), (x1, y[0], z1), (x1, y[1], z1), (x0, y[1], z0)]


def _base(scene: Scene) -> Image.Image:
    """Sky gradient and hazy ground (outdoor) or plain wall colour (indoor), one column stretched sideways."""
    cam, style = scene.camera, scene.style
    if scene.environment is Environment.INDOOR:
        return Image.new("RGB", (cam.width, cam.height), style.wall)
    rows = np.arange(cam.height, dtype=np.float32)[:, None]
    horizon = int(cam.horizon)
    top, bottom = (np.array(c, dtype=np.float32) for c in style.sky)
    sky = top + (bottom - top) * np.clip(rows / max(horizon, 1), 0, 1)
    haze = np.clip((rows - horizon) / 60.0, 0, 1)
    grass = bottom * 0.35 + np.array(style.ground, dtype=np.float32) * 0.65
    ground = grass + (np.array(style.ground, dtype=np.float32) - grass) * haze
    column = np.where(rows < horizon, sky, ground).astype(np.uint8)[:, None, :]
    return Image.fromarray(column, "RGB").resize((cam.width, cam.height), Image.Resampling.NEAREST)


def _mix(color: Color, other: Color, weight: float) -> Color:
    r, g, b = (int(a * weight + c * (1 - weight)) for a, c in zip(color, other, strict=True))
    return r, g, b


def _backdrop(draw: ImageDraw.ImageDraw, scene: Scene, rng: random.Random) -> None:
    """Distant treeline or buildings standing on the horizon (fixed per sequence: they are far away)."""
    cam, style = scene.camera, scene.style
    horizon = cam.horizon
    u = -20.0
    haze = style.sky[1]
    while u < cam.width + 20:
        kind = style.backdrop if style.backdrop != "mixed" else rng.choice(["trees", "buildings"])
        if kind == "buildings":
            w, h = rng.uniform(30, 110), rng.uniform(20, 90)
            tone = rng.choice([(150, 146, 150), (170, 160, 150), (128, 132, 144), (184, 176, 166)])
            color = _mix(tone, haze, 0.6)
            draw.rectangle([u, horizon - h, u + w, horizon + 2], fill=color)
            for wy in np.arange(horizon - h + 6, horizon - 6, 10):
                for wx in np.arange(u + 5, u + w - 6, 11):
                    draw.rectangle([wx, wy, wx + 5, wy + 5], fill=shade(color, 0.82))
            u += w + rng.uniform(-5, 25)
        else:
            r = rng.uniform(8, 24)
            tone = rng.choice([(60, 100, 60), (70, 110, 70), (50, 90, 60)])
            color = _mix(tone, haze, 0.55)
            draw.ellipse([u - r, horizon - r * rng.uniform(1.2, 2.4), u + r, horizon + 3], fill=color)
            u += r * rng.uniform(0.6, 1.3)


def _paving(draw: ImageDraw.ImageDraw, scene: Scene, strip: Strip, spacing: float, color: Color) -> None:
    """Joints across a strip, anchored to the world so they stream past as the robot moves."""
    first = spacing - (scene.odometer - strip.z) % spacing
    along = first - strip.z
    while along < min(strip.length, 30.0):
        a, b = strip.point(along, -strip.width / 2), strip.point(along, strip.width / 2)
        if min(a[1], b[1]) > 0.6:
            draw.line([scene.camera.project(a[0], 0, a[1]), scene.camera.project(b[0], 0, b[1])], fill=color)
        along += spacing


def _outdoor(draw: ImageDraw.ImageDraw, scene: Scene, rng: random.Random) -> None:
    cam, style = scene.camera, scene.style
    _backdrop(draw, scene, rng)
    for _ in range(140):
        x, z = rng.uniform(-22, 22), rng.uniform(0.5, 45) - scene.odometer % 45
        if z < 0.8:
            z += 45
        r = rng.uniform(0.4, 1.6)
        u, v = cam.project(x, 0, z)
        ru, rv = cam.focal * r / z, cam.focal * cam.mount_height * r / (z * z) * 0.6
        tone = rng.choice([(0, 30, 0, 40), (40, 60, 0, 36), (0, 0, 0, 30), (90, 110, 40, 30)])
        draw.ellipse([u - ru, v - rv, u + ru, v + rv], fill=tone)
    for strip in scene.walkway:
        _polygon(draw, cam, _ground(strip, widen=0.14), style.edge)
    for strip in (*scene.branches, scene.main):
        _polygon(draw, cam, _ground(strip), style.path)
    _paving(draw, scene, scene.main, rng.choice([0.8, 1.0, 1.5]), shade(style.path, 0.84))
    for _ in range(60):  # stains and patches on the paving
        strip = rng.choice(scene.walkway)
        x, z = strip.point(rng.uniform(0, 25), rng.uniform(-0.45, 0.45) * strip.width)
        if z > 1.0:
            u, v = cam.project(x, 0, z)
            ru = cam.focal * rng.uniform(0.06, 0.3) / z
            rv = ru * cam.mount_height / z
            draw.ellipse(
                [u - ru, v - rv, u + ru, v + rv], fill=(0, 0, 0, 18) if rng.random() < 0.6 else (255,) * 3 + (18,)
            )


def _openings(scene: Scene, side: int) -> list[tuple[float, float]]:
    """Along-main intervals where a side corridor breaks the wall on ``side`` (-1 left, 1 right)."""
    main = scene.main
    gaps = []
    for branch in scene.branches:
        if (branch.heading > 0) == (side > 0):
            along = (branch.z - main.z) / np.cos(main.heading)
            half = branch.width / 2 / max(abs(np.sin(branch.heading)), 0.3)
            gaps.append((along - half, along + half))
    return sorted(gaps)


def _indoor(draw: ImageDraw.ImageDraw, scene: Scene, rng: random.Random) -> None:
    cam, style = scene.camera, scene.style
    main, top = scene.main, (0.0, CEILING_HEIGHT)
    for strip in scene.walkway:
        _polygon(draw, cam, _ground(strip, y=CEILING_HEIGHT), style.ceiling)
        _polygon(draw, cam, _ground(strip), style.path)
    if style.backdrop == "tiles":
        _paving(draw, scene, main, 0.6, shade(style.path, 0.86))
        for k in range(-4, 5):
            across = k * main.width / 8
            a, b = main.point(0.6 - main.z, across), main.point(min(main.length, 40), across)
            draw.line(
                [cam.project(a[0], 0, max(a[1], 0.6)), cam.project(b[0], 0, b[1])], fill=shade(style.path, 0.86)
            )
    for branch in scene.branches:
        start = main.width / 2
        for across, tone in ((-branch.width / 2, 0.6), (branch.width / 2, 0.52)):
            _polygon(draw, cam, _wall(branch, across, (start, branch.length), top), shade(style.wall, tone))
    end_z = main.point(main.length)[1]
    if end_z < 40:
        end = [(*main.point(main.length, -main.width / 2), 0), (*main.point(main.length, main.width / 2), 0)]
        (xa, za, _), (xb, zb, _) = end
        _polygon(
            draw,
            cam,
            [(xa, 0, za), (xb, 0, zb), (xb, CEILING_HEIGHT, zb), (xa, CEILING_HEIGHT, za)],
            shade(style.wall, 0.93),
        )
    for side, tone in ((-1, 0.92), (1, 0.84)):
        across = side * main.width / 2
        edges, start = [], 0.0
        for gap in _openings(scene, side):
            edges.append((start, gap[0]))
            start = gap[1]
        edges.append((start, main.length))
        for a0, a1 in edges:
            if a1 > a0:
                _polygon(draw, cam, _wall(main, across, (a0, a1), top), shade(style.wall, tone))
                _polygon(draw, cam, _wall(main, across, (a0, a1), (0.0, 0.12)), style.edge)
        for item in scene.decorations:
            along = (item.z - main.z) / np.cos(main.heading)
            if item.kind == "door" and item.x == side and any(a0 + 0.8 < along < a1 - 0.8 for a0, a1 in edges):
                door = _wall(main, across * 0.995, (along - item.size / 2, along + item.size / 2), (0.0, 2.1))
                _polygon(draw, cam, door, item.color)
    for item in scene.decorations:
        if item.kind == "light" and item.z > 0.8:
            x = item.x
            panel = [(x - 0.3, CEILING_HEIGHT, item.z - 0.5), (x + 0.3, CEILING_HEIGHT, item.z - 0.5),
                     (x + 0.3, CEILING_HEIGHT, item.z + 0.5), (x - 0.3, CEILING_HEIGHT, item.z + 0.5)]  # fmt: skip
            _polygon(draw, cam, panel, item.color)


def render_scene(scene: Scene, grain: Grain, tile: int = 0) -> Image.Image:
    """The camera frame of ``scene`` with sensor grain tile number ``tile``."""
    image = _base(scene)
    draw = ImageDraw.Draw(image, "RGBA")
    texture = random.Random(scene.style.texture_seed)
    if scene.environment is Environment.OUTDOOR:
        _outdoor(draw, scene, texture)
    else:
        _indoor(draw, scene, texture)
    cam = scene.camera
    upright = [(d.z, 0, i) for i, d in enumerate(scene.decorations) if d.kind in ("tree", "lamp")]
    upright += [(o.z, 1, i) for i, o in enumerate(scene.obstacles)]
    upright += [(p.z, 2, i) for i, p in enumerate(scene.pedestrians)]
    for _, kind, index in sorted(upright, reverse=True):
        if kind == 0:
            draw_decoration(draw, cam, scene.decorations[index])
        elif kind == 1:
            draw_obstacle(draw, cam, scene.obstacles[index])
        else:
            draw_pedestrian(draw, cam, scene.pedestrians[index])
    return ImageChops.add(image, grain.tiles[tile % len(grain.tiles)], 1.0, -128)

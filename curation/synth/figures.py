"""Drawing of the upright things in a scene — people, obstacles, trees, lamps — with Pillow primitives.

Every figure is sized from its metric dimensions through the scene camera, so distance reads as size and
height on the image just as in a real robot camera frame.
"""

from __future__ import annotations

import math

from PIL import ImageDraw

from curation.synth.scene import Camera, Decoration, Motion, Obstacle, Pedestrian

Color = tuple[int, int, int]
_NEAR = 0.3


def shade(color: Color, factor: float) -> Color:
    r, g, b = (max(0, min(255, int(c * factor))) for c in color)
    return r, g, b


def _quad(draw: ImageDraw.ImageDraw, cam: Camera, corners: list[tuple[float, float, float]], fill: Color) -> None:
    if min(c[2] for c in corners) < _NEAR:
        return
    draw.polygon([cam.project(*c) for c in corners], fill=fill)


def draw_box(
    draw: ImageDraw.ImageDraw,
    cam: Camera,
    x: tuple[float, float],
    z: tuple[float, float],
    y: tuple[float, float],
    color: Color,
) -> None:
    """An axis-aligned block: the faces a camera at the origin can see, lit from the upper left."""
    (x0, x1), (z0, z1), (y0, y1) = x, z, y
    if x1 < 0:
        _quad(draw, cam, [(x1, y0, z0), (x1, y0, z1), (x1, y1, z1), (x1, y1, z0)], shade(color, 0.72))
    elif x0 > 0:
        _quad(draw, cam, [(x0, y0, z0), (x0, y0, z1), (x0, y1, z1), (x0, y1, z0)], shade(color, 0.86))
    if y1 < cam.mount_height:
        _quad(draw, cam, [(x0, y1, z0), (x1, y1, z0), (x1, y1, z1), (x0, y1, z1)], shade(color, 1.18))
    _quad(draw, cam, [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0)], color)


def _ground_shadow(draw: ImageDraw.ImageDraw, cam: Camera, x: float, z: float, radius: float) -> None:
    u, v = cam.project(x, 0.0, z)
    ru = cam.focal * radius / z
    rv = max(1.0, cam.focal * cam.mount_height * radius / (z * z) * 0.8)
    draw.ellipse([u - ru, v - rv, u + ru, v + rv], fill=(0, 0, 0, 70))


def draw_pedestrian(draw: ImageDraw.ImageDraw, cam: Camera, person: Pedestrian) -> None:
    """Head, hair, torso, arms and legs; seen from the side when crossing, else from the front or back."""
    s = cam.focal / person.z
    u, v = cam.project(person.x, 0.0, person.z)
    h = person.height * s
    motion = person.motion
    side_view = motion in (Motion.CROSSING_LEFT, Motion.CROSSING_RIGHT)
    facing = motion is Motion.TOWARD or (motion is Motion.STANDING and math.cos(person.gait_phase) > -0.3)
    swing = math.sin(person.gait_phase) if motion is not Motion.STANDING else 0.0
    _ground_shadow(draw, cam, person.x, person.z, 0.32)
    hip, shoulder = v - 0.48 * h, v - 0.81 * h
    leg = max(1.0, 0.12 * s)
    shoe = shade(person.trousers, 0.45)
    if side_view:
        stride = 0.2 * s * swing
        for offset, tone in ((stride, 0.8), (-stride, 1.0)):
            draw.line([(u, hip), (u + offset, v - 0.02 * h)], fill=shade(person.trousers, tone), width=int(leg))
            draw.ellipse([u + offset - leg * 0.7, v - leg * 0.5, u + offset + leg * 0.7, v + leg * 0.3], fill=shoe)
    else:
        for offset, lift in ((-0.09 * s, swing), (0.09 * s, -swing)):
            foot = v - max(0.0, lift) * 0.035 * h
            draw.rectangle([u + offset - leg / 2, hip, u + offset + leg / 2, foot], fill=person.trousers)
            draw.ellipse(
                [u + offset - leg * 0.6, foot - leg * 0.4, u + offset + leg * 0.6, foot + leg * 0.3], fill=shoe
            )
    half = (0.13 if side_view else 0.2) * s
    radius = max(1, int(0.06 * s))
    arm = max(1.0, 0.085 * s)
    if side_view:
        hand = (u - 0.16 * s * swing, v - 0.46 * h)
        draw.rounded_rectangle([u - half, shoulder, u + half, hip + 0.02 * h], radius=radius, fill=person.shirt)
        draw.line([(u, shoulder + arm), hand], fill=shade(person.shirt, 0.8), width=int(arm))
        draw.ellipse(
            [hand[0] - arm * 0.6, hand[1] - arm * 0.6, hand[0] + arm * 0.6, hand[1] + arm * 0.6], fill=person.skin
        )
    else:
        for sign in (-1, 1):
            x_arm = u + sign * (half + arm * 0.45)
            end = v - (0.45 + 0.02 * sign * swing) * h
            draw.rectangle(
                [x_arm - arm / 2, shoulder + arm * 0.3, x_arm + arm / 2, end], fill=shade(person.shirt, 0.85)
            )
            draw.ellipse(
                [x_arm - arm * 0.55, end - arm * 0.4, x_arm + arm * 0.55, end + arm * 0.7], fill=person.skin
            )
        draw.rounded_rectangle([u - half, shoulder, u + half, hip + 0.02 * h], radius=radius, fill=person.shirt)
        draw.rectangle([u + half * 0.35, shoulder + radius, u + half, hip], fill=shade(person.shirt, 0.88))
    neck = 0.05 * s
    draw.rectangle([u - neck, shoulder - 0.05 * h, u + neck, shoulder + 1], fill=shade(person.skin, 0.9))
    head_w, head_h = 0.1 * s, 0.125 * s
    cy = v - person.height * s + head_h
    box = [u - head_w, cy - head_h, u + head_w, cy + head_h]
    if side_view:
        draw.ellipse(box, fill=person.skin)
        start = 100 if motion is Motion.CROSSING_RIGHT else 280  # the back of the head, away from the heading
        draw.pieslice(box, start, start + 160, fill=person.hair)
        draw.chord(box, 180, 360, fill=person.hair)
    elif facing:
        draw.ellipse(box, fill=person.skin)
        draw.chord([box[0], box[1] - 1, box[2], cy + head_h * 0.3], 180, 360, fill=person.hair)
    else:
        draw.ellipse(box, fill=person.hair)


def draw_obstacle(draw: ImageDraw.ImageDraw, cam: Camera, thing: Obstacle) -> None:
    x = (thing.x - thing.half_width, thing.x + thing.half_width)
    z = (thing.z - thing.half_depth, thing.z + thing.half_depth)
    top, color = thing.height, thing.color
    _ground_shadow(draw, cam, thing.x, thing.z, max(thing.half_width, thing.half_depth) * 1.1)
    if thing.kind == "bench":
        leg = 0.05
        for zz in (z[0] + 0.1, z[1] - 0.15):
            draw_box(draw, cam, x, (zz, zz + leg), (0.0, 0.44), (40, 40, 44))
        draw_box(draw, cam, x, z, (0.42, 0.5), color)
        back = (x[1] - 0.06, x[1]) if thing.x > 0 else (x[0], x[0] + 0.06)
        draw_box(draw, cam, back, z, (0.55, top), shade(color, 0.92))
        draw_box(draw, cam, back, (z[0] + 0.1, z[0] + 0.14), (0.45, 0.56), (40, 40, 44))
    elif thing.kind == "cone":
        u, v = cam.project(thing.x, 0.0, z[0])
        s = cam.focal / z[0]
        w, h = thing.half_width * s, top * s
        draw.rectangle([u - w * 1.2, v - 0.05 * s, u + w * 1.2, v], fill=(40, 40, 40))
        draw.polygon([(u - w, v - 0.05 * s), (u + w, v - 0.05 * s), (u, v - h)], fill=color)
        draw.polygon([(u - w * 0.62, v - h * 0.42), (u + w * 0.62, v - h * 0.42), (u + w * 0.45, v - h * 0.58),
                      (u - w * 0.45, v - h * 0.58)], fill=(245, 245, 245))  # fmt: skip
    elif thing.kind == "wet_floor_sign":
        u, v = cam.project(thing.x, 0.0, z[0])
        s = cam.focal / z[0]
        w, h = thing.half_width * s, top * s
        draw.polygon([(u - w, v), (u + w, v), (u + w * 0.55, v - h), (u - w * 0.55, v - h)], fill=color)
        draw.polygon(
            [(u, v - h * 0.75), (u - w * 0.35, v - h * 0.3), (u + w * 0.35, v - h * 0.3)], fill=(30, 30, 30)
        )
    elif thing.kind == "trolley":
        for xx in x:
            for zz in z:
                u, v = cam.project(xx, 0.0, zz)
                r = 0.06 * cam.focal / zz
                draw.ellipse([u - r, v - 2 * r, u + r, v], fill=(20, 20, 20))
        draw_box(draw, cam, x, z, (0.12, 0.3), shade(color, 0.7))
        draw_box(draw, cam, x, z, (0.3, top), color)
    else:
        draw_box(draw, cam, x, z, (0.0, top), color)
        if thing.kind == "bin":
            lid = (x[0] - 0.03, x[1] + 0.03)
            draw_box(draw, cam, lid, (z[0] - 0.03, z[1] + 0.03), (top - 0.06, top), shade(color, 0.7))
        elif thing.kind == "bollard":
            draw_box(draw, cam, x, z, (top - 0.12, top - 0.05), (235, 235, 235))
        elif thing.kind == "crate":
            u0, v0 = cam.project(x[0], top * 0.55, z[0])
            u1, v1 = cam.project(x[1], top * 0.45, z[0])
            draw.rectangle([u0, v0, u1, v1], fill=shade(color, 0.78))
        elif thing.kind == "planter":
            u, v = cam.project(thing.x, top, thing.z)
            r = thing.half_width * 1.1 * cam.focal / thing.z
            draw.ellipse([u - r, v - r * 1.1, u + r, v + r * 0.3], fill=(56, 110, 50))
            draw.ellipse([u - r * 0.6, v - r * 1.4, u + r * 0.5, v - r * 0.2], fill=(74, 130, 60))


def draw_decoration(draw: ImageDraw.ImageDraw, cam: Camera, item: Decoration) -> None:
    """Trees and lamp posts stand on the ground; doors and lights belong to walls and are drawn there."""
    if item.z < 1.0:
        return
    s = cam.focal / item.z
    u, v = cam.project(item.x, 0.0, item.z)
    if item.kind == "tree":
        trunk = max(1.0, 0.13 * s)
        draw.rectangle([u - trunk, v - 0.45 * item.size * s, u + trunk, v], fill=(88, 64, 44))
        r = 0.3 * item.size * s
        cy = v - 0.72 * item.size * s
        for dx, dy, k, tone in ((-0.45, 0.15, 0.8, 0.85), (0.45, 0.1, 0.85, 0.9), (0.0, -0.3, 0.95, 1.0)):
            cx, cyy, rr = u + dx * r, cy + dy * r, r * k
            draw.ellipse([cx - rr, cyy - rr, cx + rr, cyy + rr], fill=shade(item.color, tone))
    elif item.kind == "lamp":
        pole = max(1, int(0.1 * s))
        top = v - item.size * s
        draw.line([(u, v), (u, top)], fill=item.color, width=pole)
        draw.rectangle([u - 0.18 * s, top - 0.12 * s, u + 0.18 * s, top + 0.04 * s], fill=shade(item.color, 0.7))
        draw.rectangle([u - 0.14 * s, top + 0.02 * s, u + 0.14 * s, top + 0.06 * s], fill=(250, 246, 220))

"""The object catalog: one builder per class of ``ogamus.core.classes.CLASSES``, from primitives only.

``build_model(cls, rng)`` draws one instance: sizes and colours vary between instances, the overall
look of a class stays recognisable (a fridge is a tall box with a door and a handle, an apple a red or
green sphere with a stem). Openables are hollow shells closed by a real joint (door, lid or drawer), so
what lies inside is hidden by occlusion while they are closed. Pure Python: the same models feed the
pybullet builder and the scene/task generators.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ogamus.core.classes import CLASSES, CONTAINER, OPENABLE, PICKUPABLE, RECEPTACLE, STATIC
from ogamus.core.errors import SceneError
from ogamus.sim.geometry import (
    RGBA,
    Axis,
    JointKind,
    JointSpec,
    ObjectModel,
    Part,
    Shape,
    Surface,
)

Rng = np.random.Generator
RGB = tuple[float, float, float]

DOOR_OPEN = math.radians(100.0)
LID_OPEN = math.radians(110.0)
LAPTOP_OPEN = math.radians(105.0)


# --------------------------------------------------------------------------- small helpers


def _u(rng: Rng, lo: float, hi: float) -> float:
    return round(float(rng.uniform(lo, hi)), 3)


def _color(rng: Rng, palette: tuple[RGB, ...], jitter: float = 0.08) -> RGBA:
    base = palette[int(rng.integers(len(palette)))]
    scale = float(rng.uniform(1.0 - jitter, 1.0 + jitter))
    r, g, b = (min(1.0, max(0.0, round(c * scale, 3))) for c in base)
    return (r, g, b, 1.0)


def _fixed(rgb: RGB) -> RGBA:
    return (rgb[0], rgb[1], rgb[2], 1.0)


def _box(hx: float, hy: float, hz: float, cx: float, cy: float, cz: float, color: RGBA, link: int = 0) -> Part:
    return Part(Shape.BOX, (hx, hy, hz), (cx, cy, cz), color, link)


def _cyl(r: float, length: float, cx: float, cy: float, cz: float, color: RGBA,
         axis: Axis = Axis.Z, link: int = 0) -> Part:
    h = length / 2.0
    half = {Axis.X: (h, r, r), Axis.Y: (r, h, r), Axis.Z: (r, r, h)}[axis]
    return Part(Shape.CYLINDER, half, (cx, cy, cz), color, link, axis)


def _sph(r: float, cx: float, cy: float, cz: float, color: RGBA) -> Part:
    return Part(Shape.SPHERE, (r, r, r), (cx, cy, cz), color)


def _finish(cls: str, parts: list[Part], joint: JointSpec | None = None,
            surfaces: list[Surface] | None = None, wall_mounted: bool = False) -> ObjectModel:
    """Shift everything so the closed bounding box is centred on the origin with its bottom at z = 0."""
    rough = ObjectModel(cls, (0.0, 0.0, 0.0), tuple(parts), joint, ())
    corners = rough.corners(0.0)
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    dx, dy, dz = -(lo[0] + hi[0]) / 2.0, -(lo[1] + hi[1]) / 2.0, -lo[2]

    def shift(v: tuple[float, float, float]) -> tuple[float, float, float]:
        return (float(v[0] + dx), float(v[1] + dy), float(v[2] + dz))

    moved = [Part(p.shape, p.half, shift(p.center) if p.link == 0 else p.center, p.color, p.link, p.axis)
             for p in parts]
    new_joint = None
    if joint is not None:
        new_joint = JointSpec(joint.kind, shift(joint.origin), joint.axis, joint.open_position)
    new_surfaces = [Surface(shift(s.center) if s.link == 0 else s.center, s.half, s.clearance, s.inside, s.link)
                    for s in surfaces or []]
    size = (round(float(hi[0] - lo[0]), 4), round(float(hi[1] - lo[1]), 4), round(float(hi[2] - lo[2]), 4))
    return ObjectModel(cls, size, tuple(moved), new_joint, tuple(new_surfaces), wall_mounted)


def _shell(d: float, w: float, h: float, t: float, color: RGBA, front_depth: float) -> list[Part]:
    """Bottom, top, back and two sides of a box open at the front; the front ``front_depth`` is left free."""
    x0, x1 = -d / 2.0, d / 2.0 - front_depth
    cx, hx = (x0 + x1) / 2.0, (x1 - x0) / 2.0
    return [
        _box(hx, w / 2, t / 2, cx, 0.0, t / 2, color),
        _box(hx, w / 2, t / 2, cx, 0.0, h - t / 2, color),
        _box(t / 2, w / 2, h / 2, x0 + t / 2, 0.0, h / 2, color),
        _box(hx, t / 2, h / 2, cx, -w / 2 + t / 2, h / 2, color),
        _box(hx, t / 2, h / 2, cx, w / 2 - t / 2, h / 2, color),
    ]


def _door(d: float, w: float, h: float, t: float, z0: float, color: RGBA, handle: RGBA,
          handle_vertical: bool = True) -> tuple[list[Part], JointSpec]:
    """A door over the whole front, hinged on the -y edge, swinging out towards +x."""
    parts = [_box(t / 2, w / 2, h / 2, t / 2, w / 2, h / 2, color, link=1)]
    if handle_vertical:
        parts.append(_box(0.012, 0.012, min(0.15, h * 0.3), t + 0.012, w - 0.05, h * 0.6, handle, link=1))
    else:
        parts.append(_box(0.012, min(0.12, w * 0.3), 0.012, t + 0.012, w / 2, h - 0.05, handle, link=1))
    joint = JointSpec(JointKind.REVOLUTE, (d / 2 - t, -w / 2, z0), (0.0, 0.0, -1.0), DOOR_OPEN)
    return parts, joint


def _legs(d: float, w: float, h: float, r: float, color: RGBA, inset: float = 0.04) -> list[Part]:
    xs = (-d / 2 + inset + r, d / 2 - inset - r)
    ys = (-w / 2 + inset + r, w / 2 - inset - r)
    return [_box(r, r, h / 2, x, y, h / 2, color) for x in xs for y in ys]


# --------------------------------------------------------------------------- palettes

WOOD: tuple[RGB, ...] = ((0.55, 0.38, 0.22), (0.68, 0.5, 0.32), (0.42, 0.28, 0.17), (0.78, 0.63, 0.45))
WHITE_GOODS: tuple[RGB, ...] = ((0.92, 0.92, 0.9), (0.75, 0.77, 0.8), (0.25, 0.26, 0.28))
CABINET: tuple[RGB, ...] = ((0.93, 0.91, 0.86), (0.55, 0.38, 0.22), (0.35, 0.45, 0.55), (0.45, 0.55, 0.4))
STONE: tuple[RGB, ...] = ((0.72, 0.72, 0.7), (0.3, 0.3, 0.32), (0.85, 0.82, 0.75))
FABRIC: tuple[RGB, ...] = ((0.55, 0.2, 0.2), (0.25, 0.35, 0.55), (0.5, 0.5, 0.45), (0.3, 0.45, 0.3),
                           (0.65, 0.55, 0.4))
PASTEL: tuple[RGB, ...] = ((0.95, 0.75, 0.75), (0.75, 0.85, 0.95), (0.8, 0.95, 0.8), (0.98, 0.92, 0.7),
                           (0.88, 0.8, 0.95))
BRIGHT: tuple[RGB, ...] = ((0.85, 0.2, 0.2), (0.2, 0.45, 0.85), (0.95, 0.7, 0.1), (0.2, 0.65, 0.35),
                           (0.6, 0.25, 0.7), (0.95, 0.45, 0.15))
CERAMIC: tuple[RGB, ...] = ((0.95, 0.95, 0.93), (0.3, 0.5, 0.75), (0.75, 0.3, 0.25), (0.9, 0.8, 0.5),
                            (0.35, 0.6, 0.55))
METAL: tuple[RGB, ...] = ((0.6, 0.62, 0.65), (0.45, 0.47, 0.5))
DARK: RGBA = (0.12, 0.12, 0.13, 1.0)
STEEL: RGBA = (0.7, 0.72, 0.75, 1.0)
PORCELAIN: RGBA = (0.96, 0.96, 0.97, 1.0)
GREEN_LEAF: tuple[RGB, ...] = ((0.2, 0.55, 0.2), (0.3, 0.6, 0.25), (0.15, 0.45, 0.25))


# --------------------------------------------------------------------------- openables


def _fridge(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    d, w, h, t = 0.72, width or _u(rng, 0.7, 0.85), _u(rng, 1.7, 1.9), 0.04
    body = _color(rng, WHITE_GOODS, 0.04)
    parts = _shell(d, w, h, t, body, front_depth=t)
    inner_d, inner_w = d - 2 * t, w - 2 * t
    shelf_color = _fixed((0.8, 0.9, 0.95))
    levels = [t, round(h * 0.36, 3), round(h * 0.63, 3)]
    for z in levels[1:]:
        parts.append(_box(inner_d / 2 - 0.005, inner_w / 2, 0.008, 0.0, 0.0, z - 0.008, shelf_color))
    door, joint = _door(d, w, h, t, 0.0, body, _fixed((0.6, 0.6, 0.62)))
    surfaces = [
        Surface((0.0, 0.0, z), (inner_d / 2 - 0.02, inner_w / 2 - 0.02),
                clearance=round((levels[i + 1] if i + 1 < len(levels) else h - t) - z - 0.02, 3), inside=True)
        for i, z in enumerate(levels)
    ]
    return _finish("fridge", parts + door, joint, surfaces)


def _cabinet(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    upper = variant == "upper"
    d = 0.36 if upper else 0.6
    w = width or _u(rng, 0.5, 0.8)
    h = _u(rng, 0.6, 0.7) if upper else _u(rng, 0.88, 0.92)
    t = 0.02
    color = _color(rng, CABINET, 0.05)
    parts = _shell(d, w, h, t, color, front_depth=t)
    door, joint = _door(d, w, h, t, 0.0, color, _fixed((0.75, 0.75, 0.78)))
    surface = Surface((-t / 2, 0.0, t), ((d - 3 * t) / 2 - 0.01, (w - 2 * t) / 2 - 0.01),
                      clearance=round(h - 2 * t - 0.01, 3), inside=True)
    return _finish("cabinet", parts + door, joint, [surface], wall_mounted=upper)


def _drawer(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    """A chest with one pull-out drawer at the top (prismatic joint along +x)."""
    nightstand = variant == "nightstand"
    d, w = _u(rng, 0.45, 0.6), width or _u(rng, 0.45, 0.6)
    h = _u(rng, 0.55, 0.7) if nightstand else _u(rng, 0.88, 0.92)
    t, dh = 0.02, _u(rng, 0.2, 0.25)
    color = _color(rng, CABINET, 0.05)
    front_color = tuple(min(1.0, c * 1.08) for c in color[:3])
    front: RGBA = (front_color[0], front_color[1], front_color[2], 1.0)
    parts = _shell(d, w, h, t, color, front_depth=t)
    parts.append(_box(t / 2, w / 2, (h - dh) / 2, d / 2 - t / 2, 0.0, (h - dh) / 2, color))  # fixed lower front
    tray_x0, tray_x1 = -d / 2 + t + 0.01, d / 2 - t
    tray_hx, tray_cx = (tray_x1 - tray_x0) / 2, (tray_x0 + tray_x1) / 2
    tray_z, wall_h = h - dh + 0.01, dh - t - 0.03
    inner_hy = w / 2 - t - 0.005
    knob = _fixed((0.7, 0.7, 0.72))
    parts += [
        _box(t / 2, w / 2, dh / 2, d / 2 - t / 2, 0.0, h - dh / 2, front, link=1),
        _box(0.015, 0.06, 0.012, d / 2 + 0.015, 0.0, h - dh / 2, knob, link=1),
        _box(tray_hx, inner_hy, 0.005, tray_cx, 0.0, tray_z + 0.005, front, link=1),
        _box(0.005, inner_hy, wall_h / 2, tray_x0 + 0.005, 0.0, tray_z + wall_h / 2, front, link=1),
        _box(tray_hx, 0.005, wall_h / 2, tray_cx, -inner_hy + 0.005, tray_z + wall_h / 2, front, link=1),
        _box(tray_hx, 0.005, wall_h / 2, tray_cx, inner_hy - 0.005, tray_z + wall_h / 2, front, link=1),
    ]
    joint = JointSpec(JointKind.PRISMATIC, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), round(0.75 * (d - 2 * t), 3))
    surface = Surface((tray_cx, 0.0, tray_z + 0.01), (tray_hx - 0.02, inner_hy - 0.02),
                      clearance=round(h - t - tray_z - 0.02, 3), inside=True, link=1)
    # parts on link 1 are given in the joint frame, which coincides with the object frame when closed
    return _finish("drawer", parts, joint, [surface])


def _microwave(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    d, w, h, t = _u(rng, 0.36, 0.42), _u(rng, 0.46, 0.56), _u(rng, 0.28, 0.32), 0.02
    body = _color(rng, WHITE_GOODS, 0.04)
    parts = _shell(d, w, h, t, body, front_depth=t)
    door, joint = _door(d, w, h, t, 0.0, body, DARK)
    door.append(_box(0.003, w * 0.32, h * 0.32, t + 0.003, w * 0.42, h / 2, _fixed((0.1, 0.12, 0.15)), link=1))
    surface = Surface((-t / 2, 0.0, t), ((d - 3 * t) / 2 - 0.01, (w - 2 * t) / 2 - 0.01),
                      clearance=round(h - 2 * t - 0.01, 3), inside=True)
    return _finish("microwave", parts + door, joint, [surface])


def _box_container(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    d, w, h, t = _u(rng, 0.3, 0.45), _u(rng, 0.3, 0.5), _u(rng, 0.2, 0.32), 0.012
    color = _color(rng, ((0.72, 0.55, 0.35), (0.65, 0.5, 0.32), (0.8, 0.68, 0.5)), 0.05)
    parts = [
        _box(d / 2, w / 2, t / 2, 0.0, 0.0, t / 2, color),
        _box(t / 2, w / 2, h / 2, -d / 2 + t / 2, 0.0, h / 2, color),
        _box(t / 2, w / 2, h / 2, d / 2 - t / 2, 0.0, h / 2, color),
        _box(d / 2, t / 2, h / 2, 0.0, -w / 2 + t / 2, h / 2, color),
        _box(d / 2, t / 2, h / 2, 0.0, w / 2 - t / 2, h / 2, color),
        _box(d / 2, w / 2, t / 2, d / 2, 0.0, t / 2, color, link=1),
        _box(0.003, w * 0.3, 0.02, d, 0.0, -0.01, _fixed((0.55, 0.4, 0.25)), link=1),
    ]
    joint = JointSpec(JointKind.REVOLUTE, (-d / 2, 0.0, h), (0.0, -1.0, 0.0), LID_OPEN)
    surface = Surface((0.0, 0.0, t), (d / 2 - t - 0.01, w / 2 - t - 0.01), clearance=round(h - t - 0.01, 3),
                      inside=True)
    return _finish("box", parts, joint, [surface])


def _laptop(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    d, w = _u(rng, 0.22, 0.26), _u(rng, 0.32, 0.38)
    shell = _color(rng, ((0.75, 0.76, 0.78), (0.2, 0.2, 0.22), (0.55, 0.57, 0.6)), 0.03)
    hinge_z = 0.024
    parts = [
        _box(d / 2, w / 2, 0.01, 0.0, 0.0, 0.01, shell),
        _box(d * 0.3, w / 2 - 0.02, 0.001, -d * 0.1, 0.0, 0.021, DARK),
        _box(d / 2, w / 2, 0.006, d / 2, 0.0, 0.006, shell, link=1),
        _box(d / 2 - 0.012, w / 2 - 0.012, 0.001, d / 2, 0.0, -0.001, _fixed((0.15, 0.3, 0.55)), link=1),
    ]
    joint = JointSpec(JointKind.REVOLUTE, (-d / 2, 0.0, hinge_z), (0.0, -1.0, 0.0), LAPTOP_OPEN)
    return _finish("laptop", parts, joint)


# --------------------------------------------------------------------------- furniture receptacles


def _countertop(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    d, w, h = 0.62, width or _u(rng, 0.8, 1.4), _u(rng, 0.88, 0.92)
    body = _color(rng, CABINET, 0.05)
    top = _color(rng, STONE, 0.05)
    parts = [
        _box((d - 0.05) / 2, w / 2, (h - 0.04) / 2, -0.025, 0.0, (h - 0.04) / 2, body),
        _box(d / 2, w / 2, 0.02, 0.0, 0.0, h - 0.02, top),
        _box(0.004, w / 2 - 0.03, 0.015, d / 2 - 0.05 + 0.004, 0.0, h - 0.12, _fixed((0.6, 0.6, 0.62))),
    ]
    return _finish("countertop", parts, None, [Surface((0.0, 0.0, h), (d / 2 - 0.04, w / 2 - 0.04))])


def _table(cls: str, rng: Rng, d: float, w: float, h: float, palette: tuple[RGB, ...]) -> ObjectModel:
    color = _color(rng, palette, 0.06)
    parts = [_box(d / 2, w / 2, 0.02, 0.0, 0.0, h - 0.02, color), *_legs(d, w, h - 0.04, 0.025, color)]
    return _finish(cls, parts, None, [Surface((0.0, 0.0, h), (d / 2 - 0.03, w / 2 - 0.03))])


def _diningtable(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    return _table("diningtable", rng, _u(rng, 0.8, 1.0), width or _u(rng, 1.2, 1.7), _u(rng, 0.74, 0.78), WOOD)


def _coffeetable(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    return _table("coffeetable", rng, _u(rng, 0.5, 0.65), width or _u(rng, 0.9, 1.2), _u(rng, 0.4, 0.45),
                  (*WOOD, (0.2, 0.2, 0.22), (0.9, 0.9, 0.88)))


def _sidetable(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    s = _u(rng, 0.4, 0.52)
    return _table("sidetable", rng, s, width or s, _u(rng, 0.55, 0.65), (*WOOD, (0.9, 0.9, 0.88)))


def _desk(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    d, w, h = _u(rng, 0.6, 0.7), width or _u(rng, 1.0, 1.4), _u(rng, 0.74, 0.77)
    color = _color(rng, (*WOOD, (0.9, 0.9, 0.88), (0.25, 0.25, 0.27)), 0.05)
    parts = [
        _box(d / 2, w / 2, 0.02, 0.0, 0.0, h - 0.02, color),
        _box(d / 2 - 0.02, 0.02, (h - 0.04) / 2, 0.0, -w / 2 + 0.02, (h - 0.04) / 2, color),
        _box(d / 2 - 0.02, 0.02, (h - 0.04) / 2, 0.0, w / 2 - 0.02, (h - 0.04) / 2, color),
        _box(0.01, w / 2 - 0.04, 0.15, -d / 2 + 0.05, 0.0, h - 0.2, color),
    ]
    return _finish("desk", parts, None, [Surface((0.0, 0.0, h), (d / 2 - 0.03, w / 2 - 0.03))])


def _shelf(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    small = variant == "small"
    d = _u(rng, 0.28, 0.36)
    w = width or (_u(rng, 0.6, 0.8) if small else _u(rng, 0.8, 1.2))
    h = _u(rng, 0.9, 1.1) if small else _u(rng, 1.25, 1.8)
    t = 0.025
    color = _color(rng, (*WOOD, (0.9, 0.9, 0.88), (0.25, 0.25, 0.27)), 0.05)
    back = tuple(c * 0.85 for c in color[:3])
    parts = [
        _box(d / 2, t / 2, h / 2, 0.0, -w / 2 + t / 2, h / 2, color),
        _box(d / 2, t / 2, h / 2, 0.0, w / 2 - t / 2, h / 2, color),
        _box(0.006, w / 2 - t, h / 2, -d / 2 + 0.006, 0.0, h / 2, (back[0], back[1], back[2], 1.0)),
    ]
    n_levels = 3 if small else (3 if h < 1.5 else 4)
    boards = [0.08 + i * (h - 0.08 - t) / (n_levels - 1) for i in range(n_levels)]
    boards[-1] = h - t
    surfaces = []
    for i, z in enumerate(boards):
        parts.append(_box(d / 2 - 0.006, w / 2 - t, t / 2, 0.006, 0.0, z + t / 2, color))
        top = round(z + t, 3)
        clearance = round(boards[i + 1] - top - 0.02, 3) if i + 1 < len(boards) else math.inf
        if clearance > 0.1 and top < 1.45:
            surfaces.append(Surface((0.006, 0.0, top), (d / 2 - 0.03, w / 2 - t - 0.02), clearance))
    return _finish("shelf", parts, None, surfaces)


def _sinkbasin(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    bathroom = variant == "bathroom"
    d, w = 0.6, width or _u(rng, 0.6, 0.9)
    h = _u(rng, 0.82, 0.86) if bathroom else _u(rng, 0.88, 0.92)
    body = _color(rng, CABINET, 0.05)
    rim = _color(rng, STONE, 0.05)
    basin: RGBA = PORCELAIN if bathroom else STEEL
    depth = 0.16
    bx0, bx1 = -d / 2 + 0.14, d / 2 - 0.06
    by = w / 2 - 0.08
    base_top = h - depth - 0.02
    parts = [
        _box((d - 0.05) / 2, w / 2, base_top / 2, -0.025, 0.0, base_top / 2, body),
        _box((bx1 - bx0) / 2, by, 0.01, (bx0 + bx1) / 2, 0.0, base_top + 0.01, basin),
        _box((bx0 + d / 2) / 2, w / 2, depth / 2 + 0.01, (-d / 2 + bx0) / 2, 0.0, h - depth / 2 - 0.01, rim),
        _box((d / 2 - bx1) / 2, w / 2, depth / 2 + 0.01, (bx1 + d / 2) / 2, 0.0, h - depth / 2 - 0.01, rim),
        _box((bx1 - bx0) / 2, (w / 2 - by) / 2, depth / 2 + 0.01, (bx0 + bx1) / 2, -(by + w / 2) / 2,
             h - depth / 2 - 0.01, rim),
        _box((bx1 - bx0) / 2, (w / 2 - by) / 2, depth / 2 + 0.01, (bx0 + bx1) / 2, (by + w / 2) / 2,
             h - depth / 2 - 0.01, rim),
        _cyl(0.015, 0.25, -d / 2 + 0.07, 0.0, h + 0.125, STEEL),
        _box(0.06, 0.012, 0.012, -d / 2 + 0.12, 0.0, h + 0.24, STEEL),
    ]
    surface = Surface(((bx0 + bx1) / 2, 0.0, base_top + 0.02), ((bx1 - bx0) / 2 - 0.02, by - 0.02))
    return _finish("sinkbasin", parts, None, [surface])


def _seat(cls: str, rng: Rng, w: float) -> ObjectModel:
    d = _u(rng, 0.85, 0.95)
    seat_h = _u(rng, 0.4, 0.45)
    color = _color(rng, FABRIC, 0.06)
    cushion = tuple(min(1.0, c * 1.12) for c in color[:3])
    cushion_c: RGBA = (cushion[0], cushion[1], cushion[2], 1.0)
    arm = 0.12
    parts = [
        _box(d / 2, w / 2 - arm, seat_h / 2, 0.0, 0.0, seat_h / 2, color),
        _box(0.1, w / 2, 0.26, -d / 2 + 0.1, 0.0, seat_h + 0.24, color),
        _box(d / 2, arm / 2, 0.31, 0.0, -w / 2 + arm / 2, 0.31, color),
        _box(d / 2, arm / 2, 0.31, 0.0, w / 2 - arm / 2, 0.31, color),
        _box((d - 0.2) / 2 - 0.01, w / 2 - arm - 0.01, 0.045, 0.1, 0.0, seat_h + 0.045, cushion_c),
    ]
    surface = Surface((0.1, 0.0, seat_h + 0.09), ((d - 0.2) / 2 - 0.06, w / 2 - arm - 0.06))
    return _finish(cls, parts, None, [surface])


def _sofa(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    return _seat("sofa", rng, width or _u(rng, 1.8, 2.3))


def _armchair(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    return _seat("armchair", rng, width or _u(rng, 0.8, 0.95))


def _bed(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    length, w = _u(rng, 2.0, 2.1), width or _u(rng, 1.4, 1.8)
    frame = _color(rng, WOOD, 0.05)
    blanket = _color(rng, FABRIC + PASTEL, 0.05)
    parts = [
        _box(length / 2, w / 2, 0.15, 0.0, 0.0, 0.15, frame),
        _box(length / 2 - 0.03, w / 2 - 0.03, 0.12, 0.0, 0.0, 0.42, _fixed((0.95, 0.95, 0.93))),
        _box(0.04, w / 2, 0.5, -length / 2 - 0.04, 0.0, 0.5, frame),
        _box(length * 0.33, w / 2 - 0.02, 0.015, length / 2 - length * 0.33 - 0.02, 0.0, 0.555, blanket),
    ]
    surface = Surface((0.0, 0.0, 0.57), (length / 2 - 0.15, w / 2 - 0.12))
    return _finish("bed", parts, None, [surface])


def _dresser(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    d, w, h = _u(rng, 0.45, 0.5), width or _u(rng, 0.9, 1.3), _u(rng, 0.8, 1.0)
    color = _color(rng, (*WOOD, (0.9, 0.9, 0.88)), 0.05)
    fronts = tuple(min(1.0, c * 1.1) for c in color[:3])
    front: RGBA = (fronts[0], fronts[1], fronts[2], 1.0)
    parts = [_box(d / 2, w / 2, h / 2, 0.0, 0.0, h / 2, color)]
    row_h = (h - 0.1) / 3
    for i in range(3):
        z = 0.06 + row_h * (i + 0.5)
        parts.append(_box(0.006, w / 2 - 0.03, row_h / 2 - 0.015, d / 2 + 0.006, 0.0, z, front))
        parts.append(_box(0.012, 0.05, 0.01, d / 2 + 0.02, 0.0, z, _fixed((0.7, 0.7, 0.72))))
    return _finish("dresser", parts, None, [Surface((0.0, 0.0, h), (d / 2 - 0.03, w / 2 - 0.03))])


def _toilet(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    color = _color(rng, ((0.96, 0.96, 0.97), (0.9, 0.9, 0.85)), 0.02)
    seat = _color(rng, ((0.96, 0.96, 0.97), (0.2, 0.2, 0.22), (0.6, 0.45, 0.3)), 0.03)
    tank_h = _u(rng, 0.36, 0.42)
    parts = [
        _box(0.1, 0.2, tank_h / 2, -0.2, 0.0, 0.42 + tank_h / 2, color),
        _box(0.1, 0.12, 0.21, -0.2, 0.0, 0.21, color),
        _cyl(0.19, 0.38, 0.08, 0.0, 0.19, color),
        _cyl(0.2, 0.03, 0.08, 0.0, 0.395, seat),
    ]
    surfaces = [Surface((-0.2, 0.0, 0.42 + tank_h), (0.07, 0.17)), Surface((0.08, 0.0, 0.41), (0.12, 0.12))]
    return _finish("toilet", parts, None, surfaces)


def _stoveburner(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    s = _u(rng, 0.24, 0.28)
    parts = [
        _box(s / 2, s / 2, 0.008, 0.0, 0.0, 0.008, DARK),
        _cyl(s * 0.32, 0.01, 0.0, 0.0, 0.021, _fixed((0.35, 0.35, 0.37))),
        _cyl(s * 0.12, 0.012, 0.0, 0.0, 0.022, _fixed((0.55, 0.2, 0.15))),
    ]
    return _finish("stoveburner", parts, None, [Surface((0.0, 0.0, 0.028), (s / 2 - 0.02, s / 2 - 0.02))])


def _garbagecan(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    r, h, t = _u(rng, 0.14, 0.18), _u(rng, 0.32, 0.45), 0.012
    color = _color(rng, ((0.3, 0.3, 0.32), (0.6, 0.62, 0.65), (0.2, 0.4, 0.6), (0.25, 0.5, 0.3)), 0.05)
    parts = [
        _box(r, r, t / 2, 0.0, 0.0, t / 2, color),
        _box(t / 2, r, h / 2, -r + t / 2, 0.0, h / 2, color),
        _box(t / 2, r, h / 2, r - t / 2, 0.0, h / 2, color),
        _box(r, t / 2, h / 2, 0.0, -r + t / 2, h / 2, color),
        _box(r, t / 2, h / 2, 0.0, r - t / 2, h / 2, color),
    ]
    return _finish("garbagecan", parts, None,
                   [Surface((0.0, 0.0, t), (r - t - 0.01, r - t - 0.01), clearance=round(h * 1.5, 3), inside=True)])


def _pan(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    r = _u(rng, 0.11, 0.14)
    color = _color(rng, ((0.15, 0.15, 0.16), (0.3, 0.3, 0.32), (0.55, 0.3, 0.2)), 0.05)
    parts = [
        _cyl(r, 0.035, 0.0, 0.0, 0.0175, color),
        _cyl(r - 0.012, 0.002, 0.0, 0.0, 0.036, _fixed((0.4, 0.4, 0.42))),
        _box(0.08, 0.014, 0.01, r + 0.08, 0.0, 0.03, DARK),
    ]
    return _finish("pan", parts, None, [Surface((0.0, 0.0, 0.037), (0.65 * r, 0.65 * r))])


def _pot(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    r, h = _u(rng, 0.1, 0.13), _u(rng, 0.12, 0.16)
    color = _color(rng, ((0.7, 0.72, 0.75), (0.7, 0.2, 0.15), (0.2, 0.3, 0.5)), 0.05)
    parts = [
        _cyl(r, h, 0.0, 0.0, h / 2, color),
        _cyl(r + 0.005, 0.01, 0.0, 0.0, h + 0.005, _fixed((0.5, 0.5, 0.52))),
        _box(0.02, 0.03, 0.012, 0.0, -r - 0.025, h * 0.8, DARK),
        _box(0.02, 0.03, 0.012, 0.0, r + 0.025, h * 0.8, DARK),
    ]
    return _finish("pot", parts, None, [Surface((0.0, 0.0, h + 0.01), (0.65 * r, 0.65 * r))])


def _bowl(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    r, h = _u(rng, 0.065, 0.09), _u(rng, 0.05, 0.07)
    color = _color(rng, CERAMIC, 0.05)
    inner = tuple(c * 0.8 for c in color[:3])
    parts = [
        _cyl(r * 0.6, 0.01, 0.0, 0.0, 0.005, color),
        _cyl(r, h - 0.01, 0.0, 0.0, 0.01 + (h - 0.01) / 2, color),
        _cyl(r * 0.85, 0.002, 0.0, 0.0, h + 0.001, (inner[0], inner[1], inner[2], 1.0)),
    ]
    return _finish("bowl", parts, None, [Surface((0.0, 0.0, h), (0.6 * r, 0.6 * r))])


def _plate(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    r = _u(rng, 0.1, 0.13)
    color = _color(rng, ((0.97, 0.97, 0.96), *PASTEL), 0.02)
    parts = [
        _cyl(r, 0.016, 0.0, 0.0, 0.008, color),
        _cyl(r * 0.7, 0.002, 0.0, 0.0, 0.017, _fixed((0.9, 0.9, 0.88))),
    ]
    return _finish("plate", parts, None, [Surface((0.0, 0.0, 0.018), (0.7 * r, 0.7 * r))])


# --------------------------------------------------------------------------- pickupables


def _apple(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    r = _u(rng, 0.035, 0.045)
    color = _color(rng, ((0.8, 0.1, 0.1), (0.55, 0.8, 0.2), (0.9, 0.75, 0.2)), 0.06)
    parts = [_sph(r, 0.0, 0.0, r, color), _cyl(0.004, 0.02, 0.0, 0.0, 2 * r + 0.006, _fixed((0.35, 0.22, 0.1))),
             _box(0.012, 0.004, 0.002, 0.01, 0.0, 2 * r + 0.01, _fixed((0.2, 0.6, 0.2)))]
    return _finish("apple", parts)


def _tomato(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    r = _u(rng, 0.03, 0.038)
    color = _color(rng, ((0.93, 0.22, 0.1), (0.85, 0.15, 0.12)), 0.05)
    parts = [_sph(r, 0.0, 0.0, r, color), _cyl(r * 0.45, 0.006, 0.0, 0.0, 2 * r - 0.001, _fixed((0.15, 0.55, 0.15)))]
    return _finish("tomato", parts)


def _bread(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    length, w = _u(rng, 0.22, 0.3), _u(rng, 0.11, 0.14)
    crust = _color(rng, ((0.72, 0.48, 0.22), (0.6, 0.38, 0.18), (0.85, 0.65, 0.35)), 0.04)
    parts = [_box(length / 2, w / 2, 0.035, 0.0, 0.0, 0.035, crust),
             _cyl(w / 2, length - 0.01, 0.0, 0.0, 0.07, crust, axis=Axis.X)]
    return _finish("bread", parts)


def _potato(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    r = _u(rng, 0.028, 0.035)
    color = _color(rng, ((0.7, 0.55, 0.35), (0.62, 0.45, 0.3)), 0.05)
    parts = [_sph(r, -0.012, 0.0, r, color), _sph(r * 0.92, 0.015, 0.004, r * 0.95, color)]
    return _finish("potato", parts)


def _egg(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    color = _color(rng, ((0.97, 0.95, 0.9), (0.88, 0.75, 0.6)), 0.02)
    parts = [_sph(0.021, 0.0, 0.0, 0.021, color), _sph(0.017, 0.014, 0.0, 0.021, color)]
    return _finish("egg", parts)


def _mug(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    r, h = _u(rng, 0.038, 0.045), _u(rng, 0.09, 0.11)
    color = _color(rng, CERAMIC + BRIGHT, 0.05)
    parts = [_cyl(r, h, 0.0, 0.0, h / 2, color), _box(0.007, 0.02, h * 0.32, 0.0, r + 0.018, h * 0.5, color),
             _cyl(r * 0.85, 0.002, 0.0, 0.0, h + 0.001, _fixed((0.3, 0.18, 0.1)))]
    return _finish("mug", parts)


def _cup(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    r, h = _u(rng, 0.03, 0.036), _u(rng, 0.1, 0.13)
    color = _color(rng, ((0.7, 0.85, 0.95), (0.95, 0.95, 0.97), (0.95, 0.6, 0.6)), 0.04)
    parts = [_cyl(r * 0.85, h, 0.0, 0.0, h / 2, color), _cyl(r, 0.012, 0.0, 0.0, h - 0.006, _fixed((0.4, 0.5, 0.6)))]
    return _finish("cup", parts)


def _book(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    hx, hy, hz = _u(rng, 0.075, 0.1), _u(rng, 0.1, 0.13), _u(rng, 0.012, 0.025)
    cover = _color(rng, BRIGHT + FABRIC, 0.06)
    parts = [_box(hx, hy, hz, 0.0, 0.0, hz, cover),
             _box(hx - 0.004, hy - 0.006, hz - 0.003, 0.006, 0.0, hz, _fixed((0.96, 0.94, 0.88)))]
    return _finish("book", parts)


def _cellphone(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    color = _color(rng, ((0.1, 0.1, 0.12), (0.8, 0.8, 0.82), (0.6, 0.2, 0.25)), 0.03)
    parts = [_box(0.036, 0.075, 0.0045, 0.0, 0.0, 0.0045, color),
             _box(0.032, 0.068, 0.0006, 0.0, 0.0, 0.0096, _fixed((0.1, 0.2, 0.4)))]
    return _finish("cellphone", parts)


def _keychain(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    tag = _color(rng, BRIGHT, 0.05)
    parts = [_cyl(0.018, 0.004, 0.0, 0.0, 0.002, _fixed((0.75, 0.75, 0.78))),
             _box(0.028, 0.007, 0.002, 0.04, 0.0, 0.002, _fixed((0.8, 0.7, 0.3))),
             _box(0.014, 0.014, 0.004, -0.025, 0.0, 0.004, tag)]
    return _finish("keychain", parts)


def _pen(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    color = _color(rng, ((0.1, 0.2, 0.7), (0.1, 0.1, 0.1), (0.75, 0.1, 0.1)), 0.03)
    parts = [_cyl(0.005, 0.14, 0.0, 0.0, 0.006, _fixed((0.9, 0.9, 0.92)), axis=Axis.Y),
             _cyl(0.006, 0.04, 0.0, 0.06, 0.006, color, axis=Axis.Y)]
    return _finish("pen", parts)


def _pencil(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    length = _u(rng, 0.15, 0.19)
    parts = [_box(0.004, length / 2, 0.004, 0.0, 0.0, 0.004, _fixed((0.98, 0.8, 0.1))),
             _box(0.0045, 0.01, 0.0045, 0.0, length / 2 + 0.01, 0.0045, _fixed((0.95, 0.6, 0.65))),
             _box(0.003, 0.008, 0.003, 0.0, -length / 2 - 0.008, 0.004, _fixed((0.85, 0.7, 0.5)))]
    return _finish("pencil", parts)


def _remotecontrol(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    color = _color(rng, ((0.12, 0.12, 0.13), (0.3, 0.3, 0.33)), 0.03)
    parts = [_box(0.025, 0.09, 0.01, 0.0, 0.0, 0.01, color),
             _box(0.008, 0.008, 0.002, 0.0, 0.06, 0.021, _fixed((0.85, 0.15, 0.15))),
             _box(0.015, 0.035, 0.002, 0.0, -0.01, 0.021, _fixed((0.6, 0.6, 0.62)))]
    return _finish("remotecontrol", parts)


def _pillow(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    hx, hy, hz = _u(rng, 0.16, 0.22), _u(rng, 0.22, 0.3), _u(rng, 0.05, 0.065)
    color = _color(rng, PASTEL + FABRIC, 0.05)
    parts = [_box(hx, hy, hz * 0.7, 0.0, 0.0, hz * 0.7, color),
             _box(hx * 0.8, hy * 0.8, hz, 0.0, 0.0, hz, color)]
    return _finish("pillow", parts)


def _cloth(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    h = _u(rng, 0.1, 0.14)
    color = _color(rng, BRIGHT, 0.05)
    parts = [_box(h, h, 0.004, 0.0, 0.0, 0.004, color),
             _box(h, 0.015, 0.0045, 0.0, h * 0.4, 0.0045, _fixed((0.95, 0.95, 0.95)))]
    return _finish("cloth", parts)


def _soapbar(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    hx, hy, hz = _u(rng, 0.035, 0.045), _u(rng, 0.024, 0.03), _u(rng, 0.012, 0.016)
    color = _color(rng, PASTEL, 0.04)
    return _finish("soapbar", [_box(hx, hy, hz, 0.0, 0.0, hz, color)])


def _towel(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    hx, hy, hz = _u(rng, 0.12, 0.16), _u(rng, 0.08, 0.12), _u(rng, 0.025, 0.035)
    color = _color(rng, ((0.95, 0.95, 0.95), (0.3, 0.5, 0.8), (0.85, 0.4, 0.45), (0.45, 0.7, 0.5)), 0.04)
    stripe = tuple(c * 0.7 for c in color[:3])
    parts = [_box(hx, hy, hz, 0.0, 0.0, hz, color),
             _box(0.02, hy + 0.002, hz + 0.002, hx * 0.5, 0.0, hz, (stripe[0], stripe[1], stripe[2], 1.0))]
    return _finish("towel", parts)


def _alarmclock(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    color = _color(rng, (*BRIGHT, (0.15, 0.15, 0.16)), 0.04)
    parts = [_box(0.035, 0.06, 0.05, 0.0, 0.0, 0.05, color),
             _cyl(0.042, 0.004, 0.037, 0.0, 0.05, _fixed((0.97, 0.97, 0.95)), axis=Axis.X),
             _box(0.002, 0.003, 0.028, 0.04, 0.0, 0.062, DARK),
             _box(0.002, 0.02, 0.003, 0.04, 0.012, 0.05, DARK)]
    return _finish("alarmclock", parts)


def _vase(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    r, h = _u(rng, 0.05, 0.07), _u(rng, 0.14, 0.22)
    color = _color(rng, CERAMIC, 0.05)
    parts = [_cyl(r, h, 0.0, 0.0, h / 2, color), _cyl(r * 0.55, 0.07, 0.0, 0.0, h + 0.035, color),
             _cyl(r * 0.65, 0.012, 0.0, 0.0, h + 0.076, color)]
    return _finish("vase", parts)


# --------------------------------------------------------------------------- static objects


def _television(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    tv_w = width or _u(rng, 0.9, 1.3)
    tv_h = round(tv_w * 0.58, 3)
    stand = _color(rng, (*WOOD, (0.2, 0.2, 0.22)), 0.05)
    parts = [
        _box(0.2, tv_w / 2 + 0.12, 0.22, 0.0, 0.0, 0.22, stand),
        _box(0.08, 0.12, 0.015, -0.05, 0.0, 0.455, DARK),
        _box(0.02, 0.03, 0.04, -0.05, 0.0, 0.5, DARK),
        _box(0.025, tv_w / 2, tv_h / 2, -0.05, 0.0, 0.54 + tv_h / 2, DARK),
        _box(0.002, tv_w / 2 - 0.02, tv_h / 2 - 0.02, -0.023, 0.0, 0.54 + tv_h / 2, _fixed((0.12, 0.18, 0.3))),
    ]
    return _finish("television", parts)


def _houseplant(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    small = variant == "small"
    r = _u(rng, 0.05, 0.07) if small else _u(rng, 0.13, 0.18)
    pot_h = _u(rng, 0.08, 0.12) if small else _u(rng, 0.25, 0.35)
    pot = _color(rng, ((0.72, 0.38, 0.22), (0.9, 0.9, 0.88), (0.25, 0.25, 0.27)), 0.05)
    leaf = _color(rng, GREEN_LEAF, 0.06)
    foliage = r * (1.4 if small else 1.7)
    stem = 0.05 if small else _u(rng, 0.25, 0.5)
    parts = [_cyl(r, pot_h, 0.0, 0.0, pot_h / 2, pot),
             _cyl(0.012 if small else 0.02, stem, 0.0, 0.0, pot_h + stem / 2, _fixed((0.35, 0.25, 0.12))),
             _sph(foliage, 0.0, 0.0, pot_h + stem + foliage * 0.8, leaf),
             _sph(foliage * 0.7, foliage * 0.5, 0.0, pot_h + stem + foliage * 0.4, leaf)]
    return _finish("houseplant", parts)


def _floorlamp(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    h = _u(rng, 1.45, 1.65)
    shade = _color(rng, ((0.96, 0.9, 0.75), (0.9, 0.9, 0.9), (0.8, 0.6, 0.4)), 0.03)
    parts = [_cyl(0.15, 0.03, 0.0, 0.0, 0.015, DARK), _cyl(0.015, h, 0.0, 0.0, h / 2, STEEL),
             _cyl(0.19, 0.28, 0.0, 0.0, h + 0.06, shade)]
    return _finish("floorlamp", parts)


def _chair(rng: Rng, width: float | None, variant: str) -> ObjectModel:
    s, seat_h = _u(rng, 0.42, 0.48), _u(rng, 0.44, 0.47)
    color = _color(rng, (*WOOD, (0.2, 0.2, 0.22), (0.85, 0.85, 0.82)), 0.05)
    parts = [_box(s / 2, s / 2, 0.025, 0.0, 0.0, seat_h - 0.025, color), *_legs(s, s, seat_h - 0.05, 0.02, color, 0.0),
             _box(0.02, s / 2, 0.2, -s / 2 + 0.02, 0.0, seat_h + 0.2, color)]
    return _finish("chair", parts)


Builder = Callable[[Rng, float | None, str], ObjectModel]

BUILDERS: dict[str, Builder] = {
    "alarmclock": _alarmclock, "apple": _apple, "armchair": _armchair, "bed": _bed, "book": _book,
    "bowl": _bowl, "box": _box_container, "bread": _bread, "cabinet": _cabinet, "cellphone": _cellphone,
    "chair": _chair, "cloth": _cloth, "coffeetable": _coffeetable, "countertop": _countertop, "cup": _cup,
    "desk": _desk, "diningtable": _diningtable, "drawer": _drawer, "dresser": _dresser, "egg": _egg,
    "floorlamp": _floorlamp, "fridge": _fridge, "garbagecan": _garbagecan, "houseplant": _houseplant,
    "keychain": _keychain, "laptop": _laptop, "microwave": _microwave, "mug": _mug, "pan": _pan,
    "pen": _pen, "pencil": _pencil, "pillow": _pillow, "plate": _plate, "pot": _pot, "potato": _potato,
    "remotecontrol": _remotecontrol, "shelf": _shelf, "sidetable": _sidetable, "sinkbasin": _sinkbasin,
    "soapbar": _soapbar, "sofa": _sofa, "stoveburner": _stoveburner, "television": _television,
    "toilet": _toilet, "tomato": _tomato, "towel": _towel, "vase": _vase,
}

if tuple(sorted(BUILDERS)) != CLASSES:  # pragma: no cover - a programming error caught at import
    missing = sorted(set(CLASSES) - set(BUILDERS))
    extra = sorted(set(BUILDERS) - set(CLASSES))
    raise RuntimeError(f"catalog out of step with ogamus.core.classes: missing {missing}, extra {extra}")


def build_model(cls: str, rng: Rng, width: float | None = None, variant: str = "") -> ObjectModel:
    """One instance of ``cls``; ``width`` fixes the lateral size where a layout needs it."""
    try:
        builder = BUILDERS[cls]
    except KeyError:
        raise SceneError(f"unknown object type {cls!r}; the catalog has: {', '.join(CLASSES)}") from None
    return builder(rng, width, variant)


def is_openable(cls: str) -> bool:
    return cls in OPENABLE


def is_pickupable(cls: str) -> bool:
    return cls in PICKUPABLE


def is_receptacle(cls: str) -> bool:
    return cls in RECEPTACLE


def is_container(cls: str) -> bool:
    return cls in CONTAINER


def is_static(cls: str) -> bool:
    return cls in STATIC

"""A picture of one simulator state for people: RGB, colour-mapped depth and a labelled top-down map.

Drawn with OpenCV only. Used by ``ogamus sim view``; nothing here is needed to run the simulator.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ogamus.core.classes import OPENABLE, PICKUPABLE
from ogamus.core.types import Observation

if TYPE_CHECKING:
    from ogamus.sim.env import HouseholdEnv

Image = NDArray[np.uint8]

ROOM_FILL = {  # BGR
    "kitchen": (205, 215, 220),
    "living_room": (170, 200, 225),
    "bedroom": (225, 205, 190),
    "bathroom": (235, 230, 200),
}
FURNITURE = (120, 140, 160)
OPENABLE_COLOR = (60, 120, 220)
SMALL = (40, 160, 60)
TEXT = (20, 20, 20)


def colorize_depth(depth: NDArray[np.float32], max_depth: float | None = None) -> Image:
    """Near is warm, far is cool (TURBO) up to ``max_depth`` (default: the frame's farthest valid pixel);
    invalid pixels black."""
    import cv2

    valid = depth[depth > 0]
    top = max_depth if max_depth is not None else (float(valid.max()) if valid.size else 1.0)
    scaled = np.clip(depth / max(top, 1e-6), 0.0, 1.0)
    img = cv2.applyColorMap((255 - scaled * 255).astype(np.uint8), cv2.COLORMAP_TURBO)
    img[depth <= 0] = 0
    return np.asarray(img, dtype=np.uint8)


def top_down(env: HouseholdEnv, size: int = 900) -> Image:
    """The scene from above with walls, doorways, objects (labelled by type) and the agent's view cone."""
    import cv2

    scene = env.scene
    state = env.state
    x0, y0, x1, y1 = scene.bounds
    margin = 20
    scale = (size - 2 * margin) / max(x1 - x0, y1 - y0)
    img = np.full((size, size, 3), 255, dtype=np.uint8)

    def px(x: float, y: float) -> tuple[int, int]:
        return (round(margin + (x - x0) * scale), round(size - margin - (y - y0) * scale))

    def rect(r: tuple[float, float, float, float], color: tuple[int, int, int], thickness: int = -1) -> None:
        cv2.rectangle(img, px(r[0], r[3]), px(r[2], r[1]), color, thickness)

    for room in scene.rooms:
        rect(room.rect, ROOM_FILL.get(room.kind, (230, 230, 230)))
        cx, cy = px(room.rect[0] + 0.1, room.rect[3] - 0.1)
        cv2.putText(img, room.kind.replace("_", " "), (cx + 2, cy + 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    (110, 110, 110), 1, cv2.LINE_AA)
    for door in scene.doorways:
        rect(door.rect, (200, 235, 200))
    for wall in scene.walls:
        rect(wall, (60, 60, 60))
    lo, hi = state.boxes()
    floor_level = [i for i in range(state.n) if state.parent[i] < 0 and not state.is_hidden(i)]
    resting = [i for i in range(state.n) if state.parent[i] >= 0 and not state.is_hidden(i)]
    labels: list[tuple[int, int, str, tuple[int, int, int]]] = []
    for i in sorted(floor_level, key=lambda k: (state.models[k].wall_mounted, k)):  # wall cabinets on top
        color = OPENABLE_COLOR if state.types[i] in OPENABLE else FURNITURE
        fill = tuple(int(c + (255 - c) * 0.55) for c in color)
        if not state.models[i].wall_mounted:
            rect((lo[i, 0], lo[i, 1], hi[i, 0], hi[i, 1]), fill)  # type: ignore[arg-type]
        rect((lo[i, 0], lo[i, 1], hi[i, 0], hi[i, 1]), color, 1)
        cx, cy = px((lo[i, 0] + hi[i, 0]) / 2, (lo[i, 1] + hi[i, 1]) / 2)
        name = state.types[i] + (" (open)" if state.is_open(i) else "") + (" (wall)" if state.models[i].wall_mounted
                                                                           else "")
        labels.append((cx, cy + (10 if state.models[i].wall_mounted else 0), name, (40, 40, 40)))
    for i in resting:
        cls = state.types[i]
        if cls in PICKUPABLE:
            color = SMALL
        elif cls in OPENABLE:
            color = OPENABLE_COLOR
        else:
            color = FURNITURE
        if state.enclosed(i):
            color = (150, 150, 150)
        a, b = px(lo[i, 0], hi[i, 1]), px(hi[i, 0], lo[i, 1])
        centre = ((a[0] + b[0]) // 2, (a[1] + b[1]) // 2)
        if cls in PICKUPABLE and (b[0] - a[0] < 8 or b[1] - a[1] < 8):
            cv2.circle(img, centre, 4, color, -1, cv2.LINE_AA)
        else:
            cv2.rectangle(img, a, b, color, -1 if cls in PICKUPABLE else 1)
        labels.append((centre[0], centre[1] - 7, cls, color))
    for cx, cy, text, _ in labels:
        (w, h), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.34, 1)
        org = (cx - w // 2, cy + h // 2)
        cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, 0.34, TEXT, 1, cv2.LINE_AA)
    pose = env.camera_pose_world
    centre = px(pose.x, pose.y)
    radius = max(3, int(env.config.agent_radius * scale))
    half_fov = math.radians(env.fov / 2.0)
    reach = 1.5 * scale
    yaw = math.radians(pose.yaw)
    for side in (-1, 1):
        edge = yaw + side * half_fov
        end = (int(centre[0] + reach * math.cos(edge)), int(centre[1] - reach * math.sin(edge)))
        cv2.line(img, centre, end, (0, 0, 200), 1, cv2.LINE_AA)
    cv2.circle(img, centre, radius, (0, 0, 220), -1, cv2.LINE_AA)
    tip = (int(centre[0] + radius * 1.8 * math.cos(yaw)), int(centre[1] - radius * 1.8 * math.sin(yaw)))
    cv2.arrowedLine(img, centre, tip, (255, 255, 255), 2, cv2.LINE_AA, tipLength=0.5)
    # a 1 m scale bar
    cv2.line(img, (margin, size - 8), (margin + int(scale), size - 8), (0, 0, 0), 2)
    cv2.putText(img, "1 m", (margin + int(scale) + 5, size - 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1,
                cv2.LINE_AA)
    return img


def compose_view(env: HouseholdEnv, obs: Observation) -> Image:
    """RGB (top left) and depth (bottom left) next to the top-down map, with a caption."""
    import cv2

    panel = 448
    rgb = cv2.resize(obs.rgb[:, :, ::-1], (panel, panel), interpolation=cv2.INTER_NEAREST)
    valid = obs.depth[obs.depth > 0]
    far = float(valid.max()) if valid.size else env.config.max_depth
    depth = cv2.resize(colorize_depth(obs.depth, far), (panel, panel),
                       interpolation=cv2.INTER_NEAREST)
    left = np.concatenate([rgb, depth], axis=0)
    right = top_down(env, size=2 * panel)
    canvas = np.concatenate([left, np.full((2 * panel, 6, 3), 255, np.uint8), right], axis=1)
    title = np.full((34, canvas.shape[1], 3), 255, dtype=np.uint8)
    scene = env.scene
    p = obs.pose
    caption = (f"{scene.layout} seed {scene.seed}: {len(scene.objects)} objects, {len(scene.rooms)} room(s) | "
               f"step {obs.step} | map pose x {p.x:.2f} y {p.y:.2f} yaw {p.yaw:.0f} horizon {p.horizon:.0f}")
    cv2.putText(title, caption, (8, 23), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    for text, y in (("RGB", 20), (f"depth 0 (red) to {far:.1f} m (blue), black = no depth", panel + 20)):
        cv2.rectangle(canvas, (0, y - 16), (8 + 9 * len(text), y + 6), (255, 255, 255), -1)
        cv2.putText(canvas, text, (6, y), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    return np.concatenate([title, canvas], axis=0)

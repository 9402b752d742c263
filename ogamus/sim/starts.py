"""Start poses: where an episode may begin on a scene's free floor (used by the simulator and the task generator)."""

from __future__ import annotations

import numpy as np

from ogamus.core.errors import SceneError
from ogamus.core.types import SceneSpec, Vec3
from ogamus.sim.navgrid import NavGrid
from ogamus.sim.scene import SceneDescription, generate_scene, scene_rng

AGENT_RADIUS = 0.2


def scene_grid(scene: SceneDescription, radius: float = AGENT_RADIUS, resolution: float = 0.05) -> NavGrid:
    """The navigable grid of a scene in its initial state."""
    return NavGrid.build(scene.floor_rects(), scene.obstacle_rects(), radius, resolution)


def random_start(scene: SceneSpec, seed: int) -> tuple[Vec3, float]:
    """A free floor position (kept 0.15 m further from obstacles than needed) and a yaw multiple of 90."""
    description = generate_scene(scene.layout, scene.seed)
    rng = scene_rng(scene.layout, seed, "start")
    return start_pose(description, rng, scene_grid(description, radius=AGENT_RADIUS + 0.15))


def start_pose(scene: SceneDescription, rng: np.random.Generator, roomy: NavGrid) -> tuple[Vec3, float]:
    rows, cols = np.nonzero(roomy.free)
    if len(rows) == 0:
        raise SceneError(f"scene {scene.layout}/{scene.seed} has no free floor for the agent")
    k = int(rng.integers(len(rows)))
    x, y = roomy.centre(int(rows[k]), int(cols[k]))
    return (round(x, 3), round(y, 3), 0.0), float(rng.choice([0.0, 90.0, 180.0, 270.0]))

"""``HouseholdEnv``: the household simulator behind the ``ogamus.core.Env`` protocol.

The agent is a disc (``SimConfig.agent_radius``) with a camera at ``camera_height``. It moves in
0.25 m steps, turns in 30 degree steps and tilts its camera within +-60 degrees. Manipulation takes a
point in the map frame (the episode-start frame) and acts on the object meant by it: the object whose
box contains the point or lies within ``target_tolerance`` of it, with the needed affordance, visible in
the current frame and within ``reach`` of the camera. The agent holds at most one object; it is carried
out of sight (not rendered) and comes back where it is put.

Observations carry RGB, depth (quantised as the recorder stores it), intrinsics, the camera pose in
the map frame and in the world frame, and, when enabled, ground truth whose atoms are the single
truth that evaluation checks goals against.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ogamus.core.classes import CLASSES
from ogamus.core.errors import ActionError, SceneError
from ogamus.core.types import (
    Action,
    ActionKind,
    ActionResult,
    Atom,
    EpisodeSpec,
    GroundTruth,
    GTObject,
    Intrinsics,
    Observation,
    Pose,
    SceneSpec,
    Vec3,
    quantize_depth,
)
from ogamus.sim.camera import jpeg_frame
from ogamus.sim.config import SimConfig
from ogamus.sim.errors import EnvStateError
from ogamus.sim.geometry import Frame
from ogamus.sim.goals import check_goal_types
from ogamus.sim.meshes import write_meshes
from ogamus.sim.navgrid import NavGrid, disc_hits_rects
from ogamus.sim.scene import SceneDescription, find_spot, generate_scene
from ogamus.sim.starts import random_start
from ogamus.sim.state import SceneState, distance_to_boxes

_SIGNS = np.array([[sx, sy, sz] for sx in (0, 1) for sy in (0, 1) for sz in (0, 1)], dtype=np.float64)


def _normalise_yaw(yaw: float) -> float:
    y = round(yaw % 360.0, 9)
    return 0.0 if y >= 360.0 else y


TOUCH_SLACK = 0.03  # metres
DROP_HEIGHT = 0.6  # a Put lands on a surface at most this far below its point (the agent aims at most 0.6 m up)


class HouseholdEnv:
    """Deterministic pybullet household. The constructor only stores the config; ``reset`` builds."""

    def __init__(self, config: SimConfig | None = None) -> None:
        self.config = config if config is not None else SimConfig()
        if not isinstance(self.config, SimConfig):
            raise TypeError(f"config must be a SimConfig, got {type(self.config).__name__}")
        self._client: Any = None
        self._assets: tempfile.TemporaryDirectory[str] | None = None
        self._meshes: dict[str, str] = {}
        self._bullet: Any = None  # BulletScene
        self._scene_spec: SceneSpec | None = None
        self._scene: SceneDescription | None = None
        self._state: SceneState | None = None
        self._grid: NavGrid | None = None
        self._closed = False
        self._started = False
        self._done = False
        self._step = 0
        self._x = self._y = self._yaw = 0.0
        self._horizon = 0.0
        self._start = Frame(0.0, 0.0, 0.0, 0.0)
        self._fov = self.config.fov
        self._pixels = np.zeros(0, dtype=np.int64)
        self._last_mask: NDArray[np.int32] | None = None
        self._target_text = ""

    # ------------------------------------------------------------------ lifecycle

    def __enter__(self) -> HouseholdEnv:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    @property
    def description(self) -> str:
        """Simulator name and versions, for episode metadata."""
        from importlib.metadata import version

        from ogamus import __version__

        return f"ogamus.sim.HouseholdEnv {__version__} (pybullet {version('pybullet')}, TinyRenderer)"

    def close(self) -> None:
        """Release the physics client; safe to call more than once."""
        if self._client is not None:
            self._client.disconnect()
            self._client = None
        if self._assets is not None:
            self._assets.cleanup()
            self._assets = None
        self._bullet = None
        self._closed = True

    def reset(self, episode: EpisodeSpec) -> Observation:
        if not isinstance(episode, EpisodeSpec):
            raise SceneError(f"reset needs an EpisodeSpec, got {type(episode).__name__}")
        check_goal_types(episode.goal, episode.scene.layout)  # before anything is built: no step of a bad goal
        return self.reset_scene(episode.scene, episode.agent_position, episode.agent_rotation,
                                episode.initial_horizon, open_at_start=episode.open_at_start, fov=episode.agent_fov)

    def reset_scene(self, scene: SceneSpec, position: Vec3 | Sequence[float] | None = None, yaw: float = 0.0,
                    horizon: float = 30.0, open_at_start: Sequence[str] = (), fov: float | None = None
                    ) -> Observation:
        """Start an episode in ``scene`` at a world floor ``position`` (a free spot if None).

        A reset that raises leaves no episode running: the next ``step`` needs a successful reset.
        """
        if self._closed:
            raise EnvStateError("this HouseholdEnv is closed; create a new one")
        self._started = False
        unknown = [t for t in open_at_start if t not in CLASSES]
        if unknown:
            raise SceneError(f"open_at_start has unknown types {unknown}; expected names from the catalog "
                             f"({', '.join(CLASSES)})")
        self._load(scene)
        state, _ = self._require()
        state.reset()
        for i, cls in enumerate(state.types):
            if cls in open_at_start and state.openable[i] and not state.on_lid(i):
                state.set_open(i, True)
        if position is None:
            position, yaw = random_start(scene, scene.seed)
        try:
            pos = [float(v) for v in position]
        except (TypeError, ValueError):
            pos = []
        if len(pos) not in (2, 3) or not all(math.isfinite(v) for v in pos):
            raise SceneError(f"agent position must be 2 or 3 finite numbers (x, y[, z]), got {position!r}")
        if not (isinstance(yaw, int | float) and math.isfinite(yaw)):
            raise SceneError(f"agent rotation (yaw, degrees) must be a finite number, got {yaw!r}")
        limit = self.config.max_horizon
        if not (isinstance(horizon, int | float) and -limit <= horizon <= limit):
            raise SceneError(f"initial horizon must be within [-{limit}, {limit}] degrees, got {horizon!r}")
        fov_value = self.config.fov if fov is None else float(fov)
        if not 1.0 <= fov_value < 179.0:
            raise SceneError(f"agent field of view must be in [1, 179) degrees, got {fov}")
        blocker = self._collision(pos[0], pos[1])
        if blocker is not None:
            raise SceneError(f"agent start ({pos[0]:.2f}, {pos[1]:.2f}) in scene {scene.layout}/{scene.seed} "
                             f"is not free: {blocker}")
        self._x, self._y = pos[0], pos[1]
        self._yaw = _normalise_yaw(float(yaw))
        self._horizon = float(horizon)
        self._fov = fov_value
        self._start = Frame(self._x, self._y, 0.0, self._yaw)
        state.set_agent(Frame(self._x, self._y, 0.0, self._yaw))
        self._step = 0
        self._done = False
        self._started = True
        self._pixels = np.zeros(state.n, dtype=np.int64)
        return self._observe(None, None)

    def step(self, action: Action) -> tuple[Observation, ActionResult]:
        if self._closed:
            raise EnvStateError("this HouseholdEnv is closed; create a new one")
        if not self._started:
            raise EnvStateError("step() before reset(): start an episode with reset(episode) first")
        if self._done:
            raise EnvStateError(f"the episode is over (Stop at step {self._step}); call reset() for a new one")
        if not isinstance(action, Action):
            raise ActionError(f"step() needs an ogamus.core.Action, got {type(action).__name__}: {action!r}")
        result = self._execute(action)
        self._step += 1
        return self._observe(action, result), result

    # ------------------------------------------------------------------ accessors

    @property
    def scene(self) -> SceneDescription:
        """The description of the current scene."""
        return self._require()[1]

    @property
    def state(self) -> SceneState:
        """The live scene state (poses, joints, what is held); for tools and tests, read-only by convention."""
        return self._require()[0]

    @property
    def fov(self) -> float:
        """The vertical field of view of the current episode, degrees."""
        return self._fov

    @property
    def agent_position_world(self) -> Vec3:
        return (self._x, self._y, 0.0)

    @property
    def camera_pose_world(self) -> Pose:
        return Pose(self._x, self._y, self.config.camera_height, self._yaw, self._horizon)

    @property
    def done(self) -> bool:
        return self._done

    @property
    def start_frame(self) -> Frame:
        """The episode-start floor frame (the map frame) in world coordinates."""
        return self._start

    def intrinsics(self) -> Intrinsics:
        return Intrinsics.from_fov(self.config.width, self.config.height, self._fov)

    def nav_grid(self) -> NavGrid:
        """The navigable grid for the agent's disc (obstacles never move: only pickupables do)."""
        if self._grid is None:
            state, scene = self._require()
            self._grid = NavGrid.build(scene.floor_rects(), state.floor_obstacles().tolist(),
                                       self.config.agent_radius, self.config.nav_resolution)
        return self._grid

    def geodesic_distance(self, object_ids: Sequence[str], within: float = 1.0) -> float:
        """Shortest navigable path (m) from the agent to a free cell within ``within`` m of any of the objects."""
        state, _ = self._require()
        if isinstance(object_ids, str):
            raise SceneError(f"object_ids must be a sequence of ids, got the string {object_ids!r}")
        missing = [o for o in object_ids if o not in state.index]
        if missing:
            raise SceneError(f"unknown object ids {missing}; the scene has e.g. {state.ids[:5]}")
        if not (within >= 0 and math.isfinite(within)):
            raise SceneError(f"within must be a non-negative distance, got {within}")
        grid = self.nav_grid()
        rects = [state.footprint(state.index[o]) for o in object_ids]
        return grid.geodesic(self._x, self._y, grid.near_rects(rects, within))

    def ground_truth_objects(self) -> tuple[GTObject, ...]:
        """GT objects in the map frame without rendering (visible pixels are those of the last frame)."""
        return self._gt_objects()

    def visible_pixels(self) -> NDArray[np.int64]:
        """Pixels of each object (by mask id) in the last frame."""
        return self._pixels.copy()

    def ground_truth(self) -> GroundTruth:
        """The ground truth of the last frame."""
        objects = self._gt_objects()
        mask = self._last_mask if self._last_mask is not None else np.full(
            (self.config.height, self.config.width), -1, dtype=np.int32)
        return GroundTruth(mask, objects, self._atoms(objects))

    def place_agent(self, position: Sequence[float], yaw: float, horizon: float) -> Observation:
        """Move the agent without an action (tools: task checks, views). Not part of the ``Env`` protocol;
        the step counter and the map frame stay as they are."""
        self._require()
        self._x, self._y = float(position[0]), float(position[1])
        self._yaw, self._horizon = _normalise_yaw(yaw), float(horizon)
        state, _ = self._require()
        state.set_agent(Frame(self._x, self._y, 0.0, self._yaw))
        return self._observe(None, None)

    def world_to_map(self, x: float, y: float, z: float) -> Vec3:
        return self._start.inverse_apply(x, y, z)

    def map_to_world(self, x: float, y: float, z: float) -> Vec3:
        p = self._start.apply(np.array([[x, y, z]], dtype=np.float64))[0]
        return (float(p[0]), float(p[1]), float(p[2]))

    # ------------------------------------------------------------------ internals

    def _require(self) -> tuple[SceneState, SceneDescription]:
        if self._state is None or self._scene is None:
            raise EnvStateError("no scene loaded: call reset(episode) first")
        return self._state, self._scene

    def _load(self, spec: SceneSpec) -> None:
        if not isinstance(spec, SceneSpec):
            raise SceneError(f"scene must be a SceneSpec(layout, seed), got {spec!r}")
        if self._scene_spec == spec and self._bullet is not None:
            return
        description = generate_scene(spec.layout, spec.seed)
        from ogamus.sim.bullet import BulletScene, connect

        if self._client is None:
            self._client = connect()
            self._assets = tempfile.TemporaryDirectory(prefix="ogamus-sim-")
            self._meshes = write_meshes(Path(self._assets.name))
        self._bullet = BulletScene(self._client, description, self._meshes)
        self._scene, self._scene_spec = description, spec
        self._state = SceneState(description)
        self._grid = None

    def _collision(self, x: float, y: float) -> str | None:
        """What a disc at (x, y) would hit, or None when it is free."""
        state, scene = self._require()
        if not any(x0 <= x <= x1 and y0 <= y <= y1 for x0, y0, x1, y1 in scene.floor_rects()):
            return "the outside of the building"
        hits = np.flatnonzero(disc_hits_rects(x, y, self.config.agent_radius, state.floor_obstacles()))
        if len(hits) == 0:
            return None
        names = state.floor_obstacle_names()
        objects = [int(h) for h in hits if names[int(h)] != "a wall"]
        return names[objects[0]] if objects else names[int(hits[0])]

    def _execute(self, action: Action) -> ActionResult:
        kind = action.kind
        cfg = self.config
        if kind is ActionKind.MOVE_AHEAD:
            a = math.radians(self._yaw)
            nx = round(self._x + cfg.move_step * math.cos(a), 9)
            ny = round(self._y + cfg.move_step * math.sin(a), 9)
            for f in (0.5, 1.0):
                blocker = self._collision(self._x + f * (nx - self._x), self._y + f * (ny - self._y))
                if blocker is not None:
                    return ActionResult.failed(f"MoveAhead blocked: the agent would collide with {blocker}")
            self._x, self._y = nx, ny
            self._require()[0].set_agent(Frame(self._x, self._y, 0.0, self._yaw))
            return ActionResult.ok()
        if kind in (ActionKind.ROTATE_LEFT, ActionKind.ROTATE_RIGHT):
            sign = 1.0 if kind is ActionKind.ROTATE_LEFT else -1.0
            self._yaw = _normalise_yaw(self._yaw + sign * cfg.rotate_step)
            self._require()[0].set_agent(Frame(self._x, self._y, 0.0, self._yaw))
            return ActionResult.ok()
        if kind in (ActionKind.LOOK_UP, ActionKind.LOOK_DOWN):
            new = self._horizon + (-cfg.look_step if kind is ActionKind.LOOK_UP else cfg.look_step)
            if abs(new) > cfg.max_horizon + 1e-6:
                way = "up" if kind is ActionKind.LOOK_UP else "down"
                return ActionResult.failed(f"{kind.value} failed: the camera cannot tilt further {way} "
                                           f"(horizon {self._horizon:+.0f}, limit +-{cfg.max_horizon:.0f} degrees)")
            self._horizon = float(new)
            return ActionResult.ok()
        if kind is ActionKind.STOP:
            self._done = True
            return ActionResult.ok()
        assert action.target is not None  # guaranteed by Action for manipulation kinds
        point = self._target_world(action)
        self._target_text = f"({action.target[0]:.2f}, {action.target[1]:.2f}, {action.target[2]:.2f}) map frame"
        if kind is ActionKind.PICK_UP:
            return self._pick_up(point)
        if kind is ActionKind.PUT:
            return self._put(point)
        return self._open_close(point, kind is ActionKind.OPEN)

    def _target_world(self, action: Action) -> NDArray[np.float64]:
        assert action.target is not None
        _, scene = self._require()
        wx, wy, wz = self.map_to_world(*action.target)
        x0, y0, x1, y1 = scene.bounds
        margin = 1.0
        if not (x0 - margin <= wx <= x1 + margin and y0 - margin <= wy <= y1 + margin
                and -margin <= wz <= scene.wall_height + margin):
            raise ActionError(
                f"{action.kind.value} target {action.target} (map frame) lies outside the scene: in world "
                f"coordinates ({wx:.2f}, {wy:.2f}, {wz:.2f}), expected within x [{x0:.2f}, {x1:.2f}], "
                f"y [{y0:.2f}, {y1:.2f}], z [0, {scene.wall_height:.2f}] (+-{margin} m)")
        return np.array([wx, wy, wz], dtype=np.float64)

    def _choose(self, point: NDArray[np.float64], allowed: NDArray[np.bool_], what: str) -> tuple[int, str]:
        """The object meant by ``point`` among ``allowed``; (-1, reason) when there is none."""
        state, _ = self._require()
        lo, hi = state.boxes()
        d = distance_to_boxes(point, lo, hi)
        shown = np.array([not state.is_hidden(i) for i in range(state.n)])
        near = (d <= self.config.target_tolerance) & shown
        candidates = np.flatnonzero(near & allowed)
        where = self._target_text
        if len(candidates) == 0:
            others = np.flatnonzero(near)
            if len(others):
                nearest = int(others[np.argmin(d[others])])
                return -1, f"no {what} object at {where}: the object there is {state.ids[nearest]}"
            return -1, f"no object within {self.config.target_tolerance:.2f} m of the target point {where}"
        visible = [int(c) for c in candidates if self._pixels[c] > 0]
        pool = visible or [int(c) for c in candidates]
        # a point on a small thing often lies a few millimetres outside its box (it was measured on the
        # visible surface) while inside the box of the furniture it stands on: the thing resting on the other
        # is meant; of things side by side, the nearer (a vase, not the soap bottle 3 cm from it)
        containing = [c for c in pool if d[c] <= TOUCH_SLACK]
        if containing:
            resting = set(containing)
            leaves = [c for c in containing if not resting & set(state.descendants(c))]
            return min(leaves or containing, key=lambda c: (float(d[c]), c)), ""
        return min(pool, key=lambda c: (float(d[c]), c)), ""

    def _surface_below(self, point: NDArray[np.float64], allowed: NDArray[np.bool_]) -> tuple[int, int]:
        """The receptacle (and surface, -1 for its own choice) a thing let go at ``point`` lands on: the first
        one met straight below the point, among the receptacles meant by it (within the target tolerance, not
        hidden) — a usable surface whose rectangle holds the point's x, y, or a receptacle whose box holds them
        and whose top lies below the point (a pan on a burner is met before the burner), at most
        ``DROP_HEIGHT`` below (or ``TOUCH_SLACK`` above). Nothing below the point: the usable surface
        horizontally nearest it (within the target tolerance: a point by the edge of a table). (-1, -1) when
        there is none. A point above a sink's basin means the basin, though it lies inside the sink's box; a
        point above a side table beside a bed means the table, though the bed's box is nearer."""
        state, _ = self._require()
        lo, hi = state.boxes()
        d = distance_to_boxes(point, lo, hi)
        px, py, pz = (float(v) for v in point)
        tolerance = self.config.target_tolerance
        best: tuple[float, float, int, int] | None = None

        def consider(off: float, height: float, r: int, k: int) -> None:
            nonlocal best
            key = (off, height, r, k)
            if -TOUCH_SLACK <= height <= DROP_HEIGHT and off <= tolerance and (best is None or key < best):
                best = key

        for r in (int(i) for i in np.flatnonzero((d <= tolerance) & allowed)):
            if state.is_hidden(r):
                continue
            if lo[r, 0] <= px <= hi[r, 0] and lo[r, 1] <= py <= hi[r, 1]:
                consider(0.0, pz - float(hi[r, 2]), r, -1)
            surfaces = state.models[r].surfaces
            for k in state.models[r].usable_surfaces():
                lx, ly, lz = state.surface_frame(r, k).inverse_apply(px, py, pz)
                surface = surfaces[k]
                consider(math.hypot(max(0.0, abs(lx - surface.center[0]) - surface.half[0]),
                                    max(0.0, abs(ly - surface.center[1]) - surface.half[1])),
                         lz - surface.center[2], r, k)
        return (-1, -1) if best is None else (best[2], best[3])

    def _check_reach(self, i: int, verb: str) -> str:
        state, _ = self._require()
        if self._pixels[i] <= 0:
            return f"cannot {verb} {state.ids[i]}: it is not visible in the current frame"
        lo, hi = state.boxes()
        camera = np.array([self._x, self._y, self.config.camera_height])
        distance = float(distance_to_boxes(camera, lo[i:i + 1], hi[i:i + 1])[0])
        if distance > self.config.reach:
            return f"cannot {verb} {state.ids[i]}: it is {distance:.2f} m away (reach {self.config.reach:.2f} m)"
        return ""

    def _pick_up(self, point: NDArray[np.float64]) -> ActionResult:
        state, _ = self._require()
        if state.held >= 0:
            return ActionResult.failed(f"PickUp failed: already holding {state.ids[state.held]}")
        i, reason = self._choose(point, state.pickupable, "pickupable")
        if i < 0:
            return ActionResult.failed(f"PickUp failed: {reason}")
        problem = self._check_reach(i, "pick up")
        if problem:
            return ActionResult.failed(f"PickUp failed: {problem}")
        state.pick(i)
        return ActionResult.ok()

    def _put(self, point: NDArray[np.float64]) -> ActionResult:
        state, _ = self._require()
        held = state.held
        if held < 0:
            return ActionResult.failed("Put failed: the agent is not holding anything")
        allowed = state.receptacle.copy()
        allowed[held] = False
        for k in state.descendants(held):
            allowed[k] = False
        r, below = self._surface_below(point, allowed)
        reason = ""
        if r < 0:
            r, reason = self._choose(point, allowed, "receptacle")
        if r < 0:
            return ActionResult.failed(f"Put failed: {reason}")
        problem = self._check_reach(r, f"put {state.ids[held]} on")
        if problem:
            return ActionResult.failed(f"Put failed: {problem}")
        if state.openable[r] and state.container[r] and not state.is_open(r):
            return ActionResult.failed(f"Put failed: {state.ids[r]} is closed; open it first")
        model = state.models[held]
        held_yaw = state.world(held).yaw
        surfaces = state.models[r].surfaces
        order = sorted(state.models[r].usable_surfaces(),
                       key=lambda k: (k != below, abs(state.surface_frame(r, k).z + surfaces[k].center[2] - point[2]),
                                      k))
        for k in order:
            frame = state.surface_frame(r, k)
            lx, ly, _ = frame.inverse_apply(float(point[0]), float(point[1]), float(point[2]))
            carried = held_yaw - frame.yaw
            # as carried, else turned a quarter (a long thing across a shelf), else squared up with the
            # surface: a thing carried at a slant takes more room than the same thing set down straight
            for yaw in dict.fromkeys((carried, carried + 90.0, 0.0, 90.0)):
                spot = find_spot(surfaces[k], model, yaw, state.free_check(r, k, model, yaw, moving=held),
                                 target=(lx, ly))
                if spot is not None:
                    state.place(held, r, k, Frame(spot[0], spot[1], surfaces[k].center[2], yaw))
                    return ActionResult.ok()
        return ActionResult.failed(f"Put failed: no free space for {state.ids[held]} on {state.ids[r]}")

    def _open_close(self, point: NDArray[np.float64], opening: bool) -> ActionResult:
        state, _ = self._require()
        verb = "Open" if opening else "Close"
        i, reason = self._choose(point, state.openable, "openable")
        if i < 0:
            return ActionResult.failed(f"{verb} failed: {reason}")
        problem = self._check_reach(i, verb.lower())
        if problem:
            return ActionResult.failed(f"{verb} failed: {problem}")
        if state.is_open(i) == opening:
            return ActionResult.failed(f"{verb} failed: {state.ids[i]} is already {'open' if opening else 'closed'}")
        on_lid = state.on_lid(i)
        if opening and on_lid:
            return ActionResult.failed(f"Open failed: {', '.join(state.ids[k] for k in on_lid)} rests on the lid of "
                                       f"{state.ids[i]}; take it off first")
        state.set_open(i, opening)
        return ActionResult.ok()

    def _map_pose(self) -> Pose:
        mx, my, _ = self._start.inverse_apply(self._x, self._y, 0.0)
        return Pose(round(mx, 9), round(my, 9), self.config.camera_height,
                    _normalise_yaw(self._yaw - self._start.yaw), self._horizon)

    def raw_camera_call(self) -> None:
        """pybullet's camera call alone, at the current pose and with the episode's camera: the floor a step's
        time is measured against (``ogamus bench sim``); nothing is decoded or kept."""
        cfg = self.config
        self._require()
        self._bullet.camera_image(self.camera_pose_world, self._fov, cfg.width, cfg.height, cfg.near, cfg.max_depth)

    def _observe(self, action: Action | None, result: ActionResult | None) -> Observation:
        state, _ = self._require()
        cfg = self.config
        self._bullet.sync(state)
        world_pose = self.camera_pose_world
        rgb, depth, mask = self._bullet.render(world_pose, self._fov, cfg.width, cfg.height, cfg.near, cfg.max_depth)
        self._last_mask = mask
        self._pixels = np.bincount(mask[mask >= 0].ravel(), minlength=state.n).astype(np.int64)
        truth = None
        if cfg.ground_truth:
            objects = self._gt_objects()
            truth = GroundTruth(mask, objects, self._atoms(objects))
        jpeg = None
        if cfg.rgb_jpeg_quality is not None:
            rgb, jpeg = jpeg_frame(rgb, cfg.rgb_jpeg_quality)
        return Observation(
            step=self._step, time=round(self._step * cfg.step_period, 9), rgb=rgb, depth=quantize_depth(depth),
            intrinsics=self.intrinsics(), pose=self._map_pose(), world_pose=world_pose, last_action=action,
            last_result=result, ground_truth=truth, rgb_jpeg=jpeg)

    def _gt_objects(self) -> tuple[GTObject, ...]:
        state, _ = self._require()
        lo, hi = state.boxes()
        corners = lo[:, None, :] + _SIGNS[None, :, :] * (hi - lo)[:, None, :]  # n x 8 x 3
        a = math.radians(self._start.yaw)
        c, s = math.cos(a), math.sin(a)
        dx, dy = corners[..., 0] - self._start.x, corners[..., 1] - self._start.y
        mx, my = c * dx + s * dy, -s * dx + c * dy
        mlo = np.stack([mx.min(axis=1), my.min(axis=1), corners[..., 2].min(axis=1)], axis=1)
        mhi = np.stack([mx.max(axis=1), my.max(axis=1), corners[..., 2].max(axis=1)], axis=1)
        centre = (mlo + mhi) / 2.0
        agent_map = self._map_pose()
        horizontal = np.hypot(centre[:, 0] - agent_map.x, centre[:, 1] - agent_map.y).round(6).tolist()
        pixels = (self._pixels if len(self._pixels) == state.n else np.zeros(state.n, dtype=np.int64)).tolist()
        centres, lows, highs = centre.round(6).tolist(), mlo.round(6).tolist(), mhi.round(6).tolist()
        out = []
        for i in range(state.n):
            openable = bool(state.openable[i])
            parent = state.parent[i]
            out.append(GTObject(
                id=state.ids[i], type=state.types[i], mask_id=i,
                position=tuple(centres[i]), aabb_min=tuple(lows[i]), aabb_max=tuple(highs[i]),
                openable=openable, is_open=state.is_open(i) if openable else None,
                openness=round(state.openness(i), 6) if openable else 0.0,
                pickupable=bool(state.pickupable[i]), receptacle=bool(state.receptacle[i]),
                parent=None if parent < 0 else state.ids[parent], inside=state.inside(i), held=state.held == i,
                visible_pixels=pixels[i], distance=horizontal[i]))
        return tuple(out)

    def _atoms(self, objects: Sequence[GTObject]) -> frozenset[Atom]:
        state, _ = self._require()
        lo, hi = state.boxes()
        camera = np.array([self._x, self._y, self.config.camera_height])
        near = distance_to_boxes(camera, lo, hi) <= self.config.reach
        atoms: set[Atom] = set()
        for i, obj in enumerate(objects):
            if obj.parent is not None:
                atoms.add(Atom("inside" if obj.inside else "on", (obj.id, obj.parent)))
            if obj.is_open:
                atoms.add(Atom("open", (obj.id,)))
            if obj.held:
                atoms.add(Atom("holding", (obj.id,)))
            if near[i]:
                atoms.add(Atom("close_to", (obj.id,)))
            if obj.visible_pixels >= self.config.viewing_pixels:
                atoms.add(Atom("viewing", (obj.id,)))
        if state.held < 0:
            atoms.add(Atom("hand_free"))
        return frozenset(atoms)

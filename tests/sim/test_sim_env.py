"""HouseholdEnv: determinism, collisions, every action's success and failure, ground truth, camera model."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest
from envtest import EnvContract

from ogamus.core import (
    Action,
    ActionError,
    ActionKind,
    Atom,
    ConfigError,
    Env,
    EpisodeSpec,
    Observation,
    SceneError,
    SceneSpec,
)
from ogamus.sim.config import SimConfig
from ogamus.sim.env import HouseholdEnv
from ogamus.sim.errors import EnvStateError
from ogamus.sim.starts import random_start
from ogamus.sim.tasks import witness_pose

KITCHEN = SceneSpec("kitchen", 0)


def start(env: HouseholdEnv, spec: SceneSpec = KITCHEN, horizon: float = 30.0) -> Observation:
    position, yaw = random_start(spec, spec.seed)
    return env.reset_scene(spec, position, yaw, horizon)


def look_at(env: HouseholdEnv, object_id: str) -> Observation:
    """Stand where ``object_id`` is seen within reach (keeps the episode's map frame)."""
    i = env.state.index[object_id]
    pose = witness_pose(env, i, start_yaw=env.start_frame.yaw)
    assert pose is not None, f"no view of {object_id}"
    return env.place_agent(pose[:2], pose[2], pose[3])


def gt(obs: Observation, object_id: str) -> tuple[float, float, float]:
    assert obs.ground_truth is not None
    return obs.ground_truth.by_id()[object_id].position


def atoms(obs: Observation) -> frozenset[Atom]:
    assert obs.ground_truth is not None
    return obs.ground_truth.atoms


def frame_hash(obs: Observation) -> str:
    assert obs.ground_truth is not None
    h = hashlib.sha256()
    for array in (obs.rgb, obs.depth, obs.ground_truth.instance_mask):
        h.update(np.ascontiguousarray(array).tobytes())
    h.update(repr(obs.pose).encode())
    return h.hexdigest()


ROUTE = [ActionKind.ROTATE_LEFT, ActionKind.MOVE_AHEAD, ActionKind.LOOK_DOWN, ActionKind.ROTATE_RIGHT,
         ActionKind.MOVE_AHEAD, ActionKind.MOVE_AHEAD, ActionKind.LOOK_UP, ActionKind.ROTATE_LEFT,
         ActionKind.ROTATE_LEFT, ActionKind.MOVE_AHEAD]


def test_one_seed_gives_the_same_frames_in_two_envs(kitchen_env: HouseholdEnv) -> None:
    other = HouseholdEnv()
    distractor = HouseholdEnv()
    try:
        a, b = start(kitchen_env), start(other)
        start(distractor, SceneSpec("bathroom", 3))
        assert frame_hash(a) == frame_hash(b)
        for kind in ROUTE:  # interleaved with a third env in another scene: clients must not interfere
            a, ra = kitchen_env.step(Action(kind))
            distractor.step(Action(ActionKind.ROTATE_LEFT))
            b, rb = other.step(Action(kind))
            assert ra == rb and frame_hash(a) == frame_hash(b)
        assert frame_hash(start(kitchen_env, SceneSpec("kitchen", 1))) != frame_hash(start(other))
    finally:
        other.close()
        distractor.close()


def test_walking_into_a_wall_fails_with_a_reason(kitchen_env: HouseholdEnv) -> None:
    start(kitchen_env)
    grid = kitchen_env.nav_grid()
    x0 = kitchen_env.scene.rooms[0].rect[0]
    xs, _ = grid.centres()
    rows, cols = np.nonzero(grid.free & ((xs[None, :] - x0) < 0.35))  # free cells next to the west wall
    tried = 0
    for r, c in zip(rows, cols, strict=True):
        x, y = grid.centre(int(r), int(c))
        kitchen_env.reset_scene(KITCHEN, (x, y, 0.0), 180.0)  # facing the wall
        tried += 1  # noqa: SIM113 - counted for the failure message
        obs, result = kitchen_env.step(Action(ActionKind.MOVE_AHEAD))
        assert not result.success
        assert "collide" in result.reason and obs.last_result == result
        assert (obs.pose.x, obs.pose.y) == (0.0, 0.0), "a blocked MoveAhead must not move the agent"
        if "a wall" in result.reason:
            break
    else:
        pytest.fail(f"none of {tried} spots by the west wall reported the wall")


def test_moving_turning_and_the_map_frame(kitchen_env: HouseholdEnv) -> None:
    position, yaw = random_start(KITCHEN, 0)
    for extra in (0.0, 90.0, 180.0, 270.0):
        obs = kitchen_env.reset_scene(KITCHEN, position, yaw + extra)
        assert (obs.pose.x, obs.pose.y, obs.pose.z, obs.pose.yaw) == (0.0, 0.0, 1.5, 0.0)
        assert obs.world_pose is not None and obs.world_pose.yaw == pytest.approx((yaw + extra) % 360)
        moved, result = kitchen_env.step(Action(ActionKind.MOVE_AHEAD))
        if result.success:
            break
    else:
        pytest.fail("no free direction from the start")
    assert moved.pose.x == pytest.approx(0.25) and moved.pose.y == pytest.approx(0.0, abs=1e-9)
    assert moved.world_pose is not None
    wx, wy, _ = kitchen_env.agent_position_world
    assert math.hypot(wx - position[0], wy - position[1]) == pytest.approx(0.25)
    turned, _ = kitchen_env.step(Action(ActionKind.ROTATE_LEFT))
    assert turned.pose.yaw == pytest.approx(30.0)
    for _ in range(11):
        turned, result = kitchen_env.step(Action(ActionKind.ROTATE_RIGHT))
        assert result.success
    assert turned.pose.yaw == pytest.approx(60.0)  # 30 - 11 * 30 = -300, i.e. 60
    # ground truth lives in the map frame: the world box of an object, moved into the episode frame
    state = kitchen_env.state
    lo, hi = state.boxes()
    i = state.types.index("fridge")
    centre = kitchen_env.world_to_map(*((lo[i] + hi[i]) / 2).tolist())
    assert gt(turned, state.ids[i]) == pytest.approx(centre, abs=1e-5)
    assert turned.time == pytest.approx(turned.step * kitchen_env.config.step_period)


def test_looking_up_and_down_is_clamped(kitchen_env: HouseholdEnv) -> None:
    start(kitchen_env, horizon=0.0)
    horizons = []
    for kind in [ActionKind.LOOK_DOWN] * 3 + [ActionKind.LOOK_UP] * 5:
        obs, result = kitchen_env.step(Action(kind))
        horizons.append((obs.pose.horizon, result.success))
        if not result.success:
            assert "cannot tilt further" in result.reason
    assert horizons == [(30, True), (60, True), (60, False), (30, True), (0, True), (-30, True), (-60, True),
                        (-60, False)]


def test_things_in_a_closed_fridge_are_invisible_until_it_opens(kitchen_env: HouseholdEnv) -> None:
    start(kitchen_env)
    state = kitchen_env.state
    fridge = state.ids[state.types.index("fridge")]
    contents = [state.ids[c] for c in state.children[state.index[fridge]]]
    assert contents, "kitchen 0 keeps food in the fridge"
    obs = look_at(kitchen_env, fridge)
    truth = obs.ground_truth
    assert truth is not None
    assert all(truth.by_id()[c].visible_pixels == 0 for c in contents)
    assert not (truth.instance_mask[:, :, None] == [state.index[c] for c in contents]).any()
    assert Atom("open", (fridge,)) not in truth.atoms
    closed_box = truth.by_id()[fridge]
    opened, result = kitchen_env.step(Action(ActionKind.OPEN, gt(obs, fridge)))
    assert result.success, result.reason
    truth = opened.ground_truth
    assert truth is not None
    assert Atom("open", (fridge,)) in truth.atoms
    record = truth.by_id()[fridge]
    assert record.is_open and record.openness == 1.0
    assert record.aabb_max != closed_box.aabb_max or record.aabb_min != closed_box.aabb_min  # the door swung
    assert sum(truth.by_id()[c].visible_pixels for c in contents) > 0
    assert all(Atom("inside", (c, fridge)) in truth.atoms for c in contents)
    _, result = kitchen_env.step(Action(ActionKind.OPEN, gt(obs, fridge)))
    assert not result.success and "already open" in result.reason
    closed, result = kitchen_env.step(Action(ActionKind.CLOSE, gt(obs, fridge)))
    assert result.success
    assert Atom("open", (fridge,)) not in atoms(closed)
    assert all(closed.ground_truth.by_id()[c].visible_pixels == 0 for c in contents)  # type: ignore[union-attr]
    _, result = kitchen_env.step(Action(ActionKind.CLOSE, gt(obs, fridge)))
    assert not result.success and "already closed" in result.reason


def _on_counter(env: HouseholdEnv) -> tuple[str, str]:
    state = env.state
    for i in range(state.n):
        p = state.parent[i]
        if state.pickupable[i] and p >= 0 and state.types[p] == "countertop" and not state.children[i]:
            return state.ids[i], state.ids[p]
    raise AssertionError("no pickupable on a countertop")


def test_pick_up_and_put_move_an_object_between_receptacles(kitchen_env: HouseholdEnv) -> None:
    start(kitchen_env)
    item, counter = _on_counter(kitchen_env)
    obs = look_at(kitchen_env, item)
    assert Atom("on", (item, counter)) in atoms(obs) and Atom("hand_free") in atoms(obs)
    _, result = kitchen_env.step(Action(ActionKind.PUT, gt(obs, counter)))
    assert not result.success and "not holding" in result.reason
    held, result = kitchen_env.step(Action(ActionKind.PICK_UP, gt(obs, item)))
    assert result.success, result.reason
    record = held.ground_truth.by_id()[item]  # type: ignore[union-attr]
    assert record.held and record.parent is None and record.visible_pixels == 0
    assert Atom("holding", (item,)) in atoms(held) and Atom("hand_free") not in atoms(held)
    assert not any(a.predicate == "on" and a.args[0] == item for a in atoms(held))
    other = next(o for o in kitchen_env.state.ids if o.startswith("pot") or o.startswith("pan"))
    _, result = kitchen_env.step(Action(ActionKind.PICK_UP, gt(held, other)))
    assert not result.success and "already holding" in result.reason
    table = kitchen_env.state.ids[kitchen_env.state.types.index("diningtable")]
    there = look_at(kitchen_env, table)
    target = kitchen_env.scene.object(table)
    top = target.model.surfaces[0].center[2]
    point = gt(there, table)
    put, result = kitchen_env.step(Action(ActionKind.PUT, (point[0], point[1], top)))
    assert result.success, result.reason
    record = put.ground_truth.by_id()[item]  # type: ignore[union-attr]
    assert record.parent == table and not record.held and not record.inside
    assert Atom("on", (item, table)) in atoms(put) and Atom("hand_free") in atoms(put)
    assert record.aabb_min[2] == pytest.approx(top, abs=0.02)  # resting on the table top
    assert record.visible_pixels > 0  # back in the picture


def test_manipulation_failures_say_why(kitchen_env: HouseholdEnv) -> None:
    start(kitchen_env)
    state = kitchen_env.state
    item, counter = _on_counter(kitchen_env)
    obs = look_at(kitchen_env, item)
    # a point on the counter that no pickupable is near
    _, result = kitchen_env.step(Action(ActionKind.PICK_UP, gt(obs, counter)))
    assert not result.success
    assert "no pickupable object" in result.reason
    _, result = kitchen_env.step(Action(ActionKind.OPEN, gt(obs, item)))
    assert not result.success and "no openable object" in result.reason
    # out of sight: the same point with the agent turned away
    pose = kitchen_env.camera_pose_world
    kitchen_env.place_agent((pose.x, pose.y), pose.yaw + 180.0, pose.horizon)
    _, result = kitchen_env.step(Action(ActionKind.PICK_UP, gt(obs, item)))
    assert not result.success and "not visible" in result.reason
    # too far: back off along the view line, still seeing it
    i = state.index[item]
    lo, hi = state.boxes()
    centre = (lo[i] + hi[i]) / 2
    grid = kitchen_env.nav_grid()
    xs, ys = grid.centres()
    dist = np.hypot(xs[None, :] - centre[0], ys[:, None] - centre[1])
    rows, cols = np.nonzero(grid.free & (dist > 2.2) & (dist < 3.0))
    for r, c in zip(rows, cols, strict=True):
        x, y = grid.centre(int(r), int(c))
        yaw = math.degrees(math.atan2(centre[1] - y, centre[0] - x))
        far = kitchen_env.place_agent((x, y), yaw, 30.0)
        if far.ground_truth is not None and far.ground_truth.by_id()[item].visible_pixels > 0:
            _, result = kitchen_env.step(Action(ActionKind.PICK_UP, gt(far, item)))
            assert not result.success and "m away" in result.reason
            break
    else:
        pytest.fail(f"no spot 2.2-3 m from {item} sees it")
    # putting into a closed container
    obs = look_at(kitchen_env, item)
    _, result = kitchen_env.step(Action(ActionKind.PICK_UP, gt(obs, item)))
    assert result.success
    fridge = state.ids[state.types.index("fridge")]
    there = look_at(kitchen_env, fridge)
    _, result = kitchen_env.step(Action(ActionKind.PUT, gt(there, fridge)))
    assert not result.success and "closed" in result.reason


def test_geodesic_distance(kitchen_env: HouseholdEnv) -> None:
    start(kitchen_env)
    state = kitchen_env.state
    fridge = state.ids[state.types.index("fridge")]
    far = kitchen_env.geodesic_distance([fridge])
    x, y, _ = kitchen_env.agent_position_world
    fx0, fy0, fx1, fy1 = state.footprint(state.index[fridge])
    straight = math.hypot(max(fx0 - x, 0, x - fx1), max(fy0 - y, 0, y - fy1))
    assert math.isfinite(far) and far >= straight - 1.0 - 0.05
    look_at(kitchen_env, fridge)
    assert kitchen_env.geodesic_distance([fridge]) < 0.1
    assert kitchen_env.geodesic_distance([fridge], within=0.0) == math.inf  # its own footprint is not free
    with pytest.raises(SceneError, match="unknown object ids"):
        kitchen_env.geodesic_distance(["unicorn_0"])


def test_pixels_back_project_into_their_objects_boxes(kitchen_env: HouseholdEnv) -> None:
    """Depth, intrinsics, map-frame pose and the instance mask agree (pixel centres at +0.5)."""
    start(kitchen_env)
    table = kitchen_env.state.ids[kitchen_env.state.types.index("diningtable")]
    obs = look_at(kitchen_env, table)
    truth = obs.ground_truth
    assert truth is not None
    k = obs.intrinsics
    rows, cols = np.nonzero((truth.instance_mask >= 0) & (obs.depth > 0))
    assert len(rows) > 2000
    z = obs.depth[rows, cols].astype(np.float64)
    cam = np.stack([(cols + 0.5 - k.cx) * z / k.fx, (rows + 0.5 - k.cy) * z / k.fy, z], axis=1)
    pts = cam @ obs.pose.rotation().T + np.array(obs.pose.position)
    records = truth.by_mask_id()
    ids = truth.instance_mask[rows, cols]
    lo = np.array([records[int(m)].aabb_min for m in ids])
    hi = np.array([records[int(m)].aabb_max for m in ids])
    inside = np.all((pts >= lo - 0.03) & (pts <= hi + 0.03), axis=1)
    assert inside.mean() > 0.98
    visible = {o.id for o in truth.objects if o.visible_pixels >= 20}
    assert {a.args[0] for a in truth.atoms if a.predicate == "viewing"} == visible
    assert Atom("close_to", (table,)) in truth.atoms


def test_bad_input_raises_clear_errors(kitchen_env: HouseholdEnv) -> None:
    fresh = HouseholdEnv()
    with pytest.raises(EnvStateError, match="before reset"):
        fresh.step(Action(ActionKind.MOVE_AHEAD))
    with pytest.raises(SceneError, match="unknown layout 'garage'"):
        fresh.reset_scene(SceneSpec("garage", 0))
    fresh.close()
    with pytest.raises(EnvStateError, match="closed"):
        fresh.reset_scene(KITCHEN)
    obs = start(kitchen_env)
    with pytest.raises(ActionError, match=r"needs an ogamus\.core\.Action"):
        kitchen_env.step("MoveAhead")  # type: ignore[arg-type]
    with pytest.raises(ActionError, match="finite"):
        Action(ActionKind.PICK_UP, (math.nan, 0.0, 1.0))
    with pytest.raises(ActionError, match="outside the scene"):
        kitchen_env.step(Action(ActionKind.PICK_UP, (500.0, 0.0, 1.0)))
    assert obs.step == 0
    fridge = kitchen_env.scene.of_type("fridge")[0].world
    with pytest.raises(SceneError, match="is not free: fridge_0"):
        kitchen_env.reset_scene(KITCHEN, (fridge.x, fridge.y, 0.0), 0.0)
    with pytest.raises(SceneError, match="initial horizon"):
        kitchen_env.reset_scene(KITCHEN, None, 0.0, horizon=75.0)
    spec = EpisodeSpec("e", "open", KITCHEN, "(exists (?o - cabinet) (open ?o))", "open_close",
                       random_start(KITCHEN, 0)[0], 0.0, open_at_start=("portal",))
    with pytest.raises(SceneError, match="unknown types \\['portal'\\]"):
        kitchen_env.reset(spec)
    start(kitchen_env)
    _, result = kitchen_env.step(Action(ActionKind.STOP))
    assert result.success and kitchen_env.done
    with pytest.raises(EnvStateError, match="episode is over"):
        kitchen_env.step(Action(ActionKind.ROTATE_LEFT))


def test_open_at_start_opens_every_object_of_the_type(kitchen_env: HouseholdEnv) -> None:
    position, yaw = random_start(KITCHEN, 0)
    spec = EpisodeSpec("c", "close", KITCHEN, "(exists (?o - cabinet) (not (open ?o)))", "open_close",
                       position, yaw, open_at_start=("cabinet",))
    obs = kitchen_env.reset(spec)
    truth = obs.ground_truth
    assert truth is not None
    cabinets = [o for o in truth.objects if o.type == "cabinet"]
    assert cabinets and all(o.is_open for o in cabinets)
    assert all(Atom("open", (o.id,)) in truth.atoms for o in cabinets)
    assert not any(o.is_open for o in truth.objects if o.type == "fridge")
    assert obs.intrinsics.fx == pytest.approx(112.0 / math.tan(math.radians(79.0 / 2)))


class TestHouseholdEnvContract(EnvContract):
    def make_env(self) -> Env:
        return HouseholdEnv()

    def make_episode(self) -> EpisodeSpec:
        scene = SceneSpec("bathroom", 1)
        position, yaw = random_start(scene, 1)
        return EpisodeSpec("contract", "objnav", scene, "(exists (?o - towel) (viewing ?o))", "objnav",
                           position, yaw)


def test_without_ground_truth_the_observation_carries_none_and_actions_still_work() -> None:
    with HouseholdEnv(SimConfig(ground_truth=False)) as env:
        obs = start(env)
        assert obs.ground_truth is None
        fridge = env.state.ids[env.state.types.index("fridge")]
        look_at(env, fridge)
        centre = env.ground_truth_objects()[env.state.index[fridge]].position  # tools may still ask
        opened, result = env.step(Action(ActionKind.OPEN, centre))
        assert result.success and opened.ground_truth is None
        assert env.state.is_open(env.state.index[fridge])
    with pytest.raises(ConfigError, match="fov must be in"):
        SimConfig(fov=200.0)


def test_a_camera_plane_through_a_vertex_of_the_scene_renders() -> None:
    """TinyRenderer never returned from this frame (a vertex of the bedroom exactly in the camera's plane) until
    the eye moved 0.1 mm behind the pose. The call holds the GIL, so only a child process can be timed out."""
    import subprocess
    import sys

    code = ("from ogamus.core import SceneSpec; from ogamus.sim.env import HouseholdEnv\n"
            "with HouseholdEnv() as env:\n"
            "    obs = env.reset_scene(SceneSpec('bedroom', 1004), position=(1.775, 1.725, 0.0),\n"
            "                          yaw=0.0, horizon=0.0)\n"
            "    print(obs.depth.shape, float(obs.depth.max()) > 0.0)\n")
    try:
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    except subprocess.TimeoutExpired:
        pytest.fail("the frame did not render within 60 s")
    assert "(224, 224) True" in done.stdout

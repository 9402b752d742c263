"""A Put lands where it was aimed, and ground truth says so: every (object, receptacle) pair the task generator
makes, put at a point above the receptacle's surface, holds ``on`` afterwards; a point above a sink's basin
means the basin, a point by a side table's edge means the table and not the bed beside it."""

from __future__ import annotations

import numpy as np
import pytest

from ogamus.core import Action, ActionKind, Atom, SceneSpec
from ogamus.sim.env import HouseholdEnv
from ogamus.sim.scene import find_spot, generate_scene
from ogamus.sim.starts import random_start
from ogamus.sim.tasks import SINGLE_ROOMS, _candidates, _SceneFacts, witness_pose

SEED = 2000  # scenes whose Puts into basins landed on the sink before the surface-below rule


def _env(layout: str, seed: int = SEED) -> HouseholdEnv:
    env = HouseholdEnv()
    spec = SceneSpec(layout, seed)
    position, yaw = random_start(spec, seed)
    env.reset_scene(spec, position, yaw)
    return env


def _above_free_spot(env: HouseholdEnv, a: int, r: int, lift: float = 0.05) -> tuple[float, float, float] | None:
    """A map-frame point ``lift`` above a free spot for ``a`` on a usable surface of ``r`` (as a user points
    at a clear place on a table), or None when ``a`` fits nowhere there."""
    state = env.state
    model = state.models[a]
    for k in state.models[r].usable_surfaces():
        frame, surface = state.surface_world(r, k)
        if surface.inside:
            continue
        for yaw in (0.0, 90.0):
            spot = find_spot(surface, model, yaw, state.free_check(r, k, model, yaw, moving=a),
                             target=(surface.center[0], surface.center[1]), step=0.03)
            if spot is not None:
                x, y, z = frame.apply(np.array([[spot[0], spot[1], surface.center[2]]], dtype=np.float64))[0]
                return env.world_to_map(float(x), float(y), float(z) + lift)
    return None


@pytest.mark.slow
@pytest.mark.parametrize("layout", SINGLE_ROOMS)
def test_every_on_pair_of_the_generator_lands_on_its_receptacle(layout: str) -> None:
    env = _env(layout)
    try:
        state = env.state
        facts = _SceneFacts.of(generate_scene(layout, SEED))
        everywhere = facts.grid.free
        pairs = _candidates("on", facts, everywhere)
        assert pairs, f"{layout}: the generator makes no on goal here"
        wrong: list[str] = []
        failed: list[str] = []
        tested = 0
        for a_cls, r_cls in pairs:
            found = [(a, r) for a in facts.instances(a_cls) for r in facts.instances(r_cls)
                     if facts.accessible(a) and facts.accessible(r) and facts.fits_on(a, r)]
            if not found:
                continue
            a, r = found[0]
            if witness_pose(env, r, start_yaw=env.start_frame.yaw) is None:
                continue  # no view of it from the floor: the generator's witness check leaves it out too
            point = _above_free_spot(env, a, r)
            if point is None:
                continue  # filled since the scene was made: the generator checks its initial state
            home = (state.parent[a], state.surface[a], state.local[a])
            tested += 1
            state.pick(a)
            obs, result = env.step(Action(ActionKind.PUT, point))
            truth = obs.ground_truth
            assert truth is not None
            if result.success:
                if Atom("on", (state.ids[a], state.ids[r])) not in truth.atoms:
                    parent = truth.by_id()[state.ids[a]].parent
                    wrong.append(f"{state.ids[a]} put on {state.ids[r]} landed on {parent}")
            else:
                failed.append(f"{state.ids[a]} on {state.ids[r]}: {result.reason}")
            if state.held != a:  # put back where the scene had it, for the next pair
                state.pick(a)
            state.place(a, *home)
        assert tested >= 0.8 * len(pairs), f"{layout}: only {tested} of {len(pairs)} pairs could be tried"
        assert not wrong, wrong
        assert len(failed) <= max(1, tested // 10), failed
    finally:
        env.close()


def test_a_put_above_a_basin_lands_in_the_basin_not_on_the_sink() -> None:
    env = _env("bathroom")
    try:
        state = env.state
        basin = state.types.index("sinkbasin")
        sink = state.parent[basin]
        assert state.types[sink] == "sink"
        item = next(i for i in range(state.n) if state.pickupable[i] and state.types[i] in ("soapbar", "cloth",
                                                                                             "cellphone", "cup"))
        assert witness_pose(env, basin, start_yaw=env.start_frame.yaw) is not None
        state.pick(item)
        lo, hi = state.boxes()
        # as the agent aims: 8 cm above the basin's floor, inside the sink's box
        x, y = (lo[basin, :2] + hi[basin, :2]) / 2.0
        point = env.world_to_map(float(x), float(y), float(hi[basin, 2]) + 0.08)
        assert lo[sink, 2] <= hi[basin, 2] + 0.08 <= hi[sink, 2]
        obs, result = env.step(Action(ActionKind.PUT, point))
        assert result.success, result.reason
        assert obs.ground_truth is not None
        assert Atom("on", (state.ids[item], state.ids[basin])) in obs.ground_truth.atoms
    finally:
        env.close()

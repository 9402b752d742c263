"""``ogamus bench sim``: time of ``HouseholdEnv.step`` (rendering and ground truth included) per layout."""

from __future__ import annotations

import argparse
import os
import platform
import time
from typing import Any

import numpy as np

FLOOR_RATIO_TARGET = 1.25  # a step may cost this much more than pybullet's own camera call


def bench_sim(args: argparse.Namespace) -> dict[str, Any]:
    from ogamus.core.types import Action, ActionKind, SceneSpec
    from ogamus.sim.env import HouseholdEnv
    from ogamus.sim.scene import LAYOUTS

    steps = int(getattr(args, "steps", None) or 200)
    layouts = list(getattr(args, "layout", None) or LAYOUTS)
    seed = int(getattr(args, "seed", 0) or 0)
    rng = np.random.default_rng(seed)
    results: dict[str, Any] = {}
    with HouseholdEnv() as env:
        config = env.config
        for layout in layouts:
            started = time.perf_counter()
            env.reset_scene(SceneSpec(layout, seed))
            reset_ms = (time.perf_counter() - started) * 1000.0
            times: list[float] = []
            floor: list[float] = []
            failed = 0
            action = Action(ActionKind.MOVE_AHEAD)
            for _ in range(steps):
                started = time.perf_counter()
                _, result = env.step(action)
                times.append((time.perf_counter() - started) * 1000.0)
                started = time.perf_counter()
                env.raw_camera_call()  # same scene, same pose: what pybullet alone costs for this frame
                floor.append((time.perf_counter() - started) * 1000.0)
                failed += not result.success
                # a walk: mostly forward, turning where blocked, sometimes turning anyway
                if not result.success or rng.random() < 0.25:
                    action = Action(ActionKind.ROTATE_LEFT if rng.random() < 0.5 else ActionKind.ROTATE_RIGHT)
                else:
                    action = Action(ActionKind.MOVE_AHEAD)
            scene = env.scene
            results[layout] = {
                "median_ms": round(float(np.median(times)), 2),
                "floor_median_ms": round(float(np.median(floor)), 2),
                "ratio_to_floor": round(float(np.median(times) / np.median(floor)), 3),
                "p90_ms": round(float(np.percentile(times, 90)), 2),
                "mean_ms": round(float(np.mean(times)), 2),
                "objects": len(scene.objects),
                "bodies": len(scene.objects) + len(scene.walls) + 2 * len(scene.rooms) + 2 * len(scene.doorways),
                "rooms": len(scene.rooms),
                "reset_ms": round(reset_ms, 1),
                "failed_steps": failed,
            }
    headline = [{"what": f"simulator step, {layout} ({r['objects']} objects)", "measured": r["ratio_to_floor"],
                 "unit": "x floor", "floor": f"{r['floor_median_ms']} ms pybullet camera call",
                 "detail": f"{r['median_ms']} ms median", "target": FLOOR_RATIO_TARGET,
                 "met": r["ratio_to_floor"] <= FLOOR_RATIO_TARGET} for layout, r in results.items()]
    return {
        "headline": headline,
        "layouts": results,
        "steps_per_layout": steps,
        "seed": seed,
        "frame": f"{config.width}x{config.height} RGB + depth + segmentation, ground truth on, TinyRenderer",
        "actions": "random walk of MoveAhead / RotateLeft / RotateRight",
        "floor": "pybullet's getCameraImage alone (TinyRenderer, same camera), timed after each step at its pose",
        "target_ratio": FLOOR_RATIO_TARGET,
        "cpus": os.cpu_count(),
        "machine": platform.processor() or platform.machine(),
    }

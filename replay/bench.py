"""``replay`` benchmark: re-analysis steps per second, Rerun export and plot time, on synthetic recordings.

Recordings are made with ``replay.testing.record_live`` at the simulator's frame size (224x224), then
replayed with their own plug-ins (faithful, checked) and with a swapped predictor. A directory of
``POOL_EPISODES`` recordings (``POOL_STEPS_PER_STEP`` x ``--steps`` long) is replayed in-process and by two
workers (forked where safe, as ``replay DIR --workers`` does), and two one-step recordings by two workers:
what starting them costs.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

from ogamus.core import ConfigError
from recorder import topics as T

FRAME = 224


def bench_replay(args: argparse.Namespace) -> dict[str, Any]:
    from replay.plot import plot_episode
    from replay.rerun_export import export_rrd
    from replay.runner import ReplayOptions, replay_directory, replay_recording
    from replay.testing import record_live

    steps = args.steps or 100
    seed = args.seed
    out: dict[str, Any] = {"frame": f"{FRAME}x{FRAME}", "steps": steps}
    with tempfile.TemporaryDirectory(prefix="ogamus-bench-replay-") as tmp:
        root = Path(tmp)
        cases = {"gt+gt": ("gt", "gt", "geometric"), "noisy-gt+geometric": ("noisy-gt", "geometric", "gt")}
        for label, (detector, predictor, swapped) in cases.items():
            source = root / f"{label}.mcap"
            record_live(source, detector, predictor, steps=steps, seed=seed, size=FRAME)
            same = replay_recording(source, root / f"{label}.same.mcap")
            if same.diff is None or same.diff.totals["identical_steps"] != steps:
                raise ConfigError(f"benchmark {label}: the faithful replay differs from the recording")
            copied = replay_recording(source, root / f"{label}.copy.mcap", ReplayOptions(copy_sensors=True))
            other = replay_recording(source, root / f"{label}.swap.mcap", ReplayOptions(predictor=swapped))
            out[label] = {"replay_steps_per_s": round(same.steps_per_second, 1),
                          "replay_copy_sensors_steps_per_s": round(copied.steps_per_second, 1),
                          f"replay_with_{swapped}_steps_per_s": round(other.steps_per_second, 1),
                          "source_bytes": source.stat().st_size,
                          "output_bytes": (root / f"{label}.same.mcap").stat().st_size}
        source = root / "gt+gt.mcap"
        start = time.perf_counter()  # the first export imports the Rerun SDK (about a second): timed apart
        export_rrd(source, root / "cold.rrd", compare=root / "gt+gt.swap.mcap")
        out["export_rrd_first_s"] = round(time.perf_counter() - start, 3)
        start = time.perf_counter()
        export_rrd(source, root / "ep.rrd", compare=root / "gt+gt.swap.mcap")
        out["export_rrd_compare_s"] = round(time.perf_counter() - start, 3)
        out["export_rrd_compare_steps_per_s"] = round(steps / out["export_rrd_compare_s"], 1)
        out["rrd_bytes"] = (root / "ep.rrd").stat().st_size
        start = time.perf_counter()
        plot_episode(source, root / "ep.png")
        out["plot_s"] = round(time.perf_counter() - start, 3)
        pool_steps = POOL_STEPS_PER_STEP * steps
        pool_key = f"directory_{POOL_EPISODES}x{pool_steps}_workers"
        for name, episodes, length in (("pool", POOL_EPISODES, pool_steps), ("start", 2, 1)):
            (root / name).mkdir()
            for i in range(episodes):
                record_live(root / name / f"ep{i}.mcap", "gt", "gt", steps=length, seed=seed + i, size=FRAME,
                            episode=f"ep{i}")
        for workers in (1, 2):
            start = time.perf_counter()
            replay_directory(root / "pool", root / f"pool-out-{workers}", ReplayOptions(predictor="geometric"),
                             workers=workers)
            out[f"{pool_key}{workers}_s"] = round(time.perf_counter() - start, 3)
        start = time.perf_counter()  # two one-step recordings: what starting the workers costs
        replay_directory(root / "start", root / "start-out", ReplayOptions(predictor="geometric"), workers=2)
        out["directory_workers2_start_s"] = round(time.perf_counter() - start, 3)
    speed_up = out[f"{pool_key}1_s"] / out[f"{pool_key}2_s"]
    out["headline"] = [
        {"what": "replay gt+gt, one core", "measured": out["gt+gt"]["replay_steps_per_s"], "unit": "steps/s",
         "target": REPLAY_TARGET, "met": out["gt+gt"]["replay_steps_per_s"] >= REPLAY_TARGET},
        {"what": f"replay of {POOL_EPISODES} recordings x {pool_steps} steps, 2 workers, forked where safe "
                 f"(their start-up included)",
         "measured": round(speed_up, 2), "unit": "x in-process",
         "reference": f"starting 2 workers {out['directory_workers2_start_s']} s; free cores bound it",
         "target": 1.8, "met": speed_up >= 1.8},
        {"what": "Rerun export (with a comparison), SDK loaded", "measured": out["export_rrd_compare_steps_per_s"],
         "unit": "steps/s", "reference": f"first export {out['export_rrd_first_s']} s with the SDK's import",
         "target": EXPORT_TARGET, "met": out["export_rrd_compare_steps_per_s"] >= EXPORT_TARGET},
    ]
    return out


POOL_EPISODES = 8
# the directory's recordings are this many times --steps long: a pool's start-up (a second or so of imports per
# worker) is paid once per run, and real directories hold episodes of hundreds of steps
POOL_STEPS_PER_STEP = 4
REPLAY_TARGET = 500.0  # steps/s a core, gt+gt, images decoded
EXPORT_TARGET = 200.0


# episodes the diagnose benchmark records (test_on.json's first kitchen and bedroom ones): long enough for a
# noisy detector's belief to grow to its usual size, one of them fails with gt perception
DIAGNOSE_EPISODES: tuple[tuple[str, str, int, str, str, tuple[float, float], float], ...] = (
    ("on", "kitchen", 2000, "(exists (?o1 - bread ?o2 - diningtable) (on ?o1 ?o2))", "on", (4.225, 0.525), 180.0),
    ("on", "bedroom", 2000, "(exists (?o1 - vase ?o2 - dresser) (on ?o1 ?o2))", "on", (0.975, 3.975), 0.0),
)
DIAGNOSE_CONFIGS = {"gt+gt": ("gt", "gt"), "noisy-gt+geometric": ("noisy-gt", "geometric")}


def bench_diagnose(args: argparse.Namespace) -> dict[str, Any]:
    """``diagnose`` steps/s on real recordings (made here: the agent in the simulator with gt and with noisy-gt
    perception, at most ``--steps`` per episode, default 200), beside the floor that bounds it:
    ``EpisodeReader.messages`` over the same topics (decompressing and checking the chunks, decoding nothing);
    and, for reference, the reader's typed ``steps`` over them (what a diagnose decoding whole steps would pay).
    One process, one core."""
    budget = args.steps or 200
    out: dict[str, Any] = {"max_steps": budget}
    with tempfile.TemporaryDirectory(prefix="ogamus-bench-diagnose-") as tmp:
        root = Path(tmp)
        files = _record_diagnose_episodes(root, budget, args.seed)
        for label in DIAGNOSE_CONFIGS:
            out[label] = _time_diagnose([(p, p.relative_to(root).as_posix()) for p in files if p.parent.name == label])
        out["all"] = _time_diagnose([(p, p.relative_to(root).as_posix()) for p in files])
    out["note"] = "floor: the reader's chunk decompression and CRC checks over the same topics, decoding nothing"
    return out


def _time_diagnose(recordings: list[tuple[Path, str]]) -> dict[str, Any]:
    from recorder.reader import EpisodeReader
    from replay.diagnose import diagnose_paths
    from replay.diagnose_facts import DIAGNOSE_TOPICS

    diagnose_paths(recordings[:1])  # imports and first-use caches out of the timing
    start = time.perf_counter()
    diagnoses = diagnose_paths(recordings, workers=1)
    seconds = time.perf_counter() - start
    steps = sum(d.steps for d in diagnoses)
    files = [path for path, _ in recordings]
    start = time.perf_counter()
    for path in files:
        for _ in EpisodeReader(path).messages(DIAGNOSE_TOPICS):
            pass
    raw = time.perf_counter() - start
    start = time.perf_counter()
    for path in files:
        for _ in EpisodeReader(path).steps(DIAGNOSE_TOPICS):
            pass
    typed = time.perf_counter() - start
    belief_bytes = sum(len(m.data) for p in files for m in EpisodeReader(p).messages([T.TOPIC_BELIEF]))
    return {
        "episodes": len(diagnoses), "steps": steps,
        "diagnose_steps_per_s": round(steps / seconds, 1),
        "floor_raw_read_steps_per_s": round(steps / raw, 1),
        "reference_typed_read_steps_per_s": round(steps / typed, 1),
        "belief_kb_per_step": round(belief_bytes / max(1, steps) / 1024, 1),
        "images_decoded": any(t in DIAGNOSE_TOPICS for t in (T.TOPIC_RGB, T.TOPIC_DEPTH, T.TOPIC_GT_MASK)),
        "causes": {d.file: d.cause for d in diagnoses},
    }


def _record_diagnose_episodes(directory: Path, budget: int, seed: int) -> list[Path]:
    """The benchmark's recordings, by the agent in the simulator (imported here: replay itself runs neither)."""
    from ogamus.agent.agent import Agent, AgentConfig
    from ogamus.core.types import EpisodeSpec, SceneSpec
    from ogamus.eval.runner import run_episode
    from ogamus.sim import HouseholdEnv, SimConfig
    from recorder import EpisodeRecorder

    files: list[Path] = []
    with HouseholdEnv(SimConfig()) as env:
        for label, (detector, predictor) in DIAGNOSE_CONFIGS.items():
            agent = Agent(AgentConfig(detector=detector, predictor=predictor, seed=seed))
            with EpisodeRecorder(directory / label, run_config={"bench": label}) as recorder:
                for task, layout, scene_seed, goal, domain, (x, y), yaw in DIAGNOSE_EPISODES:
                    spec = EpisodeSpec(f"{task}-{layout}-{scene_seed}", task, SceneSpec(layout, scene_seed), goal,
                                       domain, (x, y, 0.0), yaw, max_steps=budget)
                    run_episode(agent, env, spec, [recorder])
                    if recorder.last_file is None:
                        raise ConfigError(f"benchmark {label}: the recorder wrote no file for {spec.episode}")
                    files.append(recorder.last_file)
    return files


def bench_agent_live(args: argparse.Namespace) -> dict[str, Any]:
    """``ogamus bench agent --rerun FILE.rrd|spawn|serve``: agent steps/s without and with the live Rerun
    observer, episode by episode in turn (the same deterministic episodes), and the overhead."""
    from ogamus.agent.agent import Agent, AgentConfig
    from ogamus.agent.bench import BENCH_TASKS, _result
    from ogamus.sim import HouseholdEnv, SimConfig
    from ogamus.sim.tasks import load_tasks
    from replay.live import start_viewer

    budget = args.steps or 200
    viewer = start_viewer(args.rerun, single=False)
    observer = viewer.observer()  # what ogamus run uses: the logging in a process of its own
    agent = Agent(AgentConfig(seed=args.seed))
    seconds = {"plain": 0.0, "rerun": 0.0}
    steps = {"plain": 0, "rerun": 0}
    episodes = 0
    try:
        with HouseholdEnv(SimConfig()) as env:
            specs = [spec for task in BENCH_TASKS for spec in load_tasks(Path(task))[:3]]
            for spec in specs:
                if steps["plain"] >= budget:
                    break
                env.reset(spec)  # the scene is built once, outside both timings
                for mode in ("plain", "rerun"):
                    start = time.perf_counter()
                    outcome = agent.run(env, spec, observers=[observer] if mode == "rerun" else [])
                    if mode == "rerun":
                        observer.on_episode_end(_result(spec, outcome))
                    seconds[mode] += time.perf_counter() - start
                    steps[mode] += outcome.steps
                episodes += 1
        start = time.perf_counter()
        viewer.finish()  # the logging process catches up: not the agent's time, reported apart
        catch_up = time.perf_counter() - start
    finally:
        viewer.close()
    plain = seconds["plain"] / max(1, steps["plain"])
    live = seconds["rerun"] / max(1, steps["rerun"])
    files = sorted(Path(viewer.target.path).parent.glob(f"{Path(viewer.target.path).stem}-*.rrd")) \
        if viewer.target.path else []
    return {
        "episodes": episodes, "steps": steps["plain"], "same_steps": steps["plain"] == steps["rerun"],
        "steps_per_second_plain": 1.0 / plain if plain else 0.0,
        "steps_per_second_rerun": 1.0 / live if live else 0.0,
        "rerun_overhead": live / plain - 1.0 if plain else 0.0,
        "rerun": viewer.where, "rerun_files": [str(f) for f in files],
        "rerun_bytes": sum(f.stat().st_size for f in files),
        "steps_dropped": getattr(observer, "dropped", 0), "logging_catch_up_seconds": catch_up,
        "note": "each episode runs without, then with the live observer (scenes built before both); the observer "
                "logs in a process of its own, as in ogamus run; catch-up: how long it still logged after the last "
                "episode",
    }

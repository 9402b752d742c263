"""Task files: generating achievable episodes, loading them with validation, checking them against scenes.

A task file is one JSON list of episodes in the reference format (``EpisodeSpec.to_dict``)::

    {"episode": "on-kitchen-2000-0", "task": "on", "scene": {"layout": "kitchen", "seed": 2000},
     "goal": "(exists (?o1 - tomato ?o2 - pan) (on ?o1 ?o2))", "domain": "on",
     "agent_position": {"x": 1.2, "y": 2.4, "z": 0.0}, "agent_rotation": {"x": 0.0, "y": 0.0, "z": 90.0},
     "initial_horizon": 30.0, "agent_fov": 79.0, "max_steps": 200, "open_at_start": []}

Generation checks every goal against the scene: the object types exist, one instance of each is
reachable from the start pose (geodesic distance on the navigable grid), not shut inside a closed
container, the ``on`` target is a receptacle the object fits on, and the goal is not already true at
the start. With a simulator at hand it also renders a witness view: a reachable pose from which the
object is seen (at least ``viewing_pixels`` pixels) within reach.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ogamus.core.classes import CLASSES, CONTAINER, OPENABLE, PICKUPABLE, RECEPTACLE
from ogamus.core.data import TASK_SETS, resolve_shipped
from ogamus.core.errors import ConfigError, SceneError, TaskFileError
from ogamus.core.object_types import object_type
from ogamus.core.schemas import TASK_SET_SCHEMA, schema_problems
from ogamus.core.types import EpisodeSpec, SceneSpec
from ogamus.sim.goals import goal_type_problems
from ogamus.sim.goals import goal_types as goal_types  # its home was here: kept importable from here
from ogamus.sim.navgrid import NavGrid, disc_hits_rects
from ogamus.sim.scene import LAYOUTS, SceneDescription, find_spot, generate_scene, scene_rng
from ogamus.sim.starts import AGENT_RADIUS, scene_grid, start_pose
from ogamus.sim.state import SceneState, distance_to_boxes

if TYPE_CHECKING:
    from ogamus.sim.env import HouseholdEnv

TASKS: tuple[str, ...] = ("on", "open", "close", "objnav", "objnav_robothor")
DOMAINS: dict[str, str] = {"on": "on", "open": "open_close", "close": "open_close", "objnav": "objnav",
                           "objnav_robothor": "objnav"}
MAX_STEPS: dict[str, int] = {"on": 200, "open": 200, "close": 200, "objnav": 500, "objnav_robothor": 500}
# object navigation as the RoboTHOR challenge judges it: a target in view within 1.0 m (horizontally, to its
# centre) when the agent stops; iTHOR's objnav keeps the goal's own close_to (1.5 m, camera to the box)
SUCCESS_DISTANCE: dict[str, float] = {"objnav_robothor": 1.0}
OBJNAV_TASKS: frozenset[str] = frozenset({"objnav", "objnav_robothor"})
# the object-navigation targets of the reference's test sets (OGAMUS, Datasets/test_set_ogn_ithor.json and
# test_set_ogn.json, the RoboTHOR 2021 challenge's twelve)
OBJNAV_TYPES: tuple[str, ...] = ("alarmclock", "book", "bowl", "box", "desklamp", "fridge", "garbagecan", "houseplant",
                                 "laptop", "microwave", "pillow", "sink", "soapbottle", "television", "toaster",
                                 "tomato")
ROBOTHOR_TYPES: tuple[str, ...] = ("alarmclock", "apple", "baseballbat", "basketball", "bowl", "garbagecan",
                                   "houseplant", "laptop", "mug", "spraybottle", "television", "vase")
REACH_WITHIN = 1.0  # a goal object counts as reachable when a free cell lies this close to its footprint
CAMERA_HEIGHT = 1.5
REACH = 1.5
HORIZONS = (-60.0, -30.0, 0.0, 30.0, 60.0)



# --------------------------------------------------------------------------- goals


def goal_for(task: str, types: Sequence[str]) -> str:
    """The goal of ``task`` over object ``types`` in the reference's exact form (its test sets' goals: open and
    close name the agent's own ``inspected`` and ``manipulated`` beside the world's ``open``)."""
    if task == "on":
        return f"(exists (?o1 - {types[0]} ?o2 - {types[1]}) (on ?o1 ?o2))"
    if task == "open":
        return f"(exists (?o1 - {types[0]}) (and (inspected ?o1) (open ?o1) (manipulated ?o1)))"
    if task == "close":
        return f"(exists (?o1 - {types[0]}) (and (inspected ?o1) (not (open ?o1)) (manipulated ?o1)))"
    if task in OBJNAV_TASKS:
        return f"(exists (?o1 - {types[0]}) (and (viewing ?o1) (close_to ?o1)))"
    raise SceneError(f"unknown task {task!r}; expected one of {', '.join(TASKS)}")


# --------------------------------------------------------------------------- scene helpers


@dataclass
class _SceneFacts:
    """What the checks need of a scene in its initial state (with some types opened)."""

    scene: SceneDescription
    state: SceneState
    grid: NavGrid
    components: list[np.ndarray]

    @staticmethod
    def of(scene: SceneDescription, open_types: Iterable[str] = ()) -> _SceneFacts:
        state = SceneState(scene)
        wanted = set(open_types)
        for i, cls in enumerate(state.types):
            if cls in wanted and state.openable[i] and not state.on_lid(i):
                state.set_open(i, True)
        return _SceneFacts(scene, state, scene_grid(scene), [])

    def accessible(self, i: int) -> bool:
        return not self.state.enclosed(i)

    def reach_mask(self, x: float, y: float) -> np.ndarray:
        """Free cells connected to the free cell at (x, y); components are flooded once and reused."""
        start = self.grid.nearest_free(x, y, max_distance=0.1)
        if start is None:
            return np.zeros(self.grid.shape, dtype=bool)
        for component in self.components:
            if component[start]:
                return component
        component = self.grid.reachable(start)
        self.components.append(component)
        return component

    def reachable(self, i: int, reach: np.ndarray) -> bool:
        return bool((self.grid.near_rects([self.state.footprint(i)], REACH_WITHIN) & reach).any())

    def instances(self, cls: str) -> list[int]:
        return [i for i, t in enumerate(self.state.types) if t == cls]

    def fits_on(self, a: int, r: int) -> bool:
        """Whether ``a`` could be put somewhere on a surface of ``r`` as the scene stands."""
        state = self.state
        if r == a or r in state.descendants(a):
            return False
        model = state.models[a]
        for k in state.models[r].usable_surfaces():
            surface = state.models[r].surfaces[k]
            if surface.inside:
                continue
            for yaw in (0.0, 90.0):
                if find_spot(surface, model, yaw, state.free_check(r, k, model, yaw, moving=a),
                             target=(surface.center[0], surface.center[1]), step=0.03) is not None:
                    return True
        return False


def start_collides(scene: SceneDescription, x: float, y: float, radius: float = AGENT_RADIUS) -> str | None:
    """What a disc at the floor point (x, y) touches in the scene's initial state, or None."""
    if not any(x0 <= x <= x1 and y0 <= y <= y1 for x0, y0, x1, y1 in scene.floor_rects()):
        return "outside the building"
    rects = np.asarray(scene.obstacle_rects(), dtype=np.float64)
    hits = np.flatnonzero(disc_hits_rects(x, y, radius, rects))
    if len(hits) == 0:
        return None
    n_walls = len(scene.walls)
    standing = [o.id for o in scene.floor_standing()]
    k = int(hits[-1])
    return "a wall" if k < n_walls else standing[k - n_walls]


# --------------------------------------------------------------------------- achievability


class TaskChecker:
    """Checks many episodes against their scenes, generating each scene (and its grid) once."""

    def __init__(self) -> None:
        self._scenes: dict[tuple[str, int], SceneDescription] = {}
        self._facts: dict[tuple[str, int, tuple[str, ...]], _SceneFacts] = {}

    def scene(self, layout: str, seed: int) -> SceneDescription:
        key = (layout, seed)
        if key not in self._scenes:
            self._scenes[key] = generate_scene(layout, seed)
        return self._scenes[key]

    def problems(self, spec: EpisodeSpec) -> list[str]:
        """As ``achievability_problems``."""
        key = (spec.scene.layout, spec.scene.seed, tuple(sorted(set(spec.open_at_start))))
        if key not in self._facts:
            self._facts[key] = _SceneFacts.of(self.scene(key[0], key[1]), key[2])
        return _problems(spec, self._facts[key])


def achievability_problems(spec: EpisodeSpec, scene: SceneDescription | None = None) -> list[str]:
    """Why ``spec``'s goal could not be reached in its scene (empty when it can), from the description only.

    Checks the start pose, that each goal type exists with an instance reachable from the start and
    not shut in a closed container, and the task-specific conditions (on: the target receptacle takes
    the object and the goal is not already true; open: one instance starts closed; close: one starts
    open; objnav: not already close at the start).
    """
    scene = scene if scene is not None else generate_scene(spec.scene.layout, spec.scene.seed)
    return _problems(spec, _SceneFacts.of(scene, spec.open_at_start))


def _problems(spec: EpisodeSpec, facts: _SceneFacts) -> list[str]:
    scene = facts.scene
    x, y = spec.agent_position[0], spec.agent_position[1]
    problems = []
    blocker = start_collides(scene, x, y)
    if blocker is not None:
        problems.append(f"{spec.episode}: start ({x:.2f}, {y:.2f}) collides with {blocker}")
        return problems
    types = goal_types(spec.goal)
    if not types:
        return [f"{spec.episode}: goal {spec.goal!r} names no typed variable"]
    reach = facts.reach_mask(x, y)
    usable: dict[str, list[int]] = {}
    for cls in types:
        found = facts.instances(cls)
        if not found:
            problems.append(f"{spec.episode}: scene {scene.layout}/{scene.seed} has no {cls}")
            continue
        ok = [i for i in found if facts.accessible(i) and facts.reachable(i, reach)]
        if not ok:
            problems.append(f"{spec.episode}: no {cls} is reachable and outside closed containers")
        usable[cls] = ok
    if problems:
        return problems
    state = facts.state
    if spec.task == "on":
        a_cls, r_cls = types[0], types[1]
        if a_cls not in PICKUPABLE:
            problems.append(f"{spec.episode}: {a_cls} cannot be picked up")
        if r_cls not in RECEPTACLE or r_cls in CONTAINER:
            problems.append(f"{spec.episode}: {r_cls} is not a receptacle things go on")
        if not any(facts.fits_on(a, r) for a in usable[a_cls] for r in usable[r_cls]):
            problems.append(f"{spec.episode}: no reachable {a_cls} fits on a reachable {r_cls}")
        if any(state.parent[a] >= 0 and state.types[state.parent[a]] == r_cls and not state.inside(a)
               for a in facts.instances(a_cls)):
            problems.append(f"{spec.episode}: already true at the start (a {a_cls} is on a {r_cls})")
    elif spec.task in ("open", "close"):
        cls = types[0]
        if cls not in OPENABLE:
            problems.append(f"{spec.episode}: {cls} cannot be opened")
        elif spec.task == "open" and not any(not state.is_open(i) for i in usable[cls]):
            problems.append(f"{spec.episode}: every reachable {cls} is already open")
        elif spec.task == "open" and not any(not state.is_open(i) and not state.on_lid(i) for i in usable[cls]):
            problems.append(f"{spec.episode}: every reachable closed {cls} has something on its lid")
        elif spec.task == "close" and not any(state.is_open(i) for i in usable[cls]):
            problems.append(f"{spec.episode}: no reachable {cls} starts open (open_at_start must name it)")
    elif spec.task in OBJNAV_TASKS:
        lo, hi = state.boxes()
        camera = np.array([x, y, CAMERA_HEIGHT])
        ids = facts.instances(types[0])
        if float(distance_to_boxes(camera, lo[ids], hi[ids]).min()) <= REACH:
            problems.append(f"{spec.episode}: a {types[0]} is already within {REACH} m of the start")
    return problems


# --------------------------------------------------------------------------- generation


def parse_seeds(text: str) -> list[int]:
    """``"0-99"``, ``"7"`` or ``"1,4,10-12"`` to a sorted list of distinct seeds."""
    seeds: set[int] = set()
    for chunk in text.split(","):
        chunk = chunk.strip()
        match = re.fullmatch(r"(-?\d+)(?:\s*-\s*(-?\d+))?", chunk)
        if not match:
            raise SceneError(f"seeds must look like 'A-B', 'A' or 'A,B,C-D', got {text!r}")
        lo = int(match.group(1))
        hi = int(match.group(2)) if match.group(2) is not None else lo
        if hi < lo:
            raise SceneError(f"seed range {chunk!r} is empty (end before start)")
        seeds.update(range(lo, hi + 1))
    return sorted(seeds)


@dataclass(frozen=True)
class GenerationReport:
    episodes: tuple[EpisodeSpec, ...]
    skipped: tuple[str, ...]  # scenes that gave fewer episodes than asked, and why


def generate_tasks(task: str, layouts: Sequence[str], seeds: Sequence[int], per_scene: int = 1,
                   max_steps: int | None = None, env: HouseholdEnv | None = None,
                   initial_horizon: float = 30.0, agent_fov: float = 79.0) -> GenerationReport:
    """Episodes of ``task`` for every (seed, layout), ``per_scene`` each with distinct goals.

    With ``env`` every goal object also gets a rendered witness view (slower, stricter).
    """
    if task not in TASKS:
        raise SceneError(f"unknown task {task!r}; expected one of {', '.join(TASKS)}")
    for layout in layouts:
        if layout not in LAYOUTS:
            raise SceneError(f"unknown layout {layout!r}; expected one of {', '.join(LAYOUTS)}")
    if per_scene < 1:
        raise SceneError(f"per_scene must be at least 1, got {per_scene}")
    steps = MAX_STEPS[task] if max_steps is None else max_steps
    episodes: list[EpisodeSpec] = []
    skipped: list[str] = []
    for seed in seeds:
        for layout in layouts:
            made, why = _scene_episodes(task, layout, seed, per_scene, steps, env, initial_horizon, agent_fov)
            episodes.extend(made)
            if len(made) < per_scene:
                skipped.append(f"{layout}/{seed}: {len(made)} of {per_scene} ({why})")
    return GenerationReport(tuple(episodes), tuple(skipped))


def _candidates(task: str, facts: _SceneFacts, reach: np.ndarray) -> list[tuple[str, ...]]:
    state = facts.state
    good = {cls: [i for i in facts.instances(cls) if facts.accessible(i) and facts.reachable(i, reach)]
            for cls in sorted(set(state.types))}
    good = {cls: ids for cls, ids in good.items() if ids}
    if task in OBJNAV_TASKS:
        return [(cls,) for cls in (ROBOTHOR_TYPES if task == "objnav_robothor" else OBJNAV_TYPES) if cls in good]
    if task in ("open", "close"):
        return [(cls,) for cls in sorted(OPENABLE) if cls in good]
    pairs: list[tuple[str, ...]] = []
    for a_cls in sorted(PICKUPABLE):
        hosts = set(object_type(a_cls).hosts)  # the receptacles the catalog (AI2-THOR's lists) puts it on
        for r_cls in sorted(RECEPTACLE - CONTAINER):
            if a_cls == r_cls or a_cls not in good or r_cls not in good or r_cls not in hosts:
                continue
            already = any(state.parent[a] >= 0 and state.types[state.parent[a]] == r_cls and not state.inside(a)
                          for a in facts.instances(a_cls))
            if already:
                continue
            if any(facts.fits_on(a, r) for a in good[a_cls] for r in good[r_cls]):
                pairs.append((a_cls, r_cls))
    return pairs


def _scene_episodes(task: str, layout: str, seed: int, per_scene: int, max_steps: int,
                    env: HouseholdEnv | None, horizon: float, fov: float) -> tuple[list[EpisodeSpec], str]:
    scene = generate_scene(layout, seed)
    rng = scene_rng(layout, seed, f"tasks:{task}")
    roomy = scene_grid(scene, radius=AGENT_RADIUS + 0.15)
    made: list[EpisodeSpec] = []
    used: set[tuple[str, ...]] = set()
    why = "no achievable goal"
    facts = _SceneFacts.of(scene)
    opened: dict[tuple[str, ...], _SceneFacts] = {(): facts}
    for _ in range(6 * per_scene):
        if len(made) >= per_scene:
            break
        position, yaw = start_pose(scene, rng, roomy)
        open_types: tuple[str, ...] = ()
        reach = facts.reach_mask(position[0], position[1])
        options = [c for c in _candidates(task, facts, reach) if c not in used]
        if not options:
            why = f"no achievable {task} goal from the start poses tried"
            continue
        order = [options[int(k)] for k in rng.permutation(len(options))]
        for types in order:
            if task == "close":
                open_types = (types[0],)
            spec = EpisodeSpec(
                episode=f"{task}-{layout}-{seed}-{len(made)}", task=task, scene=SceneSpec(layout, seed),
                goal=goal_for(task, types), domain=DOMAINS[task], agent_position=position, agent_rotation=yaw,
                initial_horizon=horizon, agent_fov=fov, max_steps=max_steps, open_at_start=open_types,
                success_distance=SUCCESS_DISTANCE.get(task))
            if open_types not in opened:
                opened[open_types] = _SceneFacts.of(scene, open_types)
            if _problems(spec, opened[open_types]):
                continue
            if env is not None:
                missing = _witness_problems(env, spec)
                if missing:
                    why = missing
                    continue
            made.append(spec)
            used.add(types)
            break
    return made, why


def _witness_problems(env: HouseholdEnv, spec: EpisodeSpec) -> str:
    """Render from reachable poses near each goal type; '' when every type has a witness view."""
    env.reset(spec)
    state = env.state
    grid = env.nav_grid()
    start = grid.nearest_free(spec.agent_position[0], spec.agent_position[1], max_distance=0.1)
    if start is None:
        return "start is off the navigable grid"
    reach = grid.reachable(start)
    need = max(env.config.viewing_pixels, 20)
    for cls in goal_types(spec.goal):
        if not any(witness_pose(env, i, reach, spec.agent_rotation, need) is not None
                   for i in range(state.n) if state.types[i] == cls and not state.enclosed(i)):
            return f"no {cls} can be seen within reach from a reachable pose"
    return ""


def witness_pose(env: HouseholdEnv, i: int, reach: np.ndarray | None = None, start_yaw: float = 0.0,
                 need: int = 20, tries: int = 10) -> tuple[float, float, float, float] | None:
    """A reachable pose (x, y, yaw, horizon; world) from which object ``i`` shows at least ``need`` pixels
    within reach; the agent is left there. Yaws are ``start_yaw`` plus multiples of 30 degrees and
    horizons multiples of 30, as the agent's own actions produce. None when no tried pose works."""
    state = env.state
    grid = env.nav_grid()
    if reach is None:
        start = grid.nearest_free(env.agent_position_world[0], env.agent_position_world[1], max_distance=0.2)
        reach = grid.reachable(start) if start is not None else grid.free
    lo, hi = state.boxes()
    cells = grid.near_rects([state.footprint(i)], REACH_WITHIN) & reach
    rows, cols = np.nonzero(cells)
    if len(rows) == 0:
        return None
    xs, ys = grid.centres()
    centre = (lo[i] + hi[i]) / 2.0
    dist = np.hypot(xs[cols] - centre[0], ys[rows] - centre[1])
    order = np.argsort(np.abs(dist - 0.7), kind="stable")
    for k in order[:tries]:
        x, y = float(xs[cols[k]]), float(ys[rows[k]])
        camera = np.array([x, y, env.config.camera_height])
        if float(distance_to_boxes(camera, lo[i:i + 1], hi[i:i + 1])[0]) > env.config.reach:
            continue
        bearing = math.degrees(math.atan2(centre[1] - y, centre[0] - x))
        yaw = start_yaw + 30.0 * round((bearing - start_yaw) / 30.0)
        pitch = math.degrees(math.atan2(env.config.camera_height - centre[2], math.hypot(centre[0] - x,
                                                                                     centre[1] - y)))
        horizon = min(HORIZONS, key=lambda h: abs(h - pitch))
        env.place_agent((x, y), yaw, horizon)
        if int(env.visible_pixels()[i]) >= need:
            return (x, y, env.camera_pose_world.yaw, horizon)
    return None


# --------------------------------------------------------------------------- shipped sets

SINGLE_ROOMS: tuple[str, ...] = ("kitchen", "living_room", "bedroom", "bathroom")
# seed ranges reserved for each split (disjoint); the shipped files use the start of each range
SPLIT_SEEDS: dict[str, tuple[int, int]] = {"train": (0, 999), "val": (1000, 1999), "test": (2000, 2999)}


@dataclass(frozen=True)
class ShippedSet:
    split: str
    task: str
    layouts: tuple[str, ...]
    first_seed: int
    seeds: int
    per_scene: int

    @property
    def file_name(self) -> str:
        return f"{self.split}_{self.task}.json"

    @property
    def seed_range(self) -> tuple[int, int]:
        return (self.first_seed, self.first_seed + self.seeds - 1)


# test sets at the reference's sizes (OGAMUS, KR 2022): on 400, open and close 100 each, objnav 400 and
# objnav_robothor 400 episodes; train and val keep their sizes
TEST_SEEDS: dict[str, int] = {"on": 100, "open": 25, "close": 25, "objnav": 200, "objnav_robothor": 200}
# the sets every figure before the reference-sized ones was measured on (suite quick): kept as files, not
# regenerated (the catalog changed the scenes they were drawn from; 15 unachievable episodes were redrawn)
FROZEN_SETS: tuple[str, ...] = ("test120",)


def shipped_sets() -> list[ShippedSet]:
    """What ``datasets/tasks/`` holds and ``regenerate`` writes: single rooms for on/open/close, apartments
    for objnav (one seed gives one episode in each single room, two in an apartment)."""
    sizes = {"train": (13, 25), "val": (13, 25)}  # seeds for single rooms, for apartments
    out = []
    for split in ("train", "val", "test"):
        first = SPLIT_SEEDS[split][0]
        for task in TASKS:
            if split == "test":
                seeds = TEST_SEEDS[task]
            else:
                seeds = sizes[split][1] if task in OBJNAV_TASKS else sizes[split][0]
            if task in OBJNAV_TASKS:
                out.append(ShippedSet(split, task, ("apartment",), first, seeds, 2))
            else:
                out.append(ShippedSet(split, task, SINGLE_ROOMS, first, seeds, 1))
    return out


def regenerate(folder: Path | str, env: HouseholdEnv | None = None) -> dict[str, int]:
    """Write every shipped task file into ``folder``; returns episodes per file."""
    counts = {}
    for plan in shipped_sets():
        lo, hi = plan.seed_range
        report = generate_tasks(plan.task, plan.layouts, list(range(lo, hi + 1)), plan.per_scene, env=env)
        save_tasks(Path(folder) / plan.file_name, report.episodes)
        counts[plan.file_name] = len(report.episodes)
    return counts


# --------------------------------------------------------------------------- files


def save_tasks(path: Path | str, episodes: Sequence[EpisodeSpec]) -> None:
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps([e.to_dict() for e in episodes], indent=1)
    target.write_text(text + "\n", encoding="utf-8")


def _label(i: int, raw: Any) -> str:
    episode = raw.get("episode") if isinstance(raw, Mapping) else None
    if isinstance(episode, str | int) and not isinstance(episode, bool):
        return f"entry {i} (episode {episode!r})"
    return f"entry {i}"


def _catalog_problems(where: str, raw: Mapping[str, Any]) -> list[str]:
    """What the schema cannot say of an entry: names that must be the simulator's layouts and catalog types."""
    problems = []
    scene = raw.get("scene")
    layout = scene.get("layout") if isinstance(scene, Mapping) else None
    if isinstance(layout, str) and layout not in LAYOUTS:
        problems.append(f"{where}: unknown layout {layout!r}; expected one of {', '.join(LAYOUTS)}")
    opened = raw.get("open_at_start", [])
    if isinstance(opened, list) and all(isinstance(t, str) for t in opened):
        unknown = [t for t in opened if t not in CLASSES]
        if unknown:
            problems.append(f"{where}: open_at_start names unknown types {unknown}")
    if isinstance(raw.get("goal"), str):
        problems += [f"{where}: {p}" for p in goal_type_problems(raw["goal"], layout if isinstance(layout, str)
                                                                  else None)]
    return problems


def _spec(raw: Mapping[str, Any]) -> EpisodeSpec:
    """The ``EpisodeSpec`` of an entry with no problem (the schema and ``_catalog_problems`` passed it)."""
    position, rotation = raw["agent_position"], raw["agent_rotation"]
    return EpisodeSpec(
        episode=str(raw["episode"]), task=raw["task"], scene=SceneSpec(str(raw["scene"]["layout"]),
                                                                       int(raw["scene"]["seed"])),
        goal=raw["goal"], domain=raw["domain"],
        agent_position=(float(position["x"]), float(position["y"]), float(position.get("z", 0.0))),
        agent_rotation=float(rotation["z"]), initial_horizon=float(raw.get("initial_horizon", 30.0)),
        agent_fov=float(raw.get("agent_fov", 79.0)), max_steps=int(raw.get("max_steps", 200)),
        open_at_start=tuple(raw.get("open_at_start", [])),
        success_distance=None if raw.get("success_distance") is None else float(raw["success_distance"]),
        origin=str(raw.get("origin", "")),
    )


def start_problems(specs: Iterable[EpisodeSpec]) -> list[str]:
    """Episodes whose start pose is outside the building or collides with a wall or furniture (each scene is
    generated once; a few tens of milliseconds per distinct scene)."""
    scenes: dict[tuple[str, int], SceneDescription] = {}
    problems = []
    for spec in specs:
        key = (spec.scene.layout, spec.scene.seed)
        if key not in scenes:
            scenes[key] = generate_scene(*key)
        x, y = spec.agent_position[0], spec.agent_position[1]
        blocker = start_collides(scenes[key], x, y)
        if blocker is not None:
            why = "it lies " + blocker if blocker.startswith("outside") else f"the agent would collide with {blocker}"
            problems.append(f"episode {spec.episode!r}: start ({x:.2f}, {y:.2f}) in {key[0]}/{key[1]} is unreachable: "
                            f"{why}")
    return problems


def parse_tasks(data: Any, path: str = "<memory>", *, check_starts: bool = False) -> list[EpisodeSpec]:
    """Validate a decoded task file against the task-set schema (``datasets/schemas/task-set.schema.json``) and
    the catalog; one ``TaskFileError`` lists every problem (a missing field does not hide what is wrong with
    the others).

    With ``check_starts`` the start poses are also checked against their scenes (``start_problems``)."""
    if not isinstance(data, list):
        raise TaskFileError(path, [f"expected a JSON list of episodes at the top level, got {type(data).__name__}"])
    found = schema_problems(data, TASK_SET_SCHEMA, lambda at: (
        (_label(int(at[0]), data[int(at[0])]), at[1:]) if at else ("task file", ())))
    by_entry: dict[int, list[str]] = {}
    for at, message in found:
        by_entry.setdefault(int(at[0]) if at else -1, []).append(message)
    problems: list[str] = list(by_entry.pop(-1, []))
    specs: list[EpisodeSpec | None] = []
    for i, raw in enumerate(data):
        mine = by_entry.get(i, [])
        if isinstance(raw, Mapping):
            mine += _catalog_problems(_label(i, raw), raw)
        problems += mine
        specs.append(None if mine else _spec(raw))
    seen: dict[str, int] = {}
    for i, spec in enumerate(specs):
        if spec is None:
            continue
        if spec.episode in seen:
            problems.append(f"entry {i}: episode id {spec.episode!r} repeats entry {seen[spec.episode]}")
        seen.setdefault(spec.episode, i)
    valid = [s for s in specs if s is not None]
    if check_starts:
        problems += start_problems(valid)
    if problems:
        raise TaskFileError(path, problems)
    return valid


def load_tasks(path: Path | str, *, check_starts: bool = False) -> list[EpisodeSpec]:
    """Read and validate a task file (a JSON list of episodes), given by path or as a shipped task set's name
    (``"test_on"``); see ``parse_tasks`` for ``check_starts``."""
    name = str(path)
    if not Path(path).is_file() and Path(path).suffix == "" and "/" not in name and "\\" not in name:
        try:
            path = resolve_shipped(path, TASK_SETS, "task set")
        except ConfigError as exc:
            raise TaskFileError(name, [str(exc)]) from None
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise TaskFileError(name, [f"cannot read the file: {exc.strerror or exc}"]) from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise TaskFileError(name, [f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"]) from exc
    return parse_tasks(data, name, check_starts=check_starts)

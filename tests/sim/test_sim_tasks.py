"""Task files: the shipped sets, generation, loading and its one-error-lists-everything validation."""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import pytest

from ogamus.core import EpisodeSpec, SceneError, SceneSpec, TaskFileError
from ogamus.sim.scene import SceneDescription, generate_scene
from ogamus.sim.tasks import (
    DOMAINS,
    SPLIT_SEEDS,
    TaskChecker,
    achievability_problems,
    generate_tasks,
    goal_types,
    load_tasks,
    parse_seeds,
    parse_tasks,
    save_tasks,
    shipped_sets,
)

DATASETS = Path(__file__).resolve().parents[2] / "datasets" / "tasks"


@cache
def scene(layout: str, seed: int) -> SceneDescription:
    return generate_scene(layout, seed)


@pytest.fixture(scope="module")
def shipped() -> dict[str, list[EpisodeSpec]]:
    frozen = [f"test120_{t}.json" for t in ("on", "open", "close", "objnav")]
    files = [plan.file_name for plan in shipped_sets()] + frozen
    return {name: load_tasks(DATASETS / name) for name in files}


def test_shipped_files_exist_small_and_follow_the_plan(shipped: dict[str, list[EpisodeSpec]]) -> None:
    names = {p.name for p in DATASETS.glob("*.json")}
    tasks = ("on", "open", "close", "objnav", "objnav_robothor")
    frozen = {f"test120_{t}.json" for t in ("on", "open", "close", "objnav")}  # suite quick's, not regenerated
    assert names == {f"{s}_{t}.json" for s in ("train", "val", "test") for t in tasks} | frozen
    assert {t: len(shipped[f"test_{t}.json"]) for t in tasks} == {"on": 400, "open": 100, "close": 100,
                                                                  "objnav": 400, "objnav_robothor": 400}
    for plan in shipped_sets():
        path = DATASETS / plan.file_name
        assert path.stat().st_size < 1_000_000
        episodes = shipped[plan.file_name]
        assert len(episodes) >= (100 if plan.split == "test" else 50), plan.file_name
        lo, hi = SPLIT_SEEDS[plan.split]
        for e in episodes:
            assert lo <= e.scene.seed <= hi and e.scene.layout in plan.layouts
            assert e.task == plan.task and e.domain == DOMAINS[plan.task]
            objnav = plan.task in ("objnav", "objnav_robothor")
            assert e.max_steps == (500 if objnav else 200)
            assert (e.scene.layout == "apartment") == objnav
            assert (e.open_at_start == tuple(goal_types(e.goal))) == (plan.task == "close")
            assert e.success_distance == (1.0 if plan.task == "objnav_robothor" else None)
        if not objnav:
            assert {e.scene.layout for e in episodes} == set(plan.layouts), "single-room sets mix the rooms"


def test_splits_use_disjoint_seeds(shipped: dict[str, list[EpisodeSpec]]) -> None:
    seeds = {split: {e.scene.seed for name, eps in shipped.items() if name.startswith(split) for e in eps}
             for split in SPLIT_SEEDS}
    assert not seeds["train"] & seeds["val"] and not seeds["train"] & seeds["test"] and not seeds["val"] & seeds["test"]


@pytest.mark.slow  # every shipped episode checked in its scene
def test_every_shipped_goal_is_achievable_in_its_scene(shipped: dict[str, list[EpisodeSpec]]) -> None:
    checker = TaskChecker()
    problems = [p for episodes in shipped.values() for e in episodes for p in checker.problems(e)]
    assert problems == []


def test_goals_use_the_reference_syntax(shipped: dict[str, list[EpisodeSpec]]) -> None:
    """The test sets have the reference's exact goal forms (its open and close goals name the agent's own
    inspected and manipulated); the train, val and test120 files keep the earlier, shorter forms."""
    forms = {
        "on": "(exists (?o1 - {0} ?o2 - {1}) (on ?o1 ?o2))",
        "open": "(exists (?o1 - {0}) (and (inspected ?o1) (open ?o1) (manipulated ?o1)))",
        "close": "(exists (?o1 - {0}) (and (inspected ?o1) (not (open ?o1)) (manipulated ?o1)))",
        "objnav": "(exists (?o1 - {0}) (and (viewing ?o1) (close_to ?o1)))",
        "objnav_robothor": "(exists (?o1 - {0}) (and (viewing ?o1) (close_to ?o1)))",
    }
    earlier = {
        "on": "(exists (?o1 - {0} ?o2 - {1}) (on ?o1 ?o2))",
        "open": "(exists (?o - {0}) (open ?o))",
        "close": "(exists (?o - {0}) (not (open ?o)))",
        "objnav": "(exists (?o - {0}) (and (viewing ?o) (close_to ?o)))",
    }
    for name, episodes in shipped.items():
        for e in episodes:
            expected = earlier if name.startswith("test120_") else forms  # suite quick's files keep theirs
            assert e.goal == expected[e.task].format(*goal_types(e.goal)), name


def test_generation_is_deterministic_and_checked() -> None:
    a = generate_tasks("close", ["bathroom", "kitchen"], [5, 6], per_scene=2)
    b = generate_tasks("close", ["bathroom", "kitchen"], [5, 6], per_scene=2)
    assert [e.to_dict() for e in a.episodes] == [e.to_dict() for e in b.episodes]
    assert len(a.episodes) == 8 and not a.skipped
    for e in a.episodes:
        assert achievability_problems(e) == []
        assert e.open_at_start == tuple(goal_types(e.goal))
    per_scene = {(e.scene.layout, e.scene.seed): set() for e in a.episodes}
    for e in a.episodes:
        per_scene[(e.scene.layout, e.scene.seed)].add(e.goal)
    assert all(len(goals) == 2 for goals in per_scene.values()), "goals within a scene are distinct"
    with pytest.raises(SceneError, match="unknown task 'fly'"):
        generate_tasks("fly", ["kitchen"], [0])
    with pytest.raises(SceneError, match="unknown layout 'garage'"):
        generate_tasks("on", ["garage"], [0])


def test_achievability_catches_impossible_goals() -> None:
    good = generate_tasks("on", ["kitchen"], [3]).episodes[0]
    sc = scene("kitchen", 3)
    fridge = sc.of_type("fridge")[0].world

    def changed(**fields: object) -> list[str]:
        data = good.to_dict() | fields
        return achievability_problems(parse_tasks([data])[0], sc)

    with pytest.raises(TaskFileError, match="'pillow' cannot occur in layout 'kitchen'"):  # no pillow in kitchens
        changed(goal="(exists (?o1 - pillow ?o2 - pan) (on ?o1 ?o2))")
    assert changed(goal="(exists (?o1 - kettle ?o2 - countertop) (on ?o1 ?o2))") == [
        "on-kitchen-3-0: scene kitchen/3 has no kettle"]  # kettles occur in kitchens, not in this one
    assert changed(agent_position={"x": fridge.x, "y": fridge.y, "z": 0.0})  # inside the fridge
    assert changed(goal="(exists (?o1 - apple ?o2 - fridge) (on ?o1 ?o2))")  # a container, not an "on" target
    assert changed(task="close", goal="(exists (?o - cabinet) (not (open ?o)))")  # nothing starts open
    assert not changed(task="close", goal="(exists (?o - cabinet) (not (open ?o)))", open_at_start=["cabinet"])


def test_save_and_load_round_trip(tmp_path: Path) -> None:
    episodes = list(generate_tasks("objnav", ["apartment"], [7]).episodes)
    path = tmp_path / "set.json"
    save_tasks(path, episodes)
    assert load_tasks(path) == episodes
    assert json.loads(path.read_text())[0]["agent_rotation"]["z"] == episodes[0].agent_rotation


def test_a_bad_task_file_raises_one_error_listing_every_problem(tmp_path: Path) -> None:
    good = generate_tasks("open", ["kitchen"], [0]).episodes[0].to_dict()
    entries = [
        good,
        {k: v for k, v in good.items() if k != "goal"},
        good | {"episode": "x1", "scene": {"layout": "garage", "seed": 1}},
        good | {"episode": "x2", "scene": {"layout": "kitchen", "seed": "one"}},
        good | {"episode": "x3", "goal": "(exists (?o - spaceship) (open ?o))"},
        good | {"episode": "x4", "open_at_start": ["portal"], "max_steps": 0},
        good | {"episode": "x5", "agent_position": {"x": "left", "y": 1.0}},
        good,  # a repeated episode id
        "not an episode",
    ]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(entries))
    with pytest.raises(TaskFileError) as caught:
        load_tasks(path)
    text = str(caught.value)
    for needle in ("missing field 'goal'", "unknown layout 'garage'", "'scene.seed' must be an integer",
                   "spaceship", "unknown types ['portal']", "'max_steps' must be a positive integer",
                   "'agent_position.x' must be a number", "repeats entry 0", "expected an object"):
        assert needle in text, needle
    assert len(caught.value.problems) == 9  # x4 has two
    assert str(path) in text
    (tmp_path / "broken.json").write_text("[{")
    with pytest.raises(TaskFileError, match="not valid JSON"):
        load_tasks(tmp_path / "broken.json")
    (tmp_path / "object.json").write_text("{}")
    with pytest.raises(TaskFileError, match="expected a JSON list"):
        load_tasks(tmp_path / "object.json")
    with pytest.raises(TaskFileError, match="cannot read"):
        load_tasks(tmp_path / "missing.json")


def test_reference_extras_are_accepted_and_defaults_filled() -> None:
    entry = {"episode": 3, "task": "objnav", "scene": {"layout": "apartment", "seed": 1},
             "goal": "(exists (?o1 - laptop) (viewing ?o1))", "domain": "objnav",
             "agent_position": {"x": 1.0, "y": 2.0}, "agent_rotation": {"x": 0, "y": 0, "z": 90},
             "agent_is_standing": True, "initial_orientation": 90}
    (spec,) = parse_tasks([entry])
    assert spec.episode == "3" and spec.agent_position == (1.0, 2.0, 0.0) and spec.agent_rotation == 90.0
    assert spec.max_steps == 200 and spec.open_at_start == () and spec.scene == SceneSpec("apartment", 1)


def test_seed_ranges_parse() -> None:
    assert parse_seeds("3-5") == [3, 4, 5]
    assert parse_seeds("7") == [7]
    assert parse_seeds("1,4, 10-11") == [1, 4, 10, 11]
    for bad in ("a-b", "5-3", ""):
        with pytest.raises(SceneError):
            parse_seeds(bad)

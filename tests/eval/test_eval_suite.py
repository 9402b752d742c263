import json
from pathlib import Path
from typing import Any

import pytest
from eval_helpers import TASKS_DIR, suite_data, write_suite

from ogamus.core.errors import ConfigError
from ogamus.eval.suite import SUITES_DIR, SuiteError, load_suite
from ogamus.perception.detectors import DETECTORS


def test_shipped_suites_load_and_expand_to_every_task_row_and_episode() -> None:
    smoke = load_suite("smoke")
    paper = load_suite("paper")
    assert smoke.path.resolve() == (SUITES_DIR / "smoke.json").resolve()
    for suite in (smoke, paper):
        assert [t.name for t in suite.tasks] == ["on", "open", "close", "objnav", "objnav_robothor"]
        names = {r.name for r in suite.rows} | {s.name for s in suite.skipped}
        assert names == {"random", "noisy-gt", "learned", "gt-detector", "gt"}
        if "learned" not in DETECTORS:
            assert [s.name for s in suite.skipped] == ["learned", "gt-detector"]
            assert "not registered" in suite.skipped[0].reason
        expected = sum(len(suite.episodes[t.name]) * len(suite.rows_for(t.name)) for t in suite.tasks)
        assert len(suite.jobs()) == expected
    assert all(len(specs) == 2 and all(s.max_steps == 40 for s in specs) for specs in smoke.episodes.values())
    assert len(paper.episodes["on"]) == len(json.loads((TASKS_DIR / "test_on.json").read_text()))
    # smoke borrows the paper's reference figures
    assert {e.label for e in smoke.reference} == {e.label for e in paper.reference}
    # the paper's Table 2 (RoboTHOR) beside the task judged by the RoboTHOR rule
    objnav_random = [e for e in paper.reference if e.task == "objnav_robothor" and e.row == "random"]
    assert objnav_random[0].values == {"success": 0.0172, "spl": 0.0133}
    # the paper's C_GT (gt detector, learned predicates) sits beside our gt-detector row, not the gt oracle
    c_gt = [e for e in paper.reference if "C_GT" in e.label]
    assert len(c_gt) == 4 and {e.row for e in c_gt} == {"gt-detector"}
    rows = {r.name: r for r in paper.rows}
    assert "upper bound" in rows["gt"].label


def test_a_suite_with_several_bad_rows_gives_one_error_listing_all(tmp_path: Path) -> None:
    rows = [
        {"name": "gt", "detector": "gt", "predictor": "gt"},
        {"name": "typo", "detector": "no-such-detector"},
        {"name": "typed", "epsilon": "small", "seed": 1.5},
        {"name": "random", "agent": "random", "detector": "gt"},
        {"name": "keys", "detecter": "gt"},
    ]
    tasks = [{"name": "open", "file": str(TASKS_DIR / "{split}_open.json")},
             {"name": "missing", "file": "nowhere/{split}_missing.json"}]
    path = write_suite(tmp_path, rows=rows, tasks=tasks, settings={"episodes": "two"})
    with pytest.raises(SuiteError) as caught:
        load_suite(path)
    error = caught.value
    assert isinstance(error, ConfigError)
    text = "\n".join(error.problems)
    assert "'no-such-detector' is not registered" in text
    assert "'epsilon' must be a number" in text and "'seed' must be an integer" in text
    assert "perceives nothing" in text
    assert "unknown key(s) ['detecter']" in text
    assert "'episodes' must be a positive integer" in text
    assert len(error.problems) >= 6
    assert str(path) in str(error)


def test_task_file_problems_are_reported_before_anything_runs(tmp_path: Path) -> None:
    (tmp_path / "test_bad.json").write_text(json.dumps([{"episode": "x", "task": "open"}]), encoding="utf-8")
    tasks = [{"name": "bad", "file": "test_bad.json"}, {"name": "gone", "file": "{split}_gone.json"}]
    path = write_suite(tmp_path, tasks=tasks, reference=[])
    with pytest.raises(SuiteError) as caught:
        load_suite(path)
    text = "\n".join(caught.value.problems)
    assert "task 'bad'" in text and "missing field 'scene'" in text
    assert "task 'gone': no task file at" in text and "test_bad.json" in text  # lists what the folder has


def test_unknown_plugin_in_optional_row_is_skipped_with_reason(tmp_path: Path) -> None:
    rows: list[dict[str, Any]] = [{"name": "gt"}, {"name": "later", "detector": "not-yet-there", "optional": True}]
    suite = load_suite(write_suite(tmp_path, rows=rows, reference=[]))
    assert [r.name for r in suite.rows] == ["gt"]
    assert suite.skipped[0].name == "later" and "'not-yet-there' is not registered" in suite.skipped[0].reason
    # a malformed optional row is still an error: optional covers missing plug-ins only
    rows[1]["epsilon"] = 7
    with pytest.raises(SuiteError, match="epsilon"):
        load_suite(write_suite(tmp_path, rows=[*rows[:1], {**rows[1], "detector": "gt"}], reference=[]))


def test_overrides_and_filters(tmp_path: Path) -> None:
    path = write_suite(tmp_path)
    suite = load_suite(path, episodes=1, max_steps=7, rows=["gt", "random"], tasks=["objnav"])
    assert [t.name for t in suite.tasks] == ["objnav"]
    assert [r.name for r in suite.rows] == ["random", "gt"]
    assert len(suite.episodes["objnav"]) == 1 and suite.episodes["objnav"][0].max_steps == 7
    assert {e.task for e in suite.reference} == {"objnav"}
    with pytest.raises(SuiteError, match="--rows names"):
        load_suite(path, rows=["nope"])
    with pytest.raises(SuiteError, match="split must be a plain name"):
        load_suite(path, split="../x")
    with pytest.raises(SuiteError, match="no shipped suite named 'nonesuch'"):
        load_suite("nonesuch")


def test_plugins_are_built_up_front(tmp_path: Path) -> None:
    rows = [{"name": "gt"}, {"name": "bad-args", "detector": "noisy-gt", "detector_args": {"precsion": 0.5}},
            {"name": "bad-values", "detector": "noisy-gt", "detector_args": {"precision": 3.0}}]
    with pytest.raises(SuiteError) as caught:
        load_suite(write_suite(tmp_path, rows=rows, reference=[]))
    text = "\n".join(caught.value.problems)
    assert "row 'bad-args'" in text and "precsion" in text
    assert "row 'bad-values'" in text


def test_reference_entries_are_checked(tmp_path: Path) -> None:
    reference = [{"task": "open", "row": "ghost", "label": "x", "values": {"sucess": 0.5}},
                 {"task": "nowhere", "label": "y", "values": {"spl": -1}}]
    with pytest.raises(SuiteError) as caught:
        load_suite(write_suite(tmp_path, reference=reference))
    text = "\n".join(caught.value.problems)
    assert "row 'ghost'" in text and "unknown metric 'sucess'" in text
    assert "task 'nowhere'" in text and "'values.spl' must be a non-negative number, got -1" in text


def test_fingerprint_follows_behaviour_not_labels(tmp_path: Path) -> None:
    base = load_suite(write_suite(tmp_path)).jobs()
    data = suite_data()
    data["rows"][2]["label"] = "renamed"
    relabelled = load_suite(write_suite(tmp_path, "b.json", rows=data["rows"])).jobs()
    assert [j.fingerprint for j in base] == [j.fingerprint for j in relabelled]
    data["rows"][1]["detector_args"] = {"seed": 7}
    changed = load_suite(write_suite(tmp_path, "c.json", rows=data["rows"])).jobs()
    differs = [a.key for a, b in zip(base, changed, strict=True) if a.fingerprint != b.fingerprint]
    assert differs and all(k.startswith("noisy-gt/") for k in differs)
    shorter = load_suite(write_suite(tmp_path), max_steps=3).jobs()
    assert all(a.fingerprint != b.fingerprint for a, b in zip(base, shorter, strict=True))


def test_fingerprint_follows_the_weights_a_row_reads(tmp_path: Path) -> None:
    import shutil

    import torch

    from ogamus.learning.plugins import default_weights  # registers 'learned' with the files it reads

    weights = tmp_path / "det.pt"
    shutil.copy(default_weights("detector"), weights)
    shutil.copy(Path(default_weights("detector")).with_suffix(".json"), weights.with_suffix(".json"))
    data = suite_data()
    data["rows"][1].update(detector="learned", detector_args={"weights": str(weights)})
    path = write_suite(tmp_path, "w.json", rows=data["rows"])
    first = {j.key: j.fingerprint for j in load_suite(path).jobs()}
    blob = torch.load(weights, weights_only=True)
    first_key = next(iter(blob["state_dict"]))
    blob["state_dict"][first_key] = blob["state_dict"][first_key] + 1.0  # "retrained": same meta, other weights
    torch.save(blob, weights)
    retrained = {j.key: j.fingerprint for j in load_suite(path).jobs()}
    differs = [k for k in first if first[k] != retrained[k]]
    assert differs and all(k.startswith(f"{data['rows'][1]['name']}/") for k in differs)
    assert DETECTORS.data_digest("gt", {}) is None  # reads no files: nothing to follow


def test_the_inspections_priors_table_is_in_the_ogamus_rows_data_digests(tmp_path: Path) -> None:
    """The agent's inspections read the shipped priors table whatever the explorer, unless switched off."""
    data = suite_data()
    data["rows"][2]["executive"] = {"inspect_likely": 0.0}
    rows = {r.name: r for r in load_suite(write_suite(tmp_path, rows=data["rows"])).rows}
    noisy, gt = rows[data["rows"][1]["name"]], rows[data["rows"][2]["name"]]
    assert "priors" in noisy.data_digests() and "priors" not in gt.data_digests()
    assert rows[data["rows"][0]["name"]].data_digests() == {}  # the random agent reads nothing


def test_quick_suite_is_the_paper_suite_on_the_shipped_test_sets() -> None:
    """quick: the paper suite's rows on the frozen 120-episode sets (test120) every earlier figure used."""
    quick, paper = load_suite("quick"), load_suite("paper")
    assert quick.split == "test120"
    assert [r.name for r in quick.rows] == [r.name for r in paper.rows]
    assert [t.name for t in quick.tasks] == ["on", "open", "close", "objnav"]
    assert all(len(specs) == 120 for specs in quick.episodes.values())
    assert {t: len(s) for t, s in paper.episodes.items()} == {"on": 400, "open": 100, "close": 100, "objnav": 400,
                                                              "objnav_robothor": 400}


def test_a_row_holds_the_agent_config_its_fields_make(tmp_path: Path) -> None:
    from ogamus.agent.agent import AgentConfig
    from ogamus.mapping import MapConfig

    rows = [{"name": "tuned", "detector": "noisy-gt", "detector_args": {"seed": 3}, "planner_timeout": 5,
             "min_sightings": 3, "approach_distance": 0.8, "max_action_failures": 2, "map": {"resolution": 0.05}},
            {"name": "random", "agent": "random", "seed": 4}]
    suite = load_suite(write_suite(tmp_path, rows=rows, reference=[], settings={"episodes": 1, "seed": 9}))
    tuned, random = suite.rows
    assert tuned.agent_config == AgentConfig(detector="noisy-gt", detector_args={"seed": 3}, planner_timeout=5,
                                             min_sightings=3, approach_distance=0.8, max_action_failures=2,
                                             seed=9, map=MapConfig(resolution=0.05))
    assert random.agent_config == AgentConfig(seed=4) and random.seed == 4
    # what the report and the recordings show: the plug-ins and epsilon, and the other fields a row changed
    shown = tuned.behaviour()
    assert shown["map"]["resolution"] == 0.05 and shown["min_sightings"] == 3 and "planner" not in shown


def test_every_agent_config_field_is_a_row_key_of_the_schema() -> None:
    from ogamus.core.schemas import SUITE_SCHEMA, load_schema
    from ogamus.eval.suite import ROW_KEYS, agent_fields

    row = load_schema(SUITE_SCHEMA)["$defs"]["row"]["properties"]
    assert set(row) == ROW_KEYS | set(agent_fields()), "suite.schema.json's rows and AgentConfig differ"


def test_an_agent_config_a_row_cannot_make_is_listed_field_by_field(tmp_path: Path) -> None:
    rows = [{"name": "map", "map": {"resolution": "fine", "size": 3}},
            {"name": "range", "approach_distance": 3.0},
            {"name": "exec", "executive": {"close_enough": -1.0}}]
    with pytest.raises(SuiteError) as caught:
        load_suite(write_suite(tmp_path, rows=rows, reference=[]))
    problems = caught.value.problems
    assert "row 'map': 'map.resolution' must be a number, got 'fine'" in problems
    assert any(p.startswith("row 'map': map: unknown key(s) ['size']") for p in problems)
    assert any(p.startswith("row 'range': approach_distance must be in") for p in problems)
    assert any(p.startswith("row 'exec': executive.close_enough must be positive") for p in problems)
    assert len(problems) == 4


def test_fingerprint_covers_the_whole_agent_config_and_the_code_version(tmp_path: Path) -> None:
    from ogamus.eval.suite import fingerprint

    base = load_suite(write_suite(tmp_path)).jobs()
    data = suite_data()
    data["rows"][2]["map"] = {"resolution": 0.05}  # a field no list in the fingerprint names
    data["rows"][1]["executive"] = {"close_enough": 1.3}
    changed = load_suite(write_suite(tmp_path, "m.json", rows=data["rows"])).jobs()
    differs = {a.key.split("/")[0] for a, b in zip(base, changed, strict=True) if a.fingerprint != b.fingerprint}
    assert differs == {"gt", "noisy-gt"}
    job = base[0]
    assert job.fingerprint == fingerprint(job.row, job.spec)
    assert fingerprint(job.row, job.spec, code="0.1.0+another") != job.fingerprint

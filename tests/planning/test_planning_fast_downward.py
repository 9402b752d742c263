import ast
import time
from pathlib import Path

import pytest
from planning_helpers import PICK_AND_PLACE_GOAL, FakeDriver, pick_and_place_belief

from ogamus.core import Atom, ConfigError
from ogamus.planning import (
    EXIT_CODES,
    PLANNERS,
    FastDownward,
    PlanResult,
    PlanStatus,
    PlanStep,
    build_problem,
    load_domain,
    parse_domain,
    parse_goal,
    status_for_exit_code,
)
from ogamus.planning import fast_downward as fd_module
from ogamus.planning.problem import Problem, plan_still_valid

EXPECTED_STATUS = {
    0: PlanStatus.SOLVED, 1: PlanStatus.SOLVED, 2: PlanStatus.SOLVED, 3: PlanStatus.SOLVED,
    10: PlanStatus.UNSOLVABLE, 11: PlanStatus.UNSOLVABLE, 12: PlanStatus.UNSOLVABLE, 13: PlanStatus.UNSOLVABLE,
    20: PlanStatus.ERROR, 21: PlanStatus.TIMEOUT, 22: PlanStatus.ERROR, 23: PlanStatus.TIMEOUT,
    24: PlanStatus.ERROR,  # out of memory *and* time: an error, not a timeout to retry with more time
    30: PlanStatus.ERROR, 31: PlanStatus.ERROR, 32: PlanStatus.ERROR, 33: PlanStatus.ERROR, 34: PlanStatus.ERROR,
    35: PlanStatus.ERROR, 36: PlanStatus.ERROR, 37: PlanStatus.ERROR,
    -9: PlanStatus.ERROR, 99: PlanStatus.ERROR,
}


def test_the_exit_code_table_names_every_documented_code() -> None:
    assert set(EXIT_CODES) == {c for c in EXPECTED_STATUS if 0 <= c < 40}


@pytest.mark.parametrize(("code", "status"), sorted(EXPECTED_STATUS.items()))
def test_exit_code_maps_to_status(code: int, status: PlanStatus) -> None:
    found, meaning = status_for_exit_code(code)
    assert found is status and meaning


def small_problem() -> Problem:
    objects, state = pick_and_place_belief()
    return build_problem(load_domain("on"), objects, state, parse_goal(PICK_AND_PLACE_GOAL))


def test_the_driver_gets_files_in_a_fresh_directory_and_the_plan_is_read_from_disk(fake_driver: FakeDriver) -> None:
    driver = fake_driver("""
        plan = Path(argv[argv.index("--plan-file") + 1])
        assert Path("domain.pddl").read_text().startswith(";") and Path("problem.pddl").is_file()
        (out / f"run{len(list(out.iterdir()))}.txt").write_text(repr([os.getcwd(), argv]))
        print("(not a plan: stdout is never parsed)")
        plan.write_text("(pickup tomato_1)\\n(put_on tomato_1 pan_1)\\n; cost = 2 (unit cost)\\n")
    """)
    planner = FastDownward(driver=str(driver))
    first, second = planner.solve(small_problem(), 10.0), planner.solve(small_problem(), 10.0)
    assert first.status is PlanStatus.SOLVED and first.exit_code == 0
    assert first.plan == (PlanStep("pickup", ("tomato_1",)), PlanStep("put_on", ("tomato_1", "pan_1")))
    assert "not a plan" in first.log and second.plan == first.plan
    runs = [ast.literal_eval(p.read_text()) for p in sorted((driver.parent / "out").iterdir())]
    (cwd1, argv), (cwd2, _) = runs
    assert cwd1 != cwd2 and not Path(cwd1).exists()  # one temporary directory per call, removed afterwards
    assert argv[-4:-2] == ["domain.pddl", "problem.pddl"] and argv[-2] == "--search"


def test_an_incomplete_plan_file_is_an_error(fake_driver: FakeDriver) -> None:
    driver = fake_driver("""
        Path(argv[argv.index("--plan-file") + 1]).write_text("(pickup tomato_1)\\n")
    """)
    result = FastDownward(driver=str(driver)).solve(small_problem(), 10.0)
    assert result.status is PlanStatus.ERROR and "no complete plan file" in result.message


def test_an_input_error_reports_what_fast_downward_said(fake_driver: FakeDriver) -> None:
    driver = fake_driver("""
        print("INFO     Running translator.")
        print("Parsing...")
        print("Undefined predicate")
        print("Got: holdin")
        print("translate exit code: 31")
        print("Driver aborting after translate")
        sys.exit(31)
    """)
    result = FastDownward(driver=str(driver)).solve(small_problem(), 10.0)
    assert (result.status, result.exit_code, result.plan) == (PlanStatus.ERROR, 31, ())
    assert result.message.endswith("Parsing... | Undefined predicate | Got: holdin")
    assert "input error" in result.message


def _gone(pid: int) -> bool:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except FileNotFoundError:
        return True
    return fields[0] in ("Z", "X")  # a zombie waiting for init to reap it has stopped running


def test_a_timeout_kills_the_whole_process_group(fake_driver: FakeDriver) -> None:
    driver = fake_driver("""
        child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
        (out / "child.pid").write_text(str(child.pid))
        time.sleep(60)
    """)
    started = time.perf_counter()
    result = FastDownward(driver=str(driver)).solve(small_problem(), 2.0)
    assert result.status is PlanStatus.TIMEOUT and result.plan == ()
    assert "2 s" in result.message and 2.0 <= result.wall_time < 10.0
    assert time.perf_counter() - started < 10.0
    pid = int((driver.parent / "out" / "child.pid").read_text())
    deadline = time.monotonic() + 5.0
    while not _gone(pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _gone(pid), "the driver's child outlived the timeout"


def test_a_missing_driver_or_python_is_an_error_result(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    result = FastDownward(driver=str(tmp_path / "fast-downward.py")).solve(small_problem(), 10.0)
    assert result.status is PlanStatus.ERROR and "driver not found" in result.message
    monkeypatch.setattr(fd_module, "default_driver", lambda: None)
    result = FastDownward().solve(small_problem(), 10.0)
    assert result.status is PlanStatus.ERROR and "up-fast-downward" in result.message
    monkeypatch.undo()
    result = FastDownward(python=str(tmp_path / "no-python")).solve(small_problem(), 10.0)
    assert result.status is PlanStatus.ERROR and "cannot start" in result.message


def test_configuration_is_checked() -> None:
    with pytest.raises(ConfigError, match="unknown Fast Downward search 'astar'"):
        PLANNERS.create("fast-downward", search="astar")
    with pytest.raises(ValueError, match="timeout must be a positive"):
        FastDownward().solve(small_problem(), 0.0)
    assert fd_module.default_driver() is not None


def test_result_consistency_is_checked() -> None:
    step = PlanStep("pickup", ("tomato_1",))
    with pytest.raises(ValueError, match="unsolvable result carries no plan"):
        PlanResult(PlanStatus.UNSOLVABLE, (step,), "no")
    with pytest.raises(ValueError, match="needs a message"):
        PlanResult(PlanStatus.TIMEOUT)
    with pytest.raises(ValueError, match="tuple of PlanStep"):
        PlanResult(PlanStatus.SOLVED, [step])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="wall_time"):
        PlanResult(PlanStatus.SOLVED, (step,), wall_time=-1.0)
    assert PlanResult(PlanStatus.SOLVED).solved  # the empty plan: the goal already holds
    assert str(step) == "(pickup tomato_1)" and PlanStep.parse("(PICKUP tomato_1)") == step
    with pytest.raises(ValueError):
        PlanStep("pickup", ["tomato_1"])  # type: ignore[arg-type]


# ----------------------------------------------------------------- the real Fast Downward (3 calls here)


def test_fast_downward_rejecting_a_domain_is_an_error_with_its_complaint() -> None:
    # our parser does not look inside quantified preconditions, Fast Downward does
    domain = parse_domain(
        "(define (domain broken) (:requirements :typing :existential-preconditions)\n"
        "  (:predicates (hand_free) (holding ?o - object))\n"
        "  (:action grab :parameters (?o - object)\n"
        "    :precondition (exists (?x - object) (holdin ?x))\n"
        "    :effect (holding ?o)))"
    )
    goal = parse_goal("(exists (?t - tomato) (holding ?t))")
    result = FastDownward().solve(build_problem(domain, {"tomato_1": "tomato"}, (), goal), 20.0)
    assert (result.status, result.exit_code) == (PlanStatus.ERROR, 31)
    assert "Got: holdin" in result.message and "Parsing precondition" in result.message


def test_fast_downward_solves_the_reference_close_task() -> None:
    domain = load_domain("open_close")
    goal = parse_goal("(exists (?o1 - drawer) (and (inspected ?o1) (not (open ?o1)) (manipulated ?o1)))")
    objects = {"drawer_1": "drawer", "drawer_2": "drawer"}
    state = {Atom("open", ("drawer_2",)), Atom("close_to", ("drawer_2",)), Atom("viewing", ("drawer_2",))}
    result = FastDownward().solve(build_problem(domain, objects, state, goal), 20.0)
    assert result.status is PlanStatus.SOLVED, result.message
    assert PlanStep("close", ("drawer_2",)) in result.plan  # the open drawer in view: close it
    assert plan_still_valid(domain.with_types(["drawer"]), result.plan, objects, state, goal)


def test_fast_downward_solves_object_navigation() -> None:
    domain = load_domain("objnav")
    goal = parse_goal("(exists (?o1 - alarmclock) (and (viewing ?o1) (close_to ?o1)))")
    objects = {"alarmclock_1": "alarmclock", "bed_1": "bed"}
    result = FastDownward().solve(build_problem(domain, objects, {Atom("viewing", ("bed_1",))}, goal), 20.0)
    assert result.status is PlanStatus.SOLVED, result.message
    assert result.plan == (PlanStep("get_close_and_look_at", ("alarmclock_1",)),)

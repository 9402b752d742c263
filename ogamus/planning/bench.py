"""``ogamus bench planner``: Fast Downward wall time on a pick-and-place belief, per search configuration.

Two problems: the 3-object belief of the tests (tomato on a countertop, a pan elsewhere) and a cluttered
one (40 objects, the tomato has to go into a closed fridge). Every call is a fresh process; no cache.
"""

from __future__ import annotations

import argparse
import statistics
from typing import Any

from ogamus.core.types import Atom
from ogamus.planning.domain import load_domain
from ogamus.planning.fast_downward import SEARCH_CONFIGS, FastDownward
from ogamus.planning.goal import parse_goal
from ogamus.planning.problem import Problem, build_problem


def bench_problems() -> dict[str, Problem]:
    domain = load_domain("on")
    small_objects = {"tomato_1": "tomato", "pan_1": "pan", "countertop_1": "countertop"}
    small_state = {Atom("on", ("tomato_1", "countertop_1")), Atom("close_to", ("tomato_1",)),
                   Atom("viewing", ("tomato_1",)), Atom("hand_free")}
    big_objects = {f"{cls}_{i}": cls for cls in ("tomato", "pan", "apple", "mug") for i in range(8)}
    big_objects |= {f"countertop_{i}": "countertop" for i in range(7)} | {"fridge_1": "fridge"}
    big_state = {Atom("on", (f"tomato_{i}", f"countertop_{i % 7}")) for i in range(8)} | {Atom("hand_free")}
    return {
        "pick_and_place_3": build_problem(domain, small_objects, small_state,
                                          parse_goal("(exists (?o1 - tomato ?o2 - pan) (on ?o1 ?o2))")),
        "into_fridge_40": build_problem(domain, big_objects, big_state,
                                        parse_goal("(exists (?o1 - tomato ?o2 - fridge) (inside ?o1 ?o2))")),
    }


def bench_planner(args: argparse.Namespace) -> dict[str, Any]:
    calls = getattr(args, "steps", None) or 20
    result: dict[str, Any] = {"calls_per_config": calls}
    for problem_name, problem in bench_problems().items():
        for search in SEARCH_CONFIGS:
            planner = FastDownward(search=search)
            times, length, status = [], 0, ""
            for _ in range(calls):
                outcome = planner.solve(problem, 60.0)
                times.append(outcome.wall_time)
                length, status = len(outcome.plan), outcome.status.value
            result[f"{problem_name}/{search}"] = {
                "status": status, "plan_length": length, "mean_s": round(statistics.mean(times), 4),
                "min_s": round(min(times), 4), "max_s": round(max(times), 4),
            }
    return result

from __future__ import annotations

import pytest

from ogamus.eval.scaleout import cost_lines, cost_summary, makespan


def test_makespan_schedules_longest_first() -> None:
    assert makespan([], 3) == 0.0
    assert makespan([5.0, 4.0, 3.0, 3.0, 3.0], 2) == 10.0  # loads 5|4, 5|7, 8|7, 8|10
    assert makespan([1.0] * 8, 4) == 2.0 and makespan([10.0, 1.0, 1.0], 8) == 10.0  # never below the longest
    assert makespan([2.0, 2.0, 2.0], 1) == 6.0
    with pytest.raises(ValueError, match="workers must be >= 1"):
        makespan([1.0], 0)


def test_cost_summary_adds_core_time_per_row_and_estimates_clusters() -> None:
    episodes = [("gt", 10.0), ("gt", 20.0), ("learned", 60.0), ("learned", 30.0)]
    cost = cost_summary(episodes, clusters=((1, 1), (1, 2), (2, 2)))
    assert cost["rows"]["gt"] == {"episodes": 2, "core_seconds": 30.0, "seconds_per_episode": 15.0,
                                  "longest_seconds": 20.0}
    assert cost["core_hours"] == round(120.0 / 3600, 3)
    hours = [e["hours"] for e in cost["scale_out"]]
    assert hours == [round(120 / 3600, 3), round(60 / 3600, 3), round(60 / 3600, 3)]  # bounded by the longest
    text = "\n".join(cost_lines(cost))
    assert "| learned | 2 | 0.03 | 45.0 | 60 |" in text and "| 2 x 2 |" in text

"""The suite report: per task and row the metrics with intervals, the published figures beside ours, plots.

``build_report`` turns a ``RunSummary`` into a JSON-able dict (the single source); ``render_markdown``
and ``write_plots`` read only that dict, so a report can be re-rendered from ``report.json``.

Intervals: success rates (and the RoboTHOR-rule success) get 95 % Wilson score intervals; SPL, SoftSPL
and episode length, which are means of bounded per-episode values, get normal-approximation 95 %
intervals (mean +- 1.96 s / sqrt(n)). DTS averages the episodes whose distance is defined (a goal type
unreachable from the final pose gives none; their count is reported).
"""

from __future__ import annotations

import math
import os
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from ogamus.eval.metrics import aggregate, wilson_interval
from ogamus.eval.pool import JobOutcome, RunSummary
from ogamus.eval.scaleout import cost_lines, cost_summary
from ogamus.eval.suite import Suite

REPORT_FORMAT = "ogamus.eval.report/1"
PLOT_SUCCESS = "success_spl.png"
PLOT_LENGTH = "episode_length.png"
Z95 = 1.959963984540054


@dataclass(frozen=True)
class Column:
    key: str
    title: str
    digits: int = 2
    interval: str = ""  # "wilson" (rates), "normal" (means), "" (none)
    perception: bool = False  # meaningless for agents that perceive nothing


COLUMNS: tuple[Column, ...] = (
    Column("success", "Success [95 % CI]", interval="wilson"),
    Column("dts", "DTS (m)"),
    Column("spl", "SPL [95 % CI]", interval="normal"),
    Column("soft_spl", "SoftSPL [95 % CI]", interval="normal"),
    Column("steps", "Length", digits=1),
    Column("P_C", "P_C", perception=True),
    Column("R_C", "R_C", perception=True),
    Column("P_Y", "P_Y", perception=True),
    Column("R_Y", "R_Y", perception=True),
    Column("planner_calls_per_step", "Calls/step", digits=3),
)
ROBOTHOR_COLUMN = Column("success_robothor", "Success (RoboTHOR rule)", interval="wilson")


# --------------------------------------------------------------------------- numbers


def _mean(values: Sequence[float]) -> float | None:
    return statistics.fmean(values) if values else None


def normal_interval(values: Sequence[float], lo: float = -math.inf, hi: float = math.inf) -> list[float] | None:
    """95 % normal-approximation interval of the mean, clipped to the values' range ``[lo, hi]``.

    None for fewer than two values.
    """
    if len(values) < 2:
        return None
    mean = statistics.fmean(values)
    half = Z95 * statistics.stdev(values) / math.sqrt(len(values))
    return [max(lo, mean - half), min(hi, mean + half)]


def row_statistics(outcomes: Sequence[JobOutcome]) -> dict[str, Any]:
    """The report's figures for one (task, row) from its finished outcomes."""
    results = [o.result for o in outcomes if o.result is not None]
    perceives = all(o.perceives for o in outcomes)
    agg = aggregate(results)
    means = agg.means
    defined_dts = [r.dts for r in results if r.dts >= 0.0]
    stats: dict[str, Any] = {
        "episodes": agg.episodes, "successes": agg.successes,
        "success": agg.success_rate if results else None, "success_ci95": list(agg.success_interval),
        "dts": _mean(defined_dts), "dts_undefined": len(results) - len(defined_dts),
        "spl": _mean([r.spl for r in results]), "spl_ci95": normal_interval([r.spl for r in results], 0.0, 1.0),
        "soft_spl": _mean([r.soft_spl for r in results]),
        "soft_spl_ci95": normal_interval([r.soft_spl for r in results], 0.0, 1.0),
        "steps": _mean([float(r.steps) for r in results]),
        "steps_ci95": normal_interval([float(r.steps) for r in results], 0.0),
        "planner_calls_per_step": means.get("planner_calls_per_step") if results else None,
        "perceives": perceives,
        "episode_lengths": [r.steps for r in results],
        "stopped": sum(r.reason != "budget" for r in results),
    }
    for key in ("P_C", "R_C", "P_Y", "R_Y"):
        stats[key] = means.get(key) if perceives and results else None
    robothor = [r.metrics["success_robothor"] for r in results if "success_robothor" in r.metrics]
    if robothor:
        wins = sum(v >= 0.5 for v in robothor)
        stats["success_robothor"] = wins / len(robothor)
        stats["success_robothor_ci95"] = list(wilson_interval(wins, len(robothor)))
    return stats


# --------------------------------------------------------------------------- the report dict


def build_report(suite: Suite, summary: RunSummary) -> dict[str, Any]:
    """Everything the markdown and the plots show, JSON-able."""
    from ogamus.core.version import code_version

    by_cell: dict[tuple[str, str], list[JobOutcome]] = {}
    for job in summary.jobs:
        outcome = summary.outcomes.get(job.key)
        if outcome is not None:
            by_cell.setdefault((job.task, job.row.name), []).append(outcome)
    tasks = []
    for task in suite.tasks:
        rows = []
        for row in suite.rows_for(task.name):
            planned = sum(1 for j in summary.jobs if j.task == task.name and j.row.name == row.name)
            stats = row_statistics(by_cell.get((task.name, row.name), []))
            rows.append({"row": row.name, "label": row.title, "planned": planned, **stats})
        specs = suite.episodes[task.name]
        tasks.append({
            "task": task.name, "file": str(task.file), "episodes": len(specs),
            "max_steps": sorted({s.max_steps for s in specs}), "rows": rows,
            "reference": [e.to_dict() for e in suite.reference if e.task == task.name],
        })
    errors = [{"key": o.key, "error": (o.error or "").strip().splitlines()[-1:] or [""], "worker": o.worker}
              for o in summary.errors.values()]
    by_key = {job.key: job for job in summary.jobs}
    cost = cost_summary((by_key[k].row.name, o.wall_seconds) for k, o in summary.outcomes.items() if k in by_key)
    return {
        "format": REPORT_FORMAT, "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "code_version": code_version(), "suite": suite.to_dict(), "run": summary.to_dict(), "tasks": tasks,
        "cost": cost,
        "skipped_rows": [s.to_dict() for s in suite.skipped],
        "errors": [{**e, "error": e["error"][0]} for e in errors],
    }


# --------------------------------------------------------------------------- markdown


def _number(value: Any, digits: int) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    return f"{value:.{digits}f}"


def _cell(stats: Mapping[str, Any], column: Column) -> str:
    if column.perception and not stats.get("perceives", True):
        return "n/a"
    value = stats.get(column.key)
    text = _number(value, column.digits)
    interval = stats.get(f"{column.key}_ci95")
    if value is None or interval is None or not column.interval:
        return text
    lo, hi = interval
    return f"{text} [{lo:.{column.digits}f}–{hi:.{column.digits}f}]"


def paper_success(values: Mapping[str, float]) -> float | None:
    """A published success rate: Table 1's, or Table 2's under the RoboTHOR rule."""
    return values.get("success", values.get("success_robothor"))


def _reference_cell(values: Mapping[str, float], column: Column) -> str:
    value = values.get(column.key)
    return "" if value is None else _number(value, column.digits)


def _table(head: Sequence[str], lines: Sequence[Sequence[str]]) -> list[str]:
    out = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    out += ["| " + " | ".join(line) + " |" for line in lines]
    return out


def render_markdown(report: Mapping[str, Any], plots: Sequence[str] = ()) -> str:
    suite = report["suite"]
    run = report["run"]
    out = [f"# Evaluation: suite `{suite['name']}`, split `{suite['split']}`", ""]
    if suite.get("description"):
        out += [suite["description"], ""]
    settings = suite["settings"]
    out += [
        f"Suite file `{_shown_path(suite['path'])}`; episodes per task: {settings['episodes'] or 'all'}; "
        f"max_steps: {settings['max_steps'] or 'as in the task files'}. Written {report['created']} by "
        f"ogamus {report['code_version']}.",
        "",
        f"Jobs: {run['jobs']} planned, {run['finished']} finished, {run['errors']} raised. This run executed "
        f"{run['ran']} (reused {run['reused']} stored results) in {run['wall_seconds']:.0f} s on {run['backend']} "
        f"with {run['workers']} worker(s)"
        + (f": {run['episodes_per_hour']:.0f} episodes/hour." if run["ran"] else "."),
        "",
    ]
    for note in run.get("notes", []):
        out += [f"> {note}", ""]
    out += _overview(report)
    for task in report["tasks"]:
        out += _task_section(task)
    if report["skipped_rows"]:
        out += ["## Skipped rows", ""]
        out += [f"- **{s['row']}**: {s['reason']}" for s in report["skipped_rows"]]
        out += [""]
    if report["errors"]:
        out += ["## Episodes that raised", "",
                f"{len(report['errors'])} episode(s) raised; they are left out of every figure above and run "
                f"again on the next `ogamus eval` with the same --out-dir (tracebacks in errors.jsonl).", ""]
        out += [f"- `{e['key']}` (worker {e['worker']}): {e['error']}" for e in report["errors"][:20]]
        out += [""]
    if report.get("cost", {}).get("rows"):
        out += cost_lines(report["cost"])
    out += _notes()
    if plots:
        out += ["## Plots", ""]
        out += [f"![{Path(p).stem}]({p})" for p in plots]
        out += [""]
    return "\n".join(out)


def _overview(report: Mapping[str, Any]) -> list[str]:
    tasks = report["tasks"]
    names: list[str] = []
    labels: dict[str, str] = {}
    for task in tasks:
        for row in task["rows"]:
            if row["row"] not in labels:
                names.append(row["row"])
                labels[row["row"]] = row["label"]
    lines = []
    for name in names:
        cells = [f"**{name}**"]
        for task in tasks:
            stats = next((r for r in task["rows"] if r["row"] == name), None)
            if stats is None:
                cells.append("")
                continue
            text = _cell(stats, COLUMNS[0])
            paper = [e for e in task["reference"] if e["row"] == name and paper_success(e["values"]) is not None]
            if paper:
                text += " (paper " + ", ".join(f"{paper_success(e['values']):.2f} {e['source']}" for e in paper) + ")"
            cells.append(text)
        lines.append(cells)
    out = ["## Overview: success rate [95 % Wilson interval] (paper figure for the row it compares with)", ""]
    out += _table(["row", *[t["task"] for t in tasks]], lines)
    out += [""]
    out += [f"- **{n}**: {labels[n]}" for n in names if labels[n] != n]
    return [*out, ""]


def _task_section(task: Mapping[str, Any]) -> list[str]:
    columns = list(COLUMNS)
    if any("success_robothor" in e["values"] for e in task["reference"]):
        columns.insert(1, ROBOTHOR_COLUMN)
    steps = ", ".join(str(s) for s in task["max_steps"]) or "—"
    out = [f"## Task `{task['task']}`", "",
           f"`{_shown_path(task['file'])}`: {task['episodes']} episodes, max_steps {steps}.", ""]
    lines: list[list[str]] = []
    matched: set[int] = set()
    for row in task["rows"]:
        n = f"{row['episodes']}" + (f"/{row['planned']}" if row["episodes"] != row["planned"] else "")
        lines.append([f"**{row['row']}**", n, *[_cell(row, c) for c in columns]])
        for i, entry in enumerate(task["reference"]):
            if entry["row"] == row["row"]:
                matched.add(i)
                lines.append([f"↳ *{entry['label']}* ({entry['source']})", "",
                              *[_reference_cell(entry["values"], c) for c in columns]])
    for i, entry in enumerate(task["reference"]):
        if i not in matched:
            lines.append([f"*{entry['label']}* ({entry['source']})", "",
                          *[_reference_cell(entry["values"], c) for c in columns]])
    out += _table(["row", "N", *[c.title for c in columns]], lines)
    undefined = [f"{r['row']}: {r['dts_undefined']}" for r in task["rows"] if r.get("dts_undefined")]
    if undefined:
        out += ["", f"DTS undefined (goal type unreachable from the final pose) in: {', '.join(undefined)}."]
    return [*out, ""]


def _notes() -> list[str]:
    return [
        "## Notes", "",
        "- Success: the agent executed Stop and the goal's world predicates hold in ground truth (the agent's "
        "bookkeeping predicates left out, as the reference judges; objnav_robothor also needs a target in view "
        "within 1.0 m). DTS: distance to success (m), 0 for a success. SPL/SoftSPL after Anderson et al. (2018), "
        "with the path length the simulator measured (the camera's displacement, step by step). "
        "Length: steps per episode. P_C/R_C: grounding precision/recall of confirmed objects; P_Y/R_Y: "
        "predicate precision/recall over matched objects, per step (see `ogamus.eval.metrics`). "
        "Calls/step: planner calls per step.",
        "- Intervals: Wilson 95 % for success rates; normal-approximation 95 % for the means SPL and SoftSPL "
        "(clipped to [0, 1]).",
        "- n/a: the random agent builds no belief, so grounding and predicate metrics do not apply to it.",
        "- Paper figures (Lamanna et al., KR 2022) come from AI2-THOR (Table 1) and RoboTHOR (Table 2) with their "
        "own scenes, detectors and episode sets; ours from the ogamus household simulator. They frame our "
        "numbers, they are not the same experiment. Table 1's C_GT (ground-truth detection, *learned* predicate "
        "classifiers) is compared with our `gt-detector` row; our `gt` row also takes predicates from ground "
        "truth, an oracle upper bound with no paper counterpart. Table 2 success uses "
        "the RoboTHOR rule (target visible within 1 m at Stop), shown in our `Success (RoboTHOR rule)` column.",
        "",
    ]


# --------------------------------------------------------------------------- plots


def write_plots(report: Mapping[str, Any], out_dir: Path | str) -> list[Path]:
    """Success and SPL per row with interval bars, and episode-length histograms, as PNGs in ``out_dir``."""
    from matplotlib.figure import Figure

    directory = Path(out_dir)
    directory.mkdir(parents=True, exist_ok=True)
    tasks = [t for t in report["tasks"] if t["rows"]]
    if not tasks:
        return []
    cols = min(2, len(tasks))
    grid_rows = math.ceil(len(tasks) / cols)

    categories = max(len(t["rows"]) + sum(e["row"] not in {r["row"] for r in t["rows"]} for e in t["reference"])
                     for t in tasks)
    figure = Figure(figsize=(max(6.0, 1.1 * categories) * cols, 4.0 * grid_rows), layout="constrained")
    axes = figure.subplots(grid_rows, cols, squeeze=False)
    for ax, task in zip(axes.flat, tasks, strict=False):
        _success_panel(ax, task)
    for ax in list(axes.flat)[len(tasks):]:
        ax.set_visible(False)
    legend: dict[str, Any] = {}
    for ax in axes.flat:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            legend.setdefault(label, handle)
    order = sorted(legend, key=lambda label: (label.startswith("paper"), "SPL" in label, label))
    figure.legend([legend[k] for k in order], order, loc="outside lower center", ncols=min(6, max(1, len(order))),
                  fontsize=8)
    figure.suptitle(f"Suite {report['suite']['name']} ({report['suite']['split']}): success and SPL per row, "
                    f"95 % intervals; diamonds: paper")
    success_path = directory / PLOT_SUCCESS
    figure.savefig(success_path, dpi=110)

    figure = Figure(figsize=(6.0 * cols, 3.6 * grid_rows), layout="constrained")
    axes = figure.subplots(grid_rows, cols, squeeze=False)
    for ax, task in zip(axes.flat, tasks, strict=False):
        _length_panel(ax, task)
    for ax in list(axes.flat)[len(tasks):]:
        ax.set_visible(False)
    figure.suptitle(f"Suite {report['suite']['name']} ({report['suite']['split']}): episode length per row")
    length_path = directory / PLOT_LENGTH
    figure.savefig(length_path, dpi=110)
    return [success_path, length_path]


def _error_bar(value: float | None, interval: Sequence[float] | None) -> tuple[float, float]:
    if value is None or interval is None:
        return (0.0, 0.0)
    return (max(0.0, value - interval[0]), max(0.0, interval[1] - value))


def _success_panel(ax: Any, task: Mapping[str, Any]) -> None:
    """Our rows as filled bars (paper figures for a row as diamonds on it); paper-only entries as hatched bars."""
    import textwrap

    rows = task["rows"]
    width = 0.38
    index = {r["row"]: i for i, r in enumerate(rows)}
    extra = [e for e in task["reference"] if e["row"] not in index]
    x = list(range(len(rows)))
    success = [r["success"] or 0.0 for r in rows]
    spl = [r["spl"] or 0.0 for r in rows]
    success_err = list(zip(*[_error_bar(r["success"], r.get("success_ci95")) for r in rows], strict=True))
    spl_err = list(zip(*[_error_bar(r["spl"], r.get("spl_ci95")) for r in rows], strict=True))
    ax.bar([i - width / 2 for i in x], success, width, yerr=success_err or None, capsize=3, color="#4C72B0",
           label="success (ours, Wilson 95 %)")
    ax.bar([i + width / 2 for i in x], spl, width, yerr=spl_err or None, capsize=3, color="#DD8452",
           label="SPL (ours, 95 %)")
    for entry in task["reference"]:
        values = entry["values"]
        rate = paper_success(values)
        if entry["row"] not in index:
            continue
        i = index[entry["row"]]
        if rate is not None:
            ax.plot(i - width / 2, rate, "D", color="black", markersize=6, label="paper success")
        if "spl" in values:
            ax.plot(i + width / 2, values["spl"], "D", markerfacecolor="white", markeredgecolor="black",
                    markersize=6, label="paper SPL")
    for k, entry in enumerate(extra):  # no counterpart among our rows (DD-PPO): the paper's bars, hatched
        i = len(rows) + k
        rate = paper_success(entry["values"])
        if rate is not None:
            ax.bar(i - width / 2, rate, width, color="white", edgecolor="#4C72B0", hatch="///",
                   label="paper success (no row here)")
        if "spl" in entry["values"]:
            ax.bar(i + width / 2, entry["values"]["spl"], width, color="white", edgecolor="#DD8452", hatch="///",
                   label="paper SPL (no row here)")
    names = [r["row"] for r in rows] + [
        textwrap.fill(e["label"].removeprefix("paper: ") + f" ({e['source']})", 16) for e in extra
    ]
    ax.set_xticks(list(range(len(names))), names, fontsize=6.5)
    ax.set_ylim(0.0, 1.05)
    ax.set_title(f"{task['task']} (n = {max((r['episodes'] for r in rows), default=0)} per row)", fontsize=10)
    ax.set_ylabel("rate")
    ax.grid(axis="y", alpha=0.3)


def _length_panel(ax: Any, task: Mapping[str, Any]) -> None:
    longest = max([max(task["max_steps"], default=1), *[max(r["episode_lengths"], default=1) for r in task["rows"]]])
    bins = [longest * k / 20 for k in range(21)]
    for row in task["rows"]:
        if row["episode_lengths"]:
            ax.hist(row["episode_lengths"], bins=bins, histtype="step", linewidth=1.5,
                    label=f"{row['row']} (mean {row['steps']:.0f})")
    ax.set_title(f"{task['task']}", fontsize=10)
    ax.set_xlabel("steps per episode")
    ax.set_ylabel("episodes")
    ax.set_xlim(0, longest)
    ax.yaxis.get_major_locator().set_params(integer=True)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)


# --------------------------------------------------------------------------- files


@dataclass(frozen=True)
class ReportFiles:
    json: Path
    markdown: Path
    plots: tuple[Path, ...]


def write_report(
    suite: Suite, summary: RunSummary, out_dir: Path | str, markdown: Path | str | None = None, plots: bool = True
) -> tuple[dict[str, Any], ReportFiles]:
    """``report.json``, the markdown (default ``report.md``) and the PNGs, all in ``out_dir``."""
    import json

    directory = Path(out_dir)
    directory.mkdir(parents=True, exist_ok=True)
    report = build_report(suite, summary)
    images = write_plots(report, directory) if plots else []
    report["plots"] = [str(p) for p in images]
    json_path = directory / "report.json"
    json_path.write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
    md_path = Path(markdown) if markdown is not None else directory / "report.md"
    md_path.parent.mkdir(parents=True, exist_ok=True)
    relative = [os.path.relpath(p.resolve(), md_path.parent.resolve()) for p in images]
    md_path.write_text(render_markdown(report, relative), encoding="utf-8")
    return report, ReportFiles(json_path, md_path, tuple(images))


def _shown_path(path: str) -> str:
    """A shipped file by its place in the data (``suites/paper.json``), another one as given: a report is read
    on other machines than the one that wrote it."""
    from ogamus.core.data import SUITES, shipped

    root = shipped(SUITES).resolve().parent
    try:
        return Path(path).resolve().relative_to(root).as_posix()
    except ValueError:
        return path

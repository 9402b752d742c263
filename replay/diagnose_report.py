"""``diagnose``'s reports: the JSON, a terminal text with a table per cause, and the same as markdown.

Within a cause the worst examples come first: the episodes that spent the most steps.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from typing import Any

from replay.diagnose import CAUSES, OUTCOMES, STEP_KINDS, EpisodeDiagnosis

WHAT: dict[str, str] = {
    "planning": "the planner failed while the goal was reachable",
    "false_detection": "acted on or stopped with a symbol no real object stands behind",
    "wrong_pickup": "a PickUp took another thing than the one the agent believed it held",
    "predicate_error": "a goal atom believed otherwise than it is, at the stop or the last plan",
    "goal_never_seen": "no object of a goal class ever in view",
    "goal_not_detected": "a goal object in view, never detected",
    "goal_not_anchored": "detected, never a confirmed symbol",
    "navigation": "the target known and reachable, never reached",
    "budget": "the steps ran out",
}
EXAMPLES = 5  # rows per cause in the text report


def causes(diagnoses: Sequence[EpisodeDiagnosis]) -> dict[str, int]:
    """Episodes per cause, every cause named (0 when none had it)."""
    counts = Counter(d.cause for d in diagnoses if d.cause is not None)
    return {cause: counts.get(cause, 0) for cause in CAUSES}


def causes_by_task(diagnoses: Sequence[EpisodeDiagnosis]) -> dict[str, dict[str, int]]:
    """Per task: episodes, successes, and failures per cause (every cause named)."""
    out: dict[str, dict[str, int]] = {}
    for task in sorted({d.task for d in diagnoses if d.error is None}):
        group = [d for d in diagnoses if d.error is None and d.task == task]
        out[task] = {"episodes": len(group), "successes": sum(d.success is True for d in group), **causes(group)}
    return out


def summary(diagnoses: Sequence[EpisodeDiagnosis]) -> dict[str, Any]:
    read = [d for d in diagnoses if d.error is None]
    outcomes = Counter(d.outcome for d in read)
    return {
        "episodes": len(diagnoses), "errors": len(diagnoses) - len(read),
        "successes": sum(d.success is True for d in read), "failures": sum(d.success is False for d in read),
        "unfinished": sum(d.success is None for d in read),
        "outcomes": {o: outcomes.get(o, 0) for o in OUTCOMES},
        "steps": sum(d.steps for d in read), "wasted_steps": sum(d.wasted_steps for d in read),
        "step_split": {k: sum(d.step_split.get(k, 0) for d in read) for k in STEP_KINDS},
        "diverged": sum(d.first_divergence_step is not None for d in read),
        "recovered": sum(d.recovered for d in read),
    }


def report_json(diagnoses: Sequence[EpisodeDiagnosis]) -> dict[str, Any]:
    return {"episodes": [d.to_dict() for d in diagnoses], "causes": causes(diagnoses),
            "causes_by_task": causes_by_task(diagnoses), "summary": summary(diagnoses)}


def worst_first(diagnoses: Sequence[EpisodeDiagnosis]) -> list[EpisodeDiagnosis]:
    return sorted(diagnoses, key=lambda d: (-d.steps, d.file))


# --------------------------------------------------------------------------- text


def text_report(diagnoses: Sequence[EpisodeDiagnosis], examples: int = EXAMPLES) -> str:
    """For one episode its diagnosis in full; for more, a table per cause (worst first) and the totals."""
    if len(diagnoses) == 1:
        return episode_text(diagnoses[0])
    lines = [_headline(diagnoses)]
    for cause in CAUSES:
        group = worst_first([d for d in diagnoses if d.cause == cause])
        if not group:
            continue
        lines += ["", f"{cause}: {len(group)} episode(s) - {WHAT[cause]}"]
        lines += _table(("file", "outcome", "steps", "diverged", "evidence"), [_row(d) for d in group[:examples]],
                        indent="  ")
        if len(group) > examples:
            lines.append(f"  ... {len(group) - examples} more (--json or --out lists every episode)")
    lines += _footer(diagnoses)
    return "\n".join(lines)


def episode_text(d: EpisodeDiagnosis) -> str:
    if d.error is not None:
        return f"{d.file}: not diagnosed: {d.error}"
    lines = [f"{d.file}  episode {d.episode}  task {d.task}  goal {d.goal}",
             f"  outcome {d.outcome} after {d.steps} of {d.max_steps} steps ({d.reason})",
             f"  cause   {d.cause or '-'}: {d.summary}"]
    lines += [f"    {key}: {value}" for key, value in d.evidence.items()]
    lines.append(f"  first divergence: {_divergence(d)}")
    lines.append("  steps: " + ", ".join(f"{k} {d.step_split.get(k, 0)}" for k in STEP_KINDS)
                 + f"; wasted {d.wasted_steps}")
    lines += [f"  recording problem: {p}" for p in d.problems]
    return "\n".join(lines)


def _headline(diagnoses: Sequence[EpisodeDiagnosis]) -> str:
    s = summary(diagnoses)
    counts = ", ".join(f"{c} {n}" for c, n in causes(diagnoses).items() if n) or "none"
    return (f"diagnose: {s['episodes']} episode(s), {s['steps']} steps: {s['successes']} succeeded, {s['failures']} "
            f"failed, {s['unfinished']} unfinished, {s['errors']} not readable\ncauses: {counts}")


def _footer(diagnoses: Sequence[EpisodeDiagnosis]) -> list[str]:
    lines: list[str] = []
    read = [d for d in diagnoses if d.error is None]
    wins = [d for d in read if d.outcome == "success"]
    if wins:
        diverged = sum(d.first_divergence_step is not None for d in wins)
        lines += ["", f"successes: {len(wins)}, {sum(d.wasted_steps for d in wins)} wasted steps (recovering or a "
                      f"failed action), the belief diverged in {diverged}"]
    open_ended = [d for d in read if d.cause is None and d.outcome != "success"]
    if open_ended:
        lines += ["", f"no cause: {len(open_ended)}"] + [f"  {d.file}: {d.summary}" for d in open_ended]
    damaged = [d for d in read if d.recovered]
    if damaged:
        lines += ["", f"damaged, diagnosed on their intact prefix: {len(damaged)}"]
        lines += [f"  {d.file}: {'; '.join(d.problems)}" for d in damaged]
    broken = [d for d in diagnoses if d.error is not None]
    if broken:
        lines += ["", f"not readable: {len(broken)}"] + [f"  {d.file}: {d.error}" for d in broken]
    return lines


def _row(d: EpisodeDiagnosis) -> tuple[str, ...]:
    diverged = "-" if d.first_divergence_step is None else str(d.first_divergence_step)
    return (d.file, d.outcome + (" (prefix)" if d.recovered else ""), str(d.steps), diverged, d.summary)


def _divergence(d: EpisodeDiagnosis) -> str:
    div = d.first_divergence
    if div is None:
        return "none (the belief never held a goal-relevant falsehood)"
    if div["kind"] == "false_symbol":
        return f"step {div['step']}: {div['symbol']} ({div['sightings']} sightings) stands for no {div['class']}"
    p = "" if div.get("p") is None else f", p {div['p']:.2f}"
    return (f"step {div['step']}: {div['atom']} believed {str(div['believed']).lower()}{p}; {div['truth_atom']} is "
            f"{str(div['true']).lower()}")


def _table(header: Sequence[str], rows: Sequence[Sequence[str]], indent: str = "") -> list[str]:
    """Columns padded to their widest cell; the last (free text) is not padded; numbers right-aligned."""
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(len(header) - 1)]
    lines = []
    for row in (header, *rows):
        cells = [c.rjust(w) if c.lstrip("-").isdigit() else c.ljust(w) for c, w in zip(row, widths, strict=False)]
        lines.append(indent + "  ".join([*cells, row[-1]]).rstrip())
    return lines


# --------------------------------------------------------------------------- markdown


def markdown_report(diagnoses: Sequence[EpisodeDiagnosis]) -> str:
    """The whole diagnosis as markdown: totals, a section per cause (every episode, worst first), all episodes."""
    s = summary(diagnoses)
    lines = ["# Diagnosis", "",
             f"{s['episodes']} episode(s), {s['steps']} steps: {s['successes']} succeeded, {s['failures']} failed, "
             f"{s['unfinished']} unfinished, {s['errors']} not readable; {s['wasted_steps']} wasted steps; the belief "
             f"diverged from the ground truth in {s['diverged']}.",
             "", "| cause | episodes | meaning |", "|---|---:|---|"]
    lines += [f"| `{c}` | {n} | {WHAT[c]} |" for c, n in causes(diagnoses).items()]
    lines += ["", *cause_table_markdown(diagnoses)]
    for cause in CAUSES:
        group = worst_first([d for d in diagnoses if d.cause == cause])
        if group:
            lines += ["", f"## `{cause}` ({len(group)})", "", f"{WHAT[cause]}.", ""]
            lines += _md_table(("file", "outcome", "steps", "first divergence", "evidence"), group,
                               lambda d: (d.file, d.outcome, str(d.steps), _md(_divergence(d)), _md(d.summary)))
    broken = [d for d in diagnoses if d.error is not None]
    if broken:
        lines += ["", "## Not readable", ""] + [f"- `{d.file}`: {_md(d.error or '')}" for d in broken]
    lines += ["", "## All episodes", ""]
    lines += _md_table(("file", "outcome", "cause", "steps", *STEP_KINDS, "wasted", "diverged"), diagnoses,
                       lambda d: (d.file, d.outcome if d.error is None else "error", d.cause or "-", str(d.steps),
                                  *(str(d.step_split.get(k, 0)) for k in STEP_KINDS), str(d.wasted_steps),
                                  "-" if d.first_divergence_step is None else str(d.first_divergence_step)))
    return "\n".join(lines) + "\n"


def cause_table_markdown(diagnoses: Sequence[EpisodeDiagnosis]) -> list[str]:
    """Tasks as rows, causes as columns: where each task's failures come from."""
    by_task = causes_by_task(diagnoses)
    used = [c for c in CAUSES if any(row[c] for row in by_task.values())]
    lines = ["| task | episodes | successes | " + " | ".join(f"`{c}`" for c in used) + " |",
             "|---|---:|---:|" + "---:|" * len(used)]
    for task, row in by_task.items():
        lines.append(f"| {task} | {row['episodes']} | {row['successes']} | " + " | ".join(str(row[c]) for c in used)
                     + " |")
    total = {k: sum(row[k] for row in by_task.values()) for k in ("episodes", "successes", *used)}
    lines.append(f"| all | {total['episodes']} | {total['successes']} | " + " | ".join(str(total[c]) for c in used)
                 + " |")
    return lines


def _md_table(header: Sequence[str], items: Sequence[EpisodeDiagnosis],
              cells: Callable[[EpisodeDiagnosis], Sequence[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(cells(d)) + " |" for d in items)]


def _md(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")

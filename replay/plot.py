"""``ogamus plot``: one picture of an episode that reads without a viewer.

Left, the top-down map (map frame): the last occupancy grid, the agent's trajectory, the believed
objects at the end (filled dots coloured by class, labelled; small and faded while unconfirmed) and the
ground-truth objects (crosses and dashed footprints in the same class colour), with a grey line from
each believed object to the ground-truth object it matches. Right, the goal-relevant atoms over time:
a row per atom, dark where the atom is in the believed state, tinted by probability where it is only
predicted, with a black dot where the ground truth holds it (through the same matching as
``ogamus eval``); above it, the steps whose action failed and the steps that replanned.

matplotlib is imported inside the functions, with the object-oriented API only (no pyplot state).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ogamus.belief.scoring import EVALUATED_PREDICATES, match_objects
from ogamus.core import Atom, Belief, GridSnapshot, GTObject, Pose
from recorder import topics as T
from recorder.reader import EpisodeReader
from replay.errors import ReplayError
from replay.style import atoms_of, class_colour, goal_classes, goal_relevant

DEFAULT_SIZE = (1600, 900)  # pixels
DPI = 100
MAX_ROWS = 40
MIN_ROWS = 10  # a strip of one atom still has rows of a readable height
MAX_CLASSES = 24
STATE_COLOUR = (0.05, 0.42, 0.45)
PREDICTED_COLOUR = (0.35, 0.65, 0.95)


@dataclass
class EpisodeSummary:
    """What the plot needs, read in one pass over the small topics (no images)."""

    poses: list[Pose] = field(default_factory=list)
    beliefs: list[Belief] = field(default_factory=list)
    truth_atoms: list[frozenset[Atom] | None] = field(default_factory=list)
    truth_objects: list[tuple[GTObject, ...] | None] = field(default_factory=list)
    failed: list[int] = field(default_factory=list)
    replanned: list[int] = field(default_factory=list)
    grid: GridSnapshot | None = None
    steps: list[int] = field(default_factory=list)

    @staticmethod
    def read(reader: EpisodeReader) -> EpisodeSummary:
        out = EpisodeSummary()
        topics = [T.TOPIC_BELIEF, T.TOPIC_GRID, T.TOPIC_PLAN, T.TOPIC_GT_OBJECTS, T.TOPIC_GT_ATOMS]
        for record in reader.steps(topics):
            out.steps.append(record.step)
            out.poses.append(record.observation.pose)
            out.beliefs.append(record.belief)
            truth = record.observation.ground_truth
            out.truth_atoms.append(None if truth is None else truth.atoms)
            out.truth_objects.append(None if truth is None else truth.objects)
            if record.result is not None and not record.result.success:
                out.failed.append(record.step)
            if record.plan is not None and record.plan.replanned:
                out.replanned.append(record.step)
            if record.grid is not None:
                out.grid = record.grid
        return out


def _require_matplotlib() -> Any:
    try:
        import matplotlib
    except ImportError as exc:
        raise ReplayError(f"ogamus plot needs matplotlib ({exc}); pip install matplotlib") from exc
    return matplotlib


def grid_image(grid: GridSnapshot) -> NDArray[np.float64]:
    """RGB image of the grid (row 0 = lowest y): unknown light grey, free white, occupied dark."""
    cells = grid.cells.astype(np.float64)
    occupancy = np.clip(cells, 0.0, 100.0) / 100.0
    shade = 1.0 - 0.78 * occupancy
    image = np.repeat(shade[..., None], 3, axis=-1)
    image[grid.cells < 0] = (0.87, 0.87, 0.89)
    return image


def _rgb(cls: str) -> tuple[float, float, float]:
    r, g, b = class_colour(cls)
    return r / 255.0, g / 255.0, b / 255.0


def select_atoms(beliefs: list[Belief], relevant: set[str], limit: int = MAX_ROWS) -> tuple[list[Atom], int]:
    """Atoms over objects of the ``relevant`` classes, and how many were left out. Evaluated predicates
    (those ground truth has) come before derived ones, then the most often believed, then the most often
    predicted."""
    in_state: Counter[Atom] = Counter()
    present: Counter[Atom] = Counter()
    for belief in beliefs:
        classes = {o.id: o.cls for o in belief.objects}
        for atom in atoms_of(belief):
            if goal_relevant(atom, classes, relevant):
                present[atom] += 1
                in_state[atom] += atom in belief.state
    ranked = sorted(present, key=lambda a: (a.predicate not in EVALUATED_PREDICATES, -in_state[a], -present[a], a))
    chosen = ranked[:limit]
    return sorted(chosen, key=lambda a: (a.predicate not in EVALUATED_PREDICATES, a)), max(0, len(ranked) - limit)


def plot_episode(recording: str | Path, out: str | Path, size: tuple[int, int] = DEFAULT_SIZE) -> Path:
    """Draw ``recording`` into the PNG ``out`` of exactly ``size`` pixels (width, height); returns ``out``."""
    _require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    width, height = size
    if width < 400 or height < 300:
        raise ReplayError(f"plot size must be at least 400x300 pixels, got {width}x{height}")
    reader = EpisodeReader(recording)
    info = reader.info
    data = EpisodeSummary.read(reader)
    if not data.steps:
        raise ReplayError(f"{reader.path}: the recording has no steps to plot")
    classes = {o.cls for b in data.beliefs for o in b.objects}
    classes |= {o.type for objs in data.truth_objects if objs for o in objs}
    relevant = goal_classes(info.spec.goal, classes)
    min_sightings = int(info.config.get("min_sightings", 2))

    figure = Figure(figsize=(width / DPI, height / DPI), dpi=DPI)
    FigureCanvasAgg(figure)
    grid_spec = figure.add_gridspec(2, 2, width_ratios=[1.0, 1.25], height_ratios=[1, 14], left=0.05, right=0.985,
                                    top=0.84, bottom=0.07, wspace=0.32, hspace=0.06)
    map_axes = figure.add_subplot(grid_spec[:, 0])
    events_axes = figure.add_subplot(grid_spec[0, 1])
    strip_axes = figure.add_subplot(grid_spec[1, 1], sharex=events_axes)
    _title(figure, reader, data)
    _draw_map(map_axes, data, min_sightings)
    _draw_strip(strip_axes, events_axes, data, relevant, min_sightings, info.spec.goal)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=DPI, format="png")
    return out


def _title(figure: Any, reader: EpisodeReader, data: EpisodeSummary) -> None:
    info = reader.info
    spec, config = info.spec, info.config
    result = reader.result
    outcome = ("no result recorded" if result is None else
               f"{'SUCCESS' if result.success else 'failure'} ({result.reason}), SPL {result.spl:.2f}")
    figure.suptitle(f"{spec.episode} · {spec.task} · goal {spec.goal}", fontsize=13, fontweight="bold", x=0.02,
                    ha="left", y=0.975)
    figure.text(0.02, 0.925, f"{reader.path.name} · scene {spec.scene.layout} seed {spec.scene.seed} · "
                f"detector {config.get('detector')} · predictor {config.get('predictor')} · "
                f"{len(data.steps)} steps · {outcome}", fontsize=10, ha="left", color="0.25")


def _draw_map(ax: Any, data: EpisodeSummary, min_sightings: int) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    points: list[tuple[float, float]] = []
    if data.grid is not None:
        g = data.grid
        rows, cols = g.cells.shape
        extent = (g.origin_x, g.origin_x + cols * g.resolution, g.origin_y, g.origin_y + rows * g.resolution)
        ax.imshow(grid_image(g), extent=extent, origin="lower", interpolation="nearest", zorder=0)
        known_rows, known_cols = np.nonzero(g.cells >= 0)
        if len(known_rows):  # frame what the agent mapped, not the whole (mostly unknown) grid
            points += [(g.origin_x + known_cols.min() * g.resolution, g.origin_y + known_rows.min() * g.resolution),
                       (g.origin_x + (known_cols.max() + 1) * g.resolution,
                        g.origin_y + (known_rows.max() + 1) * g.resolution)]
    xs = [p.x for p in data.poses]
    ys = [p.y for p in data.poses]
    points += list(zip(xs, ys, strict=True))
    ax.plot(xs, ys, "-", color=(0.16, 0.47, 1.0), lw=2.0, zorder=3)
    ax.plot(xs[0], ys[0], marker="o", ms=10, color="limegreen", mec="black", zorder=9)
    end = data.poses[-1]
    ax.plot(end.x, end.y, marker="*", ms=16, color="red", mec="black", zorder=9)
    ax.annotate("", xy=(end.x + 0.35 * math.cos(math.radians(end.yaw)), end.y + 0.35 * math.sin(math.radians(end.yaw))),
                xytext=(end.x, end.y), arrowprops={"arrowstyle": "->", "color": "red", "lw": 1.5}, zorder=9)

    truth = next((t for t in reversed(data.truth_objects) if t), None)
    belief = data.beliefs[-1]
    if truth:
        for gt in truth:
            colour = _rgb(gt.type)
            ax.add_patch(Rectangle((gt.aabb_min[0], gt.aabb_min[1]), gt.aabb_max[0] - gt.aabb_min[0],
                                   gt.aabb_max[1] - gt.aabb_min[1], fill=False, ls="--", lw=0.9, ec=colour, zorder=2))
            ax.plot(gt.position[0], gt.position[1], marker="x", ms=8, mew=2.0, color=colour, zorder=4)
            points.append((gt.position[0], gt.position[1]))
        confirmed = [o for o in belief.objects if o.sightings >= min_sightings]
        by_gt = {gt.id: gt for gt in truth}
        for oid, gid in match_objects(confirmed, truth).items():
            believed, true = belief.object(oid), by_gt[gid]
            ax.plot([believed.position[0], true.position[0]], [believed.position[1], true.position[1]], "-",
                    color="0.35", lw=0.8, zorder=4)
    for o in belief.objects:
        strong = o.sightings >= min_sightings
        ax.plot(o.position[0], o.position[1], marker="o", ms=8 if strong else 5, color=_rgb(o.cls),
                mec="black" if strong else "none", alpha=1.0 if strong else 0.55, zorder=6)
        if strong:
            ax.annotate(o.id, (o.position[0], o.position[1]), xytext=(4, 4), textcoords="offset points", fontsize=7,
                        zorder=7, bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.7})
        points.append((o.position[0], o.position[1]))

    arr = np.array(points)
    lo, hi = arr.min(axis=0) - 0.4, arr.max(axis=0) + 0.4
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, map frame)")
    ax.set_ylabel("y (m)")
    ax.grid(True, color="0.8", lw=0.4, zorder=1)
    handles = [
        Line2D([], [], color=(0.16, 0.47, 1.0), lw=2, label="trajectory"),
        Line2D([], [], marker="o", ls="", color="limegreen", mec="black", label="start"),
        Line2D([], [], marker="*", ls="", ms=12, color="red", mec="black", label="end (arrow: heading)"),
        Line2D([], [], marker="o", ls="", color="0.5", mec="black", label=f"believed (>= {min_sightings} sightings)"),
        Line2D([], [], marker="o", ls="", ms=5, color="0.5", alpha=0.55, label="believed, unconfirmed"),
        Line2D([], [], marker="x", ls="", mew=2, color="0.5", label="ground truth (dashed: footprint)"),
        Line2D([], [], color="0.35", lw=0.8, label="belief ↔ truth match"),
    ]
    legend = ax.legend(handles=handles, loc="lower left", bbox_to_anchor=(0.0, 1.01), ncol=4, fontsize=7.5,
                       frameon=False, handlelength=1.5, columnspacing=1.0, borderaxespad=0.0,
                       title=f"top-down map at step {data.steps[-1]}", title_fontsize=11, alignment="left")
    ax.add_artist(legend)
    shown = sorted({o.cls for o in belief.objects if o.sightings >= min_sightings}
                   | ({o.type for o in truth} if truth else set()))
    class_handles = [Line2D([], [], marker="s", ls="", ms=8, color=_rgb(c), label=c) for c in shown[:MAX_CLASSES]]
    if class_handles:
        ax.legend(handles=class_handles, loc="upper center", bbox_to_anchor=(0.5, -0.09), fontsize=7.5,
                  ncol=min(6, len(class_handles)), frameon=False, title="colour = class", title_fontsize=8)


def _draw_strip(ax: Any, events: Any, data: EpisodeSummary, relevant: set[str], min_sightings: int,
                goal: str) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    steps = data.steps
    first, last = steps[0], steps[-1]
    events.set_xlim(first - 0.5, last + 0.5)
    events.set_ylim(0, 2)
    events.set_yticks([0.5, 1.5], ["replanned", "action failed"], fontsize=7.5)
    events.tick_params(axis="x", labelbottom=False)
    events.vlines(data.replanned, 0.1, 0.9, color="0.45", lw=1.2)
    events.vlines(data.failed, 1.1, 1.9, color="crimson", lw=1.6)
    events.set_title("goal-relevant atoms over time", fontsize=11)

    atoms, left_out = select_atoms(data.beliefs, relevant)
    if not atoms:  # nothing of the goal's classes was seen: show what the belief held most instead
        everything = {o.cls for b in data.beliefs for o in b.objects}
        atoms, left_out = select_atoms(data.beliefs, everything, limit=MAX_ROWS // 2)
        events.set_title(f"no atom over the goal's classes ({', '.join(sorted(relevant)) or '-'}) was believed: "
                         f"the most believed atoms over time", fontsize=10)
    if not atoms:
        ax.text(0.5, 0.5, "the belief holds no atoms over objects", ha="center", va="center", transform=ax.transAxes,
                fontsize=11, color="0.3")
        ax.set_yticks([])
        ax.set_xlabel("step")
        return
    row = {a: i for i, a in enumerate(atoms)}
    image = np.ones((len(atoms), len(steps), 3))
    truth_x: list[int] = []
    truth_y: list[int] = []
    false_x: list[int] = []
    false_y: list[int] = []
    for column, (step, belief) in enumerate(zip(steps, data.beliefs, strict=True)):
        p = belief.probability()
        for atom in atoms:
            i = row[atom]
            if atom in belief.state:
                image[i, column] = STATE_COLOUR
            elif atom in p:
                strength = 0.15 + 0.55 * p[atom]
                image[i, column] = 1.0 - strength * (1.0 - np.array(PREDICTED_COLOUR))
        truth_atoms, truth_objects = data.truth_atoms[column], data.truth_objects[column]
        if truth_atoms is None or truth_objects is None:
            continue
        matching = match_objects([o for o in belief.objects if o.sightings >= min_sightings], truth_objects)
        for atom in atoms:
            if atom.predicate not in EVALUATED_PREDICATES or not atom.args or \
                    not all(a in matching for a in atom.args):
                continue  # ground truth has no opinion, or the objects match no GT object
            holds = Atom(atom.predicate, tuple(matching[a] for a in atom.args)) in truth_atoms
            (truth_x if holds else false_x).append(step)
            (truth_y if holds else false_y).append(row[atom])
    ax.imshow(image, aspect="auto", interpolation="nearest", origin="upper",
              extent=(first - 0.5, last + 0.5, len(atoms) - 0.5, -0.5))
    ax.set_ylim(max(len(atoms), MIN_ROWS) - 0.5, -0.5)
    size = 2.5 if len(steps) > 120 else 3.5
    if truth_x:
        ax.plot(truth_x, truth_y, "o", ms=size, color="black", ls="")
    if false_x:
        ax.plot(false_x, false_y, "o", ms=size, mfc="none", mec="crimson", mew=0.9, ls="")
    for i in range(1, len(atoms)):
        ax.axhline(i - 0.5, color="white", lw=0.6)
    ax.set_yticks(range(len(atoms)), [str(a) for a in atoms], fontsize=8 if len(atoms) <= 24 else 6)
    ax.set_xlabel("step")
    handles = [Patch(color=STATE_COLOUR, label="in the believed state"),
               Patch(color=tuple(1.0 - 0.6 * (1.0 - np.array(PREDICTED_COLOUR))), label="predicted, below threshold"),
               Line2D([], [], marker="o", ls="", color="black", ms=4, label="true in ground truth"),
               Line2D([], [], marker="o", ls="", mfc="none", mec="crimson", ms=4, label="false in ground truth"),
               Patch(color="none", label="no dot: objects not matched to GT")]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=5, fontsize=7.5, frameon=False,
              handlelength=1.2, columnspacing=1.0)
    if left_out:
        ax.set_ylabel(f"{len(atoms)} atoms shown, {left_out} more not", fontsize=8, color="0.35")

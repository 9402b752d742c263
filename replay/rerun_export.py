"""An episode in Rerun, live or from its recording: one implementation, ``EpisodeLogger``.

``RerunObserver`` is an ``ogamus.core.Observer``: ``on_step`` logs the step it is given. The live run
(``ogamus run|eval|branch --rerun``) hands it the agent's own step records as they happen; the export
(``to_rerun`` / ``export_rrd``, used by ``ogamus view`` and the demo) feeds it the same records read back
from the MCAP file. Everything goes through the ``RecordingStream`` the observer was given or made (never
the global ``rr.log``). What changes at every step is sent as columns (``ColumnLog``, ``send_columns``): after
each step live, every ``EXPORT_FLUSH_STEPS`` steps in an export; the stored cells are the same. Entity tree
(``world`` is the map frame, z up, metres)::

    /                              AnnotationContext (static): one id, label and colour per class
    world                          ViewCoordinates.RIGHT_HAND_Z_UP (static)
    world/camera                   Transform3D (camera -> map) + Pinhole, OpenCV axes (x right, y down, z fwd)
    world/camera/rgb               the JPEG frame as recorded
    world/camera/depth             DepthImage(meter=1.0)
    world/view                     the current frame back-projected: coloured Points3D (every 4th pixel)
    world/camera/segmentation      ground-truth instance mask as a SegmentationImage of class ids
    world/camera/detections/<b>    Boxes2D with class ids (labels on goal classes and large boxes only)
    world/<b>/objects              belief objects: Points3D by class id, labelled when seen now or relevant
    world/<b>/extents              their estimated Boxes3D
    world/ground_truth/objects     GT boxes (grey)
    world/trajectory               LineStrips3D of the camera positions on the floor
    world/map                      GridMap of the occupancy grid, cropped to the known cells
    world/nav/path                 the navigator's current A* path (on the floor); cleared when it has none
    world/nav/goal                 its goal region (a ring) and centre, labelled with purpose and target
    world/nav/blocked              cells failed moves marked (accumulating)
    world/reconstruction           Mesh3D fused from the RGB-D frames (``view --reconstruct``, static)
    legend                         Points2D: one labelled dot per class seen so far
    state/mode, state/plan,        StateChange: exploring / approaching / acting / looking; plan status;
    state/holding, state/diagnosis what the agent holds; the diagnosed cause at its step
    belief/<b>                     TextDocument (markdown): objects and atoms of the step
    plan, episode                  TextDocument: the current plan; the episode (and its result at the end)
    log/actions, log/plan,         TextLog: every action and its result; every replan; the diagnosis
    log/diagnosis
    atoms/<b>/<predicate>/<args>   Scalars: probability of each goal-relevant atom
    atoms/truth/<predicate>/<args> Scalars: the same atom in the ground truth, 0 or 1 (a thin line)

``<b>`` is ``logged`` (the recording's ``/belief``) or ``replayed`` (a replay's, beside it). Timelines:
``step`` (sequence) and ``sim_time`` (simulation time). The blueprint is sent at the first step, framed on
the building (ground-truth objects, else the known map) with the eye above and behind the agent's start.

Rerun is imported inside the functions: importing this module costs nothing.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from ogamus.belief.scoring import EVALUATED_PREDICATES, match_objects
from ogamus.core import (
    ActionKind,
    Atom,
    Belief,
    Detection,
    EpisodeInfo,
    EpisodeResult,
    GridSnapshot,
    GroundTruth,
    GTObject,
    ObjectBelief,
    StepRecord,
)
from ogamus.core.classes import CLASSES
from ogamus.core.types import NavigationRecord
from recorder import topics as T
from recorder.reader import EpisodeReader
from replay.errors import ReplayError
from replay.style import class_colour, class_id, goal_classes

if TYPE_CHECKING:
    import rerun as rr
    import rerun.blueprint as rrb

    from replay.diagnose import EpisodeDiagnosis
    from replay.reconstruct import Reconstruction

log = logging.getLogger(__name__)

APP_ID = "ogamus"
LOGGED, REPLAYED, TRUTH = "logged", "replayed", "truth"
MAX_GOAL_SERIES = 40  # time series per belief: the first goal-relevant atoms to appear
MAX_TABLE_ATOMS = 150  # rows of the belief table (goal-relevant first)
GT_COLOUR = (160, 160, 160)
TRAJECTORY_COLOUR = (40, 120, 255)
PATH_COLOUR = (255, 140, 0)
GOAL_COLOUR = (255, 60, 200)
BLOCKED_COLOUR = (230, 30, 30)
FLOOR_Z = 0.01  # the trajectory is drawn just above the map
PATH_Z = 0.03  # the navigator's path just above the trajectory
MAP_MARGIN_M = 1.0  # the map is cropped to its known cells and this much around them
FRAME_MARGIN_M = 1.5  # the 3-D view opens on the building and this much around it (walls beyond the furniture)
LEGEND_ROWS = 12
LEGEND_COLUMN = 4.5  # legend units between its columns
MAX_CAMERA_LABELS = 3  # labels in the camera view besides the goal classes': the largest boxes, one per class
LABEL_MIN_AREA = 0.04  # a detection box may be labelled when it covers this share of the frame (goal classes always)
SEGMENTATION_OPACITY = 0.35
VIEW_STRIDE = 4  # the current frame in the 3-D view: every 4th pixel (3,136 coloured points at 224 x 224)
EXPORT_FLUSH_STEPS = 64  # an export sends its columns every 64 steps: few SDK calls, the frames held bounded
SERIES_REFRESH = 10  # steps: a goal atom's value is logged again after this many steps without a change
SERIES_COLOURS = ((66, 133, 244), (234, 67, 53), (251, 188, 5), (52, 168, 83), (171, 71, 188), (0, 172, 193),
                  (255, 112, 67), (158, 157, 36), (92, 107, 192), (240, 98, 146))  # an atom and its truth: one colour
MANIPULATIONS = frozenset({ActionKind.PICK_UP, ActionKind.PUT, ActionKind.OPEN, ActionKind.CLOSE})
MODES: dict[str, tuple[int, int, int]] = {"exploring": (66, 133, 244), "approaching": (251, 188, 5),
                                          "acting": (52, 168, 83), "looking": (154, 160, 166),
                                          "stopping": (234, 67, 53)}
PLAN_STATES: dict[str, tuple[int, int, int]] = {"solved": (52, 168, 83), "exploring": (66, 133, 244),
                                                "none": (154, 160, 166), "unsolvable": (234, 67, 53),
                                                "timeout": (255, 109, 0), "error": (180, 0, 0)}


def require_rerun() -> Any:
    try:
        import rerun
    except ImportError as exc:  # named, with the fix
        raise ReplayError(f"the Rerun viewer SDK is not installed ({exc}); pip install 'rerun-sdk==0.41.*'") from exc
    return rerun


# --------------------------------------------------------------------------- blueprint


@dataclass(frozen=True)
class Framing:
    """Where the 3-D view's eye opens: looking at ``target`` from ``eye`` (map frame, metres)."""

    eye: tuple[float, float, float]
    target: tuple[float, float, float]

    @staticmethod
    def around(extent: tuple[float, float, float, float], agent: tuple[float, float, float]) -> Framing:
        """The whole ``extent`` (x0, y0, x1, y1) in view, the eye high above the agent's side of it."""
        x0, y0, x1, y1 = extent
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        span = max(x1 - x0, y1 - y0, 3.0) + 2 * FRAME_MARGIN_M
        dx, dy = agent[0] - cx, agent[1] - cy
        norm = math.hypot(dx, dy)
        ux, uy = (dx / norm, dy / norm) if norm > 0.3 else (0.0, -1.0)  # from the agent's side (south if central)
        return Framing(eye=(cx + ux * 0.5 * span, cy + uy * 0.5 * span, 0.95 * span), target=(cx, cy, 0.0))


def episode_blueprint(compare: bool = False, framing: Framing | None = None) -> rrb.Blueprint:
    """The layout: 3-D scene, goal atoms and state timeline on the left; camera, depth, legend, belief, plan
    and log on the right. With ``compare``, the logged and re-analysed beliefs side by side."""
    import rerun.blueprint as rrb

    eye = None if framing is None else rrb.EyeControls3D(position=framing.eye, look_target=framing.target,
                                                         eye_up=(0.0, 0.0, 1.0), kind=rrb.Eye3DKind.Orbital)

    def scene(which: str, name: str) -> rrb.Spatial3DView:
        other = REPLAYED if which == LOGGED else LOGGED
        return rrb.Spatial3DView(origin="world", name=name, eye_controls=eye, line_grid=rrb.LineGrid3D(visible=False),
                                 contents=["world/**", f"- world/{other}/**", f"- world/camera/detections/{other}",
                                           "- world/camera/segmentation", "- world/camera/depth"])

    def camera(which: str, name: str) -> rrb.Spatial2DView:
        return rrb.Spatial2DView(origin="world/camera", name=name,
                                 contents=["$origin/rgb", "$origin/segmentation", f"$origin/detections/{which}"])

    if compare:
        scenes: rrb.Container | rrb.View = rrb.Horizontal(scene(LOGGED, "scene: logged belief"),
                                                          scene(REPLAYED, "scene: re-analysed belief"))
        cameras: rrb.Container | rrb.View = rrb.Horizontal(camera(LOGGED, "camera: logged detections"),
                                                           camera(REPLAYED, "camera: re-analysed detections"))
        tables: rrb.Container | rrb.View = rrb.Horizontal(
            rrb.TextDocumentView(origin=f"belief/{LOGGED}", name="logged belief"),
            rrb.TextDocumentView(origin=f"belief/{REPLAYED}", name="re-analysed belief"))
    else:
        scenes = scene(LOGGED, "scene (map frame)")
        cameras = camera(LOGGED, "camera: detections over the true classes")
        tables = rrb.TextDocumentView(origin=f"belief/{LOGGED}", name="belief")
    depth = rrb.Spatial2DView(origin="world/camera", name="depth (m)", contents=["$origin/depth"])
    legend = rrb.Spatial2DView(origin="legend", name="classes (goal first)", visual_bounds=rrb.VisualBounds2D(
        x_range=[-0.6, 3 * LEGEND_COLUMN - 0.6], y_range=[-0.8, LEGEND_ROWS - 0.2]))
    atoms = rrb.TimeSeriesView(origin="atoms", name="goal atoms: belief p (thick), ground truth (thin)",
                               axis_y=rrb.ScalarAxis(range=(-0.05, 1.05)))
    states = rrb.StateTimelineView(origin="state", name="agent state")
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(scenes, rrb.Horizontal(atoms, legend, column_shares=[3, 2]), states, row_shares=[5, 2, 1.5]),
            rrb.Vertical(
                rrb.Horizontal(cameras, depth, column_shares=[2 if compare else 3, 2]),
                rrb.Tabs(tables, rrb.TextDocumentView(origin="plan", name="plan"),
                         rrb.TextDocumentView(origin="episode", name="episode")),
                rrb.TextLogView(origin="log", name="actions, plans, diagnosis"),
                row_shares=[2, 3, 1],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


# --------------------------------------------------------------------------- markdown


def _fmt(v: Iterable[float]) -> str:
    return ", ".join(f"{x:.2f}" for x in v)


def goal_objects(belief: Belief, relevant: set[str]) -> set[str]:
    """The ids of the belief's objects of a goal class: an atom over one of them is goal-relevant
    (``goal_relevant``), tested as a set intersection."""
    return {o.id for o in belief.objects if o.cls in relevant}


def belief_markdown(belief: Belief, title: str, relevant: set[str]) -> str:
    goal_ids = goal_objects(belief, relevant)
    lines = [f"### {title} — step {belief.step}", "",
             f"holding **{belief.holding or '-'}** · {len(belief.objects)} objects · "
             f"{len(belief.probabilities)} atoms with p · {len(belief.state)} in the state", ""]
    if belief.objects:
        lines += ["| object | class | position (m) | sightings | seen now |", "|---|---|---|---:|:-:|"]
        for o in sorted(belief.objects, key=lambda o: (o.cls not in relevant, o.id)):
            name = f"**{o.id}**" if o.cls in relevant else o.id
            lines.append(f"| {name} | {o.cls} | {_fmt(o.position)} | {o.sightings} | {'✓' if o.seen_now else ''} |")
        lines.append("")
    rows = sorted(belief.probabilities, key=lambda ap: (goal_ids.isdisjoint(ap[0].args), ap[0].order()))
    if rows:
        lines += ["| atom | p | in state |", "|---|---:|:-:|"]
        for atom, p in rows[:MAX_TABLE_ATOMS]:
            name = str(atom) if goal_ids.isdisjoint(atom.args) else f"**{atom}**"
            lines.append(f"| {name} | {p:.3f} | {'✓' if atom in belief.state else ''} |")
        if len(rows) > MAX_TABLE_ATOMS:
            lines.append(f"| … {len(rows) - MAX_TABLE_ATOMS} more | | |")
        lines.append("")
    others = sorted(str(a) for a in belief.state - {a for a, _ in belief.probabilities})
    if others:
        lines.append("state without a probability (tracked, derived, action effects): " + " ".join(others))
    return "\n".join(lines)


def _plan_markdown(record: StepRecord) -> str:
    plan = record.plan
    if plan is None:
        return f"### Plan — step {record.step}\n\n(no plan recorded)"
    lines = [f"### Plan — step {record.step}", "", f"status **{plan.status}** · planner calls {plan.planner_calls}"
             + (" · replanned now" if plan.replanned else ""), ""]
    if plan.subgoal:
        lines.append(f"current: `{plan.subgoal}`")
    if plan.message:
        lines.append(f"\n> {plan.message}")
    nav = record.navigation
    if nav is not None and nav.goal is not None:
        target = f" `{nav.target_id}`" if nav.target_id else ""
        lines.append(f"\nnavigating: **{nav.purpose}**{target}, goal ({nav.goal[0]:.2f}, {nav.goal[1]:.2f}) "
                     f"r {nav.goal[2]:.2f} m, path of {len(nav.path)} points")
    lines.append("")
    lines += [f"{i + 1}. `{a}`" for i, a in enumerate(plan.actions)] or ["(empty)"]
    return "\n".join(lines)


def episode_markdown(info: EpisodeInfo, result: EpisodeResult | None = None, notes: Sequence[str] = ()) -> str:
    spec = info.spec
    config = info.config
    lines = [f"## Episode {spec.episode}", "", f"- task **{spec.task}**, domain `{spec.domain}`",
             f"- goal `{spec.goal}`", f"- scene {spec.scene.layout} (seed {spec.scene.seed})",
             f"- detector `{config.get('detector')}`, predictor `{config.get('predictor')}`",
             f"- simulator {info.simulator}, code {info.code_version}"]
    lines += [f"- {note}" for note in notes]
    if result is not None:
        lines.append(f"- result: success **{result.success}**, {result.steps} steps, reason {result.reason!r}, "
                     f"SPL {result.spl:.3f}")
    return "\n".join(lines)


def atom_entity(which: str, atom: Atom) -> list[object]:
    return ["atoms", which, atom.predicate, *atom.args]


def mode_of(record: StepRecord) -> str:
    """What the agent is doing at the step: acting (a manipulation), stopping, exploring (a frontier, or no
    plan), approaching (an object or a viewpoint), or looking (turning in place)."""
    action = record.action
    if action is not None and action.kind in MANIPULATIONS:
        return "acting"
    if action is not None and action.kind is ActionKind.STOP:
        return "stopping"
    nav = record.navigation
    if nav is not None and nav.purpose == "frontier":
        return "exploring"
    if nav is not None and nav.purpose in ("object", "viewpoint"):
        return "approaching"
    if record.plan is not None and record.plan.status == "exploring":
        return "exploring"
    return "looking"


def known_extent(grid: GridSnapshot) -> tuple[int, int, int, int] | None:
    """(row0, col0, row1, col1) of the grid's known cells, exclusive ends; None when nothing is known."""
    rows = np.flatnonzero((grid.cells >= 0).any(axis=1))
    cols = np.flatnonzero((grid.cells >= 0).any(axis=0))
    if not rows.size:
        return None
    return int(rows[0]), int(cols[0]), int(rows[-1]) + 1, int(cols[-1]) + 1


def crop_grid(grid: GridSnapshot, margin_m: float = MAP_MARGIN_M) -> GridSnapshot:
    """The grid cut down to its known cells and ``margin_m`` around them (the whole grid is mostly unknown)."""
    box = known_extent(grid)
    if box is None:
        return grid
    pad = max(0, round(margin_m / grid.resolution))
    rows, cols = grid.cells.shape
    r0, c0 = max(0, box[0] - pad), max(0, box[1] - pad)
    r1, c1 = min(rows, box[2] + pad), min(cols, box[3] + pad)
    return GridSnapshot(grid.origin_x + c0 * grid.resolution, grid.origin_y + r0 * grid.resolution, grid.resolution,
                        np.ascontiguousarray(grid.cells[r0:r1, c0:c1]))


def _building_extent(record: StepRecord) -> tuple[float, float, float, float]:
    """x0, y0, x1, y1 of the true objects (the house), else of the known map, always with the agent inside."""
    pose = record.observation.pose
    xs, ys = [pose.x], [pose.y]
    truth = record.observation.ground_truth
    if truth is not None and truth.objects:
        for o in truth.objects:
            xs += [o.aabb_min[0], o.aabb_max[0]]
            ys += [o.aabb_min[1], o.aabb_max[1]]
    elif record.grid is not None and (box := known_extent(record.grid)) is not None:
        g = record.grid
        xs += [g.origin_x + box[1] * g.resolution, g.origin_x + box[3] * g.resolution]
        ys += [g.origin_y + box[0] * g.resolution, g.origin_y + box[2] * g.resolution]
    else:
        xs += [pose.x - 3.0, pose.x + 3.0]
        ys += [pose.y - 3.0, pose.y + 3.0]
    return min(xs), min(ys), max(xs), max(ys)


def _ring(x: float, y: float, radius: float, z: float, n: int = 48) -> list[tuple[float, float, float]]:
    return [(x + radius * math.cos(2 * math.pi * i / n), y + radius * math.sin(2 * math.pi * i / n), z)
            for i in range(n + 1)]


# --------------------------------------------------------------------------- columns


class _Field:
    """One component's values over the rows of a ``ColumnLog`` entry, and how many each row has."""

    __slots__ = ("arrays", "lengths", "values")

    def __init__(self) -> None:
        self.values: list[Any] = []
        self.arrays: list[np.ndarray[Any, Any]] = []
        self.lengths: list[int] = []

    def add(self, value: Sequence[Any] | np.ndarray[Any, Any]) -> None:
        if isinstance(value, np.ndarray):
            self.arrays.append(value)
        else:
            self.values.extend(value)
        self.lengths.append(len(value))

    def batch(self) -> Any:
        if self.arrays and self.values:
            raise ValueError("a column's rows are all arrays or all sequences")
        return np.concatenate(self.arrays) if self.arrays else self.values


class _Rows:
    __slots__ = ("fields", "steps", "times")

    def __init__(self, names: Iterable[str]) -> None:
        self.steps: list[int] = []
        self.times: list[float] = []
        self.fields = {name: _Field() for name in names}


class ColumnLog:
    """What ``EpisodeLogger`` logs at every step, held as columns and sent with ``send_columns``: one call per
    entity and archetype for many steps. One ``rec.log`` a step and entity (building the archetype through its
    constructor, converting it to Arrow, handing a row to the batcher) cost more than everything else an export
    does.

    ``at(step, time)`` sets the stream's time, where the next rows go; ``add(entity, archetype, **fields)`` takes
    one row there: each field a batch (a sequence or an array, a single value in a list of one), converted
    by ``archetype.from_fields`` as ``archetype(...)`` would convert it; every row of an entity and archetype has the
    same fields. ``flush`` sends the rows at the steps they were added; rows of the current step alone (the live
    viewer's flush after every step) go as one ``rec.log`` each, which costs less than a ``send_columns``."""

    def __init__(self, rr: Any, rec: rr.RecordingStream) -> None:
        self.rr = rr
        self.rec = rec
        self.pending: dict[tuple[str, Any], _Rows] = {}
        self.step = 0
        self.time = 0.0
        self.steps = 0  # steps since the last flush

    def at(self, step: int, time: float) -> None:
        self.rec.set_time("step", sequence=step)
        self.rec.set_time("sim_time", duration=time)
        self.step, self.time = step, time
        self.steps += 1

    def add(self, entity: str, archetype: Any, **fields: Sequence[Any] | np.ndarray[Any, Any]) -> None:
        rows = self.pending.get((entity, archetype))
        if rows is None:
            rows = self.pending[(entity, archetype)] = _Rows(fields)
        elif rows.fields.keys() != fields.keys():
            raise ValueError(f"{entity}: every row of a {archetype.__name__} column has the same fields")
        rows.steps.append(self.step)
        rows.times.append(self.time)
        for name, value in fields.items():
            rows.fields[name].add(value)

    def flush(self) -> None:
        rr, rec = self.rr, self.rec
        for (entity, archetype), rows in self.pending.items():
            # from_fields converts each field once, as the archetype's constructor would (archetype.columns would
            # convert it again for a default partition); each component batch is then cut into its rows
            converted = archetype.from_fields(**{name: field.batch() for name, field in rows.fields.items()})
            if rows.steps == [self.step] and rows.times == [self.time]:
                rec.log(entity, converted)  # the stream's time is this row's
                continue
            columns = []
            for batch in converted.as_component_batches():
                descriptor = batch.component_descriptor()  # "Points3D:positions": the field after the colon
                lengths = rows.fields[descriptor.component.rsplit(":", 1)[-1]].lengths
                columns.append(rr.ComponentColumn(descriptor, batch, lengths=lengths))
            rec.send_columns(entity, indexes=[rr.TimeColumn("step", sequence=rows.steps),
                                              rr.TimeColumn("sim_time", duration=rows.times)], columns=columns)
        self.pending.clear()
        self.steps = 0


# --------------------------------------------------------------------------- one episode


class EpisodeLogger:
    """Logs one episode to one ``RecordingStream``: ``start`` once, ``step`` per step (with a replay's step
    beside it in compare mode), ``end`` with the result; ``diagnosis`` and ``reconstruction`` add what only a
    finished recording has."""

    def __init__(self, rec: rr.RecordingStream, info: EpisodeInfo, *, compare: bool = False,
                 notes: Sequence[str] = (), blueprint: bool = True, flush_every: int = 1) -> None:
        import rerun as rr

        self.rr = rr
        self.rec = rec
        self.columns = ColumnLog(rr, rec)
        self.flush_every = max(1, flush_every)  # steps between sends: 1 live (the viewer follows), more in an export
        self.info = info
        self.compare = compare
        self.notes = list(notes)
        self.send_blueprint = blueprint
        self.min_sightings = int(info.config.get("min_sightings", 2))
        self.trajectory: list[tuple[float, float, float]] = []
        self.blocked: list[tuple[float, float]] = []
        self.intrinsics: Any = None
        self.truth_key: Any = None
        self.plan: Any = None
        self.path_shown = False
        self.states: dict[str, str | None] = {}
        self.classes: set[str] = set()  # perceived so far (the legend)
        self.true_classes: set[str] = set()  # in the ground truth so far
        self.unknown_classes: set[str] = set()  # outside CLASSES: added to the annotation context
        self.relevant: set[str] = set()
        self.series: dict[str, list[Atom]] = {LOGGED: [], REPLAYED: []}
        self.series_style: set[tuple[str, Atom]] = set()
        self.series_values: dict[tuple[str, Atom], tuple[float, int]] = {}  # last value logged and its step
        self.series_paths: dict[tuple[str, Atom], str] = {}
        self.present: dict[str, set[Atom]] = {LOGGED: set(), REPLAYED: set()}
        self.framed = False
        self.last_step = 0

    # ------------------------------------------------------------------ static
    def start(self) -> None:
        rr, rec = self.rr, self.rec
        rec.set_log_time_enabled(False)  # wall-clock time means nothing in an export; step and sim_time do
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._annotation_context()
        rec.log("episode", rr.TextDocument(episode_markdown(self.info, None, self.notes),
                                           media_type=rr.MediaType.MARKDOWN), static=True)
        rec.log("state/mode", rr.StateConfiguration(values=list(MODES), colors=list(MODES.values())), static=True)
        rec.log("state/plan", rr.StateConfiguration(values=list(PLAN_STATES), colors=list(PLAN_STATES.values())),
                static=True)

    def _annotation_context(self) -> None:
        rr = self.rr
        names = [*CLASSES, *sorted(self.unknown_classes)]
        self.rec.log("/", rr.AnnotationContext([rr.AnnotationInfo(id=class_id(c), label=c, color=class_colour(c))
                                                for c in names]), static=True)

    def _see_classes(self, perceived: Iterable[str], true: Iterable[str]) -> None:
        """Perceived classes go into the legend (goal classes first); every class counts for goal relevance."""
        perceived, true = set(perceived), set(true)
        new = (perceived | true) - self.classes - self.true_classes
        if not new and perceived <= self.classes:
            return
        unknown = {c for c in new if c not in CLASSES}
        if unknown:
            self.unknown_classes |= unknown
            self._annotation_context()
        self.true_classes |= true
        self.relevant = goal_classes(self.info.spec.goal, self.classes | self.true_classes | perceived)
        if perceived <= self.classes:
            return
        self.classes |= perceived
        shown = sorted(self.classes, key=lambda c: (c not in self.relevant, c))
        self.rec.log("legend", self.rr.Points2D(
            [(LEGEND_COLUMN * (i // LEGEND_ROWS), float(i % LEGEND_ROWS)) for i in range(len(shown))],
            class_ids=[class_id(c) for c in shown], labels=[f"{c} (goal)" if c in self.relevant else c for c in shown],
            radii=0.3, show_labels=True), static=True)

    # ------------------------------------------------------------------ per step
    def step(self, record: StepRecord, other: StepRecord | None = None) -> None:
        rec = self.rec
        self.columns.at(record.step, record.time)
        self.last_step = record.step
        truth = record.observation.ground_truth
        self._see_classes([o.cls for o in record.belief.objects] + [d.cls for d in record.detections]
                          + ([] if other is None else [o.cls for o in other.belief.objects]),
                          [] if truth is None else [o.type for o in truth.objects])
        if not self.framed:
            self.framed = True
            if self.send_blueprint:
                rec.send_blueprint(episode_blueprint(self.compare, Framing.around(
                    _building_extent(record), record.observation.pose.position)))
        self.camera(record)
        self.ground_truth(record)
        if record.grid is not None:
            self.grid(record.grid)
        self.navigation(record.navigation)
        beliefs = [(LOGGED, record.belief, record.detections)]
        if other is not None:
            beliefs.append((REPLAYED, other.belief, other.detections))
        for which, belief, detections in beliefs:
            self.detections(which, detections, record.observation.intrinsics)
            self.objects(which, belief)
            self.belief(which, belief)
            self.atoms(which, belief, truth if which == LOGGED else None)
        self.plan_and_action(record)
        self.state(record)
        if self.columns.steps >= self.flush_every:
            self.columns.flush()

    def camera(self, record: StepRecord) -> None:
        rr, rec, columns = self.rr, self.rec, self.columns
        obs = record.observation
        pose = obs.pose
        columns.add("world/camera", rr.Transform3D, translation=[pose.position], mat3x3=pose.rotation()[None],
                    relation=[rr.TransformRelation.ParentFromChild])
        if obs.intrinsics != self.intrinsics:
            k = obs.intrinsics
            rec.log("world/camera", rr.Pinhole(image_from_camera=k.matrix(), resolution=[k.width, k.height],
                                               camera_xyz=rr.ViewCoordinates.RDF, image_plane_distance=0.4))
            self.intrinsics = k
        jpeg = obs.rgb_jpeg
        if jpeg:
            columns.add("world/camera/rgb", rr.EncodedImage, blob=[jpeg], media_type=["image/jpeg"])
        elif obs.rgb.size:
            rec.log("world/camera/rgb", rr.Image(obs.rgb))
        if obs.depth.size:
            columns.add("world/camera/depth", rr.DepthImage, buffer=[obs.depth.tobytes()],
                        format=[_image_format(rr, obs.depth)], meter=[1.0], colormap=[rr.components.Colormap.Turbo])
        if obs.depth.size and obs.rgb.size and obs.rgb.shape[:2] == obs.depth.shape:
            points, colours = view_cloud(obs)
            columns.add("world/view", rr.Points3D, positions=points, colors=colours, radii=[0.02])
        truth = obs.ground_truth
        if truth is not None and truth.instance_mask.size:
            classes = class_image(truth.instance_mask, truth.objects)
            columns.add("world/camera/segmentation", rr.SegmentationImage, buffer=[classes.tobytes()],
                        format=[_image_format(rr, classes)], opacity=[SEGMENTATION_OPACITY])
        position = (pose.x, pose.y, FLOOR_Z)
        if not self.trajectory or self.trajectory[-1] != position:
            self.trajectory.append(position)
            columns.add("world/trajectory", rr.LineStrips3D, strips=[list(self.trajectory)],
                        colors=[TRAJECTORY_COLOUR], radii=[0.015])

    def detections(self, which: str, detections: Sequence[Detection], intrinsics: Any) -> None:
        rr = self.rr
        centers, half_sizes = _xyxy_boxes([d.bbox for d in detections])
        self.columns.add(f"world/camera/detections/{which}", rr.Boxes2D, centers=centers, half_sizes=half_sizes,
                         labels=camera_labels(detections, self.relevant, intrinsics.width * intrinsics.height),
                         class_ids=[class_id(d.cls) for d in detections], show_labels=[True])

    def objects(self, which: str, belief: Belief) -> None:
        rr, columns = self.rr, self.columns
        objects = belief.objects
        columns.add(f"world/{which}/objects", rr.Points3D, positions=[o.position for o in objects],
                    labels=[self._object_label(o, belief) for o in objects],
                    class_ids=[class_id(o.cls) for o in objects],
                    radii=[0.06 if o.sightings >= self.min_sightings else 0.03 for o in objects], show_labels=[True])
        bounds = [(o.cls, o.bounds) for o in objects if o.bounds is not None]
        centers, half_sizes = _min_size_boxes([lo for _, (lo, _) in bounds],
                                              [tuple(hi - lo for lo, hi in zip(*b, strict=True)) for _, b in bounds])
        columns.add(f"world/{which}/extents", rr.Boxes3D, centers=centers, half_sizes=half_sizes,
                    class_ids=[class_id(cls) for cls, _ in bounds], radii=[0.005], show_labels=[False])

    def _object_label(self, o: ObjectBelief, belief: Belief) -> str:
        """Labels only on what is in view, held, or of a goal class: 40 labels at once cannot be read."""
        return o.id if o.seen_now or o.cls in self.relevant or o.id == belief.holding else ""

    def ground_truth(self, record: StepRecord) -> None:
        truth = record.observation.ground_truth
        if truth is None:
            return
        key = tuple((o.id, o.aabb_min, o.aabb_max) for o in truth.objects)
        if key == self.truth_key:
            return
        rr = self.rr
        objects = truth.objects
        self.rec.log("world/ground_truth/objects", rr.Boxes3D(
            mins=[o.aabb_min for o in objects],
            sizes=[tuple(hi - lo for lo, hi in zip(o.aabb_min, o.aabb_max, strict=True)) for o in objects],
            labels=[o.id for o in objects], colors=[GT_COLOUR] * len(objects), show_labels=False, radii=0.004))
        self.truth_key = key

    def grid(self, grid: GridSnapshot) -> None:
        rr = self.rr
        shown = crop_grid(grid)
        rows, cols = shown.cells.shape
        self.columns.add("world/map", rr.GridMap, data=[shown.cells.astype("int8").tobytes()],
                         format=[rr.components.ImageFormat(width=cols, height=rows, color_model="L",
                                                           channel_datatype="U8")],
                         cell_size=[shown.resolution], translation=[(shown.origin_x, shown.origin_y, 0.0)],
                         colormap=[rr.components.Colormap.RvizMap], opacity=[0.8])

    def navigation(self, nav: NavigationRecord | None) -> None:
        rr, rec, columns = self.rr, self.rec, self.columns
        if nav is not None and nav.blocked:
            self.blocked += [p for p in nav.blocked if p not in self.blocked]
            rec.log("world/nav/blocked", rr.Boxes3D(centers=[(x, y, 0.05) for x, y in self.blocked],
                                                    half_sizes=[(0.06, 0.06, 0.05)] * len(self.blocked),
                                                    colors=[BLOCKED_COLOUR] * len(self.blocked), radii=0.01,
                                                    fill_mode=rr.components.FillMode.Solid))
        if nav is None or nav.goal is None:
            if self.path_shown:
                columns.add("world/nav/path", rr.Clear, is_recursive=[False])
                columns.add("world/nav/goal", rr.Clear, is_recursive=[True])
                self.path_shown = False
            return
        if nav.path:
            columns.add("world/nav/path", rr.LineStrips3D, strips=[[(x, y, PATH_Z) for x, y in nav.path]],
                        colors=[PATH_COLOUR], radii=[0.025])
        else:
            columns.add("world/nav/path", rr.Clear, is_recursive=[False])
        x, y, radius = nav.goal
        label = nav.purpose + (f": {nav.target_id}" if nav.target_id else "")
        columns.add("world/nav/goal", rr.LineStrips3D, strips=[_ring(x, y, max(radius, 0.1), PATH_Z)],
                    colors=[GOAL_COLOUR], radii=[0.02])
        columns.add("world/nav/goal/centre", rr.Points3D, positions=[(x, y, PATH_Z)], colors=[GOAL_COLOUR],
                    radii=[0.07], labels=[label], show_labels=[True])
        self.path_shown = True

    def belief(self, which: str, belief: Belief) -> None:
        rr = self.rr
        title = "Logged belief" if which == LOGGED else "Re-analysed belief"
        self.columns.add(f"belief/{which}", rr.TextDocument, text=[belief_markdown(belief, title, self.relevant)],
                         media_type=[rr.MediaType.MARKDOWN])

    def plan_and_action(self, record: StepRecord) -> None:
        rr, columns = self.rr, self.columns
        plan = record.plan
        if plan is not None and (plan != self.plan or plan.replanned):
            columns.add("plan", rr.TextDocument, text=[_plan_markdown(record)], media_type=[rr.MediaType.MARKDOWN])
            if plan.replanned:
                columns.add("log/plan", rr.TextLog, text=[f"step {record.step}: replanned ({plan.status}): "
                                                          + " ".join(plan.actions[:8])],
                            level=[rr.TextLogLevel.DEBUG])
            self.plan = plan
        if record.action is not None:
            result = record.result
            ok = result is None or result.success
            text = f"step {record.step}: {record.action}" + ("" if result is None else
                                                              " -> ok" if ok else f" -> failed: {result.reason}")
            columns.add("log/actions", rr.TextLog, text=[text],
                        level=[rr.TextLogLevel.INFO if ok else rr.TextLogLevel.WARN])

    def atoms(self, which: str, belief: Belief, truth: GroundTruth | None) -> None:
        """The belief's probability of each goal-relevant atom and, on the same plot in the same colour, whether it
        holds in the ground truth (its objects matched to true ones; nothing while one has no true counterpart).
        Lines are steps: a value is logged when it changes (and every ``SERIES_REFRESH`` steps), which keeps a
        live run fast. ``truth`` only with the logged belief: the ground truth's lines are drawn once."""
        series = self.series[which]
        if len(series) < MAX_GOAL_SERIES:
            goal_ids = goal_objects(belief, self.relevant)
            new = {a for a, _ in belief.probabilities if not goal_ids.isdisjoint(a.args)}
            new.update(a for a in belief.state if not goal_ids.isdisjoint(a.args))
            new.difference_update(series)
            series += sorted(new, key=Atom.order)[:MAX_GOAL_SERIES - len(series)]
        p = belief.probability()
        matching: dict[str, str] | None = None
        for index, atom in enumerate(series):
            colour = SERIES_COLOURS[index % len(SERIES_COLOURS)]
            present = self.present[which]
            if atom in p or atom in belief.state or atom in present:
                self._series(which, atom, p.get(atom, 1.0 if atom in belief.state else 0.0), colour,
                             " (re-analysed)" if which == REPLAYED else "", 2.0 if which == LOGGED else 1.5)
                present.add(atom)
            if truth is None or not truth.objects or atom.predicate not in EVALUATED_PREDICATES:
                continue  # the ground truth has no discovered / inspected: those are the agent's own
            if matching is None:
                matching = match_objects(belief.objects, truth.objects)
            if all(arg in matching for arg in atom.args):
                held = Atom(atom.predicate, tuple(matching[a] for a in atom.args)) in truth.atoms
                self._series(TRUTH, atom, 1.0 if held else 0.0, colour, " (truth)", 0.75)

    def _series(self, which: str, atom: Atom, value: float, colour: tuple[int, int, int], suffix: str,
                width: float) -> None:
        rr, rec = self.rr, self.rec
        key = (which, atom)
        if key not in self.series_style:
            rec.log(atom_entity(which, atom), rr.SeriesLines(
                names=[f"{atom}{suffix}"], colors=[colour], widths=[width],
                interpolation_mode=rr.components.InterpolationMode.StepAfter), static=True)
            self.series_style.add(key)
        last = self.series_values.get(key)
        if last is None or last[0] != value or self.last_step - last[1] >= SERIES_REFRESH:
            self.columns.add(self._series_path(which, atom), rr.Scalars, scalars=[value])
            self.series_values[key] = (value, self.last_step)

    def _series_path(self, which: str, atom: Atom) -> str:
        key = (which, atom)
        path = self.series_paths.get(key)
        if path is None:
            path = self.series_paths[key] = self.rr.new_entity_path(atom_entity(which, atom))
        return path

    def state(self, record: StepRecord) -> None:
        self._state("mode", mode_of(record))
        if record.plan is not None:
            self._state("plan", record.plan.status)
        self._state("holding", record.belief.holding or "hand free")

    def _state(self, lane: str, value: str | None) -> None:
        if self.states.get(lane, "\0") != value:
            if value is None:
                self.rec.log(f"state/{lane}", self.rr.StateChange.cleared())
            else:
                self.columns.add(f"state/{lane}", self.rr.StateChange, state=[value])
            self.states[lane] = value

    # ------------------------------------------------------------------ end and extras
    def end(self, result: EpisodeResult | None) -> None:
        rr = self.rr
        self.columns.at(self.last_step, self.columns.time)
        for (which, atom), (value, step) in self.series_values.items():
            if step != self.last_step:  # the lines reach the last step
                self.columns.add(self._series_path(which, atom), rr.Scalars, scalars=[value])
        self.columns.flush()
        if result is not None:
            self.rec.log("episode", self.rr.TextDocument(episode_markdown(self.info, result, self.notes),
                                                         media_type=self.rr.MediaType.MARKDOWN), static=True)

    def diagnosis(self, diagnosis: EpisodeDiagnosis) -> None:
        """The diagnosed cause as a mark at its step: a log line and a lane of the state timeline."""
        if diagnosis.cause is None:
            return
        rr, rec = self.rr, self.rec
        step = cause_step(diagnosis, self.last_step)
        rec.set_time("step", sequence=step)
        rec.log("log/diagnosis", rr.TextLog(f"step {step}: diagnosis {diagnosis.cause}: {diagnosis.summary}",
                                            level=rr.TextLogLevel.ERROR))
        rec.log("state/diagnosis", rr.StateChange(state=diagnosis.cause))
        rec.set_time("step", sequence=step + 1)
        rec.log("state/diagnosis", rr.StateChange.cleared())  # a null state ends the lane

    def reconstruction(self, mesh: Reconstruction) -> None:
        rr = self.rr
        self.rec.log("world/reconstruction", rr.Mesh3D(vertex_positions=mesh.vertices, triangle_indices=mesh.triangles,
                                                       vertex_colors=mesh.colours), static=True)


def _image_format(rr: Any, image: np.ndarray[Any, Any]) -> Any:
    """The format ``rr.DepthImage(image)`` / ``rr.SegmentationImage(image)`` give a single-channel image."""
    height, width = image.shape
    return rr.components.ImageFormat(width=width, height=height,
                                     channel_datatype=rr.ChannelDatatype.from_np_dtype(image.dtype))


def _xyxy_boxes(boxes: Sequence[Sequence[float]]) -> tuple[np.ndarray[Any, Any], np.ndarray[Any, Any]]:
    """Centres and half sizes of (x0, y0, x1, y1) boxes, computed as ``rr.Boxes2D(array_format=XYXY)`` does (no
    boxes when every number is 0)."""
    array = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    if not np.any(array):
        array = np.zeros((0, 4))
    centers = (array[:, 0:2] + array[:, 2:4]) / 2
    return centers, array[:, 2:4] - centers


def _min_size_boxes(mins: Sequence[Sequence[float]], sizes: Sequence[Sequence[float]]
                    ) -> tuple[np.ndarray[Any, Any], np.ndarray[Any, Any]]:
    """Centres and half sizes of boxes given by corner and size, in float32 as ``rr.Boxes3D(mins=, sizes=)``."""
    half = np.asarray(sizes, dtype=np.float32).reshape(-1, 3) / 2.0
    return np.asarray(mins, dtype=np.float32).reshape(-1, 3) + half, half


def camera_labels(detections: Sequence[Detection], relevant: set[str], frame_pixels: float) -> list[str]:
    """Labels that do not pile up: every goal-class detection with its score; of the others, the largest few
    boxes (one per class, covering ``LABEL_MIN_AREA`` of the frame); the rest unlabelled (colour and the
    legend say their class)."""

    def area(d: Detection) -> float:
        x0, y0, x1, y1 = d.bbox
        return float((x1 - x0) * (y1 - y0))

    chosen: set[int] = set()
    named: set[str] = set()
    for i in sorted(range(len(detections)), key=lambda i: -area(detections[i])):
        d = detections[i]
        if (len(chosen) < MAX_CAMERA_LABELS and d.cls not in named and d.cls not in relevant
                and area(d) >= LABEL_MIN_AREA * frame_pixels):
            chosen.add(i)
            named.add(d.cls)
    return [f"{d.cls} {d.score:.2f}" if d.cls in relevant else d.cls if i in chosen else ""
            for i, d in enumerate(detections)]


def view_cloud(obs: Any, stride: int = VIEW_STRIDE) -> tuple[np.ndarray[Any, Any], np.ndarray[Any, Any]]:
    """Every ``stride``-th pixel of the frame back-projected into the map frame with its colour: what the agent
    sees now, as a picture in the 3-D view (the depth image alone is a false-colour cloud)."""
    k = obs.intrinsics
    depth = obs.depth[::stride, ::stride]
    rows, cols = np.nonzero(depth > 0)
    z = depth[rows, cols].astype(np.float64)
    u, v = cols * stride + 0.5 * stride, rows * stride + 0.5 * stride
    camera = np.stack([(u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z], axis=1)
    points = camera @ obs.pose.rotation().T + np.asarray(obs.pose.position)
    colours = obs.rgb[::stride, ::stride][rows, cols]
    return points.astype(np.float32), colours


def cause_step(diagnosis: EpisodeDiagnosis, last_step: int) -> int:
    """The step a diagnosis points at: its first divergence, else a step its evidence names, else the last."""
    if diagnosis.first_divergence_step is not None:
        return int(diagnosis.first_divergence_step)
    step = diagnosis.evidence.get("step") if isinstance(diagnosis.evidence, dict) else None
    return int(step) if isinstance(step, int) else last_step


def class_image(mask: np.ndarray[Any, Any], objects: Sequence[GTObject]) -> np.ndarray[Any, Any]:
    """The instance mask (object mask ids, -1 background) as class ids (0 background), for a SegmentationImage."""
    top = max([int(mask.max()) if mask.size else 0, *(o.mask_id for o in objects)])
    lut = np.zeros(top + 2, dtype=np.uint16)  # index mask_id + 1
    for o in objects:
        if o.mask_id >= 0:
            lut[o.mask_id + 1] = class_id(o.type)
    classes: np.ndarray[Any, Any] = lut[np.clip(mask, -1, top) + 1]
    return classes


# --------------------------------------------------------------------------- the observer


StreamSource = Callable[[EpisodeInfo], "rr.RecordingStream | None"]


class RerunObserver:
    """An ``Observer`` logging every step to Rerun as it comes (``EpisodeLogger``).

    Given a ``RecordingStream`` it logs every episode into it and leaves it open (the export's use); given a
    function ``info -> RecordingStream | None`` it makes one stream per episode (one recording per episode in
    the viewer), flushes and closes it at the episode's end. With ``guard`` (live runs) nothing it does can stop
    the run: a failure is one warning and the rest of that episode is not logged; a stream source that returns
    None (the viewer cannot be reached) skips the episode the same way.
    """

    def __init__(self, streams: rr.RecordingStream | StreamSource, *, guard: bool = False, compare: bool = False,
                 notes: Sequence[str] = (), blueprint: bool = True, flush_every: int = 1) -> None:
        rerun = require_rerun()
        self._fixed: rr.RecordingStream | None = None
        self._source: StreamSource | None = None
        if isinstance(streams, rerun.RecordingStream):
            self._fixed = streams
        else:
            self._source = cast(StreamSource, streams)
        self.guard = guard
        self.compare = compare
        self.notes = list(notes)
        self.blueprint = blueprint
        self.flush_every = flush_every
        self.logger: EpisodeLogger | None = None
        self.steps = 0
        self.failures: list[str] = []

    def on_episode_start(self, info: EpisodeInfo) -> None:
        self.logger = None
        source = self._source
        rec = self._fixed if source is None else self._call(lambda: source(info),
                                                            f"episode {info.spec.episode}: opening the Rerun stream")
        if rec is None or rec is False:
            return
        logger = EpisodeLogger(rec, info, compare=self.compare, notes=self.notes, blueprint=self.blueprint,
                               flush_every=self.flush_every)
        if self._call(logger.start, f"episode {info.spec.episode}: Rerun") is not False:
            self.logger = logger

    def on_step(self, record: StepRecord, other: StepRecord | None = None) -> None:
        logger = self.logger
        if logger is None:
            return
        if self._call(lambda: logger.step(record, other), f"step {record.step}: Rerun") is False:
            self.logger = None
        else:
            self.steps += 1

    def on_episode_end(self, result: EpisodeResult) -> None:
        logger, self.logger = self.logger, None
        if logger is None:
            return
        self._call(lambda: logger.end(result), "Rerun")
        if self._fixed is None:
            self._call(lambda: close_stream(logger.rec), "closing the Rerun stream")

    def _call(self, work: Callable[[], Any], what: str) -> Any:
        if not self.guard:
            return work()
        try:
            return work()
        except Exception as exc:  # a viewer must never stop the agent
            message = f"{what} failed ({type(exc).__name__}: {exc}); the run goes on without the viewer"
            self.failures.append(message)
            log.warning(message)
            return False


def close_stream(rec: rr.RecordingStream, timeout_s: float = 5.0) -> None:
    """Flush what was logged (a viewer that went away: a warning, and the stream is left to the SDK's exit)."""
    try:
        rec.flush(timeout_sec=timeout_s)
    except Exception as exc:
        log.warning("the Rerun viewer did not take the last data (%s); the recording there may be cut short", exc)
        return
    rec.disconnect()


# --------------------------------------------------------------------------- a recording


def _lockstep(reader: EpisodeReader, compare_reader: EpisodeReader | None
              ) -> Iterator[tuple[StepRecord, StepRecord | None]]:
    if compare_reader is None:
        for record in reader.steps():
            yield record, None
        return
    others = compare_reader.steps([T.TOPIC_BELIEF, T.TOPIC_DETECTIONS])
    pending: StepRecord | None = next(others, None)
    for record in reader.steps():
        while pending is not None and pending.step < record.step:
            pending = next(others, None)
        yield record, (pending if pending is not None and pending.step == record.step else None)


def to_rerun(reader: EpisodeReader, rec: rr.RecordingStream, compare_reader: EpisodeReader | None = None, *,
             diagnosis: EpisodeDiagnosis | None = None, reconstruction: Reconstruction | None = None) -> int:
    """Log ``reader`` (and the beliefs of ``compare_reader``, a replay of it) to ``rec`` through the same
    ``RerunObserver`` a live run uses; returns the steps logged."""
    require_rerun()
    notes = [f"file `{reader.path}`"]
    if compare_reader is not None:
        c = compare_reader.info.config
        notes.append(f"compared with `{compare_reader.path}`: detector `{c.get('detector')}`, "
                     f"predictor `{c.get('predictor')}`")
    if reconstruction is not None:
        notes.append(reconstruction.describe())
    observer = RerunObserver(rec, compare=compare_reader is not None, notes=notes, flush_every=EXPORT_FLUSH_STEPS)
    observer.on_episode_start(reader.info)
    logger = observer.logger
    for record, other in _lockstep(reader, compare_reader):
        observer.on_step(record, other)
    if logger is not None:
        if diagnosis is not None:
            logger.diagnosis(diagnosis)
        if reconstruction is not None:
            logger.reconstruction(reconstruction)
        logger.end(reader.result)
    return observer.steps


@dataclass
class ExportReport:
    rrd: Path
    steps: int
    diagnosis: str | None = None  # the cause, when the episode failed and was diagnosed
    reconstruction: dict[str, Any] | None = None  # Reconstruction.to_dict()


def export_rrd(recording: Path, rrd: Path, compare: Path | None = None, *, diagnose: bool = True,
               reconstruct: bool = False) -> Path:
    """Write ``recording`` (optionally beside its replay ``compare``) to the Rerun file ``rrd``; returns ``rrd``."""
    return export_recording(recording, rrd, compare, diagnose=diagnose, reconstruct=reconstruct).rrd


def export_recording(recording: Path, rrd: Path, compare: Path | None = None, *, diagnose: bool = True,
                     reconstruct: bool = False) -> ExportReport:
    """``export_rrd`` with what it did: steps, the diagnosed cause, the reconstruction's numbers."""
    rr = require_rerun()
    reader = EpisodeReader(recording)
    compare_reader = None if compare is None else EpisodeReader(compare)
    diagnosis = _diagnosis(recording) if diagnose else None
    mesh = None
    if reconstruct:
        from replay.reconstruct import reconstruct_recording

        mesh = reconstruct_recording(reader)
    rrd = Path(rrd)
    rrd.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(APP_ID, recording_id=_recording_id(reader, compare_reader))
    rec.save(rrd)  # the blueprint follows at the first step, framed on the building
    try:
        steps = to_rerun(reader, rec, compare_reader, diagnosis=diagnosis, reconstruction=mesh)
    finally:
        rec.flush()
        rec.disconnect()  # closes the file sink: the .rrd is complete when this returns
    return ExportReport(rrd, steps, None if diagnosis is None else diagnosis.cause,
                        None if mesh is None else mesh.to_dict())


def _diagnosis(recording: Path) -> EpisodeDiagnosis | None:
    """The recording's diagnosis, or None when it cannot be made (a damaged file still shows)."""
    from ogamus.core.errors import OgamusError
    from replay.diagnose import diagnose_recording

    try:
        return diagnose_recording(recording)
    except OgamusError as exc:
        log.info("no diagnosis shown for %s: %s", recording, exc)
        return None


def _recording_id(reader: EpisodeReader, compare_reader: EpisodeReader | None) -> str:
    name = f"{reader.info.spec.episode}:{reader.path.stem}"
    return name if compare_reader is None else f"{name}+{compare_reader.path.stem}"

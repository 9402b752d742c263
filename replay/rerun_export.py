"""A recording in Rerun: camera, depth, boxes, objects, trajectory, map, belief, plan and goal atoms.

``to_rerun(reader, rec, compare_reader=None)`` logs through the ``RecordingStream`` it is given (never
the global ``rr.log``); ``export_rrd(recording, rrd, compare=None)`` writes an ``.rrd`` with the
blueprint of ``episode_blueprint``. Entity tree (``world`` is the map frame, z up, metres)::

    world                          ViewCoordinates.RIGHT_HAND_Z_UP (static)
    world/camera                   Transform3D (camera -> map) + Pinhole, OpenCV axes (x right, y down, z fwd)
    world/camera/rgb               the JPEG frame as recorded
    world/camera/depth             DepthImage(meter=1.0)
    world/camera/detections/<b>    Boxes2D with class labels, coloured by class
    world/<b>/objects              belief objects: labelled Points3D; world/<b>/extents: their Boxes3D
    world/ground_truth/objects     GT boxes (grey)
    world/trajectory               LineStrips3D of the camera positions on the floor
    world/map                      GridMap of the occupancy grid (ROS values: -1 unknown, 0 free, 100 occupied)
    belief/<b>                     TextDocument (markdown): objects and atoms of the step
    plan, episode                  TextDocument: the current plan; the episode (static)
    log/actions, log/plan          TextLog: every action and its result; every replan
    atoms/<b>/<predicate>/<args>   Scalars: probability of each goal-relevant atom

``<b>`` is ``logged`` (the recording's ``/belief``) or ``replayed`` (``compare_reader``'s). Timelines:
``step`` (sequence) and ``sim_time`` (the recording's simulation time).

Rerun is imported inside the functions: importing this module costs nothing.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ogamus.core import Atom, Belief, Detection, GridSnapshot, GTObject, StepRecord
from recorder import topics as T
from recorder.reader import EpisodeReader
from replay.errors import ReplayError
from replay.style import atoms_of, class_colour, goal_classes, goal_relevant

if TYPE_CHECKING:
    import rerun as rr
    import rerun.blueprint as rrb

APP_ID = "ogamus"
LOGGED, REPLAYED = "logged", "replayed"
MAX_GOAL_SERIES = 40  # time series per belief; the atoms present at most steps are kept
MAX_TABLE_ATOMS = 150  # rows of the belief table (goal-relevant first)
GT_COLOUR = (160, 160, 160)
TRAJECTORY_COLOUR = (40, 120, 255)
FLOOR_Z = 0.01  # the trajectory is drawn just above the map


def require_rerun() -> Any:
    try:
        import rerun
    except ImportError as exc:  # named, with the fix
        raise ReplayError(f"the Rerun viewer SDK is not installed ({exc}); pip install 'rerun-sdk==0.41.*'") from exc
    return rerun


# --------------------------------------------------------------------------- blueprint


def episode_blueprint(compare: bool = False) -> rrb.Blueprint:
    """The layout: 3-D scene and goal-atom plot on the left; camera, depth, belief, plan and log on the right.
    With ``compare``, the logged and re-analysed beliefs side by side (3-D views, tables, boxes)."""
    import rerun.blueprint as rrb

    def scene(which: str, name: str) -> rrb.Spatial3DView:
        other = REPLAYED if which == LOGGED else LOGGED
        return rrb.Spatial3DView(origin="world", name=name,
                                 contents=["world/**", f"- world/{other}/**", f"- world/camera/detections/{other}"])

    def camera(which: str, name: str) -> rrb.Spatial2DView:
        return rrb.Spatial2DView(origin="world/camera", name=name,
                                 contents=["$origin/rgb", f"$origin/detections/{which}"])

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
        cameras = camera(LOGGED, "camera + detections")
        tables = rrb.TextDocumentView(origin=f"belief/{LOGGED}", name="belief")
    depth = rrb.Spatial2DView(origin="world/camera", name="depth (m)", contents=["$origin/depth"])
    atoms = rrb.TimeSeriesView(origin="atoms", name="goal atoms: probability", axis_y=rrb.ScalarAxis(range=(0.0, 1.05)))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(scenes, atoms, row_shares=[3, 2]),
            rrb.Vertical(
                rrb.Horizontal(cameras, depth, column_shares=[2 if compare else 1, 1]),
                rrb.Tabs(tables, rrb.TextDocumentView(origin="plan", name="plan"),
                         rrb.TextDocumentView(origin="episode", name="episode")),
                rrb.TextLogView(origin="log", name="actions and plans"),
                row_shares=[2, 3, 1],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


# --------------------------------------------------------------------------- markdown


def _fmt(v: Iterable[float]) -> str:
    return ", ".join(f"{x:.2f}" for x in v)


def belief_markdown(belief: Belief, title: str, relevant: set[str]) -> str:
    classes = {o.id: o.cls for o in belief.objects}
    lines = [f"### {title} — step {belief.step}", "",
             f"holding **{belief.holding or '-'}** · {len(belief.objects)} objects · "
             f"{len(belief.probabilities)} atoms with p · {len(belief.state)} in the state", ""]
    if belief.objects:
        lines += ["| object | class | position (m) | sightings | seen now |", "|---|---|---|---:|:-:|"]
        for o in sorted(belief.objects, key=lambda o: (o.cls not in relevant, o.id)):
            name = f"**{o.id}**" if o.cls in relevant else o.id
            lines.append(f"| {name} | {o.cls} | {_fmt(o.position)} | {o.sightings} | {'✓' if o.seen_now else ''} |")
        lines.append("")
    rows = sorted(belief.probabilities, key=lambda ap: (not goal_relevant(ap[0], classes, relevant), ap[0]))
    if rows:
        lines += ["| atom | p | in state |", "|---|---:|:-:|"]
        for atom, p in rows[:MAX_TABLE_ATOMS]:
            name = f"**{atom}**" if goal_relevant(atom, classes, relevant) else str(atom)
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
    lines.append("")
    lines += [f"{i + 1}. `{a}`" for i, a in enumerate(plan.actions)] or ["(empty)"]
    return "\n".join(lines)


def _episode_markdown(reader: EpisodeReader, compare_reader: EpisodeReader | None) -> str:
    info = reader.info
    spec = info.spec
    config = info.config
    lines = [f"## Episode {spec.episode}", "", f"- task **{spec.task}**, domain `{spec.domain}`",
             f"- goal `{spec.goal}`", f"- scene {spec.scene.layout} (seed {spec.scene.seed})",
             f"- detector `{config.get('detector')}`, predictor `{config.get('predictor')}`",
             f"- simulator {info.simulator}, code {info.code_version}", f"- file `{reader.path}`"]
    result = reader.result
    if result is not None:
        lines.append(f"- result: success **{result.success}**, {result.steps} steps, reason {result.reason!r}, "
                     f"SPL {result.spl:.3f}")
    if compare_reader is not None:
        c = compare_reader.info.config
        lines.append(f"- compared with `{compare_reader.path}`: detector `{c.get('detector')}`, "
                     f"predictor `{c.get('predictor')}`")
    return "\n".join(lines)


# --------------------------------------------------------------------------- goal atoms


def _goal_atoms(reader: EpisodeReader, relevant: set[str]) -> list[Atom]:
    """Goal-relevant atoms of a recording's beliefs, the most often present first (at most MAX_GOAL_SERIES)."""
    seen: Counter[Atom] = Counter()
    for record in reader.steps([T.TOPIC_BELIEF]):
        classes = {o.id: o.cls for o in record.belief.objects}
        seen.update(a for a in atoms_of(record.belief) if goal_relevant(a, classes, relevant))
    ranked = sorted(seen, key=lambda a: (-seen[a], a))
    return sorted(ranked[:MAX_GOAL_SERIES])


def _recording_classes(reader: EpisodeReader) -> set[str]:
    classes: set[str] = set()
    for record in reader.steps([T.TOPIC_BELIEF, T.TOPIC_GT_OBJECTS]):
        classes.update(o.cls for o in record.belief.objects)
        if record.observation.ground_truth is not None:
            classes.update(o.type for o in record.observation.ground_truth.objects)
    return classes


def atom_entity(which: str, atom: Atom) -> list[object]:
    return ["atoms", which, atom.predicate, *atom.args]


# --------------------------------------------------------------------------- logging


class _Logger:
    def __init__(self, rec: rr.RecordingStream) -> None:
        import rerun as rr

        self.rr = rr
        self.rec = rec
        self.trajectory: list[tuple[float, float, float]] = []
        self.intrinsics: Any = None
        self.truth: tuple[GTObject, ...] | None = None
        self.plan: Any = None

    def static(self, reader: EpisodeReader, compare_reader: EpisodeReader | None,
               series: dict[str, list[Atom]]) -> None:
        rr, rec = self.rr, self.rec
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("episode", rr.TextDocument(_episode_markdown(reader, compare_reader), media_type=rr.MediaType.MARKDOWN),
                static=True)
        label = {LOGGED: "logged", REPLAYED: "re-analysed"}
        for which, atoms in series.items():
            for atom in atoms:
                suffix = f" ({label[which]})" if len(series) > 1 else ""
                rec.log(atom_entity(which, atom), rr.SeriesLines(names=[f"{atom}{suffix}"],
                                                                  widths=[2.0 if which == LOGGED else 1.5]),
                        static=True)

    def camera(self, record: StepRecord) -> None:
        rr, rec = self.rr, self.rec
        obs = record.observation
        pose = obs.pose
        rec.log("world/camera", rr.Transform3D(translation=pose.position, mat3x3=pose.rotation(),
                                               relation=rr.TransformRelation.ParentFromChild))
        if obs.intrinsics != self.intrinsics:
            k = obs.intrinsics
            rec.log("world/camera", rr.Pinhole(image_from_camera=k.matrix(), resolution=[k.width, k.height],
                                               camera_xyz=rr.ViewCoordinates.RDF, image_plane_distance=0.4))
            self.intrinsics = k
        jpeg = obs.rgb_jpeg
        if jpeg:
            rec.log("world/camera/rgb", rr.EncodedImage(contents=jpeg, media_type="image/jpeg"))
        elif obs.rgb.size:
            rec.log("world/camera/rgb", rr.Image(obs.rgb))
        if obs.depth.size:
            rec.log("world/camera/depth", rr.DepthImage(obs.depth, meter=1.0, colormap=rr.components.Colormap.Turbo))
        position = (pose.x, pose.y, FLOOR_Z)
        if not self.trajectory or self.trajectory[-1] != position:
            self.trajectory.append(position)
            rec.log("world/trajectory", rr.LineStrips3D([self.trajectory], colors=[TRAJECTORY_COLOUR], radii=0.015))

    def detections(self, which: str, detections: Sequence[Detection]) -> None:
        rr = self.rr
        self.rec.log(f"world/camera/detections/{which}", rr.Boxes2D(
            array=[list(d.bbox) for d in detections], array_format=rr.Box2DFormat.XYXY,
            labels=[f"{d.cls} {d.score:.2f}" for d in detections],
            colors=[class_colour(d.cls) for d in detections], show_labels=True))

    def objects(self, which: str, belief: Belief, min_sightings: int) -> None:
        rr, rec = self.rr, self.rec
        objects = belief.objects
        rec.log(f"world/{which}/objects", rr.Points3D(
            [o.position for o in objects], labels=[o.id for o in objects],
            colors=[class_colour(o.cls) for o in objects],
            radii=[0.06 if o.sightings >= min_sightings else 0.03 for o in objects], show_labels=True))
        boxed = [o for o in objects if o.bounds is not None]
        rec.log(f"world/{which}/extents", rr.Boxes3D(
            mins=[o.bounds[0] for o in boxed if o.bounds is not None],
            sizes=[tuple(hi - lo for lo, hi in zip(*o.bounds, strict=True)) for o in boxed if o.bounds is not None],
            colors=[class_colour(o.cls) for o in boxed], radii=0.005))

    def ground_truth(self, record: StepRecord) -> None:
        truth = record.observation.ground_truth
        if truth is None or truth.objects == self.truth:
            return
        rr = self.rr
        objects = truth.objects
        self.rec.log("world/ground_truth/objects", rr.Boxes3D(
            mins=[o.aabb_min for o in objects],
            sizes=[tuple(hi - lo for lo, hi in zip(o.aabb_min, o.aabb_max, strict=True)) for o in objects],
            labels=[o.id for o in objects], colors=[GT_COLOUR] * len(objects), show_labels=False, radii=0.004))
        self.truth = objects

    def grid(self, grid: GridSnapshot) -> None:
        rr = self.rr
        rows, cols = grid.cells.shape
        self.rec.log("world/map", rr.GridMap(
            data=grid.cells.astype("int8").tobytes(),
            format=rr.components.ImageFormat(width=cols, height=rows, color_model="L", channel_datatype="U8"),
            cell_size=grid.resolution, translation=[grid.origin_x, grid.origin_y, 0.0],
            colormap=rr.components.Colormap.RvizMap, opacity=0.8))

    def belief(self, which: str, belief: Belief, relevant: set[str]) -> None:
        rr = self.rr
        title = "Logged belief" if which == LOGGED else "Re-analysed belief"
        self.rec.log(f"belief/{which}", rr.TextDocument(belief_markdown(belief, title, relevant),
                                                        media_type=rr.MediaType.MARKDOWN))

    def plan_and_action(self, record: StepRecord) -> None:
        rr, rec = self.rr, self.rec
        plan = record.plan
        if plan is not None and (plan != self.plan or plan.replanned):
            rec.log("plan", rr.TextDocument(_plan_markdown(record), media_type=rr.MediaType.MARKDOWN))
            if plan.replanned:
                rec.log("log/plan", rr.TextLog(f"step {record.step}: replanned ({plan.status}): "
                                               + " ".join(plan.actions[:8]), level=rr.TextLogLevel.DEBUG))
            self.plan = plan
        if record.action is not None:
            result = record.result
            ok = result is None or result.success
            text = f"step {record.step}: {record.action}" + ("" if result is None else
                                                              " -> ok" if ok else f" -> failed: {result.reason}")
            rec.log("log/actions", rr.TextLog(text, level=rr.TextLogLevel.INFO if ok else rr.TextLogLevel.WARN))

    def atoms(self, which: str, belief: Belief, atoms: Sequence[Atom], present: set[Atom]) -> None:
        rr = self.rr
        p = belief.probability()
        for atom in atoms:
            if atom in p or atom in belief.state or atom in present:
                value = p.get(atom, 1.0 if atom in belief.state else 0.0)
                self.rec.log(atom_entity(which, atom), rr.Scalars(value))
                present.add(atom)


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


def to_rerun(reader: EpisodeReader, rec: rr.RecordingStream, compare_reader: EpisodeReader | None = None) -> int:
    """Log ``reader`` (and the beliefs of ``compare_reader``, a replay of it) to ``rec``; returns steps logged."""
    require_rerun()
    info = reader.info
    relevant = goal_classes(info.spec.goal, _recording_classes(reader))
    min_sightings = int(info.config.get("min_sightings", 2))
    series = {LOGGED: _goal_atoms(reader, relevant)}
    if compare_reader is not None:
        series[REPLAYED] = _goal_atoms(compare_reader, relevant)
    log = _Logger(rec)
    rec.set_log_time_enabled(False)  # wall-clock time of the export means nothing; step and sim_time do
    log.static(reader, compare_reader, series)
    present: dict[str, set[Atom]] = {which: set() for which in series}
    steps = 0
    for record, other in _lockstep(reader, compare_reader):
        rec.set_time("step", sequence=record.step)
        rec.set_time("sim_time", duration=record.time)
        log.camera(record)
        log.ground_truth(record)
        if record.grid is not None:
            log.grid(record.grid)
        beliefs = [(LOGGED, record.belief, record.detections)]
        if other is not None:
            beliefs.append((REPLAYED, other.belief, other.detections))
        for which, belief, detections in beliefs:
            log.detections(which, detections)
            log.objects(which, belief, min_sightings)
            log.belief(which, belief, relevant)
            log.atoms(which, belief, series[which], present[which])
        log.plan_and_action(record)
        steps += 1
    return steps


def export_rrd(recording: Path, rrd: Path, compare: Path | None = None) -> Path:
    """Write ``recording`` (optionally beside its replay ``compare``) to the Rerun file ``rrd``; returns ``rrd``."""
    rr = require_rerun()
    reader = EpisodeReader(recording)
    compare_reader = None if compare is None else EpisodeReader(compare)
    rrd = Path(rrd)
    rrd.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(APP_ID, recording_id=_recording_id(reader, compare_reader))
    rec.save(rrd, default_blueprint=episode_blueprint(compare_reader is not None))
    try:
        to_rerun(reader, rec, compare_reader)
    finally:
        rec.flush()
        rec.disconnect()  # closes the file sink: the .rrd is complete when this returns
    return rrd


def _recording_id(reader: EpisodeReader, compare_reader: EpisodeReader | None) -> str:
    name = f"{reader.info.spec.episode}:{reader.path.stem}"
    return name if compare_reader is None else f"{name}+{compare_reader.path.stem}"


def open_viewer(recording: Path, compare: Path | None, mode: str) -> str:
    """Stream to a viewer: ``spawn`` a native one, or ``serve`` gRPC + the web viewer. Returns where to look."""
    rr = require_rerun()
    reader = EpisodeReader(recording)
    compare_reader = None if compare is None else EpisodeReader(compare)
    rec = rr.RecordingStream(APP_ID, recording_id=_recording_id(reader, compare_reader))
    blueprint = episode_blueprint(compare_reader is not None)
    if mode == "spawn":
        rec.spawn(default_blueprint=blueprint)
        where = "the spawned Rerun viewer"
    elif mode == "serve":
        url = rec.serve_grpc(default_blueprint=blueprint)
        rr.serve_web_viewer(connect_to=url, open_browser=False)
        where = f"{url} (web viewer on http://localhost:9090)"
    else:
        raise ReplayError(f"viewer mode must be 'spawn' or 'serve', got {mode!r}")
    to_rerun(reader, rec, compare_reader)
    rec.flush()
    return where

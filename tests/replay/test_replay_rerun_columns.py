"""The export's columns (``ColumnLog``): what ``send_columns`` stores is what one ``log`` call per step stored."""

from __future__ import annotations

import hashlib
import pickle
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from ogamus.core import Atom, Belief, ObjectBelief
from recorder.reader import EpisodeReader
from replay.rerun_export import ColumnLog, RerunObserver, belief_markdown, goal_objects, to_rerun
from replay.runner import ReplayOptions, replay_recording
from replay.style import goal_relevant

Content = dict[tuple[str, str, bool], list[tuple[Any, Any, str]]]


def _content(rrd: Path) -> Content:
    """Every stored cell of the recording: (entity, component, static) -> [(step, sim_time, value digest)], in
    time order (row ids only break ties), without the recording's start time."""
    cells: dict[tuple[str, str, bool], list[tuple[Any, Any, bytes, str]]] = defaultdict(list)
    for chunk in RrdReader(rrd).stream():
        if chunk.entity_path.startswith("/__properties"):
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        row_ids = batch.column(names.index("rerun.controls.RowId")).to_pylist()
        steps = batch.column(names.index("step")).to_pylist() if "step" in names else [None] * batch.num_rows
        times = batch.column(names.index("sim_time")).to_pylist() if "sim_time" in names else [None] * batch.num_rows
        for i, field in enumerate(batch.schema):
            if not field.metadata or field.metadata.get(b"rerun:kind") != b"data":
                continue
            column = batch.column(i)
            for row in range(batch.num_rows):
                if column[row].is_valid:
                    digest = hashlib.sha1(pickle.dumps(column[row].as_py())).hexdigest()
                    cells[(chunk.entity_path, field.name, chunk.is_static)].append(
                        (steps[row], times[row], row_ids[row], digest))
    def order(row: tuple[Any, Any, bytes, str]) -> tuple[int, str, bytes]:
        return (-1 if row[0] is None else row[0], str(row[1]), row[2])

    return {key: [(s, t, d) for s, t, _, d in sorted(rows, key=order)] for key, rows in cells.items()}


def _record(path: Path, log: Callable[[rr.RecordingStream], None]) -> Content:
    rec = rr.RecordingStream("ogamus-test", recording_id="columns")
    rec.save(path)
    log(rec)
    rec.flush()
    rec.disconnect()
    return _content(path)


# rows of every shape the export logs: (step, time, objects, boxes, text); an empty step and all-zero boxes
ROWS = [(0, 0.0, [(0.0, 1.0, 2.0), (1.5, 2.5, 3.5)], [(10, 20, 30, 60), (0, 0, 5, 5)], "first"),
        (1, 0.25, [], [], "nothing seen"),
        (2, 0.5, [(3.0, 2.0, 1.0)], [(0, 0, 0, 0)], "a box of zeros"),
        (4, 1.0, [(0.1, 0.2, 0.3)] * 3, [(1.5, 2.5, 3.5, 4.5)] * 3, "three")]


def _by_log(rec: rr.RecordingStream) -> None:
    for step, time, points, boxes, text in ROWS:
        rec.set_time("step", sequence=step)
        rec.set_time("sim_time", duration=time)
        rec.log("points", rr.Points3D(points, labels=[text] * len(points), class_ids=[3] * len(points), radii=0.02,
                                      show_labels=True, colors=np.full((len(points), 3), step * 10, dtype=np.uint8)))
        rec.log("boxes", rr.Boxes2D(array=[list(b) for b in boxes], array_format=rr.Box2DFormat.XYXY))
        rec.log("extents", rr.Boxes3D(mins=[p for p in points], sizes=[(0.3, 0.2, 0.1)] * len(points), radii=0.005))
        rec.log("text", rr.TextLog(text, level=rr.TextLogLevel.WARN))
        depth = np.full((3, 4), step, dtype=np.float32)
        rec.log("depth", rr.DepthImage(depth, meter=1.0, colormap=rr.components.Colormap.Turbo))
        rec.log("segmentation", rr.SegmentationImage(np.full((3, 4), step, dtype=np.uint16), opacity=0.35))
        rec.log("camera", rr.Transform3D(translation=(step, 0.0, 1.5), mat3x3=np.arange(9.0).reshape(3, 3) + step,
                                         relation=rr.TransformRelation.ParentFromChild))
        rec.log("path", rr.Clear(recursive=False) if not points else rr.LineStrips3D([points], radii=0.02))


def _by_columns(rec: rr.RecordingStream) -> None:
    from replay.rerun_export import _image_format, _min_size_boxes, _xyxy_boxes

    columns = ColumnLog(rr, rec)
    for step, time, points, boxes, text in ROWS:
        columns.at(step, time)
        columns.add("points", rr.Points3D, positions=points, labels=[text] * len(points),
                    class_ids=[3] * len(points), radii=[0.02], show_labels=[True],
                    colors=np.full((len(points), 3), step * 10, dtype=np.uint8))
        centers, half_sizes = _xyxy_boxes(boxes)
        columns.add("boxes", rr.Boxes2D, centers=centers, half_sizes=half_sizes)
        centers, half_sizes = _min_size_boxes(points, [(0.3, 0.2, 0.1)] * len(points))
        columns.add("extents", rr.Boxes3D, centers=centers, half_sizes=half_sizes, radii=[0.005])
        columns.add("text", rr.TextLog, text=[text], level=[rr.TextLogLevel.WARN])
        depth = np.full((3, 4), step, dtype=np.float32)
        columns.add("depth", rr.DepthImage, buffer=[depth.tobytes()], format=[_image_format(rr, depth)], meter=[1.0],
                    colormap=[rr.components.Colormap.Turbo])
        mask = np.full((3, 4), step, dtype=np.uint16)
        columns.add("segmentation", rr.SegmentationImage, buffer=[mask.tobytes()], format=[_image_format(rr, mask)],
                    opacity=[0.35])
        columns.add("camera", rr.Transform3D, translation=[(step, 0.0, 1.5)],
                    mat3x3=(np.arange(9.0).reshape(3, 3) + step)[None], relation=[rr.TransformRelation.ParentFromChild])
        if points:
            columns.add("path", rr.LineStrips3D, strips=[points], radii=[0.02])
        else:
            columns.add("path", rr.Clear, is_recursive=[False])
        if step <= 1:
            columns.flush()  # rows on both sides of a flush, and a flush of empty rows only
    columns.flush()


def test_column_log_stores_what_one_log_call_a_step_stores(tmp_path: Path) -> None:
    logged = _record(tmp_path / "log.rrd", _by_log)
    sent = _record(tmp_path / "columns.rrd", _by_columns)
    assert {key[0] for key in logged} >= {"/points", "/boxes", "/extents", "/text", "/depth", "/camera", "/path"}
    assert sent == logged


def test_column_log_rows_keep_their_fields(tmp_path: Path) -> None:
    rec = rr.RecordingStream("ogamus-test", recording_id="fields")
    columns = ColumnLog(rr, rec)
    columns.add("text", rr.TextLog, text=["a"], level=[rr.TextLogLevel.INFO])
    with pytest.raises(ValueError, match="same fields"):
        columns.add("text", rr.TextLog, text=["b"])


def _observed(recording: Path, compare: Path, rrd: Path, flush_every: int) -> Content:
    reader, other = EpisodeReader(recording), EpisodeReader(compare)

    def log(rec: rr.RecordingStream) -> None:
        observer = RerunObserver(rec, compare=True, notes=["same notes"], flush_every=flush_every)
        observer.on_episode_start(reader.info)
        assert observer.logger is not None
        others = {r.step: r for r in other.steps()}
        for record in reader.steps():
            observer.on_step(record, others.get(record.step))
            pending = observer.logger.columns.pending
            assert not pending if flush_every == 1 else observer.logger.columns.steps < flush_every
        observer.on_episode_end(reader.result)  # type: ignore[arg-type]

    return _record(rrd, log)


def test_an_export_sends_what_a_live_viewer_gets_step_by_step(gt_recording: Path, tmp_path: Path) -> None:
    """The live observer sends every step as it comes; an export holds steps back and sends them as columns:
    the same cells either way."""
    compare = tmp_path / "swap.mcap"
    replay_recording(gt_recording, compare, ReplayOptions(predictor="geometric"))
    live = _observed(gt_recording, compare, tmp_path / "live.rrd", flush_every=1)
    batched = _observed(gt_recording, compare, tmp_path / "batched.rrd", flush_every=5)
    assert any(key[0] == "/world/camera/depth" for key in live)
    assert batched == live


def test_to_rerun_leaves_nothing_unsent(gt_recording: Path, tmp_path: Path) -> None:
    rrd = tmp_path / "ep.rrd"
    rec = rr.RecordingStream("ogamus-test", recording_id="unsent")
    rec.save(rrd)
    steps = to_rerun(EpisodeReader(gt_recording), rec)
    rec.flush()
    rec.disconnect()
    rows = _content(rrd)[("/world/camera/depth", "DepthImage:buffer", False)]
    assert [step for step, _, _ in rows] == EpisodeReader(gt_recording).step_indices
    assert len(rows) == steps


def test_goal_objects_select_the_atoms_goal_relevant_does() -> None:
    objects = tuple(ObjectBelief(f"{cls}_{i}", cls, (float(i), 0.0, 0.0), (0.1, 0.1, 0.1), 2, 0.9, 0, 1)
                    for i, cls in enumerate(["apple", "table", "mug", "apple"]))
    atoms = [Atom("on", ("apple_0", "table_1")), Atom("on", ("mug_2", "table_1")), Atom("hand_free"),
             Atom("holding", ("apple_3",)), Atom("open", ("fridge_9",)), Atom("viewing", ("mug_2",))]
    belief = Belief(3, objects, tuple((a, 0.5) for a in atoms), frozenset(atoms[:3]))
    classes = {o.id: o.cls for o in objects}
    for relevant in ({"apple"}, {"mug", "table"}, set()):
        ids = goal_objects(belief, relevant)
        assert [not ids.isdisjoint(a.args) for a in atoms] == [goal_relevant(a, classes, relevant) for a in atoms]
    table = belief_markdown(belief, "Logged", {"apple"}).split("| atom | p | in state |")[1]
    order = [line.split(" | ")[0].strip("| *") for line in table.splitlines() if line.startswith("| ")]
    assert order == ["(holding apple_3)", "(on apple_0 table_1)", "(hand_free)", "(on mug_2 table_1)",
                     "(open fridge_9)", "(viewing mug_2)"]

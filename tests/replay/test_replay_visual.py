"""The Rerun export (read back with rerun's own RRD reader) and the episode plot."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader
from test_replay_cli import png_size

from ogamus.core import Atom, Belief, ObjectBelief
from recorder.reader import EpisodeReader
from replay.plot import DEFAULT_SIZE, grid_image, plot_episode
from replay.rerun_export import belief_markdown, episode_blueprint, export_rrd, to_rerun
from replay.runner import ReplayOptions, replay_recording
from replay.style import class_colour, goal_classes


def _entities(rrd: Path) -> set[str]:
    return {chunk.entity_path for chunk in RrdReader(rrd).stream()}


def test_export_rrd_holds_the_episode_and_a_blueprint(gt_recording: Path, tmp_path: Path) -> None:
    rrd = export_rrd(gt_recording, tmp_path / "ep.rrd")
    assert rrd.stat().st_size > 0
    reader = RrdReader(rrd)
    assert [r.application_id for r in reader.recordings()] == ["ogamus"]
    assert len(reader.blueprints()) == 1
    entities = _entities(rrd)
    for path in ("/world", "/world/camera", "/world/camera/rgb", "/world/camera/depth",
                 "/world/camera/detections/logged", "/world/logged/objects", "/world/ground_truth/objects",
                 "/world/trajectory", "/world/map", "/belief/logged", "/plan", "/log/actions", "/episode"):
        assert path in entities, path
    assert any(p.startswith("/atoms/logged/") for p in entities)  # goal-relevant atoms as time series
    assert not any("replayed" in p for p in entities)
    timelines = {name for chunk in RrdReader(rrd).stream() for name in chunk.timeline_names}
    assert timelines == {"step", "sim_time"}


def test_compare_shows_both_beliefs(gt_recording: Path, tmp_path: Path) -> None:
    new = tmp_path / "new.mcap"
    replay_recording(gt_recording, new, ReplayOptions(predictor="geometric"))
    rrd = export_rrd(gt_recording, tmp_path / "cmp.rrd", compare=new)
    entities = _entities(rrd)
    for which in ("logged", "replayed"):
        assert f"/belief/{which}" in entities and f"/world/{which}/objects" in entities
        assert f"/world/camera/detections/{which}" in entities


def test_to_rerun_logs_only_to_the_stream_it_is_given(gt_recording: Path, tmp_path: Path) -> None:
    rec = rr.RecordingStream("ogamus-test", recording_id="explicit")
    rec.save(tmp_path / "explicit.rrd", default_blueprint=episode_blueprint())
    steps = to_rerun(EpisodeReader(gt_recording), rec)
    rec.flush()
    rec.disconnect()
    assert steps == len(EpisodeReader(gt_recording))
    assert rr.get_global_data_recording() is None
    assert "/world/camera/rgb" in _entities(tmp_path / "explicit.rrd")


def test_plot_writes_a_png_of_the_requested_size(gt_recording: Path, tmp_path: Path) -> None:
    png = plot_episode(gt_recording, tmp_path / "episode.png")
    assert png_size(png) == DEFAULT_SIZE
    assert png_size(plot_episode(gt_recording, tmp_path / "small.png", (800, 500))) == (800, 500)


def test_grid_image_colours_unknown_free_and_occupied() -> None:
    from ogamus.core import GridSnapshot

    image = grid_image(GridSnapshot(0.0, 0.0, 0.1, np.array([[-1, 0, 100]], dtype=np.int8)))
    unknown, free, occupied = image[0]
    assert free.tolist() == [1.0, 1.0, 1.0]
    assert occupied.max() < 0.3 < unknown.min() < free.min()


def test_goal_classes_and_colours_are_stable() -> None:
    classes = {"apple", "countertop", "fridge", "pen"}
    assert goal_classes("(exists (?o - apple) (on ?o countertop_0))", classes) == {"apple", "countertop"}
    assert goal_classes("(and (open fridge_1) (holding pen))", classes) == {"fridge", "pen"}
    assert class_colour("apple") == class_colour("apple") != class_colour("mug")
    assert all(0 <= c <= 255 for c in class_colour("a-class-of-my-own"))


@pytest.mark.parametrize("relevant", [{"apple"}, set()])
def test_belief_markdown_lists_objects_and_atoms(relevant: set[str]) -> None:
    apple = ObjectBelief("apple_0", "apple", (1.0, 2.0, 0.9), (0.1, 0.1, 0.1), 3, 0.9, 0, 4, seen_now=True)
    on = Atom("on", ("apple_0", "table_0"))
    text = belief_markdown(Belief(4, (apple,), ((on, 0.97),), frozenset({on, Atom("hand_free")})), "Logged", relevant)
    assert "apple_0" in text and "0.970" in text and "(hand_free)" in text
    assert ("**(on apple_0 table_0)**" in text) == bool(relevant)

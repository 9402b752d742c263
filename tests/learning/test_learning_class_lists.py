"""Weights trained before the catalog grew: they load, map their outputs by name, and never report a class
they do not know; the predictor leaves unknown classes to the geometric relations."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
from torch import nn

from ogamus.core.classes import CLASSES, OPENABLE
from ogamus.core.types import Intrinsics, Observation, Pose
from ogamus.learning.checkpoints import ModelClasses
from ogamus.learning.inference import LearnedDetector

WEIGHTS = Path(__file__).resolve().parents[2] / "datasets" / "weights"


class _Peak(nn.Module):
    """A detector whose heatmap has one sure peak, in channel ``channel`` of ``channels``."""

    def __init__(self, channels: int, channel: int) -> None:
        super().__init__()
        self.channels, self.channel = channels, channel

    def forward(self, images: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        n, _, h, w = images.shape
        heat = torch.full((n, self.channels, h // 4, w // 4), -20.0)
        heat[:, self.channel, h // 8, w // 8] = 20.0
        return heat, torch.zeros((n, 4, h // 4, w // 4))


def _frame() -> Observation:
    return Observation(step=0, time=0.0, rgb=np.zeros((224, 224, 3), dtype=np.uint8),
                       depth=np.ones((224, 224), dtype=np.float32), intrinsics=Intrinsics.from_fov(224, 224, 79.0),
                       pose=Pose(0.0, 0.0, 1.5, 0.0, 0.0))


def test_a_detector_names_its_outputs_by_its_own_class_list() -> None:
    own = ModelClasses({"classes": ["tomato", "apple", "fridge"]})
    found = LearnedDetector(_Peak(3, 1), score_threshold=0.5, half_scale_min_side=0, classes=own).detect(_frame())
    assert [d.cls for d in found] == ["apple"]  # index 1 of its list, whatever index 1 of CLASSES is
    assert "apple" in own and "fork" not in own and own.index("fridge") == 2
    assert ModelClasses.current().names == CLASSES


def test_the_shipped_detector_and_its_second_stage_know_the_whole_catalog() -> None:
    import ogamus.learning  # noqa: F401  (registers 'learned')
    from ogamus.perception.detectors import DETECTORS

    detector = DETECTORS.create("learned")
    assert isinstance(detector, LearnedDetector)
    assert detector.classes.names == CLASSES
    assert detector.second is not None and detector.second.classes.names == CLASSES


def test_weights_that_know_fewer_classes_load_and_report_only_those(tmp_path: Path) -> None:
    import ogamus.learning  # noqa: F401  (registers 'learned')
    from ogamus.core.types import SceneSpec
    from ogamus.learning.checkpoints import save_checkpoint
    from ogamus.learning.models import CenterNetDetector
    from ogamus.perception.detectors import DETECTORS
    from ogamus.sim.env import HouseholdEnv

    known = ["fridge", "countertop", "apple"]  # an older catalog's few classes, in its own order
    torch.manual_seed(0)
    save_checkpoint(tmp_path / "few.pt", "detector", CenterNetDetector(len(known), width=4),
                    {"classes": known, "score_threshold": 0.0})
    detector = DETECTORS.create("learned", weights=str(tmp_path / "few.pt"), classifier="none", score_threshold=0.0)
    assert isinstance(detector, LearnedDetector) and detector.classes.names == tuple(known)
    with HouseholdEnv() as env:
        obs = env.reset_scene(SceneSpec("kitchen", 2000))
        found = detector.detect(obs)
    assert found and {d.cls for d in found} <= set(known)


def test_the_shipped_open_classifier_is_asked_only_about_what_it_was_trained_on() -> None:
    import ogamus.learning  # noqa: F401
    from ogamus.belief.predictors import PREDICTORS
    from ogamus.learning.inference import LearnedPredictor

    predictor = PREDICTORS.create("learned")
    assert isinstance(predictor, LearnedPredictor)
    meta = json.loads((WEIGHTS / "open.json").read_text())
    # the openables its training crops showed both open and closed (today every openable of the catalog)
    assert predictor.open_classes.openable == frozenset(meta["openable"]) <= OPENABLE
    assert all(c in predictor.open_classes for c in OPENABLE)  # known as classes, asked only about some


def test_an_open_classifier_is_asked_only_about_classes_it_saw_in_both_states() -> None:
    from ogamus.learning.training import both_states

    index = {c: i for i, c in enumerate(CLASSES)}
    classes = torch.tensor([index["fridge"], index["fridge"], index["blinds"], index["toilet"], index["apple"]])
    labels = torch.tensor([1.0, 0.0, 0.0, 0.0, 1.0])
    assert both_states(classes, labels) == ["fridge"]  # blinds and toilet only closed; an apple is no openable

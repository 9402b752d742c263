"""The detector's second stage: the box classifier's training, its choice of weight and threshold, its
checks on load, and the two-stage detector behind the same ``learned`` plug-in and contract."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import torch
from torch import nn
from torch.nn import functional as F

from ogamus.core.classes import CLASSES
from ogamus.core.errors import ConfigError
from ogamus.learning.checkpoints import file_digest, load_checkpoint
from ogamus.learning.datasets import DatasetError, load_arrays
from ogamus.learning.models import BoxClassifier, second_stage
from ogamus.learning.training import (
    ALPHAS,
    Batch,
    TrainConfig,
    _box_arrays,
    _box_tensors,
    _fit,
    box_repeat_factors,
    box_rows,
    train,
)
from ogamus.perception.detectors import DETECTORS, Detector
from ogamus.perception.testing import DetectorContract, contract_observations

pytestmark = pytest.mark.slow  # training


def test_second_stage_takes_the_classifiers_class_and_mixes_the_scores() -> None:
    background = len(CLASSES)
    probabilities = torch.zeros(2, background + 1)
    probabilities[0, 3], probabilities[0, background] = 0.64, 0.36  # class 3, or no object
    probabilities[1, 5], probabilities[1, 2], probabilities[1, background] = 0.2, 0.1, 0.7  # mostly background
    classes, scores = second_stage(torch.tensor([0.25, 0.81]), probabilities, 0.5)
    assert classes.tolist() == [3, 5]  # background never wins a class; it only takes score away
    assert scores.tolist() == pytest.approx([0.25 ** 0.5 * 0.64 ** 0.5, 0.81 ** 0.5 * 0.2 ** 0.5])
    _, detector_only = second_stage(torch.tensor([0.25, 0.81]), probabilities, 1.0)
    assert detector_only.tolist() == pytest.approx([0.25, 0.81])


def test_the_box_classifier_memorises_a_tiny_set_of_boxes(box_dataset: Path) -> None:
    a, b, _ = _box_arrays(box_dataset / "train", "train")
    labelled = torch.from_numpy(b["labels"] >= 0).nonzero().squeeze(1)[:48].numpy()
    data = _box_tensors(a["images"], b, labelled)
    assert len(set(data[2].tolist())) >= 2, "the fixture must hold boxes of more than one label"

    def loss_fn(m: nn.Module, batch: Batch) -> torch.Tensor:
        return F.cross_entropy(m(batch[0].float() / 255.0, batch[1]), batch[2])

    torch.manual_seed(0)  # before the model: its initial weights must not depend on what ran before this test
    model = BoxClassifier(len(CLASSES), width=8)
    config = TrainConfig(epochs=60, seed=0, batch_size=16, lr=3e-3, weight_decay=0.0, patience=60, progress=False)
    fit = _fit(model, data, data, loss_fn, config, torch.Generator().manual_seed(0), "memorise")
    history = fit["history"]
    assert history[-1]["train_loss"] < 0.5 * history[0]["train_loss"]
    with torch.no_grad():
        predicted = model(data[0].float() / 255.0, data[1]).argmax(1)
    assert torch.equal(predicted, data[2])


def test_training_records_its_detector_weight_and_threshold(box_dataset: Path, classifier: Path,
                                                           weights: dict[str, Path]) -> None:
    meta = json.loads(classifier.with_suffix(".json").read_text())
    assert meta["kind"] == "classifier" and meta["alpha"] in ALPHAS and meta["floor"] == 0.1
    assert meta["detector"] == {"path": str(weights["detector"]), "sha256": file_digest(weights["detector"])}
    by_alpha = meta["val_metrics"]["map50_by_alpha"]
    assert by_alpha[str(meta["alpha"])] == max(by_alpha.values())
    assert str(meta["score_threshold"]) in meta["val_curve"]
    model, _ = load_checkpoint(classifier, "classifier")
    assert isinstance(model, BoxClassifier)
    boxes = load_arrays(box_dataset / "val", "boxes", "val")
    assert meta["val_metrics"]["classifier"]["boxes"] == int((boxes["detected"] & (boxes["scores"] >= 0.1)).sum())


def test_the_classifier_needs_first_stage_boxes_down_to_its_floor(dataset: Path, tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match=re.escape("score_threshold=0.1 --detector-arg classifier=none")):
        train("classifier", dataset, tmp_path / "c.pt", TrainConfig(epochs=1, progress=False))


def test_the_two_stage_detector_loads_the_classifiers_choices(classifier: Path, weights: dict[str, Path]) -> None:
    meta = json.loads(classifier.with_suffix(".json").read_text())
    two = DETECTORS.create("learned", weights=str(weights["detector"]), classifier=str(classifier))
    assert two.second is not None and two.second.alpha == meta["alpha"] and two.second.floor == meta["floor"]
    assert two.score_threshold == meta["score_threshold"]
    one = DETECTORS.create("learned", weights=str(weights["detector"]))
    assert one.second is None  # other detector weights than the shipped ones: no second stage unless given
    assert DETECTORS.create("learned", weights=str(weights["detector"]), classifier="none").second is None
    obs = contract_observations()[0]
    loose = DETECTORS.create("learned", weights=str(weights["detector"]), classifier=str(classifier),
                             score_threshold=0.0)
    found = loose.detect(obs)
    first = DETECTORS.create("learned", weights=str(weights["detector"]), score_threshold=meta["floor"]).detect(obs)
    assert len(found) <= len(first)  # it re-classifies the first stage's boxes, adds none
    assert {d.bbox for d in found} <= {d.bbox for d in first}


def test_a_classifier_of_another_detector_is_refused(classifier: Path, weights: dict[str, Path],
                                                     tmp_path: Path) -> None:
    other = tmp_path / "other.pt"  # the same weights, re-saved with another threshold choice: another file
    train("detector", Path(json.loads(classifier.with_suffix(".json").read_text())["data"]["folder"]), other,
          TrainConfig(epochs=0, progress=False, init=str(weights["detector"]), operating_precision=0.01))
    assert file_digest(other) != file_digest(weights["detector"])
    with pytest.raises(ConfigError, match="trained on the boxes of another detector"):
        DETECTORS.create("learned", weights=str(other), classifier=str(classifier))


class TestTwoStageDetectorContract(DetectorContract):
    @pytest.fixture(autouse=True)
    def _weights(self, weights: dict[str, Path], classifier: Path) -> None:
        self.weights, self.classifier = weights, classifier

    def make_detector(self) -> Detector:
        return DETECTORS.create("learned", weights=str(self.weights["detector"]), classifier=str(self.classifier),
                                score_threshold=0.0)


def test_box_repeat_factors_raise_the_boxes_of_rare_classes_only() -> None:
    background = 4
    # class 0: 90 boxes, class 1: 10; background and half-hits are never repeated
    labels = np.array([0] * 90 + [1] * 10 + [background] * 50 + [-1] * 5)
    factors = box_repeat_factors(labels, background, threshold=0.4)
    assert factors[:90] == pytest.approx(np.ones(90))  # share 0.9 > 0.4
    assert factors[90:100] == pytest.approx(np.full(10, 2.0))  # sqrt(0.4 / 0.1)
    assert factors[100:] == pytest.approx(np.ones(55))
    assert box_repeat_factors(labels, background, threshold=0.01) == pytest.approx(np.ones(len(labels)))


def test_box_rows_keep_the_plain_draw_below_one_and_copy_above() -> None:
    labelled = np.array([True, True, False, True])
    draws = np.array([0.2, 0.9, 0.0, 0.5])
    # below one: kept when the draw is under the chance (the sampling before repeat factors, unchanged)
    assert box_rows(labelled, np.full(4, 0.3), draws).tolist() == [0]
    # 2.6 expected: twice, and a third time when the draw is under 0.6; an unlabelled box never
    assert box_rows(labelled, np.full(4, 2.6), draws).tolist() == [0, 0, 0, 1, 1, 3, 3, 3]

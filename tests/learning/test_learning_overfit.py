"""The open classifier and the relation MLP can learn: on a tiny dataset (validated on itself) the training
loss falls and the kept (best-epoch) weights classify every training sample right."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from torch import nn
from torch.nn import functional as F

from ogamus.core.classes import CLASSES
from ogamus.learning.models import OpenClassifier, RelationMLP
from ogamus.learning.training import Batch, TrainConfig, _fit, _open_tensors, _relation_tensors, normalise_features

pytestmark = pytest.mark.slow  # training

MEMORISE = TrainConfig(epochs=40, seed=0, batch_size=8, lr=3e-3, weight_decay=0.0, patience=40, progress=False)


def _memorise(model: nn.Module, data: Batch, loss_fn: object) -> dict[str, object]:
    generator = torch.Generator().manual_seed(0)
    torch.manual_seed(0)
    return _fit(model, data, data, loss_fn, MEMORISE, generator, "memorise")  # type: ignore[arg-type]


def test_the_open_classifier_memorises_a_tiny_dataset(dataset: Path) -> None:
    data = _open_tensors(dataset / "train", "train")
    crops, geometry, classes, labels = data
    assert 0 < int(labels.sum()) < len(labels), "the fixture must hold open and closed crops"

    def loss_fn(m: nn.Module, batch: Batch) -> torch.Tensor:
        return F.binary_cross_entropy_with_logits(m(*batch[:3]), batch[3])

    model = OpenClassifier(len(CLASSES), width=4)
    fit = _memorise(model, data, loss_fn)
    history = fit["history"]
    assert isinstance(history, list) and history[-1]["train_loss"] < 0.5 * history[0]["train_loss"]
    with torch.no_grad():
        predicted = model(crops, geometry, classes) > 0
    assert torch.equal(predicted, labels > 0.5)


def test_the_relation_mlp_memorises_a_tiny_dataset(dataset: Path) -> None:
    data = _relation_tensors(dataset / "train", "train")
    features, item, receptacle, labels = data
    assert len(set(labels.tolist())) >= 2, "the fixture must hold pairs of more than one relation"
    model = RelationMLP(len(CLASSES), hidden=64)
    normalise_features(model, features)

    def loss_fn(m: nn.Module, batch: Batch) -> torch.Tensor:
        return F.cross_entropy(m(*batch[:3]), batch[3])

    fit = _memorise(model, data, loss_fn)
    history = fit["history"]
    assert isinstance(history, list) and history[-1]["train_loss"] < 0.5 * history[0]["train_loss"]
    with torch.no_grad():
        predicted = model(features, item, receptacle).argmax(1)
    assert torch.equal(predicted, labels)

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from ogamus.belief.predictors import PREDICTORS, PredicatePredictor
from ogamus.core.classes import CLASSES
from ogamus.core.errors import ConfigError
from ogamus.core.types import Atom
from ogamus.learning.checkpoints import load_checkpoint, save_checkpoint
from ogamus.learning.training import TrainConfig, _open_tensors, detector_targets, open_decision_threshold, train
from ogamus.perception.detectors import DETECTORS, Detector
from ogamus.perception.testing import DetectorContract, PredictorContract, contract_beliefs

pytestmark = pytest.mark.slow  # training runs

TINY = TrainConfig(epochs=2, seed=3, batch_size=16, width=4, progress=False)


@pytest.mark.parametrize("kind", ["open", "on"])
def test_training_is_deterministic_for_a_seed(kind: str, dataset: Path, tmp_path: Path) -> None:
    first = train(kind, dataset, tmp_path / "a.pt", TINY)
    second = train(kind, dataset, tmp_path / "b.pt", TINY)
    a = torch.load(tmp_path / "a.pt", weights_only=True)["state_dict"]
    b = torch.load(tmp_path / "b.pt", weights_only=True)["state_dict"]
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert first["val_metrics"] == second["val_metrics"]
    other = train(kind, dataset, tmp_path / "c.pt", TrainConfig(epochs=2, seed=4, batch_size=16, width=4,
                                                               progress=False))
    c = torch.load(tmp_path / "c.pt", weights_only=True)["state_dict"]
    assert any(not torch.equal(a[k], c[k]) for k in a if a[k].is_floating_point())
    assert other["seed"] == 4


def test_sidecar_describes_the_model(weights: dict[str, Path]) -> None:
    meta = json.loads(weights["on"].with_suffix(".json").read_text())
    assert meta["kind"] == "on" and meta["classes"] == list(CLASSES)
    assert meta["input"]["labels"] == ["none", "on", "inside"]
    assert set(meta["val_metrics"]) == {"on", "inside"}
    assert meta["data"]["seed_ranges"]["train"][1] <= 999 and meta["data"]["seed_ranges"]["val"][0] >= 1000
    model, loaded = load_checkpoint(weights["on"], "on")
    assert loaded == meta and not model.training


def test_loading_with_another_class_list_fails_clearly(weights: dict[str, Path]) -> None:
    # weights may know fewer classes than the code (the catalog grew since), in any order ...
    load_checkpoint(weights["open"], "open", classes=(*CLASSES, "spaceship"))
    load_checkpoint(weights["open"], "open", classes=tuple(reversed(CLASSES)))
    # ... but not a class the code lacks; and fine-tuning needs the very list the training uses
    with pytest.raises(ConfigError, match=r"different class list .*unknown \['winebottle'\]"):
        load_checkpoint(weights["open"], "open", classes=CLASSES[:-1])
    with pytest.raises(ConfigError, match="another order"):
        load_checkpoint(weights["open"], "open", classes=tuple(reversed(CLASSES)), exact=True)
    with pytest.raises(ConfigError, match="different class list"):
        load_checkpoint(weights["open"], "open", classes=(*CLASSES, "spaceship"), exact=True)


def test_loading_checks_kind_input_spec_and_files(weights: dict[str, Path], tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="'open' checkpoint, expected 'on'"):
        load_checkpoint(weights["open"], "on")
    side = json.loads(weights["open"].with_suffix(".json").read_text())
    side["input"]["crop_size"] = 32
    bad = tmp_path / "open.pt"
    bad.write_bytes(weights["open"].read_bytes())
    bad.with_suffix(".json").write_text(json.dumps(side))
    with pytest.raises(ConfigError, match="input spec"):
        load_checkpoint(bad, "open")
    with pytest.raises(ConfigError, match="ogamus train open"):
        load_checkpoint(tmp_path / "missing.pt", "open")
    bad.with_suffix(".json").unlink()
    with pytest.raises(ConfigError, match="no sidecar"):
        load_checkpoint(bad, "open")


def test_registry_factories_fail_clearly_without_weights(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="ogamus train detector"):
        DETECTORS.create("learned", weights=str(tmp_path / "none.pt"))
    with pytest.raises(ConfigError, match="ogamus train open"):
        PREDICTORS.create("learned", open_weights=str(tmp_path / "a.pt"), on_weights=str(tmp_path / "b.pt"))


def test_learned_plugins_are_registered() -> None:
    assert "learned" in DETECTORS and "learned" in PREDICTORS


def test_detector_targets_peak_at_box_centres() -> None:
    import numpy as np

    boxes = np.array([[40, 80, 80, 120]], dtype=np.int32)
    heat, box, mask = detector_targets(boxes, np.array([5], dtype=np.int32), len(CLASSES))
    assert heat.shape == (len(CLASSES), 56, 56) and heat[5].max() == 1.0 and heat[:5].max() == 0.0
    row, col = np.unravel_index(int(heat[5].argmax()), heat[5].shape)
    assert (row, col) == (25, 15) and mask.sum() == 1.0 and mask[row, col] == 1.0
    assert np.allclose(np.exp(box[:2, row, col]) * 4, [40, 40])
    flipped, _, _ = detector_targets(boxes, np.array([5], dtype=np.int32), len(CLASSES), flip=True)
    assert np.unravel_index(int(flipped[5].argmax()), flipped[5].shape) == (25, (224 - 60) // 4)  # centre x 164


def test_decoding_keeps_one_box_of_a_class_per_place() -> None:
    from ogamus.learning.models import DETECTOR_NMS_IOU, decode_detections

    heat = torch.full((3, 56, 56), -10.0)
    heat[1, 20, 20], heat[1, 20, 23] = 2.0, 1.0  # two peaks of one class 12 px apart, 40-px boxes: IoU 0.54
    heat[2, 20, 22] = 0.5  # another class on the same object
    heat[1, 40, 40] = 0.0  # the same class elsewhere
    box = torch.zeros((4, 56, 56))
    box[:2] = float(torch.log(torch.tensor(10.0)))  # 10 cells = 40 px wide and high
    found = decode_detections(heat, box, 0.3, 10, 1.0, 1.0)
    assert [(c, round(s, 2)) for c, s, _ in found] == [(1, 0.88), (2, 0.62), (1, 0.5)]
    assert found[0][2] == pytest.approx((60.0, 60.0, 100.0, 100.0))
    assert len(decode_detections(heat, box, 0.3, 10, 1.0, 1.0, nms_iou=1.0)) == 4
    assert len(decode_detections(heat, box, 0.3, 10, 1.0, 1.0, nms_iou=0.6)) == 4
    assert DETECTOR_NMS_IOU == 0.5


class _ScaleDependentModel(torch.nn.Module):
    """A detector stand-in: on the full 224 frame one 40-px box of class 1 at (80, 80); on the half-size
    frame one 64-px box of class 2 (128 px back at full size) and one 20-px box of class 1."""

    def forward(self, images: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        side = images.shape[-1] // 4
        heat, box = torch.full((len(images), 3, side, side), -10.0), torch.zeros((len(images), 4, side, side))
        if side == 56:
            heat[:, 1, 20, 20], box[:, :2, 20, 20] = 2.0, math.log(10.0)
        else:
            heat[:, 2, 14, 14], box[:, :2, 14, 14] = 1.0, math.log(16.0)
            heat[:, 1, 5, 5], box[:, :2, 5, 5] = 1.0, math.log(5.0)
        return heat, box


def test_a_second_pass_at_half_size_adds_only_the_big_boxes() -> None:
    from ogamus.learning.models import HALF_SCALE_MIN_SIDE, decode_detections, detect_batch

    model, images = _ScaleDependentModel(), torch.zeros((2, 3, 224, 224))
    one_pass = detect_batch(model, images, 0.3, 10, half_scale_min_side=0)
    heat, box = model(images)
    assert one_pass[0] == decode_detections(heat[0], box[0], 0.3, 10, 1.0, 1.0)
    assert [c for c, _, _ in one_pass[1]] == [1]
    both = detect_batch(model, images, 0.3, 10)
    assert HALF_SCALE_MIN_SIDE == 112 and len(both) == 2
    assert [(c, round(s, 2)) for c, s, _ in both[0]] == [(1, 0.88), (2, 0.73)]  # the 40-px half-size box stays out
    assert both[0][1][2] == pytest.approx((48.0, 48.0, 176.0, 176.0))  # in full-size pixels
    assert len(detect_batch(model, images, 0.3, 10, half_scale_min_side=30)[0]) == 3


def test_the_detector_suppresses_and_decodes_as_its_threshold_was_chosen(weights: dict[str, Path], dataset: Path,
                                                                         tmp_path: Path) -> None:
    meta = train("detector", dataset, tmp_path / "d.pt", TrainConfig(epochs=0, progress=False,
                                                                      init=str(weights["detector"])))
    assert meta["nms_iou"] == 0.5 and meta["half_scale_min_side"] == 112
    chosen = DETECTORS.create("learned", weights=str(tmp_path / "d.pt"))
    assert chosen.nms_iou == 0.5 and chosen.half_scale_min_side == 112  # type: ignore[attr-defined]
    model, _ = load_checkpoint(tmp_path / "d.pt", "detector")
    kept = {k: v for k, v in meta.items()
            if k not in ("format", "kind", "classes", "input", "arch", "nms_iou", "half_scale_min_side")}
    save_checkpoint(tmp_path / "old.pt", "detector", model, kept)  # from before the suppression and second pass
    older = DETECTORS.create("learned", weights=str(tmp_path / "old.pt"))
    assert older.nms_iou == 1.0  # type: ignore[attr-defined]  # its threshold was chosen without them
    assert older.half_scale_min_side == 0  # type: ignore[attr-defined]
    with pytest.raises(ConfigError, match="nms_iou"):
        DETECTORS.create("learned", weights=str(tmp_path / "d.pt"), nms_iou=1.5)
    with pytest.raises(ConfigError, match="half_scale_min_side"):
        DETECTORS.create("learned", weights=str(tmp_path / "d.pt"), half_scale_min_side=300)


class TestLearnedDetectorContract(DetectorContract):
    @pytest.fixture(autouse=True)
    def _weights(self, weights: dict[str, Path]) -> None:
        self.weights = weights

    def make_detector(self) -> Detector:
        return DETECTORS.create("learned", weights=str(self.weights["detector"]), score_threshold=0.05)


class TestLearnedPredictorContract(PredictorContract):
    @pytest.fixture(autouse=True)
    def _weights(self, weights: dict[str, Path]) -> None:
        self.weights = weights

    def make_predictor(self) -> PredicatePredictor:
        return PREDICTORS.create("learned", open_weights=str(self.weights["open"]),
                                 on_weights=str(self.weights["on"]), report_floor=0.0)


def test_learned_predictor_answers_open_on_and_geometric_atoms(weights: dict[str, Path]) -> None:
    predictor = PREDICTORS.create("learned", open_weights=str(weights["open"]), on_weights=str(weights["on"]),
                                  report_floor=0.0)
    predicates: set[str] = set()
    for obs, previous, new in contract_beliefs():
        out = predictor.predict(obs, previous, new.objects)
        seen = {o.id: o.cls for o in new.objects if o.seen_now}
        predicates |= {a.predicate for a in out}
        assert all(seen.get(a.args[0]) == "fridge" for a in out if a.predicate == "open"), out
        assert all(a.args[0] in seen and a.args[1] in seen for a in out if a.predicate in ("on", "inside")), out
    assert {"open", "on", "viewing"} <= predicates, predicates


@pytest.mark.parametrize("kind", ["open", "on", "detector"])
def test_fine_tuning_starts_from_the_given_checkpoint(kind: str, weights: dict[str, Path], dataset: Path,
                                                     tmp_path: Path) -> None:
    start, _ = load_checkpoint(weights[kind], kind)
    tiny_lr = TrainConfig(epochs=1, seed=5, batch_size=16, width=9, lr=1e-9, progress=False, init=str(weights[kind]))
    meta = train(kind, dataset, tmp_path / "tuned.pt", tiny_lr)
    tuned, _ = load_checkpoint(tmp_path / "tuned.pt", kind)
    assert meta["arch"] == json.loads(weights[kind].with_suffix(".json").read_text())["arch"]  # not width 9
    assert meta["train_config"]["init"] == str(weights[kind])
    before, after = dict(start.named_parameters()), dict(tuned.named_parameters())
    # a learning rate of 1e-9 leaves the weights where the checkpoint had them (a fresh model's are elsewhere;
    # batch-norm running statistics move regardless, so only parameters are compared)
    assert before.keys() == after.keys()
    if kind == "open":  # the decision threshold chosen on validation is folded into the last bias: undo it
        threshold = meta["val_metrics"]["open"]["decision_threshold"]
        after["head.3.bias"] = after["head.3.bias"] + math.log(threshold / (1.0 - threshold))
    bad = [(k, float((before[k] - after[k]).abs().max())) for k in before
           if not torch.allclose(before[k], after[k], atol=1e-6)]
    assert not bad, bad


def test_fine_tuning_from_another_kind_fails_clearly(weights: dict[str, Path], dataset: Path, tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="'open' checkpoint, expected 'on'"):
        train("on", dataset, tmp_path / "x.pt", TrainConfig(epochs=1, progress=False, init=str(weights["open"])))


def test_zero_epochs_reselect_a_detectors_threshold_and_keep_its_weights(weights: dict[str, Path], dataset: Path,
                                                                          tmp_path: Path) -> None:
    start, _ = load_checkpoint(weights["detector"], "detector")
    meta = train("detector", dataset, tmp_path / "op.pt",
                 TrainConfig(epochs=0, progress=False, init=str(weights["detector"]), operating_precision=0.01))
    kept, _ = load_checkpoint(tmp_path / "op.pt", "detector")
    assert all(torch.equal(v, kept.state_dict()[k]) for k, v in start.state_dict().items())
    curve = {float(t): v for t, v in meta["val_curve"].items()}
    reaching = [t for t, v in curve.items() if v["precision"] >= 0.01 and v["recall"] > 0]
    if reaching:  # the tiny model may find nothing; then the rule falls back to best F1
        assert curve[meta["score_threshold"]]["recall"] == max(curve[t]["recall"] for t in reaching)
    assert meta["fit"]["epochs_run"] == 0 and meta["train_config"]["operating_precision"] == 0.01
    with pytest.raises(ConfigError, match="0 only with init"):
        TrainConfig(epochs=0)
    with pytest.raises(ConfigError, match="only re-selects a detector"):
        train("on", dataset, tmp_path / "x.pt", TrainConfig(epochs=0, progress=False, init=str(weights["on"])))
    with pytest.raises(ConfigError, match="operating_precision"):
        TrainConfig(operating_precision=1.5)


def test_learned_plugins_set_torch_threads_and_refuse_fewer_than_one(weights: dict[str, Path]) -> None:
    before = torch.get_num_threads()
    try:
        DETECTORS.create("learned", weights=str(weights["detector"]), threads=2)
        assert torch.get_num_threads() == 2
        PREDICTORS.create("learned", open_weights=str(weights["open"]), on_weights=str(weights["on"]))
        assert torch.get_num_threads() == 1  # the default: one thread per process
        with pytest.raises(ConfigError, match="threads must be >= 1"):
            DETECTORS.create("learned", weights=str(weights["detector"]), threads=0)
    finally:
        torch.set_num_threads(before)


def test_the_open_decision_threshold_is_the_validation_best_f1_nearest_one_half() -> None:
    positives, negatives = np.full(10, 0.8), np.concatenate([np.full(10, 0.6), np.full(10, 0.2)])
    truth = np.concatenate([np.ones(10, bool), np.zeros(20, bool)])
    assert open_decision_threshold(np.concatenate([positives, negatives]), truth) == 0.61  # first above 0.6
    separable = np.concatenate([np.full(10, 0.9), np.full(20, 0.1)])
    assert open_decision_threshold(separable, truth) == 0.5  # any between would do: keep 0.5


def test_zero_epochs_fold_an_open_classifiers_decision_threshold_into_its_head(weights: dict[str, Path],
                                                                                 dataset: Path, tmp_path: Path) -> None:
    meta = train("open", dataset, tmp_path / "cal.pt", TrainConfig(epochs=0, progress=False, init=str(weights["open"])))
    threshold = meta["val_metrics"]["open"]["decision_threshold"]
    start, _ = load_checkpoint(weights["open"], "open")
    shifted, _ = load_checkpoint(tmp_path / "cal.pt", "open")
    changed = [k for k, v in start.state_dict().items() if not torch.equal(v, shifted.state_dict()[k])]
    assert changed in ([], ["head.3.bias"]) and (changed != []) == (threshold != 0.5)
    crops, geometry, classes, labels = _open_tensors(dataset / "val", "val")
    with torch.no_grad():
        before, after = start(crops, geometry, classes), shifted(crops, geometry, classes)
    assert torch.allclose(before - after, torch.full_like(before, math.log(threshold / (1 - threshold))), atol=1e-5)
    said_open = (torch.sigmoid(after) >= 0.5).numpy()
    truth = labels.numpy() > 0.5
    metrics = meta["val_metrics"]["open"]
    assert metrics["predicted"] == said_open.sum() and metrics["positives"] == truth.sum()
    hits = int((said_open & truth).sum())
    assert metrics["precision"] == pytest.approx(hits / said_open.sum() if said_open.any() else 1.0)


def test_learned_open_adds_the_beliefs_earlier_log_odds_unless_the_agent_changed_the_object(
        weights: dict[str, Path]) -> None:
    def create(open_memory: float) -> PredicatePredictor:
        return PREDICTORS.create("learned", open_weights=str(weights["open"]), on_weights=str(weights["on"]),
                                 open_memory=open_memory)

    alone, remembering = create(0.0), create(0.7)
    obs, previous, new = next((o, p, n) for o, p, n in contract_beliefs()
                              if any(x.cls == "fridge" and x.seen_now for x in n.objects))
    fridge = next(x.id for x in new.objects if x.cls == "fridge")
    atom = Atom("open", (fridge,))

    def logit(p: float) -> float:
        return math.log(p / (1.0 - p))

    now = alone.predict(obs, previous, new.objects)[atom]
    assert remembering.predict(obs, replace(previous, probabilities=()), new.objects)[atom] == pytest.approx(now)
    for earlier in (0.95, 0.3):
        before = replace(previous, probabilities=((atom, earlier),))
        fused = remembering.predict(obs, before, new.objects)[atom]
        assert logit(fused) == pytest.approx(logit(now) + 0.7 * logit(earlier), abs=1e-6)
        changed = replace(before, state=before.state | {Atom("manipulated", (fridge,))})
        assert remembering.predict(obs, changed, new.objects)[atom] == pytest.approx(now)  # they saw another state
    with pytest.raises(ConfigError, match="open_memory"):
        create(1.5)


@pytest.mark.parametrize("kind", ["open", "on", "detector", "classifier"])
def test_widening_keeps_every_known_class_and_adds_the_new_ones(kind: str) -> None:
    from ogamus.learning.models import build, widened

    torch.manual_seed(0)
    known = ("table", "apple", "fridge")
    classes = ("mug", "fridge", "sofa", "apple", "table")
    arch = {"open": {"width": 4}, "on": {"hidden": 8}, "detector": {"width": 4}, "classifier": {"width": 4}}[kind]
    old = build(kind, {"num_classes": len(known), **arch}).eval()
    new = widened(kind, old, known, classes).eval()
    assert new.arch["num_classes"] == len(classes)  # type: ignore[index]
    where = torch.tensor([classes.index(c) for c in known])
    with torch.no_grad():
        if kind == "open":
            crops = torch.rand(3, old.body[0][0].in_channels, 64, 64)
            geometry = torch.rand(3, old.geometry[0].in_features)
            assert torch.equal(old(crops, geometry, torch.arange(3)), new(crops, geometry, where))
        elif kind == "on":
            features = torch.rand(3, old.net[0].in_features - 2 * old.item.embedding_dim)
            pairs = torch.tensor([0, 1, 2]), torch.tensor([2, 0, 1])
            assert torch.equal(old(features, *pairs), new(features, where[pairs[0]], where[pairs[1]]))
        elif kind == "detector":
            images = torch.rand(1, 3, 64, 64)
            (h_old, b_old), (h_new, b_new) = old(images), new(images)
            # a wider 1x1 conv may sum in another order: equal up to rounding
            assert torch.allclose(h_old, h_new[:, where], atol=1e-6) and torch.equal(b_old, b_new)
            fresh = [i for i in range(len(classes)) if classes[i] not in known]
            assert torch.all(new.heatmap[1].bias[fresh] == -2.19)  # a new class starts at the prior
        else:
            crops, geometry = torch.rand(2, 3, 32, 32), torch.rand(2, old.geometry[0].in_features)
            l_old, l_new = old(crops, geometry), new(crops, geometry)
            assert torch.allclose(l_old[:, :3], l_new[:, where], atol=1e-6)
            assert torch.allclose(l_old[:, 3], l_new[:, -1], atol=1e-6)
    with pytest.raises(ValueError, match="drops"):
        widened(kind, old, known, classes[:2])


@pytest.mark.parametrize("kind", ["open", "detector", "classifier"])
def test_a_model_made_ready_for_inference_answers_as_the_model(kind: str) -> None:
    from ogamus.learning.models import build, for_inference

    torch.manual_seed(1)
    model = build(kind, {"num_classes": 5, "width": 4})
    for module in model.modules():  # batch-norm statistics as training leaves them, not the identity
        if isinstance(module, torch.nn.BatchNorm2d):
            module.running_mean.uniform_(-0.5, 0.5)
            module.running_var.uniform_(0.5, 2.0)
            module.weight.data.uniform_(0.5, 1.5)
            module.bias.data.uniform_(-0.2, 0.2)
    model.eval()
    ready = for_inference(model)
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in ready.modules())
    assert any(isinstance(m, torch.nn.BatchNorm2d) for m in model.modules())  # the original is left as it was
    fast = torch.channels_last
    with torch.no_grad():
        if kind == "open":
            crops = torch.rand(3, model.body[0][0].in_channels, 64, 64)
            geometry, classes = torch.rand(3, model.geometry[0].in_features), torch.tensor([0, 2, 4])
            pairs = [(model(crops, geometry, classes), ready(crops.to(memory_format=fast), geometry, classes))]
        elif kind == "detector":
            images = torch.rand(2, 3, 64, 64)
            pairs = list(zip(model(images), ready(images.to(memory_format=fast)), strict=True))
        else:
            crops, geometry = torch.rand(4, 3, 32, 32), torch.rand(4, model.geometry[0].in_features)
            pairs = [(model(crops, geometry), ready(crops.to(memory_format=fast), geometry))]
    for want, got in pairs:
        assert got.shape == want.shape and torch.allclose(got, want, atol=1e-4, rtol=1e-4)


@pytest.mark.parametrize("kind", ["open", "detector", "classifier"])
def test_a_ready_models_blocks_run_as_the_folded_modules_bit_for_bit(kind: str) -> None:
    """Each ``ConvReLU`` makes the calls its folded convolution and ReLU modules would, to the last bit."""
    import copy

    from torch.nn.utils.fusion import fuse_conv_bn_eval

    from ogamus.learning.models import ConvReLU, build, for_inference

    torch.manual_seed(2)
    model = build(kind, {"num_classes": 5, "width": 4}).eval()
    for module in model.modules():
        if isinstance(module, torch.nn.BatchNorm2d):
            module.running_var.uniform_(0.5, 2.0)
            module.bias.data.uniform_(-0.2, 0.2)
    modules = copy.deepcopy(model)
    for block in modules.modules():  # the fold as modules: convolution, identity, ReLU
        if isinstance(block, torch.nn.Sequential) and len(block) == 3 and isinstance(block[1], torch.nn.BatchNorm2d):
            block[0], block[1] = fuse_conv_bn_eval(block[0], block[1]), torch.nn.Identity()
    modules = modules.to(memory_format=torch.channels_last)
    ready = for_inference(model)
    assert any(isinstance(m, ConvReLU) for m in ready.modules())
    fast = torch.channels_last
    with torch.no_grad():
        if kind == "open":
            crops = torch.rand(3, model.body[0][0].in_channels, 64, 64).to(memory_format=fast)
            inputs: tuple[torch.Tensor, ...] = (crops, torch.rand(3, model.geometry[0].in_features),
                                                torch.tensor([0, 2, 4]))
        elif kind == "detector":
            inputs = (torch.rand(1, 3, 224, 224).to(memory_format=fast),)
        else:
            inputs = (torch.rand(6, 3, 32, 32).to(memory_format=fast), torch.rand(6, model.geometry[0].in_features))
        want, got = modules(*inputs), ready(*inputs)
    if kind != "detector":
        want, got = (want,), (got,)
    for a, b in zip(want, got, strict=True):
        assert torch.equal(a, b)

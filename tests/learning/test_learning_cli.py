from __future__ import annotations

import json
from pathlib import Path

import pytest

from ogamus.cli import main
from ogamus.learning.datasets import recording_files
from ogamus.learning.evaluation import evaluate_perception

pytestmark = pytest.mark.slow  # dataset extraction and training from the command line


def test_extract_and_train_from_the_command_line(recordings: dict[str, Path], tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    for split in ("train", "val"):
        assert main(["dataset", "extract", str(recordings[split]), "--out", str(tmp_path / "d" / split),
                     "--split", split, "--json"]) == 0
        card = json.loads(capsys.readouterr().out)
        assert card["split"] == split and card["counts"]["frames"] > 0
    out = tmp_path / "on.pt"
    assert main(["train", "on", "--data", str(tmp_path / "d"), "--out", str(out), "--epochs", "1", "--width", "4",
                 "--json"]) == 0
    meta = json.loads(capsys.readouterr().out)
    assert meta["kind"] == "on" and out.is_file() and out.with_suffix(".json").is_file()


def test_extract_refusal_is_a_clean_cli_error(recordings: dict[str, Path], tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["dataset", "extract", str(recordings["val"]), "--out", str(tmp_path / "x"), "--split", "train"])
    assert code == 1
    assert "belong to another" in capsys.readouterr().err


def test_eval_perception_puts_every_plugin_in_one_table(recordings: dict[str, Path], weights: dict[str, Path],
                                                        tmp_path: Path) -> None:
    files = recording_files([recordings["val"]])
    report = evaluate_perception(files, detectors=["gt", "noisy-gt", "learned"],
                                 predictors=["gt", "geometric", "learned"],
                                 detector_args={"learned": {"weights": str(weights["detector"])}},
                                 predictor_args={"learned": {"open_weights": str(weights["open"]),
                                                             "on_weights": str(weights["on"])}})
    assert report.frames > 0
    gt = report.detectors["gt"]
    assert gt["precision"] == gt["recall"] == gt["map50"] == 1.0 and gt["ground_truth"] > 0
    classes = gt["per_class"]
    assert classes and all(c["recall"] == 1.0 for c in classes.values())
    assert sum(c["ground_truth"] for c in classes.values()) == gt["ground_truth"]
    noisy = report.detectors["noisy-gt"]
    assert sum(c["true_positives"] for c in noisy["per_class"].values()) == noisy["true_positives"]
    assert report.detectors["noisy-gt"]["recall"] < 1.0 and report.detectors["noisy-gt"]["map50"] < 1.0
    assert 0.0 <= report.detectors["learned"]["precision"] <= 1.0
    assert set(report.predictors["learned"]) == {"open", "on", "inside"}
    oracle = report.predictors["gt"]
    assert oracle["on"]["truth"] > 0 and oracle["on"]["precision"] == oracle["on"]["recall"] == 1.0
    assert oracle["open"]["precision"] == oracle["open"]["recall"] == 1.0
    for predictor in ("gt", "geometric", "learned"):  # per-class open counts partition the totals
        opened = report.predictors[predictor]["open"]
        for key in ("true_positives", "predicted", "truth"):
            assert sum(c[key] for c in opened["per_class"].values()) == opened[key]
    assert set(report.predictors["geometric"]) == {"open", "on", "inside"}
    assert "learned" in report.table()
    missing = evaluate_perception(files, detectors=["learned"], predictors=["gt"],
                                  detector_args={"learned": {"weights": str(tmp_path / "none.pt")}})
    assert "ogamus train detector" in missing.detectors["learned"]["error"]


def test_eval_perception_takes_plugin_settings_from_the_command_line(recordings: dict[str, Path], tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    base = ["eval-perception", "--split", "val", "--recordings", str(recordings["val"]), "--json"]
    assert main([*base, "--detector", "noisy-gt", "--detector-arg", "seed=3", "--predictor", "gt"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["detectors"]) == {"noisy-gt"} and "per_class" in report["detectors"]["noisy-gt"]
    assert main([*base, "--detector", "learned", "--detector-arg", f"weights={tmp_path / 'none.pt'}",
                 "--predictor", "gt"]) == 0
    assert "ogamus train detector" in json.loads(capsys.readouterr().out)["detectors"]["learned"]["error"]
    assert main([*base, "--detector-arg", "seed=3"]) == 1
    assert "need the --detector" in capsys.readouterr().err


def test_eval_perception_refuses_recordings_of_another_split(recordings: dict[str, Path],
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["eval-perception", "--split", "test", "--recordings", str(recordings["train"])]) == 1
    assert "another split" in capsys.readouterr().err


def test_extract_with_a_detector_and_merge_from_the_command_line(recordings: dict[str, Path], tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    for name in ("a", "b"):
        folder = tmp_path / f"rec-{name}"
        folder.mkdir()
        for f in recordings["train"].glob("*.mcap"):
            (folder / f"{name}-{f.name}").write_bytes(f.read_bytes())
        assert main(["dataset", "extract", str(folder), "--out", str(tmp_path / name), "--detector", "gt",
                     "--match-iou", "0.7", "--json"]) == 0
        assert json.loads(capsys.readouterr().out)["detector"]["match_iou"] == 0.7
    assert main(["dataset", "merge", str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(tmp_path / "m"),
                 "--json"]) == 0
    card = json.loads(capsys.readouterr().out)
    assert len(card["sources"]) == 2 and card["detector"]["name"] == "gt"
    assert main(["dataset", "merge", str(tmp_path / "a"), "--out", str(tmp_path / "n")]) == 1
    assert "at least two" in capsys.readouterr().err


def test_train_detector_with_repeat_factor_sampling(dataset: Path, tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "detector.pt"
    assert main(["train", "detector", "--data", str(dataset), "--out", str(out), "--epochs", "1", "--width", "4",
                 "--repeat-threshold", "0.5", "--json"]) == 0
    meta = json.loads(capsys.readouterr().out)
    assert meta["train_config"]["repeat_threshold"] == 0.5 and out.is_file()

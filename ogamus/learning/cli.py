"""``ogamus dataset extract|collect``, ``ogamus train`` and ``ogamus eval-perception``. Light at import."""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path
from typing import Any

from ogamus.core.terminal import progress_wanted

SPLITS = ("train", "val", "test")
MODEL_KINDS = ("detector", "open", "on", "classifier")


def _help(parser: argparse.ArgumentParser) -> Any:
    def show(args: argparse.Namespace) -> int:
        parser.print_help()
        return 2

    return show


def add_dataset_parser(sub: Any) -> None:
    parser: argparse.ArgumentParser = sub.add_parser("dataset", help="training data: record episodes, extract samples")
    parser.set_defaults(func=_help(parser))
    commands = parser.add_subparsers(dest="dataset_command", metavar="DATASET_COMMAND")
    ex = commands.add_parser("extract", help="detector/open/relation samples from recordings with /ground_truth")
    ex.add_argument("recordings", nargs="+", type=Path, help=".mcap files or folders of them (one split)")
    ex.add_argument("--out", type=Path, required=True, help="new dataset folder, e.g. datasets/learn/train")
    ex.add_argument("--split", choices=SPLITS, default=None, help="refuse recordings of any other split")
    ex.add_argument("--every", type=int, default=1, help="use every k-th frame (default 1)")
    ex.add_argument("--detector", default=None,
                    help="also build open/relation samples from this detector's boxes that match a GT object "
                         "(registered name or module:attr, e.g. learned)")
    ex.add_argument("--detector-arg", action="append", metavar="KEY=VALUE", help="detector config")
    ex.add_argument("--match-iou", type=float, default=0.5,
                    help="IoU a detected box needs with an object of its class to take its labels (default 0.5)")
    ex.add_argument("--json", action="store_true", help="print the dataset card as JSON")
    ex.set_defaults(func=extract_command)
    me = commands.add_parser("merge", help="one dataset from several of one split (no re-extraction)")
    me.add_argument("datasets", nargs="+", type=Path, help="dataset folders, in order")
    me.add_argument("--out", type=Path, required=True, help="new dataset folder")
    me.add_argument("--json", action="store_true", help="print the dataset card as JSON")
    me.set_defaults(func=merge_command)
    co = commands.add_parser("collect", help="record episodes of a split with GT perception, for extraction")
    co.add_argument("--split", choices=SPLITS, required=True, help="whose task sets to record")
    co.add_argument("--episodes", type=int, required=True, help="how many (taken in turn from on/open/close/objnav)")
    co.add_argument("--out", type=Path, required=True, help="folder for the .mcap files")
    co.add_argument("--max-steps", type=int, default=None, help="cap each episode's step budget")
    co.add_argument("--tasks-dir", type=Path, default=None,
                    help="folder of <split>_<task>.json task files (default: the shipped task sets)")
    co.add_argument("--json", action="store_true", help="print the files written as JSON")
    co.set_defaults(func=collect_command)


def add_train_parser(sub: Any) -> None:
    parser: argparse.ArgumentParser = sub.add_parser(
        "train", help="train a learned model (detector, open, on, classifier)")
    parser.add_argument("kind", choices=MODEL_KINDS, help="which model to train")
    parser.add_argument("--data", type=Path, required=True, help="folder holding train/ and val/ datasets")
    parser.add_argument("--out", type=Path, required=True, help="weights file (.pt; a .json sidecar goes next to it)")
    parser.add_argument("--epochs", type=int, default=30, help="training epochs at most (default 30)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the initialisation and the batch order")
    parser.add_argument("--batch-size", type=int, default=None, help="default 64 (detector 16, classifier 128)")
    parser.add_argument("--lr", type=float, default=2e-3, help="peak learning rate (default 2e-3)")
    parser.add_argument("--patience", type=int, default=5, help="epochs without a better validation loss")
    parser.add_argument("--width", type=int, default=16, help="model width (conv channels; MLP hidden / 8)")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1)")
    parser.add_argument("--operating-precision", type=float, default=None,
                        help="detector, classifier: default score threshold = highest recall at this validation "
                             "precision (default: best F1)")
    parser.add_argument("--repeat-threshold", type=float, default=None,
                        help="detector: repeat-factor sampling; a frame holding a class that fewer than this share "
                             "of the training frames hold is drawn sqrt(threshold / share) times an epoch; "
                             "classifier: the same per box, over the shares of the object boxes (LVIS; default off)")
    parser.add_argument("--init", type=Path, default=None,
                        help="fine-tune: start from the weights of this checkpoint (same kind; its width wins)")
    parser.add_argument("--no-augment", dest="augment", action="store_false",
                        help="detector: flips only (no zoom windows, no colour jitter)")
    parser.add_argument("--save-every-best", action="store_true",
                        help="detector: rewrite --out at every better validation mAP (usable while it runs)")
    parser.add_argument("--json", action="store_true", help="print the sidecar metadata as JSON")
    parser.set_defaults(func=train_command)


def add_eval_perception_parser(sub: Any) -> None:
    parser: argparse.ArgumentParser = sub.add_parser(
        "eval-perception", help="precision/recall of every detector and predictor against ground truth")
    parser.add_argument("--split", choices=SPLITS, default="test", help="whose episodes to score (default test)")
    parser.add_argument("--recordings", type=Path, nargs="+", default=None,
                        help="recordings of the split (default: record --episodes of it into a temp folder)")
    parser.add_argument("--episodes", type=int, default=8, help="episodes to record when no --recordings")
    parser.add_argument("--max-steps", type=int, default=60, help="step cap of the recorded episodes")
    parser.add_argument("--every", type=int, default=1, help="evaluate every k-th frame")
    parser.add_argument("--detector", action="append", default=None, help="only these detectors (repeatable)")
    parser.add_argument("--predictor", action="append", default=None, help="only these predictors (repeatable)")
    parser.add_argument("--detector-arg", action="append", metavar="KEY=VALUE",
                        help="config of the named --detector(s), e.g. weights=out/det/new.pt")
    parser.add_argument("--predictor-arg", action="append", metavar="KEY=VALUE",
                        help="config of the named --predictor(s), e.g. on_weights=out/on.pt")
    parser.add_argument("--json", action="store_true", help="print the scores as JSON")
    parser.set_defaults(func=eval_perception_command)


def extract_command(args: argparse.Namespace) -> int:
    from ogamus.core.registry import parse_config_args
    from ogamus.learning.datasets import extract

    card = extract(args.recordings, args.out, split=args.split, every=args.every, progress=progress_wanted(args.json),
                   detector=args.detector, detector_args=parse_config_args(args.detector_arg),
                   match_iou=args.match_iou)
    return _print_card(card, args.out, args.json)


def merge_command(args: argparse.Namespace) -> int:
    from ogamus.learning.datasets import merge

    return _print_card(merge(args.datasets, args.out), args.out, args.json)


def _print_card(card: Any, out: Path, as_json: bool) -> int:
    if as_json:
        print(json.dumps(card.to_dict(), indent=1))
    else:
        print(f"{out}: split {card.split}, seeds {card.seed_range[0]}-{card.seed_range[1]}, "
              f"{len(card.sources)} recordings, {card.counts['frames']} frames, samples {card.counts['samples']}")
    return 0


def collect_command(args: argparse.Namespace) -> int:

    files = collect(args.split, args.episodes, args.out, tasks_dir=args.tasks_dir, max_steps=args.max_steps,
                    progress=progress_wanted(args.json))
    if args.json:
        print(json.dumps({"split": args.split, "out": str(args.out), "files": files}))
    else:
        print(f"recorded {len(files)} episode(s) of {args.split} into {args.out}")
    return 0


def train_command(args: argparse.Namespace) -> int:
    from ogamus.learning.training import TrainConfig, train

    batch = args.batch_size or {"detector": 16, "classifier": 128}.get(args.kind, 64)
    config = TrainConfig(epochs=args.epochs, seed=args.seed, batch_size=batch, lr=args.lr, patience=args.patience,
                         width=args.width, threads=args.threads, progress=progress_wanted(args.json),
                         augment=args.augment, save_every_best=args.save_every_best,
                         init=None if args.init is None else str(args.init),
                         operating_precision=args.operating_precision, repeat_threshold=args.repeat_threshold)
    meta = train(args.kind, args.data, args.out, config)
    if args.json:
        print(json.dumps({k: v for k, v in meta.items() if k != "history"}, indent=1))
    else:
        print(f"saved {args.out} (+ {args.out.with_suffix('.json').name}): best epoch {meta['fit']['best_epoch']}, "
              f"{_selection(meta['fit'])}, {meta['fit']['train_seconds']} s; val {meta['val_metrics']}")
    return 0


def _selection(fit: dict[str, Any]) -> str:
    """The validation figure the best epoch was chosen by (the detector's mAP, the others' loss)."""
    if "val_map50" in fit:
        return f"val mAP@0.5 {fit['val_map50']:.4f}"
    return f"val loss {fit['val_loss']:.4f}"


def eval_perception_command(args: argparse.Namespace) -> int:
    from ogamus.core.errors import ConfigError
    from ogamus.core.registry import parse_config_args
    from ogamus.learning.datasets import recording_files
    from ogamus.learning.evaluation import evaluate_perception

    with tempfile.TemporaryDirectory(prefix="ogamus-eval-perception-") as tmp:
        if args.recordings is None:

            collect(args.split, args.episodes, Path(tmp), max_steps=args.max_steps, progress=progress_wanted(args.json))
            files = recording_files([Path(tmp)])
        else:
            files = recording_files(args.recordings)
            _check_split(files, args.split)
        detector_config = parse_config_args(args.detector_arg)
        predictor_config = parse_config_args(args.predictor_arg)
        if (detector_config and not args.detector) or (predictor_config and not args.predictor):
            raise ConfigError("--detector-arg / --predictor-arg need the --detector / --predictor they configure")
        report = evaluate_perception(files, detectors=args.detector, predictors=args.predictor, every=args.every,
                                     detector_args={d: detector_config for d in args.detector or []},
                                     predictor_args={p: predictor_config for p in args.predictor or []})
    if args.json:
        print(json.dumps({"split": args.split, **report.to_dict()}, indent=1))
    else:
        print(report.table())
    return 0


def _check_split(files: list[Path], split: str) -> None:
    from ogamus.learning.datasets import DatasetError, split_of_seed
    from recorder import EpisodeReader

    wrong = [f"{f.name} (seed {s})" for f in files
             if split_of_seed(s := EpisodeReader(f).info.spec.scene.seed) != split]
    if wrong:
        raise DatasetError(f"--split {split} but these recordings belong to another split: {', '.join(wrong[:10])}")


# --------------------------------------------------------------------------- composition: recording a split

COLLECTED_TASKS: tuple[str, ...] = ("on", "open", "close", "objnav")


def collection_specs(split: str, episodes: int, tasks_dir: Path, max_steps: int | None = None) -> list[Any]:
    """The first ``episodes`` episodes of ``split``, taken in turn from each task file (on, open, close, objnav)."""
    from dataclasses import replace

    from ogamus.learning import datasets
    from ogamus.sim.tasks import load_tasks

    if split not in datasets.SPLIT_SEEDS:
        raise datasets.DatasetError(f"split must be one of {sorted(datasets.SPLIT_SEEDS)}, got {split!r}")
    if episodes < 1:
        raise datasets.DatasetError(f"episodes must be >= 1, got {episodes}")
    if max_steps is not None and max_steps < 1:
        raise datasets.DatasetError(f"max_steps must be >= 1, got {max_steps}")
    per_task = [load_tasks(tasks_dir / f"{split}_{task}.json") for task in COLLECTED_TASKS]
    chosen: list[Any] = []
    for k in range(max(len(t) for t in per_task)):
        for specs in per_task:
            if k < len(specs) and len(chosen) < episodes:
                spec = specs[k]
                chosen.append(spec if max_steps is None else replace(spec, max_steps=min(max_steps, spec.max_steps)))
    return chosen


def collect(split: str, episodes: int, out: Path, *, tasks_dir: Path | None = None,
            max_steps: int | None = None, progress: bool = True) -> list[str]:
    """Record ``episodes`` episodes of ``split`` with GT perception into ``out``; returns the file names.
    ``tasks_dir``: the folder of ``<split>_<task>.json`` files (None: the shipped task sets)."""
    from ogamus.agent.agent import AgentConfig
    from ogamus.core.data import TASK_SETS, shipped
    from ogamus.eval.episodes import run_episodes

    tasks_dir = shipped(TASK_SETS) if tasks_dir is None else tasks_dir
    specs = collection_specs(split, episodes, tasks_dir, max_steps)
    report = run_episodes(specs, AgentConfig(), record=out, progress=progress)
    return list(report.files)

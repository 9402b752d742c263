"""``ogamus priors build``: count where each class is found in the training scenes (``ogamus.core.priors``).

Only the training split's scene seeds (0-999) are accepted: the explorer that reads the table is tuned
on validation scenes and measured on test scenes, and neither may leak into it. The scenes come from the
scene generator's descriptions (no rendering), so the table is exact and deterministic for a seed range.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter, defaultdict
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from ogamus.core.errors import ConfigError
from ogamus.core.priors import SemanticPriors

TRAIN_SEEDS = range(0, 1000)  # the training split (val 1000-1999 and test 2000-2999 never)
DEFAULT_SEEDS = "0-999"


def parse_seeds(text: str) -> list[int]:
    """``'A-B'`` (inclusive), ``'A'`` or ``'A,B,C-D'``, every seed in the training split."""
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        try:
            if "-" in part:
                lo, hi = (int(v) for v in part.split("-", 1))
                seeds.extend(range(lo, hi + 1))
            else:
                seeds.append(int(part))
        except ValueError:
            raise ConfigError(f"seeds: expected 'A-B', 'A' or 'A,B,C-D', got {text!r}") from None
    outside = sorted({s for s in seeds if s not in TRAIN_SEEDS})
    if outside:
        raise ConfigError(f"priors are counted in training scenes only (seeds {TRAIN_SEEDS.start}-"
                          f"{TRAIN_SEEDS.stop - 1}); got seeds outside it: {outside[:5]}"
                          f"{' ...' if len(outside) > 5 else ''}")
    if not seeds:
        raise ConfigError(f"seeds: expected at least one seed, got {text!r}")
    return sorted(set(seeds))


def count_scenes(layouts: Sequence[str], seeds: Iterable[int]) -> SemanticPriors:
    """The table for the scenes ``(layout, seed)`` of every layout and seed."""
    from ogamus.core.classes import RECEPTACLE
    from ogamus.core.version import code_version
    from ogamus.sim.scene import generate_scene

    seeds = list(seeds)
    rooms: Counter[str] = Counter()
    presence: dict[str, Counter[str]] = defaultdict(Counter)
    instances: dict[str, Counter[str]] = defaultdict(Counter)
    hosting: dict[str, dict[str, Counter[str]]] = defaultdict(lambda: defaultdict(Counter))
    direct: dict[str, dict[str, Counter[str]]] = defaultdict(lambda: defaultdict(Counter))
    for layout in layouts:
        for seed in seeds:
            scene = generate_scene(layout, seed)
            kind = {room.id: room.kind for room in scene.rooms}
            by_id = {o.id: o for o in scene.objects}
            held: dict[str, set[str]] = defaultdict(set)  # host instance -> classes on or in it, transitively
            for o in scene.objects:
                parent = o.parent
                if parent is not None:
                    direct[kind[o.room]][o.type][by_id[parent].type] += 1
                while parent is not None:
                    held[parent].add(o.type)
                    parent = by_id[parent].parent
            for room in scene.rooms:
                rooms[room.kind] += 1
                for cls in {o.type for o in scene.objects if o.room == room.id}:
                    presence[room.kind][cls] += 1
            for o in scene.objects:
                if o.type not in RECEPTACLE:
                    continue
                room_kind = kind[o.room]
                instances[room_kind][o.type] += 1
                for cls in held.get(o.id, ()):
                    hosting[room_kind][cls][o.type] += 1
    source = {"layouts": list(layouts), "seeds": _ranges(seeds), "split": "train", "code_version": code_version(),
              "command": "ogamus priors build"}
    return SemanticPriors(rooms=dict(rooms), presence={k: dict(v) for k, v in presence.items()},
                          instances={k: dict(v) for k, v in instances.items()},
                          hosting={k: {c: dict(h) for c, h in v.items()} for k, v in hosting.items()},
                          direct={k: {c: dict(h) for c, h in v.items()} for k, v in direct.items()}, source=source)


def _ranges(seeds: Sequence[int]) -> str:
    parts: list[str] = []
    start = prev = None
    for s in sorted(seeds):
        if start is None:
            start = prev = s
        elif prev is not None and s == prev + 1:
            prev = s
        else:
            parts.append(f"{start}-{prev}" if start != prev else f"{start}")
            start = prev = s
    if start is not None:
        parts.append(f"{start}-{prev}" if start != prev else f"{start}")
    return ",".join(parts)


def write_priors(priors: SemanticPriors, out: Path) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    # one line per room type and part keeps the file small and its diffs readable
    out.write_text(json.dumps(priors.to_dict(), sort_keys=True, separators=(",", ":")) + "\n")


def add_priors_parser(sub: Any) -> None:
    parser: argparse.ArgumentParser = sub.add_parser(
        "priors", help="semantic priors for the semantic explorer: where classes are found in training scenes")
    commands = parser.add_subparsers(dest="priors_command", metavar="PRIORS_COMMAND")
    build = commands.add_parser("build", help="count the training scenes into a priors table (JSON)")
    build.add_argument("--layouts", default="kitchen,living_room,bedroom,bathroom,apartment",
                       help="comma-separated layouts (default all five)")
    build.add_argument("--seeds", default=DEFAULT_SEEDS,
                       help=f"training scene seeds, 'A-B', 'A' or 'A,B,C-D' (default {DEFAULT_SEEDS}; 0-999 only)")
    build.add_argument("--out", type=Path, default=None,
                       help="where to write it (default: the shipped datasets/weights/priors.json)")
    build.set_defaults(func=build_command)
    parser.set_defaults(func=_help(parser))


def _help(parser: argparse.ArgumentParser) -> Any:
    def show(args: argparse.Namespace) -> int:
        parser.print_help()
        return 2

    return show


def build_command(args: argparse.Namespace) -> int:
    from ogamus.core.data import WEIGHTS, shipped
    from ogamus.core.priors import SHIPPED_PRIORS
    from ogamus.sim.scene import LAYOUTS

    layouts = [name.strip() for name in str(args.layouts).split(",") if name.strip()]
    unknown = [name for name in layouts if name not in LAYOUTS]
    if unknown or not layouts:
        raise ConfigError(f"--layouts: expected some of {', '.join(LAYOUTS)}, got {args.layouts!r}")
    seeds = parse_seeds(args.seeds)
    out = args.out if args.out is not None else shipped(WEIGHTS, SHIPPED_PRIORS)
    priors = count_scenes(layouts, seeds)
    write_priors(priors, out)
    rooms = ", ".join(f"{kind} {n}" for kind, n in sorted(priors.rooms.items()))
    print(f"priors of {len(layouts)} layouts x {len(seeds)} seeds ({rooms} rooms) -> {out}", file=sys.stderr)
    return 0

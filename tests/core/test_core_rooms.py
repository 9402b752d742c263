"""The rooms of ../shared/DESIGN.md: which package may import which, no import cycles, light core rooms.

Read from the source (every ``import``, at module level or inside a function), so a lazy import counts as much
as a top-level one. Composition modules (the ``ogamus`` command, each room's ``cli`` and ``bench``) wire rooms
together and may import any of them.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("ogamus", "recorder", "replay")
TOP = "ogamus"  # the top package itself: its version, importable by every room
CORE = "ogamus.core"
PERCEIVING = {CORE, "ogamus.perception", "ogamus.belief"}
AGENT_DEPS = PERCEIVING | {"ogamus.mapping", "ogamus.planning"}
ALLOWED: dict[str, set[str]] = {
    CORE: set(),
    "ogamus.sim": {CORE},
    "ogamus.belief": {CORE},
    "ogamus.perception": {CORE, "ogamus.belief"},  # PerceptionPipeline.step anchors and predicts
    "ogamus.mapping": {CORE},
    "ogamus.planning": {CORE},
    "ogamus.agent": AGENT_DEPS,  # everything in ogamus but the simulator
    "ogamus.learning": PERCEIVING | {"recorder"},  # its plug-ins are detectors and predictors
    "ogamus.eval": AGENT_DEPS | {"ogamus.agent", "ogamus.sim", "recorder"},
    "recorder": {CORE},
    "replay": PERCEIVING | {"ogamus.planning", "recorder"},  # the goal's parser, for diagnosis
}
COMPOSITION = {"ogamus.cli", "ogamus.whatif", "ogamus.bench"}
HEAVY = {"pybullet", "pybullet_utils", "torch", "rerun", "mcap", "open3d", "cv2", "ray"}
LIGHT_ROOMS = {CORE, "ogamus.belief", "ogamus.mapping", "ogamus.planning", "ogamus.perception", "ogamus.agent"}


def modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            if "datasets" in path.relative_to(ROOT / package).parts:
                continue
            found[".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")] = path
    return found


def room(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] not in PACKAGES:
        return None
    return parts[0] if parts[0] != TOP or len(parts) == 1 else f"{TOP}.{parts[1]}"


def is_composition(module: str) -> bool:
    return module in COMPOSITION or module.rsplit(".", 1)[-1] in ("cli", "bench")


def imports(path: Path, known: dict[str, Path]) -> list[tuple[str, bool]]:
    """``(module, at module level)`` of every import in the file; ``from a import b`` names ``a.b`` if a module."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    top_level = {id(n) for n in tree.body} | {id(n) for s in tree.body if isinstance(s, ast.If) for n in s.body}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, id(node) in top_level) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            subs = [f"{node.module}.{a.name}" for a in node.names if f"{node.module}.{a.name}" in known]
            out += [(name, id(node) in top_level) for name in (subs or [node.module])]
    return out


def test_every_room_imports_only_the_rooms_it_may() -> None:
    known = modules()
    wrong = []
    for module, path in known.items():
        source = room(module)
        if source in (None, TOP) or is_composition(module):
            continue
        for name, _ in imports(path, known):
            target = room(name)
            if target not in (None, TOP, source) and target not in ALLOWED[source]:
                wrong.append(f"{module} imports {name} ({source} may import {sorted(ALLOWED[source])})")
    assert not wrong, "\n".join(wrong)


def test_no_import_cycles() -> None:
    known = modules()
    graph: dict[str, set[str]] = defaultdict(set)
    for module, path in known.items():
        graph[module] = {name for name, _ in imports(path, known) if name in known and name != module}
    cycles = []
    done: set[str] = set()

    def visit(module: str, trail: list[str]) -> None:
        if module in trail:
            cycles.append(" -> ".join([*trail[trail.index(module):], module]))
            return
        if module in done:
            return
        for target in sorted(graph[module]):
            visit(target, [*trail, module])
        done.add(module)

    for module in sorted(known):
        visit(module, [])
    assert not cycles, "\n".join(cycles)


def test_core_rooms_import_no_heavy_library_at_module_level() -> None:
    known = modules()
    heavy = [f"{module} imports {name}" for module, path in known.items() if room(module) in LIGHT_ROOMS
             and not is_composition(module)
             for name, top_level in imports(path, known) if top_level and name.split(".")[0] in HEAVY]
    assert not heavy, "\n".join(heavy)


def test_the_checks_see_a_forbidden_import(tmp_path: Path) -> None:
    """The rules are not vacuous: a recorder module importing the agent is caught."""
    fake = tmp_path / "bad.py"
    fake.write_text("from ogamus.agent.agent import Agent\n", encoding="utf-8")
    names = [room(n) for n, _ in imports(fake, modules())]
    assert names == ["ogamus.agent"] and "ogamus.agent" not in ALLOWED["recorder"]

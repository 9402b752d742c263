"""Evaluation suites: which agents (rows) run on which task files, with which settings, as a data file.

A suite is JSON (``datasets/suites/paper.json``, ``smoke.json``)::

    {"format": "ogamus.suite", "version": 1, "name": "paper", "split": "test",
     "settings": {"episodes": null, "max_steps": null, "seed": 0},
     "plugins": [],
     "tasks": [{"name": "on", "file": "../tasks/{split}_on.json"}, ...],
     "rows": [{"name": "random", "agent": "random"},
              {"name": "noisy-gt", "detector": "noisy-gt", "predictor": "geometric"},
              {"name": "learned", "detector": "learned", "predictor": "learned", "optional": true},
              {"name": "gt", "detector": "gt", "predictor": "gt"}],
     "reference": [{"task": "on", "row": "learned", "label": "...", "source": "Table 1",
                    "values": {"success": 0.5, "dts": 1.0}}]}

* ``tasks[].file`` is relative to the suite file; ``{split}`` is replaced by the split.
* ``settings.episodes`` keeps the first N episodes of every task file, ``settings.max_steps`` replaces
  every episode's step budget (both may be set per task too; the command line overrides both).
* A row is an agent (``"agent"``: a name in ``ogamus.eval.baselines.AGENTS``, default ``"ogamus"``) with
  its plug-ins. A row marked ``"optional"`` whose plug-in is not registered is skipped with a note
  instead of failing the suite (the learned detector arrives later than the harness).
* ``plugins`` lists modules imported (here and in every worker) before plug-in names are checked, for
  plug-ins that register themselves on import.
* ``reference`` holds published figures to print beside ours: either a list of entries or the name
  of another suite whose reference to use. ``row`` says which of our rows the figure compares with
  (``null``: no counterpart here).

``load_suite`` validates everything, the task files included, before anything runs: one
``SuiteError`` (a ``ConfigError``) lists every problem.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ogamus.core.data import SUITES, resolve_shipped, shipped, shipped_names
from ogamus.core.errors import ConfigError, OgamusError, RegistryError, TaskFileError
from ogamus.core.types import EpisodeSpec

if TYPE_CHECKING:
    from ogamus.agent.agent import AgentConfig

SUITE_FORMAT = "ogamus.suite"
SUITE_VERSION = 1
SUITES_DIR = shipped(SUITES)

# metrics a reference figure may give, and the report's columns
REFERENCE_METRICS: tuple[str, ...] = ("success", "dts", "spl", "soft_spl", "steps", "P_C", "R_C", "P_Y", "R_Y",
                                      "planner_calls_per_step", "success_robothor")

_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
_TOP_KEYS = frozenset({"format", "version", "name", "description", "split", "settings", "plugins", "tasks", "rows",
                       "reference"})
_SETTINGS_KEYS = frozenset({"episodes", "max_steps", "seed"})
_TASK_KEYS = frozenset({"name", "file", "episodes", "max_steps"})
_PERCEPTION_KEYS = frozenset({"detector", "detector_args", "predictor", "predictor_args", "explorer",
                              "explorer_args", "epsilon"})
_ROW_KEYS = frozenset({"name", "label", "agent", "agent_args", "seed", "optional", "tasks"}) | _PERCEPTION_KEYS
_REFERENCE_KEYS = frozenset({"task", "row", "label", "source", "values"})


class SuiteError(ConfigError):
    """A suite file that cannot run: lists every problem at once (schema, plug-in names, task files)."""

    def __init__(self, path: str, problems: Sequence[str]) -> None:
        self.path = path
        self.problems = list(problems)
        listing = "\n".join(f"  - {p}" for p in self.problems)
        super().__init__(f"suite {path!r} has {len(self.problems)} problem(s):\n{listing}")


# --------------------------------------------------------------------------- value types


@dataclass(frozen=True)
class RowConfig:
    """One row of the report: an agent and its plug-ins. Picklable; workers build the agent from it."""

    name: str
    label: str = ""
    agent: str = "ogamus"
    agent_args: Mapping[str, Any] = field(default_factory=dict)
    detector: str = "gt"
    detector_args: Mapping[str, Any] = field(default_factory=dict)
    predictor: str = "gt"
    predictor_args: Mapping[str, Any] = field(default_factory=dict)
    explorer: str = "frontier"
    explorer_args: Mapping[str, Any] = field(default_factory=dict)
    epsilon: float = 0.1
    seed: int = 0
    optional: bool = False
    tasks: tuple[str, ...] | None = None  # None: every task of the suite

    @property
    def title(self) -> str:
        return self.label or self.name

    def agent_config(self) -> AgentConfig:
        from ogamus.agent.agent import AgentConfig

        return AgentConfig(
            detector=self.detector, detector_args=dict(self.detector_args), predictor=self.predictor,
            predictor_args=dict(self.predictor_args), explorer=self.explorer, explorer_args=dict(self.explorer_args),
            epsilon=self.epsilon, seed=self.seed,
        )

    def behaviour(self) -> dict[str, Any]:
        """What changes the episodes (not the label): the part of the row a result's fingerprint covers."""
        from ogamus.eval.baselines import agent_kind

        out: dict[str, Any] = {"agent": self.agent, "agent_args": dict(self.agent_args), "seed": self.seed}
        if agent_kind(self.agent).perceives:
            out.update(detector=self.detector, detector_args=dict(self.detector_args), predictor=self.predictor,
                       predictor_args=dict(self.predictor_args), explorer=self.explorer,
                       explorer_args=dict(self.explorer_args), epsilon=self.epsilon)
        return out

    def data_digests(self) -> dict[str, str]:
        """Digests of the files (weights) the row's plug-ins read: retrained weights make new results."""
        from ogamus.belief.predictors import PREDICTORS
        from ogamus.eval.baselines import agent_kind
        from ogamus.perception.detectors import DETECTORS

        if not agent_kind(self.agent).perceives:
            return {}
        found = {"detector": DETECTORS.data_digest(self.detector, self.detector_args),
                 "predictor": PREDICTORS.data_digest(self.predictor, self.predictor_args)}
        return {k: v for k, v in found.items() if v is not None}

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "label": self.label, **self.behaviour(), "optional": self.optional,
                "tasks": None if self.tasks is None else list(self.tasks)}


@dataclass(frozen=True)
class TaskEntry:
    name: str
    file: Path  # resolved, with the split filled in
    episodes: int | None = None
    max_steps: int | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "file": str(self.file), "episodes": self.episodes, "max_steps": self.max_steps}


@dataclass(frozen=True)
class ReferenceEntry:
    """A published figure set: ``values`` by metric name (rates as fractions, DTS in metres)."""

    task: str
    row: str | None
    label: str
    source: str
    values: Mapping[str, float]

    def to_dict(self) -> dict[str, Any]:
        return {"task": self.task, "row": self.row, "label": self.label, "source": self.source,
                "values": dict(self.values)}


@dataclass(frozen=True)
class SkippedRow:
    name: str
    reason: str

    def to_dict(self) -> dict[str, str]:
        return {"row": self.name, "reason": self.reason}


@dataclass(frozen=True)
class SuiteSettings:
    episodes: int | None = None
    max_steps: int | None = None
    seed: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {"episodes": self.episodes, "max_steps": self.max_steps, "seed": self.seed}


@dataclass(frozen=True)
class Job:
    """One episode of one row: the unit a worker runs. ``key`` names its result line."""

    row: RowConfig
    task: str
    spec: EpisodeSpec
    plugins: tuple[str, ...] = ()
    record: str | None = None  # directory for this row's recordings (a worker adds its own subdirectory)

    @property
    def key(self) -> str:
        return job_key(self.row.name, self.task, self.spec.episode)

    @property
    def fingerprint(self) -> str:
        """Digest of everything that determines the episode: a stored result is reused only when it matches."""
        text = json.dumps({"row": self.row.behaviour(), "data": self.row.data_digests(), "spec": self.spec.to_dict()},
                          sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def job_key(row: str, task: str, episode: str) -> str:
    return f"{row}/{task}/{episode}"


@dataclass(frozen=True)
class Suite:
    name: str
    path: Path
    description: str
    split: str
    settings: SuiteSettings
    plugins: tuple[str, ...]
    tasks: tuple[TaskEntry, ...]
    rows: tuple[RowConfig, ...]
    reference: tuple[ReferenceEntry, ...]
    skipped: tuple[SkippedRow, ...]
    episodes: Mapping[str, tuple[EpisodeSpec, ...]]  # per task, after the episode cap and max_steps override
    # per row, the modules defining its plug-ins' factories: a spawned worker imports them, so a name
    # registered on import (``learned`` by ``ogamus.learning``) means the same there as here
    row_plugins: Mapping[str, tuple[str, ...]] = field(default_factory=dict)

    def rows_for(self, task: str) -> list[RowConfig]:
        return [r for r in self.rows if r.tasks is None or task in r.tasks]

    def jobs(self, record: Path | str | None = None) -> list[Job]:
        """Every (task, episode, row), rows innermost: workers taking consecutive jobs share scenes."""
        jobs = []
        for task in self.tasks:
            rows = self.rows_for(task.name)
            for spec in self.episodes[task.name]:
                for row in rows:
                    where = None if record is None else str(Path(record) / row.name)
                    plugins = tuple(dict.fromkeys((*self.plugins, *self.row_plugins.get(row.name, ()))))
                    jobs.append(Job(row, task.name, spec, plugins, where))
        return jobs

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name, "path": str(self.path), "description": self.description, "split": self.split,
            "settings": self.settings.to_dict(), "plugins": list(self.plugins),
            "tasks": [t.to_dict() | {"loaded": len(self.episodes[t.name])} for t in self.tasks],
            "rows": [r.to_dict() for r in self.rows], "skipped": [s.to_dict() for s in self.skipped],
            "reference": [e.to_dict() for e in self.reference],
        }


# --------------------------------------------------------------------------- loading


def available_suites() -> list[str]:
    return shipped_names(SUITES)


def resolve_suite_path(source: str | Path) -> Path:
    """A suite file path, or a shipped suite's name (``"paper"`` -> the shipped ``suites/paper.json``)."""
    try:
        return resolve_shipped(source, SUITES, "suite")
    except ConfigError as exc:
        raise SuiteError(str(source), [str(exc)]) from None


def load_suite(
    source: str | Path,
    *,
    split: str | None = None,
    episodes: int | None = None,
    max_steps: int | None = None,
    rows: Sequence[str] | None = None,
    tasks: Sequence[str] | None = None,
) -> Suite:
    """Read, validate and expand a suite; keyword arguments override its settings (the command line's)."""
    path = resolve_suite_path(source)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise SuiteError(str(path), [f"cannot read the file: {exc.strerror or exc}"]) from exc
    except json.JSONDecodeError as exc:
        raise SuiteError(str(path), [f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"]) from exc
    return parse_suite(data, path, split=split, episodes=episodes, max_steps=max_steps, rows=rows, tasks=tasks)


def parse_suite(
    data: Any,
    path: Path,
    *,
    split: str | None = None,
    episodes: int | None = None,
    max_steps: int | None = None,
    rows: Sequence[str] | None = None,
    tasks: Sequence[str] | None = None,
) -> Suite:
    """Validate a decoded suite (``path`` locates relative task files); one ``SuiteError`` lists every problem."""
    problems: list[str] = []
    where = str(path)
    if not isinstance(data, Mapping):
        raise SuiteError(where, [f"expected a JSON object at the top level, got {type(data).__name__}"])
    _unknown_keys(data, _TOP_KEYS, "suite", problems)
    if data.get("format") != SUITE_FORMAT:
        problems.append(f"'format' must be {SUITE_FORMAT!r}, got {data.get('format')!r}")
    if data.get("version") != SUITE_VERSION:
        problems.append(f"'version' must be {SUITE_VERSION} (the only suite version this code reads), "
                        f"got {data.get('version')!r}")
    name = _string(data, "name", "suite", problems, required=True, pattern=True)
    description = _string(data, "description", "suite", problems) or ""
    for label, value in (("--episodes", episodes), ("--max-steps", max_steps)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
            problems.append(f"{label} must be a positive integer, got {value!r}")
    if split is not None and not _NAME.fullmatch(split):
        problems.append(f"split must be a plain name such as 'test', got {split!r}")
    chosen_split = split if split is not None else _string(data, "split", "suite", problems) or "test"
    settings = _settings(data.get("settings", {}), problems)
    plugins = _plugins(data.get("plugins", []), problems)
    task_entries = _tasks(data.get("tasks"), path.parent, chosen_split, problems)
    task_names = [t.name for t in task_entries]
    row_list, skipped, row_modules = _rows(data.get("rows"), task_names, settings.seed, problems)
    all_row_names = [r.name for r in row_list] + [s.name for s in skipped]
    listed = [r["name"] for r in data.get("rows") or [] if isinstance(r, Mapping) and isinstance(r.get("name"), str)]
    reference = _reference(data.get("reference", []), path, task_names, listed, problems)

    if tasks is not None:
        unknown = [t for t in tasks if t not in task_names]
        if unknown:
            problems.append(f"--tasks names {unknown}, which the suite does not have; it has {task_names}")
        task_entries = [t for t in task_entries if t.name in tasks]
    if rows is not None:
        unknown = [r for r in rows if r not in all_row_names]
        if unknown:
            problems.append(f"--rows names {unknown}, which the suite does not have; it has {all_row_names}")
        row_list = [r for r in row_list if r.name in rows]
        skipped = [s for s in skipped if s.name in rows]
    if not problems and not row_list:
        problems.append("no row left to run" + (f" (skipped: {[s.name for s in skipped]})" if skipped else ""))
    if not problems and not task_entries:
        problems.append("no task left to run")
    if problems:  # task files are read only once the suite itself is sound
        raise SuiteError(where, problems)

    loaded: dict[str, tuple[EpisodeSpec, ...]] = {}
    for task in task_entries:
        specs = _load_task_file(task, problems)
        cap = episodes if episodes is not None else task.episodes if task.episodes is not None else settings.episodes
        steps = (max_steps if max_steps is not None else task.max_steps if task.max_steps is not None
                 else settings.max_steps)
        chosen = specs[:cap] if cap is not None else specs
        if steps is not None:
            chosen = [replace(s, max_steps=steps) for s in chosen]
        loaded[task.name] = tuple(chosen)
    if problems:
        raise SuiteError(where, problems)
    chosen_tasks = {t.name for t in task_entries}
    return Suite(
        name=str(name), path=path, description=description, split=chosen_split,
        settings=replace(settings, episodes=episodes if episodes is not None else settings.episodes,
                         max_steps=max_steps if max_steps is not None else settings.max_steps),
        plugins=plugins, tasks=tuple(task_entries), rows=tuple(row_list),
        reference=tuple(e for e in reference if e.task in chosen_tasks), skipped=tuple(skipped), episodes=loaded,
        row_plugins={r.name: row_modules.get(r.name, ()) for r in row_list},
    )


def import_plugins(modules: Sequence[str]) -> None:
    """Import the modules that register plug-ins; an import failure is a suite problem, not a skip."""
    import importlib

    for module in modules:
        importlib.import_module(module)


# --------------------------------------------------------------------------- sections


def _unknown_keys(obj: Mapping[str, Any], allowed: frozenset[str], where: str, problems: list[str]) -> None:
    unknown = sorted(k for k in obj if k not in allowed)
    if unknown:
        problems.append(f"{where}: unknown key(s) {unknown}; expected some of {sorted(allowed)}")


def _string(obj: Mapping[str, Any], key: str, where: str, problems: list[str], *, required: bool = False,
            pattern: bool = False) -> str | None:
    if key not in obj:
        if required:
            problems.append(f"{where}: missing {key!r}")
        return None
    value = obj[key]
    if not isinstance(value, str) or not value.strip():
        problems.append(f"{where}: {key!r} must be a non-empty string, got {value!r}")
        return None
    if pattern and not _NAME.fullmatch(value):
        problems.append(f"{where}: {key!r} must be a plain name (letters, digits, '_', '.', '-'), got {value!r}")
        return None
    return value


def _count(obj: Mapping[str, Any], key: str, where: str, problems: list[str]) -> int | None:
    value = obj.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        problems.append(f"{where}: {key!r} must be a positive integer or null, got {value!r}")
        return None
    return value


def _integer(obj: Mapping[str, Any], key: str, where: str, problems: list[str], default: int) -> int:
    value = obj.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int):
        problems.append(f"{where}: {key!r} must be an integer, got {value!r}")
        return default
    return value


def _settings(raw: Any, problems: list[str]) -> SuiteSettings:
    if not isinstance(raw, Mapping):
        problems.append(f"settings: expected an object, got {type(raw).__name__}")
        return SuiteSettings()
    _unknown_keys(raw, _SETTINGS_KEYS, "settings", problems)
    return SuiteSettings(_count(raw, "episodes", "settings", problems), _count(raw, "max_steps", "settings", problems),
                         _integer(raw, "seed", "settings", problems, 0))


def _plugins(raw: Any, problems: list[str]) -> tuple[str, ...]:
    if not isinstance(raw, list) or not all(isinstance(m, str) and m for m in raw):
        problems.append(f"plugins: expected a list of module names, got {raw!r}")
        return ()
    for module in raw:
        try:
            import_plugins([module])
        except ImportError as exc:
            problems.append(f"plugins: cannot import {module!r}: {exc}")
    return tuple(raw)


def _tasks(raw: Any, base: Path, split: str, problems: list[str]) -> list[TaskEntry]:
    if not isinstance(raw, list) or not raw:
        problems.append(f"tasks: expected a non-empty list of {{'name', 'file'}} objects, got {raw!r}")
        return []
    entries: list[TaskEntry] = []
    for i, item in enumerate(raw):
        where = f"tasks[{i}]"
        if not isinstance(item, Mapping):
            problems.append(f"{where}: expected an object, got {type(item).__name__}")
            continue
        if isinstance(item.get("name"), str):
            where = f"task {item['name']!r}"
        before = len(problems)
        _unknown_keys(item, _TASK_KEYS, where, problems)
        name = _string(item, "name", where, problems, required=True, pattern=True)
        template = _string(item, "file", where, problems, required=True)
        n = _count(item, "episodes", where, problems)
        steps = _count(item, "max_steps", where, problems)
        file = None
        if template is not None:
            try:
                file = Path(os.path.normpath(base / template.format(split=split)))
            except (KeyError, IndexError, ValueError) as exc:
                problems.append(f"{where}: 'file' {template!r} may use only the placeholder {{split}} ({exc!r})")
        if name is not None and any(e.name == name for e in entries):
            problems.append(f"{where}: task name {name!r} repeats")
        if len(problems) == before and name is not None and file is not None:
            entries.append(TaskEntry(name, file, n, steps))
    return entries


def _load_task_file(task: TaskEntry, problems: list[str]) -> list[EpisodeSpec]:
    from ogamus.sim.tasks import load_tasks

    if not task.file.is_file():
        folder = task.file.parent
        present = sorted(p.name for p in folder.glob("*.json")) if folder.is_dir() else []
        problems.append(f"task {task.name!r}: no task file at {task.file} (its folder has: "
                        f"{', '.join(present) or 'nothing'})")
        return []
    try:
        return load_tasks(task.file)
    except TaskFileError as exc:
        problems.extend(f"task {task.name!r}: {exc.path}: {p}" for p in exc.problems)
        return []


def _registry(kind: str) -> Any:
    from ogamus.belief.predictors import PREDICTORS
    from ogamus.mapping import EXPLORERS
    from ogamus.perception.detectors import DETECTORS

    return {"detector": DETECTORS, "predictor": PREDICTORS, "explorer": EXPLORERS}[kind]


def _plugin_problem(kind: str, name: str) -> tuple[str, bool] | None:
    """``(message, unregistered)`` when ``name`` is not a usable ``kind`` plug-in, else None."""
    registry = _registry(kind)
    if ":" in name:
        try:
            registry.factory(name)
        except RegistryError as exc:
            return str(exc), False
        return None
    if name not in registry:
        return f"{kind} {name!r} is not registered (registered: {', '.join(registry.names()) or '(none)'})", True
    return None


def _creation_problems(row: RowConfig) -> tuple[list[str], list[str], tuple[str, ...]]:
    """Build the row's plug-ins once, so a row that cannot run fails here and not in every episode.

    Returns ``(unavailable, wrong, modules)``: plug-ins that cannot be made as things stand (missing
    weights: an optional row is skipped for these), plug-ins whose arguments are wrong (always an
    error), and the modules defining the factories, which workers import so the names are registered there.
    """
    from ogamus.core.errors import PluginError

    unavailable: list[str] = []
    wrong: list[str] = []
    modules: list[str] = []
    for kind, name, args in (("detector", row.detector, row.detector_args),
                             ("predictor", row.predictor, row.predictor_args),
                             ("explorer", row.explorer, row.explorer_args)):
        registry = _registry(kind)
        try:
            modules.append(registry.factory(name).__module__)
            registry.create(name, **dict(args))
        except PluginError as exc:
            wrong.append(f"{kind} {name!r}: {exc}")
        except OgamusError as exc:
            unavailable.append(f"{kind} {name!r} cannot be created: {exc}")
    return unavailable, wrong, tuple(dict.fromkeys(m for m in modules if m))


def _rows(raw: Any, task_names: list[str], seed: int, problems: list[str]
          ) -> tuple[list[RowConfig], list[SkippedRow], dict[str, tuple[str, ...]]]:
    """The valid rows, the optional rows skipped, and per row the modules that register its plug-ins."""
    from ogamus.eval.baselines import agent_kind

    modules: dict[str, tuple[str, ...]] = {}
    if not isinstance(raw, list) or not raw:
        problems.append(f"rows: expected a non-empty list of row objects, got {raw!r}")
        return [], [], modules
    rows: list[RowConfig] = []
    skipped: list[SkippedRow] = []
    seen: set[str] = set()
    for i, item in enumerate(raw):
        where = f"rows[{i}]"
        if not isinstance(item, Mapping):
            problems.append(f"{where}: expected an object, got {type(item).__name__}")
            continue
        if isinstance(item.get("name"), str):
            where = f"row {item['name']!r}"
        row_problems: list[str] = []
        missing_plugins: list[str] = []
        _unknown_keys(item, _ROW_KEYS, where, row_problems)
        name = _string(item, "name", where, row_problems, required=True, pattern=True)
        if name is not None:
            if name in seen:
                row_problems.append(f"{where}: row name {name!r} repeats")
            seen.add(name)
        label = _string(item, "label", where, row_problems) or ""
        agent = _string(item, "agent", where, row_problems) or "ogamus"
        kind = None
        try:
            kind = agent_kind(agent)
        except RegistryError as exc:
            row_problems.append(f"{where}: {exc}")
        fields: dict[str, Any] = {}
        for key in ("agent_args", "detector_args", "predictor_args", "explorer_args"):
            value = item.get(key, {})
            if not isinstance(value, Mapping):
                row_problems.append(f"{where}: {key!r} must be an object, got {value!r}")
            else:
                fields[key] = dict(value)
        if kind is not None:
            if "agent_args" in fields:
                row_problems.extend(f"{where}: {p}" for p in kind.check_args(fields["agent_args"]))
            if not kind.perceives:
                given = sorted(k for k in item if k in _PERCEPTION_KEYS)
                if given:
                    row_problems.append(f"{where}: agent {agent!r} perceives nothing; {given} do not apply to it")
        for key, default in (("detector", "gt"), ("predictor", "gt"), ("explorer", "frontier")):
            value = _string(item, key, where, row_problems) or default
            fields[key] = value
            found = _plugin_problem(key, value) if kind is None or kind.perceives else None
            if found is not None:
                (missing_plugins if found[1] else row_problems).append(f"{where}: {found[0]}")
        epsilon = item.get("epsilon", 0.1)
        if isinstance(epsilon, bool) or not isinstance(epsilon, int | float) or not math.isfinite(epsilon):
            row_problems.append(f"{where}: 'epsilon' must be a number, got {epsilon!r}")
            epsilon = 0.1
        row_seed = _integer(item, "seed", where, row_problems, seed)
        optional = item.get("optional", False)
        if not isinstance(optional, bool):
            row_problems.append(f"{where}: 'optional' must be true or false, got {optional!r}")
        row_tasks = item.get("tasks")
        if row_tasks is not None:
            if not isinstance(row_tasks, list) or not all(isinstance(t, str) for t in row_tasks):
                row_problems.append(f"{where}: 'tasks' must be a list of task names, got {row_tasks!r}")
                row_tasks = None
            elif [t for t in row_tasks if t not in task_names]:
                row_problems.append(f"{where}: 'tasks' names unknown tasks "
                                    f"{[t for t in row_tasks if t not in task_names]}; the suite has {task_names}")
        if row_problems or name is None:
            problems.extend(row_problems + missing_plugins)
            continue
        row = RowConfig(
            name=name, label=label, agent=agent, agent_args=fields.get("agent_args", {}),
            detector=fields["detector"], detector_args=fields.get("detector_args", {}),
            predictor=fields["predictor"], predictor_args=fields.get("predictor_args", {}),
            explorer=fields["explorer"], explorer_args=fields.get("explorer_args", {}), epsilon=float(epsilon),
            seed=row_seed, optional=bool(optional), tasks=None if row_tasks is None else tuple(row_tasks),
        )
        if not missing_plugins and kind is not None and kind.perceives:
            try:
                row.agent_config()
            except ConfigError as exc:
                problems.append(f"{where}: {exc}")
                continue
            unavailable, wrong, modules[name] = _creation_problems(row)
            problems.extend(f"{where}: {p}" for p in wrong)
            missing_plugins.extend(f"{where}: {p}" for p in unavailable)
            if wrong:
                continue
        if missing_plugins:
            if optional:
                skipped.append(SkippedRow(name, "; ".join(p.split(": ", 1)[1] for p in missing_plugins)))
            else:
                problems.extend(missing_plugins)
            continue
        rows.append(row)
    return rows, skipped, modules


def _reference(raw: Any, path: Path, task_names: list[str], row_names: list[str],
               problems: list[str]) -> list[ReferenceEntry]:
    if isinstance(raw, str):  # the reference of another suite file
        try:
            other = path.parent / raw if (path.parent / raw).is_file() else resolve_suite_path(raw)
            data = json.loads(other.read_text(encoding="utf-8"))
        except (SuiteError, OSError, json.JSONDecodeError) as exc:
            problems.append(f"reference: cannot read the reference of suite {raw!r}: {exc}")
            return []
        raw = data.get("reference", []) if isinstance(data, Mapping) else None
        if isinstance(raw, str):
            problems.append(f"reference: suite {str(other)!r} refers on to {raw!r}; give a list there")
            return []
    if not isinstance(raw, list):
        problems.append(f"reference: expected a list of entries or a suite name, got {type(raw).__name__}")
        return []
    entries = []
    for i, item in enumerate(raw):
        where = f"reference[{i}]"
        if not isinstance(item, Mapping):
            problems.append(f"{where}: expected an object, got {type(item).__name__}")
            continue
        before = len(problems)
        _unknown_keys(item, _REFERENCE_KEYS, where, problems)
        task = _string(item, "task", where, problems, required=True)
        label = _string(item, "label", where, problems, required=True)
        source = _string(item, "source", where, problems) or ""
        row = item.get("row")
        if task is not None and task not in task_names:
            problems.append(f"{where}: task {task!r} is not one of the suite's tasks {task_names}")
        if row is not None and row not in row_names:
            problems.append(f"{where}: row {row!r} is not one of the suite's rows {row_names} (null for none)")
        values = item.get("values")
        if not isinstance(values, Mapping) or not values:
            problems.append(f"{where}: 'values' must be a non-empty object of metric: number, got {values!r}")
            values = {}
        for key, value in values.items():
            if key not in REFERENCE_METRICS:
                problems.append(f"{where}: unknown metric {key!r}; expected some of {list(REFERENCE_METRICS)}")
            elif isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) or value < 0:
                problems.append(f"{where}: {key} must be a non-negative number, got {value!r}")
        if len(problems) == before and task is not None and label is not None:
            entries.append(ReferenceEntry(task, row, label, source, {k: float(v) for k, v in values.items()}))
    return entries

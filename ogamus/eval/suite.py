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
  its settings: every other key but ``name``, ``label``, ``agent_args``, ``optional`` and ``tasks`` is a field
  of ``AgentConfig`` (plug-ins and their args, ``epsilon``, ``planner_timeout``, ``map``, ``executive``, ...;
  ``seed`` defaults to the settings' seed), and the row holds the ``AgentConfig`` they make. A row marked
  ``"optional"`` whose plug-in is not registered is skipped with a note instead of failing the suite (the
  learned detector arrives later than the harness).
* ``plugins`` lists modules imported (here and in every worker) before plug-in names are checked, for
  plug-ins that register themselves on import.
* ``reference`` holds published figures to print beside ours: either a list of entries or the name
  of another suite whose reference to use. ``row`` says which of our rows the figure compares with
  (``null``: no counterpart here).

``load_suite`` validates everything, the task files included, before anything runs: one
``SuiteError`` (a ``ConfigError``) lists every problem: the file against ``datasets/schemas/suite.schema.json``
(which a suite may name under ``"$schema"``, for editors; it is ignored), then what a schema cannot say:
plug-in and agent names, each plug-in's settings against its config type, the row's ``AgentConfig``, repeated
names, the task files, and the reference's tasks, rows and metrics.

A stored result is reused only when its ``Job.fingerprint`` matches: it covers the row's whole
``AgentConfig`` (``config_to_dict``), the data files its plug-ins read, the episode and the code version.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ogamus.core.config import FORMAT_KEY, config_from_dict, config_problems, config_to_dict
from ogamus.core.data import SUITES, resolve_shipped, shipped, shipped_names
from ogamus.core.errors import ConfigError, OgamusError, RegistryError, TaskFileError
from ogamus.core.schemas import SUITE_SCHEMA, schema_problems
from ogamus.core.types import EpisodeSpec
from ogamus.core.version import code_version

if TYPE_CHECKING:
    from ogamus.agent.agent import AgentConfig

SUITE_FORMAT = "ogamus.suite"  # the suite schema's "format" and "version" constants
SUITE_VERSION = 1
SUITES_DIR = shipped(SUITES)

# metrics a reference figure may give, and the report's columns
REFERENCE_METRICS: tuple[str, ...] = ("success", "dts", "spl", "soft_spl", "steps", "P_C", "R_C", "P_Y", "R_Y",
                                      "planner_calls_per_step", "success_robothor")

_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
# a row's own keys; every other key of a row is an AgentConfig field
ROW_KEYS = frozenset({"name", "label", "agent", "agent_args", "optional", "tasks"})
# what a row's report line and its recordings' run config show of its AgentConfig (other fields: when not default)
_SHOWN = ("detector", "detector_args", "predictor", "predictor_args", "explorer", "explorer_args", "epsilon")
PLUGIN_KINDS = ("detector", "predictor", "explorer", "planner")


def agent_fields() -> tuple[str, ...]:
    """The ``AgentConfig`` fields a row may set (``seed`` too)."""
    from ogamus.agent.agent import AgentConfig

    return tuple(f.name for f in dataclasses.fields(AgentConfig))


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
    """One row of the report: an agent and its settings. Picklable; workers build the agent from it.

    ``agent_config`` is what the OGAMUS agent runs with; an agent that perceives nothing (``random``) reads only
    its ``seed``, and the row's ``agent_args``."""

    name: str
    agent_config: AgentConfig
    label: str = ""
    agent: str = "ogamus"
    agent_args: Mapping[str, Any] = field(default_factory=dict)
    optional: bool = False
    tasks: tuple[str, ...] | None = None  # None: every task of the suite

    @property
    def title(self) -> str:
        return self.label or self.name

    @property
    def seed(self) -> int:
        return self.agent_config.seed

    @property
    def perceives(self) -> bool:
        from ogamus.eval.baselines import agent_kind

        return agent_kind(self.agent).perceives

    def behaviour(self) -> dict[str, Any]:
        """What changes the episodes (not the label), for the report and the recordings' run config: the plug-ins
        and epsilon, and any other ``AgentConfig`` field the row sets to other than its default."""
        from ogamus.agent.agent import AgentConfig

        out: dict[str, Any] = {"agent": self.agent, "agent_args": dict(self.agent_args), "seed": self.seed}
        if self.perceives:
            settings = config_to_dict(self.agent_config)
            defaults = config_to_dict(AgentConfig())
            out.update({k: settings[k] for k in _SHOWN})
            out.update({k: v for k, v in settings.items() if k not in out and k != FORMAT_KEY and v != defaults[k]})
        return out

    def identity(self) -> dict[str, Any]:
        """Everything of the row that determines its episodes: the agent, its args and the whole ``AgentConfig``
        (every field, nested ones too: a field added later counts without anyone listing it here)."""
        return {"agent": self.agent, "agent_args": dict(self.agent_args),
                "agent_config": config_to_dict(self.agent_config)}

    def data_digests(self) -> dict[str, str]:
        """Digests of the files (weights) the row's plug-ins read: retrained weights make new results."""
        from ogamus.belief.predictors import PREDICTORS
        from ogamus.mapping import EXPLORERS
        from ogamus.perception.detectors import DETECTORS

        if not self.perceives:
            return {}
        cfg = self.agent_config
        found = {"detector": DETECTORS.data_digest(cfg.detector, cfg.detector_args),
                 "predictor": PREDICTORS.data_digest(cfg.predictor, cfg.predictor_args),
                 # the semantic explorer's priors table (explorers without data files digest as None)
                 "explorer": EXPLORERS.data_digest(cfg.explorer, cfg.explorer_args)}
        if cfg.executive.inspect_likely > 0.0:  # the inspections read the shipped priors table too
            found["priors"] = EXPLORERS.data_digest("semantic", {})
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
        return config_to_dict(self)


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
        return config_to_dict(self)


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
        """Digest of everything that determines the episode (the row's whole agent config, the data its plug-ins
        read, the episode, the code version): a stored result is reused only when it matches."""
        return fingerprint(self.row, self.spec)


def fingerprint(row: RowConfig, spec: EpisodeSpec, code: str | None = None) -> str:
    """``Job.fingerprint`` of ``row`` on ``spec``; ``code``: the code version (None: this code's)."""
    text = json.dumps({"row": row.identity(), "data": row.data_digests(), "spec": spec.to_dict(),
                       "code": code_version() if code is None else code}, sort_keys=True)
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
    where = str(path)
    if not isinstance(data, Mapping):
        raise SuiteError(where, [f"expected a JSON object at the top level, got {type(data).__name__}"])
    found = schema_problems(data, SUITE_SCHEMA, _owner(data))
    problems = [message for _, message in found]
    bad = _Flawed(at for at, _ in found)
    name = data.get("name") if not bad.at("name") else None
    description = str(data.get("description", "")) if not bad.at("description") else ""
    for label, value in (("--episodes", episodes), ("--max-steps", max_steps)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
            problems.append(f"{label} must be a positive integer, got {value!r}")
    if split is not None and not _NAME.fullmatch(split):
        problems.append(f"split must be a plain name such as 'test', got {split!r}")
    chosen_split = split if split is not None else (
        str(data["split"]) if "split" in data and not bad.at("split") else "test")
    settings = _settings(data.get("settings", {}), bad)
    plugins = _plugins(data.get("plugins", []), bad, problems)
    task_entries = _tasks(data.get("tasks"), bad, path.parent, chosen_split, problems)
    task_names = [t.name for t in task_entries]
    row_list, skipped, row_modules = _rows(data.get("rows"), bad, task_names, settings.seed, problems)
    all_row_names = [r.name for r in row_list] + [s.name for s in skipped]
    listed = [r["name"] for r in _items(data.get("rows")) if isinstance(r, Mapping) and isinstance(r.get("name"), str)]
    reference = _reference(data.get("reference", []), bad, path, task_names, listed, problems)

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


class _Flawed:
    """Where the schema found problems: a section or item flawed there is not built (its problems are listed)."""

    def __init__(self, places: Iterable[tuple[str | int, ...]]) -> None:
        self._places = [tuple(p) for p in places]

    def at(self, *prefix: str | int) -> bool:
        """A problem at ``prefix`` or inside it."""
        return any(p[:len(prefix)] == prefix for p in self._places)


def _owner(data: Mapping[str, Any]) -> Any:
    """Names a problem's place as the loaders always have: ``row 'gt'``, ``tasks[2]``, ``settings``, ``suite``."""

    def where(at: tuple[str | int, ...]) -> tuple[str, tuple[str | int, ...]]:
        if len(at) >= 2 and at[0] in ("rows", "tasks") and isinstance(at[1], int):
            item = data[str(at[0])][at[1]]
            name = item.get("name") if isinstance(item, Mapping) else None
            if isinstance(name, str):
                return f"{'row' if at[0] == 'rows' else 'task'} {name!r}", at[2:]
            return f"{at[0]}[{at[1]}]", at[2:]
        if len(at) >= 2 and at[0] == "reference" and isinstance(at[1], int):
            return f"reference[{at[1]}]", at[2:]
        if at[:1] == ("settings",):
            return "settings", at[1:]
        return "suite", at

    return where


def _items(raw: Any) -> list[Any]:
    return list(raw) if isinstance(raw, list) else []


def _settings(raw: Any, bad: _Flawed) -> SuiteSettings:
    if bad.at("settings") or not isinstance(raw, Mapping):
        return SuiteSettings()
    return SuiteSettings(raw.get("episodes"), raw.get("max_steps"), raw.get("seed", 0))


def _plugins(raw: Any, bad: _Flawed, problems: list[str]) -> tuple[str, ...]:
    if bad.at("plugins") or not isinstance(raw, list):
        return ()
    for module in raw:
        try:
            import_plugins([module])
        except ImportError as exc:
            problems.append(f"plugins: cannot import {module!r}: {exc}")
    return tuple(raw)


def _tasks(raw: Any, bad: _Flawed, base: Path, split: str, problems: list[str]) -> list[TaskEntry]:
    entries: list[TaskEntry] = []
    if bad.at("tasks") and not isinstance(raw, list):
        return entries
    for i, item in enumerate(_items(raw)):
        if bad.at("tasks", i) or not isinstance(item, Mapping):
            continue
        name, template = str(item["name"]), str(item["file"])
        where = f"task {name!r}"
        try:
            file = Path(os.path.normpath(base / template.format(split=split)))
        except (KeyError, IndexError, ValueError) as exc:
            problems.append(f"{where}: 'file' {template!r} may use only the placeholder {{split}} ({exc!r})")
            continue
        if any(e.name == name for e in entries):
            problems.append(f"{where}: task name {name!r} repeats")
            continue
        entries.append(TaskEntry(name, file, item.get("episodes"), item.get("max_steps")))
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
    from ogamus.planning import PLANNERS

    return {"detector": DETECTORS, "predictor": PREDICTORS, "explorer": EXPLORERS, "planner": PLANNERS}[kind]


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


def _plugins_of(config: AgentConfig) -> list[tuple[str, str, Mapping[str, Any]]]:
    """``(kind, name, args)`` of every plug-in the agent makes (the planner takes no args)."""
    return [("detector", config.detector, config.detector_args), ("predictor", config.predictor, config.predictor_args),
            ("explorer", config.explorer, config.explorer_args), ("planner", config.planner, {})]


def _settings_problems(config: AgentConfig) -> list[str]:
    """Every plug-in's args checked against its config type, as the registry checks them when it makes it."""
    return [p for kind, name, args in _plugins_of(config) for p in _registry(kind).config_problems(name, args)]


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
    for kind, name, args in _plugins_of(row.agent_config):
        registry = _registry(kind)
        try:
            modules.append(registry.factory(name).__module__)
            registry.create(name, **dict(args))
        except PluginError as exc:
            wrong.append(f"{kind} {name!r}: {exc}")
        except OgamusError as exc:
            unavailable.append(f"{kind} {name!r} cannot be created: {exc}")
    return unavailable, wrong, tuple(dict.fromkeys(m for m in modules if m))


def _agent_config(item: Mapping[str, Any], seed: int, where: str, problems: list[str]) -> AgentConfig | None:
    """The row's ``AgentConfig`` from its fields, checked as plug-in settings are: every field named in the row,
    nested ``map`` and ``executive`` too (the rest keep AgentConfig's defaults); None with its problems added."""
    from ogamus.agent.agent import AgentConfig

    fields = {k: item[k] for k in agent_fields() if k in item}
    fields.setdefault("seed", seed)
    found = config_problems(AgentConfig, fields)
    if found:
        problems.extend(f"{where}: {p}" for p in found)
        return None
    try:
        return config_from_dict(AgentConfig, fields, where, strict=True)
    except ConfigError as exc:
        problems.append(str(exc))
        return None


def _rows(raw: Any, bad: _Flawed, task_names: list[str], seed: int, problems: list[str]
          ) -> tuple[list[RowConfig], list[SkippedRow], dict[str, tuple[str, ...]]]:
    """The valid rows, the optional rows skipped, and per row the modules that register its plug-ins."""
    from ogamus.eval.baselines import agent_kind

    modules: dict[str, tuple[str, ...]] = {}
    rows: list[RowConfig] = []
    skipped: list[SkippedRow] = []
    seen: set[str] = set()
    own = agent_fields()
    for i, item in enumerate(_items(raw)):
        if not isinstance(item, Mapping):
            continue  # the schema said so
        flawed = bad.at("rows", i)
        name = item.get("name") if isinstance(item.get("name"), str) and not bad.at("rows", i, "name") else None
        where = f"row {name!r}" if name is not None else f"rows[{i}]"
        row_problems: list[str] = []
        missing_plugins: list[str] = []
        if name is not None:
            if name in seen:
                row_problems.append(f"{where}: row name {name!r} repeats")
            seen.add(name)
        agent = item.get("agent", "ogamus")
        kind = None
        if isinstance(agent, str) and not bad.at("rows", i, "agent"):
            try:
                kind = agent_kind(agent)
            except RegistryError as exc:
                row_problems.append(f"{where}: {exc}")
        agent_args = item.get("agent_args", {})
        if kind is not None and isinstance(agent_args, Mapping):
            row_problems.extend(f"{where}: {p}" for p in kind.check_args(agent_args))
        if kind is not None and not kind.perceives:
            given = sorted(k for k in item if k in own and k != "seed")
            if given:
                row_problems.append(f"{where}: agent {agent!r} perceives nothing; {given} do not apply to it")
        if kind is None or kind.perceives:
            defaults = {"detector": "gt", "predictor": "gt", "explorer": "frontier", "planner": "fast-downward"}
            for key in PLUGIN_KINDS:
                value = item.get(key, defaults[key])
                found = _plugin_problem(key, value) if isinstance(value, str) and not bad.at("rows", i, key) else None
                if found is not None:
                    (missing_plugins if found[1] else row_problems).append(f"{where}: {found[0]}")
        row_tasks = item.get("tasks")
        if isinstance(row_tasks, list) and not bad.at("rows", i, "tasks"):
            unknown = [t for t in row_tasks if t not in task_names]
            if unknown:
                row_problems.append(f"{where}: 'tasks' names unknown tasks {unknown}; the suite has {task_names}")
        if flawed or row_problems or name is None or kind is None:
            problems.extend(row_problems + missing_plugins)
            continue
        config = _agent_config(item, seed, where, problems)
        if config is None:
            continue
        row = RowConfig(name=name, agent_config=config, label=str(item.get("label", "")), agent=str(agent),
                        agent_args=dict(agent_args), optional=bool(item.get("optional", False)),
                        tasks=None if row_tasks is None else tuple(row_tasks))
        if not missing_plugins and kind.perceives:
            wrong = _settings_problems(config)
            if wrong:
                problems.extend(f"{where}: {p}" for p in wrong)
                continue
            unavailable, wrong, modules[name] = _creation_problems(row)
            problems.extend(f"{where}: {p}" for p in wrong)
            missing_plugins.extend(f"{where}: {p}" for p in unavailable)
            if wrong:
                continue
        if missing_plugins:
            if row.optional:
                skipped.append(SkippedRow(name, "; ".join(p.split(": ", 1)[1] for p in missing_plugins)))
            else:
                problems.extend(missing_plugins)
            continue
        rows.append(row)
    return rows, skipped, modules


def _reference(raw: Any, bad: _Flawed, path: Path, task_names: list[str], row_names: list[str],
               problems: list[str]) -> list[ReferenceEntry]:
    if bad.at("reference") and not isinstance(raw, list):
        return []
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
            problems.append(f"reference: suite {str(other)!r} has no list of reference entries, got {raw!r}")
            return []
        found = schema_problems({"reference": raw}, SUITE_SCHEMA, lambda at: (
            (f"reference[{at[1]}] of suite {str(other)!r}", at[2:]) if len(at) >= 2 else ("suite", at)))
        found = [(at, m) for at, m in found if at[:1] == ("reference",)]
        problems.extend(m for _, m in found)
        bad = _Flawed(at for at, _ in found)
    entries = []
    for i, item in enumerate(_items(raw)):
        if not isinstance(item, Mapping):
            continue
        where = f"reference[{i}]"
        before = len(problems)
        task, row, values = item.get("task"), item.get("row"), item.get("values")
        if isinstance(task, str) and task not in task_names:
            problems.append(f"{where}: task {task!r} is not one of the suite's tasks {task_names}")
        if isinstance(row, str) and row not in row_names:
            problems.append(f"{where}: row {row!r} is not one of the suite's rows {row_names} (null for none)")
        for key in values if isinstance(values, Mapping) else ():
            if key not in REFERENCE_METRICS:
                problems.append(f"{where}: unknown metric {key!r}; expected some of {list(REFERENCE_METRICS)}")
        if len(problems) == before and not bad.at("reference", i):
            assert isinstance(task, str) and isinstance(values, Mapping)  # the schema passed them
            entries.append(ReferenceEntry(task, row, item["label"], item.get("source", ""),
                                          {k: float(v) for k, v in values.items()}))
    return entries

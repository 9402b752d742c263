"""Plug-ins by name: one small registry type shared by detectors, predictors, explorers, planners.

A plug-in is selected by a registered name (``"gt"``) or by ``"module:attr"`` naming a class or
factory in the user's own code. Keyword config is passed to the factory. The live agent and replay
use the same registries, so a name means the same thing in both.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Generic, TypeVar

from ogamus.core.errors import OgamusError, PluginError, RegistryError

T = TypeVar("T")


class Registry(Generic[T]):
    """Maps names to factories producing a ``T``. Duplicate names raise ``RegistryError``."""

    def __init__(self, kind: str, check: Callable[[object], bool] | None = None) -> None:
        self.kind = kind
        self._factories: dict[str, Callable[..., T]] = {}
        self._data_files: dict[str, Callable[..., Sequence[Path]]] = {}
        self._check = check

    def register(self, name: str) -> Callable[[Callable[..., T]], Callable[..., T]]:
        """Decorator: ``@DETECTORS.register("gt")`` above a class or factory function."""

        def add(factory: Callable[..., T]) -> Callable[..., T]:
            self.add(name, factory)
            return factory

        return add

    def add(self, name: str, factory: Callable[..., T],
            data_files: Callable[..., Sequence[Path]] | None = None) -> None:
        """``data_files(**config)``: the files (weights) an instance built with ``config`` reads, so that
        results can say which data made them (``data_digest``)."""
        if not name or ":" in name:
            raise RegistryError(f"{self.kind} name must be non-empty and contain no ':', got {name!r}")
        if name in self._factories:
            raise RegistryError(f"{self.kind} {name!r} is already registered ({self._factories[name]!r})")
        self._factories[name] = factory
        if data_files is not None:
            self._data_files[name] = data_files

    def data_digest(self, spec: str, config: Mapping[str, Any]) -> str | None:
        """SHA-256 over the data files ``spec`` built with ``config`` reads; None when it declares none.
        A missing file digests as its path, so creating the plug-in later still reports it clearly."""
        files = self._data_files.get(spec)
        if files is None:
            return None
        digest = hashlib.sha256()
        for path in files(**config):
            if path.is_file():
                stat = path.stat()
                digest.update(_file_digest(path.resolve(), stat.st_mtime_ns, stat.st_size).encode())
            else:
                digest.update(f"missing {path}".encode())
        return digest.hexdigest()[:16]

    def names(self) -> list[str]:
        return sorted(self._factories)

    def __contains__(self, name: object) -> bool:
        return name in self._factories

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def factory(self, spec: str) -> Callable[..., T]:
        """The factory for a registered name or a ``module:attr`` reference."""
        if ":" in spec:
            return resolve_reference(spec, self.kind)
        try:
            return self._factories[spec]
        except KeyError:
            raise RegistryError(
                f"unknown {self.kind} {spec!r}; registered: {', '.join(self.names()) or '(none)'}; "
                f"or give 'module:attr' of your own class"
            ) from None

    def create(self, spec: str, **config: Any) -> T:
        """Instantiate ``spec`` with keyword ``config``; checks the result against the protocol."""
        factory = self.factory(spec)
        try:
            instance = factory(**config)
        except TypeError as exc:
            raise PluginError(f"{self.kind} {spec!r} does not accept config {config!r}: {exc}") from exc
        except OgamusError:
            raise  # already says what is wrong (missing weights, bad config values, ...)
        except Exception as exc:  # a user's constructor failing: say whose, keep the cause chained
            raise PluginError(f"{self.kind} {spec!r} raised while being created: {type(exc).__name__}: {exc}") from exc
        if self._check is not None and not self._check(instance):
            raise PluginError(
                f"{self.kind} {spec!r} produced {type(instance).__name__}, which does not follow the "
                f"{self.kind} protocol"
            )
        return instance


@functools.lru_cache(maxsize=64)
def _file_digest(path: Path, mtime_ns: int, size: int) -> str:  # keyed on mtime and size: a rewritten file re-hashes
    return hashlib.sha256(path.read_bytes()).hexdigest()


def resolve_reference(spec: str, kind: str = "plug-in") -> Callable[..., Any]:
    """Import ``module:attr`` (attr may be dotted) and return it; errors name what was missing."""
    module_name, _, attr_path = spec.partition(":")
    if not module_name or not attr_path:
        raise RegistryError(f"{kind} reference must look like 'module:attr', got {spec!r}")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise RegistryError(f"{kind} {spec!r}: cannot import module {module_name!r}: {exc} (is its folder on "
                            f"PYTHONPATH?)") from exc
    obj: Any = module
    for part in attr_path.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise RegistryError(f"{kind} {spec!r}: module {module_name!r} has no attribute {attr_path!r}") from None
    if not callable(obj):
        raise RegistryError(f"{kind} {spec!r} is a {type(obj).__name__}, expected a class or factory")
    return obj  # type: ignore[no-any-return]


def parse_config_args(pairs: list[str] | None) -> dict[str, Any]:
    """``["k=v", ...]`` from the CLI into a dict; values parsed as JSON when possible, else strings."""
    import json

    config: dict[str, Any] = {}
    for pair in pairs or []:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise RegistryError(f"config argument must look like key=value, got {pair!r}")
        try:
            config[key] = json.loads(value)
        except json.JSONDecodeError:
            config[key] = value
    return config

"""Semantic priors: where each object class is found, counted in the training scenes.

The table is data, not rules: ``ogamus priors build`` (``ogamus.eval.priors``) generates the training
split's scenes (seeds 0-999 only, never validation or test) and counts, per room type,

* ``rooms``: how many rooms of the type were generated,
* ``presence[room][cls]``: in how many of them at least one ``cls`` stands,
* ``instances[room][host]``: how many instances of each receptacle type there were,
* ``hosting[room][cls][host]``: how many of those instances held at least one ``cls``, directly or on
  something standing on them (an apple in a bowl on a table counts for the bowl and for the table:
  looking at the table shows the apple),
* ``direct[room][cls][host]``: how many ``cls`` rested directly on or in a ``host`` (for the record).

From the counts the explorer reads two things, both Laplace-smoothed so that a pair never counted is
improbable rather than impossible:

* ``host_chance(cls, host, room)``: the chance that one instance of ``host`` holds a ``cls``;
* ``room_posterior(seen)``: which room type the agent is in, from the classes it has seen there (naive
  Bayes over presence, the scene classifier of the OGAMUS reference reduced to counts).

This module reads the table and answers questions; it never imports the simulator (the mapping room may
read it). The shipped table is ``datasets/weights/priors.json``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ogamus.core.errors import ConfigError

PRIORS_FORMAT = "ogamus.priors"
PRIORS_VERSION = 1
SHIPPED_PRIORS = "priors.json"  # in the shipped weights folder

Counts = Mapping[str, int]


@dataclass(frozen=True)
class SemanticPriors:
    """Counts from the training scenes (see the module's docstring) and the chances derived from them."""

    rooms: Mapping[str, int]
    presence: Mapping[str, Counts]
    instances: Mapping[str, Counts]
    hosting: Mapping[str, Mapping[str, Counts]]
    direct: Mapping[str, Mapping[str, Counts]] = field(default_factory=dict)
    source: Mapping[str, Any] = field(default_factory=dict)  # how the table was made (layouts, seeds, code)
    smoothing: float = 0.5  # pseudo-count of each (chance, not-chance) outcome

    def __post_init__(self) -> None:
        problems: list[str] = []
        if not self.rooms:
            problems.append("rooms is empty (expected a count of rooms per room type)")
        for name, counts in self.rooms.items():
            if not isinstance(counts, int) or counts <= 0:
                problems.append(f"rooms[{name!r}] must be a positive integer, got {counts!r}")
        for part in ("presence", "instances", "hosting"):
            unknown = sorted(set(getattr(self, part)) - set(self.rooms))
            if unknown:
                problems.append(f"{part} names room types that rooms does not count: {unknown}")
        if not (math.isfinite(self.smoothing) and self.smoothing > 0):
            problems.append(f"smoothing must be a positive number, got {self.smoothing!r}")
        if problems:
            raise ConfigError("invalid semantic priors: " + "; ".join(problems))

    @property
    def room_types(self) -> tuple[str, ...]:
        return tuple(sorted(self.rooms))

    @property
    def host_types(self) -> frozenset[str]:
        """The receptacle types counted in some room type."""
        return frozenset(h for counts in self.instances.values() for h in counts)

    # ------------------------------------------------------------------ chances

    def presence_chance(self, cls: str, room: str) -> float:
        """P(a room of type ``room`` holds at least one ``cls``)."""
        n = self.rooms.get(room, 0)
        seen = self.presence.get(room, {}).get(cls, 0)
        a = self.smoothing
        return (seen + a) / (n + 2 * a)

    def host_chance(self, cls: str, host: str, room: str | None = None) -> float:
        """P(one instance of ``host`` holds a ``cls``), in ``room`` or pooled over every room type."""
        rooms = self.room_types if room is None else (room,)
        held = sum(self.hosting.get(r, {}).get(cls, {}).get(host, 0) for r in rooms)
        total = sum(self.instances.get(r, {}).get(host, 0) for r in rooms)
        a = self.smoothing
        # a host type never seen in the data: no evidence either way, so the chance of an unseen pair
        return (held + a) / (total + 2 * a) if total > 0 else a / (1 + 2 * a) / 100.0

    def expected_hosts(self, cls: str, room: str) -> float:
        """Expected number of receptacle instances holding a ``cls`` in one room of type ``room``."""
        n = self.rooms.get(room, 0)
        if n == 0:
            return 0.0
        return sum(self.hosting.get(room, {}).get(cls, {}).values()) / n

    def room_posterior(self, seen: Iterable[str], prior: Mapping[str, float] | None = None) -> dict[str, float]:
        """P(room type | the classes ``seen`` in it): naive Bayes over presence, uniform prior by default.

        Only what was seen counts: a class not seen yet may be in a corner not looked at."""
        types = self.room_types
        log = {r: math.log(prior[r]) if prior and prior.get(r, 0) > 0 else 0.0 for r in types}
        for cls in set(seen):
            for r in types:
                log[r] += math.log(self.presence_chance(cls, r))
        top = max(log.values())
        weights = {r: math.exp(v - top) for r, v in log.items()}
        total = sum(weights.values())
        return {r: w / total for r, w in weights.items()}

    # ------------------------------------------------------------------ (de)serialisation

    def to_dict(self) -> dict[str, Any]:
        def plain(m: Mapping[str, Any]) -> dict[str, Any]:
            return {k: plain(v) if isinstance(v, Mapping) else v for k, v in sorted(m.items())}

        return {"format": PRIORS_FORMAT, "version": PRIORS_VERSION, "source": plain(self.source),
                "smoothing": self.smoothing, "rooms": plain(self.rooms), "presence": plain(self.presence),
                "instances": plain(self.instances), "hosting": plain(self.hosting), "direct": plain(self.direct)}

    @staticmethod
    def from_dict(d: Mapping[str, Any], where: str = "semantic priors") -> SemanticPriors:
        if d.get("format") != PRIORS_FORMAT or d.get("version") != PRIORS_VERSION:
            raise ConfigError(f"{where}: expected format {PRIORS_FORMAT!r} version {PRIORS_VERSION}, got format "
                              f"{d.get('format')!r} version {d.get('version')!r}")
        missing = [k for k in ("rooms", "presence", "instances", "hosting") if not isinstance(d.get(k), dict)]
        if missing:
            raise ConfigError(f"{where}: expected objects under {missing}, got "
                              f"{[type(d.get(k)).__name__ for k in missing]}")
        return SemanticPriors(rooms=d["rooms"], presence=d["presence"], instances=d["instances"],
                              hosting=d["hosting"], direct=d.get("direct", {}), source=d.get("source", {}),
                              smoothing=float(d.get("smoothing", 0.5)))


_CACHE: dict[str, SemanticPriors] = {}


def load_priors(path: str | Path | None = None) -> SemanticPriors:
    """The table at ``path`` (default: the shipped ``weights/priors.json``); read once per process."""
    if path is None or str(path) == "":
        from ogamus.core.data import WEIGHTS, shipped

        path = shipped(WEIGHTS, SHIPPED_PRIORS)
    key = str(Path(path).resolve())
    if key not in _CACHE:
        try:
            data = json.loads(Path(path).read_text())
        except FileNotFoundError:
            raise ConfigError(f"no semantic priors at {str(path)!r} (expected a JSON table made by "
                              f"'ogamus priors build')") from None
        except json.JSONDecodeError as exc:
            raise ConfigError(f"semantic priors {str(path)!r} are not JSON: {exc}") from None
        if not isinstance(data, dict):
            raise ConfigError(f"semantic priors {str(path)!r}: expected a JSON object, got {type(data).__name__}")
        _CACHE[key] = SemanticPriors.from_dict(data, where=f"semantic priors {str(path)!r}")
    return _CACHE[key]

"""The failure ledger: which objects the agent failed on, from where, and when to leave one out.

Blame accumulates per object; at ``failures_to_leave_out`` the object drops out of plans, inspections and
set-downs. The ledger also remembers where the agent stood when it failed, so the next approach comes
from another side, and counts Puts that landed elsewhere, so the next one aims differently.
"""

from __future__ import annotations

import math
from collections import Counter

from ogamus.agent.config import ExecutiveConfig
from ogamus.core.types import Atom, Belief

Point = tuple[float, float]

SAME_PLACE = 0.3  # metres: two standing points nearer than this show the same view of an object


class FailureLedger:
    def __init__(self, config: ExecutiveConfig) -> None:
        self.config = config
        self.failures: Counter[str] = Counter()
        self.failed_from: dict[str, Point] = {}  # where the agent stood when it last failed on an object
        # where the last approach to an object failed or ended without it in view: the next comes from elsewhere
        self.avoid_from: dict[str, Point] = {}
        self.unseen_arrivals: Counter[str] = Counter()
        self.put_misses: Counter[str] = Counter()  # Puts on a receptacle that landed on something else
        self._last_unseen_arrival: tuple[str, int] | None = None  # (object, step)
        self._unseen_at: dict[str, Point] = {}  # where the agent stood at its last unseen arrival at an object
        self.step = 0
        self.left_at: dict[str, int] = {}  # object -> the step it was left out
        self.forgiven: set[str] = set()

    def tick(self, step: int) -> None:
        """A new step. An object left out ``forgive_after`` steps ago is taken back once: the map has grown
        since (a passage that was closed may be open), and the next approach comes from another side. Left out
        for good, a remote control that once found no path was never tried again in the 160 steps left,
        while the agent inspected every piece of furniture for another one."""
        self.step = step
        after = self.config.forgive_after
        if after <= 0:
            return
        for object_id, since in list(self.left_at.items()):
            if step - since >= after and object_id not in self.forgiven:
                self.forgiven.add(object_id)
                self.failures[object_id] = 0
                del self.left_at[object_id]

    def blame(self, object_id: str, standing_at: Point) -> None:
        """One failure on an object; the next approach comes from another side than ``standing_at``."""
        self._fail(object_id, 1)
        self.failed_from[object_id] = standing_at
        self.avoid_from[object_id] = standing_at

    def blame_carried(self, object_id: str) -> None:
        """A carried object that would not go down where planned is left out at once: set it down and try
        another instance (the receptacle is blamed only if that happens again)."""
        self.leave_out(object_id)

    def leave_out(self, object_id: str) -> None:
        """Leave ``object_id`` out at once (forgiven after ``forgive_after`` steps as blame is)."""
        self._fail(object_id, self.config.failures_to_leave_out)

    def _fail(self, object_id: str, count: int) -> None:
        was_out = self.left_out(object_id)
        self.failures[object_id] += count
        if not was_out and self.left_out(object_id):
            self.left_at[object_id] = self.step

    def left_out(self, object_id: str) -> bool:
        return self.failures[object_id] >= self.config.failures_to_leave_out

    def arrived(self, target_id: str, belief: Belief, standing_at: Point) -> bool:
        """An approach to ``target_id`` ended; True when it ended without the object in view and close once
        too often, and the object was blamed.

        Arriving again and again without the object in view means it is not where we think (or hidden from
        there): the plan would send us back for ever. A detector that misses it now and then (noisy,
        learned) is not given up on: the count restarts whenever the object is seen. Arrivals count once a
        step: the re-planned approach begins inside its goal region and ends at once, so one step's retries
        would otherwise use up every arrival without the agent having moved or looked again.

        Arriving unseen again where the last unseen arrival was, the next approach comes from another side:
        from the same standing point the agent sees what it saw (a book on a shelf that the board above hid
        was approached, not seen, turned from and turned to again, two steps an arrival for 18 steps). The
        first time it only looks again from there: a noisy detector misses a thing now and then, and walking
        round the target after every miss cost steps and episodes."""
        if {Atom("viewing", (target_id,)), Atom("close_to", (target_id,))} <= belief.state:
            self.unseen_arrivals[target_id] = 0
            self._unseen_at.pop(target_id, None)
            if target_id not in self.failed_from:
                self.avoid_from.pop(target_id, None)
            return False
        if self._last_unseen_arrival == (target_id, belief.step):
            return False
        self._last_unseen_arrival = (target_id, belief.step)
        before = self._unseen_at.get(target_id)
        if before is not None and math.dist(before, standing_at) < SAME_PLACE:
            self.avoid_from[target_id] = standing_at
        self._unseen_at[target_id] = standing_at
        self.unseen_arrivals[target_id] += 1
        if self.unseen_arrivals[target_id] < self.config.unseen_arrivals_to_give_up:
            return False
        self.unseen_arrivals[target_id] = 0
        self.blame(target_id, standing_at)
        return True

    def put_missed(self, receptacle: str, standing_at: Point) -> None:
        """A Put aimed at ``receptacle`` landed elsewhere: aim elsewhere next time, and after repeated
        misses try another receptacle."""
        self.put_misses[receptacle] += 1
        self.blame(receptacle, standing_at)

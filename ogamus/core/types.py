"""Value types shared by every room: observations, detections, beliefs, actions, step records.

Frames and units (fixed here once, used everywhere):

* **World / map frame**: right-handed, metres, ``z`` up, floor at ``z = 0``. The *map frame* is the
  agent's episode-start frame (origin at the start position on the floor, ``+x`` along the start
  heading), like GPS+compass. Everything the agent and the recorder see is in the map frame; ground
  truth is converted into it by the simulator. The simulator also reports the world pose.
* **Yaw** in degrees, counter-clockwise about ``+z`` from ``+x`` (``RotateLeft`` adds 30).
  **Horizon** in degrees, positive looking *down* (as in AI2-THOR), clamped to [-60, 60].
* **Camera frame**: OpenCV convention (``x`` right, ``y`` down, ``z`` forward). Depth is planar
  depth along the camera ``z`` in metres, float32, ``0`` where invalid.
* **Pixel boxes** ``(x0, y0, x1, y1)``, integers, ``x1``/``y1`` exclusive.
"""

from __future__ import annotations

import functools
import math
import operator
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, fields
from enum import StrEnum
from typing import Any, Protocol, TypeVar, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from ogamus.core.errors import ActionError

Vec3 = tuple[float, float, float]
Box = tuple[int, int, int, int]
C = TypeVar("C")


def pickled_by_fields(cls: type[C]) -> type[C]:
    """Pickle a frozen dataclass as its constructor and field values: half the time of the default (a state
    dict per instance), which counts where a step record crosses to the recorder's process every step."""
    values = operator.attrgetter(*(f.name for f in fields(cls)))  # type: ignore[arg-type]

    def reduce(self: C) -> tuple[Callable[..., C], tuple[Any, ...]]:
        return cls, values(self)

    cls.__reduce__ = reduce  # type: ignore[assignment,method-assign]
    return cls


# --------------------------------------------------------------------------- camera and pose


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of a ``width`` x ``height`` image."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @staticmethod
    def from_fov(width: int, height: int, fov_deg: float) -> Intrinsics:
        """Square pixels; ``fov_deg`` is the vertical field of view (= horizontal for square images)."""
        if not 1.0 <= fov_deg < 179.0:
            raise ValueError(f"field of view must be in [1, 179) degrees, got {fov_deg}")
        fy = (height / 2.0) / math.tan(math.radians(fov_deg) / 2.0)
        return Intrinsics(width, height, fy, fy, width / 2.0, height / 2.0)

    def matrix(self) -> NDArray[np.float64]:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def to_dict(self) -> dict[str, Any]:
        return {"width": self.width, "height": self.height, "fx": self.fx, "fy": self.fy,
                "cx": self.cx, "cy": self.cy}

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> Intrinsics:
        return Intrinsics(int(d["width"]), int(d["height"]), float(d["fx"]), float(d["fy"]),
                          float(d["cx"]), float(d["cy"]))


@dataclass(frozen=True)
class Pose:
    """Camera pose: position of the camera (metres) plus yaw and horizon (degrees), see module doc."""

    x: float
    y: float
    z: float
    yaw: float
    horizon: float

    @property
    def position(self) -> Vec3:
        return (self.x, self.y, self.z)

    def forward(self) -> NDArray[np.float64]:
        """Unit viewing direction in the parent frame."""
        yaw, hor = math.radians(self.yaw), math.radians(self.horizon)
        return np.array([math.cos(yaw) * math.cos(hor), math.sin(yaw) * math.cos(hor), -math.sin(hor)])

    def rotation(self) -> NDArray[np.float64]:
        """3x3 rotation whose columns are the camera axes (right, down, forward) in the parent frame.
        Read-only: one array per (yaw, horizon), shared by every caller."""
        return _rotation(self.yaw, self.horizon)

    def rotation_rows(self) -> tuple[tuple[float, float, float], ...]:
        """``rotation()`` as nested tuples of floats, for per-point arithmetic in plain Python."""
        return _rotation_rows(self.yaw, self.horizon)

    def camera_to_parent(self) -> NDArray[np.float64]:
        """4x4 homogeneous transform from the camera frame to the parent (map or world) frame."""
        t = np.eye(4)
        t[:3, :3] = self.rotation()
        t[:3, 3] = self.position
        return t

    def to_dict(self) -> dict[str, float]:
        return {"x": self.x, "y": self.y, "z": self.z, "yaw": self.yaw, "horizon": self.horizon}

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> Pose:
        return Pose(float(d["x"]), float(d["y"]), float(d["z"]), float(d["yaw"]), float(d["horizon"]))


@functools.lru_cache(maxsize=4096)
def _rotation(yaw_degrees: float, horizon_degrees: float) -> NDArray[np.float64]:
    # the agent turns in 30-degree steps: a handful of (yaw, horizon) pairs cover an episode, and a pose's
    # rotation is asked for once per projected point
    yaw, hor = math.radians(yaw_degrees), math.radians(horizon_degrees)
    f = (math.cos(yaw) * math.cos(hor), math.sin(yaw) * math.cos(hor), -math.sin(hor))
    r = (math.sin(yaw), -math.cos(yaw), 0.0)
    d = (f[1] * r[2] - f[2] * r[1], f[2] * r[0] - f[0] * r[2], f[0] * r[1] - f[1] * r[0])  # forward x right
    rotation = np.array([[r[0], d[0], f[0]], [r[1], d[1], f[1]], [r[2], d[2], f[2]]])
    rotation.setflags(write=False)
    return rotation


@functools.lru_cache(maxsize=4096)
def _rotation_rows(yaw_degrees: float, horizon_degrees: float) -> tuple[tuple[float, float, float], ...]:
    m = _rotation(yaw_degrees, horizon_degrees)
    return tuple((float(m[k, 0]), float(m[k, 1]), float(m[k, 2])) for k in range(3))


# --------------------------------------------------------------------------- symbols


@pickled_by_fields
@dataclass(frozen=True, order=True)
class Atom:
    """A ground atom such as ``(on tomato_1 pan_2)``."""

    predicate: str
    args: tuple[str, ...] = ()

    def __str__(self) -> str:
        return "(" + " ".join((self.predicate, *self.args)) + ")"

    def order(self) -> tuple[str, tuple[str, ...]]:
        """The sort key of atoms' own order (``sorted(atoms, key=Atom.order)``), compared as plain tuples:
        the same order as comparing the atoms, many times faster."""
        return (self.predicate, self.args)

    @staticmethod
    @functools.lru_cache(maxsize=1 << 16)
    def parse(text: str) -> Atom:
        """Inverse of ``str``: ``"(on a b)"`` -> ``Atom("on", ("a", "b"))``. Remembered: a recording's beliefs
        and ground truth spell the same atoms step after step, and an atom is immutable."""
        inner = text.strip()
        if not (inner.startswith("(") and inner.endswith(")")):
            raise ValueError(f"an atom looks like '(predicate arg ...)', got {text!r}")
        parts = inner[1:-1].split()
        if not parts:
            raise ValueError(f"an atom needs a predicate name, got {text!r}")
        return Atom(parts[0].lower(), tuple(parts[1:]))


# --------------------------------------------------------------------------- ground truth


@pickled_by_fields
@dataclass(frozen=True)
class GTObject:
    """One simulator object as ground truth sees it (map frame)."""

    id: str  # e.g. "apple_0": unique per scene, stable across steps
    type: str  # catalog type, lower case AI2-THOR class name
    mask_id: int  # value of this object in GroundTruth.instance_mask
    position: Vec3  # centre of the axis-aligned box, map frame
    aabb_min: Vec3
    aabb_max: Vec3
    openable: bool = False
    is_open: bool | None = None  # None when not openable
    openness: float = 0.0  # joint position normalised to [0, 1]
    pickupable: bool = False
    receptacle: bool = False
    parent: str | None = None  # id of the receptacle it rests on or in
    inside: bool = False  # True when the parent is an openable container it sits in
    held: bool = False
    visible_pixels: int = 0
    distance: float = math.inf  # horizontal distance from the agent, metres

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id, "type": self.type, "mask_id": self.mask_id, "position": list(self.position),
            "aabb_min": list(self.aabb_min), "aabb_max": list(self.aabb_max), "openable": self.openable,
            "is_open": self.is_open, "openness": self.openness, "pickupable": self.pickupable,
            "receptacle": self.receptacle, "parent": self.parent, "inside": self.inside, "held": self.held,
            "visible_pixels": self.visible_pixels,
            "distance": None if math.isinf(self.distance) else self.distance,
        }

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> GTObject:
        return GTObject(
            id=str(d["id"]), type=str(d["type"]), mask_id=int(d["mask_id"]),
            position=_vec3(d["position"]), aabb_min=_vec3(d["aabb_min"]), aabb_max=_vec3(d["aabb_max"]),
            openable=bool(d["openable"]), is_open=d["is_open"], openness=float(d["openness"]),
            pickupable=bool(d["pickupable"]), receptacle=bool(d["receptacle"]), parent=d["parent"],
            inside=bool(d["inside"]), held=bool(d["held"]), visible_pixels=int(d["visible_pixels"]),
            distance=math.inf if d["distance"] is None else float(d["distance"]),
        )


@dataclass(frozen=True, eq=False)
class GroundTruth:
    """Privileged channel: used only by GT detectors/predictors and by evaluation, never by the agent."""

    instance_mask: NDArray[np.int32]  # H x W, -1 for walls/floor/nothing, else GTObject.mask_id
    objects: tuple[GTObject, ...]
    atoms: frozenset[Atom]  # GT predicate oracle over GT ids: on, inside, open, holding, close_to, viewing

    def by_mask_id(self) -> dict[int, GTObject]:
        return {o.mask_id: o for o in self.objects}

    def by_id(self) -> dict[str, GTObject]:
        return {o.id: o for o in self.objects}


# --------------------------------------------------------------------------- actions


class ActionKind(StrEnum):
    MOVE_AHEAD = "MoveAhead"
    ROTATE_LEFT = "RotateLeft"
    ROTATE_RIGHT = "RotateRight"
    LOOK_UP = "LookUp"
    LOOK_DOWN = "LookDown"
    PICK_UP = "PickUp"
    PUT = "Put"
    OPEN = "Open"
    CLOSE = "Close"
    STOP = "Stop"


MANIPULATION: frozenset[ActionKind] = frozenset(
    {ActionKind.PICK_UP, ActionKind.PUT, ActionKind.OPEN, ActionKind.CLOSE}
)


@dataclass(frozen=True)
class Action:
    """A low-level action. Manipulation takes a 3-D target point in the map frame."""

    kind: ActionKind
    target: Vec3 | None = None
    object_id: str | None = None  # the belief object meant, for the record only

    def __post_init__(self) -> None:
        if not isinstance(self.kind, ActionKind):
            raise ActionError(f"action kind must be one of {[k.value for k in ActionKind]}, got {self.kind!r}")
        if self.kind in MANIPULATION:
            if self.target is None or len(self.target) != 3:
                raise ActionError(f"{self.kind.value} needs a target point (x, y, z), got {self.target!r}")
            if not all(isinstance(v, int | float) and math.isfinite(v) for v in self.target):
                raise ActionError(f"{self.kind.value} target must be 3 finite numbers, got {self.target!r}")
        elif self.target is not None:
            raise ActionError(f"{self.kind.value} takes no target point, got {self.target!r}")

    @staticmethod
    def parse(name: str, target: Iterable[float] | None = None, object_id: str | None = None) -> Action:
        """Build from a name such as ``"MoveAhead"`` or ``"PickUp"``; unknown names raise ActionError."""
        try:
            kind = ActionKind(name)
        except ValueError:
            raise ActionError(
                f"unknown action {name!r}; expected one of {[k.value for k in ActionKind]}"
            ) from None
        point = None if target is None else _vec3(list(target))
        return Action(kind, point, object_id)

    def __str__(self) -> str:
        if self.target is None:
            return self.kind.value
        return f"{self.kind.value}({self.target[0]:.2f}, {self.target[1]:.2f}, {self.target[2]:.2f})"

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind.value, "target": None if self.target is None else list(self.target),
                "object_id": self.object_id}

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> Action:
        return Action.parse(str(d["kind"]), d.get("target"), d.get("object_id"))


@dataclass(frozen=True)
class ActionResult:
    success: bool
    reason: str = ""  # human readable, required on failure

    @staticmethod
    def ok() -> ActionResult:
        return ActionResult(True, "")

    @staticmethod
    def failed(reason: str) -> ActionResult:
        if not reason:
            raise ValueError("a failed action needs a reason")
        return ActionResult(False, reason)

    def to_dict(self) -> dict[str, Any]:
        return {"success": self.success, "reason": self.reason}

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> ActionResult:
        return ActionResult(bool(d["success"]), str(d.get("reason", "")))


# --------------------------------------------------------------------------- observation


@dataclass(frozen=True, eq=False)
class Observation:
    """What the agent senses at one step. ``ground_truth`` is the privileged channel (may be None)."""

    step: int
    time: float  # simulation time in seconds (step index x fixed step period)
    rgb: NDArray[np.uint8]  # H x W x 3
    depth: NDArray[np.float32]  # H x W metres, 0 = invalid
    intrinsics: Intrinsics
    pose: Pose  # camera pose in the map frame
    world_pose: Pose | None = None  # camera pose in the simulator's world frame (not for the agent)
    last_action: Action | None = None  # the action executed just before this observation
    last_result: ActionResult | None = None
    ground_truth: GroundTruth | None = None
    # The JPEG that ``rgb`` is the decode of, when the camera delivers JPEG (the simulator does): a recorder
    # stores these very bytes, so whoever reads the recording sees the pixels the agent saw, bit for bit.
    rgb_jpeg: bytes | None = None


# --------------------------------------------------------------------------- perception and belief


@dataclass(frozen=True)
class Detection:
    cls: str
    score: float
    bbox: Box
    mask_id: int | None = None  # GT instance id when the detector knows it (gt detectors only)

    def to_dict(self) -> dict[str, Any]:
        return {"cls": self.cls, "score": self.score, "bbox": list(self.bbox), "mask_id": self.mask_id}

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> Detection:
        b = d["bbox"]
        return Detection(str(d["cls"]), float(d["score"]), (int(b[0]), int(b[1]), int(b[2]), int(b[3])),
                         None if d.get("mask_id") is None else int(d["mask_id"]))


@pickled_by_fields
@dataclass(frozen=True)
class ObjectBelief:
    """An anchored object: a symbol (``id``) with its estimated features in the map frame."""

    id: str  # e.g. "tomato_3"
    cls: str
    position: Vec3  # running mean of the back-projected detections
    size: Vec3  # estimated extent (x, y, z) in metres
    sightings: int
    score: float  # best detection score seen
    first_seen: int
    last_seen: int
    bbox: Box | None = None  # box of the latest sighting (None if not seen this step)
    seen_now: bool = False  # detected at the current step
    # estimated axis-aligned extent (min corner, max corner) in the map frame; ``position`` is the mean
    # back-projected point, which need not be the centre of this box (it sits on the visible surface)
    bounds: tuple[Vec3, Vec3] | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"id": self.id, "cls": self.cls, "position": list(self.position), "size": list(self.size),
                "sightings": self.sightings, "score": self.score, "first_seen": self.first_seen,
                "last_seen": self.last_seen, "bbox": None if self.bbox is None else list(self.bbox),
                "seen_now": self.seen_now,
                "bounds": None if self.bounds is None else [list(self.bounds[0]), list(self.bounds[1])]}

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> ObjectBelief:
        b = d.get("bbox")
        lo_hi = d.get("bounds")
        return ObjectBelief(
            id=str(d["id"]), cls=str(d["cls"]), position=_vec3(d["position"]), size=_vec3(d["size"]),
            sightings=int(d["sightings"]), score=float(d["score"]), first_seen=int(d["first_seen"]),
            last_seen=int(d["last_seen"]),
            bbox=None if b is None else (int(b[0]), int(b[1]), int(b[2]), int(b[3])),
            seen_now=bool(d.get("seen_now", False)),
            bounds=None if lo_hi is None else (_vec3(lo_hi[0]), _vec3(lo_hi[1])),
        )


@dataclass(frozen=True)
class Belief:
    """The agent's symbolic belief. Immutable; ``PerceptionPipeline.step`` returns a new one.

    ``probabilities`` holds every predicted atom with its probability; ``state`` is the thresholded
    set (p >= 1 - eps) plus the effects of actions that succeeded. Atoms use belief object ids.
    """

    step: int = -1
    objects: tuple[ObjectBelief, ...] = ()
    probabilities: tuple[tuple[Atom, float], ...] = ()
    state: frozenset[Atom] = field(default_factory=frozenset)
    holding: str | None = None  # id of the held object, tracked from successful PickUp/Put
    agent_pose: Pose | None = None

    def object(self, object_id: str) -> ObjectBelief:
        for o in self.objects:
            if o.id == object_id:
                return o
        raise KeyError(object_id)

    def probability(self) -> dict[Atom, float]:
        return dict(self.probabilities)

    def to_dict(self) -> dict[str, Any]:
        return {
            "step": self.step,
            "objects": [o.to_dict() for o in self.objects],
            "atoms": [{"atom": str(a), "p": p} for a, p in self.probabilities],
            "state": sorted(str(a) for a in self.state),
            "holding": self.holding,
            "agent_pose": None if self.agent_pose is None else self.agent_pose.to_dict(),
        }

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> Belief:
        pose = d.get("agent_pose")
        return Belief(
            step=int(d["step"]),
            objects=tuple(ObjectBelief.from_dict(o) for o in d["objects"]),
            probabilities=tuple((Atom.parse(a["atom"]), float(a["p"])) for a in d["atoms"]),
            state=frozenset(Atom.parse(s) for s in d["state"]),
            holding=d.get("holding"),
            agent_pose=None if pose is None else Pose.from_dict(pose),
        )


# --------------------------------------------------------------------------- map, plan, records


@dataclass(frozen=True, eq=False)
class GridSnapshot:
    """Occupancy grid in the map frame. Cell (row r, col c) covers
    x in [origin_x + c*res, origin_x + (c+1)*res), y in [origin_y + r*res, ...)."""

    origin_x: float
    origin_y: float
    resolution: float
    cells: NDArray[np.int8]  # rows x cols: -1 unknown, 0 free, 100 occupied (ROS/foxglove convention)


@dataclass(frozen=True)
class PlanRecord:
    status: str  # planning.PlanStatus value, or "exploring"
    actions: tuple[str, ...]  # abstract actions, e.g. "(pickup tomato_1)"
    planner_calls: int  # cumulative in this episode
    replanned: bool  # this step called the planner
    message: str = ""
    subgoal: str = ""  # what the current low-level actions are for (plan step or exploration goal)

    def to_dict(self) -> dict[str, Any]:
        return {"status": self.status, "actions": list(self.actions), "planner_calls": self.planner_calls,
                "replanned": self.replanned, "message": self.message, "subgoal": self.subgoal}

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> PlanRecord:
        return PlanRecord(str(d["status"]), tuple(d["actions"]), int(d["planner_calls"]),
                          bool(d["replanned"]), str(d.get("message", "")), str(d.get("subgoal", "")))


@dataclass(frozen=True)
class NavigationRecord:
    """What the navigator thought at one step (map frame, metres): the A* path it follows (the agent's
    position first), the goal region's centre and radius, what the goal is for (``"object"`` an object's
    approach, ``"viewpoint"`` a chosen standing point, ``"frontier"`` exploration), the object, and the
    cells a blocked move marked occupied at this step."""

    path: tuple[tuple[float, float], ...] = ()
    goal: tuple[float, float, float] | None = None  # x, y, radius
    purpose: str = ""
    target_id: str | None = None
    waypoint: tuple[float, float] | None = None
    blocked: tuple[tuple[float, float], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {"path": [list(p) for p in self.path], "goal": None if self.goal is None else list(self.goal),
                "purpose": self.purpose, "target_id": self.target_id,
                "waypoint": None if self.waypoint is None else list(self.waypoint),
                "blocked": [list(p) for p in self.blocked]}

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> NavigationRecord:
        goal, waypoint = d.get("goal"), d.get("waypoint")
        return NavigationRecord(
            path=tuple((float(x), float(y)) for x, y in d.get("path", ())),
            goal=None if goal is None else (float(goal[0]), float(goal[1]), float(goal[2])),
            purpose=str(d.get("purpose", "")), target_id=d.get("target_id"),
            waypoint=None if waypoint is None else (float(waypoint[0]), float(waypoint[1])),
            blocked=tuple((float(x), float(y)) for x, y in d.get("blocked", ())),
        )


@dataclass(frozen=True, eq=False)
class StepRecord:
    """Everything about one step, as the agent emits it and as the recorder reads it back.

    Step ``t`` holds observation ``t``, what perception made of it, the plan, and the action chosen
    at ``t`` with its result. Fields a source lacks (a replay without plans) are None.
    """

    step: int
    time: float
    observation: Observation
    detections: tuple[Detection, ...]
    belief: Belief
    grid: GridSnapshot | None = None  # set when the map changed at this step
    plan: PlanRecord | None = None
    action: Action | None = None
    result: ActionResult | None = None
    navigation: NavigationRecord | None = None  # the navigator's path and goal, when it was asked this step


@dataclass(frozen=True)
class SceneSpec:
    layout: str
    seed: int

    def to_dict(self) -> dict[str, Any]:
        return {"layout": self.layout, "seed": self.seed}


@dataclass(frozen=True)
class EpisodeSpec:
    """One task-file entry (reference format, see datasets/README.md), z-up world frame."""

    episode: str
    task: str  # label only ("on", "open", "close", "objnav", or a user's); never a code path
    scene: SceneSpec
    goal: str  # PDDL goal formula
    domain: str  # shipped domain name or a path to a user's .pddl
    agent_position: Vec3  # world frame, floor point (z = 0)
    agent_rotation: float  # yaw, degrees
    initial_horizon: float = 30.0
    agent_fov: float = 79.0
    max_steps: int = 200
    open_at_start: tuple[str, ...] = ()  # object types that start open (close tasks need one open)
    # success also needs a goal-type object in view within this horizontal distance (metres, agent to its
    # centre) when the agent stops: the RoboTHOR rule of object navigation; None: the goal alone decides
    success_distance: float | None = None
    origin: str = ""  # where the episode came from, when imported (the reference's scene and episode)

    def to_dict(self) -> dict[str, Any]:
        return {
            "episode": self.episode, "task": self.task, "scene": self.scene.to_dict(), "goal": self.goal,
            "domain": self.domain,
            "agent_position": {"x": self.agent_position[0], "y": self.agent_position[1],
                               "z": self.agent_position[2]},
            "agent_rotation": {"x": 0.0, "y": 0.0, "z": self.agent_rotation},
            "initial_horizon": self.initial_horizon, "agent_fov": self.agent_fov,
            "max_steps": self.max_steps, "open_at_start": list(self.open_at_start),
            **({} if self.success_distance is None else {"success_distance": self.success_distance}),
            **({"origin": self.origin} if self.origin else {}),
        }


@dataclass(frozen=True)
class EpisodeResult:
    episode: str
    task: str
    success: bool
    steps: int
    reason: str  # why it ended: "stop", "budget", "aborted: ...", ...
    path_length: float = 0.0
    shortest_path: float = 0.0
    spl: float = 0.0
    soft_spl: float = 0.0
    dts: float = 0.0
    planner_calls: int = 0
    metrics: Mapping[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"episode": self.episode, "task": self.task, "success": self.success, "steps": self.steps,
                "reason": self.reason, "path_length": self.path_length, "shortest_path": self.shortest_path,
                "spl": self.spl, "soft_spl": self.soft_spl, "dts": self.dts,
                "planner_calls": self.planner_calls, "metrics": dict(self.metrics)}

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> EpisodeResult:
        return EpisodeResult(
            episode=str(d["episode"]), task=str(d["task"]), success=bool(d["success"]), steps=int(d["steps"]),
            reason=str(d["reason"]), path_length=float(d["path_length"]),
            shortest_path=float(d["shortest_path"]), spl=float(d["spl"]), soft_spl=float(d["soft_spl"]),
            dts=float(d["dts"]), planner_calls=int(d["planner_calls"]),
            metrics={k: float(v) for k, v in d.get("metrics", {}).items()},
        )


@dataclass(frozen=True)
class EpisodeInfo:
    """What an observer learns when an episode starts (the recorder writes it as metadata)."""

    spec: EpisodeSpec
    domain_text: str  # the PDDL domain the agent plans with
    config: Mapping[str, Any]  # detector/predictor/explorer names and their config, agent settings
    code_version: str
    simulator: str  # e.g. "ogamus.sim 0.1.0 (pybullet 3.2.7)"


# --------------------------------------------------------------------------- protocols


@runtime_checkable
class Observer(Protocol):
    """Subscribes to an agent's episodes. The recorder implements it; the agent knows nothing of MCAP."""

    def on_episode_start(self, info: EpisodeInfo) -> None: ...

    def on_step(self, record: StepRecord) -> None: ...

    def on_episode_end(self, result: EpisodeResult) -> None: ...



@runtime_checkable
class Env(Protocol):
    """An environment the agent acts in. The agent never imports the simulator, only this.

    ``reset`` starts an episode and returns its first observation (step 0, no last action).
    ``step`` executes one action and returns the next observation and the action's result; a failed
    action still returns an observation. ``close`` releases resources; envs are context managers.
    """

    def reset(self, episode: EpisodeSpec) -> Observation: ...

    def step(self, action: Action) -> tuple[Observation, ActionResult]: ...

    def close(self) -> None: ...


def quantize_depth(depth_m: NDArray[np.floating[Any]]) -> NDArray[np.float32]:
    """Depth as the recorder stores it (whole millimetres, 0 = invalid, at most 65.535 m).

    The simulator emits depth already quantized, so a recording's 16-bit depth decodes to exactly the
    array the live agent perceived, and replay reproduces the logged belief bit for bit.
    """
    mm = np.round(np.nan_to_num(depth_m, nan=0.0, posinf=0.0, neginf=0.0) * 1000.0)
    mm = np.where((mm > 0) & (mm <= 65535), mm, 0).astype(np.uint16)
    return depth_from_millimetres(mm)


def depth_from_millimetres(mm: NDArray[np.uint16]) -> NDArray[np.float32]:
    depth = mm.astype(np.float32)
    depth /= np.float32(1000.0)
    return depth


def depth_to_millimetres(depth_m: NDArray[np.float32]) -> NDArray[np.uint16]:
    return np.round(depth_m * np.float32(1000.0)).astype(np.uint16)


def _vec3(v: Any) -> Vec3:
    try:
        x, y, z = v  # a recording's every object and belief has several: one unpacking, no list
    except ValueError:
        raise ValueError(f"expected 3 numbers, got {v!r}") from None
    return (float(x), float(y), float(z))

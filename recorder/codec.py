"""Encoding a ``StepRecord`` into the recording's messages, and decoding them back.

Protobuf messages use the foxglove schemas so Foxglove shows them natively; everything symbolic is JSON
(with a shipped JSON Schema). Exact values the foxglove messages cannot carry (yaw and horizon as the
agent had them, the observation's step and time) go into ``/agent/state``, so reading a recording
gives back the very ``StepRecord`` the agent emitted (``rgb`` bit for bit where the camera delivered JPEG).
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from foxglove_schemas_protobuf.CameraCalibration_pb2 import CameraCalibration
from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.CubePrimitive_pb2 import CubePrimitive
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.Grid_pb2 import Grid
from foxglove_schemas_protobuf.ImageAnnotations_pb2 import ImageAnnotations
from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from foxglove_schemas_protobuf.Point2_pb2 import Point2
from foxglove_schemas_protobuf.PointsAnnotation_pb2 import PointsAnnotation
from foxglove_schemas_protobuf.Pose_pb2 import Pose as PbPose
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from foxglove_schemas_protobuf.PosesInFrame_pb2 import PosesInFrame
from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SceneEntityDeletion_pb2 import SceneEntityDeletion
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.TextPrimitive_pb2 import TextPrimitive
from foxglove_schemas_protobuf.Vector2_pb2 import Vector2
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from numpy.typing import NDArray

from ogamus.core import (
    Action,
    ActionResult,
    Belief,
    Detection,
    GridSnapshot,
    GTObject,
    Intrinsics,
    Pose,
    RecordingError,
    StepRecord,
    depth_from_millimetres,
    depth_to_millimetres,
)
from ogamus.core.classes import class_colour
from ogamus.core.types import NavigationRecord
from recorder import topics as T

# schema name -> protobuf class, for every protobuf topic a recording holds
PROTOBUF_TYPES: dict[str, Any] = {
    T.SCHEMA_COMPRESSED_IMAGE: CompressedImage,
    T.SCHEMA_RAW_IMAGE: RawImage,
    T.SCHEMA_CALIBRATION: CameraCalibration,
    T.SCHEMA_POSE_IN_FRAME: PoseInFrame,
    T.SCHEMA_FRAME_TRANSFORMS: FrameTransforms,
    T.SCHEMA_GRID: Grid,
    T.SCHEMA_IMAGE_ANNOTATIONS: ImageAnnotations,
    T.SCHEMA_POSES_IN_FRAME: PosesInFrame,
    T.SCHEMA_SCENE_UPDATE: SceneUpdate,
}

MAX_DEPTH_M = 65.535
_BOX_COLOUR = Color(r=1.0, g=0.55, b=0.0, a=1.0)
_TEXT_COLOUR = Color(r=1.0, g=1.0, b=1.0, a=1.0)
_TEXT_BACKGROUND = Color(r=0.0, g=0.0, b=0.0, a=0.6)


def time_ns(seconds: float) -> int:
    """Simulation seconds -> MCAP log time (integer nanoseconds)."""
    if not (isinstance(seconds, int | float) and math.isfinite(seconds) and seconds >= 0):
        raise RecordingError(f"step time must be finite simulation seconds >= 0, got {seconds!r}")
    return round(seconds * 1e9)


def quaternion_from_matrix(rotation: NDArray[np.float64]) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a proper 3x3 rotation matrix, w >= 0."""
    m = rotation
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = (0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s)
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = ((m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = ((m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s)
    sign = -1.0 if q[3] < 0 else 1.0
    return (float(sign * q[0]), float(sign * q[1]), float(sign * q[2]), float(sign * q[3]))


def matrix_from_quaternion(x: float, y: float, z: float, w: float) -> NDArray[np.float64]:
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def dump_json(payload: Mapping[str, Any], what: str, *, sort_keys: bool = False, allow_nan: bool = False) -> str:
    """Compact JSON, numpy scalars as numbers; NaN/inf raise unless ``allow_nan`` (then written as Python's
    ``NaN``/``Infinity`` tokens). Failures name ``what`` was being written."""
    try:
        return json.dumps(payload, separators=(",", ":"), allow_nan=allow_nan, default=_json_default,
                          sort_keys=sort_keys)
    except (TypeError, ValueError) as exc:
        raise RecordingError(f"cannot write {what} as JSON: {exc}") from exc


def to_jsonable(value: Any, where: str = "config") -> Any:
    """Plain JSON data from configs: mappings, sequences, dataclasses, enums, paths and numpy scalars."""
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, enum.Enum):
        return to_jsonable(value.value, where)
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_jsonable(getattr(value, f.name), f"{where}.{f.name}") for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        out = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise RecordingError(f"{where} keys must be strings, got {key!r}")
            out[key] = to_jsonable(item, f"{where}.{key}")
        return out
    if isinstance(value, list | tuple | set | frozenset):
        items = sorted(value, key=repr) if isinstance(value, set | frozenset) else value
        return [to_jsonable(item, f"{where}[{i}]") for i, item in enumerate(items)]
    raise RecordingError(f"{where} holds a {type(value).__name__} ({value!r}), which cannot be recorded as JSON")


def _stamp(msg: Any, ns: int) -> None:
    msg.timestamp.FromNanoseconds(ns)


def _pb_pose(pose: Pose) -> PbPose:
    qx, qy, qz, qw = quaternion_from_matrix(pose.rotation())
    return PbPose(position=Vector3(x=pose.x, y=pose.y, z=pose.z), orientation=Quaternion(x=qx, y=qy, z=qz, w=qw))


def encode_calibration(intrinsics: Intrinsics, ns: int) -> bytes:
    k = intrinsics
    msg = CameraCalibration(
        frame_id=T.FRAME_CAMERA, width=k.width, height=k.height, distortion_model="plumb_bob",
        D=[0.0] * 5, K=[k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0],
        R=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        P=[k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0],
    )
    _stamp(msg, ns)
    return bytes(msg.SerializeToString())


def decode_calibration(data: bytes) -> Intrinsics:
    msg = CameraCalibration.FromString(data)
    k = list(msg.K)
    if len(k) != 9:
        raise RecordingError(f"{T.TOPIC_CALIBRATION}: expected a 3x3 K matrix (9 numbers), got {len(k)}")
    return Intrinsics(int(msg.width), int(msg.height), k[0], k[4], k[2], k[5])


def encode_tf(pose: Pose, ns: int) -> bytes:
    pb = _pb_pose(pose)
    transform = FrameTransform(parent_frame_id=T.FRAME_MAP, child_frame_id=T.FRAME_CAMERA,
                               translation=pb.position, rotation=pb.orientation)
    _stamp(transform, ns)
    return bytes(FrameTransforms(transforms=[transform]).SerializeToString())


def encode_pose(pose: Pose, ns: int) -> bytes:
    msg = PoseInFrame(frame_id=T.FRAME_MAP, pose=_pb_pose(pose))
    _stamp(msg, ns)
    return bytes(msg.SerializeToString())


def encode_jpeg(rgb: NDArray[np.uint8], quality: int, ns: int, camera_jpeg: bytes | None = None) -> bytes:
    """The ``/camera/rgb`` message of a frame: the camera's own JPEG when it delivered one (``rgb`` is then
    its decode, and storing the bytes keeps replay exact), else ``rgb`` encoded at ``quality``."""
    if camera_jpeg is not None:
        msg = CompressedImage(frame_id=T.FRAME_CAMERA, data=camera_jpeg, format=T.IMAGE_FORMAT_JPEG)
        _stamp(msg, ns)
        return bytes(msg.SerializeToString())
    import cv2

    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise RecordingError(f"observation.rgb must be an H x W x 3 uint8 array, got {rgb.dtype} {rgb.shape}")
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise RecordingError(f"JPEG encoding of a {rgb.shape} frame failed")
    msg = CompressedImage(frame_id=T.FRAME_CAMERA, data=buf.tobytes(), format=T.IMAGE_FORMAT_JPEG)
    _stamp(msg, ns)
    return bytes(msg.SerializeToString())


def decode_jpeg(data: bytes) -> NDArray[np.uint8]:
    """The RGB frame of a ``/camera/rgb`` message (a CompressedImage)."""
    import cv2

    msg = CompressedImage.FromString(data)
    if msg.format != T.IMAGE_FORMAT_JPEG:
        raise RecordingError(f"{T.TOPIC_RGB}: expected format {T.IMAGE_FORMAT_JPEG!r}, got {msg.format!r}")
    bgr = cv2.imdecode(np.frombuffer(msg.data, dtype=np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise RecordingError(f"{T.TOPIC_RGB}: the JPEG data does not decode")
    return np.asarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), dtype=np.uint8)


def _raw_u16(values: NDArray[np.uint16], encoding: str, ns: int) -> bytes:
    h, w = values.shape
    msg = RawImage(frame_id=T.FRAME_CAMERA, width=w, height=h, encoding=encoding, step=2 * w,
                   data=np.ascontiguousarray(values, dtype="<u2").tobytes())
    _stamp(msg, ns)
    return bytes(msg.SerializeToString())


def _decode_u16(data: bytes, topic: str, encoding: str) -> NDArray[np.uint16]:
    """The image's pixels, read-only, over the bytes protobuf hands out (the callers convert them anyway)."""
    msg = RawImage.FromString(data)
    pixels = msg.data  # a copy each time it is read
    if msg.encoding != encoding or msg.step != 2 * msg.width or len(pixels) != msg.step * msg.height:
        raise RecordingError(f"{topic}: expected a {encoding} image with step = 2 x width, got encoding "
                             f"{msg.encoding!r}, {msg.width}x{msg.height}, step {msg.step}, {len(pixels)} bytes")
    values: NDArray[np.uint16] = np.frombuffer(pixels, dtype="<u2").reshape(msg.height, msg.width)
    return values


def encode_depth(depth: NDArray[np.float32], ns: int) -> bytes:
    if depth.ndim != 2:
        raise RecordingError(f"observation.depth must be an H x W array, got shape {depth.shape}")
    low, high = (float(depth.min()), float(depth.max())) if depth.size else (0.0, 0.0)
    if not (math.isfinite(low) and math.isfinite(high) and low >= 0.0 and high <= MAX_DEPTH_M):
        raise RecordingError(f"observation.depth must be metres in [0, {MAX_DEPTH_M}] (0 = invalid, as "
                             f"ogamus.core.quantize_depth makes it), got values in [{low}, {high}]")
    return _raw_u16(depth_to_millimetres(depth.astype(np.float32, copy=False)), T.DEPTH_ENCODING, ns)


def decode_depth(data: bytes) -> NDArray[np.float32]:
    return depth_from_millimetres(_decode_u16(data, T.TOPIC_DEPTH, T.DEPTH_ENCODING))


def encode_mask(mask: NDArray[np.int32], ns: int) -> bytes:
    if mask.ndim != 2:
        raise RecordingError(f"ground_truth.instance_mask must be H x W, got shape {mask.shape}")
    if mask.size and (int(mask.min()) < -1 or int(mask.max()) > 65534):
        raise RecordingError(f"instance mask ids must be in [-1, 65534] to fit 16 bits, got "
                             f"[{int(mask.min())}, {int(mask.max())}]")
    return _raw_u16((mask + 1).astype(np.uint16), T.MASK_ENCODING, ns)


def decode_mask(data: bytes) -> NDArray[np.int32]:
    mask = _decode_u16(data, T.TOPIC_GT_MASK, T.MASK_ENCODING).astype(np.int32)
    mask -= 1
    return mask


def encode_grid(grid: GridSnapshot, ns: int) -> bytes:
    cells = grid.cells
    if cells.dtype != np.int8 or cells.ndim != 2:
        raise RecordingError(f"grid.cells must be a 2-D int8 array, got {cells.dtype} {cells.shape}")
    rows, cols = cells.shape
    if rows and not cols:
        raise RecordingError(f"grid.cells with {rows} rows and no columns cannot be recorded")
    msg = Grid(
        frame_id=T.FRAME_MAP,
        pose=PbPose(position=Vector3(x=grid.origin_x, y=grid.origin_y, z=0.0), orientation=Quaternion(w=1.0)),
        column_count=cols, cell_size=Vector2(x=grid.resolution, y=grid.resolution), row_stride=cols, cell_stride=1,
        fields=[PackedElementField(name="occupancy", offset=0, type=PackedElementField.INT8)],
        data=np.ascontiguousarray(cells).tobytes(),
    )
    _stamp(msg, ns)
    return bytes(msg.SerializeToString())


def decode_grid(data: bytes) -> GridSnapshot:
    msg = Grid.FromString(data)
    cols = int(msg.column_count)
    if msg.cell_stride not in (0, 1) or (cols and msg.row_stride != cols) or (cols and len(msg.data) % cols):
        raise RecordingError(f"{T.TOPIC_GRID}: expected one int8 per cell, rows of {cols} cells; got cell_stride "
                             f"{msg.cell_stride}, row_stride {msg.row_stride}, {len(msg.data)} bytes")
    rows = len(msg.data) // cols if cols else 0
    cells = np.frombuffer(msg.data, dtype=np.int8).reshape(rows, cols).copy()
    return GridSnapshot(float(msg.pose.position.x), float(msg.pose.position.y), float(msg.cell_size.x), cells)


def encode_annotations(detections: tuple[Detection, ...], ns: int) -> bytes:
    msg = ImageAnnotations()
    for det in detections:
        x0, y0, x1, y1 = det.bbox
        box = msg.points.add()
        box.type = PointsAnnotation.LINE_LOOP
        box.points.extend([Point2(x=x0, y=y0), Point2(x=x1, y=y0), Point2(x=x1, y=y1), Point2(x=x0, y=y1)])
        box.outline_color.CopyFrom(_BOX_COLOUR)
        box.thickness = 2.0
        _stamp(box, ns)
        label = msg.texts.add()
        label.position.CopyFrom(Point2(x=x0, y=y0))
        label.text = f"{det.cls} {det.score:.2f}"
        label.font_size = 11.0
        label.text_color.CopyFrom(_TEXT_COLOUR)
        label.background_color.CopyFrom(_TEXT_BACKGROUND)
        _stamp(label, ns)
    return bytes(msg.SerializeToString())


# --------------------------------------------------------------------------- format 1.1: navigation, scenes

NAV_PATH_Z = 0.02  # the path's poses lie just above the floor (and the occupancy grid at z = 0)
_GT_COLOUR = Color(r=0.63, g=0.63, b=0.63, a=0.18)
_IDENTITY = Quaternion(w=1.0)


def encode_nav_path(navigation: NavigationRecord, ns: int) -> bytes:
    """``/nav/path``: the A* path as poses in the map frame, each facing the next (Foxglove's 3D panel)."""
    msg = PosesInFrame(frame_id=T.FRAME_MAP)
    _stamp(msg, ns)
    path = navigation.path
    for i, (x, y) in enumerate(path):
        nx, ny = path[i + 1] if i + 1 < len(path) else (x, y)
        if (nx, ny) == (x, y) and i > 0:
            nx, ny = x + (x - path[i - 1][0]), y + (y - path[i - 1][1])
        yaw = math.atan2(ny - y, nx - x) if (nx, ny) != (x, y) else 0.0
        pose = msg.poses.add()
        pose.position.CopyFrom(Vector3(x=x, y=y, z=NAV_PATH_Z))
        pose.orientation.CopyFrom(Quaternion(z=math.sin(yaw / 2), w=math.cos(yaw / 2)))
    return bytes(msg.SerializeToString())


def decode_nav_path(data: bytes) -> tuple[tuple[float, float], ...]:
    msg = PosesInFrame.FromString(data)
    return tuple((float(p.position.x), float(p.position.y)) for p in msg.poses)


def _rgba(rgb: tuple[int, int, int], alpha: float) -> Color:
    return Color(r=rgb[0] / 255, g=rgb[1] / 255, b=rgb[2] / 255, a=alpha)


def _box_entity(entity_id: str, ns: int, lo: tuple[float, float, float], hi: tuple[float, float, float],
                colour: Color, label: str, font_size: float, metadata: Mapping[str, str]) -> SceneEntity:
    entity = SceneEntity(frame_id=T.FRAME_MAP, id=entity_id)
    _stamp(entity, ns)
    centre = [(a + b) / 2 for a, b in zip(lo, hi, strict=True)]
    size = [max(0.02, b - a) for a, b in zip(lo, hi, strict=True)]
    entity.cubes.append(CubePrimitive(pose=PbPose(position=Vector3(x=centre[0], y=centre[1], z=centre[2]),
                                                  orientation=_IDENTITY),
                                      size=Vector3(x=size[0], y=size[1], z=size[2]), color=colour))
    entity.texts.append(TextPrimitive(pose=PbPose(position=Vector3(x=centre[0], y=centre[1], z=hi[2] + 0.08),
                                                  orientation=_IDENTITY),
                                      billboard=True, font_size=font_size, scale_invariant=True,
                                      color=Color(r=1.0, g=1.0, b=1.0, a=1.0), text=label))
    for key, value in metadata.items():
        entity.metadata.add(key=key, value=value)
    return entity


def _scene(ns: int, entities: list[SceneEntity]) -> bytes:
    """A SceneUpdate that replaces the whole scene: deletions are applied before the message's entities."""
    msg = SceneUpdate()
    deletion = msg.deletions.add()
    _stamp(deletion, ns)
    deletion.type = SceneEntityDeletion.ALL
    msg.entities.extend(entities)
    return bytes(msg.SerializeToString())


def _varint(value: int) -> bytes:
    out = bytearray()
    while True:
        low, value = value & 0x7F, value >> 7
        if value:
            out.append(low | 0x80)
        else:
            out.append(low)
            return bytes(out)


_ENTITIES_TAG = _varint(SceneUpdate.DESCRIPTOR.fields_by_name["entities"].number << 3 | 2)  # length-delimited
_EntityKey = tuple[str, tuple[float, ...], tuple[float, ...], tuple[float, float, float, float], str, float,
                   tuple[tuple[str, str], ...]]


class SceneEntities:
    """Builds ``SceneUpdate`` bytes from entities serialised once per content, not once per step.

    A believed or true object's cube and label rarely change between steps, but building its protobuf
    message was most of a recorded step's encoding. Protobuf parses a message's fields in any order and
    merges repeated occurrences, so an entity is its cached timeless bytes followed by this step's
    ``timestamp`` field, and a SceneUpdate is its deletion followed by each entity as a length-delimited
    ``entities`` field: decoding gives the very messages ``_scene`` and ``_box_entity`` build."""

    LIMIT = 8192  # cached entities; a long episode's objects move, old contents are dropped wholesale

    def __init__(self) -> None:
        self._timeless: dict[_EntityKey, bytes] = {}

    def scene(self, ns: int, boxes: list[_EntityKey]) -> bytes:
        update = SceneUpdate()
        deletion = update.deletions.add()
        _stamp(deletion, ns)
        deletion.type = SceneEntityDeletion.ALL
        stamp = SceneEntity()
        _stamp(stamp, ns)
        timestamp = stamp.SerializeToString()
        parts = [update.SerializeToString()]
        if len(self._timeless) > self.LIMIT:
            self._timeless.clear()
        for key in boxes:
            timeless = self._timeless.get(key)
            if timeless is None:
                entity_id, lo, hi, rgba, label, font_size, metadata = key
                entity = _box_entity(entity_id, 0, lo, hi, Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]),  # type: ignore[arg-type]
                                     label, font_size, dict(metadata))
                entity.ClearField("timestamp")
                timeless = self._timeless[key] = entity.SerializeToString()
            body = timeless + timestamp
            parts.append(_ENTITIES_TAG + _varint(len(body)) + body)
        return b"".join(parts)


def _belief_boxes(belief: Belief) -> list[_EntityKey]:
    boxes: list[_EntityKey] = []
    for o in belief.objects:
        if o.bounds is not None:
            lo, hi = o.bounds
        else:
            lo = tuple(p - s / 2 for p, s in zip(o.position, o.size, strict=True))  # type: ignore[assignment]
            hi = tuple(p + s / 2 for p, s in zip(o.position, o.size, strict=True))  # type: ignore[assignment]
        r, g, b = class_colour(o.cls)
        rgba = (r / 255, g / 255, b / 255, 0.75 if o.seen_now else 0.4)
        boxes.append((o.id, tuple(lo), tuple(hi), rgba, o.id, 13.0,
                      (("class", o.cls), ("sightings", str(o.sightings)), ("score", f"{o.score:.3f}"))))
    return boxes


def _truth_boxes(objects: tuple[GTObject, ...]) -> list[_EntityKey]:
    grey = (_GT_COLOUR.r, _GT_COLOUR.g, _GT_COLOUR.b, _GT_COLOUR.a)
    return [(f"gt/{o.id}", tuple(o.aabb_min), tuple(o.aabb_max), grey, o.id, 10.0, (("type", o.type),))
            for o in objects]


def encode_scene_belief(belief: Belief, ns: int, entities: SceneEntities | None = None) -> bytes:
    """``/scene/belief``: every believed object as a cube of its estimated extent in its class colour, with its
    symbol as a label (opaque when seen at this step). ``entities``: a cache kept across a recording's steps."""
    return (entities or SceneEntities()).scene(ns, _belief_boxes(belief))


def encode_scene_truth(objects: tuple[GTObject, ...], ns: int, entities: SceneEntities | None = None) -> bytes:
    """``/scene/ground_truth``: every true object as a faint grey cube with its id."""
    return (entities or SceneEntities()).scene(ns, _truth_boxes(objects))


# --------------------------------------------------------------------------- JSON payloads


def encode_belief(step: int, belief: Belief) -> bytes:
    """``/belief``: the step's belief as JSON (what the reader's ``Belief.from_dict`` reads back)."""
    return dump_json({"step": step, "belief": belief.to_dict()}, f"step {step} {T.TOPIC_BELIEF}").encode()


def state_payload(record: StepRecord) -> dict[str, Any]:
    obs = record.observation
    return {
        "step": record.step, "time": record.time, "observation_step": obs.step, "observation_time": obs.time,
        "pose": obs.pose.to_dict(), "world_pose": None if obs.world_pose is None else obs.world_pose.to_dict(),
        "last_action": None if obs.last_action is None else obs.last_action.to_dict(),
        "last_result": None if obs.last_result is None else obs.last_result.to_dict(),
    }


def action_payload(record: StepRecord) -> dict[str, Any]:
    return {
        "step": record.step, "time": record.time,
        "action": None if record.action is None else record.action.to_dict(),
        "text": "" if record.action is None else str(record.action),
        "success": None if record.result is None else record.result.success,
        "reason": "" if record.result is None else record.result.reason,
    }


@dataclass(frozen=True)
class StepState:
    """``/agent/state`` and ``/action`` of one step, parsed."""

    step: int
    time: float
    observation_step: int
    observation_time: float
    pose: Pose
    world_pose: Pose | None
    last_action: Action | None
    last_result: ActionResult | None
    action: Action | None = None
    result: ActionResult | None = None


def parse_state(payload: Mapping[str, Any]) -> StepState:
    wp, la, lr = payload.get("world_pose"), payload.get("last_action"), payload.get("last_result")
    return StepState(
        step=int(payload["step"]), time=float(payload["time"]), observation_step=int(payload["observation_step"]),
        observation_time=float(payload["observation_time"]), pose=Pose.from_dict(payload["pose"]),
        world_pose=None if wp is None else Pose.from_dict(wp), last_action=None if la is None else Action.from_dict(la),
        last_result=None if lr is None else ActionResult.from_dict(lr),
    )


def parse_action(payload: Mapping[str, Any]) -> tuple[Action | None, ActionResult | None]:
    action = payload.get("action")
    success = payload.get("success")
    return (None if action is None else Action.from_dict(action),
            None if success is None else ActionResult(bool(success), str(payload.get("reason", ""))))


def load_json(data: bytes, topic: str) -> dict[str, Any]:
    try:
        payload = json.loads(data)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise RecordingError(f"{topic}: message is not valid JSON: {exc}") from exc
    if not isinstance(payload, dict):
        raise RecordingError(f"{topic}: expected a JSON object, got {type(payload).__name__}")
    return payload

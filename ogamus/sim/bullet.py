"""The pybullet side: bodies for a scene description, pose/joint updates, and the camera.

One private ``BulletClient`` in ``DIRECT`` mode per environment, so several environments in one
process never share state. Bodies carry visual shapes only (no collision shapes, no dynamics): poses
are set, never simulated, which keeps frames deterministic. Rendering uses the CPU TinyRenderer
without shadows.
"""

from __future__ import annotations

import math
import os
import sys
from typing import Any

import numpy as np
import pybullet as pb
from numpy.typing import NDArray
from pybullet_utils import bullet_client  # type: ignore[import-untyped]

from ogamus.core.types import Pose
from ogamus.sim.geometry import Axis, Frame, JointKind, ObjectModel, Part, Shape
from ogamus.sim.scene import SceneDescription
from ogamus.sim.state import SceneState

MAX_PARTS_PER_LINK = 16  # pybullet's limit for one visual shape array
HIDDEN_Z = -50.0  # where held objects go so they are never in the picture

FLOOR_COLORS = {
    "kitchen": (0.78, 0.76, 0.72, 1.0),
    "living_room": (0.62, 0.47, 0.32, 1.0),
    "bedroom": (0.55, 0.6, 0.7, 1.0),
    "bathroom": (0.85, 0.9, 0.92, 1.0),
}
WALL_COLOR = (0.93, 0.9, 0.84, 1.0)
CEILING_COLOR = (0.97, 0.97, 0.97, 1.0)
LIGHT_DIRECTION = (0.35, 0.55, 1.0)
# metres the eye sits behind the camera pose along the optical axis. TinyRenderer divides by a vertex's depth
# in the camera frame and never returns when that is exactly 0: the agent's 0.25 m moves from a start on the
# scenes' 2.5 cm grid put the camera plane through a vertex of the scene (bedroom 1004, 0.5 m ahead of its open task's
# start) and the frame took forever. Off the grid by 0.1 mm, no vertex lies in that plane.
EYE_BEHIND = 1e-4

_AXIS_QUATERNION = {
    Axis.Z: (0.0, 0.0, 0.0, 1.0),
    Axis.X: (0.0, math.sqrt(0.5), 0.0, math.sqrt(0.5)),
    Axis.Y: (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)),
}


def connect() -> Any:
    """A new DIRECT client. pybullet prints a line to C-level stdout on connect; it is kept out of ours."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        client = bullet_client.BulletClient(connection_mode=pb.DIRECT)
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)
    return client


class BulletScene:
    """The bodies of one scene in one client; ``sync`` pushes a ``SceneState`` into them."""

    def __init__(self, client: Any, scene: SceneDescription, meshes: dict[str, str]) -> None:
        self.client = client
        self.scene = scene
        self.meshes = meshes  # unit sphere and cylinder OBJ files (see ogamus.sim.meshes)
        client.resetSimulation()
        self.bodies: list[int] = []
        for obj in scene.objects:
            self.bodies.append(self._object_body(obj.model, obj.world))
        self.fixed: list[int] = []
        for room in scene.rooms:
            self.fixed.append(self._slab(room.rect, -0.05, 0.0, FLOOR_COLORS.get(room.kind, WALL_COLOR)))
            self.fixed.append(self._slab(room.rect, scene.wall_height, scene.wall_height + 0.05, CEILING_COLOR))
        for door in scene.doorways:
            kind = next(r.kind for r in scene.rooms if r.id == door.rooms[0])
            self.fixed.append(self._slab(door.rect, -0.05, 0.0, FLOOR_COLORS.get(kind, WALL_COLOR)))
            self.fixed.append(self._slab(door.rect, 2.1, scene.wall_height + 0.05, WALL_COLOR))
        for wall in scene.walls:
            self.fixed.append(self._slab(wall, 0.0, scene.wall_height, WALL_COLOR))
        top = max(self.bodies + self.fixed) if (self.bodies or self.fixed) else 0
        self.mask_lookup = np.full(top + 2, -1, dtype=np.int32)  # index uid + 1 (uid -1 is the background)
        for mask_id, uid in enumerate(self.bodies):
            self.mask_lookup[uid + 1] = mask_id
        self._pushed: list[tuple[float, float, float, float, float] | None] = [None] * len(self.bodies)

    # ------------------------------------------------------------------ building

    def _visual(self, parts: list[Part]) -> int:
        if len(parts) > MAX_PARTS_PER_LINK:
            raise ValueError(f"a link may have at most {MAX_PARTS_PER_LINK} parts, got {len(parts)}")
        shape_types, half, files, scales, colors, positions, orientations = [], [], [], [], [], [], []
        for part in parts:
            if part.shape is Shape.BOX:
                shape_types.append(pb.GEOM_BOX)
                files.append("")
                scales.append([1.0, 1.0, 1.0])
            elif part.shape is Shape.CYLINDER:
                shape_types.append(pb.GEOM_MESH)
                files.append(self.meshes["cylinder"])
                scales.append([part.radius, part.radius, part.length])
            else:
                shape_types.append(pb.GEOM_MESH)
                files.append(self.meshes["sphere"])
                scales.append(list(part.half))
            half.append(list(part.half))
            colors.append(list(part.color))
            positions.append(list(part.center))
            orientations.append(list(_AXIS_QUATERNION[part.axis]))
        return int(self.client.createVisualShapeArray(
            shapeTypes=shape_types, halfExtents=half, fileNames=files, meshScales=scales, rgbaColors=colors,
            visualFramePositions=positions, visualFrameOrientations=orientations))

    def _object_body(self, model: ObjectModel, frame: Frame) -> int:
        base_parts = [p for p in model.parts if p.link == 0]
        link_parts = [p for p in model.parts if p.link == 1]
        base = self._visual(base_parts)
        position = (frame.x, frame.y, frame.z)
        if model.joint is None or not link_parts:
            return int(self.client.createMultiBody(0.0, -1, base, basePosition=position,
                                                   baseOrientation=frame.quaternion()))
        joint = model.joint
        link = self._visual(link_parts)
        joint_type = pb.JOINT_PRISMATIC if joint.kind is JointKind.PRISMATIC else pb.JOINT_REVOLUTE
        return int(self.client.createMultiBody(
            0.0, -1, base, basePosition=position, baseOrientation=frame.quaternion(),
            linkMasses=[1.0], linkCollisionShapeIndices=[-1], linkVisualShapeIndices=[link],
            linkPositions=[list(joint.origin)], linkOrientations=[[0.0, 0.0, 0.0, 1.0]],
            linkInertialFramePositions=[[0.0, 0.0, 0.0]], linkInertialFrameOrientations=[[0.0, 0.0, 0.0, 1.0]],
            linkParentIndices=[0], linkJointTypes=[joint_type], linkJointAxis=[list(joint.axis)]))

    def _slab(self, rect: tuple[float, float, float, float], z0: float, z1: float,
              color: tuple[float, float, float, float]) -> int:
        x0, y0, x1, y1 = rect
        shape = self.client.createVisualShape(pb.GEOM_BOX, halfExtents=[(x1 - x0) / 2, (y1 - y0) / 2, (z1 - z0) / 2],
                                              rgbaColor=list(color))
        return int(self.client.createMultiBody(0.0, -1, shape, basePosition=[(x0 + x1) / 2, (y0 + y1) / 2,
                                                                             (z0 + z1) / 2]))

    # ------------------------------------------------------------------ state and camera

    def sync(self, state: SceneState) -> None:
        """Move the bodies whose pose or joint changed since the last sync."""
        for i, uid in enumerate(self.bodies):
            frame = state.world(i)
            z = frame.z + HIDDEN_Z if state.is_hidden(i) else frame.z
            key = (frame.x, frame.y, z, frame.yaw, state.q[i])
            last = self._pushed[i]
            if last == key:
                continue
            if last is None or last[:4] != key[:4]:
                self.client.resetBasePositionAndOrientation(uid, [frame.x, frame.y, z],
                                                            Frame(0, 0, 0, frame.yaw).quaternion())
            if state.models[i].joint is not None and (last is None or last[4] != key[4]):
                self.client.resetJointState(uid, 0, state.q[i])
            self._pushed[i] = key

    def camera_image(self, pose: Pose, fov: float, width: int, height: int, near: float, far: float) -> Any:
        """pybullet's own camera call, as ``render`` makes it: the floor ``ogamus bench sim`` compares a step with."""
        rot = pose.rotation()
        eye = np.array(pose.position) - EYE_BEHIND * rot[:, 2]
        target = eye + rot[:, 2]
        up = -rot[:, 1]
        view = self.client.computeViewMatrix(eye.tolist(), target.tolist(), up.tolist())
        projection = self.client.computeProjectionMatrixFOV(fov, width / height, near, far)
        return self.client.getCameraImage(
            width, height, view, projection, shadow=0, lightDirection=list(LIGHT_DIRECTION),
            lightColor=[1.0, 1.0, 1.0], lightAmbientCoeff=0.62, lightDiffuseCoeff=0.38, lightSpecularCoeff=0.0,
            renderer=pb.ER_TINY_RENDERER)

    def render(self, pose: Pose, fov: float, width: int, height: int, near: float, far: float
               ) -> tuple[NDArray[np.uint8], NDArray[np.float32], NDArray[np.int32]]:
        """RGB, planar depth in metres (0 where nothing is within ``far``) and GT mask ids (-1: no object)."""
        _, _, rgba, zbuffer, seg = self.camera_image(pose, fov, width, height, near, far)
        rgb = np.ascontiguousarray(np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3])
        zb = np.asarray(zbuffer, dtype=np.float64).reshape(height, width)
        seg_ids = np.asarray(seg, dtype=np.int64).reshape(height, width)
        metres = far * near / (far - (far - near) * zb)
        depth = np.where((seg_ids >= 0) & (zb < 1.0) & (metres < far * 0.999), metres, 0.0).astype(np.float32)
        lookup = self.mask_lookup
        index = np.clip(seg_ids + 1, 0, len(lookup) - 1)
        mask = lookup[index].astype(np.int32)
        return rgb, depth, mask

"""Low-polygon unit meshes for round parts, written as OBJ text into a temporary folder.

pybullet's own sphere is a dense mesh (about 20 times the cost of a box per frame in TinyRenderer,
even off screen) and its cylinder a fine one; these keep round things round enough at 224 x 224 for
a fraction of the triangles. Scaled per part (``meshScale``), so a sphere can also be an ellipsoid.
"""

from __future__ import annotations

import math
from pathlib import Path

SPHERE_SEGMENTS, SPHERE_RINGS = 10, 6
CYLINDER_SEGMENTS = 14


def unit_sphere_obj() -> str:
    """A UV sphere of radius 1 with smooth normals."""
    verts: list[tuple[float, float, float]] = [(0.0, 0.0, 1.0)]
    for ring in range(1, SPHERE_RINGS):
        theta = math.pi * ring / SPHERE_RINGS
        for seg in range(SPHERE_SEGMENTS):
            phi = 2.0 * math.pi * seg / SPHERE_SEGMENTS
            verts.append((math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta)))
    verts.append((0.0, 0.0, -1.0))
    bottom = len(verts)  # 1-based index of the south pole

    def ring_vertex(ring: int, seg: int) -> int:
        return 2 + (ring - 1) * SPHERE_SEGMENTS + seg % SPHERE_SEGMENTS

    faces: list[tuple[int, int, int]] = []
    for seg in range(SPHERE_SEGMENTS):
        faces.append((1, ring_vertex(1, seg), ring_vertex(1, seg + 1)))
        for ring in range(1, SPHERE_RINGS - 1):
            a, b = ring_vertex(ring, seg), ring_vertex(ring, seg + 1)
            c, d = ring_vertex(ring + 1, seg), ring_vertex(ring + 1, seg + 1)
            faces += [(a, c, d), (a, d, b)]
        faces.append((bottom, ring_vertex(SPHERE_RINGS - 1, seg + 1), ring_vertex(SPHERE_RINGS - 1, seg)))
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in verts]
    lines += [f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in verts]
    lines += [f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in faces]
    return "\n".join(lines) + "\n"


def unit_cylinder_obj() -> str:
    """A cylinder of radius 1 and length 1 along z, centred on the origin; flat caps."""
    n = CYLINDER_SEGMENTS
    lines: list[str] = []
    ring = [(math.cos(2 * math.pi * k / n), math.sin(2 * math.pi * k / n)) for k in range(n)]
    for x, y in ring:  # side vertices 1..2n: bottom, top alternating
        lines += [f"v {x:.6f} {y:.6f} -0.5", f"v {x:.6f} {y:.6f} 0.5"]
    for x, y in ring:  # cap vertices 2n+1..4n
        lines += [f"v {x:.6f} {y:.6f} -0.5", f"v {x:.6f} {y:.6f} 0.5"]
    lines += ["v 0 0 -0.5", "v 0 0 0.5"]  # centres 4n+1, 4n+2
    for x, y in ring:
        lines.append(f"vn {x:.6f} {y:.6f} 0")  # normals 1..n
    lines += ["vn 0 0 -1", "vn 0 0 1"]  # n+1, n+2
    for k in range(n):
        j = (k + 1) % n
        b0, t0, b1, t1 = 2 * k + 1, 2 * k + 2, 2 * j + 1, 2 * j + 2
        lines.append(f"f {b0}//{k + 1} {b1}//{j + 1} {t1}//{j + 1}")
        lines.append(f"f {b0}//{k + 1} {t1}//{j + 1} {t0}//{k + 1}")
        cb0, ct0, cb1, ct1 = 2 * n + 2 * k + 1, 2 * n + 2 * k + 2, 2 * n + 2 * j + 1, 2 * n + 2 * j + 2
        lines.append(f"f {4 * n + 1}//{n + 1} {cb1}//{n + 1} {cb0}//{n + 1}")
        lines.append(f"f {4 * n + 2}//{n + 2} {ct0}//{n + 2} {ct1}//{n + 2}")
    return "\n".join(lines) + "\n"


def write_meshes(folder: Path) -> dict[str, str]:
    """Write the unit meshes into ``folder``; returns their paths by shape name."""
    paths = {"sphere": folder / "unit_sphere.obj", "cylinder": folder / "unit_cylinder.obj"}
    paths["sphere"].write_text(unit_sphere_obj(), encoding="ascii")
    paths["cylinder"].write_text(unit_cylinder_obj(), encoding="ascii")
    return {k: str(v) for k, v in paths.items()}

"""A scene's primitive obstacles packed as flat tensors, and their distance field written
component by component, for fused kernels.

`Scene.query` evaluates (N, M, 3) tensors per obstacle kind: many separate passes over
memory. `min_distance` takes the x, y, z coordinates as separate tensors of any shape and
only uses elementwise operations, so torch.compile
turns it (together with whatever computes the points) into one loop with no intermediate
tensors. The formulas are the ones of armaware_ros.scene.primitives (distance only);
test_scene checks that both agree.

Packing: one (M, 15) tensor per kind, rows [R row-major (9), t (3), p0, p1, p2]:
box half extents (p0, p1, p2); sphere radius p0; cylinder and capsule radius p0 and half
length p1; plane nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

KINDS = ("box", "sphere", "cylinder", "capsule", "plane")


@dataclass(frozen=True)
class PackedPrimitives:
    box: torch.Tensor
    sphere: torch.Tensor
    cylinder: torch.Tensor
    capsule: torch.Tensor
    plane: torch.Tensor

    def tensors(self) -> tuple[torch.Tensor, ...]:
        return tuple(getattr(self, k) for k in KINDS)


def _parameters(obstacle) -> list[float]:
    if obstacle.kind == "box":
        return [s / 2.0 for s in obstacle.size]
    if obstacle.kind == "sphere":
        return [obstacle.radius, 0.0, 0.0]
    if obstacle.kind in ("cylinder", "capsule"):
        return [obstacle.radius, obstacle.length / 2.0, 0.0]
    return [0.0, 0.0, 0.0]


def pack(obstacles, dtype: torch.dtype = torch.float32) -> PackedPrimitives:
    """Primitive obstacles (armaware_ros.scene.scene.Obstacle) -> PackedPrimitives; meshes are refused."""
    rows: dict[str, list[list[float]]] = {k: [] for k in KINDS}
    for o in obstacles:
        if o.kind not in rows:
            raise ValueError(f"obstacle '{o.id}': {o.kind} obstacles cannot be packed (primitives only)")
        pose = np.asarray(o.pose, dtype=np.float64)
        rows[o.kind].append(list(pose[:3, :3].reshape(-1)) + list(pose[:3, 3]) + _parameters(o))
    return PackedPrimitives(**{k: torch.tensor(v, dtype=dtype).reshape(-1, 15) for k, v in rows.items()})


def _local(x, y, z, T):
    """Points in the frame of one obstacle row T (15,): R^T (p - t), as three tensors."""
    dx, dy, dz = x - T[9], y - T[10], z - T[11]
    return (dx * T[0] + dy * T[3] + dz * T[6],
            dx * T[1] + dy * T[4] + dz * T[7],
            dx * T[2] + dy * T[5] + dz * T[8])


def _hypot2(a, b):
    return (a * a + b * b).sqrt()


def min_distance(x, y, z, box, sphere, cylinder, capsule, plane):
    """Smallest signed distance over all packed obstacles at the points (x, y, z) (three tensors
    of one shape) -> tensor of that shape (+inf without obstacles).

    One obstacle at a time rather than a reduction over an obstacle axis: inductor then
    vectorizes over the points (measured 4x faster than the reduced form for four boxes). The
    price: torch.compile specializes on the number of obstacles of each kind."""
    best = torch.full_like(x, float("inf"))
    for i in range(box.shape[0]):
        T = box[i]
        lx, ly, lz = _local(x, y, z, T)
        qx, qy, qz = lx.abs() - T[12], ly.abs() - T[13], lz.abs() - T[14]
        ox, oy, oz = qx.clamp_min(0.0), qy.clamp_min(0.0), qz.clamp_min(0.0)
        d = (ox * ox + oy * oy + oz * oz).sqrt() + torch.maximum(torch.maximum(qx, qy), qz).clamp_max(0.0)
        best = torch.minimum(best, d)
    for i in range(sphere.shape[0]):
        T = sphere[i]
        lx, ly, lz = _local(x, y, z, T)
        best = torch.minimum(best, (lx * lx + ly * ly + lz * lz).sqrt() - T[12])
    for i in range(cylinder.shape[0]):
        T = cylinder[i]
        lx, ly, lz = _local(x, y, z, T)
        qr, qz = _hypot2(lx, ly) - T[12], lz.abs() - T[13]
        best = torch.minimum(best, _hypot2(qr.clamp_min(0.0), qz.clamp_min(0.0)) + torch.maximum(qr, qz).clamp_max(0.0))
    for i in range(capsule.shape[0]):
        T = capsule[i]
        lx, ly, lz = _local(x, y, z, T)
        off = lz - torch.maximum(torch.minimum(lz, T[13]), -T[13])
        best = torch.minimum(best, (lx * lx + ly * ly + off * off).sqrt() - T[12])
    for i in range(plane.shape[0]):
        best = torch.minimum(best, _local(x, y, z, plane[i])[2])
    return best

"""Smallest sphere clearance d = min_s (SDF(c_s) - r_s) as one fused, compiled kernel.

For every configuration and every robot sphere: the sphere centre from the FK of its
frame, the distance to every primitive obstacle, the minimum. Written with elementwise
operations only, so torch.compile (inductor, C++ on the CPU) turns the whole chain into a
single loop without intermediate tensors: brute force over all spheres, but about 20
times cheaper per sphere than `Scene.distance` in eager mode, and no pruning
bookkeeping (armaware_ros.constraints.clearance prunes; it is the path for mesh
obstacles and for when no compiler is available).

Compilation takes some 15 s the first time in a process on this CPU, even when torch's cache in
/tmp/torchinductor_<user> already holds the code (twenty-eighth session, one thread: 14 s, about 6 s
of it torch.compile's own first use; dynamo's tracing is most of the rest), and again for a new
combination of obstacle kinds or frame counts (a fresh process's first 1000-candidate Panda request:
four compilations, 25 of its 35 s); a first call on a typical batch does it ahead of time.
"""

from __future__ import annotations

import torch

from armaware_ros.compiled import SHORT_VECTORS, CompiledFunction
from armaware_ros.constraints.robot_spheres import RobotSpheres
from armaware_ros.kinematics.tree import FkResult
from armaware_ros.scene.packed_primitives import PackedPrimitives, min_distance, pack
from armaware_ros.scene.scene import Scene

EAGER_CHUNK = 2048  # rows per eager call: the eager path materializes (rows, spheres, obstacles)


def sphere_clearance(R, p, frame, local, radius, box, sphere, cylinder, capsule, plane):
    """R (P, F, 3, 3), p (P, F, 3) frames of P configurations; frame (S,) the frame of each
    sphere; local (P or 1, S, 3) centres in their frames; radius (S,) -> d (P,), sphere (P,)."""
    Rf, pf = R[:, frame], p[:, frame]
    lx, ly, lz = local[..., 0], local[..., 1], local[..., 2]
    x = Rf[..., 0, 0] * lx + Rf[..., 0, 1] * ly + Rf[..., 0, 2] * lz + pf[..., 0]
    y = Rf[..., 1, 0] * lx + Rf[..., 1, 1] * ly + Rf[..., 1, 2] * lz + pf[..., 1]
    z = Rf[..., 2, 0] * lx + Rf[..., 2, 1] * ly + Rf[..., 2, 2] * lz + pf[..., 2]
    d = min_distance(x, y, z, box, sphere, cylinder, capsule, plane) - radius
    return d.min(dim=1)


def chunked_sphere_clearance(R, p, frame, local, radius, *obstacles):
    """`sphere_clearance` eagerly, EAGER_CHUNK configurations at a time."""
    P = R.shape[0]
    if P <= EAGER_CHUNK:
        return sphere_clearance(R, p, frame, local, radius, *obstacles)
    parts = []
    for start in range(0, P, EAGER_CHUNK):
        rows = slice(start, start + EAGER_CHUNK)
        part_local = local if local.shape[0] == 1 else local[rows]
        parts.append(sphere_clearance(R[rows], p[rows], frame, part_local, radius, *obstacles))
    return torch.cat([d for d, _ in parts]), torch.cat([s for _, s in parts])


# One compilation per process, shared by every kernel instance; uncompiled it is exact too.
_compiled_clearance = CompiledFunction(sphere_clearance, "the clearance kernel", eager=chunked_sphere_clearance,
                                       options=SHORT_VECTORS)


def capped(d: torch.Tensor, sphere: torch.Tensor, cap: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Clearances at or above the cap reported as the cap, with sphere -1."""
    above = d >= cap
    return torch.where(above, torch.as_tensor(cap, dtype=d.dtype), d), torch.where(above, -1, sphere)


def _has_meshes(scene: Scene) -> bool:
    """Mesh obstacles cannot be packed: such a scene is queried through Scene.distance."""
    return any(o.kind == "mesh" for o in scene.obstacles)


class ClearanceKernel:
    """min over spheres of (scene SDF at the centre - radius), per configuration.

    Compiled on first use (compile=False: never); falls back to the same function uncompiled
    (with a warning) when compilation fails, and to centres + Scene.distance when the scene
    has mesh obstacles."""

    def __init__(self, compile: bool = True):
        self.compile = compile
        self._packed: tuple[Scene, torch.dtype, PackedPrimitives] | None = None

    def obstacles(self, scene: Scene, dtype: torch.dtype) -> tuple[torch.Tensor, ...]:
        """The scene's primitive obstacles packed for `sphere_clearance` (cached per scene and dtype)."""
        if self._packed is None or self._packed[0] is not scene or self._packed[1] != dtype:
            self._packed = (scene, dtype, pack(scene.obstacles, dtype))
        return self._packed[2].tensors()

    def prepare(self, scene: Scene, dtype: torch.dtype) -> None:
        """Pack the scene now, before a compiled graph traces through `obstacles` (a graph traced
        on the empty cache guards on it and compiles again); nothing for a mesh scene."""
        if not _has_meshes(scene):
            self.obstacles(scene, dtype)

    def __call__(self, scene: Scene, R: torch.Tensor, p: torch.Tensor, frame: torch.Tensor, local: torch.Tensor,
                 radius: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """R (P, F, 3, 3), p (P, F, 3), frame (S,), local (P or 1, S, 3), radius (S,) -> d (P,), sphere (P,)."""
        if _has_meshes(scene):
            centres = (R[:, frame] @ local.unsqueeze(-1)).squeeze(-1) + p[:, frame]
            return (scene.distance(centres.reshape(-1, 3)).reshape(centres.shape[:2]) - radius).min(dim=1)
        args = (R, p, frame, local, radius, *self.obstacles(scene, R.dtype))
        return (_compiled_clearance if self.compile else chunked_sphere_clearance)(*args)


class FusedClearance:
    """Drop-in for GroupedClearance.query with a ClearanceKernel over all robot spheres."""

    def __init__(self, spheres: RobotSpheres, compile: bool = True):
        self.spheres = spheres
        self.kernel = ClearanceKernel(compile)

    def query(self, scene: Scene, fk: FkResult, hand_local: torch.Tensor, cap: float = float("inf"),
              exact_branch: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """fk with batch (B, K) -> min(d, cap) (B, K) and the sphere attaining d (-1 where d >= cap)."""
        B, K = fk.R.shape[:2]
        dtype = fk.R.dtype
        R = fk.R.reshape(B * K, *fk.R.shape[2:])
        p = fk.p.reshape(B * K, *fk.p.shape[2:])
        table = self.spheres.local_table(hand_local, dtype)
        local = table if table.shape[0] == 1 else table.repeat_interleave(K, dim=0)
        d, sphere = self.kernel(scene, R, p, self.spheres.frame, local, self.spheres.radius.to(dtype))
        d, sphere = capped(d, sphere, cap)
        return d.reshape(B, K), sphere.reshape(B, K)

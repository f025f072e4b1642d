"""A scene: obstacles with poses, composed into one signed distance field by min.

Batched query: points (N, 3) in the scene frame (the arm's base frame) -> distance (N,)
and gradient (N, 3). Obstacles of one kind are evaluated together as (N, M) tensors.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from armaware_ros.scene import primitives
from armaware_ros.scene.mesh_sdf import MeshSdf

PRIMITIVE_KINDS = ("box", "sphere", "cylinder", "capsule", "plane")
KINDS = PRIMITIVE_KINDS + ("mesh",)


@dataclass
class Obstacle:
    """kind: box (size = full extents x, y, z) | sphere (radius) | cylinder / capsule
    (radius, length along local z; a capsule's length excludes its caps) | plane (solid
    below the pose's xy plane) | mesh (MeshSdf)."""

    id: str
    kind: str
    pose: np.ndarray  # (4, 4) obstacle frame in the scene frame
    size: tuple[float, ...] = ()
    radius: float = 0.0
    length: float = 0.0
    mesh: MeshSdf | None = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"obstacle '{self.id}': unknown type '{self.kind}' (known: {list(KINDS)})")
        if self.kind == "box" and (len(self.size) != 3 or min(self.size) <= 0):
            raise ValueError(f"obstacle '{self.id}': a box needs size [x, y, z] > 0, got {self.size}")
        if self.kind in ("sphere", "cylinder", "capsule") and self.radius <= 0:
            raise ValueError(f"obstacle '{self.id}': a {self.kind} needs radius > 0")
        if self.kind in ("cylinder", "capsule") and self.length < 0:
            raise ValueError(f"obstacle '{self.id}': a {self.kind} needs length >= 0")
        if self.kind == "mesh" and self.mesh is None:
            raise ValueError(f"obstacle '{self.id}': a mesh obstacle needs a mesh")
        R = self.pose[:3, :3]
        if not np.all(np.isfinite(self.pose)) or np.abs(R.T @ R - np.eye(3)).max() > 1e-6:
            raise ValueError(f"obstacle '{self.id}': pose must be finite with an orthonormal rotation")


@dataclass
class _Group:
    ids: list[int]
    R: torch.Tensor  # (M, 3, 3)
    t: torch.Tensor  # (M, 3)
    params: list[torch.Tensor] = field(default_factory=list)


class Scene:
    def __init__(self, obstacles: list[Obstacle], name: str = "scene", support: str | None = None):
        self.name = name
        self.obstacles = list(obstacles)
        ids = [o.id for o in self.obstacles]
        if len(set(ids)) != len(ids):
            raise ValueError(f"scene '{name}': obstacle ids must be unique, got {ids}")
        if support is not None and support not in ids:
            raise ValueError(f"scene '{name}': support surface '{support}' is not an obstacle id {ids}")
        self.support = support
        self._groups: dict[str, _Group] = {}
        for kind in PRIMITIVE_KINDS:
            members = [i for i, o in enumerate(self.obstacles) if o.kind == kind]
            if not members:
                continue
            poses = np.stack([self.obstacles[i].pose for i in members])
            group = _Group(members, torch.tensor(poses[:, :3, :3]), torch.tensor(poses[:, :3, 3]))
            obs = [self.obstacles[i] for i in members]
            if kind == "box":
                group.params = [torch.tensor([o.size for o in obs], dtype=torch.float64) / 2.0]
            elif kind == "sphere":
                group.params = [torch.tensor([o.radius for o in obs], dtype=torch.float64)]
            elif kind in ("cylinder", "capsule"):
                group.params = [torch.tensor([o.radius for o in obs], dtype=torch.float64),
                                torch.tensor([o.length / 2.0 for o in obs], dtype=torch.float64)]
            self._groups[kind] = group
        self._meshes = [i for i, o in enumerate(self.obstacles) if o.kind == "mesh"]
        self._stacked: dict = {}

    def __len__(self) -> int:
        return len(self.obstacles)

    def compose(self, extra: list[Obstacle] | None) -> Scene:
        """This scene plus extra obstacles (e.g. a request's), as a new Scene."""
        if not extra:
            return self
        return Scene(self.obstacles + list(extra), name=self.name, support=self.support)

    def prepare(self, dtype: torch.dtype) -> None:
        """Fill the per-dtype caches of the queries now. A graph torch.compile traces through a
        query whose cache is still empty guards on it being empty, and compiles again, for
        seconds, at the next call."""
        if self._groups:
            self._transform(torch.zeros(1, 3, dtype=dtype))

    def _transform(self, p: torch.Tensor) -> torch.Tensor:
        """Points (N, 3) in the frames of all primitive obstacles at once: (N, M, 3).

        One GEMM, p @ [R_1 ... R_M] - [t_1^T R_1 ... t_M^T R_M], instead of M small products.
        """
        key = (p.dtype, p.device)
        if key not in self._stacked:
            R = torch.cat([g.R for g in self._groups.values()])  # (M, 3, 3)
            t = torch.cat([g.t for g in self._groups.values()])  # (M, 3)
            Rcat = R.permute(1, 0, 2).reshape(3, -1)  # column block m is R_m
            offset = torch.einsum("mj,mji->mi", t, R).reshape(-1)
            self._stacked[key] = (Rcat.to(p), offset.to(p))
        Rcat, offset = self._stacked[key]
        return (p @ Rcat - offset).reshape(p.shape[0], -1, 3)

    def _eval_group(self, kind: str, group: _Group, local: torch.Tensor, grad: bool):
        params = [x.to(local) for x in group.params]
        fn = {
            "box": primitives.box_sdf,
            "sphere": primitives.sphere_sdf,
            "cylinder": primitives.cylinder_sdf,
            "capsule": primitives.capsule_sdf,
            "plane": primitives.plane_sdf,
        }[kind]
        d, g = fn(local, *params, grad=grad)
        if grad:
            g = torch.einsum("mij,nmj->nmi", group.R.to(local), g)
        return d, g

    def query(self, points: torch.Tensor, grad: bool = True) -> tuple[torch.Tensor, torch.Tensor | None, torch.Tensor]:
        """points (N, 3) -> distance (N,), gradient (N, 3) or None, closest obstacle index (N,)."""
        if points.dim() != 2 or points.shape[-1] != 3:
            raise ValueError(f"scene query: expected points of shape (N, 3), got {tuple(points.shape)}")
        if not self.obstacles:
            inf = torch.full(points.shape[:1], float("inf"), dtype=points.dtype, device=points.device)
            return inf, (torch.zeros_like(points) if grad else None), torch.full_like(inf, -1, dtype=torch.long)
        ds, gs, idx = [], [], []
        if self._groups:
            local = self._transform(points)
            start = 0
            for kind, group in self._groups.items():
                m = len(group.ids)
                d, g = self._eval_group(kind, group, local[:, start:start + m], grad)
                start += m
                ds.append(d)
                gs.append(g)
                idx.extend(group.ids)
        for i in self._meshes:
            o = self.obstacles[i]
            R, t = torch.tensor(o.pose[:3, :3]).to(points), torch.tensor(o.pose[:3, 3]).to(points)
            d, g = o.mesh((points - t) @ R)
            ds.append(d[:, None])
            gs.append((g @ R.T)[:, None] if grad else None)
            idx.append(i)
        d_all = torch.cat(ds, dim=1) if len(ds) > 1 else ds[0]
        d, arg = d_all.min(dim=1)
        closest = torch.tensor(idx, device=points.device)[arg]
        if not grad:
            return d, None, closest
        g_all = torch.cat(gs, dim=1)
        g = g_all.gather(1, arg[:, None, None].expand(-1, 1, 3)).squeeze(1)
        return d, g, closest

    def distance(self, points: torch.Tensor) -> torch.Tensor:
        return self.query(points, grad=False)[0]

    def distance_and_gradient(self, points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        d, g, _ = self.query(points, grad=True)
        return d, g

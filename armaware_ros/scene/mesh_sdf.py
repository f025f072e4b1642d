"""Signed distance to a triangle mesh through open3d's RaycastingScene.

The gradient is the unit vector from the closest surface point to the query point
(negated inside), which is the exact gradient of the distance away from the medial
axis. Needs a watertight mesh for the sign; open3d decides inside/outside by ray parity.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch


class MeshSdf:
    def __init__(self, vertices: np.ndarray, faces: np.ndarray, name: str = "mesh"):
        import open3d as o3d

        self.name = name
        self._scene = o3d.t.geometry.RaycastingScene()
        mesh = o3d.t.geometry.TriangleMesh()
        mesh.vertex.positions = o3d.core.Tensor(np.ascontiguousarray(vertices, dtype=np.float32))
        mesh.triangle.indices = o3d.core.Tensor(np.ascontiguousarray(faces, dtype=np.int32))
        self._scene.add_triangles(mesh)
        self._o3d = o3d

    @classmethod
    def from_file(cls, path: Path, scale: float | tuple[float, float, float] = 1.0) -> MeshSdf:
        import trimesh

        if not Path(path).is_file():
            raise FileNotFoundError(f"mesh file does not exist: {path}")
        mesh = trimesh.load(path, force="mesh")
        if len(mesh.faces) == 0:
            raise ValueError(f"mesh file {path} holds no triangles")
        return cls(np.asarray(mesh.vertices) * np.asarray(scale), np.asarray(mesh.faces), str(path))

    def __call__(self, p: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """p (N, 3) in the mesh frame -> distance (N,), gradient (N, 3). Not differentiable."""
        pts = self._o3d.core.Tensor(p.detach().cpu().numpy().astype(np.float32))
        d = torch.from_numpy(self._scene.compute_signed_distance(pts).numpy()).to(p)
        closest = torch.from_numpy(self._scene.compute_closest_points(pts)["points"].numpy()).to(p)
        v = p - closest
        n = v / v.norm(dim=-1, keepdim=True).clamp_min(1e-12)
        return d, n * torch.where(d < 0, -1.0, 1.0).to(p).unsqueeze(-1)

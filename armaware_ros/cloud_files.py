"""Read object point clouds from files: .npy (N, 3), .ply and .pcd (through open3d)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def load_cloud_file(path: str | Path) -> np.ndarray:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"cloud file does not exist: {path}")
    suffix = path.suffix.lower()
    if suffix == ".npy":
        points = np.load(path)
    elif suffix in (".ply", ".pcd"):
        import open3d as o3d

        points = np.asarray(o3d.io.read_point_cloud(str(path)).points)
    else:
        raise ValueError(f"unsupported cloud file type '{suffix}' ({path}); use .npy, .ply or .pcd")
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"{path} holds an array of shape {points.shape}; expected (N, 3)")
    return points

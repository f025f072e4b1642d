"""Scene files (config/scenes/<name>.yaml) -> Scene.

    name: bench_six_obstacles
    frame: base                 # obstacles are given in the arm's base frame
    support: table              # id of the obstacle whose top the object stands on
    obstacles:
      - id: table
        type: box               # box | sphere | cylinder | capsule | plane | mesh
        size: [1.0, 0.8, 0.04]  # box: full extents (m)
        pose: {xyz: [0.5, 0.0, -0.02], rpy: [0, 0, 0]}   # or quat_xyzw: [x, y, z, w]
      - {id: post, type: cylinder, radius: 0.03, length: 0.8, pose: {xyz: [...]}}
      - {id: rail, type: capsule, radius: 0.02, length: 0.5, pose: ...}  # length excludes caps
      - {id: ball, type: sphere, radius: 0.05, pose: ...}
      - {id: wall, type: plane, pose: ...}   # solid below the pose's xy plane (normal = pose z)
      - {id: bunny, type: mesh, file: "pybullet_data:bunny.obj", scale: 1.0, pose: ...}
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from armaware_ros.assets import resolve
from armaware_ros.kinematics.config_paths import load_config_mapping
from armaware_ros.kinematics.urdf import rpy_xyz_to_matrix
from armaware_ros.scene.mesh_sdf import MeshSdf
from armaware_ros.scene.scene import KINDS, Obstacle, Scene


def _numbers(value, n: int, where: str) -> list[float]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ValueError(f"{where}: expected a list of {n} numbers, got {value!r}")
    try:
        out = [float(v) for v in value]
    except (TypeError, ValueError):
        raise ValueError(f"{where}: expected numbers, got {value!r}") from None
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{where}: values must be finite, got {value!r}")
    return out


def parse_pose(spec, where: str) -> np.ndarray:
    if spec is None:
        return np.eye(4)
    if not isinstance(spec, dict):
        raise ValueError(f"{where}: pose must be a mapping with xyz and rpy or quat_xyzw")
    unknown = set(spec) - {"xyz", "rpy", "quat_xyzw"}
    if unknown:
        raise ValueError(f"{where}: unknown pose keys {sorted(unknown)}")
    xyz = _numbers(spec.get("xyz", [0.0, 0.0, 0.0]), 3, f"{where}.xyz")
    if "quat_xyzw" in spec:
        if "rpy" in spec:
            raise ValueError(f"{where}: give either rpy or quat_xyzw, not both")
        x, y, z, w = _numbers(spec["quat_xyzw"], 4, f"{where}.quat_xyzw")
        norm = np.sqrt(x * x + y * y + z * z + w * w)
        if abs(norm - 1.0) > 1e-3:
            raise ValueError(f"{where}.quat_xyzw must be a unit quaternion, norm is {norm:.4f}")
        x, y, z, w = x / norm, y / norm, z / norm, w / norm
        T = np.eye(4)
        T[:3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
        T[:3, 3] = xyz
        return T
    return rpy_xyz_to_matrix(tuple(_numbers(spec.get("rpy", [0.0, 0.0, 0.0]), 3, f"{where}.rpy")), tuple(xyz))


def _positive(entry: dict, key: str, where: str) -> float:
    if key not in entry:
        raise ValueError(f"{where}: missing '{key}'")
    value = _numbers([entry[key]], 1, f"{where}.{key}")[0]
    if value <= 0:
        raise ValueError(f"{where}.{key} must be > 0, got {value}")
    return value


def parse_obstacle(entry, index: int, source: Path) -> Obstacle:
    where = f"{source}: obstacles[{index}]"
    if not isinstance(entry, dict):
        raise ValueError(f"{where}: expected a mapping, got {entry!r}")
    kind = entry.get("type")
    if kind not in KINDS:
        raise ValueError(f"{where}: unknown or missing type {kind!r} (known: {list(KINDS)})")
    oid = str(entry.get("id", f"{kind}_{index}"))
    where = f"{where} ('{oid}')"
    pose = parse_pose(entry.get("pose"), f"{where}.pose")
    if kind == "box":
        size = _numbers(entry.get("size"), 3, f"{where}.size")
        return Obstacle(oid, kind, pose, size=tuple(size))
    if kind == "sphere":
        return Obstacle(oid, kind, pose, radius=_positive(entry, "radius", where))
    if kind in ("cylinder", "capsule"):
        return Obstacle(oid, kind, pose, radius=_positive(entry, "radius", where),
                        length=_positive(entry, "length", where))
    if kind == "plane":
        return Obstacle(oid, kind, pose)
    if "file" not in entry:
        raise ValueError(f"{where}: a mesh obstacle needs 'file'")
    spec = str(entry["file"])
    path = (source.parent / spec) if ":" not in spec and not spec.startswith("/") else resolve(spec)
    scale = entry.get("scale", 1.0)
    scale = _numbers(scale if isinstance(scale, list) else [scale] * 3, 3, f"{where}.scale")
    return Obstacle(oid, kind, pose, mesh=MeshSdf.from_file(path, tuple(scale)))


def load_scene(name_or_path: str | Path) -> Scene:
    """A scene by name (config/scenes/<name>.yaml) or by path."""
    path, data = load_config_mapping("scenes", name_or_path, "scene file")
    obstacles = data.get("obstacles", [])
    if not isinstance(obstacles, list):
        raise ValueError(f"scene file {path}: 'obstacles' must be a list")
    return Scene([parse_obstacle(o, i, path) for i, o in enumerate(obstacles)],
                 name=str(data.get("name", path.stem)), support=data.get("support"))

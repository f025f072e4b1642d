"""Benchmark scenes: a scene file plus where objects go and the reference configuration.

The six scene files (config/scenes/s1_corridor, s2_corner, s3_shelf_top, s4_partition,
b_boundary, r_shelf_reference) are ordinary scene files with two extra keys that the scene
loader ignores and this module reads:

    placement: {x: [lo, hi], y: [lo, hi], yaw: [lo, hi]}     # object position on the support's top
    reference_configuration: {ur5: [...], panda: [...]}     # q_cur for joint proximity (scene R)

An object (its table-frame points, lowest point at z = 0) is placed per object from a
seeded uniform distribution over that region, standing on the top face of the scene's
support obstacle (a box).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from armaware_ros.kinematics.config_paths import find_config
from armaware_ros.scene.scene import Scene
from armaware_ros.scene.scene_file import load_scene

SCENE_ALIASES = {
    "s1": "s1_corridor",
    "s2": "s2_corner",
    "s3": "s3_shelf_top",
    "s4": "s4_partition",
    "b": "b_boundary",
    "r": "r_shelf_reference",
}
# Where an arm has its own calibration of a scene, the alias means that file for that arm: the Panda's
# S1 is S1's corridor with the object 0.12 m nearer (docs/results.md "Panda S1 calibration"), since in
# s1_corridor its RS reached 3.45 % FR, below the 10-35 % band. A scene named in full is
# used as named, whatever the arm.
ARM_SCENE_ALIASES = {"panda": {"s1": "s1_corridor_panda"}}


@dataclass
class BenchScene:
    name: str
    scene: Scene
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    yaw_range: tuple[float, float]
    support_height: float
    reference: dict[str, list[float]]
    source: dict  # the file's contents, its comments aside: what a benchmark result depends on of its scene

    def reference_configuration(self, arm_name: str) -> np.ndarray | None:
        q = self.reference.get(arm_name)
        return None if q is None else np.asarray(q, dtype=np.float64)

    def placement(self, rng: np.random.Generator) -> np.ndarray:
        """(4, 4) object frame (table frame of the object set) -> arm base frame."""
        x, y = rng.uniform(*self.x_range), rng.uniform(*self.y_range)
        yaw = rng.uniform(*self.yaw_range)
        T = np.eye(4)
        c, s = np.cos(yaw), np.sin(yaw)
        T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
        T[:3, 3] = [x, y, self.support_height]
        return T


def _range(spec: dict, key: str, where: str, default=None) -> tuple[float, float]:
    value = spec.get(key, default)
    if not isinstance(value, (list, tuple)) or len(value) != 2 or float(value[0]) > float(value[1]):
        raise ValueError(f"{where}: placement.{key} must be [lo, hi] with lo <= hi, got {value!r}")
    return float(value[0]), float(value[1])


def bench_scene_key(name_or_path: str | Path, arm: str | None = None) -> str | Path:
    """The scene file an alias (s1, s2, s3, s4, b, r) means for `arm` (an arm config's name or path;
    None: the alias's common file); a name or path is returned as it is."""
    alias = str(name_or_path).lower()
    arm_aliases = ARM_SCENE_ALIASES.get(Path(str(arm)).stem, {}) if arm is not None else {}
    return arm_aliases.get(alias) or SCENE_ALIASES.get(alias, name_or_path)


def load_bench_scene(name_or_path: str | Path, arm: str | None = None) -> BenchScene:
    """A benchmark scene by alias (s1, s2, s3, s4, b, r; for `arm`, see ARM_SCENE_ALIASES), name or path."""
    path = find_config("scenes", bench_scene_key(name_or_path, arm))
    raw = yaml.safe_load(path.read_text())
    scene = load_scene(path)
    placement = raw.get("placement")
    if not isinstance(placement, dict):
        raise ValueError(f"scene file {path} has no 'placement' mapping; it is not a benchmark scene")
    if scene.support is None:
        raise ValueError(f"scene file {path} names no support surface")
    support = next(o for o in scene.obstacles if o.id == scene.support)
    if support.kind != "box":
        raise ValueError(f"scene file {path}: the support '{support.id}' must be a box")
    top = support.pose[:3, :3] @ np.array([0.0, 0.0, support.size[2] / 2]) + support.pose[:3, 3]
    reference = raw.get("reference_configuration") or {}
    return BenchScene(
        name=scene.name,
        scene=scene,
        x_range=_range(placement, "x", str(path)),
        y_range=_range(placement, "y", str(path)),
        yaw_range=_range(placement, "yaw", str(path), [0.0, 2 * np.pi]),
        support_height=float(top[2]),
        reference={str(k): list(map(float, v)) for k, v in reference.items()},
        source=raw,
    )

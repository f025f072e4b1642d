"""The simulated cell from names: arm config, scene file, object (manifest id or primitive).

Above both sim/ (MuJoCo worlds) and data/ (the object set), which it joins for the fake hardware.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from armaware_ros.data.objects import ObjectEntry, convex_parts, primitive_mesh, rest_pose, table_mesh
from armaware_ros.kinematics.arm import load_arm
from armaware_ros.scene.scene import Scene
from armaware_ros.scene.scene_file import load_scene
from armaware_ros.sim.fake_robot import FakeRobot
from armaware_ros.sim.robot_world import RobotWorld


def support_top(scene: Scene, xy: np.ndarray) -> float:
    """Height of the scene's support surface at `xy` (base frame)."""
    if scene.support is None:
        raise ValueError(f"scene '{scene.name}' names no support surface for the object")
    ob = next(o for o in scene.obstacles if o.id == scene.support)
    if ob.kind == "plane":
        return float(ob.pose[2, 3])
    if ob.kind != "box":
        raise ValueError(f"support surface '{ob.id}' must be a box or a plane, it is a {ob.kind}")
    if abs(ob.pose[2, 2]) < 0.999:
        raise ValueError(f"support box '{ob.id}' must be level (its z axis vertical)")
    local = ob.pose[:3, :3].T @ (np.array([xy[0], xy[1], ob.pose[2, 3]]) - ob.pose[:3, 3])
    if np.any(np.abs(local[:2]) > np.asarray(ob.size[:2]) / 2):
        raise ValueError(f"object position {xy.tolist()} is not above the support surface '{ob.id}'")
    return float(ob.pose[2, 3] + ob.size[2] / 2)


def object_entry(spec: str, manifest=None) -> ObjectEntry:
    """A manifest object by id, or "primitive:<shape>:<sizes>" placed in its stable pose."""
    if spec.startswith("primitive:"):
        mesh = primitive_mesh(spec)
        return ObjectEntry(id=spec, family=spec.split(":")[1], mesh=spec, scale=1.0,
                           rest_pose=rest_pose(mesh).tolist(), split="none")
    if manifest is None:
        from armaware_ros.data.dataset import load_manifest

        manifest = load_manifest()
    for entry in manifest.objects:
        if entry.id == spec:
            return entry
    raise ValueError(f"unknown object '{spec}': neither a primitive spec nor an id in the dataset manifest")


def object_pose_in_base(scene: Scene, xy, yaw: float) -> np.ndarray:
    """Table frame (object resting at the origin, z = 0 on the table) -> base frame."""
    xy = np.asarray(xy, dtype=np.float64)
    T = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = [xy[0], xy[1], support_top(scene, xy)]
    return T


@dataclass
class PlacedObject:
    entry: ObjectEntry
    mesh_table: trimesh.Trimesh   # in the table frame: resting on z = 0, centred at x = y = 0
    table_to_base: np.ndarray     # 4x4

    def mesh_in_base(self) -> trimesh.Trimesh:
        mesh = self.mesh_table.copy()
        mesh.apply_transform(self.table_to_base)
        return mesh


def build_fake_robot(arm: str, scene: str, object_spec: str | None, xy=(0.5, 0.0), yaw: float = 0.0
                     ) -> tuple[FakeRobot, PlacedObject | None]:
    """The simulated robot and where its object is (None without object)."""
    arm_model = load_arm(arm)
    scene_model = load_scene(scene)
    parts, placed = None, None
    if object_spec:
        entry = object_entry(object_spec)
        placed = PlacedObject(entry, table_mesh(entry), object_pose_in_base(scene_model, xy, yaw))
        parts = convex_parts(entry)
    world = RobotWorld(arm_model, scene_model, object_parts=parts,
                       object_pose=None if placed is None else placed.table_to_base)
    return FakeRobot(world), placed

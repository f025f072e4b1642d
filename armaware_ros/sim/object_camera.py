"""The fake hardware's depth camera: the simulated single-view camera of the dataset
(sim.depth_camera), placed on the robot's side of the object, clouds in the base frame.

Only the object and its table are ray cast (the scene's other obstacles do not occlude),
which matches how the grasp model's training clouds were made.
"""

from __future__ import annotations

import numpy as np
import trimesh

from armaware_ros.sim.depth_camera import CameraOptions, DepthCamera, resample

CAMERA_DISTANCE_M = 0.55
CAMERA_ELEVATION_DEG = 50.0
# Quarter resolution of the dataset camera: still ~10x more object pixels than the 2048 points
# kept, at a quarter of the ray-casting cost (the fake hardware captures at a steady rate).
CAMERA_OPTIONS = CameraOptions(width=320, height=240)


class ObjectCamera:
    def __init__(self, mesh_table: trimesh.Trimesh, table_to_base: np.ndarray, seed: int = 0, points: int = 2048):
        self.mesh = mesh_table
        self.table_to_base = np.asarray(table_to_base, dtype=np.float64)
        self.points = points
        self.camera = DepthCamera(CAMERA_OPTIONS)
        self.rng = np.random.default_rng(seed)
        lo, hi = mesh_table.bounds
        self.target = (lo + hi) / 2
        # Look from the robot's side: the base origin seen in the table frame gives the azimuth.
        base_in_table = np.linalg.inv(self.table_to_base)[:3, 3]
        toward_robot = base_in_table[:2] - self.target[:2]
        azimuth = np.arctan2(toward_robot[1], toward_robot[0]) + self.rng.uniform(-0.5, 0.5)
        elevation = np.radians(CAMERA_ELEVATION_DEG)
        self.eye = self.target + CAMERA_DISTANCE_M * np.array(
            [np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])

    def capture(self, object_pose: np.ndarray | None = None) -> np.ndarray:
        """(points, 3) float64 partial cloud of the object in the arm's base frame.

        `object_pose` (4x4, base frame) is where the simulation has the object now (it may
        have been moved by a grasp); the camera stays where it was mounted.
        """
        pose = self.table_to_base if object_pose is None else np.asarray(object_pose, dtype=np.float64)
        moved = np.linalg.inv(self.table_to_base) @ pose  # object motion, in the camera's table frame
        mesh = self.mesh.copy()
        mesh.apply_transform(moved)
        cloud = self.camera.capture(mesh, self.eye, self.target, self.rng)
        if len(cloud) < 16:
            raise RuntimeError(f"the camera at {self.eye.round(3).tolist()} sees only {len(cloud)} object points")
        cloud = resample(cloud, self.points, self.rng).astype(np.float64)
        return cloud @ self.table_to_base[:3, :3].T + self.table_to_base[:3, 3]

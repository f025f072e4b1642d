"""Simulated single-view depth camera: partial point clouds of an object on the table.

A pinhole camera (640x480, 45 deg vertical field of view) looks at the object from a
random viewpoint above the table; depth comes from ray casting the object mesh and the
table (open3d RaycastingScene). Noise model (structured-light / ToF style): per-pixel
Gaussian noise along the ray with std sigma(z) = sigma0 + k (z - 0.4)^2 (z the depth in m;
after Nguyen et al. 2012 for the Kinect), and random pixel dropout. The cloud is cropped to
the object the way a tabletop pipeline would: points above the table (z > crop_height)
within a crop radius of the object's position, then resampled to a fixed count by
farthest-point sampling (duplicating points when a view sees fewer).

All clouds are in the table frame (z up, table top at z = 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d
import trimesh


@dataclass
class CameraOptions:
    width: int = 640
    height: int = 480
    fov_y_deg: float = 45.0
    distance: tuple[float, float] = (0.4, 0.7)  # m, camera to object centre
    elevation_deg: tuple[float, float] = (20.0, 75.0)
    noise_sigma0: float = 0.0012  # m
    noise_k: float = 0.0019  # m / m^2
    dropout: float = 0.02
    crop_height: float = 0.008  # m above the table (a little above the depth noise on the table)
    crop_margin: float = 0.03  # m beyond the object's horizontal bounding radius
    table_half_size: float = 1.0  # m


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Camera-to-table rotation (columns: camera x right, y down, z forward)."""
    forward = target - eye
    forward /= np.linalg.norm(forward)
    up = np.array([0.0, 0.0, 1.0])
    right = np.cross(forward, up)
    if np.linalg.norm(right) < 1e-6:  # looking straight down
        right = np.array([1.0, 0.0, 0.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    return np.column_stack([right, down, forward])


class DepthCamera:
    VERSION = 2  # bump when the rendering or the noise changes (invalidates cached clouds)

    def __init__(self, options: CameraOptions | None = None, noise: bool = True):
        self.options = options or CameraOptions()
        self.noise = noise
        o = self.options
        fy = (o.height / 2) / np.tan(np.radians(o.fov_y_deg) / 2)
        u, v = np.meshgrid(np.arange(o.width) + 0.5, np.arange(o.height) + 0.5)
        dirs = np.stack([(u - o.width / 2) / fy, (v - o.height / 2) / fy, np.ones_like(u)], axis=-1)
        self._pixel_dirs = dirs.reshape(-1, 3)  # camera frame, z = 1

    def _scene(self, mesh: trimesh.Trimesh) -> o3d.t.geometry.RaycastingScene:
        scene = o3d.t.geometry.RaycastingScene()
        scene.add_triangles(o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)),
                            o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)))
        h = self.options.table_half_size
        table = trimesh.creation.box(extents=[2 * h, 2 * h, 0.04])
        table.apply_translation([0, 0, -0.02])
        scene.add_triangles(o3d.core.Tensor(np.asarray(table.vertices, np.float32)),
                            o3d.core.Tensor(np.asarray(table.faces, np.uint32)))
        return scene

    def capture(self, mesh: trimesh.Trimesh, eye: np.ndarray, target: np.ndarray,
                rng: np.random.Generator | None = None, scene=None) -> np.ndarray:
        """Points (M, 3) in the table frame seen from `eye` looking at `target`, cropped to the object."""
        o = self.options
        rng = rng or np.random.default_rng(0)
        eye = np.asarray(eye, float)
        R = look_at(eye, np.asarray(target, float))
        dirs = self._pixel_dirs[self._roi(mesh, eye, R)] @ R.T  # z-depth 1 along the optical axis
        rays = np.concatenate([np.broadcast_to(eye, dirs.shape), dirs], axis=1).astype(np.float32)
        scene = scene or self._scene(mesh)
        t_hit = scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy().astype(np.float64)
        hit = np.isfinite(t_hit)
        depth = t_hit[hit]  # rays have unit z-component in the camera frame: t is the depth
        d = dirs[hit]
        if self.noise:
            sigma = o.noise_sigma0 + o.noise_k * (depth - 0.4) ** 2
            depth = depth + rng.normal(size=depth.shape) * sigma
            keep = rng.random(depth.shape) >= o.dropout
            depth, d = depth[keep], d[keep]
        points = np.asarray(eye)[None, :] + d * depth[:, None]
        lo, hi = mesh.bounds
        centre = (lo + hi) / 2
        radius = 0.5 * np.linalg.norm((hi - lo)[:2]) + o.crop_margin
        inside = (points[:, 2] > o.crop_height) & (np.linalg.norm(points[:, :2] - centre[:2], axis=1) < radius)
        return points[inside]

    def _roi(self, mesh: trimesh.Trimesh, eye: np.ndarray, R: np.ndarray) -> np.ndarray:
        """Indices of the pixels whose rays can reach the crop volume (object bounds grown by
        the crop margin): the other pixels are cropped away anyway, so they are not cast."""
        o = self.options
        lo, hi = mesh.bounds
        lo = lo - np.array([o.crop_margin, o.crop_margin, 0.0])
        hi = hi + np.array([o.crop_margin, o.crop_margin, 0.0])
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        cam = (corners - eye) @ R  # camera frame
        if np.any(cam[:, 2] <= 1e-6):
            return np.arange(len(self._pixel_dirs))  # the crop volume reaches behind the camera
        fy = (o.height / 2) / np.tan(np.radians(o.fov_y_deg) / 2)
        u = cam[:, 0] / cam[:, 2] * fy + o.width / 2
        v = cam[:, 1] / cam[:, 2] * fy + o.height / 2
        u0, u1 = (int(np.clip(np.floor(u.min()) - 1, 0, o.width)), int(np.clip(np.ceil(u.max()) + 1, 0, o.width)))
        v0, v1 = (int(np.clip(np.floor(v.min()) - 1, 0, o.height)), int(np.clip(np.ceil(v.max()) + 1, 0, o.height)))
        cols, rows = np.meshgrid(np.arange(u0, u1), np.arange(v0, v1))
        return (rows * o.width + cols).ravel()

    def random_eye(self, mesh: trimesh.Trimesh, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        o = self.options
        lo, hi = mesh.bounds
        target = (lo + hi) / 2
        dist = rng.uniform(*o.distance)
        elev = np.radians(rng.uniform(*o.elevation_deg))
        azim = rng.uniform(0, 2 * np.pi)
        eye = target + dist * np.array([np.cos(elev) * np.cos(azim), np.cos(elev) * np.sin(azim), np.sin(elev)])
        return eye, target

    def random_views(self, mesh: trimesh.Trimesh, rng: np.random.Generator, views: int, points: int) -> np.ndarray:
        """(views, points, 3) float32 partial clouds from random viewpoints, resampled by FPS."""
        scene = self._scene(mesh)
        out = np.zeros((views, points, 3), np.float32)
        for v in range(views):
            for _ in range(10):
                eye, target = self.random_eye(mesh, rng)
                cloud = self.capture(mesh, eye, target, rng, scene)
                if len(cloud) >= 16:
                    break
            else:
                raise RuntimeError("the depth camera saw fewer than 16 object points in 10 random views")
            out[v] = resample(cloud, points, rng)
        return out


def resample(cloud: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """Exactly `count` points: farthest-point sampling when there are more, random
    duplicates added when there are fewer."""
    if len(cloud) >= count:
        # open3d starts FPS at index 0: shuffle first so the start point is random (seeded).
        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud[rng.permutation(len(cloud))].astype(np.float64)))
        return np.asarray(pcd.farthest_point_down_sample(count).points, np.float32)
    extra = rng.integers(0, len(cloud), size=count - len(cloud))
    return np.concatenate([cloud, cloud[extra]]).astype(np.float32)

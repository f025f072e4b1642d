"""Training batches for the grasp model, built from the grasp dataset (armaware_ros.data).

Per object: V partial clouds from the dataset's simulated depth camera (rendered here per
object and cached under .cache/training/clouds/, see `render_clouds`), resampled to the
encoder's input size by farthest-point sampling, and its grasps (wrist pose in the table
frame, target hand joints, success label). A batch draws C objects, one random view each,
and for each object K successful grasps (for the diffusion loss and the joint regressor)
and K_e grasps with balanced labels (for the evaluator). Every batch is rotated by a random
yaw about the table's z axis (cloud and poses together): the table frame has no preferred
horizontal direction, and the model is used in arm base frames with any yaw.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from armaware_ros.geometry.pose_vector import pose7_to_matrix
from armaware_ros.model.encoder import Grouping, PointCloudEncoder, farthest_point_sample
from armaware_ros.model.normalization import PoseNormalizer


@dataclass
class GraspBatch:
    points: torch.Tensor  # (C, P, 3) normalized encoder input
    grouping: Grouping | None  # precomputed set-abstraction indices of these clouds
    pose: torch.Tensor  # (C, K, 9) normalized successful wrist poses
    joints: torch.Tensor  # (C, K, J) their target joints (rad)
    eval_pose: torch.Tensor  # (C, Ke, 9)
    eval_joints: torch.Tensor  # (C, Ke, J)
    eval_label: torch.Tensor  # (C, Ke) float 0/1


def fps_resample(clouds: torch.Tensor, count: int, chunk: int = 512) -> torch.Tensor:
    """(M, N, 3) -> (M, count, 3) by batched farthest-point sampling (cyclic repeat if N < count)."""
    M, N, _ = clouds.shape
    if N < count:
        return clouds[:, torch.arange(count) % N]
    out = []
    for i in range(0, M, chunk):
        part = clouds[i : i + chunk]
        idx = farthest_point_sample(part, count)
        out.append(torch.gather(part, 1, idx.unsqueeze(-1).expand(-1, -1, 3)))
    return torch.cat(out)


def yaw_matrices(angles: torch.Tensor) -> torch.Tensor:
    c, s = torch.cos(angles), torch.sin(angles)
    R = torch.zeros(*angles.shape, 3, 3)
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1] = c, -s, s, c
    R[..., 2, 2] = 1.0
    return R


CLOUD_CACHE = Path(__file__).resolve().parents[2] / ".cache" / "training" / "clouds"


def render_clouds(
    manifest,
    object_ids: list[str],
    views: int,
    points: int,
    seed: int,
    resolution: tuple[int, int] | None = None,
    cache_dir: Path | None = CLOUD_CACHE,
    progress: bool = False,
) -> dict[str, np.ndarray]:
    """Partial clouds of the given objects, rendered with the dataset's depth camera and the
    same per-object random stream as `dataset.partial_clouds`, cached per object.

    `dataset.partial_clouds` renders and caches a whole split at once; training renders per
    object instead so that it can start on the first shard of a dataset still being
    synthesized and add objects later. `resolution` (width, height) may lower the camera's
    pixel count (default 640 x 480) to render faster: the clouds are resampled to `points`
    by farthest-point sampling anyway, and the per-point noise model is unchanged.
    """
    from armaware_ros.data import dataset
    from armaware_ros.sim.depth_camera import CameraOptions, DepthCamera

    options = CameraOptions() if resolution is None else CameraOptions(width=resolution[0], height=resolution[1])
    camera = DepthCamera(options)
    key = hashlib.sha1(json.dumps([views, points, seed, DepthCamera.VERSION, options.__dict__]).encode())
    index = {e.id: k for k, e in enumerate(manifest.objects)}
    out = {}
    for oid in tqdm(object_ids, desc="render partial clouds", disable=not progress, dynamic_ncols=True):
        k = index[oid]
        entry = manifest.objects[k]
        entry_key = hashlib.sha1(key.digest() + json.dumps(entry.to_json()).encode()).hexdigest()[:12]
        path = None if cache_dir is None else Path(cache_dir) / f"{manifest.version}_{oid}_{entry_key}.npy"
        if path is not None and path.is_file():
            out[oid] = np.load(path)
            continue
        rng = np.random.default_rng([seed, k])
        out[oid] = camera.random_views(dataset.object_mesh(entry), rng, views, points)
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(path.stem + ".tmp.npy")
            np.save(tmp, out[oid])
            tmp.replace(path)
    return out


def main(argv: list[str] | None = None) -> int:
    """Pre-render (cache) the training clouds of a split: python -m armaware_ros.model.training_data."""
    import argparse

    from armaware_ros.data import dataset

    p = argparse.ArgumentParser(description=main.__doc__)
    p.add_argument("--data", default="data/grasps")
    p.add_argument("--split", default="train")
    p.add_argument("--views", type=int, default=8)
    p.add_argument("--points", type=int, default=512)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--resolution", type=int, nargs=2, default=None, metavar=("W", "H"))
    args = p.parse_args(argv)
    manifest = dataset.load_manifest(args.data)
    ids = [e.id for e in manifest.split(args.split)]
    render_clouds(manifest, ids, args.views, args.points, args.seed,
                  tuple(args.resolution) if args.resolution else None, progress=True)
    return 0


class GraspTrainingData:
    """Clouds and grasps of one split, held in memory as tensors."""

    def __init__(
        self,
        clouds: torch.Tensor,
        wrist_poses: torch.Tensor,
        joints: torch.Tensor,
        success: torch.Tensor,
        object_index: torch.Tensor,
        object_ids: list[str],
        translation_scale: float,
    ):
        self.clouds = clouds  # (O, V, P, 3) table frame
        self.wrist_poses = wrist_poses  # (N, 4, 4) table frame
        self.joints = joints  # (N, J)
        self.success = success  # (N,) bool
        self.object_index = object_index  # (N,) into clouds
        self.object_ids = object_ids
        self.scale = translation_scale
        self.successes = [torch.nonzero(success & (object_index == o)).flatten() for o in range(len(object_ids))]
        self.failures = [torch.nonzero(~success & (object_index == o)).flatten() for o in range(len(object_ids))]
        self.grouping: Grouping | None = None  # (O * V, ...) after compute_grouping
        self.trainable = [o for o in range(len(object_ids)) if len(self.successes[o]) > 0]
        if not self.trainable:
            raise ValueError("the grasp data hold no successful grasp: nothing to train the diffusion model on")

    @classmethod
    def load(
        cls,
        root: str | Path,
        split: str,
        views: int,
        cloud_points: int,
        input_points: int,
        translation_scale: float,
        seed: int = 0,
        max_objects: int | None = None,
        object_ids: list[str] | None = None,
        resolution: tuple[int, int] | None = None,
        progress: bool = False,
    ) -> GraspTrainingData:
        """Load a split through the dataset loader; optionally only some / the first objects."""
        from armaware_ros.data import dataset  # the dataset package owns the file format

        manifest = dataset.load_manifest(root)
        grasps = dataset.load_grasps(root, split)
        all_ids = [o.id for o in manifest.objects]
        obj_index = np.asarray(grasps.object_index, dtype=np.int64)
        present = {all_ids[k] for k in np.unique(obj_index)}  # objects with grasps in this split
        keep_ids = [o.id for o in manifest.split(split) if o.id in present]
        if object_ids is not None:
            wanted = set(object_ids)
            keep_ids = [i for i in keep_ids if i in wanted]
        if max_objects is not None:
            keep_ids = keep_ids[:max_objects]
        if not keep_ids:
            raise ValueError(f"split '{split}' of {root} has no object with grasps (of those asked for)")
        clouds_by_id = render_clouds(manifest, keep_ids, views, cloud_points, seed, resolution, progress=progress)
        remap = np.full(len(all_ids), -1, dtype=np.int64)
        for new, oid in enumerate(keep_ids):
            remap[all_ids.index(oid)] = new
        new_index = remap[obj_index]
        mask = new_index >= 0
        clouds = torch.as_tensor(np.stack([clouds_by_id[i] for i in keep_ids]), dtype=torch.float32)
        O, V, N, _ = clouds.shape
        clouds = fps_resample(clouds.reshape(O * V, N, 3), input_points).reshape(O, V, input_points, 3)
        poses = pose7_to_matrix(torch.as_tensor(grasps.wrist_pose[mask], dtype=torch.float32))
        return cls(
            clouds=clouds,
            wrist_poses=poses,
            joints=torch.as_tensor(grasps.hand_joints[mask], dtype=torch.float32),
            success=torch.as_tensor(grasps.success[mask], dtype=torch.bool),
            object_index=torch.as_tensor(new_index[mask]),
            object_ids=keep_ids,
            translation_scale=translation_scale,
        )

    def subset(self, objects: list[int]) -> GraspTrainingData:
        """The same data restricted to some object indices (re-indexed)."""
        remap = torch.full((len(self.object_ids),), -1, dtype=torch.long)
        remap[torch.as_tensor(objects)] = torch.arange(len(objects))
        new_index = remap[self.object_index]
        mask = new_index >= 0
        out = GraspTrainingData(
            self.clouds[objects], self.wrist_poses[mask], self.joints[mask], self.success[mask],
            new_index[mask], [self.object_ids[o] for o in objects], self.scale,
        )
        if self.grouping is not None:
            V = self.clouds.shape[1]
            flat = (torch.as_tensor(objects)[:, None] * V + torch.arange(V)).reshape(-1)
            out.grouping = self.grouping[flat]
        return out

    def compute_grouping(self, encoder: PointCloudEncoder, chunk: int = 256) -> None:
        """Precompute the encoder's FPS / kNN indices of every cloud (yaw-invariant), as int16."""
        O, V, P, _ = self.clouds.shape
        flat = self.clouds.reshape(O * V, P, 3)
        parts = [encoder.grouping(flat[i : i + chunk]).to(torch.int16) for i in range(0, O * V, chunk)]
        self.grouping = Grouping.cat(parts)

    @property
    def num_grasps(self) -> int:
        return int(self.success.numel())

    def _pick(self, pool: torch.Tensor, k: int, gen: torch.Generator) -> torch.Tensor:
        return pool[torch.randint(0, len(pool), (k,), generator=gen)]

    def batch(
        self, clouds: int, grasps: int, eval_grasps: int, gen: torch.Generator, augment_yaw: bool = True
    ) -> GraspBatch:
        objs = torch.as_tensor(self.trainable)[torch.randint(0, len(self.trainable), (clouds,), generator=gen)]
        views = torch.randint(0, self.clouds.shape[1], (clouds,), generator=gen)
        pts = self.clouds[objs, views]  # (C, P, 3)
        pos_idx = torch.stack([self._pick(self.successes[int(o)], grasps, gen) for o in objs])
        eval_idx, labels = [], []
        for o in objs.tolist():
            n_fail = eval_grasps // 2 if len(self.failures[o]) else 0
            idx = torch.cat([
                self._pick(self.successes[o], eval_grasps - n_fail, gen),
                self._pick(self.failures[o], n_fail, gen) if n_fail else torch.empty(0, dtype=torch.long),
            ])
            eval_idx.append(idx)
            labels.append(self.success[idx].float())
        eval_idx = torch.stack(eval_idx)
        T_pos, T_eval = self.wrist_poses[pos_idx], self.wrist_poses[eval_idx]
        if augment_yaw:
            R = yaw_matrices(torch.rand(clouds, generator=gen) * 2 * math.pi)  # (C, 3, 3)
            pts = pts @ R.transpose(1, 2)
            Rh = torch.eye(4).repeat(clouds, 1, 1)
            Rh[:, :3, :3] = R
            T_pos = Rh[:, None] @ T_pos
            T_eval = Rh[:, None] @ T_eval
        normalizer = PoseNormalizer(pts.mean(dim=1), self.scale)
        pose = PoseNormalizer(normalizer.centroid[:, None], self.scale).to_vector(T_pos)
        eval_pose = PoseNormalizer(normalizer.centroid[:, None], self.scale).to_vector(T_eval)
        grouping = None
        if self.grouping is not None:
            grouping = self.grouping[objs * self.clouds.shape[1] + views]
        return GraspBatch(
            points=normalizer.normalize_points(pts),
            grouping=grouping,
            pose=pose,
            joints=self.joints[pos_idx],
            eval_pose=eval_pose,
            eval_joints=self.joints[eval_idx],
            eval_label=torch.stack(labels),
        )


if __name__ == "__main__":
    raise SystemExit(main())

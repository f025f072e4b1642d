"""The grasp dataset on disk (data/grasps/) and how to read it.

Layout (version grasps_v1):
- `manifest.json`: {"version", "hand", "seed", "command", "objects": [{"id", "family",
  "mesh", "scale", "rest_pose" (4x4, mesh frame -> table frame), "split"}, ...]}.
  Table-frame points are rest_pose @ (scale * mesh points); see armaware_ros.data.objects.
- `train.npz`, `test.npz` (compressed): `object_index` int32 (N,) into the manifest's
  objects, `wrist_pose` float32 (N, 7) [x, y, z, qx, qy, qz, qw] of the hand's base link
  (palm_link) in the table frame, `pregrasp_joints` float32 (N, 16) (the check's start
  joints), `hand_joints` float32 (N, 16) (target closed joints), `success` bool (N,) (the
  grasp check's verdict). Joint order = config/hands/<hand>.yaml `joints`.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from armaware_ros.data.objects import ObjectEntry, table_mesh

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_ROOT = REPO_ROOT / "data" / "grasps"
SPLITS = ("train", "test")


@dataclass
class Manifest:
    version: str
    hand: str
    seed: int
    command: str
    objects: list[ObjectEntry]

    def split(self, name: str) -> list[ObjectEntry]:
        return [o for o in self.objects if o.split == name]


@dataclass
class GraspSet:
    object_index: np.ndarray  # int32 (N,)
    wrist_pose: np.ndarray  # float32 (N, 7)
    pregrasp_joints: np.ndarray  # float32 (N, 16)
    hand_joints: np.ndarray  # float32 (N, 16)
    success: np.ndarray  # bool (N,)
    object_ids: list[str]  # manifest object ids, indexed by object_index

    def __len__(self) -> int:
        return len(self.success)

    def object_id(self, i: int) -> str:
        return self.object_ids[int(self.object_index[i])]


def load_manifest(root: str | Path = DEFAULT_ROOT) -> Manifest:
    path = Path(root) / "manifest.json"
    if not path.is_file():
        raise FileNotFoundError(f"no grasp dataset manifest at {path}; run python -m armaware_ros.data.synthesis")
    raw = json.loads(path.read_text())
    return Manifest(version=raw["version"], hand=raw["hand"], seed=int(raw["seed"]), command=raw.get("command", ""),
                    objects=[ObjectEntry.from_json(o) for o in raw["objects"]])


def load_grasps(root: str | Path = DEFAULT_ROOT, split: str = "train") -> GraspSet:
    if split not in SPLITS:
        raise ValueError(f"split must be one of {SPLITS}, got '{split}'")
    manifest = load_manifest(root)
    path = Path(root) / f"{split}.npz"
    if not path.is_file():
        raise FileNotFoundError(f"no {split} grasps at {path}")
    with np.load(path) as z:
        arrays = {k: z[k] for k in ("object_index", "wrist_pose", "pregrasp_joints", "hand_joints", "success")}
    ids = [o.id for o in manifest.objects]
    if len(arrays["object_index"]) and arrays["object_index"].max() >= len(ids):
        raise ValueError(f"{path}: object_index points past the manifest's {len(ids)} objects")
    wrong = {manifest.objects[k].split for k in np.unique(arrays["object_index"])} - {split}
    if wrong:
        raise ValueError(f"{path}: holds grasps of objects whose manifest split is {sorted(wrong)}")
    return GraspSet(object_ids=ids, **arrays)


def object_mesh(entry: ObjectEntry) -> trimesh.Trimesh:
    """The object's mesh in the table frame."""
    return table_mesh(entry)


def partial_clouds(root: str | Path = DEFAULT_ROOT, split: str = "train", views: int = 8, points: int = 2048,
                   seed: int = 0, cache_dir: str | Path | None = None) -> dict[str, np.ndarray]:
    """Single-view partial point clouds of every object of a split: {object id: (views,
    points, 3) float32} in the table frame, from the simulated depth camera
    (armaware_ros.sim.depth_camera). Cached under .cache/partial_clouds/ so training does not
    re-render; the cache key covers the manifest, views, points and seed."""
    from armaware_ros.sim.depth_camera import DepthCamera

    manifest = load_manifest(root)
    entries = manifest.split(split)
    key_src = json.dumps([[e.to_json() for e in entries], views, points, seed, DepthCamera.VERSION])
    key = hashlib.sha1(key_src.encode()).hexdigest()[:16]
    cache = Path(cache_dir) if cache_dir else REPO_ROOT / ".cache" / "partial_clouds"
    cache.mkdir(parents=True, exist_ok=True)
    path = cache / f"{manifest.version}_{split}_{key}.npz"
    if path.is_file():
        with np.load(path) as z:
            return {k: z[k] for k in z.files}
    camera = DepthCamera()
    out = {}
    for k, entry in enumerate(manifest.objects):
        if entry.split != split:
            continue
        rng = np.random.default_rng([seed, k])
        out[entry.id] = camera.random_views(object_mesh(entry), rng, views, points)
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, **out)
    tmp.replace(path)
    return out

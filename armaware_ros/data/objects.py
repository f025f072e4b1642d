"""The object set: meshes from installed packages and procedural primitives, each scaled
into a graspable size and set in a stable resting pose on the table.

Families
- `random_urdf`: pybullet_data's random_urdfs/NNN/NNN.obj (the watertight ones). Each is
  a union of overlapping convex blobs; the blobs are the mesh's connected components and
  each is exactly convex, so they are also the object's collision parts in MuJoCo.
- `box`, `cylinder`, `sphere`, `capsule`: trimesh primitives (convex, one part).

An object is named by a mesh spec: an asset spec ("pybullet_data:random_urdfs/000/000.obj",
see armaware_ros.assets) or a primitive spec "primitive:<shape>:<numbers>" with numbers in
metres: box "ex,ey,ez" (extents), cylinder "radius,height", sphere "radius", capsule
"radius,height" (height of the cylindrical part). Table-frame points are
`rest_pose @ (scale * mesh points)`: the rest pose puts the scaled mesh in its most
probable stable pose (trimesh.poses.compute_stable_poses) with its bounding box centred at
x = y = 0 and its lowest point at z = 0.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import lru_cache

import numpy as np
import trimesh

from armaware_ros.assets import pybullet_data_root, resolve

FAMILIES = ("random_urdf", "box", "cylinder", "sphere", "capsule")


@dataclass
class ObjectEntry:
    id: str
    family: str
    mesh: str
    scale: float
    rest_pose: list[list[float]]
    split: str

    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, raw: dict) -> ObjectEntry:
        return cls(id=str(raw["id"]), family=str(raw["family"]), mesh=str(raw["mesh"]),
                   scale=float(raw["scale"]), rest_pose=[list(map(float, r)) for r in raw["rest_pose"]],
                   split=str(raw["split"]))


def primitive_mesh(spec: str) -> trimesh.Trimesh:
    """A "primitive:<shape>:<numbers>" spec -> trimesh (metres, centred at the origin)."""
    try:
        _, shape, numbers = spec.split(":", 2)
        v = [float(x) for x in numbers.split(",")]
    except ValueError as exc:
        raise ValueError(f"bad primitive spec '{spec}': expected primitive:<shape>:<n1,n2,...>") from exc
    if shape == "box" and len(v) == 3:
        return trimesh.creation.box(extents=v)
    if shape == "cylinder" and len(v) == 2:
        return trimesh.creation.cylinder(radius=v[0], height=v[1], sections=32)
    if shape == "sphere" and len(v) == 1:
        return trimesh.creation.icosphere(subdivisions=3, radius=v[0])
    if shape == "capsule" and len(v) == 2:
        return trimesh.creation.capsule(radius=v[0], height=v[1], count=[16, 16])
    raise ValueError(f"bad primitive spec '{spec}': unknown shape or wrong number of values")


@lru_cache(maxsize=64)
def _source_mesh_cached(spec: str) -> trimesh.Trimesh:
    if spec.startswith("primitive:"):
        return primitive_mesh(spec)
    if "*" in spec:  # several files (e.g. the convex parts of a decomposition) as one mesh
        folder, pattern = spec.rsplit("/", 1)
        files = sorted(resolve(folder).glob(pattern))
        if not files:
            raise ValueError(f"object mesh '{spec}' matches no file")
        mesh = trimesh.util.concatenate([trimesh.load(f, force="mesh", process=True) for f in files])
    else:
        mesh = trimesh.load(resolve(spec), force="mesh", process=True)
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ValueError(f"object mesh '{spec}' did not load as a triangle mesh")
    return mesh


def source_mesh(spec: str) -> trimesh.Trimesh:
    """The unscaled mesh named by a mesh spec (a copy: callers may modify it)."""
    return _source_mesh_cached(spec).copy()


def table_mesh(entry: ObjectEntry) -> trimesh.Trimesh:
    """The object's mesh in the table frame (scaled, in its resting pose)."""
    mesh = source_mesh(entry.mesh)
    mesh.apply_scale(entry.scale)
    mesh.apply_transform(np.asarray(entry.rest_pose, dtype=np.float64))
    return mesh


def convex_parts(entry: ObjectEntry) -> list[np.ndarray]:
    """Vertex arrays (table frame) of the object's convex collision parts."""
    mesh = table_mesh(entry)
    if entry.family in ("random_urdf", "package"):
        parts = mesh.split(only_watertight=False)
        return [np.asarray(p.vertices) for p in parts if len(p.vertices) >= 4]
    return [np.asarray(mesh.vertices)]


def rest_pose(mesh: trimesh.Trimesh) -> np.ndarray:
    """4x4 transform putting `mesh` (already scaled) in its most probable stable pose,
    bounding box centred at x = y = 0, lowest point at z = 0."""
    transforms, probs = trimesh.poses.compute_stable_poses(mesh, n_samples=1, threshold=0.0)
    T = np.asarray(transforms[int(np.argmax(probs))]) if len(transforms) else np.eye(4)
    moved = mesh.copy()
    moved.apply_transform(T)
    lo, hi = moved.bounds
    shift = np.eye(4)
    shift[:3, 3] = [-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]]
    return shift @ T


def random_urdf_specs() -> list[str]:
    """Asset specs of pybullet_data's random_urdfs meshes (all that exist; 999 of 1000)."""
    root = pybullet_data_root() / "random_urdfs"
    specs = []
    for i in range(1000):
        rel = f"random_urdfs/{i:03d}/{i:03d}.obj"
        if (root.parent / rel).is_file():
            specs.append(f"pybullet_data:{rel}")
    return specs


def _primitive_specs(rng: np.random.Generator, count: int) -> list[tuple[str, str]]:
    out = []
    shapes = ["box", "cylinder", "sphere", "capsule"]
    for k in range(count):
        shape = shapes[k % 4]
        if shape == "box":
            ext = rng.uniform(0.04, 0.12, size=3)
            ext[rng.integers(3)] = rng.uniform(0.04, 0.07)  # one side thin enough to span
            nums = ext
        elif shape == "cylinder":
            nums = [rng.uniform(0.02, 0.045), rng.uniform(0.05, 0.18)]
        elif shape == "sphere":
            nums = [rng.uniform(0.025, 0.05)]
        else:
            nums = [rng.uniform(0.015, 0.035), rng.uniform(0.04, 0.12)]
        out.append((shape, f"primitive:{shape}:" + ",".join(f"{x:.4f}" for x in nums)))
    return out


def _prepare(candidate: tuple[str, str, float | None, float, float, float]) -> tuple[str, str, float, list] | None:
    """(family, spec, fixed scale or None, target height, max size, unused) -> (family, spec,
    scale, rest pose) or None if the mesh is unusable (not watertight)."""
    family, spec, scale, height, max_size, _ = candidate
    try:
        mesh = source_mesh(spec)
    except ValueError:
        return None
    if not mesh.is_watertight:
        return None
    T = rest_pose(mesh)
    if scale is None:
        rested = mesh.copy()
        rested.apply_transform(T)
        scale = min(height / rested.extents[2], max_size / rested.extents.max())
    # The stable orientation does not depend on the scale; the translation scales with it.
    T = T.copy()
    T[:3, 3] *= scale
    return family, spec, float(scale), np.round(T, 9).tolist()


def random_urdf_candidates(rng: np.random.Generator, height_range: tuple[float, float], max_size: float
                           ) -> list[tuple[str, str, float | None, float, float, float]]:
    """Every random_urdf mesh in the seeded order with its target height: the first draws of
    `rng` (the object set's generator, right after its creation)."""
    specs = random_urdf_specs()
    order = rng.permutation(len(specs))
    heights = rng.uniform(*height_range, size=len(specs))
    return [("random_urdf", specs[i], None, float(heights[k]), max_size, 0.0) for k, i in enumerate(order)]


def prepare_candidate(candidate: tuple[str, str, float | None, float, float, float]) -> ObjectEntry | None:
    """One random_urdf candidate of random_urdf_candidates as an entry (split "test"), or None
    when its mesh is unusable."""
    item = _prepare(candidate)
    if item is None:
        return None
    family, spec, scale, T = item
    name = spec.rsplit("/", 1)[-1].removesuffix(".obj")
    return ObjectEntry(id=f"{family}_{name}", family=family, mesh=spec, scale=scale, rest_pose=T, split="test")


def _package_object_name(spec: str) -> str:
    """"robosuite:.../meshes/bread.stl" -> "robosuite_bread"; ".../apple/textured_coacd_*.stl" -> "..._apple"."""
    source, rel = spec.split(":", 1)
    parts = rel.split("/")
    stem = parts[-1].rsplit(".", 1)[0]
    return f"{source}_{parts[-2] if '*' in stem else stem}"


def package_object_entries(specs: list[str], seed: int, test_fraction: float, max_size: float) -> list[ObjectEntry]:
    """YCB-like meshes shipped in installed packages (family "package") at their real size,
    unless their largest side exceeds `max_size`, with a split seeded on its own, so that adding
    them leaves every other object's split unchanged."""
    entries = []
    for spec in specs:
        scale = min(1.0, max_size / float(source_mesh(spec).extents.max()))
        item = _prepare(("package", spec, scale, 0.0, max_size, 0.0))
        if item is None:
            raise ValueError(f"package object '{spec}' is not a watertight mesh")
        entries.append(ObjectEntry(id=f"package_{_package_object_name(spec)}", family="package", mesh=spec,
                                   scale=item[2], rest_pose=item[3], split="train"))
    if entries:
        rng = np.random.default_rng([seed, 3])
        for k in rng.choice(len(entries), size=max(1, int(round(test_fraction * len(entries)))), replace=False):
            entries[int(k)].split = "test"
    return entries


def build_object_set(seed: int = 0, num_random_urdf: int | None = None, num_primitives: int = 120,
                     test_fraction: float = 0.1, height_range: tuple[float, float] = (0.04, 0.10),
                     max_size: float = 0.18, package_objects: tuple[str, ...] = (), map_fn=map) -> list[ObjectEntry]:
    """The seeded object set with its train / test split.

    random_urdf meshes are taken in a seeded order; those that are not watertight are
    skipped; each kept one is scaled so that its height in its resting pose is uniform in
    `height_range` (m), unless that makes its largest side exceed `max_size`, in which case
    the largest side is `max_size` (flat blobs scaled by their largest side would be too
    thin for the hand). Primitives are sized directly in metres. The split is seeded and by
    object: `test_fraction` of every family goes to test. `map_fn` may be a process pool's
    map (the stable-pose computation is the slow part). `package_objects` (mesh specs) come
    last, see package_object_entries.
    """
    rng = np.random.default_rng(seed)
    candidates = random_urdf_candidates(rng, height_range, max_size)
    if num_random_urdf is not None:  # about 2 % are not watertight: a margin avoids wasted work
        candidates = candidates[:int(num_random_urdf * 1.05) + 10]
    prepared = []
    for item in map_fn(_prepare, candidates):
        if item is not None:
            prepared.append(item)
            if num_random_urdf is not None and len(prepared) >= num_random_urdf:
                break
    prims = [(shape, spec, 1.0, 0.0, 0.0, 0.0) for shape, spec in _primitive_specs(rng, num_primitives)]
    prepared += [p for p in map_fn(_prepare, prims) if p is not None]
    by_family: dict[str, list[int]] = {}
    for k, (family, _, _, _) in enumerate(prepared):
        by_family.setdefault(family, []).append(k)
    test = set()
    for family in sorted(by_family):
        idx = by_family[family]
        n_test = max(1, int(round(test_fraction * len(idx))))
        test.update(rng.choice(idx, size=n_test, replace=False).tolist())
    entries = []
    for k, (family, spec, scale, T) in enumerate(prepared):
        name = spec.rsplit("/", 1)[-1].removesuffix(".obj") if family == "random_urdf" else f"{k:04d}"
        entries.append(ObjectEntry(id=f"{family}_{name}", family=family, mesh=spec, scale=scale, rest_pose=T,
                                   split="test" if k in test else "train"))
    return entries + package_object_entries(list(package_objects), seed, test_fraction, max_size)

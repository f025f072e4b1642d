"""Scene SDF: every primitive against brute-force surface distances, gradients against
finite differences and autograd, composition by min, meshes, scene files and bad input."""

import math

import numpy as np
import pytest
import torch
import trimesh

from armaware_ros.kinematics.urdf import rpy_xyz_to_matrix
from armaware_ros.scene.scene import Obstacle, Scene
from armaware_ros.scene.scene_file import load_scene

torch.manual_seed(2)
POSE = rpy_xyz_to_matrix((0.3, -0.5, 1.1), (0.2, -0.1, 0.4))


def surface_samples(kind, n=200_000):
    """Dense points on the primitive's surface in its own frame (brute-force reference)."""
    rng = np.random.default_rng(0)
    if kind == "box":
        mesh = trimesh.creation.box(extents=(0.3, 0.2, 0.1))
    elif kind == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=6, radius=0.12)
    elif kind == "cylinder":
        mesh = trimesh.creation.cylinder(radius=0.08, height=0.3, sections=512)
    else:
        mesh = trimesh.creation.capsule(radius=0.05, height=0.2, count=[256, 256])
    pts, _ = trimesh.sample.sample_surface(mesh, n, seed=int(rng.integers(1 << 30)))
    return torch.tensor(pts), mesh


def occupancy(mesh, points):
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    vertices, faces = mesh.vertices.astype(np.float32), mesh.faces.astype(np.uint32)
    scene.add_triangles(o3d.core.Tensor(vertices), o3d.core.Tensor(faces))
    return torch.tensor(scene.compute_occupancy(o3d.core.Tensor(points.numpy().astype(np.float32))).numpy() > 0.5)


def obstacle(kind):
    if kind == "box":
        return Obstacle("o", "box", POSE, size=(0.3, 0.2, 0.1))
    if kind == "sphere":
        return Obstacle("o", "sphere", POSE, radius=0.12)
    if kind == "cylinder":
        return Obstacle("o", "cylinder", POSE, radius=0.08, length=0.3)
    return Obstacle("o", "capsule", POSE, radius=0.05, length=0.2)


@pytest.mark.parametrize("kind", ["box", "sphere", "cylinder", "capsule"])
def test_primitive_distance_matches_brute_force(kind):
    surface, mesh = surface_samples(kind)
    scene = Scene([obstacle(kind)])
    local = torch.randn(300, 3, dtype=torch.float64) * 0.15
    R, t = torch.tensor(POSE[:3, :3]), torch.tensor(POSE[:3, 3])
    world = local @ R.T + t
    d = scene.distance(world)
    brute = torch.cdist(local, surface).min(dim=1).values
    inside = occupancy(mesh, local)
    brute = torch.where(inside, -brute, brute)
    # sampled surfaces and polygonal meshes approximate the exact shape to ~2 mm
    assert (d - brute).abs().max() < 3e-3
    assert torch.equal(d < 0, inside) or ((d < 0) != inside).sum() <= 2  # points within mm of the surface


@pytest.mark.parametrize("kind", ["box", "sphere", "cylinder", "capsule", "plane"])
def test_primitive_gradient_matches_finite_differences_and_autograd(kind):
    ob = obstacle(kind) if kind != "plane" else Obstacle("o", "plane", POSE)
    scene = Scene([ob])
    p = (torch.randn(400, 3, dtype=torch.float64) * 0.15 + torch.tensor(POSE[:3, 3])).requires_grad_(True)
    d, g, _ = scene.query(p, grad=True)
    (auto,) = torch.autograd.grad(d.sum(), p)
    h = 1e-6
    fd = torch.stack([(scene.distance(p.detach() + h * e) - scene.distance(p.detach() - h * e)) / (2 * h)
                      for e in torch.eye(3, dtype=torch.float64)], dim=1)
    assert torch.allclose(g.norm(dim=1), torch.ones(400, dtype=torch.float64), atol=1e-9)
    # a point exactly on a medial surface (probability ~0 here) would differ: check all
    assert (g - fd).abs().max() < 1e-5
    assert (g - auto).abs().max() < 1e-9


def test_composition_is_the_min_over_obstacles_with_its_gradient():
    scene = load_scene("bench_six_obstacles")
    assert len(scene) == 6 and {o.kind for o in scene.obstacles} == {"box", "plane", "cylinder", "capsule", "sphere"}
    p = torch.rand(2000, 3, dtype=torch.float64) * torch.tensor([1.6, 1.6, 1.6]) - torch.tensor([0.6, 0.8, 0.6])
    d, g, closest = scene.query(p)
    singles = torch.stack([Scene([o]).query(p)[0] for o in scene.obstacles], dim=1)
    assert torch.allclose(d, singles.min(dim=1).values)
    assert torch.equal(closest, singles.argmin(dim=1))
    for i, o in enumerate(scene.obstacles):
        mask = closest == i
        if mask.any():
            assert torch.allclose(g[mask], Scene([o]).query(p[mask])[1])
    assert scene.support == "table"


def test_mesh_obstacle_matches_the_equivalent_box(tmp_path):
    box = trimesh.creation.box(extents=(0.3, 0.2, 0.1))
    path = tmp_path / "box.stl"
    box.export(path)
    (tmp_path / "scene.yaml").write_text(
        "obstacles:\n"
        f"  - {{id: m, type: mesh, file: {path}, pose: {{xyz: [0.2, -0.1, 0.4], rpy: [0.3, -0.5, 1.1]}}}}\n"
        "  - {id: b, type: box, size: [0.3, 0.2, 0.1], pose: {xyz: [2.2, -0.1, 0.4], rpy: [0.3, -0.5, 1.1]}}\n"
    )
    scene = load_scene(tmp_path / "scene.yaml")
    mesh_only, box_only = Scene([scene.obstacles[0]]), Scene([obstacle("box")])
    p = torch.randn(500, 3, dtype=torch.float64) * 0.15 + torch.tensor(POSE[:3, 3])
    dm, gm, _ = mesh_only.query(p)
    db, gb, _ = box_only.query(p)
    assert (dm - db).abs().max() < 1e-5  # float32 inside open3d
    far = db.abs() > 1e-3
    assert (gm[far] - gb[far]).abs().max() < 1e-3


def test_quaternion_and_rpy_poses_agree(tmp_path):
    half = math.sqrt(0.5)
    (tmp_path / "s.yaml").write_text(
        "obstacles:\n"
        "  - {id: a, type: box, size: [0.1, 0.2, 0.3],\n"
        f"     pose: {{xyz: [0, 0, 0], quat_xyzw: [0, 0, {half}, {half}]}}}}\n"
    )
    (tmp_path / "t.yaml").write_text(
        "obstacles:\n"
        f"  - {{id: a, type: box, size: [0.1, 0.2, 0.3], pose: {{xyz: [0, 0, 0], rpy: [0, 0, {math.pi / 2}]}}}}\n"
    )
    p = torch.randn(100, 3, dtype=torch.float64)
    assert torch.allclose(load_scene(tmp_path / "s.yaml").distance(p), load_scene(tmp_path / "t.yaml").distance(p))


@pytest.mark.parametrize("text, message", [
    ("obstacles: [ {type: box, size: [1, 2]} ]", "list of 3 numbers"),
    ("obstacles: [ {type: cone, radius: 1} ]", "unknown or missing type 'cone'"),
    ("obstacles: [ {type: sphere} ]", "missing 'radius'"),
    ("obstacles: [ {type: sphere, radius: -1} ]", "radius must be > 0"),
    ("obstacles: [ {type: sphere, radius: 0.1, pose: {xyz: [0, .nan, 0]}} ]", "finite"),
    ("obstacles: [ {type: box, size: [1, 1, 1], pose: {xyz: [0, 0, 0], quat_xyzw: [0, 0, 0, 2]}} ]", "unit quaternion"),
    ("obstacles: [ {type: mesh, file: /no/such/file.stl} ]", "does not exist"),
    ("obstacles: {a: 1}", "'obstacles' must be a list"),
    ("support: nope\nobstacles: [ {id: t, type: plane} ]", "support surface 'nope'"),
    ("obstacles: [ {id: a, type: plane}, {id: a, type: plane} ]", "unique"),
    ("obstacles: [ {type: box, size: [1, 1, 1]\n", "not valid YAML"),
])
def test_malformed_scene_files_raise_clear_errors(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises((ValueError, FileNotFoundError), match=message):
        load_scene(path)


def test_missing_and_unknown_scenes_raise():
    with pytest.raises(FileNotFoundError):
        load_scene("/no/such/scene.yaml")
    with pytest.raises(ValueError, match="unknown scene 'atlantis'"):
        load_scene("atlantis")


@pytest.mark.parametrize("name", ["bench_six_obstacles", "s3_shelf_top", "b_boundary"])
def test_packed_primitive_distance_equals_the_scene_query(name):
    from armaware_ros.scene.packed_primitives import min_distance, pack

    scene = load_scene(name)
    points = torch.rand(20_000, 3, dtype=torch.float64) * torch.tensor([1.6, 1.6, 1.4]) - torch.tensor([0.8, 0.8, 0.4])
    packed = pack(scene.obstacles, torch.float64)
    d = min_distance(points[:, 0], points[:, 1], points[:, 2], *packed.tensors())
    # primitives.py keeps a 1e-12 offset in its box and cylinder norms for autograd at the origin
    assert torch.allclose(d, scene.distance(points), rtol=0, atol=2e-12)
    # the shape of the coordinates is kept: (N,) -> (N,), (a, b) -> (a, b)
    grid = points[:1000].reshape(10, 100, 3)
    assert min_distance(grid[..., 0], grid[..., 1], grid[..., 2], *packed.tensors()).shape == (10, 100)


def test_packing_refuses_mesh_obstacles():
    from armaware_ros.scene.mesh_sdf import MeshSdf
    from armaware_ros.scene.packed_primitives import pack

    mesh = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    obstacle = Obstacle("crate", "mesh", np.eye(4), mesh=MeshSdf(mesh.vertices, mesh.faces))
    with pytest.raises(ValueError, match="crate.*primitives only"):
        pack([obstacle])


def test_prepare_fills_the_query_cache_and_keeps_the_distances():
    scene = load_scene("s1_corridor")
    points = torch.tensor([[0.5, 0.0, 0.3], [0.2, 0.4, 0.1]], dtype=torch.float64)
    fresh = load_scene("s1_corridor").query(points, grad=False)[0]
    scene.prepare(torch.float64)
    assert (torch.float64, points.device) in scene._stacked
    assert torch.equal(scene.query(points, grad=False)[0], fresh)

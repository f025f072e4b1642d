"""The object set: a disjoint, seeded split, and meshes that load and are watertight."""

import numpy as np
import pytest
import trimesh

from armaware_ros.data.dataset import DEFAULT_ROOT, load_grasps, load_manifest, object_mesh
from armaware_ros.data.objects import convex_parts, table_mesh


def test_split_is_disjoint():
    manifest = load_manifest(DEFAULT_ROOT)
    ids = [o.id for o in manifest.objects]
    assert len(ids) == len(set(ids)), "duplicate object ids"
    train = {o.id for o in manifest.objects if o.split == "train"}
    test = {o.id for o in manifest.objects if o.split == "test"}
    assert train and test and not train & test
    assert train | test == set(ids)
    for split in ("train", "test"):
        grasps = load_grasps(DEFAULT_ROOT, split)
        splits = {manifest.objects[k].split for k in np.unique(grasps.object_index)}
        assert splits <= {split}


def test_every_manifest_mesh_loads_and_is_watertight():
    # All objects (about 760; a few seconds): each mesh loads, is watertight, rests on the
    # table (lowest point at z = 0, centred at x = y = 0) and is in the graspable size range.
    manifest = load_manifest(DEFAULT_ROOT)
    for entry in manifest.objects:
        mesh = object_mesh(entry)
        assert mesh.is_watertight, entry.id
        lo, hi = mesh.bounds
        assert abs(lo[2]) < 1e-6, entry.id
        assert np.allclose((lo[:2] + hi[:2]) / 2, 0.0, atol=1e-6), entry.id
        assert 0.03 <= mesh.extents.max() <= 0.201, (entry.id, mesh.extents)


def test_convex_parts_cover_the_mesh():
    # MuJoCo collides each part as its convex hull: the parts must span the mesh and be convex.
    manifest = load_manifest(DEFAULT_ROOT)
    for entry in manifest.objects[:20]:
        mesh = object_mesh(entry)
        parts = convex_parts(entry)
        allv = np.concatenate(parts)
        np.testing.assert_allclose(allv.min(0), mesh.bounds[0], atol=1e-6, err_msg=entry.id)
        np.testing.assert_allclose(allv.max(0), mesh.bounds[1], atol=1e-6, err_msg=entry.id)
        hull_volume = sum(trimesh.convex.convex_hull(p).volume for p in parts)
        assert hull_volume <= 1.02 * sum(c.volume for c in mesh.split(only_watertight=False)), entry.id


def test_benchmark_objects_extend_the_test_split_with_meshes_the_dataset_never_used(tmp_path):
    from armaware_ros.data.benchmark_objects import main
    dataset = load_manifest(DEFAULT_ROOT)
    test = dataset.split("test")
    assert main(["--count", str(len(test) + 4), "--dataset", str(DEFAULT_ROOT), "--out", str(tmp_path)]) == 0
    bench = load_manifest(tmp_path)
    assert [o.id for o in bench.objects[:len(test)]] == [o.id for o in test]
    extra = bench.objects[len(test):]
    used = {o.mesh for o in dataset.objects}
    assert len(extra) == 4 and not any(o.mesh in used for o in extra)
    assert all(o.split == "test" and o.family == "random_urdf" for o in extra)
    for o in extra:
        assert table_mesh(o).is_watertight
        assert table_mesh(o).bounds[0][2] == pytest.approx(0.0, abs=1e-6)  # resting on the table

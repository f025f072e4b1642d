"""The benchmark scenes and the pilot's variants (bench/scene_variants/) load as benchmark
scenes, and every placement region lies on its support's top face."""

from pathlib import Path

import numpy as np
import pytest

from armaware_ros.evaluation.bench_scene import bench_scene_key, load_bench_scene

ROOT = Path(__file__).resolve().parents[1]
SCENE_FILES = sorted((ROOT / "bench" / "scene_variants").glob("*.yaml")) + [
    p for p in sorted((ROOT / "config" / "scenes").glob("*.yaml")) if "placement" in p.read_text()
]


def test_the_pilot_has_variants_of_s1_s2_b_and_s4():
    names = {p.stem for p in SCENE_FILES}
    assert {"s1_corridor", "b_boundary", "s1_w22x45", "s2_s34b80", "b_x97s06", "b_table", "s4_until_s34",
            "s4_nearer_h24", "s1_corridor_panda", "s1_panda_x48"} <= names


def test_s4_is_the_variant_its_calibration_chose():
    """config/scenes/s4_partition.yaml is the s4-pilot's s4_nearer_h24 (docs/results.md, "S4 calibration"),
    and s4_until_s34 keeps the geometry benchmarked before."""
    import yaml

    def geometry(path):
        data = yaml.safe_load(path.read_text())
        return {k: v for k, v in data.items() if k != "name"}

    variants = ROOT / "bench" / "scene_variants"
    s4 = geometry(ROOT / "config" / "scenes" / "s4_partition.yaml")
    assert s4 == geometry(variants / "s4_nearer_h24.yaml")
    before = geometry(variants / "s4_until_s34.yaml")
    assert before != s4 and before["placement"]["x"] == [0.56, 0.60]


def test_the_pandas_s1_is_s1s_corridor_with_the_variant_its_calibration_chose():
    """config/scenes/s1_corridor_panda.yaml is the s1-panda-pilot's s1_panda_x48 (docs/results.md, "Panda
    S1 calibration"): S1's obstacles but the stand, which stands nearer, as its placement does."""
    import yaml

    def geometry(path):
        data = yaml.safe_load(path.read_text())
        return {k: v for k, v in data.items() if k != "name"}

    panda = geometry(ROOT / "config" / "scenes" / "s1_corridor_panda.yaml")
    assert panda == geometry(ROOT / "bench" / "scene_variants" / "s1_panda_x48.yaml")
    s1 = geometry(ROOT / "config" / "scenes" / "s1_corridor.yaml")
    others = [{o["id"]: o for o in g["obstacles"] if o["id"] != "stand"} for g in (panda, s1)]
    assert others[0] == others[1]
    stands = [next(o for o in g["obstacles"] if o["id"] == "stand")["pose"]["xyz"] for g in (panda, s1)]
    assert stands == [[0.48, 0.0, 0.1], [0.6, 0.0, 0.1]]
    assert panda["placement"]["x"] == [0.46, 0.50] and s1["placement"]["x"] == [0.58, 0.62]


@pytest.mark.parametrize(("scene", "arm", "name"), [
    ("s1", "panda", "s1_corridor_panda"),
    ("S1", str(ROOT / "config" / "arms" / "panda.yaml"), "s1_corridor_panda"),  # an arm given by its config path
    ("s1", "ur5", "s1_corridor"),
    ("s1", "ur5_dls", "s1_corridor"),
    ("s1", None, "s1_corridor"),
    ("s1_corridor", "panda", "s1_corridor"),  # named in full: as named, whatever the arm
    ("s4", "panda", "s4_partition"),
])
def test_an_alias_means_the_arms_own_calibration_of_the_scene(scene, arm, name):
    assert load_bench_scene(scene, arm).name == name
    assert Path(str(bench_scene_key(scene, arm))).stem == name


@pytest.mark.parametrize("path", SCENE_FILES, ids=lambda p: p.stem)
def test_placement_lies_on_the_support_top(path):
    bench = load_bench_scene(path)
    support = next(o for o in bench.scene.obstacles if o.id == bench.scene.support)
    R, centre, half = support.pose[:3, :3], support.pose[:3, 3], np.asarray(support.size) / 2
    for x in bench.x_range:
        for y in bench.y_range:
            local = R.T @ (np.array([x, y, bench.support_height]) - centre)
            assert np.all(np.abs(local[:2]) <= half[:2] + 1e-9), f"{path.stem}: ({x}, {y}) is off the support"
            assert local[2] == pytest.approx(half[2]), f"{path.stem}: objects do not stand on the support's top"

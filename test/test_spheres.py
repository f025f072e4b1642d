"""Sphere models: coverage of every link's collision geometry, and the fitting tool itself."""

import numpy as np
import pytest
import torch
import trimesh
import yaml

from armaware_ros.kinematics.arm import load_arm
from armaware_ros.kinematics.sphere_fit import fit_link, link_mesh, main
from armaware_ros.kinematics.spheres import SphereModel, read_sphere_yaml
from armaware_ros.kinematics.urdf import load_urdf


def coverage(mesh, spheres, n=20000, seed=12345):
    pts, _ = trimesh.sample.sample_surface(mesh, n, seed=seed)  # independent of the fitting samples
    s = np.asarray(spheres)
    d = np.linalg.norm(pts[:, None, :] - s[None, :, :3], axis=-1)
    return float((d <= s[None, :, 3] + 1e-9).any(axis=1).mean())


def models():
    ur5, panda = load_arm("ur5"), load_arm("panda")
    return [(ur5.urdf_spec, ur5.sphere_file), (panda.urdf_spec, panda.sphere_file),
            (ur5.hand.urdf_spec, ur5.hand.sphere_file)]


@pytest.mark.parametrize("urdf_spec, sphere_file", models(), ids=["ur5", "panda", "allegro_right"])
def test_every_link_is_covered_to_99_percent(urdf_spec, sphere_file):
    urdf = load_urdf(urdf_spec)
    links = read_sphere_yaml(sphere_file)
    with_geometry = {name for name, shapes in urdf.collisions.items() if shapes}
    chain_links = set(links)
    assert chain_links <= with_geometry
    for link, spheres in links.items():
        mesh = link_mesh(urdf.collisions[link])
        assert coverage(mesh, spheres) >= 0.99, link


def test_sphere_model_moves_with_the_arm():
    arm = load_arm("ur5")
    q = arm.home + 0.3 * torch.randn(4, arm.dof, dtype=torch.float64)
    centres = arm.spheres.world_centres(arm.fk(q))
    assert centres.shape == (4, len(arm.spheres), 3)
    # a sphere keeps its distance to the origin of the link it is attached to
    fk = arm.fk(q)
    dist = (centres - fk.p[:, arm.spheres.frame]).norm(dim=-1)
    assert torch.allclose(dist, arm.spheres.centre.norm(dim=-1).expand(4, -1), atol=1e-12)


def test_world_centres_keep_the_sphere_order_when_a_frame_s_spheres_are_not_consecutive():
    # world_centres transforms runs of consecutive spheres per frame; a model that interleaves
    # frames must still give every sphere its own frame's transform, in the model's order
    hand = load_arm("ur5").hand
    sp = hand.spheres
    order = torch.randperm(len(sp), generator=torch.Generator().manual_seed(0))
    shuffled = SphereModel(sp.frame[order], sp.centre[order], sp.radius[order], [sp.link_names[i] for i in order])
    q = hand.open_pose + 0.2 * torch.randn(3, hand.dof, dtype=torch.float64)
    fk = hand.tree.forward(q)
    expected = (fk.R[:, sp.frame] @ sp.centre.unsqueeze(-1)).squeeze(-1) + fk.p[:, sp.frame]
    assert torch.equal(sp.world_centres(fk), expected)
    assert torch.equal(shuffled.world_centres(fk), expected[:, order])
    assert len(shuffled._runs) > len(sp._runs) == len(set(sp.frame.tolist()))


def test_fit_covers_a_box_with_bounded_bulge_and_few_spheres():
    box = trimesh.creation.box(extents=(0.02, 0.0275, 0.054))
    spheres, checked = fit_link(box, coverage=0.99, bulge=0.01, samples=2000, seed=0)
    assert checked >= 0.99 and coverage(box, spheres) >= 0.99
    assert len(spheres) <= 8
    # no sphere reaches further than `bulge` beyond the box along any axis
    half = np.array([0.01, 0.01375, 0.027])
    assert (np.abs(spheres[:, :3]) + spheres[:, 3:4] <= half + 0.01 + 1e-6).all()


def test_tool_writes_yaml_and_report_for_any_urdf(tmp_path):
    out, report = tmp_path / "hand.yaml", tmp_path / "coverage.json"
    spec = "example-robot-data:allegro_hand_description/urdf/allegro_right_hand.urdf"
    assert main(["--urdf", spec, "--root", "link_3.0", "--out", str(out), "--bulge", "0.01",
                 "--samples", "1500", "--report", str(report)]) == 0
    data = yaml.safe_load(out.read_text())
    assert set(data["links"]) == {"link_3.0", "link_3.0_tip"}
    assert all(len(s) == 4 for spheres in data["links"].values() for s in spheres)
    assert "min_link_coverage" in report.read_text()


def test_missing_sphere_file_raises(tmp_path):
    with pytest.raises(FileNotFoundError, match="sphere file does not exist"):
        read_sphere_yaml(tmp_path / "none.yaml")

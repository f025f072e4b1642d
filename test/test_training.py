"""Training end to end on a tiny dataset cut from the real grasp data (real loader, no mocks)."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from armaware_ros.model import GraspSampler, load_grasp_model
from armaware_ros.model.train import TrainConfig, main, train

REPO = Path(__file__).resolve().parents[1]
TINY = REPO / "config" / "training" / "tiny.yaml"


def tiny_config(tmp_path: Path, name: str, steps: int | None = None) -> TrainConfig:
    cfg = TrainConfig.load(TINY)
    cfg.data_root = str(REPO / cfg.data_root)
    cfg.run_dir = str(tmp_path / name)
    cfg.output = str(tmp_path / name / "grasp_model.pt")
    if steps is not None:
        cfg.steps = steps
    return cfg


@pytest.fixture(scope="module")
def two_step_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tiny")
    cfg = tiny_config(tmp, "straight")
    meta = train(cfg, progress=False)
    return cfg, meta


def test_two_step_training_writes_loadable_weights(two_step_run):
    cfg, meta = two_step_run
    assert meta["steps"] == 2 and meta["train_objects"] == 3
    assert meta["hand"] == "allegro_right" and meta["dataset_version"]
    assert (Path(cfg.run_dir) / "checkpoint.pt").is_file()
    assert Path(cfg.output).with_suffix(".json").is_file()
    model = load_grasp_model(cfg.output)
    assert model.metadata["training_command"]
    cloud = torch.rand(200, 3) * torch.tensor([0.06, 0.04, 0.1])
    out = GraspSampler(model).sample(cloud, None, num_grasps=8, seed=0)
    assert torch.isfinite(out.wrist_poses).all() and torch.isfinite(out.scores).all()


def test_resumed_run_matches_the_straight_run(two_step_run, tmp_path):
    cfg, _ = two_step_run
    first = tiny_config(tmp_path, "resumed", steps=1)
    train(first, progress=False)
    second = tiny_config(tmp_path, "resumed")
    train(second, resume=True, progress=False)
    a = load_grasp_model(cfg.output).state_dict()
    b = load_grasp_model(second.output).state_dict()
    for k in a:
        assert torch.allclose(a[k], b[k], atol=1e-6), k


def test_command_line_entry_point(tmp_path, capsys):
    cfg = tiny_config(tmp_path, "cli")
    rc = main(["--config", str(TINY), "--steps", "1", "--run-dir", cfg.run_dir, "--output", cfg.output,
               "--no-progress"])
    assert rc == 0 and Path(cfg.output).is_file()
    assert load_grasp_model(cfg.output).metadata["training_command"].startswith(
        "python -m armaware_ros.model.train --config")
    with pytest.raises(FileNotFoundError, match="no-such.yaml"):
        main(["--config", str(tmp_path / "no-such.yaml")])


def test_evaluator_stage_on_model_samples(two_step_run, tmp_path):
    from armaware_ros.model.evaluator_training import EvaluatorTrainConfig, train_evaluator

    cfg, _ = two_step_run
    ecfg = EvaluatorTrainConfig.load(REPO / "config" / "training" / "evaluator.yaml")
    ecfg.data_root = cfg.data_root
    ecfg.weights = cfg.output
    ecfg.output = str(tmp_path / "with_evaluator.pt")
    ecfg.run_dir = str(tmp_path / "evaluator")
    ecfg.views, ecfg.max_objects, ecfg.samples_per_object, ecfg.steps, ecfg.batch = 2, 2, 4, 2, 16
    report = train_evaluator(ecfg, progress=False)
    assert report["objects"] == 2 and report["after"]["fit_samples"]["n"] == 8
    assert len(list((tmp_path / "evaluator" / "samples").glob("*.npz"))) == 2
    before, after = load_grasp_model(cfg.output), load_grasp_model(ecfg.output)
    assert after.metadata["evaluator_training"]["steps"] == 2
    assert torch.equal(before.denoiser.out.weight, after.denoiser.out.weight)
    assert not torch.equal(before.evaluator.mlp[0].weight, after.evaluator.mlp[0].weight)

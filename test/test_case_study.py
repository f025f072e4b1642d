"""The case-study command: which start noises it draws, and what its JSON and figures hold."""

from __future__ import annotations

import json

import numpy as np
import pytest

from armaware_ros.evaluation.case_study import main, representative_cases


def test_cases_are_the_first_start_noises_rs_leaves_infeasible():
    guided = np.array([True, False, True, True, False, True])
    rs = np.array([True, False, False, False, False, False])
    cases = representative_cases(guided, rs)
    assert cases["resolved"] == 2 and cases["unresolved"] == 1
    assert cases["candidates"] == 6 and cases["rs_infeasible"] == 5
    assert cases["resolved_by_guidance"] == 3 and cases["broken_by_guidance"] == 0
    broken = representative_cases(np.array([False, True]), np.array([True, True]))
    assert broken["resolved"] is None and broken["unresolved"] is None and broken["broken_by_guidance"] == 1


def test_shipped_model_run_writes_the_curves_and_the_guidance_clears_more(tmp_path, capsys):
    # The UR5's guidance while denoising before the twenty-fifth session (5 iterations per step, the
    # dual update). The lighter default leaves the repair to the steps after the fit, which this run
    # (no fit) does not take: on these 16 start noises it clears none in S1 (4 of 64 in the shipped study).
    earlier = ["--set", "guidance_iterations=5", "--set", "eta_lambda=300.0"]
    assert main(["--arm", "ur5", "--candidates", "16", "--no-render", "--results", str(tmp_path),
                 "--images", str(tmp_path), *earlier]) == 0
    summary = json.loads((tmp_path / "case_study_ur5.json").read_text())
    assert summary["cloud_fit"] is False and summary["candidates"] == 16
    assert set(summary["scenes"]) == {"s1_corridor", "b_boundary", "r_shelf_reference"}
    for scene, d in summary["scenes"].items():
        assert (tmp_path / f"case_study_ur5_{scene.split('_')[0]}_losses.png").stat().st_size > 1000
        guided, rs = d["guided"], d["rs"]
        assert len(guided["penetration"]) == 11  # T_N = 10 steps, then the finished sample
        # The same start noise: the first x0_hat is evaluated before any guidance step.
        for key in ("f_colli", "f_reach", "f_joint", "penetration"):
            assert guided[key][0] == rs[key][0], (scene, key)
        cases = d["cases"]
        if cases["resolved"] is not None:  # feasible means clear of the scene: no penetration left
            curves = cases["curves"]["resolved"]
            assert curves["guided"]["penetration"][-1] == 0.0
            assert curves["guided"]["penetration"][0] == curves["rs"]["penetration"][0]
    s1 = summary["scenes"]["s1_corridor"]
    assert s1["guided"]["penetration"][-1] < 0.7 * s1["rs"]["penetration"][-1]
    assert s1["cases"]["resolved_by_guidance"] > 0
    r = summary["scenes"]["r_shelf_reference"]
    assert r["guided"]["f_joint"][-1] < 0.7 * r["rs"]["f_joint"][-1]
    assert "wrote" in capsys.readouterr().out


def test_start_noise_choice_gives_both_methods_the_same_chosen_noise(tmp_path):
    args = ["--arm", "ur5", "--candidates", "8", "--no-render", "--results", str(tmp_path), "--images", str(tmp_path)]
    assert main([*args, "--start-noise-choices", "2", "--tag", "k2"]) == 0
    assert main([*args, "--tag", "k1"]) == 0
    chosen = json.loads((tmp_path / "case_study_ur5_k2.json").read_text())
    drawn = json.loads((tmp_path / "case_study_ur5_k1.json").read_text())
    assert chosen["start_noise_choices"] == 2 and drawn["start_noise_choices"] == 1
    for scene, d in chosen["scenes"].items():
        # RS takes the same choice as the guided sampler: the first x0_hat is the same for both
        for key in ("f_colli", "f_reach", "f_joint", "penetration"):
            assert d["guided"][key][0] == d["rs"][key][0], (scene, key)
        # and it is not the drawn start noise's: half of the pool is the other draws
        assert d["rs"]["f_colli"] != drawn["scenes"][scene]["rs"]["f_colli"], scene
    with pytest.raises(SystemExit, match="--start-noise-choices must be positive"):
        main([*args, "--start-noise-choices", "0"])

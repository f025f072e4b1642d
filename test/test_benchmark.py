"""The benchmark command end to end on 2 objects: JSON, markdown table, plot, resume."""

from __future__ import annotations

import json

import pytest

from armaware_ros.evaluation.benchmark import main, parse_method_spec, split_methods
from armaware_ros.evaluation.machine import machine_description, machine_tag


def test_method_specs():
    assert split_methods("guided,rs,guided[use_reach=false,kappa=50]") == [
        "guided", "rs", "guided[use_reach=false,kappa=50]"]
    label, method, overrides = parse_method_spec("guided[use_reach=false,kappa=50,gradient_clip=null]")
    assert method == "guided" and overrides == {"use_reach": False, "kappa": 50, "gradient_clip": None}
    assert parse_method_spec("rejection")[1] == "rs"
    with pytest.raises(ValueError, match="unknown sampler option"):
        parse_method_spec("guided[kapa=1]")


def test_two_object_run_writes_json_table_and_plot_and_resumes(tmp_path, capsys):
    out = tmp_path / "bench_ur5_s2.json"
    args = ["--arm", "ur5", "--scene", "s2", "--methods", "guided,rs", "--objects", "2", "--grasps-per-object", "4",
            "--synthetic-model", "--work", str(tmp_path / "work"), "--out", str(out), "--images", str(tmp_path)]
    assert main(args) == 0
    report = json.loads(out.read_text())
    assert report["objects"] == 2 and report["grasps_per_object"] == 4
    assert report["command"].startswith("python -m armaware_ros.evaluation.benchmark --arm ur5 --scene s2")
    for label in ("guided", "rs"):
        m = report["methods"][label]
        assert set(("CFR", "RFR", "FR", "GSR", "SR", "OSR", "AJP")) <= set(m)
        assert 0 <= m["FR"] <= 100 and m["grasps"] == 8
    table = (tmp_path / "bench_ur5_s2.md").read_text()
    assert table.count("| guided |") == 1
    assert report["machines"] == {machine_tag(): 4}  # 2 objects x 2 methods, all from this machine
    assert f"measured on: {machine_tag()}" in table
    assert (tmp_path / "bench_ur5_s2.png").stat().st_size > 1000
    assert len(list((tmp_path / "work").glob("object_*.json"))) == 2
    capsys.readouterr()
    assert main(args) == 0  # resumes: nothing left to compute
    err = capsys.readouterr().err
    assert "[" not in err and "machines" not in err
    assert json.loads(out.read_text())["methods"] == report["methods"]
    # a per-object result from another machine (a run resumed elsewhere) is named, with a warning
    first = tmp_path / "work" / "object_0000.json"
    cached = json.loads(first.read_text())
    cached["rs"]["machine"] = "Other CPU, AVX512, 2 cores"
    first.write_text(json.dumps(cached))
    assert main(args) == 0
    assert "mix per-object results from 2 machines" in capsys.readouterr().err
    assert json.loads(out.read_text())["machines"] == {machine_tag(): 3, "Other CPU, AVX512, 2 cores": 1}


def test_cached_results_made_with_other_options_are_computed_again(tmp_path, capsys):
    from armaware_ros.evaluation.benchmark import method_stamps

    methods = [parse_method_spec(s) for s in ("guided", "guided[kappa=100.0]", "guided[kappa=50]", "rs")]
    a = method_stamps("ur5", methods, "synthetic", 3, True)
    assert a["guided"] == a["guided[kappa=100.0]"] != a["guided[kappa=50]"]  # the options resolved, not the spec
    no_gsr = method_stamps("ur5", methods, "synthetic", 3, False)
    assert a["guided"] != a["rs"] != no_gsr["rs"]
    assert a["guided"] != method_stamps("panda", methods, "synthetic", 3, True)["guided"]  # the arms: entry
    assert a["guided"] != method_stamps("ur5_dls", methods, "synthetic", 3, True)["guided"]  # the arm's IK
    from armaware_ros.evaluation.bench_scene import load_bench_scene

    s2 = load_bench_scene("s2").source
    in_s2 = method_stamps("ur5", methods, "synthetic", 3, True, scene=s2)
    moved = {**s2, "placement": {**s2["placement"], "x": [0.5, 0.54]}}  # the same file with the objects moved
    assert in_s2["guided"] != a["guided"] and in_s2 == method_stamps("ur5", methods, "synthetic", 3, True, scene=s2)
    assert in_s2["guided"] != method_stamps("ur5", methods, "synthetic", 3, True, scene=moved)["guided"]
    work = tmp_path / "work"
    args = ["--arm", "ur5", "--scene", "s2", "--objects", "2", "--grasps-per-object", "3", "--synthetic-model",
            "--work", str(work), "--no-plot", "--no-gsr", "--methods", "rs", "--out", str(tmp_path / "rs.json")]
    assert main(args) == 0
    first = work / "object_0000.json"
    cached = json.loads(first.read_text())
    fresh = cached["rs"]
    # as if made under other defaults: a planted figure and another stamp
    cached["rs"] = {**fresh, "reach_feasible": [not v for v in fresh["reach_feasible"]]}
    cached["stamps"]["rs"] = "0" * 16
    first.write_text(json.dumps(cached))
    capsys.readouterr()
    assert main(args) == 0
    assert "rs: 1 cached per-object results" in capsys.readouterr().err
    del cached["stamps"]  # a file from before the stamps: computed again too
    first.write_text(json.dumps(cached))
    assert main(args) == 0
    assert "have no stamp or another one" in capsys.readouterr().err
    again = json.loads(first.read_text())
    in_s2_no_gsr = method_stamps("ur5", methods, "synthetic", 3, False, scene=s2)
    assert again["rs"]["reach_feasible"] == fresh["reach_feasible"] and again["stamps"]["rs"] == in_s2_no_gsr["rs"]


def test_a_later_run_adds_methods_and_keeps_the_finished_ones(tmp_path):
    work = tmp_path / "work"
    common = ["--arm", "ur5", "--scene", "s2", "--objects", "2", "--grasps-per-object", "3", "--synthetic-model",
              "--work", str(work), "--no-plot", "--no-gsr"]
    assert main(common + ["--methods", "rs", "--out", str(tmp_path / "rs.json")]) == 0
    first = {p.name: json.loads(p.read_text()) for p in work.glob("object_*.json")}
    assert main(common + ["--methods", "rs,guided", "--out", str(tmp_path / "both.json")]) == 0
    for name, before in first.items():
        after = json.loads((work / name).read_text())
        assert after["rs"] == before["rs"]  # not recomputed: the same timings too
        assert "guided" in after
    both = json.loads((tmp_path / "both.json").read_text())
    assert both["methods"]["rs"] == json.loads((tmp_path / "rs.json").read_text())["methods"]["rs"]


def test_throughput_times_guided_options_and_leaves_out_the_defaults_gsr(tmp_path):
    """armaware-throughput --guided SPEC: the guided sampler runs with those options (recorded),
    RS with the defaults, and no ms per successful grasp from the defaults' benchmark GSR."""
    import torch

    from armaware_ros.evaluation import throughput

    out = tmp_path / "throughput.json"
    threads = str(torch.get_num_threads())  # main sets torch's thread count for the whole process
    assert throughput.main(["--arms", "ur5", "--scene", "s1", "--candidates", "8", "--steps", "2", "--repeats", "2",
                            "--threads", threads, "--synthetic-model", "--guided", "guided[guidance_iterations=1]",
                            "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    assert report["guided_options"] == {"guidance_iterations": 1}
    assert report["machine"]["vector_isa"] == torch.backends.cpu.get_cpu_capability()
    assert report["machine"]["torch"] == torch.__version__ and report["machine"]["cores"] >= 1
    ur5 = report["ur5"]
    assert ur5["grasps_per_s"] > 0 and ur5["rs_grasps_per_s"] > 0
    assert ur5["ms_per_successful_grasp"] is None and "gsr_source" not in ur5
    # the time per feasible grasp is over the mean feasible count of the timed runs (one seed each)
    for method in ("guided", "rs"):
        counts = ur5[method]["feasible_per_run"]
        assert len(counts) == 2 and ur5[method]["feasible"] == sum(counts) / 2
    for key, method in (("ms_per_feasible_grasp", "guided"), ("rs_ms_per_feasible_grasp", "rs")):
        m = ur5[method]
        if m["feasible"]:
            assert ur5[key] == pytest.approx(1000 * m["seconds"] / m["feasible"])
        else:
            assert ur5[key] is None
    with pytest.raises(SystemExit):
        throughput.main(["--guided", "rs[kappa=5]", "--out", str(out)])


def test_the_benchmark_gsr_applies_to_the_same_model_and_samples_only():
    from armaware_ros.evaluation.throughput import benchmark_gsr_applies

    bench = {"model": "models/grasp_model.pt"}
    assert benchmark_gsr_applies({}, "models/grasp_model.pt", bench)
    assert benchmark_gsr_applies({"compile_constraints": True}, "models/grasp_model.pt", bench)
    assert not benchmark_gsr_applies({"compile_constraints": True, "guidance_iterations": 1},
                                     "models/grasp_model.pt", bench)
    assert not benchmark_gsr_applies({}, "synthetic", bench)
    assert not benchmark_gsr_applies({}, "models/grasp_model.pt", {})


def test_the_machine_is_described_by_what_decides_its_rounding():
    import torch

    d = machine_description()
    assert set(d) == {"cpu", "cores", "vector_isa", "torch", "numpy", "mujoco"}
    assert d["vector_isa"] == torch.backends.cpu.get_cpu_capability() and d["mujoco"]
    assert machine_tag(d) == f"{d['cpu']}, {d['vector_isa']}, {d['cores']} cores"
    assert machine_tag({"cpu": "X", "vector_isa": "AVX512", "cores": 16}) == "X, AVX512, 16 cores"


def test_a_sweeps_report_section_shows_its_own_plot_and_not_a_suffixed_sweeps():
    from armaware_ros.evaluation.report import RESULTS, sweep_section

    plain = "\n".join(sweep_section(RESULTS / "sweep_ur5_s1_num_ik_solutions.json"))
    assert "images/sweep_ur5_s1_num_ik_solutions.png" in plain and "_nearest.png" not in plain
    heat = "\n".join(sweep_section(RESULTS / "sweep_ur5_s1_lambda_c_init_eta_lambda.json"))
    assert all(f"eta_lambda_{m}.png" in heat for m in ("FR", "OSR", "GSR"))


def test_ranked_order_puts_feasible_candidates_first_then_the_higher_scores():
    from armaware_ros.grasp_result import ranked_order

    feasible = [False, True, True, False, True]
    scores = [0.9, 0.2, 0.7, 0.8, 0.7]
    assert ranked_order(feasible, scores, 5).tolist() == [2, 4, 1, 0, 3]  # ties keep the sampling order
    assert ranked_order(feasible, scores, 2).tolist() == [2, 4]


def test_a_run_with_more_candidates_judges_the_grasps_grasp_server_would_return(tmp_path):
    from armaware_ros.evaluation.benchmark import method_stamps

    out = tmp_path / "bench_ur5_b.json"
    args = ["--arm", "ur5", "--scene", "b", "--methods", "guided,rs", "--objects", "2", "--grasps-per-object", "2",
            "--candidates-per-object", "8", "--synthetic-model", "--work", str(tmp_path / "work"), "--out", str(out),
            "--no-plot"]
    assert main(args) == 0
    report = json.loads(out.read_text())
    assert report["candidates_per_object"] == 8
    assert all(m["grasps"] == 4 for m in report["methods"].values())
    assert "the 2 ranked first of 8 candidates" in (tmp_path / "bench_ur5_b.md").read_text()
    kept_feasible, available = 0, 0
    for path in sorted((tmp_path / "work").glob("object_*.json")):
        for label in ("guided", "rs"):
            m = json.loads(path.read_text())[label]
            assert m["candidates"] == 8 and len(m["scores"]) == 2
            feasible = [c and r and not s for c, r, s in zip(m["collision_free"], m["reach_feasible"],
                                                               m["self_colliding"], strict=True)]
            assert feasible == sorted(feasible, reverse=True)  # the feasible ones first
            same = [sc for sc, f in zip(m["scores"], feasible, strict=True) if f == feasible[0]]
            assert same == sorted(same, reverse=True)
            kept_feasible += sum(feasible)
            available += min(2, m["candidates_feasible"])
    assert kept_feasible == available > 0  # every feasible candidate the ranking could keep, kept
    methods = [parse_method_spec("guided")]
    paper = method_stamps("ur5", methods, "synthetic", 2, True)
    assert method_stamps("ur5", methods, "synthetic", 2, True, 2) == paper  # the paper protocol's stamps stay
    assert method_stamps("ur5", methods, "synthetic", 2, True, 8) != paper
    with pytest.raises(SystemExit, match="must be at least"):
        main([("1" if a == "8" else a) for a in args])


def test_the_protocol_plot_draws_every_scene_and_method(tmp_path):
    from armaware_ros.evaluation.plots import plot_protocols

    rows = [("ur5 S1", {"guided": 90.0, "rs": 37.3}, {"guided": 93.6, "rs": 72.7}),
            ("panda S4", {"guided": 85.0, "rs": 10.0}, {"guided": 90.0, "rs": 31.4})]
    path = plot_protocols(rows, "OSR", tmp_path / "osr.png", "10 ranked of 40", target=90.0)
    assert path.stat().st_size > 5000
    with pytest.raises(ValueError, match="scene 'b' has methods"):  # a ranked row without a method of the first row
        plot_protocols([rows[0], ("b", {"guided": 1.0, "rs": 2.0}, {"guided": 3.0})], "OSR", tmp_path / "x.png",
                       "10 ranked of 40")


def test_a_runs_method_table_names_every_metric_and_dashes_what_a_run_did_not_record():
    from armaware_ros.evaluation.benchmark import METHOD_TABLE_HEAD, method_table

    new = {"CFR": 96.25, "RFR": 98.5, "FR": 96.25, "GSR": 56.1039, "SR": 54.0, "OSR": 92.5, "AJP": 0.45812,
           "CFR_spheres": 88.0, "sphere_disagreement_pct": 8.25, "FR_self_free": 94.0, "ms_per_grasp": 38.354}
    old = {k: v for k, v in new.items() if k not in ("FR_self_free", "CFR_spheres")} | {"AJP": None}
    rows = method_table({"guided": new, "rs": old}, digits=2)
    assert rows[:2] == METHOD_TABLE_HEAD and len(rows) == 4
    assert rows[2] == ("| guided | 96.25 | 98.50 | 96.25 | 56.10 | 54.00 | 92.50 | 0.4581 | 88.00 | 8.25 | 94.00 "
                       "| 38.4 |")
    assert rows[3] == "| rs | 96.25 | 98.50 | 96.25 | 56.10 | 54.00 | 92.50 | - | - | 8.25 | - | 38.4 |"
    assert method_table({"guided": new}, digits=1)[2].startswith("| guided | 96.2 | 98.5 | 96.2 | 56.1 |")
    assert all(r.count("|") == METHOD_TABLE_HEAD[0].count("|") for r in rows)

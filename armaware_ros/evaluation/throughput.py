"""Sampling throughput: grasps per second of the guided sampler and of RS, and the breakdown.

    python -m armaware_ros.evaluation.throughput --arms ur5,panda --scene s1 --threads 2

1000 candidates, T_N = 10, all constraints on, one cloud in the scene, best of --repeats
runs after --warmup untimed ones, on --threads torch threads (default 2: both cores of the
target CPU, one sampling at a time). ms per feasible grasp = best time / (number of
candidates the sphere / IK model calls feasible, averaged over the timed runs); ms per
successful grasp divides that by GSR taken from the arm's benchmark JSON of the same scene
(docs/results/bench_<arm>_<scene>.json) when it exists. Writes docs/results/throughput.json.

    python -m armaware_ros.evaluation.throughput --guided 'guided[guidance_iterations=1]' \
        --out docs/results/throughput_1_iteration.json

times the guided sampler with other options (the benchmark's method syntax); RS keeps the
defaults, and ms per successful grasp is left out (the benchmark JSON's GSR is that of the
defaults), except for options that change how the samples are computed and not what they are
(IMPLEMENTATION_OPTIONS: `compile_constraints`, the same samples to float rounding). It is left
out, too, when the benchmark JSON was made with another model.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path

import numpy as np
import torch

from armaware_ros.allocator import keep_freed_memory
from armaware_ros.evaluation.bench_scene import load_bench_scene
from armaware_ros.evaluation.machine import machine_description

REPO_ROOT = Path(__file__).resolve().parents[2]
# Sampler options that leave the samples as they are (to float rounding): the benchmark's GSR
# still applies to a sampler run with them.
IMPLEMENTATION_OPTIONS = frozenset({"compile_constraints"})


def benchmark_gsr_applies(guided_options: dict | None, model_name: str, bench_report: dict) -> bool:
    """Whether the GSR of a benchmark JSON describes the samples of this throughput run."""
    return set(guided_options or {}) <= IMPLEMENTATION_OPTIONS and bench_report.get("model") == model_name


def _model(weights: str | None, synthetic: bool):
    if synthetic:
        from armaware_ros.evaluation.synthetic_model import synthetic_grasp_model

        return synthetic_grasp_model(), "synthetic"
    from armaware_ros.model.weights import default_weights_path, load_grasp_model, weights_label

    path = Path(weights) if weights else default_weights_path()
    return load_grasp_model(path), weights_label(path)


def request(arm: str, scene: str, model, steps: int, seed: int):
    """The timed request: a sampler of `steps` DDIM steps for the arm in the benchmark scene, a
    box cloud at the middle of the scene's placement region, and the scene's reference q_cur."""
    from armaware_ros.evaluation.synthetic_model import box_cloud
    from armaware_ros.guidance import ArmAwareSampler

    bench = load_bench_scene(scene, arm)
    sampler = ArmAwareSampler(model, arm, bench.scene, {"num_inference_steps": steps})
    centre = (np.mean(bench.x_range), np.mean(bench.y_range), bench.support_height + 0.05)
    return sampler, box_cloud(centre, seed=seed), bench.reference_configuration(sampler.arm.name)


def measure(arm: str, scene: str, model, candidates: int, steps: int, repeats: int, seed: int,
            guided_options: dict | None = None, warmup: int = 1) -> dict:
    """Best of `repeats` timed runs per method, after `warmup` untimed ones (lazy set-up, and with
    compile_constraints the compilation, which would otherwise land in the timed runs).

    Each run has its own seed, and how many of its candidates are feasible varies with it (RS
    in S1, Panda: 10 to 30 of 1000), so the time per feasible grasp is the best time over the
    mean feasible count of all timed runs, not over the count of whichever run was fastest."""
    sampler, cloud, q_cur = request(arm, scene, model, steps, seed)
    out = {"scene": sampler.scene.name}  # the arm's own file for an alias (bench_scene.ARM_SCENE_ALIASES)
    for method in ("guided", "rs"):
        best, res, counts = None, None, []
        options = guided_options if method == "guided" and guided_options else None
        for _ in range(warmup):
            sampler.sample(cloud, q_cur=q_cur, num_candidates=candidates, seed=seed, method=method, options=options)
        for r in range(repeats):
            start = time.perf_counter()
            res_r = sampler.sample(cloud, q_cur=q_cur, num_candidates=candidates, seed=seed + r, method=method,
                                   options=options)
            dt = time.perf_counter() - start
            counts.append(int(res_r.feasible.sum()))
            if best is None or dt < best:
                best, res = dt, res_r
        feasible = sum(counts) / len(counts)
        out[method] = {
            "seconds": best,
            "grasps_per_s": candidates / best,
            "feasible": feasible,
            "feasible_per_run": counts,
            "ms_per_feasible_grasp": 1000.0 * best / feasible if feasible else None,
            "breakdown_s": {k: round(v, 4) for k, v in sorted(res.timings.items())},
        }
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="armaware-throughput", description=__doc__.split("\n\n")[0])
    p.add_argument("--arms", default="ur5,panda")
    p.add_argument("--scene", default="s1")
    p.add_argument("--candidates", type=int, default=1000)
    p.add_argument("--steps", type=int, default=10)
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--warmup", type=int, default=1, help="untimed runs per method before the timed ones")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--weights", default=None)
    p.add_argument("--synthetic-model", action="store_true")
    p.add_argument("--guided", default="guided", metavar="SPEC",
                   help="the guided sampler's options, e.g. 'guided[guidance_iterations=1,compile_constraints=true]'")
    p.add_argument("--out", default=str(REPO_ROOT / "docs" / "results" / "throughput.json"))
    args = p.parse_args(argv)
    from armaware_ros.evaluation.benchmark import parse_method_spec

    _, guided_method, guided_options = parse_method_spec(args.guided)
    if guided_method != "guided":
        p.error(f"--guided must name the guided method, got '{args.guided}'")
    torch.set_num_threads(args.threads)
    keep_freed_memory()
    argv_list = sys.argv[1:] if argv is None else argv
    model, model_name = _model(args.weights, args.synthetic_model)
    report = {"command": "python -m armaware_ros.evaluation.throughput " + " ".join(map(shlex.quote, argv_list)),
              "model": model_name, "scene": load_bench_scene(args.scene).name, "candidates": args.candidates,
              "steps": args.steps, "threads": args.threads, "guided_options": guided_options,
              "machine": machine_description()}
    short = report["scene"].split("_")[0]
    for arm in args.arms.split(","):
        m = measure(arm, args.scene, model, args.candidates, args.steps, args.repeats, args.seed, guided_options,
                    args.warmup)
        entry = {
            "scene": m["scene"],
            "grasps_per_s": m["guided"]["grasps_per_s"],
            "rs_grasps_per_s": m["rs"]["grasps_per_s"],
            "ms_per_feasible_grasp": m["guided"]["ms_per_feasible_grasp"],
            "rs_ms_per_feasible_grasp": m["rs"]["ms_per_feasible_grasp"],
            "ms_per_successful_grasp": None,
            "rs_ms_per_successful_grasp": None,
            "guided": m["guided"],
            "rs": m["rs"],
        }
        bench = REPO_ROOT / "docs" / "results" / f"bench_{arm}_{short}.json"
        b = json.loads(bench.read_text()) if bench.is_file() else {}
        if benchmark_gsr_applies(guided_options, model_name, b):
            for key, label in (("ms_per_successful_grasp", "guided"), ("rs_ms_per_successful_grasp", "rs")):
                gsr = b["methods"].get(label, {}).get("GSR")
                fr_ms = entry["ms_per_feasible_grasp" if label == "guided" else "rs_ms_per_feasible_grasp"]
                if gsr and fr_ms:
                    entry[key] = fr_ms / (gsr / 100.0)
            entry["gsr_source"] = str(bench.relative_to(REPO_ROOT))
        report[arm] = entry
        print(arm, json.dumps({k: v for k, v in entry.items() if k not in ("guided", "rs")}), flush=True)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

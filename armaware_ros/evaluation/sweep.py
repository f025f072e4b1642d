"""Parameter sweeps of the guided sampler (paper Appendix A-B, Sec. on IK count and T_N).

    python -m armaware_ros.evaluation.sweep --arm ur5 --scene s1 --param kappa --values 10,50,100,500 --objects 20
    python -m armaware_ros.evaluation.sweep --arm ur5 --scene s1 --param lambda_c_init --values 30,300,3000 \
        --param2 eta_lambda --values2 0,300,3000 --objects 20           # the lambda_c x eta_lambda heat map

A sweep is one benchmark run whose methods are `guided[<param>=<value>]` (plus `rs` as the
reference), so objects, placements and initial noise are the same for every value. Writes
docs/results/sweep_<arm>_<scene>_<param>[_<param2>][_<suffix>].json ({"command", "param", "values",
"rows": [{param: value, CFR..AJP}], "rs": {...}}) and a PNG in docs/images/.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import textwrap

import numpy as np

from armaware_ros.evaluation import benchmark
from armaware_ros.evaluation.plots import plot_heatmap, plot_sweep
from armaware_ros.evaluation.report import HEATMAP_METRICS


def _values(text: str) -> list:
    return [benchmark._parse_value(v.strip()) for v in text.split(",") if v.strip()]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="armaware-sweep", description=__doc__.split("\n\n")[0])
    p.add_argument("--arm", default="ur5")
    p.add_argument("--scene", default="s1")
    p.add_argument("--param", required=True)
    p.add_argument("--values", required=True)
    p.add_argument("--param2", default=None)
    p.add_argument("--values2", default=None)
    p.add_argument("--fixed", default="", help="extra overrides for every guided run, e.g. use_reach=false")
    p.add_argument("--suffix", default="", help="appended to the output's name, for a sweep with --fixed beside "
                   "the plain one, e.g. nearest -> sweep_ur5_s1_num_ik_solutions_nearest.json")
    p.add_argument("--objects", type=int, default=20)
    p.add_argument("--grasps-per-object", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-rs", action="store_true")
    p.add_argument("--extra", nargs=argparse.REMAINDER, default=[], help="passed on to the benchmark command")
    args = p.parse_args(argv)
    argv_list = sys.argv[1:] if argv is None else argv
    values = _values(args.values)
    grid2 = _values(args.values2) if args.param2 else [None]
    fixed = f",{args.fixed}" if args.fixed else ""
    specs, keys = [], []
    for v in values:
        for w in grid2:
            body = f"{args.param}={v}" + (f",{args.param2}={w}" if args.param2 else "") + fixed
            specs.append(f"guided[{body}]")
            keys.append((v, w))
    if not args.no_rs:
        specs.append("rs")
    name = f"{args.param}" + (f"_{args.param2}" if args.param2 else "") + (f"_{args.suffix}" if args.suffix else "")
    bench = benchmark.load_bench_scene_name(args.scene)
    stem = f"sweep_{args.arm}_{bench}_{name}"
    out = benchmark.RESULTS_DIR / f"{stem}.json"
    bench_args = ["--arm", args.arm, "--scene", args.scene, "--methods", ",".join(specs), "--objects",
                  str(args.objects), "--grasps-per-object", str(args.grasps_per_object), "--seed", str(args.seed),
                  "--tag", f"sweep_{name}", "--out", os.path.relpath(out.with_name(stem + "_bench.json")), "--no-plot",
                  *args.extra]
    benchmark.main(bench_args)
    report = json.loads(out.with_name(stem + "_bench.json").read_text())
    rows = []
    for (v, w), spec in zip(keys, specs, strict=False):
        row = {args.param: v, **{k: report["methods"][spec].get(k) for k in benchmark.METRIC_KEYS}}
        if args.param2:
            row[args.param2] = w
        rows.append(row)
    sweep = {"command": "python -m armaware_ros.evaluation.sweep " + " ".join(map(shlex.quote, argv_list)),
             "arm": args.arm, "scene": report["scene"], "objects": report["objects"],
             "grasps_per_object": report["grasps_per_object"], "model": report["model"], "param": args.param,
             "values": values, "param2": args.param2, "values2": grid2 if args.param2 else None, "rows": rows,
             "rs": report["methods"].get("rs")}
    out.write_text(json.dumps(sweep, indent=2) + "\n")
    images = benchmark.IMAGES_DIR
    title = f"{args.arm} {report['scene']}, {report['objects']} objects ({report['model']})"
    if args.fixed:
        title += "\n" + "\n".join(textwrap.wrap(f"with {args.fixed.replace(',', ', ')}", 60))
    if args.param2:
        for metric in HEATMAP_METRICS:
            grid = np.array([[next(r[metric] for r in rows if r[args.param] == v and r[args.param2] == w) or 0.0
                              for w in grid2] for v in values], dtype=float)
            plot_heatmap(grid, values, grid2, args.param, args.param2, images / f"{stem}_{metric}.png",
                         f"{metric}: {title}")
    else:
        plot_sweep(rows, args.param, images / f"{stem}.png", title=title, reference=report["methods"].get("rs"))
    print(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

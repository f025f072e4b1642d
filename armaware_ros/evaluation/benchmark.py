"""The benchmark command: methods x held-out objects in one scene, with the paper's metrics.

    python -m armaware_ros.evaluation.benchmark --arm ur5 --scene s1 --methods guided,rs,pd,psr \
        --objects 200 --grasps-per-object 10 --seed 0 [--workers 2 | --ray-address auto]

Objects: the test split of the grasp dataset's manifest (data/grasps), in manifest order.
Per object k: a placement drawn from the scene's seeded distribution (seed, k), one partial
cloud from the simulated depth camera, the same initial noise for every method (sampling
seed = seed * 100003 + k), then per grasp: q* by the common protocol, MuJoCo collision
verdict, reach verdict, and the execution check on the feasible grasps (GSR).

A method spec is a method name with optional sampler overrides, e.g.
`guided[use_reach=false]` (the "w/o reachability" ablation) or `guided[num_ik_solutions=2]`.

With --candidates-per-object M (above --grasps-per-object N) every method samples M candidates per
object and the N judged are the ones grasp_server would return: feasible first by the MuJoCo
collision check (the one grasp_server runs, robot_collision) and the IK verdict, then by the
evaluator's score (grasp_result.ranked_order); a method with fit_keeps_feasibility judges its fit by
the same meshes, as grasp_server does. The paper's protocol, the default, judges every sample.
Unlike grasp_server the benchmark does not try another IK branch for a colliding candidate, which
can only add feasible ones. ms/grasp is then per judged grasp, the ranking's check included.

Outputs: docs/results/bench_<arm>_<scene>.json (`command`, `objects`, `grasps_per_object`,
`methods` -> {label: {CFR, RFR, FR, GSR, SR, OSR, AJP, ...}}, timings), a markdown table
beside it (.md), a bar plot in docs/images/, and the per-object results under --work
(.cache/bench/<arm>_<scene>_<tag>/), from which an interrupted run resumes.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armaware_ros.allocator import keep_freed_memory
from armaware_ros.evaluation.machine import machine_tag, machines_text
from armaware_ros.grasp_result import ranked_order

REPO_ROOT = Path(__file__).resolve().parents[2]
RESULTS_DIR = REPO_ROOT / "docs" / "results"
IMAGES_DIR = REPO_ROOT / "docs" / "images"
METRIC_KEYS = ("CFR", "RFR", "FR", "GSR", "SR", "OSR", "AJP")


# ---- method specs --------------------------------------------------------------------------
def _parse_value(text: str):
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    if low in ("null", "none"):
        return None
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def parse_method_spec(spec: str) -> tuple[str, str, dict]:
    """'guided[use_reach=false,kappa=50]' -> (label, method, overrides)."""
    from armaware_ros.guidance.guided_sampler import canonical_method

    spec = spec.strip()
    if "[" in spec:
        if not spec.endswith("]"):
            raise ValueError(f"method spec '{spec}': expected name[key=value,...]")
        name, body = spec[:-1].split("[", 1)
        overrides = {}
        for item in filter(None, (s.strip() for s in body.split(","))):
            if "=" not in item:
                raise ValueError(f"method spec '{spec}': '{item}' is not key=value")
            k, v = item.split("=", 1)
            overrides[k.strip()] = _parse_value(v.strip())
    else:
        name, overrides = spec, {}
    method = canonical_method(name)
    from armaware_ros.guidance.options import load_sampler_options

    load_sampler_options(**overrides)  # validates the keys and values now, not in a worker
    return spec, method, overrides


def _arm_config(arm: str) -> dict:
    """The arm's config mapping (config/arms/<arm>.yaml or a path, `extends` resolved)."""
    from armaware_ros.kinematics.config_paths import load_config_mapping

    return load_config_mapping("arms", arm, "arm config")[1]


def method_stamps(arm: str, methods: list[tuple[str, str, dict]], model: str, grasps: int, gsr: bool,
                  candidates: int | None = None, scene: dict | None = None) -> dict:
    """label -> a digest of what a method's per-object results depend on besides the object: the
    arm's config (its IK solver among them), the sampler options it resolves to for the arm
    (config/sampler.yaml with the arms: entry of the arm's name, then the spec's overrides), the
    weights' bytes, the grasps per object (and the candidates they are ranked from, where more),
    whether GSR is judged and the scene file's contents (BenchScene.source; its geometry and
    placement). A cached result whose stamp differs (the defaults changed, other weights, a scene
    moved) is computed again instead of being reported under the same label."""
    import hashlib
    from dataclasses import asdict

    from armaware_ros.guidance.options import load_sampler_options

    weights = "synthetic" if model == "synthetic" else hashlib.sha1(Path(model).read_bytes()).hexdigest()
    arm_config = _arm_config(arm)
    stamps = {}
    for label, method, overrides in methods:
        what = {"method": method, "options": asdict(load_sampler_options(arm=arm_config["name"], **overrides)),
                "arm": arm_config, "weights": weights, "grasps": grasps, "gsr": gsr}
        if candidates is not None and candidates != grasps:
            what["candidates"] = candidates  # only then: the paper protocol's stamps stay as they were
        if scene is not None:
            what["scene"] = scene
        stamps[label] = hashlib.sha1(json.dumps(what, sort_keys=True, default=str).encode()).hexdigest()[:16]
    return stamps


def split_methods(text: str) -> list[str]:
    """Split on commas outside brackets."""
    out, depth, cur = [], 0, ""
    for ch in text:
        depth += ch == "["
        depth -= ch == "]"
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    if cur.strip():
        out.append(cur)
    return [s.strip() for s in out if s.strip()]


def load_bench_scene_name(scene: str) -> str:
    """The short name used in file names: s1, s2, s3, s4, b, r."""
    from armaware_ros.evaluation.bench_scene import load_bench_scene

    return load_bench_scene(scene).name.split("_")[0]


# ---- per-object work (runs in workers) ------------------------------------------------------
@dataclass
class BenchCell:
    """One arm in one benchmark scene with the grasp model: the sampler and both judges, built
    once per process (bench_cell) and shared by the benchmark's objects and the bench/ scripts."""

    arm: object  # ArmModel
    bench: object  # BenchScene
    sampler: object  # ArmAwareSampler
    collision: object  # CollisionJudge (MuJoCo contacts of the robot with the obstacles)
    grasp: object  # GraspJudge (the execution check)
    warmed: set = field(default_factory=set)  # method labels already run once in this process

    @property
    def q_cur(self) -> np.ndarray | None:
        """The scene's reference configuration for this arm (joint proximity), or None."""
        return self.bench.reference_configuration(self.arm.name)


_CELL: dict = {}


def bench_cell(arm: str, scene: str, model: str, threads: int = 1) -> BenchCell:
    """The process's BenchCell for (arm, scene, model path or "synthetic"), built on first use;
    sets torch's thread count when it builds one."""
    key = (arm, scene, model)
    if _CELL.get("key") != key:
        import torch

        from armaware_ros.evaluation.bench_scene import load_bench_scene
        from armaware_ros.evaluation.judges import CollisionJudge, GraspJudge
        from armaware_ros.guidance import ArmAwareSampler
        from armaware_ros.kinematics.arm import load_arm

        torch.set_num_threads(int(threads))
        keep_freed_memory()
        if model == "synthetic":
            from armaware_ros.evaluation.synthetic_model import synthetic_grasp_model

            grasp_model = synthetic_grasp_model()
        else:
            from armaware_ros.model.weights import load_grasp_model

            grasp_model = load_grasp_model(model)
        arm_model = load_arm(arm)
        bench = load_bench_scene(scene, arm)
        _CELL.clear()
        _CELL.update(key=key, cell=BenchCell(arm_model, bench, ArmAwareSampler(grasp_model, arm_model, bench.scene),
                                             CollisionJudge(arm_model, bench.scene), GraspJudge()))
    return _CELL["cell"]


def object_cloud(entry, placement: np.ndarray, rng: np.random.Generator, points: int = 2048) -> np.ndarray:
    """One partial cloud of the object from the simulated depth camera, in the arm's base frame."""
    from armaware_ros.data.dataset import object_mesh
    from armaware_ros.sim.depth_camera import DepthCamera

    cloud = DepthCamera().random_views(object_mesh(entry), rng, 1, points)[0].astype(np.float64)
    return cloud @ placement[:3, :3].T + placement[:3, 3]


def object_request(bench, entry, index: int, seed: int) -> tuple[np.ndarray, np.ndarray, int]:
    """The benchmark's per-object draw: placement, partial cloud, and the sampling seed of object
    `index` for run seed `seed` (the same for every method)."""
    rng = np.random.default_rng([seed, index])
    placement = bench.placement(rng)
    return placement, object_cloud(entry, placement, rng), seed * 100003 + index


@dataclass
class ObjectRequest:
    """What the benchmark samples for one object: object_request's draw for `index`."""

    index: int
    entry: object  # ObjectEntry
    placement: np.ndarray  # (4, 4) object pose in the arm's base frame
    cloud: np.ndarray  # (N, 3) partial cloud in the arm's base frame
    seed: int  # sampling seed, the same for every method


def object_requests(bench, dataset: str | Path, objects: int, seed: int = 0, split: str = "test"
                    ) -> Iterator[ObjectRequest]:
    """The benchmark's first `objects` objects of the dataset's split, with their placements,
    clouds and sampling seeds, as `armaware-bench --seed seed` draws them."""
    from armaware_ros.data.dataset import load_manifest

    for k, entry in enumerate(load_manifest(Path(dataset)).split(split)[:objects]):
        placement, cloud, sample_seed = object_request(bench, entry, k, seed)
        yield ObjectRequest(k, entry, placement, cloud, sample_seed)


def evaluate_object(task: dict) -> dict:
    """All methods on one object. Returns {label: per-grasp arrays, 'meta': ...}."""
    from armaware_ros.data.objects import ObjectEntry

    cell = bench_cell(task["arm"], task["scene"], task["model"], task.get("threads", 1))
    sampler, q_cur = cell.sampler, cell.q_cur
    entry = ObjectEntry.from_json(task["entry"])
    k, seed = task["index"], task["seed"]
    placement, cloud, sample_seed = object_request(cell.bench, entry, k, seed)
    out = {"meta": {"object": entry.id, "index": k, "placement": placement.tolist()}}
    grasps = task["grasps"]
    candidates = task.get("candidates") or grasps
    # ranked as grasp_server ranks: its fit rule (fit_keeps_feasibility) judges by the meshes too
    collides = cell.collision.check.collides if candidates > grasps else None
    for label, method, overrides in task["methods"]:
        def run(method=method, overrides=overrides):
            return sampler.sample(cloud, q_cur=q_cur, num_candidates=candidates, seed=sample_seed,
                                  method=method, options=overrides or None, collides=collides)

        if label not in cell.warmed:
            # A method's first sampling in a worker compiles its kernels (seconds to minutes): run it
            # once untimed so that ms/grasp is the steady cost. Sampling is deterministic, so the
            # timed call below returns the same grasps.
            run()
            cell.warmed.add(label)
        start = time.perf_counter()
        res = run()
        sample_s = time.perf_counter() - start
        cf, self_colliding = cell.collision.verdicts(res.arm_joints, res.hand_joints)
        ranked = {}
        if candidates > grasps:
            sample_s = time.perf_counter() - start  # grasp_server's ranking runs this check on every candidate
            servable = res.reach_feasible & cf & ~self_colliding  # grasp_server's feasible
            keep = ranked_order(servable, res.scores, grasps)
            ranked = {"candidates": candidates, "candidates_feasible": int(servable.sum())}
            res, cf, self_colliding = res.take(keep), cf[keep], self_colliding[keep]
        feasible = cf & res.reach_feasible
        success = np.zeros(len(res), dtype=bool)
        reasons = [""] * len(res)
        if task["gsr"] and feasible.any():
            idx = np.nonzero(feasible)[0]
            ok, why = cell.grasp.success(entry, placement, res.wrist_poses[idx], res.hand_joints[idx])
            success[idx] = ok
            for i, w in zip(idx, why, strict=True):
                reasons[i] = w
        out[label] = {
            "collision_free": cf.tolist(),
            "collision_free_spheres": res.collision_free.tolist(),
            "reach_feasible": res.reach_feasible.tolist(),
            "self_colliding": self_colliding.tolist(),
            "success": success.tolist(),
            "reasons": reasons,
            "f_joint": res.f_joint.tolist(),
            "scores": res.scores.tolist(),
            "sample_s": sample_s,
            "timings": res.timings,
            "machine": machine_tag(),
            **ranked,
        }
    return out


# ---- orchestration --------------------------------------------------------------------------
class Progress:
    def __init__(self, total: int, done: int):
        self.total, self.done, self.start, self.first = total, done, time.time(), done

    def update(self, label: str) -> None:
        self.done += 1
        rate = (self.done - self.first) / max(time.time() - self.start, 1e-9)
        eta = (self.total - self.done) / rate if rate > 0 else float("inf")
        print(f"[{self.done}/{self.total}] {label}  {rate * 60:.1f} objects/min  ETA {eta / 60:.1f} min",
              file=sys.stderr, flush=True)


def _run_local(tasks: list[dict], workers: int, on_result) -> None:
    if workers <= 1:
        for t in tasks:
            on_result(t, evaluate_object(t))
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        futures = {pool.submit(evaluate_object, t): t for t in tasks}
        for f in as_completed(futures):
            on_result(futures[f], f.result())


def _run_ray(tasks: list[dict], address: str, on_result) -> None:
    import ray

    ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    remote = ray.remote(num_cpus=1)(evaluate_object)
    pending = {remote.remote(t): t for t in tasks}
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        for ref in ready:
            on_result(pending.pop(ref), ray.get(ref))


def aggregate(results: list[dict], labels: list[str], joint_proximity: bool) -> dict:
    from armaware_ros.evaluation.metrics import GraspVerdicts, compute_metrics

    methods = {}
    for label in labels:
        v = GraspVerdicts()
        times, parts = [], {}
        for r in results:
            m = r[label]
            v.add(r["meta"]["index"], m["collision_free"], m["collision_free_spheres"], m["reach_feasible"],
                  m["success"], m["f_joint"], m.get("self_colliding"))
            times.append(m["sample_s"])
            for k, s in m["timings"].items():
                parts[k] = parts.get(k, 0.0) + s
        metrics = compute_metrics(v, joint_proximity)
        grasps = max(metrics["grasps"], 1)
        metrics["sample_s_per_object"] = float(np.mean(times)) if times else None
        metrics["ms_per_grasp"] = 1000.0 * float(np.sum(times)) / grasps
        metrics["time_breakdown_ms_per_grasp"] = {k: 1000.0 * s / grasps for k, s in sorted(parts.items())}
        methods[label] = metrics
    return methods


def machines_of(results: list[dict], labels: list[str]) -> dict[str, int]:
    """How many of the per-object results of `labels` each machine produced ('unrecorded' for
    results from before the machine was recorded): a resumed benchmark can mix machines."""
    counts: dict[str, int] = {}
    for r in results:
        for label in labels:
            tag = r[label].get("machine", "unrecorded")
            counts[tag] = counts.get(tag, 0) + 1
    return dict(sorted(counts.items()))


def _model_metadata(model: str) -> dict:
    """Dataset, training steps and objects of the weights (from the file), for the report."""
    if model == "synthetic":
        return {"synthetic": True}
    import torch

    blob = torch.load(model, map_location="cpu", weights_only=True)
    meta = blob.get("metadata") or {}
    return {k: meta.get(k) for k in ("dataset_version", "steps", "train_objects", "train_grasps", "training_command")}


def ranked_text(report: dict) -> str:
    """' (the N ranked first of M candidates, ...)' for a run with more candidates than grasps, else ''."""
    m = report.get("candidates_per_object")
    if not m or m == report["grasps_per_object"]:
        return ""
    return (f" (the {report['grasps_per_object']} ranked first of {m} candidates, as grasp_server returns them: "
            f"feasible by the MuJoCo check first, then by the evaluator's score)")


METHOD_TABLE_HEAD = ["| Method | CFR | RFR | FR | GSR | SR | OSR | AJP (rad²) | CFR spheres | sphere≠MuJoCo "
                     "| FR self-free | ms/grasp |",
                     "|---|---|---|---|---|---|---|---|---|---|---|---|"]


def method_table(methods: dict, digits: int) -> list[str]:
    """A run's table, one row per method: the percentages to `digits` decimals, AJP to 4, ms/grasp
    to 1, '-' where a run did not record a figure (runs older than the metric). The run's markdown
    (markdown_table) and docs/results.md (armaware_ros.evaluation.report) both render it."""
    def fmt(x, places=digits):
        return "-" if x is None else f"{x:.{places}f}"

    rows = list(METHOD_TABLE_HEAD)
    for label, m in methods.items():
        cells = ([fmt(m.get(k)) for k in ("CFR", "RFR", "FR", "GSR", "SR", "OSR")] + [fmt(m.get("AJP"), 4)]
                 + [fmt(m.get(k)) for k in ("CFR_spheres", "sphere_disagreement_pct", "FR_self_free")]
                 + [fmt(m.get("ms_per_grasp"), 1)])
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
    return rows


def markdown_table(report: dict) -> str:
    lines = [f"# Benchmark: {report['arm']} in {report['scene']}", "",
             f"`{report['command']}`", "",
             f"{report['objects']} objects x {report['grasps_per_object']} grasps{ranked_text(report)}, "
             f"model: {report['model']}", "",
             f"measured on: {machines_text(report.get('machines')) or 'unrecorded'}", "",
             *method_table(report["methods"], digits=2)]
    return "\n".join(lines) + "\n"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="armaware-bench", description=__doc__.split("\n\n")[0])
    p.add_argument("--arm", default="ur5")
    p.add_argument("--scene", default="s1", help="s1, s2, s3, s4, b, r, or a scene name / path")
    p.add_argument("--methods", default="guided,rs,pd,psr", help="comma-separated method specs")
    p.add_argument("--objects", type=int, default=200)
    p.add_argument("--grasps-per-object", type=int, default=10)
    p.add_argument("--candidates-per-object", type=int, default=None,
                   help="sample this many per object and judge the --grasps-per-object that grasp_server "
                        "would return (default: as many as --grasps-per-object, the paper's protocol)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--weights", default=None, help="grasp-model weights (default: models/grasp_model.pt)")
    p.add_argument("--synthetic-model", action="store_true",
                   help="use the synthetic test model (smoke runs only; never for reported numbers)")
    p.add_argument("--dataset", default=str(REPO_ROOT / "data" / "grasps"))
    p.add_argument("--split", default="test")
    p.add_argument("--no-gsr", action="store_true", help="skip the execution check (GSR, SR, OSR become 0)")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--ray-address", default=None)
    p.add_argument("--threads", type=int, default=1, help="torch threads per worker")
    p.add_argument("--tag", default="default", help="names the resumable work folder")
    p.add_argument("--work", default=None, help="work folder (default .cache/bench/<arm>_<scene>_<tag>)")
    p.add_argument("--out", default=None, help="JSON path (default docs/results/bench_<arm>_<scene>.json)")
    p.add_argument("--images", default=str(IMAGES_DIR))
    p.add_argument("--no-plot", action="store_true")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from armaware_ros.data.dataset import load_manifest
    from armaware_ros.evaluation.bench_scene import load_bench_scene

    argv_list = sys.argv[1:] if argv is None else argv
    command = "python -m armaware_ros.evaluation.benchmark " + " ".join(shlex.quote(a) for a in argv_list)
    methods = [parse_method_spec(s) for s in split_methods(args.methods)]
    labels = [m[0] for m in methods]
    if len(set(labels)) != len(labels):
        raise SystemExit(f"duplicate method specs in {labels}")
    candidates = args.candidates_per_object or args.grasps_per_object
    if candidates < args.grasps_per_object:
        raise SystemExit(f"--candidates-per-object ({candidates}) must be at least --grasps-per-object "
                         f"({args.grasps_per_object})")
    bench = load_bench_scene(args.scene, args.arm)
    if args.synthetic_model:
        model = "synthetic"
    else:
        from armaware_ros.model.weights import default_weights_path, weights_label

        model = str(Path(args.weights) if args.weights else default_weights_path())
        if not Path(model).is_file():
            raise SystemExit(f"grasp-model weights not found: {model} "
                             "(train them, or --synthetic-model for a smoke run)")
    entries = load_manifest(args.dataset).split(args.split)[: args.objects]
    if not entries:
        raise SystemExit(f"no '{args.split}' objects in {args.dataset}")
    short = bench.name.split("_")[0]
    work = Path(args.work) if args.work else REPO_ROOT / ".cache" / "bench" / f"{args.arm}_{short}_{args.tag}"
    work.mkdir(parents=True, exist_ok=True)
    stamps = method_stamps(args.arm, methods, model, args.grasps_per_object, not args.no_gsr, candidates,
                           bench.source)
    tasks, results, stale = [], [], {}
    for k, e in enumerate(entries):
        path = work / f"object_{k:04d}.json"
        previous = {}
        if path.is_file():
            previous = json.loads(path.read_text())
            if previous["meta"]["object"] != e.id:
                previous = {}
        done = previous.get("stamps", {})
        for label in labels:
            if label in previous and done.get(label) != stamps[label]:
                stale[label] = stale.get(label, 0) + 1
        missing = [m for m in methods if m[0] not in previous or done.get(m[0]) != stamps[m[0]]]
        if not missing:
            results.append(previous)
            continue
        # Methods already in the object's file are kept (same seeds, placement and cloud):
        # a later run can add methods to a finished run.
        tasks.append({"arm": args.arm, "scene": args.scene, "model": model, "threads": args.threads,
                      "methods": missing, "entry": e.to_json(), "index": k, "seed": args.seed,
                      "grasps": args.grasps_per_object, "candidates": candidates, "gsr": not args.no_gsr,
                      "path": str(path),
                      "previous": previous})
    for label, n in stale.items():
        print(f"{label}: {n} cached per-object results in {work} have no stamp or another one (another arm "
              f"config, other sampler options, weights, grasps or candidates per object, GSR, or the scene "
              f"file): computed again",
              file=sys.stderr, flush=True)
    progress = Progress(len(entries), len(results))

    def on_result(task, result):
        result = {**task["previous"], **result}
        result["stamps"] = {**task["previous"].get("stamps", {}), **{m[0]: stamps[m[0]] for m in task["methods"]}}
        tmp = Path(task["path"] + ".tmp")
        tmp.write_text(json.dumps(result))
        tmp.replace(task["path"])
        results.append(result)
        progress.update(result["meta"]["object"])

    if tasks:
        if args.ray_address:
            _run_ray(tasks, args.ray_address, on_result)
        else:
            _run_local(tasks, args.workers, on_result)
    results.sort(key=lambda r: r["meta"]["index"])
    joint = bench.reference_configuration(_arm_config(args.arm)["name"]) is not None
    report = {
        "command": command,
        "arm": args.arm,
        "scene": bench.name,
        "objects": len(results),
        "grasps_per_object": args.grasps_per_object,
        "candidates_per_object": candidates,
        "seed": args.seed,
        "model": model if model == "synthetic" else weights_label(model),
        "model_metadata": _model_metadata(model),
        "gsr": not args.no_gsr,
        "machines": machines_of(results, labels),
        "methods": aggregate(results, labels, joint),
    }
    if len(report["machines"]) > 1:
        print(f"warning: these figures mix per-object results from {len(report['machines'])} machines "
              f"{report['machines']}; machines with other vector ISAs round differently and some grasps go "
              f"the other way (docs/results.md, \"Machines\"); a fresh --tag or --work reruns them all",
              file=sys.stderr, flush=True)
    out = Path(args.out) if args.out else RESULTS_DIR / f"bench_{args.arm}_{short}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=2) + "\n")
    out.with_suffix(".md").write_text(markdown_table(report))
    if not args.no_plot:
        from armaware_ros.evaluation.plots import plot_metric_bars

        plot_metric_bars(report, Path(args.images) / f"{out.stem}.png")
    print(markdown_table(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())

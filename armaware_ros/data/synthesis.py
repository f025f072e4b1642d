"""Grasp dataset synthesis: sample candidates per object, judge each with the grasp check,
keep successes and failures.

    python -m armaware_ros.data.synthesis --out data/grasps --workers 2
    python -m armaware_ros.data.synthesis --out data/grasps --ray-address auto

Work is per object. Each finished object is written to `<work>/objects/<id>.npz`
(default work folder `.cache/synthesis/<version>`), so an interrupted run resumes where it
stopped: finished objects are skipped. Every `pack_every` objects, and at the end, the
finished objects are packed into `<out>/train.npz` and `<out>/test.npz` next to
`<out>/manifest.json` (the format is described in armaware_ros.data.dataset).

Each object draws its candidates from its own random stream (seed, object index), so the
dataset does not depend on the number of workers, on Ray vs the local pool, or on where a
run was interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from armaware_ros.data.objects import ObjectEntry, build_object_set, package_object_entries

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_CONFIG = REPO_ROOT / "config" / "synthesis.yaml"


@dataclass
class PerObject:
    target_successes: int = 24
    batch: int = 24
    max_candidates: int = 144
    max_tries_per_batch: int = 600


# ---- one object (runs in a worker) -------------------------------------------------------
_WORKER_CHECK = {}


def _grasp_check(hand: str):
    if hand not in _WORKER_CHECK:
        from armaware_ros.sim.grasp_check import GraspCheck
        from armaware_ros.sim.hand_model import HandModel

        _WORKER_CHECK[hand] = GraspCheck(HandModel(hand))
    return _WORKER_CHECK[hand]


def synthesize_object(entry_json: dict, index: int, seed: int, hand: str, per_object: dict,
                      previous: dict | None = None) -> dict:
    """Sample and check grasps on one object. Returns arrays (numpy) and statistics.

    Sampling goes in rounds until the object has `target_successes` successes or
    `max_candidates` checked candidates. `previous` (an earlier result for the same object)
    continues its random stream where it stopped, so raising the targets and resuming gives
    exactly what one run with the higher targets gives."""
    from armaware_ros.data.grasp_sampler import GraspSampler
    from armaware_ros.data.objects import convex_parts, table_mesh

    t0 = time.process_time()
    entry = ObjectEntry.from_json(entry_json)
    po = PerObject(**per_object)
    check = _grasp_check(hand)
    world = check.make_world(convex_parts(entry))
    sampler = GraspSampler(world, table_mesh(entry))
    rng = np.random.default_rng([seed, index])
    poses, pre, target, success, reasons = [], [], [], [], []
    check_cpu, rounds, cpu_before, exhausted = 0.0, 0, 0.0, False
    if previous is not None:
        rng.bit_generator.state = json.loads(str(previous["rng_state"]))
        poses, pre, target = (list(previous[k]) for k in ("wrist_pose", "pregrasp_joints", "hand_joints"))
        success, reasons = list(previous["success"]), list(previous["reason"])
        check_cpu, rounds = float(previous["check_cpu_s"]), int(previous["rounds"])
        cpu_before = float(previous["cpu_s"])
    while sum(success) < po.target_successes and len(success) < po.max_candidates:
        rounds += 1
        batch = min(po.batch, po.max_candidates - len(success))
        candidates = sampler.sample(rng, batch, max_tries=po.max_tries_per_batch)
        if not candidates:
            exhausted = True
            break
        for c in candidates:
            # The dataset stores float32: judge exactly what is stored.
            pose32 = c.wrist_pose.astype(np.float32).astype(np.float64)
            joints32 = c.target_joints.astype(np.float32).astype(np.float64)
            t = time.process_time()
            r = check.check(world, pose32, joints32)
            check_cpu += time.process_time() - t
            poses.append(pose32)
            pre.append(r.pregrasp_joints)
            target.append(r.target_joints)
            success.append(r.success)
            reasons.append(r.reason)
    dof = check.hand.config.dof
    return {
        "id": entry.id,
        "index": index,
        "wrist_pose": np.asarray(poses, np.float32).reshape(-1, 7),
        "pregrasp_joints": np.asarray(pre, np.float32).reshape(-1, dof),
        "hand_joints": np.asarray(target, np.float32).reshape(-1, dof),
        "success": np.asarray(success, bool),
        "reason": np.asarray(reasons, dtype="U24"),
        "cpu_s": cpu_before + time.process_time() - t0,
        "check_cpu_s": check_cpu,
        "rounds": rounds,
        "exhausted": exhausted,
        "rng_state": json.dumps(rng.bit_generator.state),
    }


# ---- files --------------------------------------------------------------------------------
def _save_object(work: Path, result: dict) -> None:
    folder = work / "objects"
    folder.mkdir(parents=True, exist_ok=True)
    final = folder / f"{result['id']}.npz"
    tmp = folder / f".{result['id']}.tmp.npz"
    np.savez(tmp, **{k: np.asarray(v) for k, v in result.items()})
    os.replace(tmp, final)


def _load_object(path: Path) -> dict:
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def write_manifest(out: Path, config: dict, entries: list[ObjectEntry], command: str) -> None:
    out.mkdir(parents=True, exist_ok=True)
    manifest = {"version": config["version"], "hand": config["hand"], "seed": int(config["seed"]),
                "command": command, "objects": [e.to_json() for e in entries]}
    tmp = out / ".manifest.tmp.json"
    tmp.write_text(json.dumps(manifest, indent=1))
    os.replace(tmp, out / "manifest.json")


def pack(out: Path, work: Path, entries: list[ObjectEntry]) -> dict:
    """Pack finished objects into <out>/train.npz and test.npz; returns statistics."""
    index = {e.id: k for k, e in enumerate(entries)}
    parts = {"train": [], "test": []}
    stats = {"objects_done": 0, "cpu_s": 0.0, "check_cpu_s": 0.0, "checks": 0, "reasons": {}}
    for path in sorted((work / "objects").glob("*.npz")):
        if path.name.startswith("."):
            continue
        r = _load_object(path)
        oid = str(r["id"])
        if oid not in index:
            raise ValueError(f"{path}: object '{oid}' is not in the manifest (stale work folder?)")
        k = index[oid]
        parts[entries[k].split].append((k, r))
        stats["objects_done"] += 1
        stats["cpu_s"] += float(r["cpu_s"])
        stats["check_cpu_s"] += float(r["check_cpu_s"])
        stats["checks"] += len(r["success"])
        for reason in r["reason"].tolist():
            stats["reasons"][reason] = stats["reasons"].get(reason, 0) + 1
    for split, items in parts.items():
        items.sort(key=lambda kr: kr[0])
        n = sum(len(r["success"]) for _, r in items)
        arrays = {
            "object_index": np.concatenate([np.full(len(r["success"]), k, np.int32) for k, r in items])
            if items else np.zeros(0, np.int32),
        }
        for key, width, dtype in (("wrist_pose", 7, np.float32), ("pregrasp_joints", 16, np.float32),
                                  ("hand_joints", 16, np.float32)):
            arrays[key] = (np.concatenate([r[key] for _, r in items]).astype(dtype) if items
                           else np.zeros((0, width), dtype))
        arrays["success"] = np.concatenate([r["success"] for _, r in items]) if items else np.zeros(0, bool)
        assert len(arrays["success"]) == n
        tmp = out / f".{split}.tmp.npz"
        np.savez_compressed(tmp, **arrays)
        os.replace(tmp, out / f"{split}.npz")
        stats[f"{split}_objects"] = len(items)
        stats[f"{split}_grasps"] = n
        stats[f"{split}_successes"] = int(arrays["success"].sum())
        stats[f"{split}_objects_with_20"] = int(sum(int(r["success"].sum()) >= 20 for _, r in items))
    return stats


# ---- running ------------------------------------------------------------------------------
class Progress:
    def __init__(self, total: int, already: int):
        self.total, self.done, self.start_done = total, already, already
        self.t0 = time.time()
        self.grasps = 0
        self.successes = 0

    def update(self, result: dict) -> str:
        self.done += 1
        self.grasps += len(result["success"])
        self.successes += int(np.sum(result["success"]))
        elapsed = time.time() - self.t0
        new = self.done - self.start_done
        rate = new / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else float("inf")
        return (f"[{self.done}/{self.total}] {result['id']}: {int(np.sum(result['success']))}/"
                f"{len(result['success'])} ok | {rate * 60:.1f} objects/min, "
                f"{self.grasps / max(elapsed, 1e-9):.1f} checks/s, "
                f"success {100.0 * self.successes / max(1, self.grasps):.1f}% | "
                f"ETA {eta / 60:.1f} min")


def _run_local(jobs, workers: int, on_result) -> None:
    if workers <= 1:
        for args in jobs:
            on_result(synthesize_object(*args))
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        pending = set()
        it = iter(jobs)
        for args in it:
            pending.add(pool.submit(synthesize_object, *args))
            if len(pending) >= 2 * workers:
                break
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                on_result(f.result())
                nxt = next(it, None)
                if nxt is not None:
                    pending.add(pool.submit(synthesize_object, *nxt))


def _run_ray(jobs, address: str, on_result, num_cpus: int | None = None) -> None:
    import ray

    if address == "local":
        ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)
    else:
        ray.init(address=address, log_to_driver=False)
    try:
        remote = ray.remote(synthesize_object)
        pending = [remote.remote(*args) for args in jobs]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                on_result(ray.get(ref))
    finally:
        ray.shutdown()


def load_config(path: str | Path = DEFAULT_CONFIG) -> dict:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"synthesis config not found: {path}")
    return yaml.safe_load(path.read_text())


def object_set(config: dict, workers: int = 1) -> list[ObjectEntry]:
    o = config["objects"]
    kwargs = dict(seed=int(config["seed"]), num_random_urdf=o["num_random_urdf"], num_primitives=o["num_primitives"],
                  test_fraction=o["test_fraction"], height_range=tuple(o["height_range"]), max_size=o["max_size"],
                  package_objects=tuple(o.get("package_objects", ())))
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            return build_object_set(map_fn=lambda f, xs: pool.map(f, xs, chunksize=8), **kwargs)
    return build_object_set(**kwargs)


def synthesize(config: dict, out: Path, work: Path, workers: int = 1, ray_address: str | None = None,
               limit_objects: int | None = None, command: str = "", log=print, ray_num_cpus: int | None = None
               ) -> dict:
    """Run (or resume) the synthesis; returns the packed statistics."""
    out, work = Path(out), Path(work)
    manifest_path = out / "manifest.json"
    if manifest_path.is_file():
        raw = json.loads(manifest_path.read_text())
        if raw.get("version") != config["version"] or int(raw.get("seed", -1)) != int(config["seed"]):
            raise ValueError(f"{manifest_path} was made with version {raw.get('version')} / seed {raw.get('seed')}, "
                             f"the config asks for {config['version']} / {config['seed']}: use another --out")
        entries = [ObjectEntry.from_json(o) for o in raw["objects"]]
        log(f"resuming with the {len(entries)} objects of {manifest_path}")
        known = {e.mesh for e in entries}
        o = config["objects"]
        added = [s for s in o.get("package_objects", ()) if s not in known]
        if added:  # package objects joined the config: append them, nothing else changes
            entries += package_object_entries(added, int(config["seed"]), o["test_fraction"], o["max_size"])
            write_manifest(out, config, entries, raw.get("command", command))
            log(f"added {len(added)} package objects to {manifest_path}")
    else:
        log("building the object set (stable poses) ...")
        entries = object_set(config, workers)
        write_manifest(out, config, entries, command)
        log(f"wrote {manifest_path}: {len(entries)} objects")
    selected = list(range(len(entries)))
    # Interleave the work so that any prefix covers both splits and all families.
    order = np.random.default_rng([int(config["seed"]), 7]).permutation(selected).tolist()
    if limit_objects is not None:
        order = order[:limit_objects]
    po = PerObject(**config["per_object"])
    jobs = []
    for k in order:
        args = (entries[k].to_json(), k, int(config["seed"]), config["hand"], config["per_object"])
        path = work / "objects" / f"{entries[k].id}.npz"
        if not path.is_file():
            jobs.append(args)
            continue
        previous = _load_object(path)
        n, ok = len(previous["success"]), int(previous["success"].sum())
        if ok < po.target_successes and n < po.max_candidates and not bool(previous["exhausted"]):
            jobs.append(args + (previous,))  # the targets were raised: continue this object
    log(f"{len(order) - len(jobs)} of {len(order)} objects already done; {len(jobs)} to go")
    progress = Progress(len(order), len(order) - len(jobs))
    pack_every = int(config.get("pack_every", 25))
    since_pack = [0]

    def on_result(result: dict) -> None:
        _save_object(work, result)
        log(progress.update(result))
        since_pack[0] += 1
        if since_pack[0] >= pack_every:
            since_pack[0] = 0
            pack(out, work, entries)

    if ray_address:
        _run_ray(jobs, ray_address, on_result, num_cpus=ray_num_cpus)
    else:
        _run_local(jobs, workers, on_result)
    stats = pack(out, work, entries)
    log(f"packed: {json.dumps({k: v for k, v in stats.items() if k != 'reasons'})}")
    return stats


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default=str(DEFAULT_CONFIG), help="synthesis YAML (default: %(default)s)")
    parser.add_argument("--out", default=str(REPO_ROOT / "data" / "grasps"), help="dataset folder")
    parser.add_argument("--work", default=None, help="per-object results (default .cache/synthesis/<version>)")
    parser.add_argument("--workers", type=int, default=max(1, (os.cpu_count() or 2)),
                        help="local worker processes (default: CPU count)")
    parser.add_argument("--ray-address", default=None,
                        help="run on a Ray cluster instead ('auto', 'ray://host:port', or 'local' to start one)")
    parser.add_argument("--limit-objects", type=int, default=None, help="synthesize only the first N objects")
    parser.add_argument("--pack-only", action="store_true", help="only pack finished objects into the npz files")
    args = parser.parse_args(argv)
    config = load_config(args.config)
    work = Path(args.work) if args.work else REPO_ROOT / ".cache" / "synthesis" / config["version"]
    command = "python -m armaware_ros.data.synthesis " + " ".join(shlex.quote(a) for a in (argv or sys.argv[1:]))
    if args.pack_only:
        from armaware_ros.data.dataset import load_manifest

        entries = load_manifest(args.out).objects
        print(json.dumps(pack(Path(args.out), work, entries), indent=1))
        return 0
    synthesize(config, Path(args.out), work, workers=args.workers, ray_address=args.ray_address,
               limit_objects=args.limit_objects, command=command, log=lambda s: print(s, flush=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())

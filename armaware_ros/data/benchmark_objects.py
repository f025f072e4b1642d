"""The benchmark's held-out object set: the grasp dataset's test objects plus random_urdf
meshes the dataset never used, so that issue 6's "at least 200 held-out test objects"
exist without taking objects away from training.

    python -m armaware_ros.data.benchmark_objects [--count 200] [--dataset data/grasps]
                                                  [--out data/benchmark_objects]

Writes <out>/manifest.json in the dataset's manifest format, every object in split "test":
first the dataset's test objects in manifest order, then unused random_urdf meshes in the
synthesis seed's order, prepared exactly as the dataset's (watertight only, stable resting
pose, height drawn from the same range). No grasps are stored: the benchmark judges the
grasps it generates with the MuJoCo check. Use it with
`python -m armaware_ros.evaluation.benchmark --dataset data/benchmark_objects ...`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from armaware_ros.data.dataset import load_manifest
from armaware_ros.data.objects import ObjectEntry, prepare_candidate, random_urdf_candidates
from armaware_ros.data.synthesis import DEFAULT_CONFIG, load_config, write_manifest

REPO_ROOT = Path(__file__).resolve().parents[2]


def build_benchmark_objects(config: dict, dataset: Path, count: int, log=print) -> list[ObjectEntry]:
    manifest = load_manifest(dataset)
    if manifest.seed != int(config["seed"]):
        raise ValueError(f"{dataset} was made with seed {manifest.seed}, the synthesis config says {config['seed']}")
    entries = manifest.split("test")
    used = {o.mesh for o in manifest.objects}
    o = config["objects"]
    rng = np.random.default_rng(int(config["seed"]))
    for candidate in random_urdf_candidates(rng, tuple(o["height_range"]), float(o["max_size"])):
        if len(entries) >= count:
            break
        if candidate[1] in used:
            continue
        entry = prepare_candidate(candidate)
        if entry is not None:
            entries.append(entry)
            if len(entries) % 20 == 0:
                log(f"{len(entries)}/{count} objects")
    if len(entries) < count:
        raise ValueError(f"only {len(entries)} held-out objects exist (asked for {count})")
    return entries


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--count", type=int, default=200)
    parser.add_argument("--config", default=str(DEFAULT_CONFIG))
    parser.add_argument("--dataset", default=str(REPO_ROOT / "data" / "grasps"))
    parser.add_argument("--out", default=str(REPO_ROOT / "data" / "benchmark_objects"))
    args = parser.parse_args(argv)
    config = load_config(args.config)
    entries = build_benchmark_objects(config, Path(args.dataset), args.count)
    command = "python -m armaware_ros.data.benchmark_objects " + " ".join(argv if argv is not None else sys.argv[1:])
    write_manifest(Path(args.out), config, entries, command.strip())
    from_dataset = len(load_manifest(args.dataset).split("test"))
    print(f"wrote {Path(args.out) / 'manifest.json'}: {len(entries)} objects, "
          f"{from_dataset} of them the dataset's test split")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

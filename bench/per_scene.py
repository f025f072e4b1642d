"""The frame of the bench/ scripts that measure the benchmark's objects scene by scene
(self_collision.py, service_feasibility.py): their common options, one JSON line per scene on
stdout, and with --out the rows in a JSON file with the command that wrote them."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path


def parser(doc: str, scenes: str, objects: int = 20) -> argparse.ArgumentParser:
    """--arm, --scenes (default `scenes`), --objects, --dataset, --model, --out; the script adds its own."""
    p = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    p.add_argument("--arm", default="ur5")
    p.add_argument("--scenes", default=scenes)
    p.add_argument("--objects", type=int, default=objects)
    p.add_argument("--dataset", default="data/benchmark_objects")
    p.add_argument("--model", default="models/grasp_model.pt")
    p.add_argument("--out", type=Path, default=None)
    return p


def run(args: argparse.Namespace, script: str, scene_row) -> list[dict]:
    """scene_row(args, scene) -> dict for each of --scenes, printed as it comes; written to --out."""
    rows = []
    for scene in args.scenes.split(","):
        rows.append(scene_row(args, scene))
        print(json.dumps(rows[-1]), flush=True)
    if args.out:
        command = f"python bench/{script} " + " ".join(shlex.quote(a) for a in sys.argv[1:])
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"command": command, "scenes": rows}, indent=2) + "\n")
    return rows

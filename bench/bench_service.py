"""Service latency of grasp_server: request to response for 40 candidates, guidance on.

    .venv/bin/python bench/bench_service.py --requests 100
    .venv/bin/python bench/bench_service.py --requests 60 --param guidance_iterations:=1 \
        --out docs/results/service_latency_1_iteration.json

Starts grasp_server as its own process (loopback DDS), sends the fake depth camera's cloud
of a box in S1, and writes docs/results/service_latency.json: p50 / p99 over the timed
requests, and `ready_s`, the time from launching the server to its service being ready (its
start-up and warm-up generations; with compile_constraints:=true the compiling, from torch's
cache in TORCHINDUCTOR_CACHE_DIR, default /tmp/torchinductor_<user>, where it has them), and
`warmup_request_ms`, the latency of this script's untimed first requests: the first of them is
what a client sees first, and a compilation the server's warm-up left over shows there.
`--server-log PATH` keeps the server's output (e.g. with TORCH_LOGS=recompiles).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))

import numpy as np  # noqa: E402
import psutil  # noqa: E402
import rclpy  # noqa: E402

from armaware_ros.nodes.client import GraspClient  # noqa: E402
from armaware_ros.sim.object_camera import ObjectCamera  # noqa: E402
from armaware_ros.simulated_cell import build_fake_robot  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--requests", type=int, default=100)
    parser.add_argument("--candidates", type=int, default=40)
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--scene", default="s1_corridor")
    parser.add_argument("--param", action="append", default=[], metavar="NAME:=VALUE",
                        help="a grasp_server parameter (repeatable), e.g. guidance_iterations:=1")
    parser.add_argument("--cold-cache", action="store_true",
                        help="give the server an empty torch compile cache (TORCHINDUCTOR_CACHE_DIR): "
                             "ready_s is then a first start's, compiling included")
    parser.add_argument("--server-log", default=None, metavar="PATH",
                        help="write the server's output here (default: discarded)")
    parser.add_argument("--out", default=str(ROOT / "docs" / "results" / "service_latency.json"))
    args = parser.parse_args()

    _, placed = build_fake_robot("ur5", args.scene, "primitive:box:0.05,0.06,0.12", xy=(0.6, 0.0))
    cloud = ObjectCamera(placed.mesh_table, placed.table_to_base).capture()
    env = dict(os.environ)
    cache = tempfile.TemporaryDirectory(prefix="inductor_cold_") if args.cold_cache else None
    if cache is not None:
        env["TORCHINDUCTOR_CACHE_DIR"] = cache.name
    log = open(args.server_log, "w") if args.server_log else subprocess.DEVNULL  # noqa: SIM115 (lives with the server)
    launched = time.perf_counter()
    server = subprocess.Popen([sys.executable, "-m", "armaware_ros.nodes.grasp_server", "--ros-args", "-p",
                               f"scene:={args.scene}",
                               *[a for p in args.param for a in ("-p", p)]],
                              stdout=log, stderr=subprocess.STDOUT if args.server_log else subprocess.DEVNULL,
                              env=env)
    rclpy.init(args=[])  # this script's own --param NAME:=VALUE arguments are not remap rules
    client = GraspClient()
    try:
        if not client.wait_until_ready(900.0):  # compiling, with a cold cache: minutes
            raise SystemExit("grasp_server did not come up")
        ready_s = time.perf_counter() - launched  # start-up, the warm-up generations (and compiling) included
        print(f"grasp_server ready after {ready_s:.1f} s", flush=True)
        warmup_ms = []
        for i in range(args.warmup):
            t0 = time.perf_counter()
            client.generate(cloud, num_grasps=10, num_candidates=args.candidates, seed=i + 1)
            warmup_ms.append(round((time.perf_counter() - t0) * 1e3, 1))
        rss0 = psutil.Process(server.pid).memory_info().rss
        latency, server_s = [], []
        for i in range(args.requests):
            t0 = time.perf_counter()
            r = client.generate(cloud, num_grasps=10, num_candidates=args.candidates, seed=1000 + i)
            latency.append(time.perf_counter() - t0)
            server_s.append(r.elapsed_s)
            if (i + 1) % 10 == 0:
                print(f"{i + 1}/{args.requests} requests, p50 so far {np.median(latency) * 1e3:.0f} ms", flush=True)
        rss1 = psutil.Process(server.pid).memory_info().rss
    finally:
        client.destroy()
        rclpy.shutdown()
        server.send_signal(2)
        server.wait(timeout=15)
        if cache is not None:
            cache.cleanup()
        if args.server_log:
            log.close()
    ms = np.array(latency) * 1e3
    result = {
        "command": "python bench/bench_service.py " + " ".join(sys.argv[1:]),
        "candidates": args.candidates,
        "requests": args.requests,
        "server_parameters": ["config/grasp_server.yaml", *args.param],
        "p50_ms": round(float(np.percentile(ms, 50)), 1),
        "p99_ms": round(float(np.percentile(ms, 99)), 1),
        "server_p50_ms": round(float(np.percentile(np.array(server_s) * 1e3, 50)), 1),
        "ready_s": round(ready_s, 1),
        "warmup_request_ms": warmup_ms,  # the first is what a client sees first after the server's own warm-up
        "cold_compile_cache": bool(args.cold_cache),
        "rss_growth_pct": round(100.0 * (rss1 / rss0 - 1.0), 2),
        "cpu": f"{os.cpu_count()} cores",
        "load_average_1min": round(os.getloadavg()[0], 2),
    }
    Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""make demo: start grasp_server as its own process and do one real service round trip.

The cloud is a 6 x 8 x 12 cm box standing on a table 50 cm in front of the arm,
sampled on its surface (what a depth camera's cloud of it would hold, both sides).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np
import rclpy
import trimesh

from armaware_ros.nodes.client import GraspClient, format_response


def main() -> int:
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    box = trimesh.creation.box(extents=(0.06, 0.08, 0.12))
    points = box.sample(2048, seed=0) + np.array([0.5, 0.1, 0.06])
    print(f"[demo] starting grasp_server (ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')})", flush=True)
    server = subprocess.Popen([sys.executable, "-m", "armaware_ros.nodes.grasp_server"])
    rclpy.init()
    client = GraspClient()
    try:
        start = time.perf_counter()
        if not client.wait_until_ready(30.0):
            print("[demo] error: grasp_server did not come up within 30 s", file=sys.stderr)
            return 1
        print(f"[demo] service up after {time.perf_counter() - start:.2f} s; requesting grasps for a box cloud "
              f"of {len(points)} points", flush=True)
        response = client.generate(points, timeout_s=60.0)
        print("[demo] response:")
        print(format_response(response))
        return 0
    finally:
        client.destroy()
        rclpy.shutdown()
        server.send_signal(2)
        server.wait(timeout=10)
        print("[demo] grasp_server stopped")


if __name__ == "__main__":
    sys.exit(main())

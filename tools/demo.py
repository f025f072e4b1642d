"""make demo: the main job end to end, as real processes on loopback DDS.

1. starts fake_hardware (UR5 in the S1 narrow corridor with a test object; MuJoCo) and
   grasp_server (guided sampling) as their own processes;
2. takes the object's cloud from the fake depth camera topic and asks grasp_server for
   ranked grasps with joint proximity to the arm's current joints;
3. executes the best grasp on the fake hardware (approach, close, lift) and prints what happened;
   as a task planner would, it tries the next ranked feasible grasp (up to ATTEMPTS) after the
   fake hardware has put the cell back, when one fails;
4. writes an image of the executed grasp configuration to demo_output/executed_grasp.png;
5. stops both nodes.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "osmesa")
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
import yaml  # noqa: E402
from armaware_interfaces.srv import ResetSimulation  # noqa: E402

from armaware_ros.nodes.client import GraspClient, format_response  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "demo_output"
ATTEMPTS = 3  # ranked feasible grasps tried before the demo reports a failure


def start(module: str, *args: str, log: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", module, *args], stdout=log.open("w"), stderr=subprocess.STDOUT)


def stop(proc: subprocess.Popen, name: str) -> None:
    if proc.poll() is None:
        proc.send_signal(2)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    print(f"[demo] {name} stopped (exit code {proc.returncode})")


def render(hw: dict, grasp, path: Path) -> Path:
    from armaware_ros.sim.render_robot import render_robot
    from armaware_ros.simulated_cell import build_fake_robot

    fake, _ = build_fake_robot(hw["arm"], hw["scene"], hw["object"], xy=hw["object_xy"], yaw=hw["object_yaw"])
    q_hand = fake.check.squeeze_target(np.array(grasp.hand.position))
    return render_robot(fake.world, np.array(grasp.arm.position), q_hand, path,
                        lookat=[0.45, 0.0, 0.15], azimuth=235.0, elevation=-20.0)


def main() -> int:
    OUT.mkdir(exist_ok=True)
    hw = yaml.safe_load((ROOT / "config" / "fake_hardware.yaml").read_text())["fake_hardware"]["ros__parameters"]
    print(f"[demo] ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')}; logs in {OUT}/", flush=True)
    print(f"[demo] starting fake_hardware ({hw['arm']}, scene {hw['scene']}, object {hw['object']}) "
          "and grasp_server", flush=True)
    hardware = start("armaware_ros.nodes.fake_hardware", "--ros-args", "--params-file",
                     str(ROOT / "config" / "fake_hardware.yaml"), log=OUT / "fake_hardware.log")
    server = start("armaware_ros.nodes.grasp_server", "--ros-args", "-p", f"scene:={hw['scene']}",
                   log=OUT / "grasp_server.log")
    rclpy.init()
    client = GraspClient()
    try:
        t0 = time.perf_counter()
        if not client.wait_until_ready(240.0):
            print("[demo] error: grasp_server did not come up; see demo_output/grasp_server.log", file=sys.stderr)
            return 1
        cloud = client.latest_cloud("/object_cloud", timeout_s=120.0)
        print(f"[demo] both nodes up after {time.perf_counter() - t0:.1f} s; cloud of {len(cloud)} points from the "
              "fake depth camera", flush=True)
        response = client.generate(cloud, num_grasps=10, num_candidates=40, use_joint_proximity=True, seed=1)
        print("[demo] grasp_server response:")
        print(format_response(response), flush=True)
        if not response.success:
            return 1
        reset = client.node.create_client(ResetSimulation, "/fake_hardware/reset")
        feasible = [g for g in response.grasps if g.feasible] or list(response.grasps[:1])
        for attempt, grasp in enumerate(feasible[:ATTEMPTS]):
            if attempt:  # the cell as it was: arm at its start, object back in place
                answer = client.call(reset, ResetSimulation.Request(), 60.0)
                if not answer.success:
                    print(f"[demo] error: fake_hardware reset failed: {answer.message}", file=sys.stderr)
                    return 1
            outcome = client.execute(grasp)
            print(f"[demo] executed grasp {attempt} on fake_hardware: success={outcome.success}, "
                  f"lift {outcome.lift_height * 100:.1f} cm, arm collision {outcome.arm_collision}: {outcome.message}",
                  flush=True)
            if outcome.success:
                break
        image = render(hw, grasp, OUT / "executed_grasp.png")
        print(f"[demo] wrote {image.relative_to(ROOT)}")
        print(f"[demo] summary: {response.feasible}/{response.candidates} candidates feasible, "
              f"grasp generation {response.elapsed_s:.2f} s, execution success {outcome.success} "
              f"(attempt {attempt + 1} of at most {ATTEMPTS})")
        return 0
    finally:
        client.destroy()
        rclpy.shutdown()
        stop(server, "grasp_server")
        stop(hardware, "fake_hardware")


if __name__ == "__main__":
    sys.exit(main())

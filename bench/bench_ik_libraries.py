"""Compare this package's batched torch IK with analytical IK libraries from PyPI.

    python bench/bench_ik_libraries.py [--poses 1000]

Libraries (optional; skipped when not installed): eaik (UR5 from its URDF, batched call),
ik-geo (its built-in UR5), frankik (Panda, one q7 per call). For each: wall time for the
batch of reachable poses and the largest pose error of the solutions it returns, measured
through the library's own forward kinematics (eaik, frankik) or ours (torch). Writes
docs/results/ik_libraries.json.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

from armaware_ros.kinematics.arm import load_arm

REPO = Path(__file__).resolve().parents[1]


def timed(fn):
    fn()  # warm-up
    start = time.perf_counter()
    out = fn()
    return out, 1000.0 * (time.perf_counter() - start)


def ur5_rows(n: int) -> list[dict]:
    arm = load_arm("ur5", with_spheres=False)
    q = arm.home + 0.6 * torch.randn(n, 6, dtype=torch.float64)
    T_flange = arm.fk(q).matrix(arm.flange_frame)
    solver = arm.ik_solver
    sol, ms = timed(lambda: solver.solve(T_flange))
    err = (arm.fk(sol.q).matrix(arm.flange_frame) - T_flange[:, None]).abs().amax(dim=(-1, -2))[sol.exact]
    rows = [{"arm": "ur5", "library": "armaware_ros (torch, batched)", "ms": round(ms, 2),
             "solutions_per_pose": 8, "max_error": float(err.max())}]
    try:
        from eaik.IK_URDF import UrdfRobot

        from armaware_ros.assets import resolve

        robot = UrdfRobot(str(resolve(arm.urdf_spec)))
        # eaik's URDF kinematics run from the base to the last joint's frame; compare in its own FK.
        T_e = np.stack([robot.fwdKin(qi) for qi in q.numpy()])
        res, ms = timed(lambda: robot.IK_batched(list(T_e)))
        errors = [np.abs(robot.fwdKin(s) - T).max() for r, T in zip(res, T_e, strict=True)
                  for s, ls in zip(r.Q, r.is_LS, strict=True) if not ls]
        rows.append({"arm": "ur5", "library": "eaik 1.2.2 (IK_batched)", "ms": round(ms, 2),
                     "solutions_per_pose": float(np.mean([sum(not ls for ls in r.is_LS) for r in res])),
                     "max_error": float(max(errors))})
    except ImportError:
        pass
    try:
        import ik_geo

        robot = ik_geo.Robot.ur5()
        poses = [(np.asarray(robot.forward_kinematics(list(qi))[0]), np.asarray(robot.forward_kinematics(list(qi))[1]))
                 for qi in q.numpy()]
        res, ms = timed(lambda: [robot.get_ik(R.tolist(), p.tolist()) for R, p in poses])
        errors = []
        for (R, p), sols in zip(poses, res, strict=True):
            for qs, is_ls in sols:
                if is_ls:
                    continue
                R2, p2 = robot.forward_kinematics(list(qs))
                errors.append(max(np.abs(np.asarray(R2) - R).max(), np.abs(np.asarray(p2) - p).max()))
        rows.append({"arm": "ur5", "library": "ik-geo 1.0.3 (per pose)", "ms": round(ms, 2),
                     "solutions_per_pose": float(np.mean([sum(not ls for _, ls in s) for s in res])),
                     "max_error": float(max(errors))})
    except ImportError:
        pass
    return rows


def panda_rows(n: int) -> list[dict]:
    arm = load_arm("panda", with_spheres=False)
    q = arm.home + 0.4 * torch.randn(n, 7, dtype=torch.float64)
    T_flange = arm.fk(q).matrix(arm.flange_frame)
    solver = arm.ik_solver
    sol, ms = timed(lambda: solver.solve(T_flange))
    err = (arm.fk(sol.q).matrix(arm.flange_frame) - T_flange[:, None]).abs().amax(dim=(-1, -2))[sol.exact]
    rows = [{"arm": "panda", "library": "armaware_ros (torch, batched)", "ms": round(ms, 2),
             "solutions_per_pose": solver.num_solutions, "max_error": float(err.max())}]
    try:
        import frankik

        T_ee = [frankik.fk(qi) for qi in q.numpy()]
        grid = solver.q7_grid.tolist()
        res, ms = timed(lambda: [[frankik.ik_full(T, None, q7) for q7 in grid] for T in T_ee])
        errors = np.array([np.abs(frankik.fk(s) - T).max() for T, per in zip(T_ee, res, strict=True)
                           for block in per for s in block if np.isfinite(s).all()])
        rows.append({"arm": "panda", "library": f"frankik 1.0.1 (ik_full, {len(grid)} q7 per pose)",
                     "ms": round(ms, 2), "solutions_per_pose": round(len(errors) / n, 2),
                     "max_error": float(errors.max()), "share_exact_1e-6": round(float((errors < 1e-6).mean()), 3)})
    except ImportError:
        pass
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--poses", type=int, default=1000)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "results" / "ik_libraries.json")
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    rows = ur5_rows(args.poses) + panda_rows(args.poses)
    for r in rows:
        print(r)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"command": "python bench/bench_ik_libraries.py " + " ".join(
        argv if argv is not None else sys.argv[1:]), "poses": args.poses, "rows": rows}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

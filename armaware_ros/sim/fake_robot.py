"""A simulated robot for tests and users without hardware: the RobotWorld stepped in time,
following joint trajectories and executing grasps (approach, close, lift) with MuJoCo physics.

Plain numpy / MuJoCo; the fake_hardware node wraps it in ROS.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import torch

from armaware_ros.sim.grasp_check import GraspCheck
from armaware_ros.sim.robot_world import HAND_PREFIX, RobotWorld

LIFT_HEIGHT_M = 0.10
PREGRASP_BACKOFF_M = 0.08  # the hand comes in along its palm normal over the last 8 cm
LIFT_SUCCESS_M = 0.05      # the object must rise at least this much with the hand
APPROACH_SPEED = 1.0       # rad/s along the largest joint motion of the approach
CLOSE_TIME_S = 0.6
HOLD_TIME_S = 0.5


@dataclass
class ExecutionResult:
    success: bool
    message: str
    lift_height: float     # m the object rose
    arm_collision: bool    # robot touched an obstacle or itself on the way (deeper than the tolerance)
    collided_with: list[str]


class FakeRobot:
    def __init__(self, world: RobotWorld, check: GraspCheck | None = None, collision_tolerance: float = 0.002):
        self.world = world
        self.check = check or GraspCheck()
        self.collision_tolerance = collision_tolerance
        self._trajectory: list[tuple[float, np.ndarray]] = []
        self._trajectory_start = 0.0
        self.reset()

    @property
    def arm(self):
        return self.world.arm

    @property
    def time(self) -> float:
        return float(self.world.data.time)

    def checked_arm_configuration(self, q_arm, what: str) -> np.ndarray:
        """q_arm as a float64 array; ValueError naming `what` unless it holds dof finite values
        within the joint limits (1e-6 rad of slack)."""
        q = np.asarray(q_arm, dtype=np.float64)
        if q.shape != (self.arm.dof,) or not np.all(np.isfinite(q)):
            raise ValueError(f"{what} needs {self.arm.dof} finite values, got {q.tolist()}")
        lower, upper = self.arm.lower.numpy(), self.arm.upper.numpy()
        outside = [n for n, v, lo, hi in zip(self.arm.joint_names, q, lower, upper, strict=True)
                   if not lo - 1e-6 <= v <= hi + 1e-6]
        if outside:
            raise ValueError(f"{what} is outside the joint limits of {', '.join(outside)}")
        return q

    def reset(self, q_arm: np.ndarray | None = None, what: str = "arm configuration") -> None:
        """Everything back to rest: the arm at q_arm (home if None; checked, see
        checked_arm_configuration), the hand open, no trajectory."""
        q = self.arm.home.numpy() if q_arm is None else self.checked_arm_configuration(q_arm, what)
        w = self.world
        mujoco.mj_resetData(w.model, w.data)
        w.data.qpos[w.arm_qpos] = q
        w.data.ctrl[w.arm_ctrl] = q
        open_pose = self.check.hand.config.open_pose
        w.data.qpos[w.hand_qpos] = open_pose
        w.data.ctrl[w.hand_ctrl] = open_pose
        self._trajectory = []
        mujoco.mj_forward(w.model, w.data)

    # ---- state ---------------------------------------------------------------------------
    def arm_positions(self) -> np.ndarray:
        return self.world.data.qpos[self.world.arm_qpos].copy()

    def hand_positions(self) -> np.ndarray:
        return self.world.data.qpos[self.world.hand_qpos].copy()

    def joint_state(self) -> tuple[list[str], np.ndarray, np.ndarray]:
        w = self.world
        names = list(self.arm.joint_names) + list(w.hand_joint_names)
        dofs = [w.model.jnt_dofadr[w.model.joint(n).id] for n in self.arm.joint_names]
        dofs += [w.model.jnt_dofadr[w.model.joint(f"{HAND_PREFIX}hand_{n}").id] for n in w.hand_joint_names]
        q = np.concatenate([self.arm_positions(), self.hand_positions()])
        return names, q, w.data.qvel[dofs].copy()

    def object_pose(self) -> np.ndarray | None:
        """4x4 pose of the object body (its table frame) in the base frame."""
        if self.world.object_qpos is None:
            return None
        q = self.world.data.qpos[self.world.object_qpos:self.world.object_qpos + 7]
        T = np.eye(4)
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, q[3:7])
        T[:3, :3], T[:3, 3] = R.reshape(3, 3), q[:3]
        return T

    def object_position(self) -> np.ndarray | None:
        if self.world.object_qpos is None:
            return None
        return self.world.data.qpos[self.world.object_qpos:self.world.object_qpos + 3].copy()

    # ---- motion ----------------------------------------------------------------------------
    def set_trajectory(self, points: list[tuple[float, np.ndarray]]) -> None:
        """Follow (time_from_now_s, q_arm) waypoints with linear interpolation from the current state."""
        if not points:
            self._trajectory = []
            return
        times = [t for t, _ in points]
        if any(b <= a for a, b in zip(times, times[1:], strict=False)) or times[0] < 0:
            raise ValueError("trajectory times must be non-negative and strictly increasing")
        for _, q in points:
            if np.shape(q) != (self.arm.dof,) or not np.all(np.isfinite(q)):
                raise ValueError(f"trajectory points need {self.arm.dof} finite arm positions")
        self._trajectory = [(0.0, self.arm_positions())] + [(float(t), np.asarray(q, float)) for t, q in points]
        self._trajectory_start = self.time

    def _trajectory_setpoint(self) -> np.ndarray | None:
        if not self._trajectory:
            return None
        t = self.time - self._trajectory_start
        times = np.array([p[0] for p in self._trajectory])
        if t >= times[-1]:
            q = self._trajectory[-1][1]
            self._trajectory = []
            return q
        k = int(np.searchsorted(times, t, side="right"))
        (t0, q0), (t1, q1) = self._trajectory[k - 1], self._trajectory[k]
        return q0 + (q1 - q0) * (t - t0) / (t1 - t0)

    def step(self, seconds: float, watch_collisions: bool = False) -> set[str]:
        """Advance the simulation; returns, when watched, the obstacles the robot touched and
        "itself (a / b)" for the pairs of its own bodies that it pushed into each other."""
        w = self.world
        touched: set[str] = set()
        for _ in range(max(1, int(round(seconds / w.model.opt.timestep)))):
            setpoint = self._trajectory_setpoint()
            if setpoint is not None:
                w.data.ctrl[w.arm_ctrl] = setpoint
            mujoco.mj_step(w.model, w.data)
            if watch_collisions:
                touched |= {c.other for c in w.contacts() if c.distance < -self.collision_tolerance}
                touched |= {f"itself ({a} / {b})" for a, b, dist in w.self_contacts()
                            if dist < -self.collision_tolerance}
        return touched

    def _move_arm(self, q_goal: np.ndarray, min_time: float = 0.5) -> set[str]:
        span = float(np.abs(q_goal - self.arm_positions()).max())
        duration = max(min_time, span / APPROACH_SPEED)
        self.set_trajectory([(duration, q_goal)])
        touched = self.step(duration + 0.3, watch_collisions=True)
        return touched

    def _move_hand(self, q_hand: np.ndarray, duration: float) -> None:
        w = self.world
        start = self.hand_positions()
        steps = max(1, int(round(duration / w.model.opt.timestep)))
        for i in range(steps):
            w.data.ctrl[w.hand_ctrl] = start + (q_hand - start) * (i + 1) / steps
            mujoco.mj_step(w.model, w.data)

    # ---- grasp execution --------------------------------------------------------------------
    def execute_grasp(self, q_arm: np.ndarray, hand_joints: np.ndarray) -> ExecutionResult:
        """Open to the pre-grasp shape, move along joint-space lines to the pre-grasp pose
        (PREGRASP_BACKOFF_M back along the palm normal) and on to q_arm, close to the squeeze
        target, lift the wrist LIFT_HEIGHT_M straight up (IK branches nearest to q_arm)."""
        q_arm = self.checked_arm_configuration(q_arm, "arm configuration")
        hand_joints = np.asarray(hand_joints, dtype=np.float64)
        if hand_joints.shape != (len(self.world.hand_joint_names),):
            raise ValueError(f"hand joints need {len(self.world.hand_joint_names)} values")
        start_object = self.object_position()
        self._move_hand(self.check.pregrasp(hand_joints), 0.3)
        q_pre = self._nearest_ik(q_arm, self._backed_off(q_arm))
        touched = self._move_arm(q_pre) if q_pre is not None else set()
        touched |= self._move_arm(q_arm)
        self._move_hand(self.check.squeeze_target(hand_joints), CLOSE_TIME_S)
        grasp_object = self.object_position()
        target = self.arm.wrist_pose(torch.tensor(q_arm, dtype=torch.float64))
        target[2, 3] += LIFT_HEIGHT_M
        lift = self._nearest_ik(q_arm, target)
        if lift is None:
            return ExecutionResult(False, "no IK solution for the lift pose", 0.0, bool(touched), sorted(touched))
        self._move_arm(lift, min_time=1.0)
        self.step(HOLD_TIME_S)
        end_object = self.object_position()
        if start_object is None:
            return ExecutionResult(False, "no object in the simulation", 0.0, bool(touched), sorted(touched))
        rise = float(end_object[2] - grasp_object[2])
        success = rise >= LIFT_SUCCESS_M and not touched
        if touched:
            message = f"arm touched {sorted(touched)} on the way"
        elif success:
            message = f"object lifted {rise * 100:.1f} cm"
        else:
            message = f"object not held: it rose {rise * 100:.1f} cm of {LIFT_HEIGHT_M * 100:.0f}"
        return ExecutionResult(success, message, rise, bool(touched), sorted(touched))

    def _backed_off(self, q_arm: np.ndarray) -> torch.Tensor:
        T = self.arm.wrist_pose(torch.tensor(q_arm, dtype=torch.float64)).clone()
        palm_normal = torch.tensor(self.check.hand.config.palm_normal, dtype=torch.float64)
        T[:3, 3] -= PREGRASP_BACKOFF_M * (T[:3, :3] @ palm_normal)
        return T

    def _nearest_ik(self, q_arm: np.ndarray, target: torch.Tensor) -> np.ndarray | None:
        """The valid IK solution of `target` closest to q_arm (largest joint difference), or None."""
        q = torch.tensor(q_arm, dtype=torch.float64)
        solutions = self.arm.ik(target.unsqueeze(0), q_ref=q.unsqueeze(0))
        cand, ok = solutions.q[0], solutions.valid[0]
        if not bool(ok.any()):
            return None
        dist = (cand - q).abs().max(dim=-1).values
        dist[~ok] = float("inf")
        return cand[int(dist.argmin())].numpy()

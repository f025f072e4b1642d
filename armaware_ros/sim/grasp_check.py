"""The grasp execution check: the single judge of grasp success in this project.

A grasp is a wrist pose (pose of the hand's base link in the table frame, [x, y, z, qx,
qy, qz, qw]) and target hand joints. The check (parameters in config/grasp_check.yaml):

1. Start: the object (100 g) rests on the table in its resting pose; the hand's base is
   placed kinematically at the wrist pose (a mocap body: it does not yield), its fingers
   opened from the target joints by `opening_margin` along each joint's closing direction.
   (`opening_margin` and `squeeze_offset` are per hand: config/hands/<hand>.yaml.)
2. Reject: if any hand geom penetrates the object or the table deeper than
   `penetration_tolerance` in this start configuration, the grasp fails ("penetration").
3. Close: the finger servos aim at target + `squeeze_offset` (along the closing
   direction) for `close_time`, object under gravity on the table.
4. Pull: the table is removed; from the post-closing state, a force of m*g pulls the
   object along each of +x, -x, +y, -y, +z, -z in turn (`pull_time` each, gravity off).
   If closing pushed the object more than `max_closing_displacement` from where it rested,
   the grasp fails ("knocked_away": the fingers did not close on the object where it was).
5. Success: in all six pulls the object stays within `max_translation` and
   `max_rotation_deg` of its post-closing pose relative to the hand (the hand's base is
   fixed, so relative to the table frame as well), sampled every pull_time / 5.

A simulation that diverges (MuJoCo's bad-qacc / qpos / qvel warnings, after which it
silently resets the state) fails the grasp ("unstable"). MuJoCo's warning texts, which it
prints to stderr and appends to MUJOCO_LOG.TXT in the working directory, go to this module's
logger at DEBUG during a check: they are counted in the verdict, and a benchmark printed
hundreds of them between its progress lines (and grew that file by hundreds of kB).

Deterministic: every check starts from mj_resetData and a fixed input, so the same input
gives the same verdict.
"""

from __future__ import annotations

import contextlib
import logging
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
import yaml

from armaware_ros.kinematics.config_paths import config_dir
from armaware_ros.sim.grasp_world import GraspWorld, WorldOptions
from armaware_ros.sim.hand_model import HandModel

log = logging.getLogger(__name__)

DEFAULT_CHECK_CONFIG = config_dir() / "grasp_check.yaml"
PULL_DIRECTIONS = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)


@dataclass
class GraspCheckConfig:
    world: WorldOptions = field(default_factory=WorldOptions)
    penetration_tolerance: float = 0.003
    close_time: float = 0.25
    pull_directions: int = 6
    pull_time: float = 0.25
    max_translation: float = 0.02
    max_rotation_deg: float = 15.0
    max_closing_displacement: float = 0.05

    @classmethod
    def load(cls, path: str | Path = DEFAULT_CHECK_CONFIG) -> GraspCheckConfig:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"grasp check config not found: {path}")
        raw = yaml.safe_load(path.read_text())
        world = WorldOptions(
            timestep=float(raw["timestep"]), integrator=str(raw["integrator"]),
            object_mass=float(raw["object_mass"]), friction=tuple(float(v) for v in raw["friction"]),
            condim=int(raw["condim"]), solref=tuple(float(v) for v in raw["solref"]),
            gravity=float(raw["gravity"]))
        cfg = cls(world=world, **{k: raw[k] for k in (
            "penetration_tolerance", "close_time", "pull_directions",
            "pull_time", "max_translation", "max_rotation_deg", "max_closing_displacement")})
        if cfg.pull_directions not in (1, 6):
            raise ValueError(f"pull_directions must be 6 (+-x, +-y, +-z) or 1 (lift, -z gravity), "
                             f"got {cfg.pull_directions}")
        return cfg


@dataclass
class CheckResult:
    success: bool
    # "success" | "penetration_object" | "penetration_table" | "knocked_away" | "slipped_<dir>" | "unstable"
    reason: str
    pregrasp_joints: np.ndarray
    target_joints: np.ndarray
    closed_joints: np.ndarray  # finger joints after closing (before the pulls)
    max_translation: float  # m, worst over the pulls
    max_rotation_deg: float
    penetration: float  # m, deepest start penetration (object or table)


_DIR_NAMES = ["+x", "-x", "+y", "-y", "+z", "-z"]


def _quat_angle_deg(q1: np.ndarray, q2: np.ndarray) -> float:
    dot = abs(float(np.dot(q1, q2)))
    return float(np.degrees(2.0 * np.arccos(min(1.0, dot))))


@contextlib.contextmanager
def mujoco_warnings_logged():
    """MuJoCo's warnings (a process-wide handler) to this module's logger at DEBUG, the previous
    handler restored after. MuJoCo still counts them in MjData.warning (GraspWorld.unstable)."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda text: log.debug("MuJoCo: %s", text))
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)


class GraspCheck:
    """Runs the check on a GraspWorld (one compiled object scene, reused)."""

    def __init__(self, hand: HandModel | None = None, config: GraspCheckConfig | None = None):
        self.hand = hand or HandModel()
        self.config = config or GraspCheckConfig.load()
        hc = self.hand.config
        self._close_dir = hc.closing_direction

    def make_world(self, object_parts: list[np.ndarray], visuals: bool = False) -> GraspWorld:
        return GraspWorld(self.hand, object_parts, self.config.world, visuals=visuals)

    def pregrasp(self, target_joints: np.ndarray) -> np.ndarray:
        hc = self.hand.config
        return np.clip(target_joints - hc.opening_margin * self._close_dir, hc.lower, hc.upper)

    def squeeze_target(self, target_joints: np.ndarray) -> np.ndarray:
        hc = self.hand.config
        return np.clip(target_joints + hc.squeeze_offset * self._close_dir, hc.lower, hc.upper)

    def check(self, world: GraspWorld, wrist_pose7, target_joints) -> CheckResult:
        with mujoco_warnings_logged():
            return self._check(world, wrist_pose7, target_joints)

    def _check(self, world: GraspWorld, wrist_pose7, target_joints) -> CheckResult:
        cfg = self.config
        hc = self.hand.config
        target = np.asarray(target_joints, dtype=np.float64)
        if target.shape != (hc.dof,):
            raise ValueError(f"hand joints must have {hc.dof} entries ({hc.name}), got shape {target.shape}")
        if not np.all(np.isfinite(target)):
            raise ValueError("hand joints contain NaN or inf")
        target = np.clip(target, hc.lower, hc.upper)
        pre = self.pregrasp(target)
        m, d = world.model, world.data
        world.reset(wrist_pose7, pre)
        pen_obj, pen_table = world.penetration()

        def result(success, reason, closed=None, dt=0.0, dr=0.0):
            return CheckResult(success, reason, pre, target, pre.copy() if closed is None else closed,
                               dt, dr, max(pen_obj, pen_table))

        if pen_table > cfg.penetration_tolerance:
            return result(False, "penetration_table")
        if pen_obj > cfg.penetration_tolerance:
            return result(False, "penetration_object")
        start_pos, _ = world.object_pose()
        ctrl = self.squeeze_target(target)
        d.ctrl[world.actuators] = ctrl
        gravity = cfg.world.gravity
        m.opt.gravity[:] = (0.0, 0.0, -gravity)
        n_close = int(round(cfg.close_time / m.opt.timestep))
        n_pull = int(round(cfg.pull_time / m.opt.timestep))
        mujoco.mj_step(m, d, n_close)
        if world.unstable():
            return result(False, "unstable")
        closed = d.qpos[world.finger_qpos].copy()
        p0, q0 = world.object_pose()
        if np.linalg.norm(p0 - start_pos) > cfg.max_closing_displacement:
            return result(False, "knocked_away", closed)
        # Pull phase: table off, gravity off, a force of m*g on the object's centre of mass.
        world.set_table(False)
        m.opt.gravity[:] = 0.0
        state_size = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_INTEGRATION)
        state = np.empty(state_size)
        mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
        weight = cfg.world.object_mass * gravity
        directions = PULL_DIRECTIONS if cfg.pull_directions == 6 else PULL_DIRECTIONS[5:]
        names = _DIR_NAMES if cfg.pull_directions == 6 else _DIR_NAMES[5:]
        worst_t, worst_r = 0.0, 0.0
        chunk = max(1, n_pull // 5)
        try:
            for direction, name in zip(directions, names, strict=True):
                mujoco.mj_setState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
                d.xfrc_applied[:] = 0.0
                d.xfrc_applied[world.object_body, :3] = weight * direction
                done = 0
                while done < n_pull:
                    steps = min(chunk, n_pull - done)
                    mujoco.mj_step(m, d, steps)
                    done += steps
                    if world.unstable():
                        return result(False, "unstable", closed, worst_t, worst_r)
                    t = float(np.linalg.norm(d.qpos[world.object_qpos:world.object_qpos + 3] - p0))
                    r = _quat_angle_deg(d.qpos[world.object_qpos + 3:world.object_qpos + 7], q0)
                    worst_t, worst_r = max(worst_t, t), max(worst_r, r)
                    if t > cfg.max_translation or r > cfg.max_rotation_deg:
                        return result(False, f"slipped_{name}", closed, worst_t, worst_r)
        finally:
            d.xfrc_applied[:] = 0.0
            world.set_table(True)
            m.opt.gravity[:] = (0.0, 0.0, -gravity)
        return result(True, "success", closed, worst_t, worst_r)

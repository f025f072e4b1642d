"""Candidate grasps for one object: approach along surface normals, then close the
fingers kinematically onto the surface.

A candidate is made in three steps:
1. Approach: a surface point p with outward normal n is sampled (not on the underside);
   the palm normal is aimed along -n, tilted by a little noise and leaned toward top-down
   by a random amount (the palm is about 10 cm square: side approaches low on an object
   hit the table), the hand is rotated about
   that approach axis by a uniform angle (redrawn while the fingers would point down more
   steeply than `min_finger_z`), and placed so that a point `standoff` in front of
   the palm centre (shifted along the finger axis) lies on p; if the open pre-shape
   penetrates the object, the hand backs off along the approach in `backoff_step`s; if it
   penetrates the table, another rotation is tried (up to `rotation_tries`).
2. Pre-shape: finger spread, thumb opposition and a small initial flexion are sampled.
3. Close: the closing joints of every finger grow in small steps (mj_kinematics +
   mj_collision only, no dynamics) until the finger touches the object or the table, or
   reaches its limit; the joints at first touch are the grasp's target joints.

Candidates whose pre-shape already penetrates, or whose closing leaves the thumb or fewer
than `min_fingers` fingers on the object, are discarded before the (expensive) grasp check.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh

from armaware_ros.sim.grasp_world import GraspWorld

_UP = np.array([0.0, 0.0, 1.0])
_X = np.array([1.0, 0.0, 0.0])


@dataclass
class SamplerOptions:
    standoff: tuple[float, float] = (0.0, 0.01)  # m, palm centre to surface point along the approach
    finger_shift: tuple[float, float] = (-0.01, 0.06)  # m, along the finger axis
    approach_noise: float = 0.25  # std of the tilt added to -n (unit vectors)
    close_step: float = 0.08  # rad
    min_normal_z: float = -0.3  # skip surface points whose normal points down more than this
    preshape_penetration: float = 0.001  # m
    down_bias: float = 1.0  # a uniform [0, down_bias] downward component is added to -n
    max_approach_z: float = 0.2  # approaches from below the object (pointing up) are skipped
    min_finger_z: float = -0.3  # lowest z-component of the finger axis drawn
    rotation_tries: int = 4  # rotations about the approach axis tried per surface point
    backoff_step: float = 0.005  # m, the hand backs off along the approach until clear
    backoff_steps: int = 10
    min_fingers: int = 2  # fingers (thumb included) touching the object after closing


@dataclass
class Candidate:
    wrist_pose: np.ndarray  # (7,) [x, y, z, qx, qy, qz, qw]
    target_joints: np.ndarray  # (dof,)
    approach: np.ndarray  # (3,) unit, from hand to object


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _rotation_to_quat_xyzw(R: np.ndarray) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=np.float64).ravel())
    return q[[1, 2, 3, 0]]


class GraspSampler:
    def __init__(self, world: GraspWorld, mesh: trimesh.Trimesh, options: SamplerOptions | None = None):
        self.world = world
        self.mesh = mesh
        self.options = options or SamplerOptions()
        cfg = world.hand.config
        self.palm_normal = cfg.palm_normal / np.linalg.norm(cfg.palm_normal)
        self.finger_axis = cfg.finger_axis / np.linalg.norm(cfg.finger_axis)
        self.palm_center = cfg.palm_center
        a_h, f_h = self.palm_normal, self.finger_axis
        if abs(a_h @ f_h) > 1e-6:
            raise ValueError("hand config: palm_normal and finger_axis must be perpendicular")
        self._hand_basis_t = np.column_stack([a_h, f_h, _cross(f_h, a_h)]).T  # inverse of an orthonormal basis
        self._fingers = {f: np.array([cfg.joints.index(n) for n in names]) for f, names in cfg.fingers.items()}

    def _surface_points(self, rng: np.random.Generator, count: int) -> tuple[np.ndarray, np.ndarray]:
        pts, faces = trimesh.sample.sample_surface(self.mesh, count * 3, seed=int(rng.integers(2**31)))
        normals = self.mesh.face_normals[faces]
        keep = (normals[:, 2] > self.options.min_normal_z) & (pts[:, 2] > 0.004)
        return pts[keep][:count], normals[keep][:count]

    def _approach(self, rng, normal) -> np.ndarray | None:
        approach = -normal + rng.normal(scale=self.options.approach_noise, size=3)
        approach[2] -= rng.uniform(0.0, self.options.down_bias)  # lean toward top-down: the palm is big
        approach /= np.linalg.norm(approach)
        return None if approach[2] > self.options.max_approach_z else approach

    def _wrist_pose(self, rng, point, approach) -> np.ndarray:
        o = self.options
        # Hand frame axes in the table frame: palm normal -> approach, finger axis -> random
        # unit vector perpendicular to it.
        helper = _UP if abs(approach[2]) < 0.9 else _X
        u = _cross(approach, helper)
        u /= np.sqrt(u @ u)
        v = _cross(approach, u)
        for _ in range(16):  # fingers pointing into the table never clear it: redraw those
            angle = rng.uniform(0, 2 * np.pi)
            finger = np.cos(angle) * u + np.sin(angle) * v
            if finger[2] >= o.min_finger_z:
                break
        # R maps hand-frame vectors to the table frame: R @ palm_normal = approach, R @ finger_axis = finger.
        R = np.column_stack([approach, finger, _cross(finger, approach)]) @ self._hand_basis_t
        standoff = rng.uniform(*o.standoff)
        shift = rng.uniform(*o.finger_shift)
        local = self.palm_center + standoff * self.palm_normal + shift * self.finger_axis
        position = point - R @ local
        return np.concatenate([position, _rotation_to_quat_xyzw(R)])

    def _preshape(self, rng) -> np.ndarray:
        cfg = self.world.hand.config
        q = cfg.open_pose.copy()
        closing = cfg.closing_direction > 0
        q[closing] = rng.uniform(0.0, 0.15, size=closing.sum())
        thumb = self._fingers.get("thumb")
        for finger, idx in self._fingers.items():
            if finger == "thumb":
                continue
            q[idx[0]] = rng.uniform(-0.25, 0.25)  # spread
        if thumb is not None:
            # beside the palm (it swings into opposition when closing)
            q[thumb[0]] = rng.uniform(cfg.lower[thumb[0]], cfg.lower[thumb[0]] + 0.3)
            q[thumb[1]] = rng.uniform(0.0, 1.0)  # twist
        return np.clip(q, cfg.lower, cfg.upper)

    def close(self, wrist_pose: np.ndarray, preshape: np.ndarray, approach: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray, dict[str, bool]] | None:
        """Back the hand off along -approach until the pre-shape is clear (if an approach is
        given), then close kinematically. Returns (wrist pose, joints, touched) or None if the
        pre-shape cannot be made clear."""
        w = self.world
        cfg = w.hand.config
        o = self.options
        wrist_pose = wrist_pose.copy()
        w.reset(wrist_pose, preshape, full=False)
        previous_table = np.inf
        for k in range(o.backoff_steps + 1):
            if k:
                w.move_hand(wrist_pose)
            pen_obj, pen_table = w.penetration()
            if max(pen_obj, pen_table) <= o.preshape_penetration:
                break
            # backing off along the approach must lift the hand off the table, or it is hopeless
            table_stuck = pen_table > o.preshape_penetration and pen_table >= previous_table - 1e-4
            if approach is None or table_stuck or k == o.backoff_steps:
                return None
            previous_table = pen_table
            wrist_pose[:3] -= o.backoff_step * approach
        q = preshape.copy()
        step = self.options.close_step * cfg.closing_direction
        active = {f: True for f in self._fingers}
        touched = {f: False for f in self._fingers}
        for _ in range(int(np.ceil(2.0 / self.options.close_step))):
            if not any(active.values()):
                break
            trial = q.copy()
            for f, idx in self._fingers.items():
                if active[f]:
                    trial[idx] = np.minimum(trial[idx] + step[idx], cfg.upper[idx])
            w.set_fingers(trial)
            on_object, on_table = w.finger_contacts()
            for f, idx in self._fingers.items():
                if not active[f]:
                    continue
                if on_object[f]:
                    active[f] = False
                    touched[f] = True
                    q[idx] = trial[idx]  # first touch: the squeeze will push further
                elif on_table[f]:
                    active[f] = False  # keep the last pose clear of the table
                elif np.array_equal(trial[idx], q[idx]):
                    active[f] = False  # at the joint limits
                else:
                    q[idx] = trial[idx]
        return wrist_pose, q, touched

    def sample(self, rng: np.random.Generator, count: int, max_tries: int | None = None) -> list[Candidate]:
        """Up to `count` candidates that touch the object with the thumb and another finger."""
        out: list[Candidate] = []
        max_tries = max_tries or count * 20
        tries = 0
        while len(out) < count and tries < max_tries:
            points, normals = self._surface_points(rng, 64)
            for p, n in zip(points, normals, strict=True):
                if len(out) >= count or tries >= max_tries:
                    break
                tries += 1
                approach = self._approach(rng, n)
                if approach is None:
                    continue
                for _ in range(self.options.rotation_tries):
                    pose = self._wrist_pose(rng, p, approach)
                    closed = self.close(pose, self._preshape(rng), approach)
                    if closed is not None:
                        break
                if closed is None:
                    continue
                pose, q, touched = closed
                if not touched.get("thumb", True) or sum(touched.values()) < self.options.min_fingers:
                    continue
                out.append(Candidate(pose, q, approach))
        return out

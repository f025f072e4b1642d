"""Fitting sampled hands to the observed cloud: back off until clear, close the fingers to first contact.

The grasp execution check rejects a hand that starts inside the object by more than 3 mm
and is very sensitive to the target joints (docs/model.md). The dataset's targets are
first-contact joints: synthesis backs the open hand off along the approach until it is
clear, then closes every finger until it first touches (armaware_ros.data.grasp_sampler).
The joint regressor sees only the cloud's global feature and cannot place fingers to the
millimetre. This step repeats synthesis' procedure for each sampled grasp, with the
observed cloud standing in for the object: the hand's exact collision primitives (URDF
boxes and spheres) are tested against the cloud points. It is arm-agnostic and needs no
training; points the camera did not see cannot stop a finger, so a finger that touches
nothing visible closes no further than the regressor's target.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from armaware_ros.compiled import CompiledFunction
from armaware_ros.kinematics.tree import KinematicTree
from armaware_ros.kinematics.urdf import load_urdf
from armaware_ros.sim.hand_model import HandConfig, load_hand_config


@dataclass
class CloudFitOptions:
    opening: float = 0.4  # rad: closing joints start this far open from the predicted targets
    close_step: float = 0.08  # rad per closing step, as synthesis (0.04, 0.06: the same GSR on validation)
    backoff_step: float = 0.005  # m along the approach
    backoff_steps: int = 10
    penetration_tolerance: float = 0.001  # m: deepest cloud point allowed inside the opened hand
    max_extra_closing: float = 0.2  # rad a finger touching nothing may close beyond the prediction
    support_from_cloud: bool = True  # the object stands on a plane below the lowest cloud point (z-up frame)
    support_margin: float = 0.01  # m the plane lies below the lowest point (a camera rarely sees the foot)
    chunk: int = 1024  # candidates per primitive test (the eager fallback holds (chunk, S, P) tensors)
    batched_closing_rows: int = 512  # up to this many hands x closing steps: every step tested in one call


@dataclass
class CloudFitResult:
    wrist_poses: torch.Tensor  # (B, 4, 4)
    joints: torch.Tensor  # (B, dof)
    backoff_m: torch.Tensor  # (B,) how far each hand moved back along its approach
    fitted: torch.Tensor  # (B,) bool: False where no backoff cleared the cloud (pose and joints kept)
    touching: torch.Tensor  # (B, fingers) bool: finger stopped on a cloud point


def primitive_depth(M, half, radius, px, py, pz):
    """M (B, S, 4, 3) cloud -> primitive frames, half (S, 3) box half extents (0 for a sphere),
    radius (S,) (0 for a box), points px, py, pz (P,) -> (B, S) max over points of the depth
    inside the primitive (negative outside). Elementwise, so torch.compile fuses it into one loop."""
    m = M.unsqueeze(-1)  # (B, S, 4, 3, 1)
    x = px * m[..., 0, 0, :] + py * m[..., 1, 0, :] + pz * m[..., 2, 0, :] + m[..., 3, 0, :]
    y = px * m[..., 0, 1, :] + py * m[..., 1, 1, :] + pz * m[..., 2, 1, :] + m[..., 3, 1, :]
    z = px * m[..., 0, 2, :] + py * m[..., 1, 2, :] + pz * m[..., 2, 2, :] + m[..., 3, 2, :]
    ex = x.abs() - half[:, 0, None]
    ey = y.abs() - half[:, 1, None]
    ez = z.abs() - half[:, 2, None]
    outside = (ex.clamp(min=0) ** 2 + ey.clamp(min=0) ** 2 + ez.clamp(min=0) ** 2).sqrt()
    inside = -torch.maximum(torch.maximum(ex, ey), ez)
    depth = torch.where(outside > 0, -outside, inside) + radius[:, None]
    return depth.amax(dim=-1)


def fit_depths(tree: KinematicTree, T, q, frame, R, t, half, radius, px, py, pz, support_z):
    """Hand base poses T (B, 4, 4) and joints q (B, dof) -> (B, S) twice: the depth of the
    deepest cloud point inside each collision primitive (primitive_depth) and how far each
    primitive reaches below the plane z = support_z (a 0-d tensor; -inf: no plane). One
    function so that torch.compile fuses the kinematics, the primitive frames and the test."""
    fk = tree.forward(q)
    Rf, pf = fk.R[:, frame], fk.p[:, frame]  # (B, S, 3, 3), (B, S, 3) in the hand frame
    Rs = T[:, None, :3, :3] @ Rf @ R  # primitive frames in the cloud frame
    ps = (T[:, None, :3, :3] @ (pf + (Rf @ t.unsqueeze(-1)).squeeze(-1)).unsqueeze(-1)).squeeze(-1) + T[:, None, :3, 3]
    M = torch.cat([Rs, -(ps.unsqueeze(-2) @ Rs)], dim=-2)  # (B, S, 4, 3): [p, 1] @ M = p in the primitive
    cloud = primitive_depth(M, half, radius, px, py, pz)
    reach_down = radius + (Rs[..., 2, :].abs() * half).sum(dim=-1)  # a sphere has half 0, a box radius 0
    return cloud, support_z - (ps[..., 2] - reach_down)


_compiled_depths = CompiledFunction(fit_depths, "the cloud fit")  # one compilation per process


def _backoff_stages(steps: int) -> list[list[int]]:
    """The backoffs 1..steps in stages of doubling length ([1], [2, 3], [4..7], [8..15], ...). A
    hand inside the cloud takes its first clear backoff; each stage tests the hands that no earlier
    stage cleared, at all of its backoffs at once. UR5 S1, 1000 candidates: 591 hands inside, 321
    clear at the first backoff and 187 at the second, so the stages test about 1300 hand poses in
    4 calls where all ten backoffs at once tested 5910 in one (60-75 ms of the fit's 160)."""
    stages, first, size = [], 1, 1
    while first <= steps:
        stages.append(list(range(first, min(steps, first + size - 1) + 1)))
        first, size = first + size, 2 * size
    return stages


class HandCloudFit:
    """Batched fit of (wrist pose, target joints) to a point cloud, for one hand."""

    def __init__(self, hand: str | HandConfig = "allegro_right", options: CloudFitOptions | None = None,
                 compile: bool = True):
        self.config = hand if isinstance(hand, HandConfig) else load_hand_config(hand)
        self.options = options or CloudFitOptions()
        urdf = load_urdf(self.config.urdf)
        self.tree = KinematicTree(urdf, self.config.base_link, urdf.subtree(self.config.base_link),
                                  self.config.joints)
        finger_names = list(self.config.fingers)
        joint_finger = {j: k for k, f in enumerate(finger_names) for j in self.config.fingers[f]}
        frames, R, t, half, radius, finger = [], [], [], [], [], []
        for link, shapes in urdf.collisions.items():
            if link not in self.tree.frame_names:
                continue
            owner, cursor = -1, link
            while (joint := urdf.parent_joint(cursor)) is not None and cursor != self.config.base_link:
                owner = joint_finger.get(joint.name, owner)
                cursor = joint.parent
            for s in shapes:
                if s.kind not in ("box", "sphere"):
                    raise ValueError(f"{self.config.urdf}: link '{link}' has a {s.kind} collision; "
                                     "the cloud fit supports boxes and spheres")
                frames.append(self.tree.frame_index(link))
                R.append(s.origin[:3, :3])
                t.append(s.origin[:3, 3])
                half.append(np.asarray(s.size) / 2 if s.kind == "box" else np.zeros(3))
                radius.append(s.size[0] if s.kind == "sphere" else 0.0)  # 0: a box (primitive_depth)
                finger.append(owner)
        self._frame = torch.tensor(frames)
        self._R = torch.tensor(np.stack(R))
        self._t = torch.tensor(np.stack(t))
        self._half = torch.tensor(np.stack(half))
        self._radius = torch.tensor(radius)
        finger_t = torch.tensor(finger)
        self.finger_names = finger_names
        self._shape_finger = torch.stack([finger_t == k for k in range(len(finger_names))])  # (F, S)
        self._joint_finger = torch.zeros(len(finger_names), self.config.dof, dtype=torch.bool)
        for j, name in enumerate(self.config.joints):
            if name in joint_finger:
                self._joint_finger[joint_finger[name], j] = True
        self._closing = torch.tensor(self.config.closing_direction)
        self._lower = torch.tensor(self.config.lower)
        self._upper = torch.tensor(self.config.upper)
        self._compile = compile
        self._palm_normal = torch.tensor(self.config.palm_normal / np.linalg.norm(self.config.palm_normal))

    def _depths(self, *args) -> tuple[torch.Tensor, torch.Tensor]:
        return (_compiled_depths if self._compile else fit_depths)(self.tree, *args)

    def depth(self, wrist_poses: torch.Tensor, joints: torch.Tensor, points: torch.Tensor,
              support_z: float | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, S) twice: for each collision primitive, how deep the deepest cloud point lies
        inside it (negative: the distance of the closest point outside), and how far it reaches
        below the support plane z = support_z (-inf without one)."""
        if wrist_poses.shape[0] == 1:
            # a batch of one would make torch.compile specialize and compile again (seconds)
            d, s = self.depth(wrist_poses.repeat(2, 1, 1), joints.repeat(2, 1), points, support_z)
            return d[:1], s[:1]
        cloud, support = [], []
        c = self.options.chunk
        for k in range(0, wrist_poses.shape[0], c):
            d, s = self._depth(wrist_poses[k:k + c], joints[k:k + c], points, support_z)
            cloud.append(d)
            support.append(s)
        return torch.cat(cloud), torch.cat(support)

    def _depth(self, T: torch.Tensor, q: torch.Tensor, points: torch.Tensor, support_z: float | None
               ) -> tuple[torch.Tensor, torch.Tensor]:
        # contiguous coordinate rows: strided ones keep the compiled loop from vectorizing (4x slower).
        # Fresh tensors, not views: dynamo guards on a view's base, whose size changes from call to
        # call (slices of the candidates), and recompiles for it.
        px, py, pz = (c.clone() for c in points.T)
        plane = torch.tensor(-torch.inf if support_z is None else support_z, dtype=T.dtype)
        return self._depths(T.clone(), q.clone(), self._frame, self._R.to(T), self._t.to(T),
                            self._half.to(T), self._radius.to(T), px, py, pz, plane)

    @torch.no_grad()
    def fit(self, wrist_poses: torch.Tensor, joints: torch.Tensor, points: torch.Tensor) -> CloudFitResult:
        """Fit B grasps (wrist poses (B, 4, 4) of the hand base, target joints (B, dof)) to
        points (P, 3), all in one frame."""
        o = self.options
        dtype = torch.float32  # millimetre tests: single precision is plenty and twice as fast
        T0, q0, pts = wrist_poses.to(dtype), joints.to(dtype), points.to(dtype)
        B = T0.shape[0]
        support_z = float(pts[:, 2].min()) - o.support_margin if o.support_from_cloud else None
        closing = self._closing.to(dtype)
        opened = torch.maximum(q0 - o.opening * closing, self._lower.to(dtype))
        approach = T0[:, :3, :3] @ self._palm_normal.to(dtype)
        depth, _ = self.depth(T0, opened, pts)
        fitted = depth.max(dim=-1).values <= o.penetration_tolerance
        steps_back = torch.zeros(B, dtype=torch.long)
        T = T0.clone()
        pending = torch.nonzero(~fitted).squeeze(1)
        for backoffs in _backoff_stages(o.backoff_steps):
            if len(pending) == 0:
                break
            found = self._back_off(T0, T, opened, approach, pending, backoffs, pts)
            cleared = found >= 0
            fitted[pending[cleared]] = True
            steps_back[pending[cleared]] = found[cleared]
            pending = pending[~cleared]
        # Close every finger in steps until one of its primitives reaches a cloud point; a finger
        # that would go below the support plane stops where it is.
        limit = torch.minimum(q0 + o.max_extra_closing * closing, self._upper.to(dtype))
        n_steps = int(np.ceil((o.opening + o.max_extra_closing) / o.close_step)) + 1
        rows = torch.nonzero(fitted).squeeze(1)
        if len(rows) * n_steps <= o.batched_closing_rows:
            q, touching = self._close_at_once(T, opened, limit, closing, rows, n_steps, pts, support_z)
        else:
            q, touching = self._close_stepwise(T, opened, limit, closing, fitted, n_steps, pts, support_z)
        q = torch.where(fitted[:, None], q, q0)
        backoff = torch.where(fitted, steps_back.to(dtype) * o.backoff_step, torch.zeros(B, dtype=dtype))
        return CloudFitResult(T.to(wrist_poses.dtype), q.to(joints.dtype), backoff, fitted, touching)

    def _back_off(self, T0, T, opened, approach, pending, backoffs, pts) -> torch.Tensor:
        """The hands `pending` (indices) at the backoffs `backoffs` (steps along -approach) in one
        batched test: each hand's first clear backoff among them (-1: none), its pose set in T."""
        o = self.options
        k = torch.as_tensor(backoffs, dtype=T0.dtype)
        Tk = T0[pending, None].repeat(1, len(k), 1, 1)
        Tk[..., :3, 3] -= (k[None, :, None] * o.backoff_step) * approach[pending, None]
        depth, _ = self.depth(Tk.reshape(-1, 4, 4), opened[pending].repeat_interleave(len(k), 0), pts)
        clear = depth.max(dim=-1).values.reshape(len(pending), len(k)) <= o.penetration_tolerance
        hit = clear.any(dim=1)
        first = clear.to(torch.int8).argmax(dim=1)
        T[pending[hit]] = Tk[torch.nonzero(hit).squeeze(1), first[hit]]
        return torch.where(hit, torch.as_tensor(backoffs)[first], -1)

    def _close_stepwise(self, T, opened, limit, closing, fitted, n_steps, pts, support_z):
        """The closing loop one step at a time, testing only the hands with a finger still moving."""
        o, dtype = self.options, opened.dtype
        q = opened.clone()
        joint_finger = self._joint_finger.to(dtype)
        active = fitted[:, None].repeat(1, len(self.finger_names))
        touching = torch.zeros_like(active)
        for _ in range(n_steps):
            rows = torch.nonzero(active.any(dim=1)).squeeze(1)
            if len(rows) == 0:
                break
            act, qr = active[rows], q[rows]
            moving = (act.to(dtype) @ joint_finger) > 0  # (R, dof)
            trial = torch.where(moving, torch.minimum(qr + o.close_step * closing, limit[rows]), qr)
            d, below = self.depth(T[rows], trial, pts, support_z)  # (R, S)
            finger_hit = ((d[:, None, :] > 0) & self._shape_finger[None]).any(dim=-1)  # (R, F)
            finger_table = ((below[:, None, :] > 0) & self._shape_finger[None]).any(dim=-1)
            hit = act & finger_hit
            on_table = act & finger_table & ~finger_hit
            stalled = act & ~finger_hit & ((trial - qr).abs() @ joint_finger.T < 1e-7)
            touching[rows] |= hit
            advance = moving & ~((on_table.to(dtype) @ joint_finger) > 0)
            q[rows] = torch.where(advance, trial, qr)
            active[rows] = act & ~(hit | stalled | on_table)
        return q, touching

    def _close_at_once(self, T, opened, limit, closing, rows, n_steps, pts, support_z):
        """The same result as _close_stepwise from one primitive test of every step of every hand.

        A finger's primitives move with its own joints only, so the depth of its primitives at
        step k is the same whatever the other fingers did: every step's joints (accumulated as
        the loop does, so the same floating-point values) are tested at once, and each finger
        stops at its first hit, support contact or stall. One call instead of up to n_steps:
        for tens of candidates each call's fixed cost outweighs the extra rows."""
        o, dtype = self.options, opened.dtype
        F_, B = len(self.finger_names), opened.shape[0]
        q = opened.clone()
        touching = torch.zeros(B, F_, dtype=torch.bool)
        if len(rows) == 0:
            return q, touching
        steps = [opened[rows]]
        for _ in range(n_steps):
            steps.append(torch.minimum(steps[-1] + o.close_step * closing, limit[rows]))
        Q = torch.stack(steps, dim=1)  # (R, n + 1, dof): Q[:, k] after k steps
        R_, dof = len(rows), Q.shape[-1]
        d, below = self.depth(T[rows].repeat_interleave(n_steps, 0), Q[:, 1:].reshape(-1, dof), pts, support_z)
        d, below = d.view(R_, n_steps, -1), below.view(R_, n_steps, -1)
        finger_hit = ((d[:, :, None, :] > 0) & self._shape_finger).any(dim=-1)  # (R, n, F)
        finger_table = ((below[:, :, None, :] > 0) & self._shape_finger).any(dim=-1)
        joint_finger = self._joint_finger.to(dtype)
        stalled = ~finger_hit & ((Q[:, 1:] - Q[:, :-1]).abs() @ joint_finger.T < 1e-7)
        on_table = finger_table & ~finger_hit
        stop = finger_hit | on_table | stalled
        stopped = stop.any(dim=1)  # (R, F)
        first = stop.to(torch.int8).argmax(dim=1)  # first stopping step - 1

        def at_first(m: torch.Tensor) -> torch.Tensor:  # (R, n, F) -> (R, F) at each finger's stopping step
            return m.gather(1, first[:, None, :]).squeeze(1)

        # steps taken: through the stopping step, except one that stops on the support
        taken = torch.where(stopped, first + 1 - at_first(on_table).long(), torch.full_like(first, n_steps))
        touching[rows] = stopped & at_first(finger_hit)
        owner = self._joint_finger.to(torch.long).argmax(dim=0)  # finger of each joint
        in_finger = self._joint_finger.any(dim=0)
        k = torch.where(in_finger, taken[:, owner], 0)  # (R, dof): steps taken by each joint's finger
        q[rows] = Q.gather(1, k[:, None, :]).squeeze(1)
        return q, touching

"""Closed-form IK of the Franka Emika Panda with q7 as the redundancy parameter.

Structure of He & Liu (2021, "Analytical inverse kinematics for Franka Emika Panda - a
geometrical solver for 7-DOF manipulators with unconventional design"), derived here
from the URDF joint origins: with q7 fixed, frame 6 is known, its origin W is the wrist
point and the shoulder point S (joints 1-3 intersect there) is fixed, so
  q4 follows from |W - S| (two roots: the elbow branch; the Panda's q4 limits leave
     both roots feasible only with the arm nearly stretched),
  q6 from the height of S above the plane of joint 5 (two roots: the wrist branch),
  q5 from the direction of S in frame 5,
  q1, q2, q3 from the ZYZ decomposition of frame 3 (two roots: the shoulder branch).
Each q7 sample contributes the configured (shoulder, wrist, elbow) branches in a fixed order.
Arguments of arccos are clamped, so out-of-reach poses give the nearest boundary
configuration per branch (flagged `exact = False`) instead of NaN.
"""

from __future__ import annotations

import torch

from armaware_ros.kinematics.ik_solutions import IkSolutions, fit_into_limits, within_limits, wrap_to_pi

_TOL = 1e-9


def _rz(angle: torch.Tensor) -> torch.Tensor:
    c, s = torch.cos(angle), torch.sin(angle)
    z, o = torch.zeros_like(c), torch.ones_like(c)
    return torch.stack([torch.stack([c, -s, z], -1), torch.stack([s, c, z], -1), torch.stack([z, z, o], -1)], -2)


def _solve_cos_sin(A: torch.Tensor, B: torch.Tensor, C: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Roots of A cos t + B sin t = C: (2, ...) angles (+, -) and whether they are exact."""
    r = torch.hypot(A, B).clamp_min(1e-12)
    ratio = C / r
    ok = ratio.abs() <= 1.0 + _TOL
    base, half = torch.atan2(B, A), torch.acos(ratio.clamp(-1.0, 1.0))
    return torch.stack([base + half, base - half]), ok


class PandaAnalyticIk:
    def __init__(self, arm, ik: dict):
        self.lower, self.upper = arm.lower, arm.upper
        tree = arm.tree
        if tree.dof != 7:
            raise ValueError(f"panda_analytic needs a 7-joint arm, '{arm.name}' has {tree.dof}")
        self.q7_samples = int(ik.get("q7_samples", 5))
        default = [[s, w, e] for e in (0, 1) for w in (0, 1) for s in (0, 1)]
        self.branches = [tuple(b) for b in ik.get("branches", default)]
        self.num_solutions = int(ik.get("num_solutions", self.q7_samples * len(self.branches)))
        if self.num_solutions != self.q7_samples * len(self.branches):
            raise ValueError(f"{arm.config_file}: num_solutions ({self.num_solutions}) must equal q7_samples "
                             f"({self.q7_samples}) x branches ({len(self.branches)})")
        if any(len(b) != 3 or any(v not in (0, 1) for v in b) for b in self.branches):
            raise ValueError(f"{arm.config_file}: branches must be [shoulder, wrist, elbow] triples of 0 / 1")
        lo, hi = float(self.lower[6]), float(self.upper[6])
        self.q7_grid = torch.tensor([lo + (k + 0.5) * (hi - lo) / self.q7_samples for k in range(self.q7_samples)],
                                    dtype=torch.float64)
        # Joint origins O_i (parent link -> joint frame) of joints 1..7 and the flange offset.
        frames = [tree.joint_frame[i] for i in range(7)]
        self.O_R = torch.stack([tree._origin_R[f] for f in frames])
        self.O_t = torch.stack([tree._origin_t[f] for f in frames])
        T_f = torch.eye(4, dtype=torch.float64)
        for f in range(frames[6] + 1, arm.flange_frame + 1):
            step = torch.eye(4, dtype=torch.float64)
            step[:3, :3], step[:3, 3] = tree._origin_R[f], tree._origin_t[f]
            T_f = T_f @ step
        self.link7_to_flange = T_f
        self._flange_to_link7 = torch.linalg.inv(T_f)
        # Fixed points: shoulder S (frame-2 origin, in the base frame), S in frame 3 (independent of
        # q3 since it lies on the joint-3 axis) and in the joint-4 frame before its rotation (u),
        # and the wrist point W in frame 4 (w4).
        self.S = self.O_t[0] + self.O_t[1]
        s3 = -self.O_R[2].T @ self.O_t[2]
        self.u = self.O_R[3].T @ (s3 - self.O_t[3])
        self.w4 = self.O_t[4].clone()

    def solve(self, T_flange: torch.Tensor, q_ref: torch.Tensor | None = None, warm_start=None,
              compiled: bool = False) -> IkSolutions:
        """Flange poses (B, 4, 4) -> q7_samples x branches solutions; warm_start is ignored (closed
        form), and so is compiled (compiling it saved 3 of 15 ms for 54 s of compilation)."""
        q7 = self.q7_grid.to(T_flange.dtype).expand(T_flange.shape[0], self.q7_samples)
        return self.solve_with_q7(T_flange, q7)

    def solve_with_q7(self, T_flange: torch.Tensor, q7: torch.Tensor) -> IkSolutions:
        """T_flange (B, 4, 4), q7 (B, K7) -> K7 x len(branches) solutions per pose."""
        dtype = T_flange.dtype
        B = T_flange.shape[0]
        O_R, O_t = self.O_R.to(dtype), self.O_t.to(dtype)
        T7 = T_flange @ self._flange_to_link7.to(dtype)
        # Frame 6 for each q7: T6 = T7 Rz(-q7) O7^-1.
        R6 = T7[:, None, :3, :3] @ _rz(-q7) @ O_R[6].T
        W = T7[:, None, :3, 3] - R6 @ O_t[6]  # (B, K7, 3)

        S, u, w4 = self.S.to(dtype), self.u.to(dtype), self.w4.to(dtype)
        L2 = ((W - S) ** 2).sum(-1)
        A4 = w4[0] * u[0] + w4[1] * u[1]
        B4 = w4[0] * u[1] - w4[1] * u[0]
        C4 = 0.5 * (w4 @ w4 + u @ u - L2) - w4[2] * u[2]
        q4_roots, ok4 = _solve_cos_sin(A4.expand_as(C4), B4.expand_as(C4), C4)
        q4_roots = fit_into_limits(wrap_to_pi(q4_roots), self.lower[3:4], self.upper[3:4])

        s6 = ((S - W).unsqueeze(-2) @ R6).squeeze(-2)  # S in frame 6: R6^T (S - W)
        r = O_R[5][2]  # third row of O6: z5 component of O6 Rz(q6) s6
        A6 = r[0] * s6[..., 0] + r[1] * s6[..., 1]
        B6 = r[1] * s6[..., 0] - r[0] * s6[..., 1]
        per_elbow = {}
        for elbow in sorted({b[2] for b in self.branches}):
            q4 = q4_roots[elbow]
            # S in frame 4, then in frame 5 before the q5 rotation: v = O5^T (s4 - t5).
            s4 = (_rz(-q4) @ u.unsqueeze(-1)).squeeze(-1)
            v = ((s4 - O_t[4]).unsqueeze(-2) @ O_R[4]).squeeze(-2)
            q6_roots, ok6 = _solve_cos_sin(A6, B6, v[..., 2] - r[2] * s6[..., 2])
            per_elbow[elbow] = (q4, v, q6_roots, ok4 & ok6)

        out_q, out_ok = [], []
        for shoulder, wrist, elbow in self.branches:
            q4, v, q6_roots, ok = per_elbow[elbow]
            q6 = q6_roots[wrist]
            x5 = (O_R[5] @ (_rz(q6) @ s6.unsqueeze(-1))).squeeze(-1)
            q5 = torch.atan2(v[..., 1], v[..., 0]) - torch.atan2(x5[..., 1], x5[..., 0])
            R5 = R6 @ _rz(-q6) @ O_R[5].T
            R4 = R5 @ _rz(-q5) @ O_R[4].T
            R3 = R4 @ _rz(-q4) @ O_R[3].T
            # R3 = Rz(q1) Ry(q2) Rz(q3) for the Panda's joint-2/3 origins (x-rotations by -/+ pi/2).
            sin2 = torch.hypot(R3[..., 0, 2], R3[..., 1, 2])
            sign = 1.0 if shoulder == 0 else -1.0
            q2 = torch.atan2(sign * sin2, R3[..., 2, 2])
            q1 = torch.atan2(sign * R3[..., 1, 2], sign * R3[..., 0, 2])
            q3 = torch.atan2(sign * R3[..., 2, 1], -sign * R3[..., 2, 0])
            out_q.append(torch.stack([q1, q2, q3, q4, q5, q6, q7], dim=-1))
            out_ok.append(ok)
        # (B, K7, n_branches, 7) -> (B, K7 * n_branches, 7): q7-major, branches in config order.
        q = torch.stack(out_q, dim=2).reshape(B, -1, 7)
        exact = torch.stack(out_ok, dim=2).reshape(B, -1)
        q = fit_into_limits(wrap_to_pi(q), self.lower, self.upper)
        return IkSolutions(q=q, exact=exact, within_limits=within_limits(q, self.lower, self.upper))

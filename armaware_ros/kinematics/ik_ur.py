"""Closed-form IK of Universal Robots 6R arms (UR3/UR5/UR10 geometry), all 8 branches.

Standard decomposition of the UR kinematics (shoulder offset d4, spherical-free wrist):
q1 from the wrist-centre direction, q5 from the tool axis, q6 from the tool orientation,
then q2, q3, q4 from a planar 2R problem. Branch k = 4*shoulder + 2*wrist + elbow with
each bit selecting the '+' (0) or '-' (1) root, so a branch keeps its index from one
call to the next and varies continuously with the pose away from singularities.

Out-of-reach poses: every arccos argument is clamped to [-1, 1], which yields the
closest configuration on each branch's boundary (arm stretched or folded) rather than
NaN; those entries are flagged `exact = False`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from armaware_ros.compiled import CompiledFunction
from armaware_ros.kinematics.ik_solutions import IkSolutions, wrap_to_pi

NUM_BRANCHES = 8
_REACH_TOL = 1e-9


@dataclass(frozen=True)
class UrDhParameters:
    d1: float
    a2: float
    a3: float
    d4: float
    d5: float
    d6: float


def _acos_with_flag(x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    ok = x.abs() <= 1.0 + _REACH_TOL
    return torch.acos(x.clamp(-1.0, 1.0)), ok


def solve_ur(T: torch.Tensor, dh: UrDhParameters) -> tuple[torch.Tensor, torch.Tensor]:
    """T (B, 4, 4): tool pose in the DH base frame -> q (B, 8, 6), exact (B, 8)."""
    B = T.shape[0]
    n, o, a, p = T[:, :3, 0], T[:, :3, 1], T[:, :3, 2], T[:, :3, 3]

    # q1: the wrist centre p05 must lie at distance d4 from the plane of joints 2-4.
    p05 = p - dh.d6 * a
    radius = torch.hypot(p05[:, 0], p05[:, 1])
    phi, ok1 = _acos_with_flag(dh.d4 / radius.clamp_min(1e-12))
    psi = torch.atan2(p05[:, 1], p05[:, 0]) + 0.5 * math.pi
    q1 = torch.stack([psi + phi, psi - phi], dim=1)  # (B, 2)
    s1, c1 = torch.sin(q1), torch.cos(q1)

    # q5 from the tool position along the joint-1 normal.
    c5 = (p[:, 0, None] * s1 - p[:, 1, None] * c1 - dh.d4) / dh.d6
    acos5, ok5 = _acos_with_flag(c5)
    q5 = torch.stack([acos5, -acos5], dim=2)  # (B, 2, 2)
    s5, c5 = torch.sin(q5), torch.cos(q5)

    # q6 from the tool x/y axes; at s5 = 0 the wrist is singular and any q6 is valid.
    sign5 = torch.where(s5 >= 0, 1.0, -1.0).to(T.dtype)
    s1e, c1e = s1[:, :, None], c1[:, :, None]

    def comp(v: torch.Tensor, i: int) -> torch.Tensor:
        return v[:, i, None, None]

    q6 = torch.atan2(
        -sign5 * (comp(o, 0) * s1e - comp(o, 1) * c1e),
        sign5 * (comp(n, 0) * s1e - comp(n, 1) * c1e),
    )
    s6, c6 = torch.sin(q6), torch.cos(q6)

    # Planar 2R problem for q2, q3 in the plane of joints 2-4.
    nc = comp(n, 0) * c1e + comp(n, 1) * s1e
    oc = comp(o, 0) * c1e + comp(o, 1) * s1e
    ac = comp(a, 0) * c1e + comp(a, 1) * s1e
    pc = comp(p, 0) * c1e + comp(p, 1) * s1e
    x04x = -s5 * ac - c5 * (s6 * oc - c6 * nc)
    x04y = c5 * (comp(n, 2) * c6 - comp(o, 2) * s6) - comp(a, 2) * s5
    p13x = dh.d5 * (s6 * nc + c6 * oc) - dh.d6 * ac + pc
    p13y = comp(p, 2) - dh.d1 - dh.d6 * comp(a, 2) + dh.d5 * (comp(o, 2) * c6 + comp(n, 2) * s6)
    c3 = (p13x**2 + p13y**2 - dh.a2 * dh.a2 - dh.a3 * dh.a3) / (2.0 * dh.a2 * dh.a3)
    acos3, ok3 = _acos_with_flag(c3)
    q3 = torch.stack([acos3, -acos3], dim=3)  # (B, 2, 2, 2)
    s3, c3 = torch.sin(q3), torch.cos(q3)
    A = dh.a2 + dh.a3 * c3
    Bc = dh.a3 * s3
    p13x, p13y = p13x[..., None], p13y[..., None]
    q2 = torch.atan2(A * p13y - Bc * p13x, A * p13x + Bc * p13y)
    s23, c23 = torch.sin(q2 + q3), torch.cos(q2 + q3)
    x04x, x04y = x04x[..., None], x04y[..., None]
    q4 = torch.atan2(c23 * x04y - s23 * x04x, x04x * c23 + x04y * s23)

    shape = (B, 2, 2, 2)
    q = torch.stack(
        [
            q1[:, :, None, None].expand(shape),
            q2,
            q3,
            q4,
            q5[..., None].expand(shape),
            q6[..., None].expand(shape),
        ],
        dim=-1,
    )
    exact = (ok1[:, None, None, None] & ok5[:, :, None, None] & ok3[..., None]).expand(shape)
    return wrap_to_pi(q.reshape(B, NUM_BRANCHES, 6)), exact.reshape(B, NUM_BRANCHES)


class UrAnalyticIk:
    """Q(x) for a UR arm: flange poses in the URDF base frame -> 8 branches."""

    num_solutions = NUM_BRANCHES

    def __init__(self, dh: UrDhParameters, urdf_base_from_dh_base: torch.Tensor, lower, upper):
        self.dh = dh
        self._dh_from_urdf = torch.linalg.inv(urdf_base_from_dh_base.to(torch.float64))
        self.lower, self.upper = lower, upper
        self._compiled_solve = CompiledFunction(solve_ur, "the UR closed-form IK")

    def solve(self, T_flange: torch.Tensor, q_ref: torch.Tensor | None = None, warm_start=None,
              compiled: bool = False) -> IkSolutions:
        """Flange poses (B, 4, 4) -> 8 branches; warm_start is ignored (closed form). compiled:
        solve_ur through torch.compile (1000 poses 4.5 -> 2.9 ms; the same branches, angles
        to float rounding; compiles on first use)."""
        from armaware_ros.kinematics.ik_solutions import shift_toward, within_limits

        T_dh = self._dh_from_urdf.to(T_flange) @ T_flange
        q, exact = (self._compiled_solve if compiled else solve_ur)(T_dh, self.dh)
        if q_ref is not None:
            q = shift_toward(q, q_ref[:, None, :].to(q), self.lower, self.upper)
        return IkSolutions(q=q, exact=exact, within_limits=within_limits(q, self.lower, self.upper))

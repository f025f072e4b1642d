"""Numeric IK for any arm given only its URDF: damped least squares from several seeds.

K seeds per pose in a fixed order: the reference configuration (when given) and then
K - 1 (or K) fixed scrambled-Sobol points inside the joint limits, so seed k means the
same thing from one call to the next. Passing the previous solution set as `warm_start`
(e.g. from the last denoising step) replaces the seeds, which is what makes a few
iterations enough during guidance.

Update per iteration, batched over poses x seeds:
    e  = [p_x - p(q), log(R_x R(q)^T)]       (twist convention of geometry.twist)
    dq = J^T (J J^T + lambda^2 I)^-1 e,  q <- clamp(q + dq, limits)
"""

from __future__ import annotations

import torch
from pytorch_kinematics import transforms as pkt

from armaware_ros.kinematics.ik_solutions import IkSolutions, within_limits


class DampedLeastSquaresIk:
    def __init__(self, arm, ik: dict):
        self.arm = arm
        self.num_solutions = int(ik.get("num_solutions", 8))
        self.iterations = int(ik.get("iterations", 40))
        self.warm_iterations = int(ik.get("warm_iterations", 6))
        self.damping = float(ik.get("damping", 0.01))
        self.tolerance = float(ik.get("tolerance", 1e-6))
        if self.num_solutions < 1 or self.iterations < 1:
            raise ValueError(f"{arm.config_file}: dls needs num_solutions >= 1 and iterations >= 1")
        lo = arm.lower.clamp(min=-3.14159)
        hi = arm.upper.clamp(max=3.14159)
        sobol = torch.quasirandom.SobolEngine(arm.dof, scramble=True, seed=0).draw(self.num_solutions)
        self.seeds = lo + (hi - lo) * sobol.to(torch.float64)  # (K, dof)

    def _flange_and_jacobian(self, q: torch.Tensor):
        tree = self.arm.tree
        fk = tree.forward(q)
        f = self.arm.flange_frame
        return fk.R[..., f, :, :], fk.p[..., f, :], tree.point_jacobian(fk, f, fk.p[..., f, :])

    def solve(self, T_flange: torch.Tensor, q_ref: torch.Tensor | None = None,
              warm_start: IkSolutions | None = None, compiled: bool = False) -> IkSolutions:
        B, dtype = T_flange.shape[0], T_flange.dtype
        K, n = self.num_solutions, self.arm.dof
        if warm_start is not None:
            if warm_start.q.shape != (B, K, n):
                got = tuple(warm_start.q.shape)
                raise ValueError(f"warm_start must hold ({B}, {K}, {n}) configurations, got {got}")
            q, iterations = warm_start.q.to(dtype).clone(), self.warm_iterations
        else:
            q = self.seeds.to(dtype).expand(B, K, n).clone()
            if q_ref is not None:
                q[:, 0] = q_ref.to(dtype)
            iterations = self.iterations
        lower, upper = self.arm.lower.to(dtype), self.arm.upper.to(dtype)
        target_R, target_p = T_flange[:, None, :3, :3], T_flange[:, None, :3, 3]
        eye = torch.eye(6, dtype=dtype)
        for _ in range(iterations):
            R, p, J = self._flange_and_jacobian(q)
            e = torch.cat([target_p - p, pkt.matrix_to_axis_angle(target_R @ R.transpose(-1, -2))], dim=-1)
            JJt = J @ J.transpose(-1, -2) + self.damping**2 * eye
            dq = (J.transpose(-1, -2) @ torch.linalg.solve(JJt, e.unsqueeze(-1))).squeeze(-1)
            q = torch.maximum(torch.minimum(q + dq, upper), lower)
        R, p, _ = self._flange_and_jacobian(q)
        pos_err = (target_p - p).norm(dim=-1)
        rot_err = pkt.matrix_to_axis_angle(target_R @ R.transpose(-1, -2)).norm(dim=-1)
        exact = (pos_err < self.tolerance) & (rot_err < self.tolerance)
        return IkSolutions(q=q, exact=exact, within_limits=within_limits(q, lower, upper))

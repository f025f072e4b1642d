"""Value g(x) = min over the IK set of f(x, q), the optimal q*, and the closed-form gradient.

    f(x, q) = lambda_c [alpha f_reach + (1 - alpha) f_colli] + lambda_s f_joint
    q*      = argmin_{q in Q(x)} f(x, q)      (over the configurations inside the joint
              limits when a pose has any, else over all of Q(x))
    grad g  = df/dx + (J_l^+)^T df/dq,   J_l^+ = (J^T J + lambda_q^2 I)^-1 J^T

Everything is batched over B poses and K IK solutions. The gradient is a twist covector
in the convention of armaware_ros.geometry.twist (v = wrist-origin velocity, w = angular
velocity, both in the arm base frame); `ConstraintResult.pose_vector_gradient` converts
it to the 9-D pose vector of armaware_ros.geometry.pose_vector.
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from dataclasses import dataclass

import torch

from armaware_ros.compiled import CompiledFunction
from armaware_ros.constraints import costs
from armaware_ros.constraints.clearance import GroupedClearance
from armaware_ros.constraints.fused_clearance import FusedClearance, capped, sphere_clearance
from armaware_ros.constraints.robot_spheres import RobotSpheres
from armaware_ros.geometry.twist import twist_gradient_to_pose_vector
from armaware_ros.kinematics.arm import ArmModel
from armaware_ros.kinematics.ik_solutions import IkSolutions
from armaware_ros.kinematics.pose_checks import check_joints, check_poses
from armaware_ros.kinematics.tree import FkResult
from armaware_ros.scene.scene import Scene


@dataclass
class ConstraintWeights:
    alpha: float = 0.5  # reach vs collision inside the hard-constraint term
    kappa: float = 50.0  # softplus sharpness (1/m)
    lambda_s: float = 0.1  # joint-proximity weight
    lambda_q: float = 0.01  # damping of the pseudo-inverse
    w_rot: float = 0.01  # m^2 per unit (1 - cos theta): 0.1 m of position ~ 1 rad of rotation
    clearance_cap: float | None = None  # clearances above it count as the cap; None: 10 / kappa

    @property
    def cap(self) -> float:
        return 10.0 / self.kappa if self.clearance_cap is None else self.clearance_cap

    def __post_init__(self):
        if not 0.0 <= self.alpha <= 1.0:
            raise ValueError(f"alpha must lie in [0, 1], got {self.alpha}")
        for name in ("kappa", "lambda_q", "w_rot"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.lambda_s < 0:
            raise ValueError(f"lambda_s must be >= 0, got {self.lambda_s}")


@dataclass
class ConstraintResult:
    x: torch.Tensor  # (B, 4, 4) wrist poses
    solutions: IkSolutions  # Q(x): q (B, K, dof)
    f: torch.Tensor  # (B, K)
    f_reach: torch.Tensor  # (B, K)
    f_colli: torch.Tensor  # (B, K)
    f_joint: torch.Tensor  # (B, K)
    clearance: torch.Tensor  # (B, K) d: smallest sphere SDF value (m, negative = penetration), capped;
    #                          +inf for branches pruned because they cannot be q* (see `evaluated`)
    best: torch.Tensor  # (B,) index of q* in the solution set
    q_star: torch.Tensor  # (B, dof)
    g: torch.Tensor  # (B,) f(x, q*)
    f_c: torch.Tensor  # (B,) alpha f_reach + (1 - alpha) f_colli at q*, for the lambda_c update
    position_error: torch.Tensor  # (B,) |p_fk(q*) - p_x| (m)
    rotation_error: torch.Tensor  # (B,) angle of R_fk(q*) R_x^T (rad)
    evaluated: torch.Tensor | None = None  # (B, K) clearance computed; else f is a lower bound
    closest_sphere: torch.Tensor | None = None  # (B,) index into RobotSpheres of the sphere giving d at q*
    grad_twist: torch.Tensor | None = None  # (B, 6) grad g as a twist covector

    def pose_vector_gradient(self, v: torch.Tensor) -> torch.Tensor:
        """grad g w.r.t. the 9-D pose vector v (B, 9) of the same poses."""
        if self.grad_twist is None:
            raise ValueError("the gradient was not computed (evaluate(..., with_gradient=True))")
        return twist_gradient_to_pose_vector(self.grad_twist.to(v), v)

    @property
    def within_limits(self) -> torch.Tensor:
        return self.solutions.within_limits.gather(1, self.best[:, None]).squeeze(1)


CLEARANCE_KERNELS = ("grouped", "fused")


class ArmConstraint:
    """clearance: "grouped" (pruned evaluation over any SDF, mesh obstacles included) or
    "fused" (one torch.compile'd kernel; primitive obstacles only; compiles on first use,
    see armaware_ros.constraints.fused_clearance). Both give the same d and sphere."""

    def __init__(self, arm: ArmModel, scene: Scene, weights: ConstraintWeights | None = None,
                 clearance: str = "grouped"):
        if clearance not in CLEARANCE_KERNELS:
            raise ValueError(f"clearance must be one of {list(CLEARANCE_KERNELS)}, got '{clearance}'")
        if clearance == "fused" and any(o.kind == "mesh" for o in scene.obstacles):
            raise ValueError(f"scene '{scene.name}' has mesh obstacles: the fused clearance kernel takes "
                             "primitives only; use clearance='grouped'")
        self.arm, self.scene = arm, scene
        self.weights = weights or ConstraintWeights()
        self.stage_seconds: dict[str, float] | None = None  # set to {} to accumulate time per stage
        self.spheres = RobotSpheres(arm)
        self.kernel = GroupedClearance(self.spheres) if clearance == "grouped" else FusedClearance(self.spheres)
        # The fused path compiles anyway: the FK (about 1.2 ms of eager dispatch per call for the
        # UR5, three or four calls per evaluation), the UR closed-form IK (4.5 -> 2.9 ms) and the
        # gradient after the FK (Jacobians, SDF normal, solve) are compiled with it.
        self._compiled = clearance == "fused"
        self._fk = arm.tree.compiled_forward if self._compiled else arm.fk
        self._gradient_at = (CompiledFunction(self._gradient_from_fk, "the constraint gradient")
                             if self._compiled else self._gradient_from_fk)
        self._reach_error_of = (CompiledFunction(self._reach_error, "the reach error")
                                if self._compiled else self._reach_error)
        # Fused path: the FK of the branches whose clearance is needed and that clearance, one
        # compiled function (two fewer calls and their glue per evaluation).
        self._fk_fused_clearance = (CompiledFunction(self._fk_and_fused_clearance, "the FK and the clearance")
                                    if self._compiled else None)

    @contextmanager
    def _stage(self, name: str):
        if self.stage_seconds is None:
            yield
            return
        start = time.perf_counter()
        yield
        self.stage_seconds[name] = self.stage_seconds.get(name, 0.0) + time.perf_counter() - start

    # ------------------------------------------------------------------ costs
    def clearance(self, fk, hand_local: torch.Tensor, exact_branch: torch.Tensor | None = None):
        """Smallest sphere clearance min(d, cap) (B, K) and the sphere attaining it (-1 if above the cap)."""
        return self.kernel.query(self.scene, fk, hand_local, self.weights.cap, exact_branch)

    def clearance_brute_force(self, fk, hand_local: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The same minimum over every sphere, differentiable (for tests and autograd)."""
        centres = self.spheres.world_centres(fk, hand_local)
        sdf = self.scene.distance(centres.reshape(-1, 3)).reshape(centres.shape[:-1])
        d, arg = (sdf - self.spheres.radius.to(sdf)).min(dim=-1)
        return d.clamp_max(self.weights.cap), arg

    def _clearance_rows(self, fk_rows, hand: torch.Tensor):
        """Clearance of N configurations with FK fk_rows (batch N) and hand sphere centres hand
        ((N, S_h, 3), or (S_h, 3) shared)."""
        one = type(fk_rows)(fk_rows.R.unsqueeze(1), fk_rows.p.unsqueeze(1))
        d, s = self.kernel.query(self.scene, one, hand, self.weights.cap)
        return d[:, 0], s[:, 0]

    def _reach_error(self, q: torch.Tensor, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Reach error e (N, 6) and 1 - cos theta (N,) of configurations q (N, dof) for poses x (N, 4, 4)."""
        fk = self.arm.tree.forward(q, fusible=self._compiled)
        wf = self.arm.wrist_frame
        return costs.reach_error(fk.R[:, wf], fk.p[:, wf], x)

    def _fk_and_fused_clearance(self, q: torch.Tensor, hand_local: torch.Tensor, radius: torch.Tensor,
                                *obstacles: torch.Tensor):
        """FK of q (N, dof) (R, p) and its capped clearance (N,) with the sphere attaining it (-1 at the cap)."""
        fk = self.arm.tree.forward(q, fusible=True)
        table = self.spheres.local_table(hand_local, q.dtype)
        d, sphere = capped(*sphere_clearance(fk.R, fk.p, self.spheres.frame, table, radius, *obstacles),
                           self.weights.cap)
        return fk.R, fk.p, d, sphere

    def _rows_fk_and_clearance(self, q_rows: torch.Tensor, hand_local: torch.Tensor, rows: torch.Tensor, K: int):
        """FK (FkResult, batch N) and capped clearance (N,) of the flattened (B * K) configurations
        `rows`, whose joints are q_rows (N, dof)."""
        hand = hand_local[rows // K] if hand_local.dim() == 3 else hand_local
        if self._fk_fused_clearance is None:
            with self._stage("fk_jacobian"):
                fk = self._fk(q_rows)
            with self._stage("sdf"):
                d, s = self._clearance_rows(fk, hand)
            return fk, d, s
        with self._stage("fk_sdf"):
            R, p, d, s = self._fk_fused_clearance(q_rows, hand, self.spheres.radius.to(q_rows.dtype),
                                                  *self.kernel.kernel.obstacles(self.scene, q_rows.dtype))
        return FkResult(R, p), d, s

    def costs(self, x: torch.Tensor, q: torch.Tensor, q_cur: torch.Tensor, hand_local: torch.Tensor,
              lambda_c: torch.Tensor, brute_force: bool = False,
              exact_branch: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        """f and its parts for x (B, 4, 4) and every branch of q (B, K, dof); with brute_force,
        differentiable in x and q."""
        w = self.weights
        with self._stage("fk_jacobian"):
            fk = self._fk(q)
        wf = self.arm.wrist_frame
        e, one_minus_cos = costs.reach_error(fk.R[..., wf, :, :], fk.p[..., wf, :], x.unsqueeze(1))
        f_reach = costs.reach_cost(e, one_minus_cos, w.w_rot)
        f_joint = costs.joint_cost(q, q_cur.unsqueeze(1))
        lc = lambda_c.unsqueeze(1)
        with self._stage("sdf"):
            if brute_force:
                d, arg = self.clearance_brute_force(fk, hand_local)
            else:
                d, arg = self.clearance(fk, hand_local, exact_branch)
        f_colli = costs.collision_cost(d, w.kappa)
        f_c = w.alpha * f_reach + (1.0 - w.alpha) * f_colli
        return dict(f=lc * f_c + w.lambda_s * f_joint, f_c=f_c, f_reach=f_reach, f_colli=f_colli, f_joint=f_joint,
                    e=e, one_minus_cos=one_minus_cos, d=d, sphere=arg, evaluated=torch.ones_like(d, dtype=torch.bool))

    def pruned_costs(self, x: torch.Tensor, q: torch.Tensor, q_cur: torch.Tensor, hand_local: torch.Tensor,
                     lambda_c: torch.Tensor, exact_branch: torch.Tensor | None,
                     prune_penalty: torch.Tensor) -> dict[str, torch.Tensor]:
        """`costs` with the clearance (and the FK of all links) only for branches that can be q*.

        prune_penalty (B, K) is the q* eligibility (0 or inf). f_colli >= f_colli(cap) >= 0, so
        a branch whose reach and joint terms alone already exceed the f of another branch
        cannot be the argmin; its f is then reported as that lower bound and its clearance as
        +inf (`evaluated` False). Branches the IK flags exact reproduce x to the solver's
        precision, so their reach error is taken as zero and only the others need FK for it.
        Also returns "fk_rows": the flattened (B * K) indices of the evaluated branches and
        their FK, which the gradient reuses.
        """
        w = self.weights
        B, K, n = q.shape
        flat_q = q.reshape(B * K, n)
        e = torch.zeros(B * K, 6, dtype=q.dtype)
        one_minus_cos = torch.zeros(B * K, dtype=q.dtype)
        approx = torch.arange(B * K) if exact_branch is None else (~exact_branch).reshape(-1).nonzero().flatten()
        if approx.numel():
            with self._stage("fk_jacobian"):
                e[approx], one_minus_cos[approx] = self._reach_error_of(flat_q[approx], x[approx // K])
        e, one_minus_cos = e.view(B, K, 6), one_minus_cos.view(B, K)
        f_reach = costs.reach_cost(e, one_minus_cos, w.w_rot)
        f_joint = costs.joint_cost(q, q_cur.unsqueeze(1))
        lc = lambda_c.unsqueeze(1)
        base = lc * w.alpha * f_reach + w.lambda_s * f_joint
        floor = lc * (1.0 - w.alpha) * costs.collision_cost(torch.tensor(w.cap, dtype=q.dtype), w.kappa)
        select = base + prune_penalty
        first = select.argmin(dim=1)
        rows = torch.arange(B) * K + first
        fk_first, d0, s0 = self._rows_fk_and_clearance(flat_q[rows], hand_local, rows, K)
        f0 = base.gather(1, first[:, None]).squeeze(1) + lc[:, 0] * (1.0 - w.alpha) * costs.collision_cost(
            d0, w.kappa)
        candidate = select + floor < f0[:, None]
        candidate.view(-1)[rows] = False
        more = candidate.view(-1).nonzero().flatten()
        d = torch.full((B * K,), torch.inf, dtype=q.dtype)
        arg = torch.full((B * K,), -1, dtype=torch.long)
        d[rows], arg[rows] = d0, s0
        fk_rows = (rows, fk_first)
        if more.numel():
            fk_more, d[more], arg[more] = self._rows_fk_and_clearance(flat_q[more], hand_local, more, K)
            fk_rows = (torch.cat([rows, more]), type(fk_first)(torch.cat([fk_first.R, fk_more.R]),
                                                               torch.cat([fk_first.p, fk_more.p])))
        evaluated = torch.zeros(B * K, dtype=torch.bool)
        evaluated[fk_rows[0]] = True
        d, arg, evaluated = d.view(B, K), arg.view(B, K), evaluated.view(B, K)
        f_colli = costs.collision_cost(torch.where(evaluated, d, torch.full_like(d, w.cap)), w.kappa)
        f_c = w.alpha * f_reach + (1.0 - w.alpha) * f_colli
        return dict(f=lc * f_c + w.lambda_s * f_joint, f_c=f_c, f_reach=f_reach, f_colli=f_colli, f_joint=f_joint,
                    e=e, one_minus_cos=one_minus_cos, d=d, sphere=arg, evaluated=evaluated, fk_rows=fk_rows)

    # ------------------------------------------------------------------ value and gradient
    def evaluate(self, x: torch.Tensor, q_cur: torch.Tensor, lambda_c: float | torch.Tensor = 1.0,
                 q_hand: torch.Tensor | None = None, with_gradient: bool = True,
                 solutions: IkSolutions | None = None, all_branches: bool = False) -> ConstraintResult:
        """x (B, 4, 4) wrist poses in the arm base frame; q_cur (dof,) or (B, dof);
        q_hand (B, hand dof) or None for the hand's open pose; lambda_c scalar or (B,).

        g, q* and grad g are exact either way. Without all_branches, the clearance is only
        computed for branches that can still be q* (see `costs`); all_branches computes f
        and the clearance of every branch of Q(x).
        """
        check_poses(x, "wrist poses", compiled=self._compiled)
        B, dtype = x.shape[0], x.dtype
        check_joints(q_cur, self.arm.dof, "q_cur")
        q_cur = q_cur.to(x).expand(B, self.arm.dof)
        lambda_c = torch.as_tensor(lambda_c, dtype=dtype).expand(B)
        hand_local = self.spheres.hand_centres(q_hand, dtype)
        if solutions is None:
            with self._stage("ik"):
                solutions = self.arm.ik(x, q_ref=q_cur, compiled=self._compiled, check=False)
        # q*: prefer configurations inside the joint limits.
        penalty = torch.where(solutions.within_limits.any(dim=1, keepdim=True) & ~solutions.within_limits,
                              torch.inf, 0.0).to(dtype)
        if all_branches:
            c = self.costs(x, solutions.q.to(dtype), q_cur, hand_local, lambda_c, exact_branch=solutions.exact)
        else:
            c = self.pruned_costs(x, solutions.q.to(dtype), q_cur, hand_local, lambda_c, solutions.exact, penalty)
        best = (c["f"] + penalty + torch.where(c["evaluated"], 0.0, torch.inf)).argmin(dim=1)
        pick = best[:, None]
        q_star = solutions.q.to(dtype).gather(1, pick[..., None].expand(-1, 1, self.arm.dof)).squeeze(1)
        e_star = c["e"].gather(1, pick[..., None].expand(-1, 1, 6)).squeeze(1)
        omc = c["one_minus_cos"].gather(1, pick).squeeze(1)
        result = ConstraintResult(
            x=x, solutions=solutions, f=c["f"], f_reach=c["f_reach"], f_colli=c["f_colli"], f_joint=c["f_joint"],
            clearance=c["d"], best=best, q_star=q_star, g=c["f"].gather(1, pick).squeeze(1),
            f_c=c["f_c"].gather(1, pick).squeeze(1), position_error=e_star[:, :3].norm(dim=-1),
            rotation_error=torch.acos((1.0 - omc).clamp(-1.0, 1.0)),
            closest_sphere=c["sphere"].gather(1, pick).squeeze(1), evaluated=c["evaluated"],
        )
        if with_gradient:
            d_star = c["d"].gather(1, pick).squeeze(1)
            fk_star = None
            if "fk_rows" in c:  # the FK of q* was computed for its clearance
                rows, fk_rows = c["fk_rows"]
                order = torch.argsort(rows)
                at = order[torch.searchsorted(rows[order], torch.arange(B) * solutions.q.shape[1] + best)]
                fk_star = type(fk_rows)(fk_rows.R[at], fk_rows.p[at])
            result.grad_twist = self.gradient(q_star, q_cur, e_star, d_star, result.closest_sphere, hand_local,
                                              lambda_c, fk_star)
        return result

    def gradient(self, q_star, q_cur, e_star, d_star, sphere, hand_local, lambda_c, fk=None) -> torch.Tensor:
        """grad g = df/dx + J (J^T J + lambda_q^2 I)^-1 df/dq at q* (B, 6); fk: FK of q_star if known."""
        with self._stage("fk_jacobian"):
            if fk is None:
                fk = self._fk(q_star)
        # Jacobians, the SDF normal at the closest sphere and the damped solve: about 40 small
        # operations, one compiled function on the fused path (stage "gradient").
        with self._stage("gradient"):
            return self._gradient_at(fk.R, fk.p, e_star, d_star, sphere, hand_local, lambda_c, q_star, q_cur)

    def _gradient_from_fk(self, R, p, e_star, d_star, sphere, hand_local, lambda_c, q_star, q_cur) -> torch.Tensor:
        # The small products are written as elementwise sums, which torch.compile fuses with
        # their neighbours (a matmul is a library call of its own); what stays a library call
        # is the SDF's per-obstacle transform and the solve.
        w = self.weights
        tree = self.arm.tree
        fk = FkResult(R, p)
        axes = tree.joint_axes(fk, fusible=self._compiled)
        J = tree.point_jacobian(fk, self.arm.wrist_frame, p[:, self.arm.wrist_frame], axes)  # (B, 6, n)
        centre = self.spheres.sphere_centre(fk, hand_local, sphere, fusible=self._compiled)
        J_p = tree.point_jacobian(fk, self.spheres.frame[sphere], centre, axes)[:, :3, :]  # (B, 3, n)
        W = torch.tensor([1.0, 1.0, 1.0, w.w_rot, w.w_rot, w.w_rot], dtype=R.dtype)
        We = e_star * W
        lc = lambda_c[:, None]
        df_dx = -lc * w.alpha * We
        # Collision: the clearance is that of the closest sphere; its centre moves with J_p.
        _, normal = self.scene.distance_and_gradient(centre)
        # At the cap the clearance is constant: no collision gradient (its true size is < e^-20).
        slope = torch.where(d_star < w.cap, costs.collision_cost_slope(d_star, w.kappa), 0.0)
        df_dq = (
            lc * w.alpha * (J * We.unsqueeze(-1)).sum(1)  # J^T W e
            + lc * (1.0 - w.alpha) * slope[:, None] * (J_p * normal.unsqueeze(-1)).sum(1)  # J_p^T n
            + w.lambda_s * (q_star - q_cur)
        )
        n = self.arm.dof
        JtJ = (J.unsqueeze(-1) * J.unsqueeze(-2)).sum(1) + (w.lambda_q**2) * torch.eye(n, dtype=R.dtype)
        step = torch.linalg.solve_ex(JtJ, df_dq.unsqueeze(-1)).result.squeeze(-1)  # positive definite; see arm_value
        return df_dx + (J * step.unsqueeze(-2)).sum(-1)  # J step

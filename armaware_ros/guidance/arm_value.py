"""The value function g(x) = min over the IK set of f(x, q) and its closed-form gradient.

Paper Sec. III-B/C, batched over B wrist poses x (the hand's base frame in the arm's base
frame) and the K branches of the IK solution set Q(x):

    f_reach(x, q) = 1/2 (|p_x - p_FK(q)|^2 + w^2 |log(R_x R_FK(q)^T)|^2) + 1/2 |limit violation(q)|^2
    f_colli(q)    = (1/kappa) log(1 + exp(kappa d)) - d,  d = smallest signed clearance of the robot's
                    spheres: the arm's at q (spheres on frames no joint moves are left out: the base
                    cannot avoid anything) and, optionally, the hand's at x with its joints
    f_joint(q)    = 1/2 |q - q_cur|^2                        (only when q_cur is given)
    f = lambda_c [alpha f_reach + (1 - alpha) f_colli] + lambda_s f_joint
    q* = argmin_k f(x, q_k),  g(x) = f(x, q*)
    grad g(x) = df/dx + (J_lq^+)^T df/dq,   J_lq^+ = (J^T J + lambda_q^2 I)^-1 J^T

Twist convention of the gradient: a perturbation xi = (v, w) of a pose x = (R, p) moves it
to (Exp(w) R, p + v): v is the velocity of the frame origin and w the angular velocity, both
in the arm's base frame; it is the convention of the geometric Jacobian
(KinematicTree.point_jacobian) at the wrist origin. `grad_twist` (B, 6) = dg/dxi.

Departures from the paper, each documented: the limit-violation term in f_reach (the
metric requires q* inside the limits, and the UR5 / Panda solvers return out-of-limit
branches for some poses); the rotation weight w (metres per radian) that makes the 6-D
error one length; the hand's spheres (DESIGN.md: "arm and hand").

Why here and not in armaware_ros.constraints: when this sampler was written that package
was still empty (the constraints issue was in progress); this module uses only the arm,
IK, sphere and scene models of armaware_ros.kinematics / armaware_ros.scene.
"""

from __future__ import annotations

import functools
import threading
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from pytorch_kinematics import transforms as pkt

from armaware_ros.compiled import SHORT_VECTORS, CompiledFunction
from armaware_ros.constraints.fused_clearance import ClearanceKernel
from armaware_ros.guidance.self_clearance import SelfClearance
from armaware_ros.kinematics.arm import ArmModel
from armaware_ros.kinematics.pose_checks import check_joints, check_poses
from armaware_ros.kinematics.spheres import SphereModel
from armaware_ros.kinematics.tree import FkResult, mat_mat, rotate
from armaware_ros.scene.scene import Scene

PRUNE_MIN_POSES = 256  # ArmConstraints.evaluate prunes IK branches from this batch size on


@dataclass(frozen=True)
class CostWeights:
    """The weights of f for one evaluation; lambda_c is per candidate (B,)."""

    lambda_c: torch.Tensor
    alpha: float = 0.5
    kappa: float = 100.0
    lambda_s: float = 1.0
    lambda_q: float = 0.05
    rotation_weight: float = 0.1
    use_reach: bool = True
    use_collision: bool = True
    use_joint: bool = True
    use_self_collision: bool = False  # the robot against itself (guidance.self_clearance), with the collision term
    self_collision_gradient: bool = True  # False: the term chooses q* among the branches and leaves grad g alone
    self_collision_margin: float = 0.0  # m added to the pairs' sphere clearance (the spheres over-cover the links)


@dataclass
class ArmValue:
    """g(x), q* and the terms at q* for B poses. Raw terms are unweighted."""

    q: torch.Tensor  # (B, n) q*
    branch: torch.Tensor  # (B,) the solver's index of q*'s IK branch (IkSolutions.branch_index)
    f: torch.Tensor  # (B,) g(x) = f(x, q*)
    f_reach: torch.Tensor  # (B,)
    f_colli: torch.Tensor  # (B,)
    f_joint: torch.Tensor  # (B,) 0 without q_cur
    f_c: torch.Tensor  # (B,) alpha f_reach + (1 - alpha) f_colli of the enabled hard constraints
    clearance: torch.Tensor  # (B,) m, smallest signed sphere clearance (arm at q*, hand at x)
    arm_clearance: torch.Tensor  # (B,)
    hand_clearance: torch.Tensor  # (B,) +inf without hand spheres
    reach_error_m: torch.Tensor  # (B,) |p_x - p_FK(q*)|
    reach_error_rad: torch.Tensor  # (B,) rotation angle of R_x R_FK(q*)^T
    within_limits: torch.Tensor  # (B,) bool
    ik_solutions: torch.Tensor  # (B, K, n) the IK set used
    grad_twist: torch.Tensor | None = None  # (B, 6) dg/dxi, see the module docstring
    grad_hard_twist: torch.Tensor | None = None  # (B, 6) gradient of f_c alone (per unit lambda_c)
    grad_soft_twist: torch.Tensor | None = None  # (B, 6) gradient of lambda_s f_joint
    self_clearance: torch.Tensor | None = None  # (B,) m, the self_collision_pairs' smallest sphere clearance at q*

    def gradient_with(self, lambda_c: torch.Tensor) -> torch.Tensor:
        """grad g for another lambda_c at the same q* (Algorithm 1 updates lambda_c before the gradient)."""
        return lambda_c.to(self.grad_hard_twist)[:, None] * self.grad_hard_twist + self.grad_soft_twist


def rotation_log(R: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) -> (..., 3) rotation vectors (axis * angle), robust near 0 and pi."""
    return pkt.matrix_to_axis_angle(R)


def _lap(laps, part: str) -> None:
    if laps is not None:  # None in the compiled graph: nothing is traced
        laps(part)


def _gather(t: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """t (B, K, ...) -> (B, ...) at idx (B,)."""
    view = idx.view(-1, 1, *([1] * (t.dim() - 2))).expand(-1, 1, *t.shape[2:])
    return t.gather(1, view).squeeze(1)




class ArmConstraints:
    """Evaluates g(x), q* and grad g(x) for one arm in one scene.

    ik_order: the order of each pose's IK set, whose first num_ik_solutions branches an
    evaluation keeps (SamplerOptions.ik_order): "solver" (the solver's fixed branch order),
    "nearest" (by joint distance to q_ref) or "valid_first" (the valid branches first)."""

    def __init__(self, arm: ArmModel, scene: Scene, hand_spheres: bool = True, ik_order: str = "solver"):
        if arm.spheres is None:
            raise ValueError(f"arm '{arm.name}' was loaded without its sphere model")
        self.arm = arm
        self.scene = scene
        self.ik_order = ik_order
        self.use_hand_spheres = hand_spheres and arm.hand is not None
        moving = arm.tree.ancestors[arm.spheres.frame].any(dim=-1)
        keep = moving.nonzero().squeeze(-1)
        order = keep[torch.argsort(arm.spheres.frame[keep], stable=True)]  # grouped by frame
        self._moving = SphereModel(arm.spheres.frame[order], arm.spheres.centre[order], arm.spheres.radius[order],
                                   [arm.spheres.link_names[i] for i in order.tolist()])
        self._frame, self._centre, self._radius = self._moving.frame, self._moving.centre, self._moving.radius
        groups = [(self._frame == f).nonzero().squeeze(-1) for f in torch.unique(self._frame)]
        self._subset = torch.stack([idx[self._radius[idx].argmax()] for idx in groups])
        self._kernel = ClearanceKernel()
        self._self = SelfClearance.of(arm, self._moving)  # None: the arm config names no pairs
        if self.use_hand_spheres:
            self._hand_radius = arm.hand.spheres.radius
        self._compiled_evaluate = CompiledFunction(self.evaluate, "the constraint evaluation", dynamic=None,
                                                   options=SHORT_VECTORS)
        self._compiled_terms = CompiledFunction(self._terms_and_first_branch,
                                                "the constraint evaluation's branch terms", dynamic=None,
                                                options=SHORT_VECTORS)
        # the q* graph stays at inductor's default width: 256-bit vectors gave it nothing (docs/constraints.md)
        self._compiled_value = CompiledFunction(self._value_at_argmin, "the constraint evaluation's value",
                                                dynamic=None)
        self._compiled_lock = threading.Lock()
        self._caches_prepared = False

    def evaluate_compiled(self, x: torch.Tensor, weights: CostWeights, check: bool = True, **kwargs) -> ArmValue:
        """`evaluate` through torch.compile: the same values to float rounding
        (SamplerOptions.compile_constraints). Below PRUNE_MIN_POSES poses (the service's tens)
        one graph per combination of options, 2-3x faster than eager. From PRUNE_MIN_POSES on,
        where eager skips the clearance of branches that cannot be q* (which a graph cannot
        do: the rows are data-dependent), two graphs around the eager rest of that pruning:
        the branch terms (IK, FK, reach, joint, the hand's clearance, the arm's clearance of
        each pose's most promising branch) and q* with the gradient.
        Compiling takes 30-90 s on this CPU, and once more for the first new batch size,
        after which the batch dimension is symbolic.
        Calls are serialized: dynamo's compilation is not thread-safe, and a library caller may
        share one ArmConstraints between threads (grasp_server runs all its torch work on one).
        Falls back to `evaluate`, with a warning, if compiling fails. check=False skips the input
        validation, for callers whose inputs are valid by construction."""
        if self._compiled_evaluate.failed:
            return self.evaluate(x, weights, check=check, **kwargs)
        self._prepare_caches()
        if check:
            self._check_inputs(x, kwargs.get("q_cur"), kwargs.get("q_ref"), kwargs.get("hand_joints"), compiled=True)
        with self._compiled_lock:
            if x.shape[0] >= PRUNE_MIN_POSES and kwargs.get("branch") is None:
                return self._pruned_compiled(x, weights, **kwargs)
            kwargs.pop("lowest", None)  # every f is exact without the pruning, and the graph keeps its inputs
            return self._compiled_evaluate(x, weights, prune_branches=False, check=False, **kwargs)

    def _prepare_caches(self) -> None:
        """The scene's caches filled before the first compiled call: traced empty, they left the
        first graphs guarded on their emptiness, and a service's first request after its warm-up
        compiled once more (16 s with a warm compile cache, over 60 s with an empty one)."""
        if not self._caches_prepared:
            self._kernel.prepare(self.scene, torch.float32)
            for dtype in (torch.float32, torch.float64):
                self.scene.prepare(dtype)
            self._caches_prepared = True

    def _pruned_compiled(self, x: torch.Tensor, weights: CostWeights, q_cur=None, q_ref=None, hand_joints=None,
                         num_ik_solutions=None, gradient: bool = True, branch=None, lowest=None) -> ArmValue:
        """evaluate_compiled's path for large batches: compiled terms, the eager rest of the
        pruning, compiled value (`branch` is always None here: evaluate_compiled routes it)."""
        terms, fk32, (d_arm, s_arm, more, bounds) = self._compiled_terms(x, weights, q_cur, q_ref, hand_joints,
                                                                         num_ik_solutions)
        more, exact = _possibly_lowest(more, bounds, lowest)
        d_arm, s_arm = self._remaining_clearance(fk32, d_arm, s_arm, more)
        return _only_exact(self._compiled_value(x, weights, terms, d_arm, s_arm, q_cur, gradient), exact)

    def _check_inputs(self, x, q_cur, q_ref, hand_joints, compiled: bool = False) -> None:
        """The validation `evaluate` does unless check=False: outside the compiled graph, whose
        data-dependent raises would split it into nine (compiled: the pose tests compiled too)."""
        check_poses(x, "wrist poses", compiled=compiled)
        for q, what in ((q_cur, "q_cur"), (q_ref, "q_ref")):
            if q is not None:
                check_joints(q, self.arm.dof, what)
        if hand_joints is not None and self.use_hand_spheres:
            check_joints(hand_joints, self.arm.hand.dof, "hand joints")

    @property
    def dof(self) -> int:
        return self.arm.dof

    def robot_spheres(self, fk: FkResult, hand_joints: torch.Tensor | None = None
                      ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The sphere model at configurations fk (batch M), for callers that differentiate it
        themselves (PD's projection): centres (M, S, 3), radii (S,) and FK frames (S,) of the
        moving arm spheres, then, with hand spheres, the hand's at hand_joints on the wrist frame."""
        centres, radii, frames = [self._moving.world_centres(fk)], [self._radius.to(fk.p)], [self._frame]
        if self.use_hand_spheres:
            wf = self.arm.wrist_frame
            local = self.arm.hand.sphere_centres(hand_joints, dtype=fk.p.dtype)
            if local.dim() == 2:
                local = local.expand(fk.p.shape[0], -1, -1)
            R, p = fk.R[:, wf], fk.p[:, wf]
            centres.append(local @ R.transpose(-1, -2) + p[:, None, :])
            radii.append(self._hand_radius.to(fk.p))
            frames.append(torch.full((local.shape[1],), wf, dtype=torch.long))
        return torch.cat(centres, dim=1), torch.cat(radii), torch.cat(frames)

    def arm_clearance(self, fk: FkResult) -> tuple[torch.Tensor, torch.Tensor]:
        """fk with batch (B, K) -> smallest clearance over the moving arm spheres (B, K) and the
        sphere attaining it, from the fused kernel in float32 (see sphere_distance)."""
        B, K, F_ = fk.R.shape[:3]
        d, s = self._sphere_clearance(fk.R.reshape(B * K, F_, 3, 3), fk.p.reshape(B * K, F_, 3))
        return d.view(B, K), s.view(B, K)

    def _sphere_clearance(self, R: torch.Tensor, p: torch.Tensor, spheres: torch.Tensor | None = None
                          ) -> tuple[torch.Tensor, torch.Tensor]:
        """Frames R (N, F, 3, 3), p (N, F, 3) -> smallest clearance (N,) in R's dtype over the moving
        arm spheres (or the subset `spheres`, indices into them) and the sphere attaining it."""
        frame, centre, radius = self._frame, self._centre, self._radius
        if spheres is not None:
            frame, centre, radius = frame[spheres], centre[spheres], radius[spheres]
        d, s = self._kernel(self.scene, R.float(), p.float(), frame, centre[None].float(), radius.float())
        return d.to(R.dtype), s

    def _subset_clearance(self, fk: FkResult) -> torch.Tensor:
        """(B, K) clearance of the largest sphere of each frame (an upper bound of arm_clearance)."""
        B, K, F_ = fk.R.shape[:3]
        d, _ = self._sphere_clearance(fk.R.reshape(B * K, F_, 3, 3), fk.p.reshape(B * K, F_, 3), self._subset)
        return d.view(B, K)

    def _pruned_arm_clearance(self, fk: FkResult, d_hand: torch.Tensor, costs, lowest=None
                              ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]:
        """arm_clearance for the branches that can be q* only; for the others an upper bound.

        Any subset of the spheres bounds the clearance from above (here the largest sphere of
        each frame, evaluated for every branch), and f is non-increasing in the clearance
        d = min(d_arm, d_hand), so f at min(d_subset, d_hand) bounds each branch's f from below
        (in floating point too: the same `costs`). The branch with the smallest bound is
        evaluated first; a branch whose bound exceeds that branch's f cannot be the argmin and
        keeps its bound, so its f stays above the minimum. g, q* and grad g are those of the
        full evaluation. UR5, 1000 candidates in S1: about half the branches are evaluated.
        fk may be float32 (the kernel's dtype); the clearances are returned in d_hand's dtype.
        With `lowest` (evaluate's), also the poses whose f is exact (None: all of them)."""
        d_arm, s_arm, more, bounds = self._first_branch_clearance(fk, d_hand, costs)
        more, exact = _possibly_lowest(more, bounds, lowest)
        return (*self._remaining_clearance(fk, d_arm, s_arm, more), exact)

    def _first_branch_clearance(self, fk: FkResult, d_hand: torch.Tensor, costs
                                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
        """_pruned_arm_clearance's first part, without data-dependent shapes: the clearance (B * K,)
        with the branch of smallest bound evaluated and the bound elsewhere, its sphere, the
        branches (B * K,) bool that still need evaluating, and per pose (B,) g's lower bound (the
        smallest branch bound) and upper bound (f of the evaluated branch)."""
        B, K = fk.R.shape[:2]
        d_sub = self._subset_clearance(fk).to(d_hand.dtype).reshape(-1)
        d_bound = torch.minimum(d_sub.view(B, K), d_hand[:, None])
        bound = costs(d_bound)[0]
        first = bound.argmin(dim=1)
        rows = torch.arange(B) * K + first
        d_arm = d_sub.clone()  # the bound stands for the branches that are not evaluated
        s_arm = torch.zeros(B * K, dtype=torch.long)
        d_arm[rows], s_arm[rows] = self._arm_clearance_rows(fk, rows, d_arm.dtype)
        f_first = costs(torch.minimum(d_arm.view(B, K), d_bound))[0].gather(1, first[:, None])
        more = (bound <= f_first).view(-1)
        more[rows] = False
        return d_arm, s_arm, more, (bound.gather(1, first[:, None]).squeeze(1), f_first.squeeze(1))

    def _remaining_clearance(self, fk: FkResult, d_arm: torch.Tensor, s_arm: torch.Tensor, more: torch.Tensor
                             ) -> tuple[torch.Tensor, torch.Tensor]:
        """_pruned_arm_clearance's second part: the branches `more` evaluated -> (B, K) clearance and sphere."""
        B, K = fk.R.shape[:2]
        more = more.nonzero().squeeze(-1)
        if more.numel():
            d_arm[more], s_arm[more] = self._arm_clearance_rows(fk, more, d_arm.dtype)
        return d_arm.view(B, K), s_arm.view(B, K)

    def _arm_clearance_rows(self, fk: FkResult, rows: torch.Tensor, dtype: torch.dtype
                            ) -> tuple[torch.Tensor, torch.Tensor]:
        """arm_clearance of the flattened (B * K) configurations `rows`, in `dtype`."""
        F_ = fk.R.shape[2]
        d, s = self._sphere_clearance(fk.R.reshape(-1, F_, 3, 3)[rows], fk.p.reshape(-1, F_, 3)[rows])
        return d.to(dtype), s

    def hand_clearance(self, x: torch.Tensor, local: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Smallest clearance over the hand spheres at wrist poses x (B, 4, 4) (B,), and the sphere;
        local: the sphere centres in the hand frame, (S, 3) or (B, S, 3) (Hand.sphere_centres)."""
        local = (local[None] if local.dim() == 2 else local).float()
        frame = torch.zeros(local.shape[1], dtype=torch.long)
        d, s = self._kernel(self.scene, x[:, None, :3, :3].float(), x[:, None, :3, 3].float(), frame, local,
                            self._hand_radius.float())
        return d.to(x.dtype), s

    def sphere_distance(self, points: torch.Tensor) -> torch.Tensor:
        """Scene SDF at sphere centres (..., 3), evaluated in float32 (1e-7 m is far below the
        sphere model's own error) and returned in the input dtype."""
        flat = points.reshape(-1, 3)
        return self.scene.distance(flat.to(torch.float32)).to(points.dtype).reshape(points.shape[:-1])

    def evaluate(
        self,
        x: torch.Tensor,
        weights: CostWeights,
        q_cur: torch.Tensor | None = None,
        q_ref: torch.Tensor | None = None,
        hand_joints: torch.Tensor | None = None,
        num_ik_solutions: int | None = None,
        gradient: bool = True,
        prune_branches: bool | None = None,
        check: bool = True,
        laps=None,
        branch: torch.Tensor | None = None,
        lowest: tuple[int, torch.Tensor] | None = None,
    ) -> ArmValue:
        """x (B, 4, 4) float64 wrist poses in the base frame.

        q_cur (n,): joint-proximity reference (f_joint is 0 without it). q_ref (B, n) or (n,):
        reference for the IK solver (2*pi shifts, warm starts); defaults to q_cur, else home.
        hand_joints (B, h): for the hand's spheres; the open pose if None.
        prune_branches: compute the arm's clearance only for branches that can be q*
        (_pruned_arm_clearance; the same g, q* and grad g). None: from PRUNE_MIN_POSES poses
        on, where the skipped clearances outweigh the extra kernel calls (guided sampling in
        S1, UR5: 40 candidates 4 % slower pruned, 200 even, 1000 15 % faster).
        check=False skips the validation of the inputs (evaluate_compiled does it before).
        laps: a guidance.context.Laps that times the parts "ik", "fk" (with the reach error),
        "clearance" (hand and arm spheres against the scene SDF, the costs) and "gradient".
        branch (B,): evaluate only this branch of each pose's IK set (the solver's index, as
        ArmValue.branch reports it, whatever ik_order and num_ik_solutions do to the set), which is
        then q*: FK, clearance and costs for one configuration per pose instead of K
        (SamplerOptions.branch_per_step). ik_solutions is then (B, 1, n).
        lowest (count, offset (B,)): only g is wanted, and only where g + offset may be among the
        `count` lowest (the start noise choice's shared pool); where the pruning's bounds show that
        it cannot be, the arm's clearance of the other branches is skipped and f is +inf (the other
        fields are then those of the branches evaluated). Without pruning every f is exact.

        Three parts: the terms of every branch before the arm's clearance (_branch_terms), the
        arm's clearance (pruned or not), and q*, the value and its gradient (_value_at_argmin);
        evaluate_compiled compiles the first and the last for large batches.
        """
        if check:
            self._check_inputs(x, q_cur, q_ref, hand_joints)
        if laps is not None:
            laps.restart()
        if prune_branches is None:
            prune_branches = x.shape[0] >= PRUNE_MIN_POSES and branch is None
        terms = self._branch_terms(x, weights, q_cur, q_ref, hand_joints, num_ik_solutions, branch, laps)
        exact = None
        if prune_branches:
            d_arm, s_arm, exact = self._pruned_arm_clearance(terms.fk, terms.d_hand,
                                                             functools.partial(_costs, terms, weights), lowest)
        else:
            d_arm, s_arm = self.arm_clearance(terms.fk)  # (B, K)
        return _only_exact(self._value_at_argmin(x, weights, terms, d_arm, s_arm, q_cur, gradient, branch, laps),
                           exact)

    def _branch_terms(self, x, weights: CostWeights, q_cur, q_ref, hand_joints, num_ik_solutions, branch,
                      laps=None, fusible: bool = False) -> BranchTerms:
        """The IK set of x and, per branch, FK, f_reach and f_joint; the hand's clearance per pose.
        fusible (the compiled path): 3x3 products as elementwise sums (KinematicTree.forward)."""
        arm, dtype = self.arm, x.dtype
        B = x.shape[0]
        lam_c = weights.lambda_c.to(dtype).expand(B)
        if q_ref is None:
            q_ref = q_cur if q_cur is not None else arm.home
        sols = arm.ik(x, q_ref.to(dtype), check=False).in_order(self.ik_order, q_ref)
        q = sols.q if num_ik_solutions is None else sols.q[:, :num_ik_solutions]
        branch_index = sols.branch_index[:, :q.shape[1]]
        if branch is not None:  # the solver's branch, wherever the order put it
            q = _gather(sols.q, sols.position_of(branch))[:, None]
            branch_index = branch[:, None]
        K = q.shape[1]
        _lap(laps, "ik")
        fk = arm.tree.forward(q, fusible) if fusible else arm.fk(q)
        wf = arm.wrist_frame
        R_fk, p_fk = fk.R[..., wf, :, :], fk.p[..., wf, :]
        e_p = x[:, None, :3, 3] - p_fk  # (B, K, 3)
        mm = mat_mat if fusible else torch.matmul
        e_r = rotation_log(mm(x[:, None, :3, :3], R_fk.transpose(-1, -2)))
        lower, upper = arm.lower.to(q), arm.upper.to(q)
        over, under = (q - upper).clamp_min(0.0), (lower - q).clamp_min(0.0)
        w2 = weights.rotation_weight**2
        f_reach = 0.5 * ((e_p * e_p).sum(-1) + w2 * (e_r * e_r).sum(-1) + (over**2 + under**2).sum(-1))

        if q_cur is not None:
            dq = q - q_cur.to(q)
            f_joint = 0.5 * (dq * dq).sum(-1)
        else:
            f_joint = torch.zeros(B, K, dtype=dtype)
        _lap(laps, "fk")

        # Collision: the hand's spheres once per pose, the arm's per branch (after this part).
        if self.use_hand_spheres:
            # the hand's FK is the costliest part for small batches: once per evaluation
            hand_local = self.arm.hand.sphere_centres(hand_joints, dtype=dtype, check=False, fusible=fusible)
            d_hand, s_hand = self.hand_clearance(x, hand_local)
        else:
            hand_local = None
            d_hand = torch.full((B,), float("inf"), dtype=dtype)
            s_hand = torch.zeros(B, dtype=torch.long)
        terms = BranchTerms(q, fk, e_p, e_r, over, under, f_reach, f_joint, lam_c, hand_local, d_hand, s_hand,
                            branch_index)
        if weights.use_self_collision:
            if self._self is None:
                raise ValueError(f"self_collision is on, and arm '{arm.name}' names no self_collision_pairs "
                                 f"({arm.config_file})")
            terms.self_local = hand_local
            if hand_local is None and arm.hand is not None:  # the pairs may name hand links without hand spheres
                terms.self_local = arm.hand.sphere_centres(hand_joints, dtype=dtype, check=False, fusible=fusible)
            terms.d_self, terms.pair_self = self._self.clearance(fk, terms.self_local)
            terms.d_self = terms.d_self + weights.self_collision_margin
        return terms

    def _terms_and_first_branch(self, x, weights: CostWeights, q_cur, q_ref, hand_joints, num_ik_solutions
                                ) -> tuple[BranchTerms, FkResult, tuple[torch.Tensor, torch.Tensor, torch.Tensor]]:
        """The compiled path's first graph: _branch_terms in the fusible form, the frames in float32
        (the clearance kernel's dtype) and _first_branch_clearance of them."""
        terms = self._branch_terms(x, weights, q_cur, q_ref, hand_joints, num_ik_solutions, None, fusible=True)
        fk32 = FkResult(terms.fk.R.float(), terms.fk.p.float())
        return terms, fk32, self._first_branch_clearance(fk32, terms.d_hand, functools.partial(_costs, terms, weights))

    def _value_at_argmin(self, x, weights: CostWeights, terms: BranchTerms, d_arm, s_arm, q_cur, gradient: bool,
                         given=None, laps=None) -> ArmValue:
        """q* = argmin f over the branches with the arm's clearances d_arm (B, K) (sphere s_arm),
        the terms at q* and, with `gradient`, grad g in closed form."""
        arm, dtype = self.arm, x.dtype
        B = x.shape[0]
        q, fk, e_p, e_r, over, under = terms.q, terms.fk, terms.e_p, terms.e_r, terms.over, terms.under
        d_hand, s_hand, hand_local, lam_c = terms.d_hand, terms.s_hand, terms.hand_local, terms.lam_c
        d = torch.minimum(d_arm, d_hand[:, None])
        f, f_c, f_colli = _costs(terms, weights, d)
        branch = f.argmin(dim=1)
        lower, upper = arm.lower.to(q), arm.upper.to(q)
        wf = arm.wrist_frame

        q_star = _gather(q, branch)
        value = ArmValue(
            q=q_star,
            branch=_gather(terms.branch_index, branch) if given is None else given,
            f=_gather(f, branch),
            f_reach=_gather(terms.f_reach, branch),
            f_colli=_gather(f_colli, branch),
            f_joint=_gather(terms.f_joint, branch),
            f_c=_gather(f_c, branch),
            clearance=_gather(d, branch),
            arm_clearance=_gather(d_arm, branch),
            hand_clearance=d_hand,
            reach_error_m=_gather(e_p, branch).norm(dim=-1),
            reach_error_rad=_gather(e_r, branch).norm(dim=-1),
            within_limits=((q_star >= lower - 1e-9) & (q_star <= upper + 1e-9)).all(-1),
            ik_solutions=q,
            self_clearance=None if terms.d_self is None else _gather(terms.d_self, branch),
        )
        _lap(laps, "clearance")
        if not gradient:
            return value

        # Closed-form gradient at q* (one branch per candidate).
        a, kappa = weights.alpha, weights.kappa
        w2 = weights.rotation_weight**2
        fk_star = FkResult(_gather(fk.R, branch), _gather(fk.p, branch))
        axes = arm.tree.joint_axes(fk_star)
        J = arm.tree.point_jacobian(fk_star, wf, fk_star.p[..., wf, :], axes)  # (B, 6, n)
        # Hard terms per unit lambda_c; the soft term carries lambda_s.
        dfdx = torch.zeros(B, 6, dtype=dtype)
        dfdq = torch.zeros(B, arm.dof, dtype=dtype)
        if weights.use_reach:
            err = torch.cat([_gather(e_p, branch), w2 * _gather(e_r, branch)], dim=-1)  # (B, 6)
            c = a
            limit_grad = _gather(over, branch) - _gather(under, branch)
            dfdx = dfdx + c * err
            dfdq = dfdq + c * (-(J.transpose(-1, -2) @ err.unsqueeze(-1)).squeeze(-1) + limit_grad)
        if weights.use_collision:
            d_star = value.clearance
            scale = (1.0 - a) * (-torch.sigmoid(-kappa * d_star))  # d f_colli / d d, weighted
            arm_closest = value.arm_clearance <= d_hand
            s_star = _gather(s_arm, branch)  # (B,)
            frame = self._frame[s_star]
            rows = torch.arange(B)
            c_arm = rotate(fk_star.R[rows, frame], self._centre[s_star].to(dtype)) + fk_star.p[rows, frame]  # (B, 3)
            if self.use_hand_spheres:
                local = hand_local[s_hand] if hand_local.dim() == 2 else hand_local[rows, s_hand]
                c_hand = rotate(x[:, :3, :3], local) + x[:, :3, 3]
                point = torch.where(arm_closest[:, None], c_arm, c_hand)
            else:
                point = c_arm
            _, normal, _ = self.scene.query(point, grad=True)
            Jp = arm.tree.point_jacobian(fk_star, frame, c_arm, axes)[:, :3, :]  # (B, 3, n)
            g_arm = (Jp.transpose(-1, -2) @ normal.unsqueeze(-1)).squeeze(-1)
            dfdq = dfdq + torch.where(arm_closest[:, None], scale[:, None] * g_arm, torch.zeros_like(g_arm))
            if self.use_hand_spheres:
                lever = point - x[:, :3, 3]
                twist = torch.cat([normal, torch.linalg.cross(lever, normal)], dim=-1)
                dfdx = dfdx + torch.where(arm_closest[:, None], torch.zeros_like(twist), scale[:, None] * twist)
            if terms.d_self is not None and weights.self_collision_gradient:
                slope = (1.0 - a) * (-torch.sigmoid(-kappa * value.self_clearance))
                pair = _gather(terms.pair_self, branch)
                g_self = self._self.gradient(fk_star, terms.self_local, pair, arm.tree, axes)
                dfdq = dfdq + slope[:, None] * g_self
        dfdq_soft = torch.zeros_like(dfdq)
        if weights.use_joint and q_cur is not None and weights.lambda_s > 0:
            dfdq_soft = weights.lambda_s * (q_star - q_cur.to(q_star))
        lq2 = weights.lambda_q**2
        A = J.transpose(-1, -2) @ J + lq2 * torch.eye(arm.dof, dtype=dtype)
        # solve_ex: A is positive definite, and solve's error check is a side effect that keeps
        # torch.compile from caching the graph on disk (minutes of warm-up at every start)
        indirect = (J @ torch.linalg.solve_ex(A, torch.stack([dfdq, dfdq_soft], dim=-1)).result).transpose(-1, -2)
        value.grad_hard_twist = dfdx + indirect[:, 0]
        value.grad_soft_twist = indirect[:, 1]
        value.grad_twist = value.gradient_with(lam_c)
        _lap(laps, "gradient")
        return value


@dataclass
class BranchTerms:
    """The terms of f for B poses x K branches of their IK set before the arm's clearance."""

    q: torch.Tensor  # (B, K, n) the IK set
    fk: FkResult  # batch (B, K)
    e_p: torch.Tensor  # (B, K, 3) position error of the wrist
    e_r: torch.Tensor  # (B, K, 3) rotation error (rotation vector)
    over: torch.Tensor  # (B, K, n) joint-limit excess above
    under: torch.Tensor  # (B, K, n) and below
    f_reach: torch.Tensor  # (B, K)
    f_joint: torch.Tensor  # (B, K)
    lam_c: torch.Tensor  # (B,)
    hand_local: torch.Tensor | None  # the hand's sphere centres in the hand frame, (S, 3) or (B, S, 3)
    d_hand: torch.Tensor  # (B,) the hand's smallest clearance (+inf without hand spheres)
    s_hand: torch.Tensor  # (B,) the hand sphere attaining it
    branch_index: torch.Tensor  # (B, K) the solver's index of each branch (IkSolutions.branch_index)
    d_self: torch.Tensor | None = None  # (B, K) self_collision_pairs' clearance (use_self_collision)
    pair_self: torch.Tensor | None = None  # (B, K) the pair attaining it
    self_local: torch.Tensor | None = None  # the hand's sphere centres the pairs were placed with


def _possibly_lowest(more: torch.Tensor, bounds: tuple[torch.Tensor, torch.Tensor], lowest
                     ) -> tuple[torch.Tensor, torch.Tensor | None]:
    """The branches still to evaluate (B * K,) and the poses (B,) whose g + offset may be among the
    `count` lowest of lowest = (count, offset) (None: all poses, the branches unchanged). Of the B
    poses, the count with the lowest upper bound (g of the branch evaluated) + offset are at most the
    cut, and so is the count-th lowest g + offset: a pose whose lower bound + offset exceeds the cut
    (with a margin for rounding between the compiled graphs) is not among them. UR5 S1, the 8000 draws
    of a 1000-candidate request: 26,300 of 64,000 branches left to evaluate before this, 20-30 ms."""
    if lowest is None:
        return more, None
    count, offset = lowest
    lower, upper = bounds
    if count >= lower.shape[0]:
        return more, None
    cut = torch.kthvalue(torch.nan_to_num(upper + offset, nan=float("inf")), count).values
    exact = torch.nan_to_num(lower + offset, nan=float("-inf")) <= cut + 1e-9 * cut.abs() + 1e-12
    return more & exact.repeat_interleave(more.shape[0] // lower.shape[0]), exact


def _only_exact(value: ArmValue, exact: torch.Tensor | None) -> ArmValue:
    """value with f = +inf where it is not exact (_possibly_lowest)."""
    if exact is not None:
        value.f = torch.where(exact, value.f, torch.full_like(value.f, float("inf")))
    return value


def _costs(terms: BranchTerms, weights: CostWeights, d: torch.Tensor
           ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """f, f_c, f_colli of every branch for clearances d (B, K)."""
    a, kappa = weights.alpha, weights.kappa
    w_reach, w_colli = a * weights.use_reach, (1.0 - a) * weights.use_collision
    lam_s = weights.lambda_s * weights.use_joint
    f_colli = F.softplus(-kappa * d) / kappa  # = (1/k) log(1 + e^{kd}) - d, stably
    f_c = w_reach * terms.f_reach + w_colli * f_colli
    if terms.d_self is not None:  # the robot against itself, costed as the scene clearance
        f_c = f_c + w_colli * F.softplus(-kappa * terms.d_self) / kappa
    return terms.lam_c[:, None] * f_c + lam_s * terms.f_joint, f_c, f_colli

"""The IK solution set Q(x) that every solver returns, and helpers on joint angles."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

IK_ORDERS = ("solver", "nearest", "valid_first")  # the orders `IkSolutions.in_order` knows


@dataclass
class IkSolutions:
    """K candidate configurations per pose, in a fixed solver-defined order.

    q: (B, K, dof) joint angles. Unreachable poses still get a configuration per branch
       (the solver's nearest approximation), so downstream costs stay finite.
    exact: (B, K) the solver reached the pose (closed-form arguments were in range, or
       the numeric residual is below tolerance).
    within_limits: (B, K) every joint inside its limits.
    solver_index: (B, K) long, the solver's index of each entry once the set is reordered
       (`in_order`); None in the solver's own order. A branch keeps its identity by this index:
       the position of a branch in a reordered set changes with the pose.
    """

    q: torch.Tensor
    exact: torch.Tensor
    within_limits: torch.Tensor
    solver_index: torch.Tensor | None = None

    @property
    def valid(self) -> torch.Tensor:
        return self.exact & self.within_limits

    @property
    def branch_index(self) -> torch.Tensor:
        """(B, K) the solver's index of each entry (0..K-1 in every row in the solver's order)."""
        if self.solver_index is not None:
            return self.solver_index
        B, K = self.exact.shape
        return torch.arange(K).expand(B, K)

    def position_of(self, branch: torch.Tensor) -> torch.Tensor:
        """(B,) the position in this set of the solver's branch `branch` (B,) of each pose."""
        if self.solver_index is None:
            return branch
        return (self.solver_index == branch[:, None]).to(torch.int8).argmax(dim=1)

    def in_order(self, order: str, q_ref: torch.Tensor) -> IkSolutions:
        """The set in the order that SamplerOptions.ik_order names: "solver" (as returned),
        "nearest" (nearest_first) or "valid_first"."""
        if order == "solver":
            return self
        if order == "nearest":
            return self.nearest_first(q_ref)
        if order == "valid_first":
            return self.valid_first()
        raise ValueError(f"unknown IK order '{order}' (known: {', '.join(IK_ORDERS)})")

    def nearest_first(self, q_ref: torch.Tensor) -> IkSolutions:
        """The set reordered per pose by squared joint distance to q_ref ((B, n) or (n,)), nearest
        first: the order of an IK that returns its solutions by distance to its seed, in which a
        branch's index changes with the pose (the paper's "varying order", its IK-count ablation)."""
        q = self.q
        dist = ((q - q_ref.to(q).expand(q.shape[0], q.shape[-1])[:, None]) ** 2).sum(-1)
        return self.reordered(dist.argsort(dim=1, stable=True))

    def valid_first(self) -> IkSolutions:
        """The set reordered per pose with the valid branches (exact, inside the limits) first, each
        group in the solver's order: the order of an IK that returns its valid solutions only, in
        which the first K change as branches leave or enter the valid set."""
        return self.reordered((~self.valid).to(torch.int64).argsort(dim=1, stable=True))

    def reordered(self, order: torch.Tensor) -> IkSolutions:
        """The branches of each pose in the order `order` (B, K), indices into this set; each entry
        keeps its solver index (solver_index)."""
        return IkSolutions(self.q.gather(1, order[..., None].expand_as(self.q)), self.exact.gather(1, order),
                           self.within_limits.gather(1, order), self.branch_index.gather(1, order))


def wrap_to_pi(q: torch.Tensor) -> torch.Tensor:
    """Angles to [-pi, pi)."""
    return torch.remainder(q + math.pi, 2.0 * math.pi) - math.pi


def within_limits(q: torch.Tensor, lower: torch.Tensor, upper: torch.Tensor, tol: float = 1e-9) -> torch.Tensor:
    lower, upper = lower.to(q), upper.to(q)
    return ((q >= lower - tol) & (q <= upper + tol)).all(dim=-1)


def shift_toward(q: torch.Tensor, q_ref: torch.Tensor, lower: torch.Tensor, upper: torch.Tensor) -> torch.Tensor:
    """Per joint, add the multiple of 2*pi that brings q closest to q_ref while staying in limits.

    Revolute joints of arms like the UR5 span [-2pi, 2pi]; the same pose has two joint
    values there and joint proximity must compare against the nearer one.
    """
    lower, upper = lower.to(q), upper.to(q)
    shifted = q + 2.0 * math.pi * torch.round((q_ref - q) / (2.0 * math.pi))
    ok = (shifted >= lower) & (shifted <= upper)
    return torch.where(ok, shifted, q)


def fit_into_limits(q: torch.Tensor, lower: torch.Tensor, upper: torch.Tensor) -> torch.Tensor:
    """Per joint, the representative q + 2*pi*k (k in -1, 0, 1) that lies inside the limits, if any."""
    lower, upper = lower.to(q), upper.to(q)
    out = q
    for k in (1.0, -1.0):
        shifted = q + 2.0 * math.pi * k
        inside = (out >= lower) & (out <= upper)
        out = torch.where(~inside & (shifted >= lower) & (shifted <= upper), shifted, out)
    return out

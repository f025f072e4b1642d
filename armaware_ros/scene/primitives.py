"""Exact signed distances and their gradients for primitive shapes in their own frame.

Every function takes points p (..., M, 3) already expressed in the frames of M shapes of
one kind and the shape parameters (M, ...), and returns distance (..., M) and, when
`grad` is set, the gradient (..., M, 3) in the shape frame (else None). Negative
distance = inside. The distance is built from differentiable torch operations, so
autograd through it agrees with the analytic gradient wherever the distance is smooth.

Shape frames: box centred with axes along its edges; cylinder and capsule centred with
the axis along z; plane through the origin with normal +z, the half-space z < 0 solid.
"""

from __future__ import annotations

import torch

_EPS = 1e-12


def _norm(v: torch.Tensor) -> torch.Tensor:
    # sqrt(x + eps^2) keeps autograd finite at the origin, where the distance has a kink.
    return (v * v).sum(dim=-1).add(_EPS * _EPS).sqrt()


def _unit(v: torch.Tensor, norm: torch.Tensor, fallback_axis: int = 2) -> torch.Tensor:
    fallback = torch.zeros_like(v)
    fallback[..., fallback_axis] = 1.0
    return torch.where((norm > 1e-9).unsqueeze(-1), v / norm.unsqueeze(-1), fallback)


def sphere_sdf(p: torch.Tensor, radius: torch.Tensor, grad: bool = True):
    r = _norm(p)
    return r - radius, (_unit(p, r) if grad else None)


def _box_nd(q_abs: torch.Tensor, half: torch.Tensor, grad: bool):
    """Signed distance of |p| to an axis-aligned box of half extents, and d/d|p|."""
    q = q_abs - half
    outside_vec = q.clamp_min(0.0)
    outside = _norm(outside_vec) - _EPS
    inside_max, inside_arg = q.max(dim=-1)
    d = outside + inside_max.clamp_max(0.0)
    if not grad:
        return d, None
    inside_dir = torch.nn.functional.one_hot(inside_arg, q.shape[-1]).to(q)
    outside_dir = outside_vec / (outside + _EPS).clamp_min(1e-9).unsqueeze(-1)
    return d, torch.where((inside_max > 0.0).unsqueeze(-1), outside_dir, inside_dir)


def box_sdf(p: torch.Tensor, half_extents: torch.Tensor, grad: bool = True):
    d, g = _box_nd(p.abs(), half_extents, grad)
    return d, (g * torch.where(p >= 0, 1.0, -1.0).to(p) if grad else None)


def cylinder_sdf(p: torch.Tensor, radius: torch.Tensor, half_length: torch.Tensor, grad: bool = True):
    rho = _norm(p[..., :2])
    q = torch.stack([rho, p[..., 2].abs()], dim=-1)
    d, g2 = _box_nd(q, torch.stack([radius.expand_as(rho), half_length.expand_as(rho)], dim=-1), grad)
    if not grad:
        return d, None
    radial = torch.cat([p[..., :2], torch.zeros_like(p[..., :1])], dim=-1)
    radial_dir = _unit(radial, rho, fallback_axis=0)
    z_sign = torch.where(p[..., 2] >= 0, 1.0, -1.0).to(p)
    g = g2[..., :1] * radial_dir
    g = torch.cat([g[..., :2], (g2[..., 1] * z_sign).unsqueeze(-1)], dim=-1)
    return d, g


def capsule_sdf(p: torch.Tensor, radius: torch.Tensor, half_length: torch.Tensor, grad: bool = True):
    """Capsule: the points within `radius` of the segment z in [-half_length, half_length]."""
    z = torch.maximum(torch.minimum(p[..., 2], half_length), -half_length)
    offset = torch.cat([p[..., :2], (p[..., 2] - z).unsqueeze(-1)], dim=-1)
    dist = _norm(offset)
    return dist - radius, (_unit(offset, dist, fallback_axis=0) if grad else None)


def plane_sdf(p: torch.Tensor, grad: bool = True):
    if not grad:
        return p[..., 2], None
    g = torch.zeros_like(p)
    g[..., 2] = 1.0
    return p[..., 2], g

"""From a twist gradient at a wrist pose to the gradient in the model's normalized 9-D vector.

The diffusion model works in v = [(p - c) / s, r6(R)] (armaware_ros.model.normalization).
A gradient dg/dxi in twist form (v_lin, w; see arm_value.py) is pulled back through the
map v -> T(v) of `PoseNormalizer.to_matrix` (Gram-Schmidt on the 6-D part) by
differentiating the first-order surrogate

    s(v) = g_p . p(v) + g_w . vee(skew(R(v) R0^T)),   vee(skew(A)) = 1/2 [A32 - A23, A13 - A31, A21 - A12]

whose differential at v0 equals dg = g_p . dp + g_w . dw for dw the world-frame rotation
increment, so ds/dv at v0 is exactly dg/dv (the paper's "gradient conversion").

`palm_point_nullspace` projects a twist gradient onto the null space of the task "keep a
palm point fixed in the base frame" (paper Appendix A-C): the twists that leave the point
where it is rotate the hand about it and do not move it.
"""

from __future__ import annotations

import torch

from armaware_ros.geometry.twist import skew
from armaware_ros.model.normalization import PoseNormalizer


def twist_to_vector_gradient(grad_twist: torch.Tensor, v: torch.Tensor, normalizer: PoseNormalizer) -> torch.Tensor:
    """grad_twist (B, 6) at the poses of normalized vectors v (B, 9) -> dg/dv (B, 9), in v's dtype."""
    with torch.inference_mode(False), torch.enable_grad():
        vv = v.detach().clone().requires_grad_(True)
        T = normalizer.to_matrix(vv)
        R = T[:, :3, :3]
        A = R @ R.detach().transpose(-1, -2)
        rot = 0.5 * torch.stack([A[:, 2, 1] - A[:, 1, 2], A[:, 0, 2] - A[:, 2, 0], A[:, 1, 0] - A[:, 0, 1]], dim=-1)
        g = grad_twist.detach().to(vv.dtype)
        s = (g[:, :3] * T[:, :3, 3]).sum() + (g[:, 3:] * rot).sum()
        (grad,) = torch.autograd.grad(s, vv)
    return grad.detach()


def palm_point_nullspace(grad_twist: torch.Tensor, wrist: torch.Tensor, palm_point: torch.Tensor) -> torch.Tensor:
    """Project grad_twist (B, 6) onto the null space of d(palm point)/d(xi).

    wrist (B, 4, 4) poses, palm_point (3,) in the hand's base frame. The point's velocity
    is A xi with A = [I, -[c - p]x]; the projector is I - A^T (A A^T)^-1 A.
    """
    c = wrist[:, :3, :3] @ palm_point.to(wrist) + wrist[:, :3, 3]
    r = c - wrist[:, :3, 3]
    B = grad_twist.shape[0]
    eye = torch.eye(3, dtype=grad_twist.dtype).expand(B, 3, 3)
    A = torch.cat([eye, -skew(r).to(grad_twist)], dim=-1)  # (B, 3, 6)
    AAt = A @ A.transpose(-1, -2)
    correction = A.transpose(-1, -2) @ torch.linalg.solve(AAt, (A @ grad_twist.unsqueeze(-1)))
    return grad_twist - correction.squeeze(-1)


def twist_step(grad_twist: torch.Tensor, gain: float, length_m: float, max_m: float | None,
               max_rad: float | None) -> torch.Tensor:
    """A descent step in metric pose units from a twist gradient (B, 6): the steepest descent
    direction of g under the metric |dp|^2 + length^2 |dw|^2, i.e. xi = -gain (G_p, G_w / length^2),
    then translation and rotation clipped separately to max_m (m) and max_rad (rad)."""
    lin = -gain * grad_twist[:, :3]
    ang = -gain * grad_twist[:, 3:] / length_m**2
    return torch.cat([clip_norm(lin, max_m), clip_norm(ang, max_rad)], dim=-1)


def gradient_at_pivot(grad_twist: torch.Tensor, wrist: torch.Tensor, pivot: torch.Tensor) -> torch.Tensor:
    """A twist gradient (B, 6) at the wrist origin -> the same gradient for twists about a pivot
    point (3,) or (B, 3): a rotation w about the pivot moves the wrist origin by w x (p - pivot),
    so dg/dw_pivot = G_w + (p - pivot) x G_p; the translation part is unchanged."""
    r = wrist[:, :3, 3] - pivot.to(wrist)
    return torch.cat([grad_twist[:, :3], grad_twist[:, 3:] + torch.linalg.cross(r, grad_twist[:, :3])], dim=-1)


def apply_twist(x: torch.Tensor, xi: torch.Tensor, pivot: torch.Tensor | None = None) -> torch.Tensor:
    """Poses x (B, 4, 4) moved by twists xi = (v, w) (B, 6) about a pivot point (default: each
    wrist origin): R' = Exp(w) R, p' = pivot + Exp(w) (p - pivot) + v."""
    from pytorch_kinematics import transforms as pkt

    E = pkt.so3_exp_map(xi[:, 3:].to(x))
    p = x[:, :3, 3]
    c = p if pivot is None else pivot.to(x).expand_as(p)
    out = x.clone()
    out[:, :3, :3] = E @ x[:, :3, :3]
    out[:, :3, 3] = c + (E @ (p - c).unsqueeze(-1)).squeeze(-1) + xi[:, :3].to(x)
    return out


def twist_step_to_vector(xi: torch.Tensor, v: torch.Tensor, normalizer: PoseNormalizer,
                         pivot: torch.Tensor | None = None) -> torch.Tensor:
    """The change of the normalized vectors v (B, 9) when their poses move by the twists xi (B, 6)
    (about `pivot`, see apply_twist): vec(move(T(v))) - vec(T(v)), exact, in v's dtype."""
    T = normalizer.to_matrix(v.double())
    return (normalizer.to_vector(apply_twist(T, xi.double(), pivot)) - normalizer.to_vector(T)).to(v.dtype)


def guidance_pose_step(grad_twist: torch.Tensor, v: torch.Tensor, centroid: torch.Tensor, scale: float, gain: float,
                       length_m: float, max_m: float | None, max_rad: float | None, about_object: bool) -> torch.Tensor:
    """The guided sampler's step in pose units as a change of v (B, 9): the twist gradient
    (B, 6) at the poses of v (normalizer of `centroid`, `scale`), taken about the object's
    centroid (about_object) or each wrist origin, turned into the clipped descent twist
    (twist_step) and applied exactly. Rows with a non-finite step get none. Plain tensor
    arguments, so that torch.compile takes it as one graph (SamplingContext.pose_step)."""
    normalizer = PoseNormalizer(centroid, scale)
    pivot = None
    if about_object:
        pivot = centroid.double()
        grad_twist = gradient_at_pivot(grad_twist, normalizer.to_matrix(v).double(), pivot)
    xi = twist_step(grad_twist, gain, length_m, max_m, max_rad)
    xi = torch.where(torch.isfinite(xi).all(dim=-1, keepdim=True), xi, torch.zeros_like(xi))
    dv = twist_step_to_vector(xi, v, normalizer, pivot)
    return torch.where(torch.isfinite(dv).all(dim=-1, keepdim=True), dv, torch.zeros_like(dv))


def clip_norm(grad: torch.Tensor, max_norm: float | None) -> torch.Tensor:
    """Scale each row of grad (B, D) down to at most max_norm (None: unchanged)."""
    if max_norm is None:
        return grad
    norm = grad.norm(dim=-1, keepdim=True)
    return grad * torch.clamp(max_norm / norm.clamp_min(1e-12), max=1.0)

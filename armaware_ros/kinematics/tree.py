"""Batched forward kinematics and Jacobians of a kinematic tree parsed from a URDF.

Vectorized over configurations; the only Python loop runs over the tree's frames
(a handful), never over samples. Chosen over pytorch-kinematics by measurement
(docs/constraints.md): same results to 1e-12 in float64, several times faster for
the batch sizes guidance uses, and it exposes the per-joint axes that the point
Jacobians of the sphere model need.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import torch

from armaware_ros.compiled import CompiledFunction
from armaware_ros.kinematics.urdf import MOVABLE_JOINT_TYPES, Joint, Urdf


@dataclass
class FkResult:
    """World (root) frame rotations R (..., F, 3, 3) and origins p (..., F, 3) of every frame."""

    R: torch.Tensor
    p: torch.Tensor

    def matrix(self, frame: int | None = None) -> torch.Tensor:
        R = self.R if frame is None else self.R[..., frame, :, :]
        p = self.p if frame is None else self.p[..., frame, :]
        T = torch.zeros(*R.shape[:-2], 4, 4, dtype=R.dtype, device=R.device)
        T[..., :3, :3] = R
        T[..., :3, 3] = p
        T[..., 3, 3] = 1.0
        return T


def mat_mat(A: torch.Tensor, B: torch.Tensor) -> torch.Tensor:
    """A @ B for (..., 3, 3) as a broadcast product and sum: torch.compile fuses it with its
    neighbours, where a matmul is a separate library call (about 20 us each on this CPU)."""
    return (A.unsqueeze(-1) * B.unsqueeze(-3)).sum(-2)


def rotate(A: torch.Tensor, v: torch.Tensor, fusible: bool = False) -> torch.Tensor:
    """A @ v for matrices (..., 3, 3) and vectors (..., 3); fusible: as an elementwise sum (see mat_mat)."""
    if fusible:
        return (A * v.unsqueeze(-2)).sum(-1)
    return (A @ v.unsqueeze(-1)).squeeze(-1)


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class KinematicTree:
    """Frames: the root link, then the child link of each joint in `joints` (parents first)."""

    def __init__(self, urdf: Urdf, root: str, joints: list[Joint], joint_names: list[str] | None = None):
        self.root = root
        self.frame_names = [root] + [j.child for j in joints]
        index = {name: i for i, name in enumerate(self.frame_names)}
        movable = [j for j in joints if j.type in MOVABLE_JOINT_TYPES]
        if joint_names is None:
            joint_names = [j.name for j in movable]
        if sorted(joint_names) != sorted(j.name for j in movable):
            raise ValueError(f"joint_names {joint_names} do not match the movable joints {[j.name for j in movable]}")
        self.joint_names = list(joint_names)
        q_index = {name: i for i, name in enumerate(self.joint_names)}
        self.lower = torch.tensor([next(j.lower for j in movable if j.name == n) for n in self.joint_names],
                                  dtype=torch.float64)
        self.upper = torch.tensor([next(j.upper for j in movable if j.name == n) for n in self.joint_names],
                                  dtype=torch.float64)

        F = len(self.frame_names)
        self._parent = [-1] + [index[j.parent] for j in joints]
        self._q = [-1] + [q_index.get(j.name, -1) for j in joints]
        self._prismatic = [False] + [j.type == "prismatic" for j in joints]
        origins = np.stack([np.eye(4)] + [j.origin for j in joints])
        axes = np.stack([np.array([0.0, 0.0, 1.0])] + [j.axis for j in joints])
        K = np.stack([_skew(a) for a in axes])
        # Joints about a coordinate axis (all of UR, Panda, Allegro) rotate two columns of the
        # frame in place, much cheaper than a batched 3x3 product: (i, j, sign) per frame.
        self._column_pair: list[tuple[int, int, float] | None] = [None]
        for a in axes[1:]:
            k = int(np.argmax(np.abs(a)))
            if abs(abs(a[k]) - 1.0) < 1e-12:
                i, j = [(1, 2), (2, 0), (0, 1)][k]
                self._column_pair.append((i, j, float(np.sign(a[k]))))
            else:
                self._column_pair.append(None)
        self._origin_identity = [bool(np.allclose(o[:3, :3], np.eye(3))) for o in origins]
        self._origin_R = torch.tensor(origins[:, :3, :3])
        self._origin_t = torch.tensor(origins[:, :3, 3])
        self._axis = torch.tensor(axes)
        self._K = torch.tensor(K)
        self._K2 = torch.tensor(K @ K)
        # joint_frame[j]: the frame whose motion joint j drives; ancestors[f, j]: joint j moves frame f.
        n = len(self.joint_names)
        self.joint_frame = [0] * n
        for f in range(1, F):
            if self._q[f] >= 0:
                self.joint_frame[self._q[f]] = f
        ancestors = np.zeros((F, n), dtype=bool)
        for f in range(1, F):
            ancestors[f] = ancestors[self._parent[f]]
            if self._q[f] >= 0:
                ancestors[f, self._q[f]] = True
        self.ancestors = torch.tensor(ancestors)
        self._cache: dict[tuple, tuple] = {}
        # Filled here for the CPU dtypes in use rather than on first use: a compiled caller's trace
        # that inserts the entry guards on its absence, so the next call recompiles (one of the
        # cloud fit's three recompilations, ~6.5 s each, in every fresh process; the other two
        # came from view inputs, see HandCloudFit._depth).
        for dtype in (torch.float32, torch.float64):
            self._constants(dtype, torch.device("cpu"))
        self._compiled = CompiledFunction(functools.partial(self.forward, fusible=True), "the forward kinematics")
        # (dof,) bool; built here, not on first use, for the same reason as the constants above
        self._prismatic_joints = torch.tensor([self._prismatic[f] for f in self.joint_frame], dtype=torch.bool)

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    def frame_index(self, name: str) -> int:
        try:
            return self.frame_names.index(name)
        except ValueError:
            raise ValueError(f"unknown link '{name}'; known: {self.frame_names}") from None

    def _constants(self, dtype: torch.dtype, device: torch.device) -> tuple:
        key = (dtype, device)
        if key not in self._cache:
            self._cache[key] = tuple(
                t.to(dtype=dtype, device=device)
                for t in (self._origin_R, self._origin_t, self._axis, self._K, self._K2, self.ancestors)
            )
        return self._cache[key]

    def forward(self, q: torch.Tensor, fusible: bool = False) -> FkResult:
        """q (..., dof) -> FkResult with R (..., F, 3, 3), p (..., F, 3) in the root frame.

        fusible: 3x3 products as elementwise sums (for torch.compile; slower eager, and equal to
        the matmul form to float rounding, not bit for bit)."""
        if q.shape[-1] != self.dof:
            raise ValueError(f"expected {self.dof} joint values, got shape {tuple(q.shape)}")
        oR, ot, axis, K, K2, _ = self._constants(q.dtype, q.device)
        batch = q.shape[:-1]
        mm = mat_mat if fusible else torch.matmul
        eye = torch.eye(3, dtype=q.dtype, device=q.device).expand(*batch, 3, 3)
        Rs, ps = [eye], [torch.zeros(*batch, 3, dtype=q.dtype, device=q.device)]
        for f in range(1, len(self.frame_names)):
            Rp, pp = Rs[self._parent[f]], ps[self._parent[f]]
            R = Rp if self._origin_identity[f] else mm(Rp, oR[f])
            p = pp + rotate(Rp, ot[f], fusible)
            qi = self._q[f]
            if qi >= 0:
                angle = q[..., qi, None, None]
                if self._prismatic[f]:
                    p = p + angle[..., 0] * rotate(R, axis[f], fusible)
                elif self._column_pair[f] is not None:
                    # R Rot_k(t): columns i, j turn by t about column k (sign: axis direction).
                    i, j, sign = self._column_pair[f]
                    c, s = torch.cos(q[..., qi, None]), sign * torch.sin(q[..., qi, None])
                    ci, cj = R[..., :, i], R[..., :, j]
                    cols = [R[..., :, 0], R[..., :, 1], R[..., :, 2]]
                    cols[i], cols[j] = c * ci + s * cj, c * cj - s * ci
                    R = torch.stack(cols, dim=-1)
                else:
                    R = mm(R, eye + torch.sin(angle) * K[f] + (1.0 - torch.cos(angle)) * K2[f])
            Rs.append(R)
            ps.append(p)
        return FkResult(torch.stack(Rs, dim=-3), torch.stack(ps, dim=-2))

    def compiled_forward(self, q: torch.Tensor) -> FkResult:
        """`forward` through torch.compile: the same numbers with a fraction of the per-operation
        overhead that dominates small batches (the hand's 21 frames for 40 candidates: 2.7 ->
        0.8 ms). Compiles on first use (10-30 s here, cached on disk by torch); if compiling
        fails, warns once and stays with `forward`."""
        return self._compiled(q)

    def joint_axes(self, fk: FkResult, fusible: bool = False) -> tuple[torch.Tensor, torch.Tensor]:
        """World axis z (..., dof, 3) and a point o (..., dof, 3) on each joint axis (fusible: see forward)."""
        _, _, axis, _, _, _ = self._constants(fk.R.dtype, fk.R.device)
        idx = self.joint_frame
        z = rotate(fk.R[..., idx, :, :], axis[idx], fusible)
        return z, fk.p[..., idx, :]

    def point_jacobian(self, fk: FkResult, frame: torch.Tensor | int, point: torch.Tensor,
                       axes: tuple[torch.Tensor, torch.Tensor] | None = None) -> torch.Tensor:
        """Geometric Jacobian (..., 6, dof) of a world point rigidly attached to `frame`.

        Rows: linear velocity of the point (3), then angular velocity of the frame (3), both
        in the root frame. `frame` is an int or a per-sample index tensor of shape (...).
        axes: joint_axes(fk), when several Jacobians are taken at the same configurations.
        """
        _, _, _, _, _, ancestors = self._constants(fk.R.dtype, fk.R.device)
        z, o = self.joint_axes(fk) if axes is None else axes
        mask = ancestors[frame].to(fk.R.dtype)  # (..., dof)
        prismatic = self._prismatic_joints.to(fk.R.device)
        lin = torch.where(prismatic[:, None], z, torch.linalg.cross(z, point.unsqueeze(-2) - o))
        ang = torch.where(prismatic[:, None], torch.zeros_like(z), z)
        return torch.cat([lin, ang], dim=-1).transpose(-1, -2) * mask.unsqueeze(-2)

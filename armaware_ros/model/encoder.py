"""PointNet++-style set-abstraction encoder for partial object clouds (CPU, plain torch).

Input: (B, N, 3) clouds already normalized by `PoseNormalizer.normalize_points` (centred
on the cloud centroid, in units of the translation scale). Two set-abstraction levels
(farthest-point sampling of centres, k-nearest-neighbour grouping, a shared point MLP on
the neighbours' relative coordinates and features, max pooling) and a global level give
one feature vector per cloud. MinkowskiEngine (the paper's sparse U-Net) is unavailable
here; this is the classic PointNet++ SSG layout, sized for the CPU speed budget.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn


def farthest_point_sample(points: torch.Tensor, count: int) -> torch.Tensor:
    """Indices (B, count) of a farthest-point subset of (B, N, 3) points.

    Deterministic: the first index is the point farthest from the cloud centroid, so the
    result does not depend on the order of the input points (up to ties).
    """
    B, N, _ = points.shape
    if count > N:
        raise ValueError(f"cannot pick {count} farthest points out of {N}")
    centroid = points.mean(dim=1, keepdim=True)
    farthest = ((points - centroid) ** 2).sum(-1).argmax(dim=1)
    if B == 1 and points.device.type == "cpu" and not points.requires_grad:
        # One cloud (inference): the same loop in numpy, whose per-call cost is a fraction of
        # torch's; 2048 -> 512 points takes 49 ms in torch on this CPU. Same arithmetic, same
        # first-maximum tie rule, so the same indices (test_model checks this).
        return torch.from_numpy(_farthest_point_loop(points[0].numpy(), int(farthest[0]), count))[None]
    idx = torch.empty(B, count, dtype=torch.long, device=points.device)
    min_d2 = torch.full((B, N), float("inf"), dtype=points.dtype, device=points.device)
    rows = torch.arange(B, device=points.device)
    for i in range(count):
        idx[:, i] = farthest
        d2 = ((points - points[rows, farthest].unsqueeze(1)) ** 2).sum(-1)
        min_d2 = torch.minimum(min_d2, d2)
        farthest = min_d2.argmax(dim=1)
    return idx


def _farthest_point_loop(points: np.ndarray, first: int, count: int) -> np.ndarray:
    x, y, z = (np.ascontiguousarray(points[:, k]) for k in range(3))
    idx = np.empty(count, dtype=np.int64)
    min_d2 = np.full(points.shape[0], np.inf, dtype=points.dtype)
    dx, dy, dz = np.empty_like(x), np.empty_like(y), np.empty_like(z)
    farthest = first
    for i in range(count):
        idx[i] = farthest
        np.subtract(x, x[farthest], out=dx)
        np.subtract(y, y[farthest], out=dy)
        np.subtract(z, z[farthest], out=dz)
        dx *= dx
        dy *= dy
        dz *= dz
        dx += dy
        dx += dz  # (dx^2 + dy^2) + dz^2: torch's order of the sum over the last axis
        np.minimum(min_d2, dx, out=min_d2)
        farthest = int(min_d2.argmax())
    return idx


def gather_points(values: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """values (B, N, C), idx (B, ...) -> (B, ..., C)."""
    B = values.shape[0]
    flat = idx.reshape(B, -1)
    out = torch.gather(values, 1, flat.unsqueeze(-1).expand(-1, -1, values.shape[-1]))
    return out.reshape(*idx.shape, values.shape[-1])


def point_mlp(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:], strict=True):
        layers += [nn.Linear(a, b), nn.ReLU()]
    return nn.Sequential(*layers)


@dataclass
class Grouping:
    """Which points the set-abstraction levels pool: centre and neighbour indices.

    It depends only on the distances between points, so it is invariant to rotations and
    translations of the cloud: training computes it once per cloud and reuses it under
    yaw augmentation.
    """

    centres1: torch.Tensor  # (B, M1) into the input points
    groups1: torch.Tensor  # (B, M1, k1) into the input points
    centres2: torch.Tensor  # (B, M2) into the level-1 centres
    groups2: torch.Tensor  # (B, M2, k2) into the level-1 centres

    def __getitem__(self, idx) -> Grouping:
        return Grouping(self.centres1[idx], self.groups1[idx], self.centres2[idx], self.groups2[idx])

    def long(self) -> Grouping:
        return Grouping(self.centres1.long(), self.groups1.long(), self.centres2.long(), self.groups2.long())

    def to(self, dtype: torch.dtype) -> Grouping:
        return Grouping(self.centres1.to(dtype), self.groups1.to(dtype), self.centres2.to(dtype),
                        self.groups2.to(dtype))

    @staticmethod
    def cat(parts: list[Grouping]) -> Grouping:
        return Grouping(*(torch.cat([getattr(p, f) for p in parts]) for f in
                          ("centres1", "groups1", "centres2", "groups2")))


def centres_and_groups(xyz: torch.Tensor, centres: int, neighbours: int) -> tuple[torch.Tensor, torch.Tensor]:
    """FPS centre indices (B, M) and their k nearest neighbours (B, M, k) in (B, N, 3) points."""
    centre_idx = farthest_point_sample(xyz, centres)
    d2 = torch.cdist(gather_points(xyz, centre_idx), xyz)
    k = min(neighbours, xyz.shape[1])
    return centre_idx, d2.topk(k, dim=-1, largest=False).indices


class SetAbstraction(nn.Module):
    """One PointNet++ level: shared MLP over each centre's neighbours, max pooled."""

    def __init__(self, centres: int, neighbours: int, in_features: int, mlp: list[int]):
        super().__init__()
        self.centres = centres
        self.neighbours = neighbours
        self.mlp = point_mlp([in_features + 3, *mlp])
        self.out_features = mlp[-1]

    def forward(
        self, xyz: torch.Tensor, features: torch.Tensor | None, centre_idx: torch.Tensor, group_idx: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        centres = gather_points(xyz, centre_idx)  # (B, M, 3)
        grouped = gather_points(xyz, group_idx) - centres.unsqueeze(2)
        if features is not None:
            grouped = torch.cat([grouped, gather_points(features, group_idx)], dim=-1)
        return centres, self.mlp(grouped).max(dim=2).values


class PointCloudEncoder(nn.Module):
    """(B, N, 3) normalized clouds -> (B, feature_dim) global features."""

    def __init__(
        self,
        input_points: int = 512,
        feature_dim: int = 256,
        sa1: tuple[int, int, list[int]] = (128, 16, [32, 64]),
        sa2: tuple[int, int, list[int]] = (32, 16, [64, 128]),
        global_mlp: list[int] | None = None,
    ):
        super().__init__()
        self.input_points = input_points
        self.feature_dim = feature_dim
        self.sa1 = SetAbstraction(sa1[0], sa1[1], 0, list(sa1[2]))
        self.sa2 = SetAbstraction(sa2[0], sa2[1], self.sa1.out_features, list(sa2[2]))
        sizes = [self.sa2.out_features + 3, *(global_mlp or [256])]
        self.global_mlp = point_mlp(sizes)
        self.head = nn.Linear(sizes[-1], feature_dim)

    @torch.no_grad()
    def grouping(self, points: torch.Tensor) -> Grouping:
        """The centre / neighbour indices of both levels for (B, N, 3) points."""
        c1, g1 = centres_and_groups(points, self.sa1.centres, self.sa1.neighbours)
        c2, g2 = centres_and_groups(gather_points(points, c1), self.sa2.centres, self.sa2.neighbours)
        return Grouping(c1, g1, c2, g2)

    def forward(self, points: torch.Tensor, grouping: Grouping | None = None) -> torch.Tensor:
        if points.dim() != 3 or points.shape[-1] != 3:
            raise ValueError(f"expected (B, N, 3) points, got {tuple(points.shape)}")
        g = (grouping if grouping is not None else self.grouping(points)).long()
        xyz, feats = self.sa1(points, None, g.centres1, g.groups1)
        xyz, feats = self.sa2(xyz, feats, g.centres2, g.groups2)
        pooled = self.global_mlp(torch.cat([xyz, feats], dim=-1)).max(dim=1).values
        return self.head(pooled)

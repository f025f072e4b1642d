"""Exact smallest sphere clearance d = min_s (SDF(c_s) - r_s), evaluated on few spheres.

Spheres are grouped (per link, long links split into chunks of at most `max_group`
spheres; hand spheres per finger and palm chunks), each group bounded by one sphere.
Because a signed distance field is 1-Lipschitz, SDF(C) - R is a lower bound of every
member's clearance. Per configuration the group with the smallest bound is evaluated
exactly first; only the groups whose bound is below that value can hold the minimum,
and only those are evaluated next. The result equals the brute-force minimum over all
spheres (test_constraints checks this) at a fraction of the SDF queries.

With a cap c, clearances are reported as min(d, c) and groups whose bound is at least c
are never evaluated: far from every obstacle nothing but the group bounds is computed.
The collision cost at the cap, softplus(kappa c) / kappa - c ~ exp(-kappa c) / kappa, is
the largest error this can cause in f (about 1e-10 for the default c = 20 / kappa).
"""

from __future__ import annotations

import torch

from armaware_ros.constraints.robot_spheres import RobotSpheres
from armaware_ros.kinematics.tree import FkResult
from armaware_ros.scene.scene import Scene


def _chunks_along_principal_axis(indices: list[int], centres: torch.Tensor, max_group: int) -> list[list[int]]:
    if len(indices) <= max_group:
        return [indices]
    pts = centres[indices]
    centred = pts - pts.mean(dim=0)
    axis = torch.linalg.svd(centred, full_matrices=False).Vh[0]
    order = torch.argsort(centred @ axis).tolist()
    n_chunks = -(-len(indices) // max_group)
    size = -(-len(indices) // n_chunks)
    ordered = [indices[i] for i in order]
    return [ordered[i:i + size] for i in range(0, len(ordered), size)]


class GroupedClearance:
    def __init__(self, spheres: RobotSpheres, max_group: int = 12):
        self.spheres = spheres
        arm = spheres.arm
        groups: list[list[int]] = []
        arm_centres = spheres.arm_centre
        for frame in torch.unique(spheres.arm_frame).tolist():
            idx = (spheres.arm_frame == frame).nonzero().flatten().tolist()
            groups += _chunks_along_principal_axis(idx, arm_centres, max_group)
        self.num_arm_groups = len(groups)
        if spheres.num_hand:
            hand = arm.hand
            open_centres = hand.sphere_centres(None)
            parent = {name: hand.tree.frame_names[hand.tree._parent[i]] for i, name in enumerate(hand.tree.frame_names)
                      if i > 0}
            root = hand.tree.frame_names[0]

            def finger(link: str) -> str:
                while link != root and parent[link] != root:
                    link = parent[link]
                return link

            by_finger: dict[str, list[int]] = {}
            for i, link in enumerate(hand.spheres.link_names):
                by_finger.setdefault(finger(link), []).append(i)
            for idx in by_finger.values():
                chunks = _chunks_along_principal_axis(idx, open_centres, max_group)
                groups += [[spheres.num_arm + i for i in chunk] for chunk in chunks]
        width = max(len(g) for g in groups)
        self.member = torch.tensor([g + [g[0]] * (width - len(g)) for g in groups], dtype=torch.long)  # (G, M)
        self.num_groups = len(groups)
        arm_members = self.member[: self.num_arm_groups]
        self.arm_group_frame = spheres.arm_frame[arm_members[:, 0]]
        centre, radius = self._bounds(arm_centres[arm_members], spheres.radius[arm_members])
        self.arm_group_centre, self.arm_group_radius = centre, radius

    @staticmethod
    def _bounds(centres: torch.Tensor, radii: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Bounding sphere (mean centre, enclosing radius) of member spheres (..., M, 3), (..., M)."""
        mid = centres.mean(dim=-2)
        return mid, ((centres - mid.unsqueeze(-2)).norm(dim=-1) + radii).amax(dim=-1)

    def local_table(self, hand_local: torch.Tensor, dtype: torch.dtype) -> torch.Tensor:
        """(B', S, 3) sphere centres in their frames; B' = 1 when the hand pose is shared."""
        hand_local = hand_local.to(dtype)
        if hand_local.dim() == 2:
            hand_local = hand_local.unsqueeze(0)
        arm = self.spheres.arm_centre.to(dtype).expand(hand_local.shape[0], -1, -1)
        return torch.cat([arm, hand_local], dim=1)

    def query(self, scene: Scene, fk: FkResult, hand_local: torch.Tensor,
              cap: float = float("inf")) -> tuple[torch.Tensor, torch.Tensor]:
        """fk with batch (B, K) -> min(d, cap) (B, K) and the index of the sphere attaining d (B, K)."""
        B, K = fk.R.shape[:2]
        N = B * K
        dtype = fk.R.dtype
        R = fk.R.reshape(N, *fk.R.shape[2:])
        p = fk.p.reshape(N, *fk.p.shape[2:])
        table = self.local_table(hand_local, dtype)
        per_pose = table.shape[0] > 1
        radius = self.spheres.radius.to(dtype)
        frame = self.spheres.frame

        # Lower bounds per group.
        ga = self.num_arm_groups
        Ra = R[:, self.arm_group_frame]
        centres = [(Ra @ self.arm_group_centre.to(dtype).unsqueeze(-1)).squeeze(-1) + p[:, self.arm_group_frame]]
        radii = [self.arm_group_radius.to(dtype).expand(N, ga)]
        if self.num_groups > ga:
            hand_members = self.member[ga:]
            hc, hr = self._bounds(table[:, hand_members], radius[hand_members])  # (B', Gh, 3), (B', Gh)
            if per_pose:
                hc, hr = hc.repeat_interleave(K, dim=0), hr.repeat_interleave(K, dim=0)
            wf = self.spheres.arm.wrist_frame
            centres.append(torch.einsum("nij,ngj->ngi", R[:, wf], hc.expand(N, -1, -1)) + p[:, wf, None])
            radii.append(hr.expand(N, -1))
        centres, radii = torch.cat(centres, dim=1), torch.cat(radii, dim=1)
        bound = scene.distance(centres.reshape(-1, 3)).reshape(N, -1) - radii

        def exact(n: torch.Tensor, g: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
            members = self.member[g]  # (P, M)
            rows = (n // K) if per_pose else torch.zeros_like(n)
            local = table[rows[:, None], members]
            f = frame[members]
            world = (R[n[:, None], f] @ local.unsqueeze(-1)).squeeze(-1) + p[n[:, None], f]
            d = scene.distance(world.reshape(-1, 3)).reshape(members.shape) - radius[members]
            best, arg = d.min(dim=1)
            return best, members.gather(1, arg[:, None]).squeeze(1)

        all_n = torch.arange(N)
        lowest, first = bound.min(dim=1)
        d = torch.full((N,), cap, dtype=dtype)
        sphere = self.member[first, 0]
        near = (lowest < cap).nonzero().flatten()
        if near.numel():
            d_near, s_near = exact(near, first[near])
            d = d.index_put((near,), torch.minimum(d_near, d[near]))
            sphere = sphere.index_put((near,), s_near)
        candidates = bound < d[:, None]
        candidates[all_n, first] = False
        n_idx, g_idx = candidates.nonzero(as_tuple=True)
        if n_idx.numel():
            d_pair, s_pair = exact(n_idx, g_idx)
            d_new = d.scatter_reduce(0, n_idx, d_pair, reduce="amin")
            better = d_pair < d[n_idx]
            winner = better & (d_pair == d_new[n_idx])
            sphere = sphere.index_put((n_idx[winner],), s_pair[winner])
            d = d_new
        return d.reshape(B, K), sphere.reshape(B, K)

    def sphere_centre(self, fk: FkResult, hand_local: torch.Tensor, sphere: torch.Tensor) -> torch.Tensor:
        """World centre (B, 3) of sphere[b] for a batch fk (B, ...) of single configurations."""
        table = self.local_table(hand_local, fk.R.dtype)
        rows = torch.arange(sphere.shape[0]) if table.shape[0] > 1 else torch.zeros_like(sphere)
        local = table[rows, sphere]
        f = self.spheres.frame[sphere]
        b = torch.arange(sphere.shape[0])
        return (fk.R[b, f] @ local.unsqueeze(-1)).squeeze(-1) + fk.p[b, f]

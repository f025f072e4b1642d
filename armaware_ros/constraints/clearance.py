"""Exact smallest sphere clearance d = min_s (SDF(c_s) - r_s), evaluated on few spheres.

Two levels of bounding spheres: one per body (an arm link, or the whole hand) and one per
group of at most `max_group` member spheres (long links and the palm split along their
principal axis, the hand per finger). An SDF is 1-Lipschitz, so SDF(C) - R bounds every
member's clearance from below. Per configuration only the groups whose body and group
bounds lie below the best clearance found so far are evaluated sphere by sphere: the
result is the brute-force minimum (test_constraints checks this) at a fraction of the
SDF queries.

Spheres rigid with the flange (the hand, the last arm link) sit at the same place for
every IK branch that reaches the pose exactly, so they are evaluated once per pose for
those branches and once per branch only where the branch is approximate.

With a cap c, clearances are reported as min(d, c) and nothing whose bound is at least c
is evaluated. The collision cost at the cap, softplus(kappa c) / kappa - c, is the largest
error this causes in f (about 1e-6 for the default c = 10 / kappa).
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


def _bounds(centres: torch.Tensor, radii: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Bounding sphere (mean centre, enclosing radius) of member spheres (..., M, 3), (..., M)."""
    mid = centres.mean(dim=-2)
    return mid, ((centres - mid.unsqueeze(-2)).norm(dim=-1) + radii).amax(dim=-1)


def _pad(groups: list[list[int]]) -> torch.Tensor:
    width = max(len(g) for g in groups)
    return torch.tensor([g + [g[0]] * (width - len(g)) for g in groups], dtype=torch.long)


class GroupedClearance:
    def __init__(self, spheres: RobotSpheres, max_group: int = 12):
        self.spheres = spheres
        arm = spheres.arm
        centres_open = torch.cat([spheres.arm_centre, spheres.hand_centres(None, torch.float64).reshape(-1, 3)])
        bodies: list[list[int]] = []  # sphere indices per body
        groups: list[list[int]] = []
        group_body: list[int] = []
        for frame in torch.unique(spheres.arm_frame).tolist():
            idx = (spheres.arm_frame == frame).nonzero().flatten().tolist()
            bodies.append(idx)
            for chunk in _chunks_along_principal_axis(idx, centres_open, max_group):
                groups.append(chunk)
                group_body.append(len(bodies) - 1)
        if spheres.num_hand:
            hand = arm.hand
            parent = {name: hand.tree.frame_names[hand.tree._parent[i]]
                      for i, name in enumerate(hand.tree.frame_names) if i > 0}
            root = hand.tree.frame_names[0]

            def finger(link: str) -> str:
                while link != root and parent[link] != root:
                    link = parent[link]
                return link

            by_finger: dict[str, list[int]] = {}
            for i, link in enumerate(hand.spheres.link_names):
                by_finger.setdefault(finger(link), []).append(spheres.num_arm + i)
            bodies.append(list(range(spheres.num_arm, len(spheres))))
            for idx in by_finger.values():
                for chunk in _chunks_along_principal_axis(idx, centres_open, max_group):
                    groups.append(chunk)
                    group_body.append(len(bodies) - 1)
        self.body_member = _pad(bodies)  # (L, Mb)
        self.member = _pad(groups)  # (G, M)
        self.group_body = torch.tensor(group_body, dtype=torch.long)
        self.num_groups = len(groups)
        body_frame = spheres.frame[self.body_member[:, 0]]
        self.body_frame = body_frame
        # Flange-rigid bodies: moved by every joint, i.e. fixed to the last link.
        self.rigid_body = arm.tree.ancestors[body_frame].all(dim=1)
        self.body_is_hand = torch.tensor([spheres.num_hand > 0 and b == len(bodies) - 1 for b in range(len(bodies))])

    def query(self, scene: Scene, fk: FkResult, hand_local: torch.Tensor, cap: float = float("inf"),
              exact_branch: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """fk with batch (B, K) -> min(d, cap) (B, K) and the sphere attaining d (B, K).

        exact_branch (B, K): the IK flags; branches flagged exact must share the wrist pose.
        """
        B, K = fk.R.shape[:2]
        N = B * K
        dtype = fk.R.dtype
        R = fk.R.reshape(N, *fk.R.shape[2:])
        p = fk.p.reshape(N, *fk.p.shape[2:])
        table = self.spheres.local_table(hand_local, dtype)
        ctx = _Context(self, scene, R, p, table, K, dtype)

        d = torch.full((N,), cap, dtype=dtype)
        if K == 1 or exact_branch is None:  # nothing to share between branches: one pass
            d, sphere = ctx.min_over(torch.arange(N), torch.arange(len(self.body_member)), d)
            return d.reshape(B, K), sphere.reshape(B, K)
        rigid = self.rigid_body.nonzero().flatten()
        moving = (~self.rigid_body).nonzero().flatten()
        sphere = torch.full((N,), -1, dtype=torch.long)
        if rigid.numel():
            rep = torch.arange(N)
            if exact_branch is not None:
                exact = exact_branch.reshape(B, K)
                first = torch.where(exact.any(dim=1), exact.to(torch.int8).argmax(dim=1), 0)
                rep_of_pose = torch.arange(B) * K + first
                rep = torch.where(exact.reshape(N), rep_of_pose.repeat_interleave(K), rep)
            rows = torch.unique(rep)
            d_rows, s_rows = ctx.min_over(rows, rigid, d[rows])
            index = torch.searchsorted(rows, rep)
            d, sphere = d_rows[index], s_rows[index]
        if moving.numel():
            d_m, s_m = ctx.min_over(torch.arange(N), moving, d)
            found = s_m >= 0
            d, sphere = torch.where(found, d_m, d), torch.where(found, s_m, sphere)
        return d.reshape(B, K), sphere.reshape(B, K)


class _Context:
    """One query's tensors, and the pruned minimum over a subset of bodies for a set of rows."""

    def __init__(self, owner: GroupedClearance, scene: Scene, R, p, table, K, dtype):
        self.o, self.scene, self.R, self.p, self.table, self.K = owner, scene, R, p, table, K
        self.per_pose = table.shape[0] > 1
        self.radius = owner.spheres.radius.to(dtype)
        self.frame = owner.spheres.frame
        # Bounding spheres in their own frame (all members of a body / group share one frame).
        self.body_centre, self.body_radius = _bounds(table[:, owner.body_member], self.radius[owner.body_member])
        self.group_centre, self.group_radius = _bounds(table[:, owner.member], self.radius[owner.member])
        self.group_frame = self.frame[owner.member[:, 0]]

    def _world(self, n: torch.Tensor, g: torch.Tensor, members: torch.Tensor) -> torch.Tensor:
        """Centres (P, M, 3) of the member spheres (P, M) of groups g (P,) for configurations n (P,).

        All members of a group hang on one frame, so one rotation per pair suffices."""
        rows = (n // self.K) if self.per_pose else torch.zeros_like(n)
        f = self.group_frame[g]
        local = self.table[rows[:, None], members]
        return local @ self.R[n, f].transpose(-1, -2) + self.p[n, f].unsqueeze(1)

    def _bound(self, n: torch.Tensor, ids: torch.Tensor, centre, radius, frame) -> torch.Tensor:
        rows = (n // self.K) if self.per_pose else torch.zeros_like(n)
        f = frame[ids]
        world = (self.R[n, f] @ centre[rows, ids].unsqueeze(-1)).squeeze(-1) + self.p[n, f]
        return self.scene.distance(world) - radius[rows, ids]

    def _exact(self, n: torch.Tensor, g: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        members = self.o.member[g]
        world = self._world(n, g, members)
        d = self.scene.distance(world.reshape(-1, 3)).reshape(members.shape) - self.radius[members]
        best, arg = d.min(dim=1)
        return best, members.gather(1, arg[:, None]).squeeze(1)

    def min_over(self, rows: torch.Tensor, bodies: torch.Tensor, d: torch.Tensor):
        """Rows (P,) of configurations, body ids, current upper bounds d (P,) -> (d, sphere or -1)."""
        o = self.o
        P = rows.shape[0]
        sphere = torch.full((P,), -1, dtype=torch.long)
        # Level 1: body bounds (per pose for the hand, whose shape changes with its joints).
        i, b = torch.meshgrid(torch.arange(P), bodies, indexing="ij")
        i, b = i.reshape(-1), b.reshape(-1)
        body_bound = self._bound(rows[i], b, self.body_centre, self.body_radius, o.body_frame)
        keep = body_bound < d[i]
        i, b = i[keep], b[keep]
        if not i.numel():
            return d, sphere
        # Level 2: group bounds for the groups of surviving bodies.
        groups_of = [(o.group_body == body).nonzero().flatten() for body in range(len(o.body_member))]
        counts = torch.tensor([len(g) for g in groups_of])[b]
        i = i.repeat_interleave(counts)
        g = torch.cat(groups_of)[_segment_index(b, groups_of)]
        group_bound = self._bound(rows[i], g, self.group_centre, self.group_radius, self.group_frame)
        keep = group_bound < d[i]
        i, g, group_bound = i[keep], g[keep], group_bound[keep]
        if not i.numel():
            return d, sphere
        # Exact evaluation, most promising group of each row first, then whatever can still win.
        lowest = torch.full((P,), float("inf"), dtype=d.dtype).scatter_reduce(0, i, group_bound, reduce="amin")
        first = group_bound == lowest[i]
        order = torch.argsort(i[first] * (o.num_groups + 1) + g[first])
        fi, fg = i[first][order], g[first][order]
        unique_rows = torch.ones_like(fi, dtype=torch.bool)
        unique_rows[1:] = fi[1:] != fi[:-1]
        fi, fg = fi[unique_rows], fg[unique_rows]
        d_first, s_first = self._exact(rows[fi], fg)
        better = d_first < d[fi]
        d = d.index_put((fi[better],), d_first[better])
        sphere = sphere.index_put((fi[better],), s_first[better])
        done = torch.zeros(P, o.num_groups, dtype=torch.bool)
        done[fi, fg] = True
        rest = (group_bound < d[i]) & ~done[i, g]
        i, g = i[rest], g[rest]
        if i.numel():
            d_pair, s_pair = self._exact(rows[i], g)
            d_new = d.scatter_reduce(0, i, d_pair, reduce="amin")
            winner = (d_pair < d[i]) & (d_pair == d_new[i])
            sphere = sphere.index_put((i[winner],), s_pair[winner])
            d = d_new
        return d, sphere


def _segment_index(bodies: torch.Tensor, groups_of: list[torch.Tensor]) -> torch.Tensor:
    """Concatenated positions, in torch.cat(groups_of), of the groups of each body in `bodies`."""
    sizes = torch.tensor([len(g) for g in groups_of])
    starts = torch.cumsum(sizes, 0) - sizes
    counts = sizes[bodies]
    offsets = torch.arange(int(counts.sum())) - (torch.cumsum(counts, 0) - counts).repeat_interleave(counts)
    return starts[bodies].repeat_interleave(counts) + offsets

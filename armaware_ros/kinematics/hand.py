"""The hand carried by the arm: its joint tree and sphere model, in the hand's base frame."""

from __future__ import annotations

from pathlib import Path

import torch

from armaware_ros.compiled import CompiledFunction
from armaware_ros.kinematics.pose_checks import check_joints
from armaware_ros.kinematics.spheres import SphereModel, load_sphere_model
from armaware_ros.kinematics.tree import KinematicTree
from armaware_ros.kinematics.urdf import load_urdf


class HandModel:
    def __init__(self, config: dict, config_file: Path):
        for key in ("urdf", "base_link", "joint_names", "open_pose", "spheres"):
            if key not in config:
                raise ValueError(f"{config_file}: hand section lacks '{key}'")
        self.name = config.get("name", "hand")
        self.urdf_spec = config["urdf"]
        self.urdf = load_urdf(self.urdf_spec)
        self.base_link = config["base_link"]
        self.tree = KinematicTree(self.urdf, self.base_link, self.urdf.subtree(self.base_link), config["joint_names"])
        self.open_pose = torch.tensor(config["open_pose"], dtype=torch.float64)
        check_joints(self.open_pose, self.tree.dof, f"{config_file}: hand open_pose")
        self.sphere_file = (config_file.parent / config["spheres"]).resolve()
        self.spheres: SphereModel = load_sphere_model(self.sphere_file, self.tree.frame_names)
        self._open_centres: dict[torch.dtype, torch.Tensor] = {}
        self._compiled_centres = CompiledFunction(self._centres, "the hand's sphere centres")

    @property
    def dof(self) -> int:
        return self.tree.dof

    def sphere_centres(self, q_hand: torch.Tensor | None = None, dtype=torch.float64, check: bool = True,
                       fusible: bool = False) -> torch.Tensor:
        """Sphere centres in the hand base frame: (..., S, 3) for q_hand (..., dof); open pose if None.
        check=False skips the validation of q_hand for callers that have just done it. fusible:
        3x3 products as elementwise sums, for callers inside a compiled graph (KinematicTree.forward).

        Batches go through torch.compile (FK and the centres as one function): guidance calls
        this at every step for every candidate, where the eager FK's per-operation overhead
        (small batches) and the gather of every sphere's frame (large ones) dominated: 1000
        candidates 9.9 -> 4.7 ms, 40: 1.3 -> 1.1 ms (the FK alone compiled, then eager centres)."""
        if q_hand is None:
            if dtype not in self._open_centres:
                self._open_centres[dtype] = self.spheres.world_centres(self.tree.forward(self.open_pose.to(dtype)))
            return self._open_centres[dtype].clone()
        q_hand = q_hand.to(dtype)
        if check:
            check_joints(q_hand, self.dof, "hand joints")
        if q_hand.dim() == 1 or fusible:
            return self._centres(q_hand, fusible)
        return self._compiled_centres(q_hand)

    def _centres(self, q_hand: torch.Tensor, fusible: bool = False) -> torch.Tensor:
        return self.spheres.world_centres(self.tree.forward(q_hand, fusible), fusible)

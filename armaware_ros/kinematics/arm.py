"""Arm model from config/arms/<name>.yaml: kinematic chain, mount, hand, IK solver, spheres.

Frames of `ArmModel.tree`: the base link, every link on the path to the flange, and last
the hand's base frame (the wrist whose pose x guidance works on), fixed to the flange by
the config's mount transform.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from armaware_ros.kinematics.config_paths import load_config_mapping
from armaware_ros.kinematics.hand import HandModel
from armaware_ros.kinematics.ik_solutions import IkSolutions
from armaware_ros.kinematics.pose_checks import check_joints, check_poses
from armaware_ros.kinematics.spheres import SphereModel, load_sphere_model
from armaware_ros.kinematics.tree import FkResult, KinematicTree
from armaware_ros.kinematics.urdf import Joint, load_urdf, rpy_xyz_to_matrix

REQUIRED_KEYS = ("name", "urdf", "base_link", "flange_link", "joint_names", "home", "mount", "ik", "spheres")


def _transform(spec: dict, where: str) -> np.ndarray:
    if not isinstance(spec, dict) or "xyz" not in spec or "rpy" not in spec:
        raise ValueError(f"{where}: expected a mapping with 'xyz' and 'rpy' lists")
    return rpy_xyz_to_matrix(tuple(spec["rpy"]), tuple(spec["xyz"]))


class ArmModel:
    def __init__(self, config: dict, config_file: Path, with_spheres: bool = True):
        missing = [k for k in REQUIRED_KEYS if k not in config]
        if missing:
            raise ValueError(f"arm config {config_file} lacks {missing}")
        self.config = config
        self.config_file = config_file
        self.name = config["name"]
        self.urdf_spec = config["urdf"]
        self.urdf = load_urdf(self.urdf_spec)
        self.base_link, self.flange_link = config["base_link"], config["flange_link"]
        self.mount = torch.tensor(_transform(config["mount"], f"{config_file}: mount"))
        self._hand_to_flange = torch.linalg.inv(self.mount)  # once: a linalg call would split compiled graphs
        self.hand = HandModel(config["hand"], config_file) if "hand" in config and with_spheres else None
        hand_base = config["hand"]["base_link"] if "hand" in config else "wrist"
        joints = self.urdf.path_between(self.base_link, self.flange_link)
        mount_joint = Joint("hand_mount", "fixed", self.flange_link, hand_base, self.mount.numpy(),
                            np.array([0.0, 0.0, 1.0]), 0.0, 0.0)
        self.tree = KinematicTree(self.urdf, self.base_link, joints + [mount_joint], config["joint_names"])
        self.wrist_frame = len(self.tree.frame_names) - 1
        self.flange_frame = self.tree.frame_index(self.flange_link)
        self.lower, self.upper = self.tree.lower.clone(), self.tree.upper.clone()
        limits = config.get("joint_limits")
        if limits:
            self.lower = torch.tensor(limits["lower"], dtype=torch.float64)
            self.upper = torch.tensor(limits["upper"], dtype=torch.float64)
        self.home = torch.tensor(config["home"], dtype=torch.float64)
        check_joints(self.home, self.dof, f"{config_file}: home")
        self.ik_solver = _make_ik_solver(self, config["ik"])
        self.sphere_file = (config_file.parent / config["spheres"]).resolve()
        self.spheres: SphereModel | None = (
            load_sphere_model(self.sphere_file, self.tree.frame_names) if with_spheres else None
        )

    @property
    def dof(self) -> int:
        return self.tree.dof

    @property
    def joint_names(self) -> list[str]:
        return self.tree.joint_names

    @property
    def num_solutions(self) -> int:
        return self.ik_solver.num_solutions

    def fk(self, q: torch.Tensor) -> FkResult:
        return self.tree.forward(q)

    def wrist_pose(self, q: torch.Tensor) -> torch.Tensor:
        """(..., dof) -> (..., 4, 4) pose of the hand base frame in the arm base frame."""
        return self.tree.forward(q).matrix(self.wrist_frame)

    def wrist_jacobian(self, q: torch.Tensor, fk: FkResult | None = None) -> torch.Tensor:
        fk = self.tree.forward(q) if fk is None else fk
        return self.tree.point_jacobian(fk, self.wrist_frame, fk.p[..., self.wrist_frame, :])

    def ik(self, x: torch.Tensor, q_ref: torch.Tensor | None = None,
           warm_start: IkSolutions | None = None, compiled: bool = False, check: bool = True) -> IkSolutions:
        """IK solution set for wrist poses x (B, 4, 4) in the arm base frame.

        q_ref (B, dof) or (dof,): joints that span more than 2*pi are shifted by 2*pi toward
        it, and the numeric solver seeds one branch with it. warm_start: the previous call's
        solution set, which the numeric solver starts from (closed-form solvers ignore it).
        compiled: the UR closed form through torch.compile (the others ignore it). check=False
        skips the validation of x and q_ref for callers that have just done it.
        """
        if check:
            check_poses(x, "wrist poses")
        if q_ref is not None:
            if check:
                check_joints(q_ref, self.dof, "q_ref")
            q_ref = q_ref.to(x).expand(x.shape[0], self.dof)
        T_flange = x @ self._hand_to_flange.to(x)
        return self.ik_solver.solve(T_flange, q_ref, warm_start=warm_start, compiled=compiled)


def _make_ik_solver(arm: ArmModel, ik: dict):
    solver = ik.get("solver")
    if solver == "ur_analytic":
        from armaware_ros.kinematics.ik_ur import UrAnalyticIk, UrDhParameters

        return UrAnalyticIk(UrDhParameters(**ik["dh"]), torch.tensor(_transform(ik["dh_base_in_base_link"], "ik")),
                            arm.lower, arm.upper)
    if solver == "panda_analytic":
        from armaware_ros.kinematics.ik_panda import PandaAnalyticIk

        return PandaAnalyticIk(arm, ik)
    if solver == "dls":
        from armaware_ros.kinematics.ik_dls import DampedLeastSquaresIk

        return DampedLeastSquaresIk(arm, ik)
    raise ValueError(f"{arm.config_file}: unknown IK solver '{solver}' (known: ur_analytic, panda_analytic, dls)")


def load_arm(name_or_path: str | Path, with_spheres: bool = True) -> ArmModel:
    """An arm by name (config/arms/<name>.yaml) or by the path of its YAML file."""
    path, config = load_config_mapping("arms", name_or_path, "arm config")
    return ArmModel(config, path, with_spheres=with_spheres)

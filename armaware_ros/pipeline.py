"""GraspPipeline: cloud in base frame + scene + reference configuration -> ranked grasps.

The one object the ROS nodes talk to; below it everything is batched torch / numpy:
the arm-agnostic grasp model (armaware_ros.model), steered by the arm constraints
(armaware_ros.guidance) of one arm (armaware_ros.kinematics) in one scene (armaware_ros.scene).

Ranking: feasible candidates first, then by the evaluator's success probability. Feasible:
the IK reaches the wrist pose within tolerance with the joints in their limits, and the robot at
q* (arm and hand) is clear of the scene and of itself on its own collision meshes
(armaware_ros.sim.robot_collision, the verdict the benchmark's CFR uses; collision_check =
"spheres": clear of the scene by the guidance's sphere model instead, which over-covers the links).
Where q* collides but another IK branch of the same wrist pose is clear, that branch is taken.
"""

from __future__ import annotations

import time

import numpy as np
import torch

from armaware_ros.grasp_request import COLLISION_CHECKS, GraspRequest
from armaware_ros.grasp_result import RankedGrasps, ranked_order
from armaware_ros.guidance.arm_value import rotation_log
from armaware_ros.guidance.guided_sampler import ArmAwareSampler
from armaware_ros.guidance.options import SamplerOptions, load_sampler_options
from armaware_ros.kinematics.arm import ArmModel, load_arm
from armaware_ros.live_scene import LiveScene
from armaware_ros.model.weights import load_grasp_model
from armaware_ros.sampling_settings import sampler_overrides
from armaware_ros.scene.scene import Scene
from armaware_ros.scene.scene_file import load_scene
from armaware_ros.sim.robot_collision import RobotCollisionCheck


class GraspPipeline:
    def __init__(self, model, arm: ArmModel, scene: Scene, options: SamplerOptions):
        self.model = model
        self.arm = arm
        self.scene = LiveScene(scene)
        self.options = options
        self._file_scene = scene
        self._file_sampler = ArmAwareSampler(model, arm, scene, options)
        self._checks: dict[str, tuple[tuple, RobotCollisionCheck]] = {}  # "file", the last composed scene, "robot"

    @classmethod
    def load(cls, arm: str, scene: str, weights: str = "", sampler_config: str = "") -> GraspPipeline:
        """Everything from names or paths; a missing file raises FileNotFoundError naming it."""
        arm_model = load_arm(arm)
        return cls(load_grasp_model(weights or None), arm_model, load_scene(scene),
                   load_sampler_options(sampler_config or None, arm=arm_model.name))

    def warm_up(self, num_candidates: int = 40, **generate_options) -> float:
        """Generations on a synthetic 6 x 6 x 10 cm box standing on the scene's support (or
        0.5 m in front of the arm), with and without joint proximity, so that the first real
        request does not pay for compiling the kernels for this scene (the clearance kernel of
        armaware_ros.constraints.fused_clearance; with compile_constraints, the whole constraint
        evaluation, one graph per variant). generate_options: as for `generate`, the settings
        the real requests will use. Returns the seconds it took."""
        start = time.perf_counter()
        support = next((o for o in self._file_scene.obstacles if o.id == self._file_scene.support), None)
        if support is not None and support.kind == "box":
            centre = support.pose[:3, 3] + np.array([0.0, 0.0, support.size[2] / 2 + 0.05])
        else:
            centre = np.array([0.5, 0.0, 0.05 + (support.pose[2, 3] if support is not None else 0.0)])
        from armaware_ros.evaluation.synthetic_model import box_cloud

        for joint_proximity in (False, True):
            self.generate(GraspRequest(points_base=box_cloud(centre), num_grasps=1, num_candidates=num_candidates,
                                       use_joint_proximity=joint_proximity), **generate_options)
        return time.perf_counter() - start

    @property
    def arm_joint_names(self) -> list[str]:
        return list(self.arm.joint_names)

    def _sampler_for(self, scene: Scene) -> ArmAwareSampler:
        if scene is self._file_scene:
            return self._file_sampler
        return ArmAwareSampler(self.model, self.arm, scene, self.options)

    def collision_check(self, scene: Scene, meshes: bool = True) -> RobotCollisionCheck:
        """The MuJoCo check of `scene`, built on first use (about 20 ms) and kept: the file scene's,
        and a composed scene's (run-time or request obstacles) while its obstacles stay the same.
        meshes False: the robot alone, for the self verdict of collision_check "spheres", whose scene
        verdict is the sphere model's. ValueError for obstacles the MuJoCo world cannot hold (meshes):
        use collision_check "spheres"."""
        if not meshes:
            scene = Scene([], name="robot only")
            slot = "robot"
        else:
            slot = "file" if scene is self._file_scene else "composed"
        key = tuple((o.id, o.kind, o.pose.tobytes(), tuple(o.size), o.radius, o.length) for o in scene.obstacles)
        if slot not in self._checks or self._checks[slot][0] != key:
            if any(o.kind == "mesh" for o in scene.obstacles):
                raise ValueError(f"scene '{scene.name}' has mesh obstacles, which the MuJoCo collision check "
                                 "cannot hold: use collision_check 'spheres'")
            self._checks[slot] = (key, RobotCollisionCheck(self.arm, scene))
        return self._checks[slot][1]

    def _rebranch(self, sampler: ArmAwareSampler, check: RobotCollisionCheck, res, rows: np.ndarray,
                  q_ref: np.ndarray, meshes: bool = True) -> np.ndarray:
        """For the candidates `rows` (reachable, but the robot collides at q*): the IK branch of the
        same wrist pose nearest to q_ref that the solver reaches exactly, inside the limits, with the
        robot clear of the scene (on its meshes, or by the sphere model unless `meshes`) and of
        itself. Replaces q*, its branch, sphere clearance and reach errors in `res` where there is
        one; returns the indices replaced."""
        idx = np.flatnonzero(rows)
        x = torch.as_tensor(res.wrist_poses[idx], dtype=torch.float64)
        reference = torch.as_tensor(q_ref, dtype=torch.float64)
        sols = self.arm.ik(x, q_ref=reference).in_order(sampler.options.ik_order, reference)
        keep = sampler.options.num_ik_solutions  # the branches the sampler chose from
        q = sols.q[:, :keep].to(torch.float64)  # (N, K, n)
        exact, within_limits = sols.exact[:, :keep], sols.within_limits[:, :keep]
        constraints = sampler.constraints(sampler.options.hand_spheres, sampler.options.ik_order)
        clearance, _ = constraints.arm_clearance(self.arm.fk(q))
        if constraints.use_hand_spheres:
            # at least two rows: a batch of one compiles the hand's compiled helpers again (seconds)
            rows = np.resize(np.arange(len(idx)), max(len(idx), 2))
            local = self.arm.hand.sphere_centres(torch.as_tensor(res.hand_joints[idx[rows]], dtype=torch.float64))
            hand = constraints.hand_clearance(x[rows], local)[0][:len(idx)]
            clearance = torch.minimum(clearance, hand[:, None])
        N, K, n = q.shape
        hands = np.repeat(res.hand_joints[idx], K, axis=0)
        hits_obstacle, hits_itself = check.verdicts(q.reshape(N * K, n).numpy(), hands)
        scene_clear = ~hits_obstacle.reshape(N, K) if meshes else (clearance > 0).numpy()
        ok = (exact & within_limits).numpy() & scene_clear & ~hits_itself.reshape(N, K)
        dist = np.where(ok, np.sum((q.numpy() - q_ref) ** 2, axis=-1), np.inf)
        best = dist.argmin(axis=1)
        found = np.isfinite(dist[np.arange(N), best])
        for i, k, b in zip(idx[found], np.flatnonzero(found), best[found], strict=True):
            res.arm_joints[i] = q[k, b].numpy()
            res.ik_branch[i] = int(sols.branch_index[k, b])  # the solver's index, as the sampler reports it
            res.min_clearance[i] = float(clearance[k, b])
            res.collision_free[i] = bool(clearance[k, b] > 0)
            wrist = self.arm.wrist_pose(q[k, b])
            res.reach_error_m[i] = float(torch.linalg.norm(wrist[:3, 3] - x[k, :3, 3]))
            res.reach_error_rad[i] = float(rotation_log(x[k, :3, :3] @ wrist[:3, :3].T).norm())
        return idx[found]

    def generate(self, request: GraspRequest, collision_check: str = "meshes", **settings) -> RankedGrasps:
        """Ranked grasps for one request. settings: the per-request sampling settings of
        armaware_ros.sampling_settings (steps, lambda_c, guidance_after_fit, start_noise_choices,
        compile_constraints, ...); a value that keeps sampler.yaml's (its table: < 0, < 1, empty, None)
        and a setting left out keep the sampler options' values. collision_check: "meshes" or
        "spheres", the scene verdict of feasibility (module docstring)."""
        if collision_check not in COLLISION_CHECKS:
            raise ValueError(f"collision_check must be one of {COLLISION_CHECKS}, got '{collision_check}'")
        overrides = {"use_joint": bool(request.use_joint_proximity), **sampler_overrides(settings)}
        q_ref = request.q_reference if request.q_reference is not None else self.arm.home.numpy()
        scene = self.scene.compose(request.extra_obstacles)
        sampler = self._sampler_for(scene)
        meshes = collision_check == "meshes"
        check = self.collision_check(scene, meshes)
        res = sampler.sample(request.points_base, q_cur=q_ref if request.use_joint_proximity else None,
                             num_candidates=request.num_candidates, seed=request.seed, method=request.method,
                             options=overrides, collides=check.collides if meshes else None)
        hits_obstacle, self_colliding, penetrations = check.inspect(res.arm_joints, res.hand_joints)
        scene_clear = ~hits_obstacle if meshes else res.collision_free.copy()
        blocked = res.reach_feasible & ~(scene_clear & ~self_colliding)
        if blocked.any():
            # a replacing branch is clear of the scene and of itself by construction
            replaced = self._rebranch(sampler, check, res, blocked, q_ref, meshes)
            scene_clear[replaced], self_colliding[replaced] = True, False
        feasible = res.reach_feasible & scene_clear & ~self_colliding
        # the colliding candidates kept their q* (a replaced branch is clear), so the first pass holds
        colliding = res.reach_feasible & ~scene_clear
        counts = check.pair_counts([penetrations[i] for i in np.flatnonzero(colliding)]) if meshes else None
        order = ranked_order(feasible, res.scores, request.num_grasps)
        q_star = res.arm_joints[order]
        joint_distance = 0.5 * np.sum((q_star - q_ref[None, :]) ** 2, axis=1)
        links = self.arm.fk(torch.as_tensor(q_star, dtype=torch.float64)).p.numpy()
        return RankedGrasps(
            wrist_poses=res.wrist_poses[order], hand_joints=res.hand_joints[order], arm_joints=q_star,
            scores=res.scores[order], min_clearance=res.min_clearance[order],
            reach_error_m=res.reach_error_m[order], reach_error_rad=res.reach_error_rad[order],
            joint_distance=joint_distance, feasible=feasible[order], ik_branch=res.ik_branch[order],
            hand_joint_names=list(res.hand_joint_names), arm_joint_names=self.arm_joint_names,
            candidates=len(res), arm_link_positions=links, num_feasible_total=int(feasible.sum()),
            self_collision=self_colliding[order],
            num_self_colliding_total=int((res.reach_feasible & scene_clear & self_colliding).sum()),
            num_unreachable_total=int((~res.reach_feasible).sum()), collision_counts=counts,
            num_colliding_total=int(colliding.sum()),
        )

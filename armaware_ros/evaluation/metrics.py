"""The paper's metrics (Sec. IV) from per-grasp verdicts, exactly as DESIGN.md defines them.

Per grasp: collision feasible (MuJoCo, CollisionJudge), reach feasible (q* inside the
limits, |FK(q*) - x| <= 5 mm and <= 0.02 rad), success (the execution check, run on the
feasible grasps only), f_joint, and the object it belongs to.

    CFR, RFR, FR  shares of all sampled grasps that are collision / reach / both feasible
    GSR           among feasible grasps, the share that succeed in the execution check
    SR            share of all sampled grasps that are feasible and successful (= FR * GSR)
    OSR           share of objects with at least one feasible and successful grasp
    AJP           mean f_joint = 1/2 |q* - q_cur|^2 over successful grasps (rad^2)

Percentages are 0-100 as in the paper. Beside them: the sphere model's collision verdict
(`CFR_spheres`) and how often it disagrees with MuJoCo (`sphere_disagreement_pct`), and, where
the per-grasp files carry it (runs since the thirteenth session), the robot against itself on
its meshes, which CFR does not judge: `FR_self_free`, the share of all grasps feasible with the
robot also clear of itself, and `self_colliding_of_feasible_pct`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class GraspVerdicts:
    """Per-grasp verdicts of one method, concatenated over objects."""

    object_index: list[np.ndarray] = field(default_factory=list)
    collision_free: list[np.ndarray] = field(default_factory=list)  # MuJoCo
    collision_free_spheres: list[np.ndarray] = field(default_factory=list)
    reach_feasible: list[np.ndarray] = field(default_factory=list)
    success: list[np.ndarray] = field(default_factory=list)  # execution check (False where not run)
    f_joint: list[np.ndarray] = field(default_factory=list)
    self_colliding: list[np.ndarray | None] = field(default_factory=list)  # MuJoCo, None where not recorded

    def add(self, object_index: int, collision_free, collision_free_spheres, reach_feasible, success, f_joint,
            self_colliding=None):
        n = len(collision_free)
        self.self_colliding.append(None if self_colliding is None else np.asarray(self_colliding, dtype=bool))
        self.object_index.append(np.full(n, object_index, dtype=np.int64))
        self.collision_free.append(np.asarray(collision_free, dtype=bool))
        self.collision_free_spheres.append(np.asarray(collision_free_spheres, dtype=bool))
        self.reach_feasible.append(np.asarray(reach_feasible, dtype=bool))
        self.success.append(np.asarray(success, dtype=bool))
        self.f_joint.append(np.asarray(f_joint, dtype=np.float64))

    def arrays(self) -> dict[str, np.ndarray | None]:
        """Concatenated verdicts; self_colliding is None unless every object recorded it."""
        out = {k: (np.concatenate(v) if v else np.zeros(0)) for k, v in self.__dict__.items() if k != "self_colliding"}
        recorded = bool(self.self_colliding) and all(s is not None for s in self.self_colliding)
        out["self_colliding"] = np.concatenate(self.self_colliding) if recorded else None
        return out


def _pct(x: np.ndarray) -> float | None:
    return float(100.0 * x.mean()) if x.size else None


def compute_metrics(v: GraspVerdicts, joint_proximity: bool = True) -> dict:
    a = v.arrays()
    cf, rf = a["collision_free"], a["reach_feasible"]
    feasible = cf & rf
    ok = feasible & a["success"]
    objects = np.unique(a["object_index"]) if a["object_index"].size else np.zeros(0)
    per_object = [bool(ok[a["object_index"] == o].any()) for o in objects]
    out = {
        "CFR": _pct(cf),
        "RFR": _pct(rf),
        "FR": _pct(feasible),
        "GSR": _pct(a["success"][feasible]) if feasible.any() else None,
        "SR": _pct(ok),
        "OSR": _pct(np.array(per_object)),
        "AJP": float(a["f_joint"][ok].mean()) if (joint_proximity and ok.any()) else None,
        "CFR_spheres": _pct(a["collision_free_spheres"]),
        "sphere_disagreement_pct": _pct(a["collision_free_spheres"] != cf),
        "grasps": int(cf.size),
        "objects": int(objects.size),
    }
    if a["self_colliding"] is not None:
        self_free = feasible & ~a["self_colliding"]
        out["FR_self_free"] = _pct(self_free)
        out["self_colliding_of_feasible_pct"] = _pct(a["self_colliding"][feasible]) if feasible.any() else None
    return out

"""MuJoCo world for one grasp trial: a table, one free object, and the floating hand.

Frames follow the table frame: z up, table top at z = 0, the object given in its resting
pose. The object is a set of convex parts (vertex arrays in the table frame); MuJoCo
collides each part as its convex hull, so a non-convex object must come decomposed (the
object set does that, see armaware_ros.data.objects).

Collision filtering: hand geoms (contype 2, conaffinity 1) touch the object and the table
but not each other; object geoms (contype 1, conaffinity 3) touch everything; the table
(contype 1, conaffinity 2) touches the hand and the object and can be switched off.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from armaware_ros.sim.hand_model import HandModel


@dataclass
class WorldOptions:
    timestep: float = 0.002
    integrator: str = "implicitfast"
    object_mass: float = 0.1
    friction: tuple[float, float, float] = (1.0, 0.02, 0.0001)
    condim: int = 4
    solref: tuple[float, float] = (0.01, 1.0)
    gravity: float = 9.81


def _fmt(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def pose7_to_pos_quat_wxyz(pose7) -> tuple[np.ndarray, np.ndarray]:
    """[x, y, z, qx, qy, qz, qw] -> (position, MuJoCo quaternion (w, x, y, z)), normalized."""
    pose7 = np.asarray(pose7, dtype=np.float64)
    if pose7.shape != (7,):
        raise ValueError(f"a wrist pose is 7 numbers [x, y, z, qx, qy, qz, qw], got shape {pose7.shape}")
    q = pose7[[6, 3, 4, 5]]
    norm = np.linalg.norm(q)
    if not np.isfinite(norm) or norm < 1e-9:
        raise ValueError(f"wrist pose quaternion is not a rotation: {pose7[3:]}")
    return pose7[:3].copy(), q / norm


class GraspWorld:
    """Compiled MuJoCo model + data for one object; reused for many grasp trials."""

    def __init__(self, hand: HandModel, object_parts: list[np.ndarray], options: WorldOptions | None = None,
                 visuals: bool = False):
        if not object_parts:
            raise ValueError("an object needs at least one convex part")
        self.hand = hand
        self.options = options or WorldOptions()
        self.object_parts = [np.asarray(p, dtype=np.float64) for p in object_parts]
        self.model = mujoco.MjModel.from_xml_string(self._mjcf(visuals))
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.object_body = m.body("object").id
        self.object_qpos = m.jnt_qposadr[m.body_jntadr[self.object_body]]
        self.object_dof = m.jnt_dofadr[m.body_jntadr[self.object_body]]
        self.hand_mocap = m.body_mocapid[m.body("hand_base").id]
        cfg = hand.config
        self.finger_qpos = np.array([m.jnt_qposadr[m.joint(f"hand_{n}").id] for n in cfg.joints])
        self.finger_dof = np.array([m.jnt_dofadr[m.joint(f"hand_{n}").id] for n in cfg.joints])
        self.actuators = np.array([m.actuator(f"hand_act_{n}").id for n in cfg.joints])
        self.table_geom = m.geom("table").id
        self.hand_geoms = np.array([g for g in range(m.ngeom) if m.geom_contype[g] == 2])
        self.object_geoms = np.array([g for g in range(m.ngeom) if m.geom_bodyid[g] == self.object_body])
        self._is_hand_geom = np.zeros(m.ngeom, bool)
        self._is_hand_geom[self.hand_geoms] = True
        self._is_object_geom = np.zeros(m.ngeom, bool)
        self._is_object_geom[self.object_geoms] = True
        # Exact object mass, whatever MuJoCo computed from the hull volumes.
        scale = self.options.object_mass / m.body_mass[self.object_body]
        m.body_mass[self.object_body] *= scale
        m.body_inertia[self.object_body] *= scale
        self._finger_geoms = {}
        for finger, names in cfg.fingers.items():
            bodies = set()
            for n in names:
                bodies.add(m.jnt_bodyid[m.joint(f"hand_{n}").id])
            # children of finger bodies (fused tips) belong to the finger as well
            changed = True
            while changed:
                changed = False
                for b in range(m.nbody):
                    if m.body_parentid[b] in bodies and b not in bodies:
                        bodies.add(b)
                        changed = True
            self._finger_geoms[finger] = np.array([g for g in self.hand_geoms if m.geom_bodyid[g] in bodies])
        self.object_rest_pos = np.zeros(3)
        self.object_rest_quat = np.array([1.0, 0, 0, 0])

    def _mjcf(self, visuals: bool) -> str:
        o = self.options
        meshes, geoms = [], []
        for k, part in enumerate(self.object_parts):
            meshes.append(f'<mesh name="object_part{k}" vertex="{_fmt(part)}"/>')
            geoms.append(f'<geom name="object_part{k}" type="mesh" mesh="object_part{k}" class="object"/>')
        hand = self.hand
        contact = f'friction="{_fmt(o.friction)}" condim="{o.condim}" solref="{_fmt(o.solref)}"'
        return f"""<mujoco model="grasp_world">
  <compiler angle="radian" boundmass="1e-4" boundinertia="1e-9"/>
  <option timestep="{o.timestep}" integrator="{o.integrator}" gravity="0 0 {-o.gravity}" cone="elliptic"/>
  <visual><global offwidth="640" offheight="480"/><quality shadowsize="1024"/></visual>
  <default>
    <geom {contact}/>
    {hand.mjcf_defaults()}
    <default class="object"><geom contype="1" conaffinity="3" rgba="0.85 0.45 0.2 1" density="1000"/></default>
  </default>
  <asset>
    {hand.mjcf_assets() if visuals else ""}
    {"".join(meshes)}
    <texture name="grid" type="2d" builtin="checker" rgb1="0.75 0.75 0.72" rgb2="0.65 0.65 0.62"
             width="256" height="256"/>
    <material name="table" texture="grid" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <light pos="0.3 -0.3 0.8" dir="-0.3 0.3 -0.8" diffuse="0.8 0.8 0.8"/>
    <light pos="-0.3 0.3 0.8" dir="0.3 -0.3 -0.8" diffuse="0.4 0.4 0.4"/>
    <geom name="table" type="box" size="0.4 0.4 0.02" pos="0 0 -0.02" contype="1" conaffinity="2"
          material="table"/>
    <body name="object">
      <freejoint name="object"/>
      {"".join(geoms)}
    </body>
    {hand.mjcf_body(visuals=visuals)}
  </worldbody>
  <actuator>
    {hand.mjcf_actuators()}
  </actuator>
</mujoco>"""

    # ---- state --------------------------------------------------------------------------
    def reset(self, wrist_pose7, joints, full: bool = True) -> None:
        """Object at rest, hand at the wrist pose with the given finger joints, all at rest.
        full=False runs kinematics and collision detection only (enough for contacts)."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[self.object_qpos:self.object_qpos + 3] = self.object_rest_pos
        d.qpos[self.object_qpos + 3:self.object_qpos + 7] = self.object_rest_quat
        pos, quat = pose7_to_pos_quat_wxyz(wrist_pose7)
        d.mocap_pos[self.hand_mocap] = pos
        d.mocap_quat[self.hand_mocap] = quat
        d.qpos[self.finger_qpos] = joints
        d.ctrl[self.actuators] = joints
        self.set_table(True)
        if full:
            mujoco.mj_forward(m, d)
        else:
            mujoco.mj_kinematics(m, d)
            mujoco.mj_collision(m, d)

    def move_hand(self, wrist_pose7) -> None:
        """Move the hand's base only (kinematics + collision detection, no dynamics)."""
        pos, quat = pose7_to_pos_quat_wxyz(wrist_pose7)
        self.data.mocap_pos[self.hand_mocap] = pos
        self.data.mocap_quat[self.hand_mocap] = quat
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)

    def unstable(self) -> bool:
        """True if MuJoCo flagged a diverging simulation (it then resets the state silently)."""
        w = self.data.warning
        return bool(w[mujoco.mjtWarning.mjWARN_BADQACC].number or w[mujoco.mjtWarning.mjWARN_BADQPOS].number
                    or w[mujoco.mjtWarning.mjWARN_BADQVEL].number)

    def set_table(self, enabled: bool) -> None:
        self.model.geom_contype[self.table_geom] = 1 if enabled else 0
        self.model.geom_conaffinity[self.table_geom] = 2 if enabled else 0

    def set_fingers(self, joints) -> None:
        self.data.qpos[self.finger_qpos] = joints
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)

    def penetration(self) -> tuple[float, float]:
        """Deepest hand-object and hand-table penetration (m, >= 0) among current contacts."""
        d = self.data
        n = d.ncon
        if n == 0:
            return 0.0, 0.0
        con = d.contact
        g1, g2, dist = con.geom1[:n], con.geom2[:n], con.dist[:n]
        hand_pair = self._is_hand_geom[g1] | self._is_hand_geom[g2]
        with_obj = hand_pair & (self._is_object_geom[g1] | self._is_object_geom[g2])
        with_table = hand_pair & ((g1 == self.table_geom) | (g2 == self.table_geom))
        pen_obj = float(max(0.0, -dist[with_obj].min())) if with_obj.any() else 0.0
        pen_table = float(max(0.0, -dist[with_table].min())) if with_table.any() else 0.0
        return pen_obj, pen_table

    def finger_contacts(self) -> tuple[dict[str, bool], dict[str, bool]]:
        """(touches the object, touches the table) per finger, for the current contacts
        (after set_fingers / mj_forward)."""
        d = self.data
        n = d.ncon
        on_object, on_table = set(), set()
        if n:
            g1, g2 = d.contact.geom1[:n].tolist(), d.contact.geom2[:n].tolist()
            for a, b in zip(g1, g2, strict=True):
                for g, other in ((a, b), (b, a)):
                    if self._is_hand_geom[g]:
                        if self._is_object_geom[other]:
                            on_object.add(g)
                        elif other == self.table_geom:
                            on_table.add(g)
        obj = {f: bool(on_object.intersection(geoms.tolist())) for f, geoms in self._finger_geoms.items()}
        table = {f: bool(on_table.intersection(geoms.tolist())) for f, geoms in self._finger_geoms.items()}
        return obj, table

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        q = self.data.qpos[self.object_qpos:self.object_qpos + 7]
        return q[:3].copy(), q[3:7].copy()

    def object_speed(self) -> float:
        return float(np.linalg.norm(self.data.qvel[self.object_dof:self.object_dof + 3]))

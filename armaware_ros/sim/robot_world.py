"""MuJoCo world of a whole robot: the arm (from its URDF) with the hand on its flange, the
scene's obstacles, and optionally the object to grasp.

This is the ground truth that guidance's sphere model approximates: collision feasibility
is judged here on the robot's own collision meshes, and the fake hardware simulates it.

Bodies and geoms are named so that contacts can be classified: the arm's links keep their
URDF names, hand bodies are prefixed `hand_`, obstacle geoms are `obstacle/<id>`, the
object is the body `object`. World frame = the arm's base frame.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np

from armaware_ros.assets import resolve, resolve_package_uri
from armaware_ros.scene.scene import Scene
from armaware_ros.sim.hand_model import HandModel

HAND_PREFIX = "mounted_"  # the hand's bodies, joints and actuators in this world


@dataclass
class RobotWorldOptions:
    timestep: float = 0.002
    arm_kp: float = 2000.0      # N m / rad position servo on every arm joint
    arm_kv: float = 200.0
    object_mass: float = 0.1
    friction: tuple[float, float, float] = (0.7, 0.02, 0.0001)
    gravity_compensation: bool = True  # the robot's own weight is cancelled, as a real controller does


@dataclass
class RobotContact:
    robot_body: str
    other: str        # obstacle id, or "object"
    distance: float   # m, negative = penetration


def _matrix_to_mj_quat(R: np.ndarray) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=np.float64).ravel())
    return q


def _arm_urdf_without_visuals(urdf_spec: str, flange_link: str) -> str:
    """The arm URDF as MuJoCo can compile it: absolute STL paths, no DAE visuals, no gazebo tags,
    fixed joints kept as bodies (the flange frame must survive), and nothing beyond the flange:
    the hand mounted there replaces whatever the URDF carries (the Panda's own gripper, whose
    geoms would otherwise sit inside the Allegro palm and touch obstacles in its place)."""
    path = resolve(urdf_spec)
    root = ET.parse(path).getroot()
    children: dict[str, list[ET.Element]] = {}
    for joint in root.findall("joint"):
        children.setdefault(joint.find("parent").get("link"), []).append(joint)
    beyond, stack = set(), [flange_link]
    while stack:
        for joint in children.get(stack.pop(), []):
            child = joint.find("child").get("link")
            root.remove(joint)
            beyond.add(child)
            stack.append(child)
    for link in root.findall("link"):
        if link.get("name") in beyond:
            root.remove(link)
    for tag in ("gazebo", "transmission"):
        for el in root.findall(tag):
            root.remove(el)
    for link in root.findall("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
    for mesh in root.iter("mesh"):
        mesh.set("filename", str(resolve_package_uri(mesh.get("filename"), relative_to=path.parent)))
    extension = ET.SubElement(root, "mujoco")
    ET.SubElement(extension, "compiler", {"fusestatic": "false", "strippath": "false", "angle": "radian"})
    return ET.tostring(root, encoding="unicode")


class RobotWorld:
    def __init__(self, arm, scene: Scene, hand: HandModel | None = None, object_parts: list[np.ndarray] | None = None,
                 object_pose: np.ndarray | None = None, options: RobotWorldOptions | None = None):
        """`arm` is a kinematics.ArmModel (URDF, links, mount); object parts are convex vertex
        arrays in the object frame, placed at `object_pose` (4x4, base frame)."""
        self.arm = arm
        self.scene = scene
        self.options = options or RobotWorldOptions()
        self.hand = hand or HandModel()
        spec = mujoco.MjSpec.from_string(_arm_urdf_without_visuals(arm.urdf_spec, arm.flange_link))
        spec.option.timestep = self.options.timestep
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        self._attach_hand(spec)
        self._add_obstacles(spec)
        if object_parts:
            self._add_object(spec, object_parts, np.eye(4) if object_pose is None else object_pose)
        for name in arm.joint_names:
            act = spec.add_actuator(name=f"arm_act_{name}", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
            act.set_to_position(kp=self.options.arm_kp, kv=self.options.arm_kv)
        if self.options.gravity_compensation:
            for body in spec.bodies:
                if body.name and body.name != "object" and body.name != "world":
                    body.gravcomp = 1.0
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self._index()

    # ---- construction -----------------------------------------------------------------------
    def _attach_hand(self, spec: mujoco.MjSpec) -> None:
        h = self.hand
        hand_xml = (f'<mujoco><compiler angle="radian"/><default>{h.mjcf_defaults()}</default>'
                    f"<asset>{h.mjcf_assets()}</asset><worldbody>{h.mjcf_body(visuals=False)}</worldbody>"
                    f"<actuator>{h.mjcf_actuators()}</actuator></mujoco>")
        hand_spec = mujoco.MjSpec.from_string(hand_xml)
        base = hand_spec.body("hand_base")
        base.mocap = False  # the hand rides on the flange instead of floating
        mount = self.arm.mount.numpy()
        flange = spec.body(self.arm.flange_link)
        if flange is None:
            raise ValueError(f"flange link '{self.arm.flange_link}' is not a body of {self.arm.urdf_spec}")
        frame = flange.add_frame(pos=mount[:3, 3], quat=_matrix_to_mj_quat(mount[:3, :3]))
        frame.attach_body(base, HAND_PREFIX, "")

    def _add_obstacles(self, spec: mujoco.MjSpec) -> None:
        for ob in self.scene.obstacles:
            kwargs = dict(name=f"obstacle/{ob.id}", pos=ob.pose[:3, 3], quat=_matrix_to_mj_quat(ob.pose[:3, :3]),
                          rgba=[0.55, 0.55, 0.6, 0.35])  # see-through, so renders show the robot inside
            if ob.kind == "box":
                geom = spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=np.asarray(ob.size) / 2, **kwargs)
            elif ob.kind == "sphere":
                geom = spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[ob.radius, 0, 0], **kwargs)
            elif ob.kind in ("cylinder", "capsule"):
                kind = mujoco.mjtGeom.mjGEOM_CYLINDER if ob.kind == "cylinder" else mujoco.mjtGeom.mjGEOM_CAPSULE
                geom = spec.worldbody.add_geom(type=kind, size=[ob.radius, ob.length / 2, 0], **kwargs)
            elif ob.kind == "plane":
                geom = spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1], **kwargs)
            else:
                raise ValueError(f"obstacle '{ob.id}': {ob.kind} obstacles are not supported in the MuJoCo world")
            geom.contype, geom.conaffinity = 1, 3

    def _add_object(self, spec: mujoco.MjSpec, parts: list[np.ndarray], pose: np.ndarray) -> None:
        body = spec.worldbody.add_body(name="object", pos=pose[:3, 3], quat=_matrix_to_mj_quat(pose[:3, :3]))
        body.add_freejoint(name="object")
        volumes = []
        for k, part in enumerate(parts):
            spec.add_mesh(name=f"object_part{k}", uservert=np.asarray(part, dtype=np.float64).ravel())
            volumes.append(body.add_geom(name=f"object_part{k}", type=mujoco.mjtGeom.mjGEOM_MESH,
                                         meshname=f"object_part{k}", rgba=[0.85, 0.45, 0.2, 1],
                                         friction=self.options.friction))
        for geom in volumes:
            geom.contype, geom.conaffinity = 1, 3
            geom.mass = self.options.object_mass / len(volumes)

    def _index(self) -> None:
        m = self.model
        self.arm_qpos = np.array([m.joint(n).qposadr[0] for n in self.arm.joint_names])
        self.arm_ctrl = np.array([m.actuator(f"arm_act_{n}").id for n in self.arm.joint_names])
        self.hand_joint_names = list(self.hand.config.joints)
        self.hand_qpos = np.array([m.joint(f"{HAND_PREFIX}hand_{n}").qposadr[0] for n in self.hand_joint_names])
        self.hand_ctrl = np.array([m.actuator(f"{HAND_PREFIX}hand_act_{n}").id for n in self.hand_joint_names])
        body_names = [m.body(i).name for i in range(m.nbody)]
        self._geom_body = m.geom_bodyid.copy()
        self._robot_body = np.array([i > 0 and n != "object" for i, n in enumerate(body_names)])
        self._body_names = body_names
        self._obstacle_of_geom = {i: m.geom(i).name.split("/", 1)[1] for i in range(m.ngeom)
                                  if m.geom(i).name.startswith("obstacle/")}
        self._object_geoms = {i for i in range(m.ngeom) if m.geom(i).name.startswith("object_part")}
        self.object_qpos = m.joint("object").qposadr[0] if "object" in body_names else None

    # ---- queries ------------------------------------------------------------------------------
    def set_configuration(self, q_arm, q_hand=None) -> None:
        """Place the robot kinematically (no dynamics) and run collision detection."""
        d = self.data
        d.qpos[self.arm_qpos] = np.asarray(q_arm, dtype=np.float64)
        d.ctrl[self.arm_ctrl] = d.qpos[self.arm_qpos]
        if q_hand is not None:
            d.qpos[self.hand_qpos] = np.asarray(q_hand, dtype=np.float64)
            d.ctrl[self.hand_ctrl] = d.qpos[self.hand_qpos]
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_collision(self.model, d)

    def contacts(self, include_object: bool = False) -> list[RobotContact]:
        """Robot-obstacle (and optionally robot-object) contacts of the current state."""
        d = self.data
        out = []
        for i in range(d.ncon):
            g1, g2 = int(d.contact.geom1[i]), int(d.contact.geom2[i])
            for robot_geom, other in ((g1, g2), (g2, g1)):
                if not self._robot_body[self._geom_body[robot_geom]]:
                    continue
                if other in self._obstacle_of_geom:
                    name = self._obstacle_of_geom[other]
                elif include_object and other in self._object_geoms:
                    name = "object"
                else:
                    continue
                out.append(RobotContact(self._body_names[self._geom_body[robot_geom]], name,
                                        float(d.contact.dist[i])))
        return out

    def self_contacts(self) -> list[tuple[str, str, float]]:
        """Robot-robot contacts of the current state: (body, body, distance), the bodies sorted.
        MuJoCo skips parent-child pairs; every other pair of robot bodies is tested, except the
        hand's own bodies among themselves (finger on finger is the hand's business)."""
        d = self.data
        out = []
        for i in range(d.ncon):
            b1, b2 = self._geom_body[int(d.contact.geom1[i])], self._geom_body[int(d.contact.geom2[i])]
            if not (self._robot_body[b1] and self._robot_body[b2]):
                continue
            n1, n2 = sorted((self._body_names[b1], self._body_names[b2]))
            if not (n1.startswith(HAND_PREFIX) and n2.startswith(HAND_PREFIX)):
                out.append((n1, n2, float(d.contact.dist[i])))
        return out

    def in_collision(self, q_arm, q_hand=None, tolerance: float = 0.0) -> bool:
        """True when the robot's collision meshes penetrate an obstacle deeper than `tolerance` (m)."""
        return bool(self.penetrations(q_arm, q_hand, tolerance))

    def penetrations(self, q_arm, q_hand=None, tolerance: float = 0.0) -> dict[tuple[str, str], float]:
        """The robot placed at q_arm, q_hand -> {(robot body, obstacle id): deepest penetration (m)}
        over the contacts deeper than `tolerance`; empty where in_collision is False."""
        self.set_configuration(q_arm, q_hand)
        depth: dict[tuple[str, str], float] = {}
        for c in self.contacts():
            if c.distance < -tolerance:
                key = (c.robot_body, c.other)
                depth[key] = max(depth.get(key, 0.0), -c.distance)
        return depth

    def wrist_pose(self) -> np.ndarray:
        """4x4 pose of the hand's base frame in the current state."""
        body = self.model.body(f"{HAND_PREFIX}hand_base").id
        T = np.eye(4)
        T[:3, :3] = self.data.xmat[body].reshape(3, 3)
        T[:3, 3] = self.data.xpos[body]
        return T

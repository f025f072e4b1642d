"""A small URDF reader: joints, links and their collision geometry, nothing else.

Kinematics (this package) and the sphere-fitting tool need the joint tree and the
collision shapes; visuals, inertias and transmissions are ignored.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armaware_ros.assets import resolve, resolve_package_uri

MOVABLE_JOINT_TYPES = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class CollisionShape:
    """One <collision> element. kind: mesh | box | sphere | cylinder."""

    kind: str
    origin: np.ndarray  # (4, 4) link frame -> shape frame
    size: tuple[float, ...] = ()  # box: (x, y, z); sphere: (r,); cylinder: (r, length)
    mesh_path: Path | None = None
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class Joint:
    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray  # (4, 4) parent link frame -> joint frame at q = 0
    axis: np.ndarray  # (3,) unit vector in the joint frame
    lower: float
    upper: float


@dataclass
class Urdf:
    path: Path
    joints: dict[str, Joint] = field(default_factory=dict)
    collisions: dict[str, list[CollisionShape]] = field(default_factory=dict)  # link -> shapes

    @property
    def links(self) -> list[str]:
        return list(self.collisions)

    def parent_joint(self, link: str) -> Joint | None:
        for joint in self.joints.values():
            if joint.child == link:
                return joint
        return None

    def child_joints(self, link: str) -> list[Joint]:
        return [j for j in self.joints.values() if j.parent == link]

    def path_between(self, root: str, tip: str) -> list[Joint]:
        """Joints from root to tip in order; ValueError if tip does not descend from root."""
        chain = []
        link = tip
        while link != root:
            joint = self.parent_joint(link)
            if joint is None:
                raise ValueError(f"link '{tip}' does not descend from '{root}' in {self.path}")
            chain.append(joint)
            link = joint.parent
        return chain[::-1]

    def subtree(self, root: str) -> list[Joint]:
        """All joints below root, parents before children."""
        order, stack = [], [root]
        while stack:
            link = stack.pop(0)
            for joint in self.child_joints(link):
                order.append(joint)
                stack.append(joint.child)
        return order


def rpy_xyz_to_matrix(rpy: tuple[float, float, float], xyz: tuple[float, float, float]) -> np.ndarray:
    """URDF origin: R = Rz(yaw) Ry(pitch) Rx(roll), then translate."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    T = np.eye(4)
    T[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    T[:3, 3] = xyz
    return T


def _floats(text: str | None, default: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(float(v) for v in text.split()) if text else default


def _origin(element: ET.Element | None) -> np.ndarray:
    if element is None:
        return np.eye(4)
    return rpy_xyz_to_matrix(_floats(element.get("rpy"), (0.0, 0.0, 0.0)), _floats(element.get("xyz"), (0.0,) * 3))


def _collision(element: ET.Element, urdf_dir: Path) -> CollisionShape | None:
    geometry = element.find("geometry")
    if geometry is None or len(geometry) == 0:
        return None
    shape = geometry[0]
    origin = _origin(element.find("origin"))
    if shape.tag == "mesh":
        path = resolve_package_uri(shape.get("filename", ""), relative_to=urdf_dir)
        return CollisionShape("mesh", origin, mesh_path=path, scale=_floats(shape.get("scale"), (1.0,) * 3))
    if shape.tag == "box":
        return CollisionShape("box", origin, size=_floats(shape.get("size"), ()))
    if shape.tag == "sphere":
        return CollisionShape("sphere", origin, size=(float(shape.get("radius")),))
    if shape.tag == "cylinder":
        return CollisionShape("cylinder", origin, size=(float(shape.get("radius")), float(shape.get("length"))))
    return None


def load_urdf(spec: str | Path) -> Urdf:
    """Parse a URDF given as "<source>:<rel path>" (see armaware_ros.assets) or a file path."""
    path = resolve(str(spec))
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ValueError(f"URDF {path} is not valid XML: {exc}") from exc
    if root.tag != "robot":
        raise ValueError(f"URDF {path}: root element is <{root.tag}>, expected <robot>")
    urdf = Urdf(path=path)
    for link in root.findall("link"):
        shapes = [_collision(c, path.parent) for c in link.findall("collision")]
        urdf.collisions[link.get("name")] = [s for s in shapes if s is not None]
    for element in root.findall("joint"):
        jtype = element.get("type")
        limit = element.find("limit")
        lower, upper = -math.inf, math.inf
        if jtype in ("revolute", "prismatic") and limit is not None:
            lower, upper = float(limit.get("lower", "0")), float(limit.get("upper", "0"))
        axis = np.array(_floats(element.find("axis").get("xyz") if element.find("axis") is not None else None,
                                (1.0, 0.0, 0.0)))
        urdf.joints[element.get("name")] = Joint(
            name=element.get("name"),
            type=jtype,
            parent=element.find("parent").get("link"),
            child=element.find("child").get("link"),
            origin=_origin(element.find("origin")),
            axis=axis / np.linalg.norm(axis),
            lower=lower,
            upper=upper,
        )
    return urdf

"""A dexterous hand described by a URDF, turned into an MJCF body tree for MuJoCo.

The hand config (config/hands/<name>.yaml) names the URDF (an asset spec, see
armaware_ros.assets), the base link and the joint order. The MJCF is written by this
module rather than by MuJoCo's URDF importer so that the result is fully controlled:
collision geoms are the URDF's collision primitives, the URDF's STL visuals are kept as
non-colliding geoms for rendering (DAE visuals are dropped), joint damping / friction
come from the config (the URDF's values would freeze the fingers), and each finger joint
gets a position servo.

The base link becomes a mocap body: a 6-DoF base that is driven kinematically to the
target wrist pose, so the wrist never yields to contact forces.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from armaware_ros.assets import resolve, resolve_package_uri
from armaware_ros.kinematics.config_paths import config_dir

DEFAULT_HAND = "allegro_right"


def rpy_to_quat_wxyz(rpy) -> np.ndarray:
    """URDF roll-pitch-yaw (fixed axes X, Y, Z) -> MuJoCo quaternion (w, x, y, z)."""
    r, p, y = (float(v) for v in rpy)
    cr, sr = np.cos(r / 2), np.sin(r / 2)
    cp, sp = np.cos(p / 2), np.sin(p / 2)
    cy, sy = np.cos(y / 2), np.sin(y / 2)
    return np.array([
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ])


def _floats(text: str | None, default: str) -> list[float]:
    return [float(v) for v in (text if text is not None else default).split()]


def _fmt(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)


@dataclass
class _Geom:
    kind: str  # box | sphere | cylinder | mesh
    size: list[float]
    pos: list[float]
    quat: np.ndarray
    mesh_file: Path | None = None
    collision: bool = True


@dataclass
class _Link:
    name: str
    mass: float = 0.0
    inertial_pos: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    inertia: list[float] = field(default_factory=lambda: [1e-6, 1e-6, 1e-6])
    geoms: list[_Geom] = field(default_factory=list)


@dataclass
class _Joint:
    name: str
    kind: str
    parent: str
    child: str
    pos: list[float]
    quat: np.ndarray
    axis: list[float]
    lower: float
    upper: float


@dataclass
class HandConfig:
    """The parsed hand YAML (see config/hands/allegro_right.yaml for the meaning of each key)."""

    name: str
    urdf: str
    base_link: str
    joints: list[str]
    fingers: dict[str, list[str]]
    lower: np.ndarray
    upper: np.ndarray
    open_pose: np.ndarray
    closing_direction: np.ndarray
    palm_normal: np.ndarray
    finger_axis: np.ndarray
    palm_center: np.ndarray
    kp: float
    kv: float
    force_limit: float
    joint_damping: float
    joint_armature: float
    opening_margin: float  # rad, grasp check start: fingers opened from the target joints by this
    squeeze_offset: float  # rad, grasp check squeeze: servos aim this far beyond the target joints

    @property
    def dof(self) -> int:
        return len(self.joints)


def hand_config_path(name: str = DEFAULT_HAND) -> Path:
    return config_dir() / "hands" / f"{name}.yaml"


def load_hand_config(name_or_path: str | Path = DEFAULT_HAND) -> HandConfig:
    """Load config/hands/<name>.yaml (or a YAML path) into a HandConfig."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = hand_config_path(str(name_or_path))
    if not path.is_file():
        raise FileNotFoundError(f"hand config not found: {path}")
    raw = yaml.safe_load(path.read_text())
    n = len(raw["joints"])
    arrays = {}
    for key in ("lower", "upper", "open_pose", "closing_direction"):
        arrays[key] = np.asarray(raw[key], dtype=np.float64)
        if arrays[key].shape != (n,):
            raise ValueError(f"{path}: '{key}' has {arrays[key].size} entries, expected one per joint ({n})")
    act = raw["actuator"]
    return HandConfig(
        name=raw["name"], urdf=raw["urdf"], base_link=raw["base_link"], joints=list(raw["joints"]),
        fingers={k: list(v) for k, v in raw["fingers"].items()},
        palm_normal=np.asarray(raw["palm_normal"], float), finger_axis=np.asarray(raw["finger_axis"], float),
        palm_center=np.asarray(raw["palm_center"], float),
        kp=float(act["kp"]), kv=float(act["kv"]), force_limit=float(act["force_limit"]),
        joint_damping=float(raw["joint_damping"]), joint_armature=float(raw["joint_armature"]),
        opening_margin=float(raw["grasp_check"]["opening_margin"]),
        squeeze_offset=float(raw["grasp_check"]["squeeze_offset"]),
        **arrays,
    )


class HandModel:
    """Kinematic tree of the hand read from its URDF, emitted as MJCF."""

    def __init__(self, config: HandConfig | str = DEFAULT_HAND):
        self.config = config if isinstance(config, HandConfig) else load_hand_config(config)
        self.urdf_path = resolve(self.config.urdf)
        self._links, self._joints = self._parse(self.urdf_path)
        self._check_config()

    # ---- URDF parsing -------------------------------------------------------------------
    @staticmethod
    def _parse(urdf_path: Path) -> tuple[dict[str, _Link], list[_Joint]]:
        root = ET.parse(urdf_path).getroot()
        links: dict[str, _Link] = {}
        for el in root.findall("link"):
            link = _Link(el.get("name"))
            inertial = el.find("inertial")
            if inertial is not None:
                link.mass = float(inertial.find("mass").get("value"))
                origin = inertial.find("origin")
                link.inertial_pos = _floats(origin.get("xyz") if origin is not None else None, "0 0 0")
                i = inertial.find("inertia").attrib
                link.inertia = [float(i["ixx"]), float(i["iyy"]), float(i["izz"])]
            for tag, collision in (("collision", True), ("visual", False)):
                for g in el.findall(tag):
                    geom = HandModel._parse_geom(g, urdf_path, collision)
                    if geom is not None:
                        link.geoms.append(geom)
            links[link.name] = link
        joints = []
        for el in root.findall("joint"):
            origin = el.find("origin")
            limit = el.find("limit")
            axis = el.find("axis")
            joints.append(_Joint(
                name=el.get("name"), kind=el.get("type"),
                parent=el.find("parent").get("link"), child=el.find("child").get("link"),
                pos=_floats(origin.get("xyz") if origin is not None else None, "0 0 0"),
                quat=rpy_to_quat_wxyz(_floats(origin.get("rpy") if origin is not None else None, "0 0 0")),
                axis=_floats(axis.get("xyz") if axis is not None else None, "1 0 0"),
                lower=float(limit.get("lower", 0)) if limit is not None else 0.0,
                upper=float(limit.get("upper", 0)) if limit is not None else 0.0,
            ))
        return links, joints

    @staticmethod
    def _parse_geom(el: ET.Element, urdf_path: Path, collision: bool) -> _Geom | None:
        origin = el.find("origin")
        pos = _floats(origin.get("xyz") if origin is not None else None, "0 0 0")
        quat = rpy_to_quat_wxyz(_floats(origin.get("rpy") if origin is not None else None, "0 0 0"))
        shape = el.find("geometry")[0]
        if shape.tag == "box":
            return _Geom("box", [v / 2 for v in _floats(shape.get("size"), "")], pos, quat, collision=collision)
        if shape.tag == "sphere":
            return _Geom("sphere", [float(shape.get("radius"))], pos, quat, collision=collision)
        if shape.tag == "cylinder":
            return _Geom("cylinder", [float(shape.get("radius")), float(shape.get("length")) / 2], pos, quat,
                         collision=collision)
        if shape.tag == "mesh":
            path = resolve_package_uri(shape.get("filename"), relative_to=urdf_path.parent)
            if path.suffix.lower() != ".stl" or not path.is_file():
                return None  # MuJoCo reads STL / OBJ only; DAE visuals are dropped
            return _Geom("mesh", [], pos, quat, mesh_file=path, collision=collision)
        raise ValueError(f"{urdf_path}: unsupported URDF geometry <{shape.tag}>")

    def _check_config(self) -> None:
        cfg = self.config
        if cfg.base_link not in self._links:
            raise ValueError(f"base link '{cfg.base_link}' is not a link of {self.urdf_path}")
        by_name = {j.name: j for j in self._joints}
        for i, name in enumerate(cfg.joints):
            if name not in by_name or by_name[name].kind != "revolute":
                raise ValueError(f"hand joint '{name}' is not a revolute joint of {self.urdf_path}")
            j = by_name[name]
            if abs(j.lower - cfg.lower[i]) > 1e-6 or abs(j.upper - cfg.upper[i]) > 1e-6:
                raise ValueError(f"limits of '{name}' in the hand config disagree with the URDF "
                                 f"({cfg.lower[i]}, {cfg.upper[i]}) vs ({j.lower}, {j.upper})")
        movable = {j.name for j in self._joints if j.kind != "fixed"}
        if movable != set(cfg.joints):
            raise ValueError(f"hand config joints do not match the URDF's movable joints: {sorted(movable)}")
        if np.any(cfg.open_pose < cfg.lower) or np.any(cfg.open_pose > cfg.upper):
            raise ValueError("hand open_pose is outside the joint limits")

    # ---- MJCF emission ------------------------------------------------------------------
    def mesh_assets(self, prefix: str = "hand_") -> list[tuple[str, Path]]:
        """(name, file) for each STL visual mesh, to go into the MJCF <asset> section."""
        out = []
        for link in self._links.values():
            for k, g in enumerate(g for g in link.geoms if g.kind == "mesh"):
                out.append((f"{prefix}{link.name}_{k}", g.mesh_file))
        return out

    def mjcf_assets(self, prefix: str = "hand_") -> str:
        return "\n".join(f'<mesh name="{name}" file="{path}"/>' for name, path in self.mesh_assets(prefix))

    def mjcf_body(self, prefix: str = "hand_", visuals: bool = True) -> str:
        """The hand's <body> tree; its root (the base link) is a mocap body named `<prefix>base`."""
        children: dict[str, list[_Joint]] = {}
        for j in self._joints:
            children.setdefault(j.parent, []).append(j)
        cfg = self.config

        def link_xml(link_name: str, joint: _Joint | None, depth: int) -> str:
            link = self._links[link_name]
            pad = "  " * depth
            if joint is None:
                head = f'{pad}<body name="{prefix}base" mocap="true">'
            else:
                head = (f'{pad}<body name="{prefix}{link_name}" pos="{_fmt(joint.pos)}" '
                        f'quat="{_fmt(joint.quat)}">')
            lines = [head]
            if link.mass > 0:
                lines.append(f'{pad}  <inertial pos="{_fmt(link.inertial_pos)}" mass="{link.mass:.9g}" '
                             f'diaginertia="{_fmt(link.inertia)}"/>')
            if joint is not None and joint.kind == "revolute":
                lines.append(
                    f'{pad}  <joint name="{prefix}{joint.name}" type="hinge" axis="{_fmt(joint.axis)}" '
                    f'range="{joint.lower:.9g} {joint.upper:.9g}" limited="true" '
                    f'damping="{cfg.joint_damping}" armature="{cfg.joint_armature}"/>')
            mesh_k = 0
            for k, g in enumerate(link.geoms):
                common = f'pos="{_fmt(g.pos)}" quat="{_fmt(g.quat)}"'
                if g.collision:
                    lines.append(f'{pad}  <geom name="{prefix}{link_name}_c{k}" type="{g.kind}" '
                                 f'size="{_fmt(g.size)}" {common} class="hand_collision"/>')
                elif visuals and g.kind == "mesh":
                    lines.append(f'{pad}  <geom type="mesh" mesh="{prefix}{link_name}_{mesh_k}" {common} '
                                 f'class="hand_visual"/>')
                if g.kind == "mesh":
                    mesh_k += 1
            for child in children.get(link_name, []):
                lines.append(link_xml(child.child, child, depth + 1))
            lines.append(f"{pad}</body>")
            return "\n".join(lines)

        return link_xml(cfg.base_link, None, 0)

    def mjcf_actuators(self, prefix: str = "hand_") -> str:
        cfg = self.config
        return "\n".join(
            f'<position name="{prefix}act_{name}" joint="{prefix}{name}" kp="{cfg.kp}" kv="{cfg.kv}" '
            f'ctrlrange="{lo:.9g} {hi:.9g}" forcerange="{-cfg.force_limit} {cfg.force_limit}"/>'
            for name, lo, hi in zip(cfg.joints, cfg.lower, cfg.upper, strict=True))

    def mjcf_defaults(self) -> str:
        return ('<default class="hand_collision"><geom contype="2" conaffinity="1" group="3" '
                'rgba="0.3 0.3 0.35 1"/></default>\n'
                '<default class="hand_visual"><geom contype="0" conaffinity="0" group="1" '
                'rgba="0.42 0.42 0.46 1" mass="0"/></default>')

    def standalone_mjcf(self) -> str:
        """A complete MJCF with only the hand (for inspection and FK)."""
        return (f'<mujoco model="{self.config.name}"><compiler angle="radian"/>'
                f"<default>{self.mjcf_defaults()}</default>"
                f"<asset>{self.mjcf_assets()}</asset>"
                f"<worldbody>{self.mjcf_body()}</worldbody>"
                f"<actuator>{self.mjcf_actuators()}</actuator></mujoco>")

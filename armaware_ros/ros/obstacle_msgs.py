"""armaware_interfaces/Obstacle (shape_msgs/SolidPrimitive + pose) -> scene Obstacle."""

from __future__ import annotations

from armaware_ros.ros.conversions import MessageValueError, pose_to_matrix
from armaware_ros.scene.scene import Obstacle

# shape_msgs/SolidPrimitive type constants and dimension indices.
BOX, SPHERE, CYLINDER, CONE = 1, 2, 3, 4


def obstacle_from_msg(msg) -> Obstacle:
    oid = msg.id or ""
    if not oid:
        raise MessageValueError("obstacle has an empty id")
    dims = [float(v) for v in msg.shape.dimensions]
    pose = pose_to_matrix(msg.pose, f"obstacle '{oid}' pose")
    kind = msg.shape.type
    try:
        if kind == BOX:
            _need(dims, 3, oid, "BOX [x, y, z]")
            return Obstacle(oid, "box", pose, size=tuple(dims[:3]))
        if kind == SPHERE:
            _need(dims, 1, oid, "SPHERE [radius]")
            return Obstacle(oid, "sphere", pose, radius=dims[0])
        if kind == CYLINDER:
            _need(dims, 2, oid, "CYLINDER [height, radius]")
            return Obstacle(oid, "cylinder", pose, radius=dims[1], length=dims[0])
    except ValueError as exc:
        raise MessageValueError(str(exc)) from exc
    raise MessageValueError(f"obstacle '{oid}': SolidPrimitive type {kind} is not supported (BOX, SPHERE, CYLINDER)")


def _need(dims: list[float], n: int, oid: str, what: str) -> None:
    if len(dims) < n:
        raise MessageValueError(f"obstacle '{oid}': {what} needs {n} dimensions, got {dims}")

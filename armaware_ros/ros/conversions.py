"""geometry_msgs / sensor_msgs <-> numpy for poses, transforms and joint states."""

from __future__ import annotations

import numpy as np

UNIT_QUATERNION_TOLERANCE = 1e-3


class MessageValueError(ValueError):
    """A message field holds a value the grasp server cannot use."""


def quaternion_xyzw_to_matrix(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quaternion_xyzw(R: np.ndarray) -> np.ndarray:
    """Rotation matrix -> unit quaternion (x, y, z, w), w >= 0 (Shepperd's method)."""
    m = R
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    q = np.asarray(q, dtype=np.float64)
    q /= np.linalg.norm(q)
    return q if q[3] >= 0 else -q


def _checked_quaternion(q, what: str) -> np.ndarray:
    q = np.array([q.x, q.y, q.z, q.w], dtype=np.float64)
    if not np.isfinite(q).all():
        raise MessageValueError(f"{what} rotation has non-finite components {q.tolist()}")
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > UNIT_QUATERNION_TOLERANCE:
        raise MessageValueError(f"{what} rotation is not a unit quaternion (norm {norm:.6f})")
    return q / norm


def transform_to_matrix(msg, what: str = "transform") -> np.ndarray:
    """geometry_msgs/Transform -> 4x4. An all-zero message (the default) means identity."""
    t = np.array([msg.translation.x, msg.translation.y, msg.translation.z], dtype=np.float64)
    r = msg.rotation
    if t.tolist() == [0.0, 0.0, 0.0] and (r.x, r.y, r.z, r.w) == (0.0, 0.0, 0.0, 0.0):
        return np.eye(4)
    if not np.isfinite(t).all():
        raise MessageValueError(f"{what} translation has non-finite components {t.tolist()}")
    T = np.eye(4)
    T[:3, :3] = quaternion_xyzw_to_matrix(_checked_quaternion(r, what))
    T[:3, 3] = t
    return T


def pose_to_matrix(msg, what: str = "pose") -> np.ndarray:
    p = np.array([msg.position.x, msg.position.y, msg.position.z], dtype=np.float64)
    if not np.isfinite(p).all():
        raise MessageValueError(f"{what} position has non-finite components {p.tolist()}")
    T = np.eye(4)
    T[:3, :3] = quaternion_xyzw_to_matrix(_checked_quaternion(msg.orientation, what))
    T[:3, 3] = p
    return T


def matrix_to_pose(T: np.ndarray, pose_msg):
    """Fill and return a geometry_msgs/Pose from a 4x4."""
    q = matrix_to_quaternion_xyzw(np.asarray(T[:3, :3], dtype=np.float64))
    pose_msg.position.x, pose_msg.position.y, pose_msg.position.z = (float(v) for v in T[:3, 3])
    o = pose_msg.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in q)
    return pose_msg


def joint_positions(msg, names: list[str], what: str = "joint state") -> np.ndarray:
    """Positions of `names` (in that order) from a sensor_msgs/JointState, or a clear error."""
    if len(msg.position) != len(msg.name):
        raise MessageValueError(f"{what} has {len(msg.name)} names but {len(msg.position)} positions")
    by_name = dict(zip(msg.name, msg.position, strict=True))
    missing = [n for n in names if n not in by_name]
    if missing:
        raise MessageValueError(f"{what} lacks joints {missing}; it has {list(msg.name)}")
    q = np.array([by_name[n] for n in names], dtype=np.float64)
    if not np.isfinite(q).all():
        raise MessageValueError(f"{what} has non-finite positions")
    return q

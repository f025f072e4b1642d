"""RankedGrasps -> visualization_msgs/MarkerArray for RViz: a palm-normal arrow per grasp
and the arm configuration q* as a line through its link origins."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point
from visualization_msgs.msg import Marker, MarkerArray

from armaware_ros.grasp_result import RankedGrasps
from armaware_ros.ros.conversions import matrix_to_pose

APPROACH_AXIS = 0  # the Allegro palm normal is +x of palm_link
ARROW_LENGTH_M = 0.08


def _stamp(marker: Marker, frame_id: str, stamp) -> None:
    marker.header.frame_id = frame_id
    if stamp is not None:
        marker.header.stamp = stamp


def _color(marker: Marker, feasible: bool, score: float) -> None:
    marker.color.a = 0.9
    if feasible:
        marker.color.g, marker.color.b = 0.4 + 0.6 * float(np.clip(score, 0, 1)), 0.2
    else:
        marker.color.r = 0.9


def to_marker_array(result: RankedGrasps, frame_id: str, stamp, max_grasps: int = 10) -> MarkerArray:
    out = MarkerArray()
    clear = Marker()
    clear.action = Marker.DELETEALL
    out.markers.append(clear)
    for i in range(min(len(result), max_grasps)):
        T = result.wrist_poses[i]
        arrow = Marker()
        _stamp(arrow, frame_id, stamp)
        arrow.ns, arrow.id, arrow.type, arrow.action = "grasps", i, Marker.ARROW, Marker.ADD
        start = T[:3, 3] - ARROW_LENGTH_M * T[:3, APPROACH_AXIS]
        arrow.points = [Point(x=float(a), y=float(b), z=float(c)) for a, b, c in (start, T[:3, 3])]
        arrow.scale.x, arrow.scale.y, arrow.scale.z = 0.008, 0.016, 0.02
        arrow.pose.orientation.w = 1.0
        _color(arrow, bool(result.feasible[i]), float(result.scores[i]))
        out.markers.append(arrow)
        frame = Marker()
        _stamp(frame, frame_id, stamp)
        frame.ns, frame.id, frame.type, frame.action = "wrist", i, Marker.CUBE, Marker.ADD
        matrix_to_pose(T, frame.pose)
        frame.scale.x, frame.scale.y, frame.scale.z = 0.02, 0.09, 0.1
        _color(frame, bool(result.feasible[i]), float(result.scores[i]))
        frame.color.a = 0.35
        out.markers.append(frame)
        if result.arm_link_positions is not None:
            line = Marker()
            _stamp(line, frame_id, stamp)
            line.ns, line.id, line.type, line.action = "arm", i, Marker.LINE_STRIP, Marker.ADD
            line.points = [Point(x=float(a), y=float(b), z=float(c)) for a, b, c in result.arm_link_positions[i]]
            line.scale.x = 0.02
            line.pose.orientation.w = 1.0
            _color(line, bool(result.feasible[i]), float(result.scores[i]))
            line.color.a = 0.6 if i == 0 else 0.2
            out.markers.append(line)
    return out

from armaware_interfaces.msg import Grasp, GraspArray, Obstacle
from armaware_interfaces.srv import ExecuteGrasp, GenerateGrasps
from rclpy.serialization import deserialize_message, serialize_message


def _grasp(i: int) -> Grasp:
    g = Grasp()
    g.wrist_pose.position.x = 0.1 * i
    g.wrist_pose.orientation.w = 1.0
    g.hand.name = [f"joint_{k}.0" for k in range(16)]
    g.hand.position = [0.01 * k for k in range(16)]
    g.arm.name = [f"arm_{k}" for k in range(6)]
    g.arm.position = [0.1, -1.2, 1.3, 0.0, 1.57, -0.3]
    # float32 fields: values exactly representable so that equality is exact after the round trip.
    g.score, g.min_clearance, g.reach_error_m, g.reach_error_rad = 0.75, -2.0**-9, 2.0**-13, 2.0**-9
    g.joint_distance, g.feasible, g.ik_branch = 0.4375, True, 5
    return g


def test_grasp_round_trip():
    g = _grasp(3)
    back = deserialize_message(serialize_message(g), Grasp)
    assert back == g
    assert back.hand.position[15] == g.hand.position[15]
    assert back.ik_branch == 5 and back.feasible


def test_grasp_array_round_trip():
    msg = GraspArray()
    msg.header.frame_id = "base"
    msg.grasps = [_grasp(i) for i in range(7)]
    back = deserialize_message(serialize_message(msg), GraspArray)
    assert back == msg
    assert [g.wrist_pose.position.x for g in back.grasps] == [g.wrist_pose.position.x for g in msg.grasps]


def test_service_types_have_documented_fields():
    req = GenerateGrasps.Request()
    for field in ("cloud", "cloud_to_base", "num_grasps", "num_candidates", "method", "use_joint_proximity",
                  "reference", "extra_obstacles", "seed"):
        assert hasattr(req, field), field
    resp = GenerateGrasps.Response()
    for field in ("success", "message", "grasps", "candidates", "feasible", "elapsed_s"):
        assert hasattr(resp, field), field
    exe = ExecuteGrasp.Response()
    assert hasattr(exe, "lift_height") and hasattr(exe, "arm_collision")
    ob = Obstacle()
    assert hasattr(ob, "shape") and hasattr(ob, "pose") and hasattr(ob, "id")

"""grasp_server: arm-aware dexterous grasps as a ROS 2 service, a thin layer over GraspPipeline.

Service  ~/generate_grasps (armaware_interfaces/srv/GenerateGrasps)
Topics   in:  <cloud_topic> (PointCloud2, sensor-data QoS), <joint_states_topic> (JointState),
              ~/regrasp (std_msgs/Empty: regrasp the latest cloud with joint proximity),
              ~/obstacles/add (armaware_interfaces/Obstacle), ~/obstacles/remove (std_msgs/String id)
         out: ~/grasps (GraspArray), ~/markers (MarkerArray), /diagnostics (one status per request)
"""

from __future__ import annotations

import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from armaware_interfaces.msg import GraspArray, Obstacle
from armaware_interfaces.srv import GenerateGrasps
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Empty, String
from visualization_msgs.msg import MarkerArray

from armaware_ros.allocator import keep_freed_memory
from armaware_ros.cloud_checks import CloudError, check_object_cloud
from armaware_ros.grasp_request import COLLISION_CHECKS, METHODS, GraspRequest
from armaware_ros.guidance.options import START_NOISE_POOL
from armaware_ros.ros.conversions import MessageValueError, joint_positions, transform_to_matrix
from armaware_ros.ros.grasp_msgs import to_grasp_msgs
from armaware_ros.ros.marker_msgs import to_marker_array
from armaware_ros.ros.node_runner import spin_node
from armaware_ros.ros.obstacle_msgs import obstacle_from_msg
from armaware_ros.ros.pointcloud2 import PointCloudError, read_xyz
from armaware_ros.ros.server_params import default_params_file
from armaware_ros.sampling_settings import SAMPLING_SETTINGS

REQUEST_ERRORS = (CloudError, PointCloudError, MessageValueError, ValueError)


def _int(description: str, low: int, high: int) -> ParameterDescriptor:
    return ParameterDescriptor(type=ParameterType.PARAMETER_INTEGER, description=description,
                               integer_range=[IntegerRange(from_value=low, to_value=high, step=1)])


def _float(description: str, low: float, high: float) -> ParameterDescriptor:
    return ParameterDescriptor(type=ParameterType.PARAMETER_DOUBLE, description=description,
                               floating_point_range=[FloatingPointRange(from_value=low, to_value=high, step=0.0)])


def _text(description: str, read_only: bool = False) -> ParameterDescriptor:
    return ParameterDescriptor(type=ParameterType.PARAMETER_STRING, description=description, read_only=read_only)


def _flag(description: str) -> ParameterDescriptor:
    return ParameterDescriptor(type=ParameterType.PARAMETER_BOOL, description=description)


PARAMETERS = {
    # name: (default, descriptor)
    "arm": ("ur5", _text("arm config name in config/arms or a YAML path", read_only=True)),
    "scene": ("s1_corridor", _text("scene config name in config/scenes or a YAML path", read_only=True)),
    "weights": ("", _text("grasp model weights file; empty: the shipped models/ weights", read_only=True)),
    "sampler_config": ("", _text("sampler YAML; empty: config/sampler.yaml", read_only=True)),
    "base_frame": ("base", _text("frame of the arm base; grasps are published in it")),
    "cloud_topic": ("/object_cloud", _text("object PointCloud2 topic", read_only=True)),
    "joint_states_topic": ("/joint_states", _text("arm JointState topic", read_only=True)),
    "method": ("guided", _text(f"default sampling method, one of {METHODS}")),
    "num_candidates": (40, _int("candidates sampled per request when the request says 0", 1, 10000)),
    "num_grasps": (10, _int("ranked grasps published by topic-driven regrasping", 1, 1000)),
    "ddim_steps": (10, _int("DDIM denoising steps T_N", 1, 100)),
    "max_num_grasps": (1000, _int("largest num_grasps a request may ask", 1, 10000)),
    "max_num_candidates": (4000, _int("largest num_candidates a request may ask", 1, 100000)),
    "max_cloud_points": (1_000_000, _int("largest cloud accepted, in points", 32, 50_000_000)),
    "lambda_c": (-1.0, _float("initial constraint weight lambda_c; < 0: sampler.yaml's", -1.0, 1e6)),
    "lambda_s": (-1.0, _float("joint-proximity weight lambda_s; < 0: sampler.yaml's", -1.0, 1e6)),
    "guidance_iterations": (-1, _int("guidance steps per denoising step; < 1: sampler.yaml's", -1, 100)),
    "guidance_after_fit": (-1, _int("guidance steps after the cloud fit for the candidates it left infeasible; "
                                    "< 0: sampler.yaml's, 0: none", -1, 100)),
    "reach_steps_after_fit": (-1, _int("further guidance steps after those for the candidates still out of reach; "
                                       "< 0: sampler.yaml's, 0: none", -1, 100)),
    "start_noise_choices": (-1, _int("start noises each guided candidate chooses from, by g of its unguided sample; "
                                     "< 1: sampler.yaml's, 1: its own only", -1, 64)),
    "start_noise_pool": ("", _text("how the start noises are kept: shared (the request's best go to its candidates) or "
                                   "candidate (each keeps the best of its own); empty: sampler.yaml's")),
    "start_noise_evaluator": (-1.0, _float("weight of the grasp evaluator's -log P(success) in the start noise "
                                           "choice's score; < 0: sampler.yaml's, 0: g alone", -1.0, 100.0)),
    "unguided_first_fraction": (-1.0, _float("share of the first denoising steps left unguided (rounded down); "
                                             "< 0: sampler.yaml's, 0: every step guided", -1.0, 0.99)),
    "iterations_until_feasible": (-1, _int("1: a candidate found feasible takes no further guidance iteration of a "
                                           "denoising step, 0: every iteration for every candidate; "
                                           "-1: sampler.yaml's for the arm", -1, 1)),
    "compile_constraints": (False, _flag("torch.compile the constraint evaluation: 2-3x faster for tens of "
                                         "candidates; compiled during the warm-up (minutes)")),
    "fit_to_cloud": (True, _flag("fit each grasp to the cloud (back off until clear, close the fingers to first "
                                 "contact) before it is judged and ranked")),
    "fit_keeps_feasibility": (True, _flag("keep the fit only where it does not make a feasible grasp infeasible "
                                          "by collision_check's verdict (one more constraint evaluation per request)")),
    "collision_check": ("meshes", _text("scene verdict of feasibility: meshes (the robot's collision meshes in MuJoCo, "
                                        "as the benchmark's CFR) or spheres (the guidance's sphere model)")),
    "regrasp_on_cloud": (False, _flag("regrasp (with joint proximity) on every new cloud")),
    "markers_max": (10, _int("grasps drawn on ~/markers", 0, 1000)),
    "warm_up": (True, _flag("generate with and without joint proximity before serving (compiles kernels)")),
}


class GraspServer(Node):
    def __init__(self, pipeline=None) -> None:
        super().__init__("grasp_server")
        for name, (default, descriptor) in PARAMETERS.items():
            self.declare_parameter(name, default, descriptor)
        self.add_on_set_parameters_callback(self._validate_parameters)

        # All torch work (loading, warm-up, every generation) runs on this one thread, whichever
        # executor thread took the request. Each thread that calls torch's OpenMP code gets a
        # thread pool of its own, and once two such pools exist on this 2-core CPU both run
        # slower: a 40-candidate request took 128-133 ms on a thread other than the one that had
        # loaded the model, 110-120 ms where one thread did everything (one-off in-process
        # timings). Requests queue here; on two cores running them side by side is no faster.
        self._inference = ThreadPoolExecutor(max_workers=1, thread_name_prefix="grasp_inference")
        if pipeline is None:
            from armaware_ros.pipeline import GraspPipeline

            pipeline = self._inference.submit(
                GraspPipeline.load, arm=self._p("arm"), scene=self._p("scene"), weights=self._p("weights"),
                sampler_config=self._p("sampler_config")).result()
        self.pipeline = pipeline
        if self._p("warm_up"):
            self.get_logger().info("warming up (generations with and without joint proximity compile the kernels) ...")
            seconds = self._inference.submit(pipeline.warm_up, int(self._p("num_candidates")),
                                             **self._generate_options()).result()
            self.get_logger().info(f"warm-up took {seconds:.1f} s")
        self._lock = threading.Lock()
        self._latest_cloud: PointCloud2 | None = None
        self._latest_joints: JointState | None = None
        self._regrasp_busy = threading.Lock()

        topics = MutuallyExclusiveCallbackGroup()
        work = ReentrantCallbackGroup()  # requests are served in parallel by the multi-threaded executor
        self.create_subscription(PointCloud2, self._p("cloud_topic"), self._on_cloud, qos_profile_sensor_data,
                                 callback_group=topics)
        self.create_subscription(JointState, self._p("joint_states_topic"), self._on_joints, 10,
                                 callback_group=topics)
        self.create_subscription(Obstacle, "~/obstacles/add", self._on_add_obstacle, 10, callback_group=topics)
        self.create_subscription(String, "~/obstacles/remove", self._on_remove_obstacle, 10, callback_group=topics)
        self.create_subscription(Empty, "~/regrasp", lambda _msg: self._regrasp(), 10, callback_group=work)
        self._grasps_pub = self.create_publisher(GraspArray, "~/grasps", 10)
        self._markers_pub = self.create_publisher(MarkerArray, "~/markers", 10)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_service(GenerateGrasps, "~/generate_grasps", self._on_generate, callback_group=work)
        self.get_logger().info(
            f"grasp_server ready: arm={self._p('arm')} scene={self._p('scene')} method={self._p('method')} "
            f"service {self.resolve_service_name('~/generate_grasps')}"
        )

    def destroy_node(self) -> None:
        self._inference.shutdown(wait=True, cancel_futures=True)
        super().destroy_node()

    def _p(self, name: str):
        return self.get_parameter(name).value

    def _generate_options(self) -> dict:
        """The sampling settings of this node's parameters (armaware_ros.sampling_settings, each under
        its own name but `steps`, the parameter `ddim_steps`), for GraspPipeline.generate."""
        settings = {name: self._p("ddim_steps" if name == "steps" else name) for name in SAMPLING_SETTINGS}
        return {**settings, "collision_check": str(self._p("collision_check"))}

    def _validate_parameters(self, params) -> SetParametersResult:
        for p in params:
            if p.name == "collision_check" and p.value not in COLLISION_CHECKS:
                return SetParametersResult(successful=False,
                                           reason=f"collision_check must be one of {COLLISION_CHECKS}, got '{p.value}'")
            if p.name == "start_noise_pool" and p.value and p.value not in START_NOISE_POOL:
                return SetParametersResult(successful=False, reason=f"start_noise_pool must be empty or one of "
                                                                    f"{START_NOISE_POOL}, got '{p.value}'")
            if p.name == "method" and p.value not in METHODS:
                return SetParametersResult(successful=False, reason=f"method must be one of {METHODS}, got '{p.value}'")
            if p.name == "num_grasps" and "num_candidates" not in [q.name for q in params] \
                    and p.value > self._p("num_candidates"):
                return SetParametersResult(successful=False, reason="num_grasps must not exceed num_candidates")
        return SetParametersResult(successful=True)

    # ---- topics ---------------------------------------------------------------------------
    def _on_cloud(self, msg: PointCloud2) -> None:
        with self._lock:
            self._latest_cloud = msg
        if self._p("regrasp_on_cloud"):
            threading.Thread(target=self._regrasp, daemon=True).start()

    def _on_joints(self, msg: JointState) -> None:
        with self._lock:
            self._latest_joints = msg

    def _on_add_obstacle(self, msg) -> None:
        try:
            replaced = self.pipeline.scene.add(obstacle_from_msg(msg))
            self.get_logger().info(f"obstacle '{msg.id}' {'replaced' if replaced else 'added'}")
        except REQUEST_ERRORS as exc:
            self.get_logger().error(f"obstacle rejected: {exc}")

    def _on_remove_obstacle(self, msg: String) -> None:
        if self.pipeline.scene.remove(msg.data):
            self.get_logger().info(f"obstacle '{msg.data}' removed")
        else:
            self.get_logger().warning(f"no run-time obstacle '{msg.data}' to remove "
                                      f"(known: {self.pipeline.scene.run_time_ids()})")

    # ---- requests -------------------------------------------------------------------------
    def _cloud_in_base(self, cloud: PointCloud2, cloud_to_base) -> np.ndarray:
        if cloud is None or cloud.width * cloud.height == 0:
            with self._lock:
                cloud = self._latest_cloud
            if cloud is None:
                raise CloudError(f"request cloud is empty and no cloud was received on {self._p('cloud_topic')}")
        raw_count = int(cloud.width * cloud.height)
        max_points = int(self._p("max_cloud_points"))
        if raw_count > max_points:
            raise CloudError(f"cloud has {raw_count} points, above the limit of {max_points}")
        T = transform_to_matrix(cloud_to_base, "cloud_to_base")
        points = check_object_cloud(read_xyz(cloud), max_points=max_points, raw_count=raw_count)
        return points @ T[:3, :3].T + T[:3, 3]

    def _reference(self, reference: JointState | None) -> np.ndarray | None:
        names = self.pipeline.arm_joint_names
        if reference is not None and len(reference.name) > 0:
            return joint_positions(reference, names, "reference joint state")
        with self._lock:
            latest = self._latest_joints
        if latest is None:
            return None
        try:
            return joint_positions(latest, names, f"latest {self._p('joint_states_topic')}")
        except MessageValueError:
            return None  # e.g. a hand-only joint state; requests fall back to the arm's home

    def _build_request(self, msg) -> GraspRequest:
        method = msg.method or self._p("method")
        if method not in METHODS:
            raise ValueError(f"unknown method '{method}'; expected one of {METHODS}")
        num_grasps = int(msg.num_grasps)
        if num_grasps < 1:
            raise ValueError("num_grasps must be at least 1 (got 0)")
        if num_grasps > self._p("max_num_grasps"):
            raise ValueError(f"num_grasps={num_grasps} is above the limit of {self._p('max_num_grasps')}")
        num_candidates = int(msg.num_candidates) or max(int(self._p("num_candidates")), num_grasps)
        if num_candidates > self._p("max_num_candidates"):
            raise ValueError(f"num_candidates={num_candidates} is above the limit of {self._p('max_num_candidates')}")
        points = self._cloud_in_base(msg.cloud, msg.cloud_to_base)
        return GraspRequest(
            points_base=points, num_grasps=num_grasps, num_candidates=num_candidates, method=method,
            use_joint_proximity=bool(msg.use_joint_proximity), q_reference=self._reference(msg.reference),
            extra_obstacles=[obstacle_from_msg(o) for o in msg.extra_obstacles],
            seed=int(msg.seed) if msg.seed else int(time.time_ns() % (2**31)),
        )

    def _serve(self, msg, response):
        start = time.perf_counter()
        result = None
        try:
            request = self._build_request(msg)
            result = self._inference.submit(self.pipeline.generate, request, **self._generate_options()).result()
            response.grasps = to_grasp_msgs(result, stamp=self.get_clock().now().to_msg())
            response.candidates = int(result.candidates)
            response.feasible = int(result.num_feasible)
            response.success = bool(result.feasible.any())
            why = result.infeasibility_summary()
            if response.success:
                notes = [f"{response.feasible} of {response.candidates} candidates feasible ({request.method})"]
            else:
                hint = "" if why else ": the object may be out of reach or blocked"
                notes = [f"no feasible grasp among {response.candidates} candidates ({request.method})",
                         f"returned the best infeasible ones{hint}"]
            if result.num_self_colliding_total:
                notes.append(f"{result.num_self_colliding_total} more would be but for the robot colliding with itself")
            if why:
                notes.append(f"not feasible: {why}")
            response.message = "; ".join(notes)
        except REQUEST_ERRORS as exc:
            response.success = False
            response.message = str(exc)
        except Exception as exc:  # the node keeps serving whatever a request does
            self.get_logger().error(f"generate_grasps failed: {type(exc).__name__}: {exc}")
            response.success = False
            response.message = f"internal error: {type(exc).__name__}: {exc}"
        response.elapsed_s = float(time.perf_counter() - start)
        self._report(response, result)
        return response, result

    def _on_generate(self, msg, response):
        return self._serve(msg, response)[0]

    def _regrasp(self) -> None:
        if not self._regrasp_busy.acquire(blocking=False):
            return  # one regrasp at a time; a newer cloud is picked up by the next one
        try:
            msg = GenerateGrasps.Request()
            msg.num_grasps = int(self._p("num_grasps"))
            msg.use_joint_proximity = True
            response, result = self._serve(msg, GenerateGrasps.Response())
            if result is None:
                return
            stamp = self.get_clock().now().to_msg()
            out = GraspArray()
            out.header.frame_id, out.header.stamp = self._p("base_frame"), stamp
            out.grasps = list(response.grasps)
            self._grasps_pub.publish(out)
            self._markers_pub.publish(to_marker_array(result, self._p("base_frame"), stamp, self._p("markers_max")))
        finally:
            self._regrasp_busy.release()

    def _report(self, response, result=None) -> None:
        status = DiagnosticStatus(name="grasp_server: generate_grasps", hardware_id=self._p("arm"))
        status.level = DiagnosticStatus.OK if response.success else DiagnosticStatus.WARN
        status.message = response.message[:200]
        status.values = [KeyValue(key="candidates", value=str(response.candidates)),
                         KeyValue(key="feasible", value=str(response.feasible)),
                         KeyValue(key="elapsed_s", value=f"{response.elapsed_s:.4f}")]
        if result is not None:
            for key, n in (("out_of_reach", result.num_unreachable_total),
                           ("in_the_scene", result.num_colliding_total),
                           ("self_colliding", result.num_self_colliding_total)):
                if n is not None:
                    status.values.append(KeyValue(key=key, value=str(n)))
            for pair, n in list((result.collision_counts or {}).items())[:5]:
                status.values.append(KeyValue(key=f"in_the_scene: {pair}", value=str(n)))
        diag = DiagnosticArray(status=[status])
        diag.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics_pub.publish(diag)
        self.get_logger().info(f"generate_grasps: {response.message} [{response.elapsed_s * 1e3:.0f} ms]")


def main(args=None) -> int:
    argv = list(sys.argv if args is None else args)
    if "--params-file" not in argv:
        # The package's parameter file first, so that the caller's own -p overrides win.
        argv = argv[:1] + ["--ros-args", "--params-file", str(default_params_file()), "--"] + argv[1:]
    keep_freed_memory()
    return spin_node(GraspServer, "grasp_server", argv, num_threads=4)


if __name__ == "__main__":
    sys.exit(main())

"""armaware_ros: arm-aware dexterous grasp generation (ROS 2 Jazzy).

Everything below `armaware_ros.nodes` is plain torch / numpy and imports without rclpy.
"""

__version__ = "0.1.0"

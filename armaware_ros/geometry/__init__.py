"""Pose representations shared by the model, the constraints and the ROS layer."""

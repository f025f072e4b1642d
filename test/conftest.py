"""Test-wide settings: DDS stays on loopback, in a domain of this run's own."""

import os

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
# A domain per test run so parallel runs on one machine never see each other's nodes.
os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))
os.environ.setdefault("MUJOCO_GL", "osmesa")

"""Arm and hand kinematics: URDF chains, batched FK / Jacobians, IK solution sets, sphere models."""

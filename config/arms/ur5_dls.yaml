# The UR5 of ur5.yaml with the numeric IK of armaware_ros.kinematics.ik_dls (damped least squares from
# 8 seeds: the reference configuration, then 7 fixed Sobol points) instead of its 8 closed-form branches.
# What a URDF-only arm gets; the IK-count ablation's numeric variant (docs/results.md, "Thirty-third
# session"): with num_ik_solutions K the sampler keeps the first K seeds' solutions, the same as a
# solver of K seeds.
extends: ur5
ik:
  solver: dls
  num_solutions: 8

# Franka Emika Panda (example-robot-data panda_description, BSD-3) carrying an Allegro
# right hand instead of the Franka gripper: the chain stops at the flange panda_link8.
name: panda
urdf: example-robot-data:panda_description/urdf/panda.urdf
base_link: panda_link0
flange_link: panda_link8
joint_names: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
home: [0.0, -0.7854, 0.0, -2.3562, 0.0, 1.5708, 0.7854]

# Flange -> Allegro palm_link: wrist plate (z = -0.095 in palm_link) flat on the flange,
# fingers along the flange z axis, turned -pi/4 about z like Franka's own hand so that
# the palm normal lies in the plane of the flange's cable outlet, as on Franka's gripper.
mount:
  xyz: [0.0, 0.0, 0.095]
  rpy: [0.0, 0.0, -0.7853981633974483]

hand:
  # Allegro right hand (example-robot-data allegro_hand_description, BSD-3).
  name: allegro_right
  urdf: example-robot-data:allegro_hand_description/urdf/allegro_right_hand.urdf
  base_link: palm_link
  # Hand joints in the order the model predicts them (URDF order).
  joint_names: [joint_0.0, joint_1.0, joint_2.0, joint_3.0, joint_4.0, joint_5.0, joint_6.0, joint_7.0,
                joint_8.0, joint_9.0, joint_10.0, joint_11.0, joint_12.0, joint_13.0, joint_14.0, joint_15.0]
  # Flat open hand, thumb slightly rotated in (joint_12.0's lower limit is 0.263).
  open_pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.4, 0.0, 0.0, 0.0]
  spheres: ../hands/allegro_right_spheres.yaml

ik:
  solver: panda_analytic
  num_solutions: 10
  # The redundancy q7 is sampled on a fixed grid of `q7_samples` values inside its
  # limits; each sample contributes the branches listed (shoulder, wrist: 0 = '+',
  # 1 = '-'), in this order. num_solutions must equal q7_samples * len(branches).
  # Branch = [shoulder, wrist, elbow]; 0 = '+' root, 1 = '-' root. Shoulder '-' (q2 < 0,
  # the side of the home pose), both wrist roots, elbow '+' (the elbow '-' root lies inside
  # the q4 limits only with the arm nearly stretched). Measured on 3000 joint samples: a
  # within-limits solution for 80 % of uniform and 91 % of near-home poses, against 84 % /
  # 92 % with all eight branches per q7; no other pair does better than 81 % / 91 %.
  q7_samples: 5
  branches: [[1, 0, 0], [1, 1, 0]]

spheres: panda_spheres.yaml

# The link pairs whose spheres the self-collision term keeps apart (sampler option self_collision,
# guidance/self_clearance.py): the ones the MuJoCo check finds in contact among the guided grasps of
# S4 (bench/self_collision.py --arm panda --scenes s4: link 7 and the hand's base links in link 5).
self_collision_pairs:
  - [panda_link5, panda_link7]
  - [panda_link5, palm_link]
  - [panda_link5, link_0.0]
  - [panda_link5, link_1.0]
  - [panda_link5, link_12.0]
  - [panda_link5, link_13.0]
  - [panda_link5, link_14.0]

# UR5 (example-robot-data ur_description, BSD-3) carrying an Allegro right hand.
name: ur5
urdf: example-robot-data:ur_description/urdf/ur5_robot.urdf
base_link: base_link        # the arm's `base` frame: z up, at the mounting plate
flange_link: tool0          # z out of the tool flange (ISO 9409), x as the UR controller's tool frame
joint_names: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
# Limits from the URDF unless overridden here (radians).
home: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]

# Fixed transform flange -> hand base frame (Allegro `palm_link`). The Allegro palm mesh
# spans z in [-0.095, 0.002] of palm_link with the fingers along +z and the wrist plate
# at z = -0.095: bolting that plate flat on the flange puts palm_link 0.095 m out along
# the flange z axis, fingers pointing away from the arm, palm normal (+x of palm_link,
# the side the fingers curl to) along the flange x axis.
mount:
  xyz: [0.0, 0.0, 0.095]
  rpy: [0.0, 0.0, 0.0]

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
  solver: ur_analytic
  num_solutions: 8
  # UR DH parameters (m) and the DH base frame expressed in base_link: the URDF's
  # base_link is the DH base turned by pi about z (its `base` link is the DH base).
  dh: {d1: 0.089159, a2: -0.425, a3: -0.39225, d4: 0.10915, d5: 0.09465, d6: 0.0823}
  dh_base_in_base_link: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 3.141592653589793]}

spheres: ur5_spheres.yaml

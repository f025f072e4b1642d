# Default dexterous hand: Allegro right hand (example-robot-data, BSD-3-Clause).
# The same URDF serves pytorch-kinematics (mounted on an arm's flange) and MuJoCo
# (armaware_ros.sim.hand_model builds the MJCF from it: collision boxes / spheres as in
# the URDF, STL visuals kept for rendering only).
name: allegro_right
urdf: example-robot-data:allegro_hand_description/urdf/allegro_right_hand.urdf
base_link: palm_link
# Palm frame (palm_link): fingers point along +z, the palm faces +x (fingers flex toward +x).
palm_normal: [1.0, 0.0, 0.0]
finger_axis: [0.0, 0.0, 1.0]
# A point on the palm's inner face, in palm_link coordinates (m); synthesis aims it at the object.
palm_center: [0.0111, 0.0, -0.035]
# Joint order used everywhere (datasets, models, messages): index, middle, ring, thumb.
joints: [joint_0.0, joint_1.0, joint_2.0, joint_3.0,
         joint_4.0, joint_5.0, joint_6.0, joint_7.0,
         joint_8.0, joint_9.0, joint_10.0, joint_11.0,
         joint_12.0, joint_13.0, joint_14.0, joint_15.0]
fingers:
  index: [joint_0.0, joint_1.0, joint_2.0, joint_3.0]
  middle: [joint_4.0, joint_5.0, joint_6.0, joint_7.0]
  ring: [joint_8.0, joint_9.0, joint_10.0, joint_11.0]
  thumb: [joint_12.0, joint_13.0, joint_14.0, joint_15.0]
# Joint limits (rad), copied from the URDF for readers; the model reads them from the URDF
# and checks that they agree.
lower: [-0.47, -0.196, -0.174, -0.227, -0.47, -0.196, -0.174, -0.227,
        -0.47, -0.196, -0.174, -0.227, 0.263, -0.105, -0.189, -0.162]
upper: [0.47, 1.61, 1.709, 1.618, 0.47, 1.61, 1.709, 1.618,
        0.47, 1.61, 1.709, 1.618, 1.396, 1.163, 1.644, 1.719]
# Fully open hand: flat fingers, thumb rotated into opposition.
open_pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0, 0.0, 1.1, 0.0, 0.0, 0.0]
# Closing direction per joint: +1 the joint closes the hand as it grows, 0 it does not take
# part in closing (finger spread and the thumb's twist joint_13.0 keep their pre-shape
# value). joint_12.0 swings the thumb from beside the palm into opposition, so it closes.
closing_direction: [0, 1, 1, 1, 0, 1, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1]
# Finger actuators in MuJoCo: position servos.
actuator:
  kp: 3.0            # N m / rad
  kv: 0.05           # N m s / rad
  force_limit: 0.7   # N m, about the real Allegro's joint torque
joint_damping: 0.05  # N m s / rad (the URDF's damping=3 / friction=10 would freeze the fingers)
joint_armature: 0.002
# Grasp execution check, hand-specific part (the rest is config/grasp_check.yaml):
grasp_check:
  opening_margin: 0.20   # rad: the check starts with the fingers opened from the target joints by this
  squeeze_offset: 0.25   # rad: the servos then aim this far beyond the target joints

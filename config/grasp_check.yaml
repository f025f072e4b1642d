# MuJoCo grasp execution check (armaware_ros.sim.grasp_check): the single judge of grasp
# success for training labels, benchmark GSR and fake hardware. See docs/dataset.md.
timestep: 0.002          # s
integrator: implicitfast
object_mass: 0.1         # kg, uniform density over the object's convex parts
friction: [1.0, 0.02, 0.0001]   # MuJoCo sliding (rubber pads on common objects), torsional, rolling; all contacts
condim: 4                # contact dimensionality (4: sliding + torsional friction)
solref: [0.01, 1.0]
# Start: hand at the wrist pose, fingers opened from the target joints by the hand's
# grasp_check.opening_margin (config/hands/<hand>.yaml; rad, along each joint's closing
# direction, clipped to the joint limits).
# Reject the grasp if, in the start configuration, any hand geom penetrates the object or the
# table deeper than this (m).
penetration_tolerance: 0.003
# Close: finger servos aim at target + the hand's grasp_check.squeeze_offset (rad, along
# the closing direction).
close_time: 0.2          # s, closing with the object resting on the table under gravity
# Pull: the table is removed and a force of object_mass * g pulls the object along each of
# the 6 directions +-x, +-y, +-z (table frame), each from the post-squeeze state.
pull_directions: 6
pull_time: 0.15          # s per direction
gravity: 9.81
# Closing must leave the object within this distance (m) of where it rested.
max_closing_displacement: 0.05
# Success: in every pull, the object's pose relative to the palm stays within these bounds
# of its pose after closing.
max_translation: 0.02    # m
max_rotation_deg: 15.0

# An obstacle added to the scene at run time, in the arm's base frame.
# shape.type: BOX, SPHERE, CYLINDER or CONE as defined by SolidPrimitive (dimensions per its constants).
shape_msgs/SolidPrimitive shape
# Pose of the primitive's centre in the arm's base frame.
geometry_msgs/Pose pose
# Unique name, used to remove or replace the obstacle.
string id

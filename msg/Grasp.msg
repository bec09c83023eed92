# One 6-DoF parallel-jaw grasp.
#
# pose: pose of the gripper base frame in the project's grasp convention (docs/conventions.md), in the
#       frame named by the enclosing GraspArray header: +z is the approach direction, +x the finger
#       closing axis, and the point between the finger pads (TCP) lies tcp_depth along +z
#       (0.1034 m for the Panda hand, 0.093575 m for the WidowX gripper).
geometry_msgs/Pose pose

# Finger opening in metres (distance between the finger pads).
float32 width

# Probability that the grasp succeeds: sigmoid of the classifier logit, in [0, 1].
float32 confidence

# Predicted qualities, one value per entry of GraspArray.quality_names (may be empty).
float32[] qualities

# A set of grasps for one gripper, all expressed in header.frame_id.
Header header

# Gripper the grasps are meant for: "panda" or "widowx".
string gripper

# Names of the entries of every Grasp.qualities, in order, e.g.
# [object_in_gripper, epsilon, force_closure, volume, distance_to_center].
string[] quality_names

# Sorted by descending confidence when produced by the generator.
Grasp[] grasps

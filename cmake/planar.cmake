# planar: top-down grasp rectangles, ground-truth grasp maps (binary / soft / strong Gaussian),
# the rectangle-IoU metric and the Jacquard file layout. ROS-free (docs/planar.md).

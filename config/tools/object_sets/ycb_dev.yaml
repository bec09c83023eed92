# The four YCB dev meshes (metres, z up). The meshes are shared data, not part of the repository,
# so the folder is relative to the root the caller names (docs/simulation.md, object sets):
#   declutter --object-set config/tools/object_sets/ycb_dev.yaml --object-root $GRASPLDM_SHARED_DIR/data
#   roslaunch graspldm_ros sim_pick.launch object_set:=... object_root:=$GRASPLDM_SHARED_DIR/data
objects:
  - folder: ycb_dev

# The pick planner (clutter::PickPlannerParams, include/graspldm_ros/clutter/pick_planner.h): target
# order, screening of the proposed grasps and the round's failure memory. One schema and one set of
# defaults for the declutter benchmark (config/tools/declutter.yaml: planner_config) and
# pick_executor_node (~planner_config; a `~` parameter of the same name overrides a key). Every key
# is optional; an unknown key or a bad value is an error. docs/pick_pipeline.md measures each step.
screen: true                  # false: execute the source's first grasp on the first target that has one
target_selection: height      # height = highest target with a passing grasp; confidence = best passing grasp over all
collision_point_radius: 0.002 # m, each observed point is a ball of this radius
# Screening (0 = off). 3 seeds x 10 rounds, models/panda, packed / pile GSR (dex; stereo):
#   approach check on the clusters     85.0 / 71.5   stereo 72.4 / 57.0
#   + shadow 0.04 (and filled rims)     85.7 / 73.0   stereo 82.4 / 65.3
#   + approach_push 0.01                87.4 / 78.3   stereo 84.9 / 76.0
#   + min_pad_depth 0.008               91.7 / 84.6   stereo 87.2 / 84.3
shadow_depth: 0.04            # m behind each visible neighbour point (along the camera ray) counts as occupied
approach_push: 0.01           # m: execute the deepest free pose up to this far along the approach ...
approach_push_step: 0.005     # m ... in these steps back to the proposed pose
min_pad_depth: 0.008          # m: every box of both fingers dips this far below the target's top
# Failure memory: the same grasp on an object that did not move fails the same way.
failed_grasp_radius: 0.02     # m between TCPs (and within failed_grasp_angle_deg): skipped for the round; 0 = off
failed_grasp_angle_deg: 30    # deg between approach axes
failed_target_distance: 0.02  # m: objects this close to a failed grasp's TCP are tried after the others; 0 = off
pass_without_shadow: true     # a pass with the pad test but without the shadow between the strict and the relaxed one
# Approach direction: grasps within this angle of straight down are tried first, in every pass
# (one side view sees what a top-down approach moves through). 0 = off. Same runs, off -> 45:
#   YCB dev set (1 seed x 20 rounds packed, 3 x 20 pile)  packed 75.0 / 83.6 -> 92.1 / 95.1, pile 50.0 / 37.7 -> 52.1 / 39.1
#   primitives (2 seeds x 50 rounds)                      packed 94.4 / 98.0 -> 95.0 / 99.3, pile 85.0 / 84.1 -> 87.7 / 88.8
#   30 deg gave pile 55.1 / 39.2 (1 x 20, as 45's 55.6 / 36.1); scope target: packed 88.9 / 91.8;
#   only top-down grasps of confidence >= 0.5 first: YCB packed 72.5 / 77.7 (3 x 20; 45 deg: 84.9 / 87.6).
top_down_first_deg: 45
top_down_first_scope: scene  # scene = over all targets first; target = within each target, the targets keep their order
# The space below the target's visible points counts as occupied in every pass (its hidden body):
# a can wider than the opening gets "no grasp found" instead of failing twice. YCB dev + two
# closed 10-12 cm cans, packed, 1 x 10 rounds: GSR 51.6 -> 66.7 (the 116 mm can: 9 failed
# attempts -> none); YCB packed (1 x 20) unchanged; primitives (2 x 50) packed 95.0 / 99.3 -> 95.2 / 98.5.
fill_below_target: true
# The target's own hidden back: its visible points extruded this far along their camera rays
# count as occupied in every pass (with fill_below_target, the column below them too). From the
# side view a can or bottle lying in a pile shows its near side and part of its top; a grasp
# centred on what is seen sends the far finger into the rest (the YCB soup can: 7 mm of clearance
# per finger). Measured together with split_min_points on paired partial runs, its own effect
# not isolated, and a check on the rendered can did not show it (docs/pick_pipeline.md, "Real
# shapes"). 0 = off.
target_shadow_depth: 0.02
# Grasps whose pads would close where the camera saw too little of the target: fewer than this
# many target points between the open pads, or pads reaching less than min_contact_depth past
# the nearest of them along the approach (every pass; a split half counts its whole cluster;
# 0 = off). Off: on YCB piles the grasps that 5 points / 15 mm refuse held 26-35 % of the time,
# but on YCB packed scenes the same kind held 88-100 % (standing objects taken by their top),
# and with both on packed GSR fell from 86 to 77 (docs/pick_pipeline.md, "Real shapes").
min_closing_points: 0
min_contact_depth: 0.0
# When no whole target has a passing grasp, targets of at least this many points are split in
# two at the widest gap along their main horizontal axis and the halves screened as targets:
# touching objects in a pile segment as one cluster, and the grasps for it aim between them
# (a YCB pile of 4 objects in 2 clusters: 200 proposals, every one through a neighbour). 0 = off.
split_min_points: 200

# The default planar (top-down) WidowX dataset: the Panda's recipe (planar_panda.yaml) with the
# WidowX's objects (objects_widowx.yaml's sizes) and 4 images per object instead of 7:
#   generate_planar_dataset --config config/tools/planar_widowx.yaml --out DIR --jobs 2
# 344 library objects x 4 scenes = 1376 labelled 320 x 320 depth images. Layout and keys:
# docs/planar.md, "Dataset".
objects:
  gripper: widowx
  # The pads' contact opening is 0.012-0.056 m (urdf/widowx_gripper.urdf): 4 mm of squeeze above
  # the closed pads, 9 mm of clearance below the open ones (as objects_widowx.yaml).
  min_graspable_width: 0.016
  max_graspable_width: 0.047
  max_extent: 0.12          # m, about twice the full opening
  seed: 50000               # object k of a family gets seed + k, named <family>_<seed %05d>
  val_fraction: 0.1         # split by a hash of the name: adding objects never moves one
  test_fraction: 0.1
  counts:                   # 344 objects: 240 primitives, 104 household-like
    box: 24
    cylinder: 24
    sphere: 12
    capsule: 16
    cone: 16
    torus: 12
    mug: 24
    bowl: 16
    bottle: 24
    superquadric: 24
    convex_blob: 24
    l_shape: 12
    t_shape: 12
    curved_tube: 16          # household-like families (object_library.h): banana, fruit
    flat_plate: 16           # knives, spatulas, scissors, lids (wider than the opening), tags
    handled: 16              # hammers, saucepans, drills: one surface, handle stitched in
    large_box: 12            # two sides wider than the opening; 30 % with none inside it
    wide_can: 12             # 1.25-1.75 openings across: held by the rim wall or not at all
    flat_bottle: 16          # mustard / detergent: rounded-rectangle body, neck, cap
    bumpy_blob: 16           # non-convex fruit and potatoes
  # Mesh files beside the library (the object-set schema of sim/object_set.h), e.g.
  #   meshes: {set: config/tools/object_sets/ycb_dev.yaml, root: /work/shared/data}
gripper: widowx
seed: 1                     # per-object seeds come from this and the object's name
scenes:
  per_object: 4             # images per object: a resting pose drawn by its probability,
                            # a random place and yaw in the workspace
  workspace_size: 0.30      # m, the object lies inside [0, s]^2 on the table
  camera_height: 0.50       # m, straight above the workspace centre, looking down
  camera_width: 640         # the full camera (VGN's intrinsics)
  camera_height_px: 480
  focal: 540
  crop: 384                 # px of the camera image around the object's centre (0.36 m)...
  image_size: 320           # ...resized to the stored image (1.1 mm per px on the table)
  noise:
    model: dex              # sim/depth_noise.h; none for perfect depth
    fraction: 0.5           # share of images with noise
labels:
  protocol: config/tools/planar_trial_protocol.yaml
  stride: 6                 # px between candidate centres on the object's mask
  angles: 16                # over 180 deg (11.25 deg apart)
  clearance: 0.01           # m of opening beyond the object's chord, per side (a quarter
                            # of it next to the maximum opening)
  min_opening: 0.012        # m: the WidowX's closed pads
  extra_openings: 0         # wider openings per candidate, up to the gripper's maximum
  max_trials: 100           # Bullet trials per image, best-ranked candidates spread over the
                            # object (FCL-rejected ones do not count)
  max_collision_labels: 30  # FCL approach collisions stored per image as failures
  max_candidates_factor: 5  # candidates examined per image: at most this x max_trials
  min_centres: 40           # a smaller mask gets a finer grid (down to 2 px)
  max_normal_angle_deg: 25  # silhouette normals at the chord ends vs the closing axis
  grasp_depth: 0.03         # TCP this far below the surface seen at the centre (at most half
                            # its height above the table)...
  min_tcp_height: 0.012     # ...but at least this high above the table (fingertips clear it)
  depth_window: 5           # px, median window of the surface depth at the centre
  correct_depth_scale: true # divide depth by its gain seen on the table at the image border
  approach_distance: 0.10   # FCL check of the approach from 10 cm above the grasp
  approach_step: 0.01

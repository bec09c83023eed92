# Default Bullet grasp-trial protocol (sim::TrialProtocol; the same values are built into
# TrialProtocol::defaults()). Every key is optional; a missing key keeps its default.
#
# Tuned on grasps 0-999 of the shared ACRONYM Mug (FleX labels), checked on grasps 1000-1999;
# see the comments for what each value does to the agreement with FleX's object_in_gripper.
# Units: SI. Frames: "world" = the object's mesh frame (ACRONYM meshes are upright, z up);
# "gripper" = the grasp frame (+z approach, +x closing).

world:
  # 480 Hz: at 240 Hz the pads push through thin walls (a mug's 3 mm rim) when squeezing a 13 g
  # object with 35 N, and agreement dropped by ~2 points; 1 kHz gained nothing and costs 2x.
  time_step: 0.0020833333333333333   # 1/480 s (to the last digit: same as the built-in default)
  # Sequential-impulse iterations per step. 60 and 100 agree with FleX within noise (90.1 / 89.6 %
  # on the tuning split, 60 is ~25 % faster), but with 60 the two-direction friction used after
  # closing has not converged: a 4 cm cube held face-on turns 0.4 rad in the shake (0.01 with
  # 100). Fewer than ~30 leave millimetre penetrations when squeezing.
  solver_iterations: 100
  erp: 0.2            # Bullet's defaults for joints and contacts
  contact_erp: 0.2
  split_impulse: true
  split_impulse_depth: 0.04
  solver_residual: 0.0   # no early exit (thresholds 1e-12..1e-8 N^2 s^2 saved nothing here)
  # Gravity, switched on when closing ends (the hand closes around a floating object, as in
  # ACRONYM's free-floating FleX hand) and "down" along -z of the object/world frame.
  gravity: [0.0, 0.0, -9.81]
  gravity_in_gripper_frame: false
  gravity_after_closing: true
  with_table: false   # ACRONYM has no table
  linear_damping: 0.0
  angular_damping: 0.0

contact:
  # Coulomb friction: Bullet multiplies the two bodies' coefficients; the object brings its own
  # (ACRONYM: 1.0), the gripper 1.0, so the pair is the object's value.
  gripper_friction: 1.0
  spinning_friction: 0.0
  rolling_friction: 0.0
  restitution: 0.0
  margin: 0.0005        # 0.5 mm (Bullet's 4 cm default would round every box corner away)
  gripper_margin: -1    # < 0: same as margin
  polyhedral_features: true   # full 4-point contact manifolds from face clipping
  sat_convex: true            # exact separating axes (GJK normals slide pads through walls)
  fast_box_hull: true         # sim::BoxHullCollision: same contacts, ~3x faster trial
  # Friction model. While closing: Bullet's default single friction direction (friction opposes
  # the current slip only). This is what reproduces FleX: with the full two-direction pyramid
  # almost every grasp that closes survives everything (agreement 67 %, precision 0.65), because
  # it keeps objects from sliding sideways out of oblique (wedge) contacts, which in FleX they do.
  # Once closed: the two-direction pyramid, so that a held object does not creep out sideways
  # under gravity and shaking (with one direction, adding a gravity hold alone cost 1.3 points
  # and killed physically sound holds of a 13 g mug in a 35 N grip).
  two_friction_directions: false
  two_friction_directions_after_closing: true
  friction_direction_caching: false

shapes:
  # Object collision geometry (sim::CollisionShapeOptions): one convex hull when mesh volume /
  # hull volume >= 0.95, else an HACD decomposition (the Mug: 39 hulls). HACD beats
  # btGImpactMeshShape here: 94 vs 85 % agreement on grasps 0-99, and 60 vs 80 ms per trial.
  method: auto
  convex_volume_ratio: 0.95
  hacd_concavity: 0.01          # fraction of the bounding-box diagonal; keeps the mug's wall
  hacd_min_clusters: 2
  hacd_vertices_per_hull: 64
  hacd_add_faces_points: true
  hacd_add_extra_dist_points: true
  max_hull_vertices: 64         # 16 or 32 lose a few points of agreement (thin walls thin out)
  cache_dir: ""                 # "" = in memory only; evaluate_acronym --cache-dir sets one

gripper:
  # Finger force per finger. The URDF says 100 N (current franka_description; 20 N in older
  # releases); the Franka Hand is rated 70 N continuous / 140 N peak for both fingers, i.e.
  # 35 N per finger. Agreement on the tuning split: 10 N 88.0, 20 N 89.1, 35-40 N 90, 70 N 87.8,
  # 100 N 85.4 % (more force squeezes objects out of wedge contacts, too much pushes pads
  # through thin walls).
  finger_force: 35
  finger_speed: 0.1     # m/s per finger while closing (Franka Hand max ~0.05-0.1)
  finger_mass: -1       # URDF inertial (15 g)
  # Rotational inertia of each finger (kg m^2): stands in for the finger's rail. With the URDF's
  # tiny inertia, contact impulses at the pad tilt the finger in one step and kick light objects.
  finger_inertia: 0.1
  couple_fingers: true  # the URDF mimic joint: both fingers move by the same amount
  finger_joint: 6dof    # btGeneric6DofSpring2Constraint; Bullet's slider misbehaves under
                        # rotation of the hand (its angular limit rows let the finger tumble)
  open_margin: 0.0      # start at exactly the grasp width (ACRONYM: fully open, 0.08 m)

# The script. Closing: the motors drive at -finger_speed for the whole phase (0.4 s closes the
# hand from 8 cm onto a 3 mm wall at its centre, the last 0.1 s lets the object settle). Then an
# ACRONYM-like shake: one up/down cycle (3 cm at 3 Hz: +-1.1 g on top of gravity), then one
# rotation cycle about a horizontal axis through the TCP (+-20 deg at 3 Hz). With the
# two-direction friction after closing these mainly remove heavy or barely touched objects: on
# the Mug they move the agreement by less than a point either way (its FleX failures happen while
# closing here). Two cycles each (0.6 s closing) gave 89.1 % instead of 89.5 % on the tuning
# split at 1.4x the cost.
phases:
  - {type: close, duration: 0.5}
  - {type: shake_linear, frame: world, axis: [0, 0, 1], amplitude: 0.03, frequency: 3.0, cycles: 1}
  - {type: shake_angular, frame: world, axis: [1, 0, 0], amplitude_deg: 20, frequency: 3.0, cycles: 1}

success:
  # Held = both pads (finger links) within 2 mm of the object at the end, and the fingers not
  # closed on air (opening > 1 mm).
  criterion: contact_both_pads   # or between_pads / either
  contact_tolerance: 0.002
  min_final_opening: 0.001
  # A start overlapping the object by more than 1 mm counts as a colliding start (failure).
  initial_contact_depth: 0.001
  fail_on_initial_contact: true

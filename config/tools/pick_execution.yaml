# Pick execution in the simulated world (sim::PickExecutionParams; the same values are the
# struct's defaults). VGN / GIGA's clutter-removal protocol (docs/simulation.md, Grasp execution). Every key is
# optional; a missing key keeps its default. Units: SI.

motion:
  pre_grasp_distance: 0.05   # m: the gripper spawns this far back along the approach (VGN 5 cm);
                             # any contact there fails the grasp ("collision at pre-grasp")
  approach_speed: 0.1        # m/s towards the grasp pose (VGN: 2 mm steps at 0.1 m/s)
  # Contact of the hand or fingers with the table or an object before the grasp pose:
  # stop = fail "collision during approach" (VGN); ignore = keep going (VGN's allow_contact).
  approach_contact: stop
  contact_distance: 0.0      # m: signed distance below which the gripper "touches" something
  # After closing: world_z = lift straight up; retreat = back along the approach;
  # vgn = retreat for grasps within 60 deg of top-down, lift straight up for the others.
  lift_mode: world_z
  lift_distance: 0.10        # m (VGN 10 cm)
  lift_speed: 0.1            # m/s
  hold_duration: 0.1         # s held still after the lift: a slipping object has left by then

fingers:
  open_fully: true           # start at the maximum opening (VGN); false: grasp width + open_margin
  open_margin: 0.01          # m
  finger_speed: 0.1          # m/s per finger while closing
  close_duration: 0.5        # s at most (VGN 0.5 s) ...
  stall_window: 0.05         # ... or until the opening changed less than stall_tolerance
  stall_tolerance: 0.0002    # m over stall_window
  finger_force: -1           # N per finger; <= 0: the URDF effort (Panda 100 N, WidowX 5 N) ...
  # ... capped here: the URDF effort is a joint limit, not a grip (the Franka Hand: 70 N
  # continuous for both fingers). Measured on the built-in 6 cm ball, top-down at its equator,
  # 24 closing directions: 100 N squeezes it out of the pads (Bullet's stiff facet contacts);
  # held 14/24 at 35 N and 21/24 at 20 N with 50 solver iterations, 20/24 at 35 N and 23/24 at
  # 20 N with 150. WidowX: its 5 N.
  max_finger_force: 20       # N; <= 0: no cap
  finger_mass: -1            # kg; <= 0: URDF inertial
  finger_inertia: 0.1        # kg m^2 per principal moment: stands in for the finger's rail
  friction: 1.0              # gripper side; Bullet multiplies it with the object's (0.75)
  margin: 0.0005             # m, Bullet collision margin of the gripper boxes
  couple_fingers: true       # both fingers move together, like the URDF mimic joint

world:
  # While the gripper is in the world (restored afterwards); 0 = the world's own (50).
  # 150 = VGN's; see max_finger_force for what it changes.
  solver_iterations: 150

success:
  # An object touching both fingers after the lift, with the fingers not closed: the opening
  # must exceed closed + max(min_opening, min_opening_fraction * (maximum - closed)), closed being
  # the fully closed opening (VGN: 10 % of the stroke; Panda 0 + 8 mm, WidowX 12 + 4.4 mm).
  contact_tolerance: 0.002   # m
  min_opening: 0.0           # m
  min_opening_fraction: 0.1

# sim_world_node parameters (loaded into the node's private namespace by launch/sim_world.launch).
# Defaults follow VGN / GIGA's clutter-removal set-up (docs/simulation.md).

# ---- scene (sim/scene_builder.h) ----
scene_type: packed        # packed | pile | single; ~reset_scene may ask for another
seed: 0                   # scene seed (std::mt19937): same seed -> identical scene
num_objects: 5            # 1 .. 20 (single always places one)
density: 150.0            # kg/m^3 of the built-in objects (ACRONYM's value)
friction: 0.75            # Coulomb coefficient of the objects (the table has 1.0)
# Objects from mesh files instead of the built-in primitives (boxes, cylinders, a sphere), in the
# object-set schema (docs/simulation.md): a set file, or the same list inline, not both. Entries:
# a path, {path, scale (mesh units -> m), name, density, friction}, {folder, scale, ...} or
# {primitives: builtin}.
# object_meshes:
#   - {path: /data/meshes/mug.obj, scale: 0.001, name: mug}
object_set: ""            # set file; "" = none
object_meshes: []         # inline list; [] = none (neither: the built-in primitives)
object_root: ""           # relative paths resolve against this; "" = the set file's folder (cwd inline)
# The workspace cube (its lower corner lies on the table, so origin z = table height).
workspace:
  origin: [0.0, 0.0, 0.0]
  size: 0.30

# ---- timing ----
rate: 5.0                 # camera frames per second (depth, camera_info, mask, object tf)
physics_rate: 240.0       # Bullet steps per simulated second (VGN: 240); real-time catch-up per frame
max_catch_up: 0.5         # s: most simulated time added in one frame after a stall

# ---- camera (sim/pinhole_camera.h): VGN's 640 x 480, f = 540 px ----
camera:
  width: 640
  height: 480
  fx: 540.0
  fy: 540.0
  cx: -1.0                # < 0: width / 2
  cy: -1.0                # < 0: height / 2
  z_near: 0.1             # m, nearer geometry is clipped
  z_far: 2.0              # m, farther surfaces give NaN
  # Pose: GIGA's side view, a sphere around `target`: radius r, polar angle from +z, azimuth
  # about +z from +x. Default eye (0.15, -0.370, 0.40) looking 30 deg down at (0.15, 0.15, 0.10).
  radius: 0.6
  polar: 1.0471975511965976     # pi / 3
  azimuth: -1.5707963267948966  # -pi / 2
  target: [0.15, 0.15, 0.10]
  # Or give eye and look_at (world frame, m) to override the sphere view:
  # eye: [0.15, -0.37, 0.40]
  # look_at: [0.15, 0.15, 0.10]

# ---- sensor noise (sim/depth_noise.h) ----
depth_noise: none         # none | dex | lateral | blur | depth | stereo  (VGN/GIGA report with dex)
noise_seed: 0             # noise restarts from this seed at every reset

# ---- outputs ----
publish_mask: true        # instance_mask (32SC1, object id per pixel, 0 = table)
world_frame: world
table_frame: table
camera_frame: camera_depth_optical_frame

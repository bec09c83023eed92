# perception_node parameters (loaded into the node's private namespace).
target_frame: world          # clouds and objects are published in this frame
tf_timeout: 0.2              # s to wait for the camera pose at the image stamp
queue_size: 5                # depth / camera_info synchroniser queue
warn_period: 5.0             # s between two warnings of the same kind (bad input, missing tf)

# Workspace crop box in target_frame (VGN/GIGA: a 0.30 m cube on the table, origin at a corner).
# z starts 5 cm below the table so noisy table points still reach the plane fit.
crop_min_x: 0.0
crop_min_y: 0.0
crop_min_z: -0.05
crop_max_x: 0.30
crop_max_y: 0.30
crop_max_z: 0.30

# Depth pre-filter before back-projection (perception/depth_filter.h), all off by default: clean
# depth passes unchanged. For a noisy real sensor (per-pixel noise, flying pixels at edges) try
# median_kernel: 5, jump_edge_threshold: 0.02, jump_edge_radius: 1 (config/tools/declutter.yaml also
# gates the median with median_min_noise: 0.002); cost on 640x480, one core: median 5x5 ~1-2 ms, jump-edge test ~0.5 ms.
median_kernel: 0             # 0 = off, 3 or 5: median of the valid depths (per-pixel noise, stray pixels)
median_min_noise: 0.0        # m: median only when the estimated per-pixel noise is at least this (0 = always)
jump_edge_threshold: 0.0     # 0 = off: drop pixels whose (2r+1)^2 window spans > this fraction of their depth
jump_edge_radius: 1          # r of that window, 1..3
smooth_sigma: 0.0            # px, Gaussian over valid pixels after the above; 0 = off

voxel_leaf: 0.003            # m; 3 mm keeps thin handles and costs ~2 ms per frame

# Table: RANSAC plane perpendicular to +z (within the angle tolerance) near table_height.
table_distance_threshold: 0.005
table_max_iterations: 1000
table_normal_x: 0.0
table_normal_y: 0.0
table_normal_z: 1.0
table_angle_tolerance: 0.1745   # 10 deg
table_min_inliers: 500
table_height: 0.0
table_height_tolerance: 0.05
table_band: 0.01             # points up to 1 cm above the plane are table (and noise)

# Objects: Euclidean clusters (points joined when <= cluster_tolerance apart).
# 5 mm: packed scenes (VGN) place objects a few mm apart, and 1 cm merged two or more of them in
# 8 of 12 seeds (5 mm: 3 of 12); with 3 mm voxels one object's surface stays connected, also
# under dex noise (test_perception).
cluster_tolerance: 0.005     # m; objects closer than this merge
cluster_method: grid         # grid (cells of the tolerance + union-find) | octree | kdtree (PCL)
min_cluster_size: 50
max_cluster_size: 100000
object_order: centroid       # centroid (x, then y) | size

# Depth gain correction: a depth image scaled by a gain alpha (dex noise: ~ +-3 %) scales the
# cloud about the camera centre; alpha is estimated from the table plane (table_height known,
# camera origin from the tf) and undone, then the frame is segmented again (~2x the cost).
correct_depth_scale: false

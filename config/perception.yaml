# perception_node parameters (loaded into the node's private namespace).
target_frame: world          # clouds and objects are published in this frame
tf_timeout: 0.2              # s to wait for the camera pose at the image stamp
queue_size: 5                # depth / camera_info synchroniser queue

# Workspace crop box in target_frame (VGN/GIGA: a 0.30 m cube on the table, origin at a corner).
# z starts 5 cm below the table so noisy table points still reach the plane fit.
crop_min_x: 0.0
crop_min_y: 0.0
crop_min_z: -0.05
crop_max_x: 0.30
crop_max_y: 0.30
crop_max_z: 0.30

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

# Objects: Euclidean clusters.
cluster_tolerance: 0.01      # m; objects closer than this merge
min_cluster_size: 50
max_cluster_size: 100000
object_order: centroid       # centroid (x, then y) | size

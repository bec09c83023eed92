# One object cluster found by the perception node, in the header frame of DetectedObjects.
int32 id                         # per frame, ordered by centroid (x, then y)
geometry_msgs/Point centroid     # mean of the (voxelised) points
geometry_msgs/Point bbox_min     # axis-aligned bounding box
geometry_msgs/Point bbox_max
geometry_msgs/Pose box_pose      # oriented (PCA) bounding box: centre and axes
geometry_msgs/Vector3 box_size   # full edge lengths along the box axes, largest first
sensor_msgs/PointCloud2 cloud    # the object's points (x, y, z float32)

// Occupancy hidden behind what a single depth camera sees, as points for a collision check.
//
// A cloud from one view holds only the surfaces facing the camera; the rest of each object lies
// behind them along the camera's rays. A collision check against the visible points alone lets
// a finger pass through a neighbour's hidden back (measured in the declutter benchmark: most
// failed packed-scene grasps that passed the approach check hit a neighbour, not the target).
// occlusionShadow() extrudes each obstacle point along its ray away from the camera, in steps,
// up to `depth` metres and never below the table, deduplicated on a voxel grid. Points near the
// target cluster are not extruded: the fingers have to reach behind the target itself.
//
// ROS-free (unit-tested without a master).
#ifndef GRASPLDM_ROS_PERCEPTION_OCCLUSION_SHADOW_H
#define GRASPLDM_ROS_PERCEPTION_OCCLUSION_SHADOW_H

#include <Eigen/Core>

namespace graspldm_ros::perception {

struct OcclusionShadowParams {
  double depth = 0.03;  ///< m behind each visible point (a neighbour's hidden thickness)
  double step = 0.004;  ///< m between extruded points (≈ 2 × the collision ball radius)
  double target_clearance =
      0.006;             ///< m: obstacle points this close to the target are not extruded
  double min_z = 0.0;    ///< world z: extruded points below it (under the table) are dropped
  double voxel = 0.004;  ///< m: one extruded point per voxel of this edge

  /// Throws std::invalid_argument naming the field: depth, step, voxel must be finite and > 0,
  /// target_clearance finite and >= 0, min_z finite.
  void validate() const;
};

/// Extruded points (3 × M, world frame, the visible points themselves excluded) behind
/// `obstacles` as seen from `camera` (world frame), skipping those within target_clearance of a
/// point of `target` (may be empty: everything is extruded). Non-finite points are ignored.
Eigen::Matrix3Xd occlusionShadow(const Eigen::Matrix3Xd& obstacles, const Eigen::Matrix3Xf& target,
                                 const Eigen::Vector3d& camera,
                                 const OcclusionShadowParams& params);

/// The space below what the camera sees of one object, as points: from each point of `points`
/// straight down in steps of `step` to `min_z` (the table), one point per voxel of edge `voxel`,
/// the visible points themselves excluded. An object resting on a table fills the column under
/// its visible top for most shapes (cans, boxes, bottles, fruit, tools lying down); a finger
/// sent through that column would pass through the object's hidden part. Overhangs (a bowl's
/// rim, a mug's handle) are filled too: the price of a check that needs no model of the shape.
/// Throws std::invalid_argument for step or voxel not finite and > 0, or min_z not finite.
Eigen::Matrix3Xd columnsBelow(const Eigen::Matrix3Xf& points, double min_z, double step,
                              double voxel);

}  // namespace graspldm_ros::perception

#endif  // GRASPLDM_ROS_PERCEPTION_OCCLUSION_SHADOW_H

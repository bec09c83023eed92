// Internal: the fast wrench-hull path of wrenchHullQuality() (see wrench_hull_fast.cpp).
#pragma once

#include "graspldm_ros/quality/grasp_wrench_space.h"

namespace graspldm_ros::quality::detail {

/// Quickhull for ≤ 64 points in 6-D. Fills force_closure, epsilon, volume, rank, num_facets
/// and returns true only when every orientation decision was clear-cut (distances either
/// ≈ 0, i.e. coplanar, or well away from 0) and the rank is certainly 6; otherwise returns
/// false and the caller runs qhull. `scale` is the largest wrench norm (> 0).
bool fastWrenchHull(const Matrix6Xd& wrenches, double scale, WrenchSpaceQuality* quality);

}  // namespace graspldm_ros::quality::detail

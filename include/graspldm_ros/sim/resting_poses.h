// Resting poses: the ways an object can lie on a flat table, and how likely each is when it is
// put down at random. Used to place objects in packed scenes (scene_builder.cpp) the way they
// would lie, and printed by inspect_assets --mesh.
//
// Model (quasi-static, after Wiegley, Goldberg et al.'s "stable pose" analysis): an object lies
// on a face of its convex hull. Hull facets (qhull) whose normals are within `coplanar_angle`
// of a seed facet are merged into one face (a flat bottom of a scan is many near-coplanar
// facets). A face is stable when the centre of mass projects into it with a margin: the tilt
// that would topple it, atan(distance of the projection to the nearest edge / height of the
// COM), is at least `min_tip_angle`. Every face gets the share of directions it covers seen
// from the COM (its solid angle / 4π): an object dropped without spin first lands on the face
// below its COM. An unstable face passes its share on to the neighbouring face it tips onto:
// tipping over an edge lowers the COM, so that is a neighbour with a lower COM (of those, the one
// whose normal leans most towards the nearest edge's side), and on until a face that rests: one
// stable with the margin, or one with no lower neighbour (the strips of a finely divided round
// side, which hold the COM just inside: the object lies on that side). A chain that ends on a
// merged face that does not hold the COM (merging is approximate) gives no pose; the
// probabilities of the poses are normalised to add up to 1.
// Deterministic: no random numbers; qhull's output for the same points is the same.
// ROS-free.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "graspldm_ros/core/mesh.h"

namespace graspldm_ros::sim {

struct RestingOptions {
  /// Adjacent hull facets within this angle (rad) of a face's first facet join that face.
  double coplanar_angle = 2.0 * 3.14159265358979323846 / 180.0;
  /// A face is stable when it takes at least this tilt (rad) to topple.
  double min_tip_angle = 2.0 * 3.14159265358979323846 / 180.0;
  /// The mesh's own upright (z up) counts as a resting pose when, set down upright, it settles
  /// on a stable face whose normal is within this angle (rad) of −z (a scan's uneven bottom, a
  /// sphere rolling onto a facet next to its pole).
  double max_upright_tilt = 10.0 * 3.14159265358979323846 / 180.0;
};

/// One way the object lies on the table.
struct RestingPose {
  /// Mesh frame → world: the face down on z = 0 (the lowest point at z = 0), the centre of mass
  /// above the origin (x = y = 0). The rotation is the smallest one that turns the face down.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector3d normal = -Eigen::Vector3d::UnitZ();  ///< the face's outward normal, mesh frame
  double probability = 0.0;     ///< quasi-static share of random placements that end here
  double com_height = 0.0;      ///< m above the table
  double tip_angle = 0.0;       ///< rad: the tilt that topples it (its stability margin)
  double area = 0.0;            ///< m², the face's (support polygon's) area
  std::size_t hull_facets = 0;  ///< qhull facets merged into the face
};

struct RestingAnalysis {
  /// The stable poses, most probable first (ties: in hull order).
  std::vector<RestingPose> poses;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();  ///< mesh frame, as used
  /// Index into `poses` of the pose the upright mesh settles into, or −1 when set down upright
  /// it would topple or tilt more than max_upright_tilt.
  int upright = -1;
  double upright_tilt = 0.0;  ///< rad between that pose's face normal and −z
  std::size_t faces = 0;      ///< hull faces after merging (stable or not)

  /// Lines for a report: "face-down normal (0, 0, -1): p 0.084, COM height 0.045 m, ...".
  std::vector<std::string> describe() const;
};

/// Resting poses of `mesh` with its centre of mass at `com` (inside the hull). Throws
/// core::MeshError when the hull is flat or has too few points, std::invalid_argument for bad
/// options or a COM outside the hull.
RestingAnalysis restingPoses(const core::Mesh& mesh, const Eigen::Vector3d& com,
                             const RestingOptions& options = {});

/// Same, with the centre of mass the simulation uses: the mesh's own when it is closed, its
/// convex hull's otherwise (sim/collision_shapes.h).
RestingAnalysis restingPoses(const core::Mesh& mesh, const RestingOptions& options = {});

}  // namespace graspldm_ros::sim

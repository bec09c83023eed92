// Repair of a mesh someone brings in (a scan, a CAD export), so that it can be simulated as the
// solid it shows: the fixes core::diagnose (mesh_diagnosis.h) lists, made. In this order:
//   1. units: with UnitPolicy::kAuto a mesh larger than 2 m is taken as millimetres (× 0.001);
//   2. weld vertices closer than the diagnosis' tolerance (1e-5 of the box diagonal);
//   3. drop degenerate triangles (a repeated vertex or no area) and repeated triangles;
//   4. drop small disconnected components (scanning debris: below min_component_area_share of
//      the area) when there is more than one;
//   5. make the orientation consistent over every edge-connected patch (the majority wins);
//   6. close small holes: a boundary loop that is a simple cycle of at most max_hole_edges
//      edges is fan-filled from its centroid, and only when no fan triangle folds back
//      (planar or gently curved holes, e.g. a missing cap); others stay open (physics-only);
//   7. turn each component outwards (positive volume), except a closed component inside
//      another one, which bounds a cavity and faces inwards.
// Deterministic: the same input gives the same output (no hashing order reaches the result).
// Written here rather than with CGAL's Polygon Mesh Processing (Debian has 5.5): these steps
// are short, and CGAL's headers would cost minutes of compile time per file on the
// project's 2-core machines. ROS-free.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "graspldm_ros/core/mesh.h"
#include "graspldm_ros/core/mesh_diagnosis.h"

namespace graspldm_ros::core {

/// What to do with a mesh whose size says it is not in metres.
enum class UnitPolicy {
  kAuto,  ///< largest extent above 2 m: rescale by 0.001 (millimetres), with a note
  kKeep,  ///< never rescale (the caller gave a scale on purpose)
};

/// "auto" / "keep" → policy; throws std::invalid_argument naming the valid values.
UnitPolicy parseUnitPolicy(const std::string& name);

struct MeshRepairOptions {
  UnitPolicy unit_policy = UnitPolicy::kAuto;
  /// Components with less than this share of the total area are dropped (0 keeps all). A
  /// scan's debris is far below 1 %; two real objects in one file each hold much more.
  double min_component_area_share = 0.01;
  bool fill_holes = true;
  /// Longest boundary loop (in edges) that is filled; longer ones stay open.
  int max_hole_edges = 256;
};

struct MeshRepairResult {
  Mesh mesh;              ///< the repaired mesh (metres when a unit rescale was applied)
  MeshDiagnosis before;   ///< of the input
  MeshDiagnosis after;    ///< of `mesh`
  double unit_scale = 1;  ///< 0.001 when the mesh was taken as millimetres
  /// What was done, one short phrase each, e.g. "merged 8 duplicate vertices",
  /// "filled 1 hole (4 edges)"; empty when the mesh needed nothing.
  std::vector<std::string> applied;

  /// True when `mesh` is closed and outward (exact mass properties).
  bool closed() const { return after.verdict == MeshVerdict::kOk; }
  /// One line: what was done and what remains, e.g. "merged 8 duplicate vertices; now closed" or
  /// "open (12 boundary edges): mass from its convex hull"; empty when nothing was wrong.
  std::string summary() const;
};

/// Repairs `mesh` as described at the top of this file. Throws MeshError when nothing usable
/// remains (no triangle with an area).
MeshRepairResult repairMesh(const Mesh& mesh, const MeshRepairOptions& options = {});

/// Solid angle (steradians, signed by the winding) of triangle (a, b, c) seen from the origin
/// (Van Oosterom and Strackee's formula).
double triangleSolidAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                          const Eigen::Vector3d& c);

/// Winding number of `mesh` around `point`: ±1 inside a closed mesh (sign by orientation), 0
/// outside; fractional for an open one.
double windingNumber(const Mesh& mesh, const Eigen::Vector3d& point);

}  // namespace graspldm_ros::core

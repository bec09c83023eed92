// Diagnosis of a mesh someone brings in (a scan, a CAD export): what is wrong with it, whether
// that can be repaired, and what the pipeline can still do with it. Scanned meshes are often
// open, split into several pieces, partly or wholly inside out, or in millimetres; this says
// which, in numbers and in one verdict. It only reports; core::repairMesh (mesh_repair.h) makes
// the repairs. ROS-free.
#ifndef GRASPLDM_ROS_CORE_MESH_DIAGNOSIS_H
#define GRASPLDM_ROS_CORE_MESH_DIAGNOSIS_H

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "graspldm_ros/core/mesh.h"

namespace graspldm_ros::core {

/// What the pipeline can do with a mesh.
enum class MeshVerdict {
  kOk,           ///< closed, consistently and outward oriented: exact mass properties
  kRepairable,   ///< becomes closed after the listed repairs
  kPhysicsOnly,  ///< stays open or non-manifold: mass and inertia only from the convex hull
  kUnusable,     ///< no triangle with an area
};

/// "ok", "repairable", "physics-only", "unusable".
const char* verdictName(MeshVerdict verdict);

struct MeshDiagnosis {
  std::size_t num_vertices = 0;
  std::size_t num_triangles = 0;
  /// Vertices closer than `weld_tolerance` to an earlier one (they would be merged). Mesh::load
  /// already merges exactly equal positions, so for a loaded file these are near-duplicates.
  std::size_t duplicate_vertices = 0;
  double weld_tolerance = 0.0;  ///< metres (mesh units): a fixed fraction of the box diagonal
  /// Triangles with a repeated vertex or no area after merging the duplicates.
  std::size_t degenerate_triangles = 0;
  /// Pieces connected through shared edges, after merging and dropping degenerate triangles.
  std::size_t components = 0;
  double largest_component_area_share = 0.0;  ///< in [0, 1]
  std::size_t boundary_edges = 0;             ///< used by one triangle: a hole
  std::size_t non_manifold_edges = 0;         ///< used by three or more triangles
  /// No boundary and no non-manifold edges once duplicates are merged.
  bool watertight = false;
  /// Triangles whose orientation disagrees with the majority of their edge-connected patch.
  std::size_t flipped_triangles = 0;
  double flipped_share = 0.0;  ///< flipped_triangles / remaining triangles
  /// Signed volume of the mesh with the flipped triangles turned to agree with their patch;
  /// only a volume when watertight. Negative: the whole mesh faces inwards.
  double signed_volume = 0.0;
  bool inverted = false;     ///< watertight and signed_volume < 0
  double hull_volume = 0.0;  ///< convex hull of the vertices (qhull); 0 when flat or too few
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();  ///< bounding box size
  /// Empty, or a hint that the unit is wrong: "scale 0.001?" above 2 m, a note below 5 mm.
  std::string scale_warning;

  MeshVerdict verdict = MeshVerdict::kUnusable;
  std::string reason;                ///< one line: why this verdict
  std::vector<std::string> repairs;  ///< for kRepairable: "merge 8 duplicate vertices", ...

  /// One line per finding, the verdict last ("verdict: repairable: ...").
  std::vector<std::string> findings() const;
};

/// Runs every check on `mesh` (its units taken as metres for the scale warning).
MeshDiagnosis diagnose(const Mesh& mesh);

/// Triangle adjacency over manifold edges: for each triangle, (neighbour, true when both run
/// the shared edge in the same direction, i.e. their windings disagree).
using TriangleNeighbours = std::vector<std::vector<std::pair<int, bool>>>;

/// Walks each patch of `neighbours`, giving every triangle the orientation that agrees with the
/// one it was reached from, and returns true for the minority of each patch: the triangles to
/// flip so that every patch is consistently wound (a scanner or exporter that lost the winding
/// of some faces). Shared by diagnose() and repairMesh().
std::vector<bool> minorityOrientation(const TriangleNeighbours& neighbours);

/// The weld tolerance diagnose() uses: this fraction of the bounding-box diagonal.
constexpr double kWeldRelativeTolerance = 1e-5;

/// Merges vertices closer than `tolerance` (the first vertex of a cluster represents it; a hash
/// grid, so near-linear time). Returns the new index of every vertex (0 .. clusters − 1, in order
/// of the representatives) and sets `merged` to the number of vertices that joined an earlier one.
std::vector<int> weldVertices(const Eigen::Matrix3Xd& vertices, double tolerance,
                              std::size_t& merged);

}  // namespace graspldm_ros::core

#endif  // GRASPLDM_ROS_CORE_MESH_DIAGNOSIS_H

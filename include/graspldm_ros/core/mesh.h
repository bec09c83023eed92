// Triangle mesh with topology checks and exact mass properties.
//
// Every part of the pipeline that needs an object's geometry (simulation, collision checking,
// analytic grasp quality, dataset generation) goes through this class, so that "is this mesh
// usable as a rigid body?" and "what are its mass, centre of mass and inertia?" have one answer.
// ROS-free on purpose: it is unit-tested without a ROS master.
#ifndef GRASPLDM_ROS_CORE_MESH_H
#define GRASPLDM_ROS_CORE_MESH_H

#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace graspldm_ros::core {

/// Thrown for anything wrong with a mesh: a file that is missing or unreadable, bad indices,
/// or a mesh whose topology does not allow the requested computation.
class MeshError : public std::runtime_error {
 public:
  explicit MeshError(const std::string& what, std::string detail = {})
      : std::runtime_error(what), detail_(std::move(detail)) {}
  /// The importer's own words about a file it could not parse. They may quote the file's
  /// content, so what() never includes them: show them only to whoever owns the file (a local
  /// tool), never in a reply to a remote caller.
  const std::string& detail() const { return detail_; }

 private:
  std::string detail_;
};

/// Result of Mesh::check(): the topological defects that make volume integrals meaningless.
/// Edges are undirected vertex pairs (after merging vertices with identical positions).
struct MeshCheck {
  std::size_t num_vertices = 0;
  std::size_t num_triangles = 0;
  std::size_t num_edges = 0;             ///< distinct undirected edges
  std::size_t boundary_edges = 0;        ///< used by exactly one triangle (a hole)
  std::size_t non_manifold_edges = 0;    ///< used by more than two triangles
  std::size_t inconsistent_edges = 0;    ///< two triangles traverse the edge in the same direction
  std::size_t degenerate_triangles = 0;  ///< repeated vertex or (numerically) zero area
  /// Watertight, 2-manifold, consistently oriented, no degenerate triangles, at least one triangle.
  bool closed = false;

  /// One line such as "closed: 12 triangles, 8 vertices" or
  /// "not closed: 4 boundary edges, 1 degenerate triangle (of 10 triangles, 8 vertices)".
  std::string describe() const;
};

/// Mass properties of a closed mesh treated as a solid of uniform density.
struct MassProperties {
  double volume = 0.0;                            ///< always positive (see `flipped`)
  double mass = 0.0;                              ///< density * volume
  Eigen::Vector3d com = Eigen::Vector3d::Zero();  ///< volumetric centroid
  /// Standard inertia tensor about the COM: diagonal ∫(y²+z²)dm ..., off-diagonals −∫xy dm ...
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  /// True when the mesh was closed but oriented inwards (negative signed volume); the values
  /// above were computed for the flipped (outward) orientation.
  bool flipped = false;
  std::string note;  ///< human-readable remark, e.g. about the flip; empty otherwise
};

/// Indexed triangle mesh: 3×N vertex positions and 3×M vertex indices per triangle
/// (counter-clockwise seen from outside = outward normal, the usual convention).
class Mesh {
 public:
  Mesh() = default;

  /// Loads an OBJ, STL or PLY file (anything assimp reads). All meshes of the file are merged
  /// into one with their node transforms applied, polygons are triangulated, and vertices with
  /// exactly equal positions are merged (so that split normals/UVs do not break topology).
  /// Vertex positions are multiplied by `scale` (mesh units → metres).
  /// Throws MeshError if the file is missing, cannot be parsed, or contains no triangles.
  /// Note: assimp stores positions in single precision.
  static Mesh load(const std::string& path, double scale = 1.0);

  /// Wraps existing arrays. Throws MeshError if an index is out of range or a vertex is not finite.
  static Mesh fromArrays(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles);

  /// Writes a Wavefront OBJ with positions at full double precision (lossless round trip for
  /// meshes we generate). Throws MeshError if the file cannot be written.
  void save(const std::string& path) const;

  const Eigen::Matrix3Xd& vertices() const { return vertices_; }
  const Eigen::Matrix3Xi& triangles() const { return triangles_; }
  std::size_t numVertices() const { return static_cast<std::size_t>(vertices_.cols()); }
  std::size_t numTriangles() const { return static_cast<std::size_t>(triangles_.cols()); }
  bool empty() const { return triangles_.cols() == 0; }

  /// Topology report; cheap (one pass over the edges).
  MeshCheck check() const;

  /// Volume, COM and inertia by the divergence theorem (exact for the polyhedron).
  /// Throws MeshError (saying what is wrong) unless check().closed; flips an inward-oriented
  /// mesh silently and reports it in MassProperties::flipped / note.
  MassProperties massProperties(double density) const;
  double volume() const;                          ///< massProperties(1).volume
  Eigen::Vector3d centerOfMass() const;           ///< massProperties(1).com
  Eigen::Matrix3d inertia(double density) const;  ///< massProperties(density).inertia

  /// Sum of the triangle areas.
  double surfaceArea() const;
  /// Axis-aligned bounding box of the vertices (empty box for an empty mesh).
  Eigen::AlignedBox3d boundingBox() const;

  /// Copy with every vertex mapped by `pose` (topology unchanged).
  Mesh transformed(const Eigen::Isometry3d& pose) const;
  /// Copy scaled uniformly about the origin; throws MeshError unless factor > 0 (a negative
  /// factor would turn the mesh inside out).
  Mesh scaled(double factor) const;
  /// Copy with the orientation of every triangle reversed.
  Mesh flipped() const;

 private:
  Mesh(Eigen::Matrix3Xd vertices, Eigen::Matrix3Xi triangles)
      : vertices_(std::move(vertices)), triangles_(std::move(triangles)) {}

  Eigen::Matrix3Xd vertices_;
  Eigen::Matrix3Xi triangles_;
};

}  // namespace graspldm_ros::core

#endif  // GRASPLDM_ROS_CORE_MESH_H

// Mesh constructions behind the procedural object library (private to src/data).
//
// Every construction here is watertight by design: vertices are shared by index (never merged
// by position afterwards), surfaces of revolution close at poles or wrap around, tubes are
// stitched into openings left in another surface, and extrusions are built cell by cell on one
// lattice, so Mesh::check().closed follows from the construction, not from luck.
#pragma once

#include <array>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "graspldm_ros/core/mesh.h"

namespace graspldm_ros::data::geometry {

/// Vertices and triangles under construction; build() drops vertices no triangle uses (the
/// inside of an opening cut for a handle, say), so the result has no stray points.
class MeshBuilder {
 public:
  int addVertex(const Eigen::Vector3d& p);
  const Eigen::Vector3d& vertex(int i) const { return vertices_[static_cast<std::size_t>(i)]; }
  void addTriangle(int a, int b, int c);
  /// Two triangles (a, b, c) and (a, c, d); counter-clockwise seen from outside.
  void addQuad(int a, int b, int c, int d);
  /// Same quad, wound so that its normal points along `outward` (for lattice faces, where the
  /// outside is known but the corner order is awkward to reason about).
  void addQuadFacing(int a, int b, int c, int d, const Eigen::Vector3d& outward);
  /// Whether some triangle already runs along a → b (in that direction).
  bool hasDirectedEdge(int a, int b) const;
  core::Mesh build() const;

 private:
  std::vector<Eigen::Vector3d> vertices_;
  std::vector<std::array<int, 3>> triangles_;
};

/// A meridian profile: points (r, z) with r >= 0, ordered so that the solid lies on the left
/// (counter-clockwise round the cross-section in the (r, z) half-plane).
using Profile = std::vector<Eigen::Vector2d>;

/// Appends the straight segment from profile.back() to `to`, split into pieces no longer than
/// max_step (so long flat walls do not become needle triangles).
void appendLine(Profile& profile, const Eigen::Vector2d& to, double max_step);

/// Surface of revolution about z with `segments` columns at angles 2πj/segments. An open
/// profile must start and end on the axis (r == 0): those points become single pole vertices.
/// A closed_loop profile (a torus cross-section) must stay off the axis and wraps around.
/// skip(i, j) leaves out the quad between profile points i, i+1 and columns j, j+1 (an opening
/// for a handle). Returns the vertex index of every (profile point, column); a pole row repeats
/// its one index.
std::vector<std::vector<int>> revolve(MeshBuilder& builder, const Profile& profile, int segments,
                                      bool closed_loop,
                                      const std::function<bool(int, int)>& skip = nullptr);

/// Closed surface over a latitude-longitude grid: rows 0 … rows−1 from bottom pole to top pole
/// (point(0, ·) and point(rows−1, ·) are evaluated once, at column 0), columns wrapping round
/// counter-clockwise about z. Outward for a star-shaped surface about the z axis.
void latLongSurface(MeshBuilder& builder, int rows, int columns,
                    const std::function<Eigen::Vector3d(int, int)>& point);

/// Joins consecutive rings of equal size by quads: ring r vertex k, k + 1 to ring r + 1. Outward
/// when, looking along the direction from ring r to r + 1, the ring order runs counter-clockwise.
void connectRings(MeshBuilder& builder, const std::vector<std::vector<int>>& rings);

/// Rectilinear solid: the cells of the grid xs × zs (in the x-z plane) whose centre satisfies
/// `inside`, extruded along y over [-depth/2, depth/2] in y_segments steps. The cross-section
/// must be a single 4-connected region without cells touching only at a corner.
core::Mesh extrudeCells(const std::vector<double>& xs, const std::vector<double>& zs,
                        const std::function<bool(double, double)>& inside, double depth,
                        int y_segments);

/// One cross-section of a tube: a circle of `radius` about `centre`, in the plane spanned by
/// the u and v given to stitchTube.
struct TubeRing {
  Eigen::Vector3d centre;
  double radius;
};

/// A tube grown out of an opening left in a surface under construction: `loop` is the opening's
/// boundary (vertex indices, in order round it; either direction), the rings follow it outwards,
/// each with as many vertices as the loop (vertex k at the angle loop vertex k has about the
/// loop's centroid in the (u, v) plane, measured in units of the loop's half extents), and a fan
/// to `end` closes it (flat when `end` is the last ring's centre, rounded when it lies beyond).
/// The loop runs against the triangles already round it, so the result stays consistently
/// oriented; it only stays free of self-intersections when the rings stay outside the surface.
void stitchTube(MeshBuilder& builder, std::vector<int> loop, const Eigen::Vector3d& u,
                const Eigen::Vector3d& v, const std::vector<TubeRing>& rings,
                const Eigen::Vector3d& end);

/// Boundary of the block of revolve() quads rows [i0, i1) × columns [j0, j1) left out by its
/// skip: the vertex indices of `grid` round it, in order.
std::vector<int> gridOpening(const std::vector<std::vector<int>>& grid, int i0, int i1, int j0,
                             int j1);

/// Plate: the region f(x, y) < 0 inside `box`, traced by marching squares on cells of size
/// `cell` (vertices on the cell edges where f changes sign, linearly placed; saddles resolved
/// by f at the cell centre) and extruded over z in [0, thickness]. Closed and outward by
/// construction, holes included; f must be positive on the box's border.
core::Mesh extrudeRegion(const std::function<double(double, double)>& f, double x0, double y0,
                         double x1, double y1, double cell, double thickness);

/// Closed surface through stacked rings: ring(i, j) for rows i = 0 … rows−1 (bottom to top)
/// and columns j counter-clockwise about z, between a bottom pole and a top pole. Each ring
/// must be star-shaped about the z axis and the rows must not go down.
void ringStack(MeshBuilder& builder, int rows, int columns, const Eigen::Vector3d& bottom,
               const Eigen::Vector3d& top, const std::function<Eigen::Vector3d(int, int)>& ring);

/// Splits [a, b] into equal steps no longer than max_step and appends the points after a.
void appendSteps(std::vector<double>& values, double a, double b, double max_step);

/// Convex hull of the points (qhull, triangulated), outward wound. Empty mesh if qhull fails.
core::Mesh convexHull(const std::vector<Eigen::Vector3d>& points);

/// Each triangle split into four at its edge midpoints (shared per edge, so a closed mesh stays
/// closed): the same surface with smaller triangles.
core::Mesh subdivide(const core::Mesh& mesh);

/// Minimum over horizontal directions d of the width max(v·d) − min(v·d): exact, from the 2-D
/// convex hull of the vertices projected on the x-y plane (rotating-calipers over hull edges).
double minHorizontalWidth(const Eigen::Matrix3Xd& vertices);

/// Copy translated so that the bounding box's bottom face is centred at the origin.
core::Mesh placeOnTable(const core::Mesh& mesh);

}  // namespace graspldm_ros::data::geometry

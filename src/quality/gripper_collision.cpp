#include "graspldm_ros/quality/gripper_collision.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>
#include <utility>

#include <fcl/config.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/halfspace.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_request.h>
#include <fcl/narrowphase/collision_result.h>
#include <fcl/narrowphase/distance.h>
#include <fcl/narrowphase/distance_request.h>
#include <fcl/narrowphase/distance_result.h>
#if FCL_HAVE_OCTOMAP
#include <fcl/geometry/octree/octree.h>
#include <octomap/OcTree.h>
#endif

namespace graspldm_ros::quality {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPoseTolerance = 1e-4;  // as core::graspProblem
/// FCL's GJK backend for the box–triangle / box–voxel tests (GST_INDEP measured no faster).
constexpr fcl::GJKSolverType kSolver = fcl::GST_LIBCCD;

[[noreturn]] void fail(const std::string& message) {
  throw CollisionError("CollisionScene: " + message);
}

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

/// Empty if `pose` is a finite rigid transform, else the reason.
std::string poseProblem(const Eigen::Isometry3d& pose) {
  if (!pose.matrix().allFinite()) return "pose has non-finite entries";
  if (!core::isRotation(pose.linear(), kPoseTolerance)) return "pose rotation is not orthonormal";
  return {};
}

/// World AABB of an oriented box (centre + rotation, half extents).
Eigen::AlignedBox3d orientedBoxBounds(const Eigen::Isometry3d& pose, const Eigen::Vector3d& half) {
  const Eigen::Vector3d r = pose.linear().cwiseAbs() * half;
  return Eigen::AlignedBox3d(pose.translation() - r, pose.translation() + r);
}

/// AABB (in the parent frame) of a local AABB moved by `pose`.
Eigen::AlignedBox3d transformedBounds(const Eigen::AlignedBox3d& local,
                                      const Eigen::Isometry3d& pose) {
  if (local.isEmpty()) return local;
  Eigen::Isometry3d box_pose = pose;
  box_pose.translation() = pose * local.center();
  return orientedBoxBounds(box_pose, 0.5 * local.sizes());
}

/// Distance between two AABBs (0 when they overlap).
double boundsDistance(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  const Eigen::Vector3d gap =
      (a.min() - b.max()).cwiseMax(b.min() - a.max()).cwiseMax(Eigen::Vector3d::Zero());
  return gap.norm();
}

/// Squared distance from a point (in the box frame) to a box centred at the origin.
double pointBoxSquaredDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& half) {
  return (p.cwiseAbs() - half).cwiseMax(0.0).squaredNorm();
}

// ---- point-in-solid test for closed meshes --------------------------------------------------

/// Ray-parity test along +x, with triangles bucketed by their (y, z) bounds. Edge functions
/// are evaluated with the edge endpoints in a canonical order, so two triangles sharing an
/// edge get exactly opposite values and a ray is never counted twice or lost across an edge;
/// a ray that hits an edge or vertex exactly falls back to the generalised winding number.
class SolidTest {
 public:
  SolidTest(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles) {
    v_.resize(static_cast<size_t>(vertices.cols()));
    for (Eigen::Index i = 0; i < vertices.cols(); ++i) {
      v_[static_cast<size_t>(i)] = vertices.col(i);
      box_.extend(v_[static_cast<size_t>(i)]);
    }
    t_.resize(static_cast<size_t>(triangles.cols()));
    for (Eigen::Index j = 0; j < triangles.cols(); ++j) {
      t_[static_cast<size_t>(j)] = {triangles(0, j), triangles(1, j), triangles(2, j)};
    }
    const int n = std::clamp(static_cast<int>(std::ceil(std::sqrt(t_.size() / 2.0))), 1, 128);
    ny_ = nz_ = n;
    y0_ = box_.min().y();
    z0_ = box_.min().z();
    dy_ = std::max(box_.sizes().y(), 1e-12) / ny_;
    dz_ = std::max(box_.sizes().z(), 1e-12) / nz_;
    std::vector<std::vector<int>> cells(static_cast<size_t>(ny_ * nz_));
    for (size_t j = 0; j < t_.size(); ++j) {
      double ymin = kInf, ymax = -kInf, zmin = kInf, zmax = -kInf;
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d& p = v_[static_cast<size_t>(t_[j][static_cast<size_t>(k)])];
        ymin = std::min(ymin, p.y());
        ymax = std::max(ymax, p.y());
        zmin = std::min(zmin, p.z());
        zmax = std::max(zmax, p.z());
      }
      const int iy0 = cellY(ymin), iy1 = cellY(ymax), iz0 = cellZ(zmin), iz1 = cellZ(zmax);
      for (int iy = iy0; iy <= iy1; ++iy) {
        for (int iz = iz0; iz <= iz1; ++iz) {
          cells[static_cast<size_t>(iy * nz_ + iz)].push_back(static_cast<int>(j));
        }
      }
    }
    start_.assign(cells.size() + 1, 0);
    for (size_t c = 0; c < cells.size(); ++c) {
      start_[c + 1] = start_[c] + static_cast<int>(cells[c].size());
    }
    index_.reserve(static_cast<size_t>(start_.back()));
    for (const auto& c : cells) index_.insert(index_.end(), c.begin(), c.end());
  }

  const Eigen::AlignedBox3d& bounds() const { return box_; }

  /// True when p (mesh frame) is inside the solid or on its surface.
  bool inside(const Eigen::Vector3d& p) const {
    if (!box_.contains(p)) return false;
    const int c = cellY(p.y()) * nz_ + cellZ(p.z());
    int crossings = 0;
    for (int k = start_[static_cast<size_t>(c)]; k < start_[static_cast<size_t>(c) + 1]; ++k) {
      const auto& tri = t_[static_cast<size_t>(index_[static_cast<size_t>(k)])];
      const Eigen::Vector3d& a = v_[static_cast<size_t>(tri[0])];
      const Eigen::Vector3d& b = v_[static_cast<size_t>(tri[1])];
      const Eigen::Vector3d& d = v_[static_cast<size_t>(tri[2])];
      const double w0 = edge(b, d, p), w1 = edge(d, a, p), w2 = edge(a, b, p);
      const bool any_pos = w0 > 0 || w1 > 0 || w2 > 0;
      const bool any_neg = w0 < 0 || w1 < 0 || w2 < 0;
      if (any_pos && any_neg) continue;                            // the ray misses this triangle
      if (w0 == 0 || w1 == 0 || w2 == 0) return windingInside(p);  // edge / vertex / edge-on
      const double x = (w0 * a.x() + w1 * b.x() + w2 * d.x()) / (w0 + w1 + w2);
      if (x == p.x()) return true;  // on the surface
      if (x > p.x()) ++crossings;
    }
    return (crossings % 2) == 1;
  }

 private:
  int cellY(double y) const {
    return std::clamp(static_cast<int>(std::floor((y - y0_) / dy_)), 0, ny_ - 1);
  }
  int cellZ(double z) const {
    return std::clamp(static_cast<int>(std::floor((z - z0_) / dz_)), 0, nz_ - 1);
  }

  /// 2D orientation of q against the directed edge u → v in the (y, z) projection, computed
  /// with the endpoints in lexicographic order so that the opposite edge gives exactly −value.
  static double edge(const Eigen::Vector3d& u, const Eigen::Vector3d& v, const Eigen::Vector3d& q) {
    const bool swap = (v.y() < u.y()) || (v.y() == u.y() && v.z() < u.z());
    const Eigen::Vector3d& s = swap ? v : u;
    const Eigen::Vector3d& e = swap ? u : v;
    const double value = (e.y() - s.y()) * (q.z() - s.z()) - (e.z() - s.z()) * (q.y() - s.y());
    return swap ? -value : value;
  }

  /// Generalised winding number (van Oosterom–Strackee solid angles); |w| > 0.5 is inside
  /// (either orientation).
  bool windingInside(const Eigen::Vector3d& p) const {
    double total = 0.0;
    for (const auto& tri : t_) {
      const Eigen::Vector3d a = v_[static_cast<size_t>(tri[0])] - p;
      const Eigen::Vector3d b = v_[static_cast<size_t>(tri[1])] - p;
      const Eigen::Vector3d c = v_[static_cast<size_t>(tri[2])] - p;
      const double la = a.norm(), lb = b.norm(), lc = c.norm();
      if (la == 0 || lb == 0 || lc == 0) return true;  // p is a vertex
      const double num = a.dot(b.cross(c));
      const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
      total += 2.0 * std::atan2(num, den);
    }
    return std::abs(total / (4.0 * M_PI)) > 0.5;
  }

  std::vector<Eigen::Vector3d> v_;
  std::vector<std::array<int, 3>> t_;
  Eigen::AlignedBox3d box_;
  int ny_ = 1, nz_ = 1;
  double y0_ = 0, z0_ = 0, dy_ = 1, dz_ = 1;
  std::vector<int> start_, index_;
};

// ---- exact point set -------------------------------------------------------------------------

/// Points with radius r in a uniform grid (CSR layout): a box collides iff some point lies
/// within r of it.
class PointGrid {
 public:
  PointGrid(std::vector<Eigen::Vector3d> points, double radius)
      : points_(std::move(points)), radius_(radius) {
    for (const auto& p : points_) box_.extend(p);
    const Eigen::Vector3d extent = box_.sizes();
    // Aim at about one cell per two points, cells no smaller than the ball diameter.
    const double target = std::max(1.0, points_.size() / 2.0);
    double cell = 2.0 * radius_;
    const double volume =
        std::max(extent.x(), cell) * std::max(extent.y(), cell) * std::max(extent.z(), cell);
    cell = std::max(cell, std::cbrt(volume / target));
    auto count = [&](double c) {
      double n = 1;
      for (int i = 0; i < 3; ++i) n *= std::floor(extent(i) / c) + 1;
      return n;
    };
    while (count(cell) > 2.0 * target + 8) cell *= 1.25;
    cell_ = cell;
    for (int i = 0; i < 3; ++i)
      dims_[static_cast<size_t>(i)] = static_cast<int>(std::floor(extent(i) / cell_)) + 1;
    std::vector<int> cell_of(points_.size());
    start_.assign(static_cast<size_t>(dims_[0]) * dims_[1] * dims_[2] + 1, 0);
    for (size_t k = 0; k < points_.size(); ++k) {
      cell_of[k] = flat(cellIndex(points_[k]));
      ++start_[static_cast<size_t>(cell_of[k]) + 1];
    }
    for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    order_.resize(points_.size());
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (size_t k = 0; k < points_.size(); ++k) {
      order_[static_cast<size_t>(fill[static_cast<size_t>(cell_of[k])]++)] = static_cast<int>(k);
    }
  }

  /// Bounds of the balls (cloud frame).
  Eigen::AlignedBox3d bounds() const {
    if (points_.empty()) return Eigen::AlignedBox3d();
    const Eigen::Vector3d r = Eigen::Vector3d::Constant(radius_);
    return Eigen::AlignedBox3d(box_.min() - r, box_.max() + r);
  }

  /// Does a ball touch the box (pose in the cloud frame, half extents)?
  bool intersects(const Eigen::Isometry3d& box_pose, const Eigen::Vector3d& half) const {
    if (points_.empty()) return false;
    const Eigen::AlignedBox3d query = orientedBoxBounds(box_pose, half);
    const Eigen::Vector3d r = Eigen::Vector3d::Constant(radius_);
    const Eigen::AlignedBox3d range(query.min() - r, query.max() + r);
    if (!range.intersects(box_)) return false;
    const std::array<int, 3> lo = cellIndex(range.min()), hi = cellIndex(range.max());
    const Eigen::Matrix3d rt = box_pose.linear().transpose();
    const double r2 = radius_ * radius_;
    for (int ix = lo[0]; ix <= hi[0]; ++ix) {
      for (int iy = lo[1]; iy <= hi[1]; ++iy) {
        for (int iz = lo[2]; iz <= hi[2]; ++iz) {
          const int c = flat({ix, iy, iz});
          for (int k = start_[static_cast<size_t>(c)]; k < start_[static_cast<size_t>(c) + 1];
               ++k) {
            const Eigen::Vector3d& p = points_[static_cast<size_t>(order_[static_cast<size_t>(k)])];
            if (pointBoxSquaredDistance(rt * (p - box_pose.translation()), half) <= r2) return true;
          }
        }
      }
    }
    return false;
  }

  /// Smallest distance from the box to a ball (0 if touching); +inf for an empty cloud.
  double distance(const Eigen::Isometry3d& box_pose, const Eigen::Vector3d& half) const {
    const Eigen::Matrix3d rt = box_pose.linear().transpose();
    double best = kInf;
    for (const auto& p : points_) {
      best = std::min(best, pointBoxSquaredDistance(rt * (p - box_pose.translation()), half));
    }
    if (points_.empty()) return kInf;
    return std::max(0.0, std::sqrt(best) - radius_);
  }

 private:
  std::array<int, 3> cellIndex(const Eigen::Vector3d& p) const {
    std::array<int, 3> out{};
    for (int i = 0; i < 3; ++i) {
      const double f = std::floor((p(i) - box_.min()(i)) / cell_);
      out[static_cast<size_t>(i)] = static_cast<int>(
          std::clamp(f, 0.0, static_cast<double>(dims_[static_cast<size_t>(i)] - 1)));
    }
    return out;
  }
  int flat(const std::array<int, 3>& c) const { return (c[0] * dims_[1] + c[1]) * dims_[2] + c[2]; }

  std::vector<Eigen::Vector3d> points_;
  double radius_;
  Eigen::AlignedBox3d box_;
  double cell_ = 1.0;
  std::array<int, 3> dims_{{1, 1, 1}};
  std::vector<int> start_, order_;
};

}  // namespace

bool fclHasOctomap() { return FCL_HAVE_OCTOMAP != 0; }

// ---- scene objects ---------------------------------------------------------------------------

struct CollisionScene::Object {
  std::string name;
  Kind kind = Kind::kMesh;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d inverse = Eigen::Isometry3d::Identity();
  /// BVH (mesh), half-space (table) or octree (cloud, kOcTree); null for kPoints / empty clouds.
  std::shared_ptr<const fcl::CollisionGeometryd> geometry;
  std::shared_ptr<const SolidTest> solid;   ///< closed meshes
  std::shared_ptr<const PointGrid> points;  ///< kPoints clouds
  Eigen::AlignedBox3d local_bounds;         ///< in the object frame; empty for the table
  Eigen::AlignedBox3d world_bounds;         ///< in the scene frame; empty for the table
  bool unbounded = false;                   ///< table
  bool has_geometry = true;                 ///< false for a cloud without finite points
  std::size_t size = 0;
  PointCloudMode cloud_mode = PointCloudMode::kAuto;
  double radius = 0.0;
  double resolution = 0.0;

  void setPose(const Eigen::Isometry3d& p) {
    pose = p;
    inverse = p.inverse();
    world_bounds = transformedBounds(local_bounds, p);
  }
};

CollisionScene::CollisionScene() = default;
CollisionScene::~CollisionScene() = default;
CollisionScene::CollisionScene(const CollisionScene&) = default;
CollisionScene& CollisionScene::operator=(const CollisionScene&) = default;
CollisionScene::CollisionScene(CollisionScene&&) noexcept = default;
CollisionScene& CollisionScene::operator=(CollisionScene&&) noexcept = default;

void CollisionScene::insert(std::shared_ptr<const Object> object) {
  objects_.push_back(std::move(object));
}

std::size_t CollisionScene::indexOf(const std::string& name) const {
  for (std::size_t i = 0; i < objects_.size(); ++i) {
    if (objects_[i]->name == name) return i;
  }
  fail("no object named '" + name + "'");
}

namespace {
void checkNewName(const CollisionScene& scene, const std::string& name, const std::string& what) {
  if (name.empty()) fail(what + ": the object name is empty");
  if (scene.contains(name)) fail(what + " '" + name + "': an object of that name already exists");
}
}  // namespace

void CollisionScene::addMesh(const std::string& name, const core::Mesh& mesh,
                             const Eigen::Isometry3d& pose) {
  checkNewName(*this, name, "addMesh");
  const std::string what = "addMesh '" + name + "': ";
  if (const std::string p = poseProblem(pose); !p.empty()) fail(what + p);
  if (mesh.empty()) fail(what + "the mesh has no triangles");
  const Eigen::Matrix3Xd& v = mesh.vertices();
  const Eigen::Matrix3Xi& t = mesh.triangles();
  if (!v.allFinite()) fail(what + "the mesh has non-finite vertices");
  const Eigen::AlignedBox3d bounds = mesh.boundingBox();
  const double scale = bounds.sizes().norm();
  // A triangle is degenerate when a vertex repeats or its area is negligible for the mesh size.
  const double min_double_area = 1e-12 * scale * scale;
  std::vector<fcl::Vector3d> vertices(static_cast<size_t>(v.cols()));
  for (Eigen::Index i = 0; i < v.cols(); ++i) vertices[static_cast<size_t>(i)] = v.col(i);
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(static_cast<size_t>(t.cols()));
  for (Eigen::Index j = 0; j < t.cols(); ++j) {
    const int a = t(0, j), b = t(1, j), c = t(2, j);
    if (a < 0 || b < 0 || c < 0 || a >= v.cols() || b >= v.cols() || c >= v.cols()) {
      fail(what + "triangle " + std::to_string(j) + " has an out-of-range vertex index");
    }
    if (a == b || b == c || a == c) continue;
    const double area2 = (v.col(b) - v.col(a)).cross(v.col(c) - v.col(a)).norm();
    if (!(area2 > min_double_area)) continue;
    triangles.emplace_back(static_cast<std::size_t>(a), static_cast<std::size_t>(b),
                           static_cast<std::size_t>(c));
  }
  if (triangles.empty()) {
    fail(what + "the mesh is degenerate: all " + std::to_string(t.cols()) +
         " triangles have zero area (bounding box diagonal " + fmt(scale) + " m)");
  }
  auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  if (bvh->beginModel(static_cast<int>(triangles.size()), static_cast<int>(vertices.size())) !=
          fcl::BVH_OK ||
      bvh->addSubModel(vertices, triangles) != fcl::BVH_OK || bvh->endModel() != fcl::BVH_OK) {
    fail(what + "FCL could not build the BVH");
  }
  bvh->computeLocalAABB();

  auto object = std::make_shared<Object>();
  object->name = name;
  object->kind = Kind::kMesh;
  object->geometry = bvh;
  object->size = triangles.size();
  object->local_bounds = bounds;
  if (mesh.check().closed) object->solid = std::make_shared<SolidTest>(v, t);
  object->setPose(pose);
  insert(std::move(object));
}

void CollisionScene::addTable(double height, const std::string& name) {
  checkNewName(*this, name, "addTable");
  if (!std::isfinite(height)) fail("addTable '" + name + "': the height is not finite");
  auto object = std::make_shared<Object>();
  object->name = name;
  object->kind = Kind::kTable;
  object->geometry = std::make_shared<fcl::Halfspaced>(fcl::Vector3d::UnitZ(), 0.0);
  object->unbounded = true;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation().z() = height;
  object->setPose(pose);
  insert(std::move(object));
}

void CollisionScene::addPointCloud(const std::string& name, const Eigen::Matrix3Xd& points,
                                   double radius, const PointCloudOptions& options) {
  checkNewName(*this, name, "addPointCloud");
  const std::string what = "addPointCloud '" + name + "': ";
  if (!(std::isfinite(radius) && radius > 0.0)) {
    fail(what + "the point radius must be finite and > 0 (got " + fmt(radius) + ")");
  }
  PointCloudMode mode = options.mode;
  if (mode == PointCloudMode::kAuto) {
    mode = fclHasOctomap() ? PointCloudMode::kOcTree : PointCloudMode::kPoints;
  }
  if (mode == PointCloudMode::kOcTree && !fclHasOctomap()) {
    fail(what + "PointCloudMode::kOcTree needs FCL built with octomap (FCL_HAVE_OCTOMAP is 0)");
  }
  const double resolution = options.resolution > 0.0 ? options.resolution : radius;
  if (!std::isfinite(resolution)) fail(what + "the octree resolution is not finite");

  std::vector<Eigen::Vector3d> finite;
  finite.reserve(static_cast<size_t>(points.cols()));
  Eigen::AlignedBox3d bounds;
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    if (!points.col(i).allFinite()) continue;
    finite.emplace_back(points.col(i));
    bounds.extend(finite.back());
  }

  auto object = std::make_shared<Object>();
  object->name = name;
  object->kind = Kind::kPointCloud;
  object->size = finite.size();
  object->cloud_mode = mode;
  object->radius = radius;
  object->resolution = mode == PointCloudMode::kOcTree ? resolution : 0.0;
  object->has_geometry = !finite.empty();
  if (!finite.empty()) {
    if (mode == PointCloudMode::kPoints) {
      auto grid = std::make_shared<PointGrid>(std::move(finite), radius);
      object->local_bounds = grid->bounds();
      object->points = std::move(grid);
    } else {
#if FCL_HAVE_OCTOMAP
      auto tree = std::make_shared<octomap::OcTree>(resolution);
      octomap::KeySet keys;
      const double r2 = radius * radius;
      const Eigen::Vector3d half = Eigen::Vector3d::Constant(0.5 * resolution);
      for (const Eigen::Vector3d& p : finite) {
        octomap::OcTreeKey lo, hi;
        if (!tree->coordToKeyChecked(p.x() - radius, p.y() - radius, p.z() - radius, lo) ||
            !tree->coordToKeyChecked(p.x() + radius, p.y() + radius, p.z() + radius, hi)) {
          fail(what + "point (" + fmt(p.x()) + ", " + fmt(p.y()) + ", " + fmt(p.z()) +
               ") is outside the range of an octree with resolution " + fmt(resolution) + " m");
        }
        for (unsigned kx = lo[0]; kx <= hi[0]; ++kx) {
          for (unsigned ky = lo[1]; ky <= hi[1]; ++ky) {
            for (unsigned kz = lo[2]; kz <= hi[2]; ++kz) {
              const octomap::OcTreeKey key(static_cast<octomap::key_type>(kx),
                                           static_cast<octomap::key_type>(ky),
                                           static_cast<octomap::key_type>(kz));
              const octomap::point3d c = tree->keyToCoord(key);
              const Eigen::Vector3d centre(c.x(), c.y(), c.z());
              if (pointBoxSquaredDistance(p - centre, half) <= r2) keys.insert(key);
            }
          }
        }
      }
      for (const auto& key : keys) tree->updateNode(key, true, /*lazy_eval=*/true);
      tree->updateInnerOccupancy();
      // Voxel bounds for culling (the octree's own root box spans its whole key range).
      Eigen::AlignedBox3d voxels;
      for (const auto& key : keys) {
        const octomap::point3d c = tree->keyToCoord(key);
        const Eigen::Vector3d centre(c.x(), c.y(), c.z());
        voxels.extend(centre - half);
        voxels.extend(centre + half);
      }
      auto octree = std::make_shared<fcl::OcTree<double>>(
          std::shared_ptr<const octomap::OcTree>(std::move(tree)));
      octree->computeLocalAABB();
      object->geometry = std::move(octree);
      object->local_bounds = voxels;
#endif
    }
  }
  object->setPose(Eigen::Isometry3d::Identity());
  insert(std::move(object));
}

void CollisionScene::setPose(const std::string& name, const Eigen::Isometry3d& pose) {
  const std::size_t i = indexOf(name);
  if (const std::string p = poseProblem(pose); !p.empty()) fail("setPose '" + name + "': " + p);
  auto copy = std::make_shared<Object>(*objects_[i]);  // geometry is shared, not copied
  copy->setPose(pose);
  objects_[i] = std::move(copy);
}

bool CollisionScene::remove(const std::string& name) {
  for (auto it = objects_.begin(); it != objects_.end(); ++it) {
    if ((*it)->name == name) {
      objects_.erase(it);
      return true;
    }
  }
  return false;
}

void CollisionScene::clear() { objects_.clear(); }

bool CollisionScene::contains(const std::string& name) const {
  return std::any_of(objects_.begin(), objects_.end(),
                     [&](const auto& o) { return o->name == name; });
}

std::size_t CollisionScene::size() const { return objects_.size(); }

std::vector<std::string> CollisionScene::names() const {
  std::vector<std::string> out;
  out.reserve(objects_.size());
  for (const auto& o : objects_) out.push_back(o->name);
  return out;
}

CollisionScene::ObjectInfo CollisionScene::info(const std::string& name) const {
  const Object& o = *objects_[indexOf(name)];
  ObjectInfo info;
  info.name = o.name;
  info.kind = o.kind;
  info.pose = o.pose;
  info.size = o.size;
  info.solid = o.kind == Kind::kTable || static_cast<bool>(o.solid);
  info.cloud_mode = o.cloud_mode;
  info.radius = o.radius;
  info.resolution = o.resolution;
  return info;
}

Eigen::Isometry3d CollisionScene::pose(const std::string& name) const {
  return objects_[indexOf(name)]->pose;
}

// ---- reports ---------------------------------------------------------------------------------

bool CollisionReport::collidesWith(const std::string& object) const {
  return std::any_of(contacts.begin(), contacts.end(),
                     [&](const CollisionContact& c) { return c.object == object; });
}

bool CollisionReport::linkInCollision(const std::string& link) const {
  return std::any_of(contacts.begin(), contacts.end(),
                     [&](const CollisionContact& c) { return c.link == link; });
}

Eigen::Isometry3d preGraspPose(const Eigen::Isometry3d& grasp_pose, double distance) {
  Eigen::Isometry3d out = grasp_pose;
  out.translation() -= distance * grasp_pose.linear().col(2);
  return out;
}

// ---- gripper geometry ------------------------------------------------------------------------

struct GripperCollisionChecker::Geometry {
  struct Box {
    std::string link, element, label;  ///< label: link name (for "object/link")
    Eigen::Isometry3d pose;            ///< in the grasp frame
    Eigen::Vector3d half;
    std::shared_ptr<fcl::Boxd> box;  ///< fully initialised before sharing; read-only after
  };
  double opening = 0.0;
  std::vector<Box> boxes;
  Eigen::AlignedBox3d bounds;  ///< of all boxes, grasp frame
};

struct GripperCollisionChecker::Cache {
  std::mutex mutex;
  std::map<double, std::shared_ptr<const Geometry>> by_opening;
};

GripperCollisionChecker::GripperCollisionChecker(core::GripperModel model)
    : model_(std::move(model)), cache_(std::make_shared<Cache>()) {}
GripperCollisionChecker::~GripperCollisionChecker() = default;
GripperCollisionChecker::GripperCollisionChecker(const GripperCollisionChecker&) = default;
GripperCollisionChecker& GripperCollisionChecker::operator=(const GripperCollisionChecker&) =
    default;
GripperCollisionChecker::GripperCollisionChecker(GripperCollisionChecker&&) noexcept = default;
GripperCollisionChecker& GripperCollisionChecker::operator=(GripperCollisionChecker&&) noexcept =
    default;

std::shared_ptr<const GripperCollisionChecker::Geometry> GripperCollisionChecker::geometry(
    double opening) const {
  const double key = model_.clampOpening(opening);
  {
    std::lock_guard<std::mutex> lock(cache_->mutex);
    auto it = cache_->by_opening.find(key);
    if (it != cache_->by_opening.end()) return it->second;
  }
  auto g = std::make_shared<Geometry>();
  g->opening = key;
  for (const core::CollisionBox& b : model_.collisionBoxes(key)) {
    Geometry::Box box;
    box.link = b.link;
    box.element = b.name;
    box.label = b.link;
    box.pose = b.pose;
    box.half = 0.5 * b.size;
    box.box = std::make_shared<fcl::Boxd>(b.size);
    box.box->computeLocalAABB();
    g->bounds.extend(orientedBoxBounds(b.pose, box.half));
    g->boxes.push_back(std::move(box));
  }
  std::lock_guard<std::mutex> lock(cache_->mutex);
  if (cache_->by_opening.size() >= 256) cache_->by_opening.clear();  // bounded memory
  return cache_->by_opening.emplace(key, std::move(g)).first->second;
}

std::string GripperCollisionChecker::problem(const core::Grasp& grasp, double opening) const {
  if (!std::isfinite(opening) || !model_.isValidOpening(opening)) {
    return "opening " + fmt(opening) + " m outside [" + fmt(model_.minOpening()) + ", " +
           fmt(model_.maxOpening()) + "] m of gripper '" + model_.name() + "'";
  }
  core::Grasp g = grasp;
  g.width = opening;
  return core::graspProblem(g, model_.minOpening(), model_.maxOpening());
}

namespace {

using Geometry = GripperCollisionChecker::Geometry;
using Object = CollisionScene::Object;

bool ignored(const CheckOptions& options, const std::string& name) {
  return std::find(options.ignore_objects.begin(), options.ignore_objects.end(), name) !=
         options.ignore_objects.end();
}

/// Does gripper box b at world pose `tf` (box centre) collide with object o?
bool boxCollides(const Geometry::Box& b, const Eigen::Isometry3d& tf, const Object& o) {
  if (!o.has_geometry) return false;
  if (o.kind == CollisionScene::Kind::kPointCloud && o.points) {
    return o.points->intersects(o.inverse * tf, b.half);
  }
  fcl::CollisionRequestd request(1, false);
  request.gjk_solver_type = kSolver;
  fcl::CollisionResultd result;
  fcl::collide(b.box.get(), tf, o.geometry.get(), o.pose, request, result);
  if (result.isCollision()) return true;
  // A box entirely inside a closed mesh does not touch its surface.
  return o.solid && o.solid->inside(o.inverse * tf.translation());
}

/// Distance from gripper box b (world pose `tf`) to object o, known not to collide; `bound`
/// (the best distance so far) lets FCL prune: a result ≥ bound may be returned as bound.
double boxDistance(const Geometry::Box& b, const Eigen::Isometry3d& tf, const Object& o,
                   double bound) {
  if (!o.has_geometry) return kInf;
  switch (o.kind) {
    case CollisionScene::Kind::kTable: {
      const Eigen::Isometry3d local = o.inverse * tf;  // box in the table frame
      const double lowest = local.translation().z() - local.linear().row(2).cwiseAbs().dot(b.half);
      return std::max(0.0, lowest);
    }
    case CollisionScene::Kind::kPointCloud:
      if (o.points) return o.points->distance(o.inverse * tf, b.half);
      break;
    case CollisionScene::Kind::kMesh:
      break;
  }
  fcl::DistanceRequestd request(false);
  request.gjk_solver_type = kSolver;
  fcl::DistanceResultd result;
  if (std::isfinite(bound)) result.min_distance = bound;
  fcl::distance(b.box.get(), tf, o.geometry.get(), o.pose, request, result);
  return std::max(0.0, result.min_distance);
}

void addContact(CollisionReport& report, const Object& o, const Geometry::Box& b) {
  report.in_collision = true;
  report.contacts.push_back({o.name, b.link, b.element});
  const std::string label = o.name + "/" + b.label;
  if (std::find(report.colliding.begin(), report.colliding.end(), label) ==
      report.colliding.end()) {
    report.colliding.push_back(label);
  }
}

/// The check proper, for a validated pose.
void checkPose(const Geometry& g, const Eigen::Isometry3d& grasp_pose, const CollisionScene& scene,
               const CheckOptions& options, CollisionReport& report) {
  const auto& objects = scene.objects();
  std::vector<Eigen::Isometry3d> box_tf(g.boxes.size());
  std::vector<Eigen::AlignedBox3d> box_bounds(g.boxes.size());
  for (size_t k = 0; k < g.boxes.size(); ++k) {
    box_tf[k] = grasp_pose * g.boxes[k].pose;
    box_bounds[k] = orientedBoxBounds(box_tf[k], g.boxes[k].half);
  }
  const Eigen::AlignedBox3d gripper_bounds = transformedBounds(g.bounds, grasp_pose);

  for (const auto& op : objects) {
    const Object& o = *op;
    if (!o.has_geometry || ignored(options, o.name)) continue;
    if (!o.unbounded && !gripper_bounds.intersects(o.world_bounds)) continue;
    for (size_t k = 0; k < g.boxes.size(); ++k) {
      if (!o.unbounded && !box_bounds[k].intersects(o.world_bounds)) continue;
      if (boxCollides(g.boxes[k], box_tf[k], o)) {
        addContact(report, o, g.boxes[k]);
        if (options.first_contact_only) break;
      }
    }
    if (report.in_collision && options.first_contact_only) break;
  }

  if (!options.compute_distance) return;
  report.distance_computed = true;
  if (report.in_collision) {
    report.min_distance = 0.0;
    report.closest_object = report.contacts.front().object;
    report.closest_link = report.contacts.front().link;
    return;
  }
  double best = kInf;
  for (const auto& op : objects) {
    const Object& o = *op;
    if (!o.has_geometry || ignored(options, o.name)) continue;
    for (size_t k = 0; k < g.boxes.size(); ++k) {
      // The AABB gap is a lower bound of the distance: skip pairs that cannot improve on best.
      if (!o.unbounded && boundsDistance(box_bounds[k], o.world_bounds) >= best) continue;
      const double d = boxDistance(g.boxes[k], box_tf[k], o, best);
      if (d < best) {
        best = d;
        report.closest_object = o.name;
        report.closest_link = g.boxes[k].link;
      }
    }
  }
  report.min_distance = best;
}

CollisionReport invalidReport(const std::string& message) {
  CollisionReport r;
  r.valid = false;
  r.message = message;
  return r;
}

/// Runs f(i) for i in [0, n) on up to num_threads threads (≤ 0: hardware concurrency).
template <class F>
void parallelFor(std::size_t n, int num_threads, F f) {
  std::size_t threads = num_threads > 0 ? static_cast<std::size_t>(num_threads)
                                        : std::max(1u, std::thread::hardware_concurrency());
  threads = std::min(threads, n);
  if (threads <= 1) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::vector<std::thread> pool;
  pool.reserve(threads);
  for (std::size_t t = 0; t < threads; ++t) {
    pool.emplace_back([&] {
      for (std::size_t i = next++; i < n; i = next++) f(i);
    });
  }
  for (auto& th : pool) th.join();
}

}  // namespace

CollisionReport GripperCollisionChecker::check(const core::Grasp& grasp,
                                               const CollisionScene& scene, double opening,
                                               const CheckOptions& options) const {
  try {
    if (const std::string p = problem(grasp, opening); !p.empty()) return invalidReport(p);
    CollisionReport report;
    checkPose(*geometry(opening), grasp.pose, scene, options, report);
    return report;
  } catch (const std::exception& e) {
    return invalidReport(std::string("collision check failed: ") + e.what());
  }
}

CollisionReport GripperCollisionChecker::check(const core::Grasp& grasp,
                                               const CollisionScene& scene) const {
  return check(grasp, scene, preGraspOpening());
}

std::vector<CollisionReport> GripperCollisionChecker::checkBatch(
    const std::vector<core::Grasp>& grasps, const CollisionScene& scene, double opening,
    const CheckOptions& options, int num_threads) const {
  std::vector<CollisionReport> reports(grasps.size());
  if (model_.isValidOpening(opening)) geometry(opening);  // fill the cache once, up front
  parallelFor(grasps.size(), num_threads,
              [&](std::size_t i) { reports[i] = check(grasps[i], scene, opening, options); });
  return reports;
}

ApproachReport GripperCollisionChecker::checkApproach(const core::Grasp& grasp,
                                                      const CollisionScene& scene, double opening,
                                                      const ApproachOptions& options) const {
  ApproachReport out;
  try {
    std::string p = problem(grasp, opening);
    if (p.empty() && !(std::isfinite(options.distance) && options.distance >= 0.0)) {
      p = "approach distance must be finite and >= 0 (got " + fmt(options.distance) + ")";
    }
    if (p.empty() && !(std::isfinite(options.step) && options.step > 0.0)) {
      p = "approach step must be finite and > 0 (got " + fmt(options.step) + ")";
    }
    if (!p.empty()) {
      out.valid = false;
      out.message = p;
      return out;
    }
    const auto g = geometry(opening);
    CheckOptions check_options = options.check;
    check_options.compute_distance = false;
    const int intervals =
        std::max(0, static_cast<int>(std::ceil(options.distance / options.step - 1e-9)));
    for (int k = 0; k <= intervals; ++k) {
      const double offset =
          intervals == 0 ? 0.0 : options.distance * (1.0 - static_cast<double>(k) / intervals);
      CollisionReport r;
      checkPose(*g, preGraspPose(grasp.pose, offset), scene, check_options, r);
      out.offsets.push_back(offset);
      out.sample_in_collision.push_back(r.in_collision);
      if (!r.in_collision) continue;
      if (!out.path_in_collision) out.first_contact_offset = offset;
      out.path_in_collision = true;
      if (k == 0) out.pregrasp_in_collision = true;
      if (k == intervals) out.grasp_in_collision = true;
      for (const auto& label : r.colliding) {
        if (std::find(out.colliding.begin(), out.colliding.end(), label) == out.colliding.end()) {
          out.colliding.push_back(label);
        }
      }
    }
  } catch (const std::exception& e) {
    out = ApproachReport();
    out.valid = false;
    out.message = std::string("approach check failed: ") + e.what();
  }
  return out;
}

std::vector<ApproachReport> GripperCollisionChecker::checkApproachBatch(
    const std::vector<core::Grasp>& grasps, const CollisionScene& scene, double opening,
    const ApproachOptions& options, int num_threads) const {
  std::vector<ApproachReport> reports(grasps.size());
  if (model_.isValidOpening(opening)) geometry(opening);
  parallelFor(grasps.size(), num_threads, [&](std::size_t i) {
    reports[i] = checkApproach(grasps[i], scene, opening, options);
  });
  return reports;
}

}  // namespace graspldm_ros::quality

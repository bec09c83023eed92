#include "graspldm_ros/quality/contacts.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>

namespace graspldm_ros::quality {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::uint32_t kLeafSize = 4;  // triangles per leaf; SAH may stop earlier
constexpr int kMaxDepth = 60;           // bounds the traversal stack below
constexpr int kStackSize = kMaxDepth + 4;
constexpr int kBins = 12;  // binned SAH
// Barycentric slack so that a ray through a shared edge or vertex is not lost between the
// triangles that share it; the duplicate hits this creates are merged by the parity count.
constexpr double kBaryEps = 1e-9;

std::string str(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

Eigen::Vector3d centroid(const Eigen::Vector3d& v0, const Eigen::Vector3d& e1,
                         const Eigen::Vector3d& e2) {
  return v0 + (e1 + e2) / 3.0;
}

void validateParams(const ContactParams& p) {
  if (!std::isfinite(p.tcp_depth)) throw QualityError("ContactParams: tcp_depth is not finite");
  if (!(p.pad_size_y >= 0.0) || !std::isfinite(p.pad_size_y) || !(p.pad_size_z >= 0.0) ||
      !std::isfinite(p.pad_size_z)) {
    throw QualityError("ContactParams: pad size must be finite and >= 0 (got " + str(p.pad_size_y) +
                       " x " + str(p.pad_size_z) + ")");
  }
  if (p.rays_y < 1 || p.rays_z < 1) {
    throw QualityError("ContactParams: need at least one ray per pad direction (got " +
                       std::to_string(p.rays_y) + " x " + std::to_string(p.rays_z) + ")");
  }
  if (!(p.contact_tolerance >= 0.0) || !std::isfinite(p.contact_tolerance)) {
    throw QualityError("ContactParams: contact_tolerance must be finite and >= 0 (got " +
                       str(p.contact_tolerance) + ")");
  }
}

void validatePose(const Eigen::Isometry3d& pose) {
  if (!pose.matrix().allFinite()) throw QualityError("grasp pose has a NaN or infinite entry");
  const Eigen::Matrix3d r = pose.linear();
  const double ortho = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho > 1e-6 || std::abs(r.determinant() - 1.0) > 1e-6) {
    throw QualityError("grasp pose rotation is not orthonormal with det +1 (|R^T R - I| = " +
                       str(ortho) + ", det = " + str(r.determinant()) + ")");
  }
}

// Linear position k of n samples spread over [-size/2, size/2] (ends included); 0 for n = 1.
double sample(int k, int n, double size) {
  if (n <= 1) return 0.0;
  return -0.5 * size + size * static_cast<double>(k) / static_cast<double>(n - 1);
}

}  // namespace

// One traversal serves two questions: the first hit at t >= t_front (the pad's travel) and,
// for the parity test, every crossing at t < t_front (between the outside of the bounding box
// and the pad). The direction is unit length.
struct ContactFinder::RayQuery {
  Eigen::Vector3d origin, dir, inv_dir;
  double t_front = 0.0;
  double t_max = 0.0;
  double best_t = kInf;
  int best = -1;                          // position in tris_
  std::vector<double>* behind = nullptr;  // crossings before t_front (null: not collected)
};

ContactFinder::ContactFinder(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles) {
  if (triangles.cols() == 0) throw QualityError("ContactFinder: mesh has no triangles");
  if (vertices.cols() == 0) throw QualityError("ContactFinder: mesh has no vertices");
  if (!vertices.allFinite()) throw QualityError("ContactFinder: mesh has a non-finite vertex");
  const int nv = static_cast<int>(vertices.cols());
  if (triangles.minCoeff() < 0 || triangles.maxCoeff() >= nv) {
    throw QualityError("ContactFinder: triangle index out of range [0, " + std::to_string(nv) +
                       ") (min " + std::to_string(triangles.minCoeff()) + ", max " +
                       std::to_string(triangles.maxCoeff()) + ")");
  }
  bounds_.setEmpty();
  for (Eigen::Index j = 0; j < triangles.cols(); ++j) {
    for (int k = 0; k < 3; ++k) bounds_.extend(vertices.col(triangles(k, j)));
  }
  scale_ = std::max(bounds_.diagonal().norm(), 1e-12);

  tris_.reserve(static_cast<std::size_t>(triangles.cols()));
  for (Eigen::Index j = 0; j < triangles.cols(); ++j) {
    Triangle t;
    t.v0 = vertices.col(triangles(0, j));
    t.e1 = vertices.col(triangles(1, j)) - t.v0;
    t.e2 = vertices.col(triangles(2, j)) - t.v0;
    const Eigen::Vector3d n = t.e1.cross(t.e2);
    const double len = n.norm();
    // Zero area relative to the object size: no well-defined normal, cannot be hit properly.
    if (!(len > 1e-14 * scale_ * scale_)) continue;
    t.unit_normal = n / len;
    t.index = static_cast<int>(j);
    tris_.push_back(t);
  }
  if (tris_.empty()) throw QualityError("ContactFinder: every triangle of the mesh is degenerate");
  build();
}

void ContactFinder::build() {
  nodes_.clear();
  nodes_.reserve(2 * tris_.size() / kLeafSize + 16);
  buildNode(0, static_cast<std::uint32_t>(tris_.size()), 0, root_lo_, root_hi_);
}

std::uint32_t ContactFinder::buildNode(std::uint32_t begin, std::uint32_t end, int depth,
                                       double lo[3], double hi[3]) {
  const std::uint32_t id = static_cast<std::uint32_t>(nodes_.size());
  nodes_.push_back(Node{});
  Eigen::AlignedBox3d box, cbox;
  box.setEmpty();
  cbox.setEmpty();
  for (std::uint32_t i = begin; i < end; ++i) {
    const Triangle& t = tris_[i];
    box.extend(t.v0);
    box.extend(Eigen::Vector3d(t.v0 + t.e1));
    box.extend(Eigen::Vector3d(t.v0 + t.e2));
    cbox.extend(centroid(t.v0, t.e1, t.e2));
  }
  // Pad so that flat nodes (all triangles in one axis plane) are still hit robustly.
  const double pad = 1e-9 * scale_;
  for (int a = 0; a < 3; ++a) {
    lo[a] = box.min()[a] - pad;
    hi[a] = box.max()[a] + pad;
  }
  const std::uint32_t count = end - begin;
  auto make_leaf = [&]() {
    nodes_[id].first = begin;
    nodes_[id].count = count;
    return id;
  };
  if (count <= kLeafSize || depth >= kMaxDepth) return make_leaf();

  int axis = 0;
  const Eigen::Vector3d ext = cbox.sizes();
  if (ext[1] > ext[axis]) axis = 1;
  if (ext[2] > ext[axis]) axis = 2;
  const double cmin = cbox.min()[axis];
  const double cext = ext[axis];

  std::uint32_t mid = begin;
  if (cext > 0.0) {
    // Binned surface area heuristic: cost ∝ area(left)·n_left + area(right)·n_right.
    std::array<Eigen::AlignedBox3d, kBins> bin_box;
    std::array<std::uint32_t, kBins> bin_count{};
    for (auto& b : bin_box) b.setEmpty();
    auto bin_of = [&](const Triangle& t) {
      const int b = static_cast<int>(kBins * (centroid(t.v0, t.e1, t.e2)[axis] - cmin) / cext);
      return std::clamp(b, 0, kBins - 1);
    };
    for (std::uint32_t i = begin; i < end; ++i) {
      const Triangle& t = tris_[i];
      const int b = bin_of(t);
      ++bin_count[b];
      bin_box[b].extend(t.v0);
      bin_box[b].extend(Eigen::Vector3d(t.v0 + t.e1));
      bin_box[b].extend(Eigen::Vector3d(t.v0 + t.e2));
    }
    auto area = [](const Eigen::AlignedBox3d& b) {
      if (b.isEmpty()) return 0.0;
      const Eigen::Vector3d s = b.sizes();
      return s.x() * s.y() + s.y() * s.z() + s.z() * s.x();
    };
    std::array<double, kBins> left_cost{};
    Eigen::AlignedBox3d acc;
    acc.setEmpty();
    std::uint32_t n = 0;
    for (int b = 0; b < kBins - 1; ++b) {
      acc.extend(bin_box[b]);
      n += bin_count[b];
      left_cost[b] = area(acc) * n;
    }
    acc.setEmpty();
    n = 0;
    double best_cost = kInf;
    int best_split = -1;
    for (int b = kBins - 1; b > 0; --b) {
      acc.extend(bin_box[b]);
      n += bin_count[b];
      const double cost = left_cost[b - 1] + area(acc) * n;
      if (cost < best_cost) {
        best_cost = cost;
        best_split = b;
      }
    }
    if (best_split > 0) {
      auto it = std::partition(tris_.begin() + begin, tris_.begin() + end,
                               [&](const Triangle& t) { return bin_of(t) < best_split; });
      mid = static_cast<std::uint32_t>(it - tris_.begin());
    }
  }
  if (mid == begin || mid == end) {
    // All centroids in one bin (or coincide): split by count so the recursion terminates.
    mid = begin + count / 2;
    std::nth_element(tris_.begin() + begin, tris_.begin() + mid, tris_.begin() + end,
                     [axis](const Triangle& a, const Triangle& b) {
                       return centroid(a.v0, a.e1, a.e2)[axis] < centroid(b.v0, b.e1, b.e2)[axis];
                     });
  }
  double child_lo[2][3], child_hi[2][3];
  buildNode(begin, mid, depth + 1, child_lo[0], child_hi[0]);  // left child = id + 1
  const std::uint32_t right = buildNode(mid, end, depth + 1, child_lo[1], child_hi[1]);
  Node& node = nodes_[id];
  node.count = 0;
  node.first = right;
  for (int a = 0; a < 3; ++a) {
    for (int c = 0; c < 2; ++c) {
      node.bounds[a][0][c] = child_lo[c][a];
      node.bounds[a][1][c] = child_hi[c][a];
    }
  }
  return id;
}

namespace {

// Two doubles per operation (SSE2 on x86-64, NEON on AArch64; GCC/Clang vector extension).
typedef double Vec2 __attribute__((vector_size(16)));

// Entry distance of the ray into the box clipped to [t0, t1]; false when missed.
inline bool slab(const double lo[3], const double hi[3], const Eigen::Vector3d& o,
                 const Eigen::Vector3d& inv, double t0, double t1, double* entry) {
  for (int a = 0; a < 3; ++a) {
    double ta = (lo[a] - o[a]) * inv[a];
    double tb = (hi[a] - o[a]) * inv[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = ta > t0 ? ta : t0;
    t1 = tb < t1 ? tb : t1;
    if (t0 > t1) return false;
  }
  *entry = t0;
  return true;
}

}  // namespace

void ContactFinder::traverse(RayQuery& q) const {
  std::uint32_t stack[kStackSize];
  int top = 0;
  double entry = 0.0;
  if (!slab(root_lo_, root_hi_, q.origin, q.inv_dir, 0.0, q.t_max, &entry)) return;
  stack[top++] = 0;
  const Eigen::Vector3d& d = q.dir;
  // Per axis, both lanes: the origin, the inverse direction and the box bound entered first
  // (0: lo, 1: hi), known from the direction's sign since inv_dir is finite and nonzero.
  Vec2 origin[3], inv[3];
  int near[3];
  for (int a = 0; a < 3; ++a) {
    origin[a] = Vec2{q.origin[a], q.origin[a]};
    inv[a] = Vec2{q.inv_dir[a], q.inv_dir[a]};
    near[a] = q.inv_dir[a] < 0.0 ? 1 : 0;
  }
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (node.count > 0) {
      for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
        // Möller–Trumbore.
        const Triangle& t = tris_[i];
        const double dn = d.dot(t.unit_normal);
        if (std::abs(dn) < 1e-12) continue;  // edge-on: no crossing
        const Eigen::Vector3d p = d.cross(t.e2);
        const double det = t.e1.dot(p);
        const double inv_det = 1.0 / det;
        const Eigen::Vector3d s = q.origin - t.v0;
        const double u = s.dot(p) * inv_det;
        if (u < -kBaryEps || u > 1.0 + kBaryEps) continue;
        const Eigen::Vector3d qv = s.cross(t.e1);
        const double v = d.dot(qv) * inv_det;
        if (v < -kBaryEps || u + v > 1.0 + kBaryEps) continue;
        const double th = t.e2.dot(qv) * inv_det;
        if (th < 0.0 || th > q.t_max) continue;
        if (th < q.t_front) {
          if (q.behind) q.behind->push_back(th);
        } else if (th < q.best_t) {
          q.best_t = th;
          q.best = static_cast<int>(i);
        }
      }
      continue;
    }
    // Inner node: visit the nearer child first. Crossings before t_front are all needed, so the
    // pruning bound is best_t (always >= t_front once set).
    const double limit = std::min(q.t_max, q.best_t);
    const std::uint32_t left = static_cast<std::uint32_t>(&node - nodes_.data()) + 1;
    const std::uint32_t right = node.first;
    // slab() on both children at once, lane by lane the same arithmetic (its swap is the
    // choice of `near`: lo <= hi).
    Vec2 t0 = {0.0, 0.0}, t1 = {limit, limit};
    for (int a = 0; a < 3; ++a) {
      Vec2 entry_t, exit_t;
      std::memcpy(&entry_t, node.bounds[a][near[a]], sizeof entry_t);
      std::memcpy(&exit_t, node.bounds[a][1 - near[a]], sizeof exit_t);
      entry_t = (entry_t - origin[a]) * inv[a];
      exit_t = (exit_t - origin[a]) * inv[a];
      t0 = entry_t > t0 ? entry_t : t0;
      t1 = exit_t < t1 ? exit_t : t1;
    }
    const bool hl = !(t0[0] > t1[0]), hr = !(t0[1] > t1[1]);
    const double el = t0[0], er = t0[1];
    if (hl && hr) {
      if (el <= er) {
        stack[top++] = right;
        stack[top++] = left;
      } else {
        stack[top++] = left;
        stack[top++] = right;
      }
    } else if (hl) {
      stack[top++] = left;
    } else if (hr) {
      stack[top++] = right;
    }
  }
}

namespace {

Eigen::Vector3d inverse(const Eigen::Vector3d& d) {
  Eigen::Vector3d inv;
  for (int a = 0; a < 3; ++a) {
    // A zero component would give 0·∞ = NaN in the slab test for an origin on a box plane.
    const double c = std::abs(d[a]) < 1e-30 ? std::copysign(1e-30, d[a]) : d[a];
    inv[a] = 1.0 / c;
  }
  return inv;
}

}  // namespace

bool ContactFinder::raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                            double max_distance, double* t_hit, int* triangle) const {
  if (!finite(origin) || !finite(direction) || !std::isfinite(max_distance)) {
    throw QualityError("ContactFinder::raycast: origin, direction and max_distance must be finite");
  }
  const double len = direction.norm();
  if (!(len > 0.0)) throw QualityError("ContactFinder::raycast: direction is zero");
  if (max_distance < 0.0) return false;
  RayQuery q;
  q.origin = origin;
  q.dir = direction / len;
  q.inv_dir = inverse(q.dir);
  q.t_max = max_distance * len;
  traverse(q);
  if (q.best < 0) return false;
  if (t_hit) *t_hit = q.best_t / len;
  if (triangle) *triangle = tris_[static_cast<std::size_t>(q.best)].index;
  return true;
}

// One pad ray: its first hit within the opening, and whether it starts inside the solid.
struct ContactFinder::PadRay {
  bool inside = false;
  double travel = kInf;  // kInf: no hit
  int tri = -1;          // position in tris_
};

ContactFinder::PadRay ContactFinder::castPadRay(const Eigen::Vector3d& o,
                                                const Eigen::Vector3d& dir,
                                                const Eigen::Vector3d& inv, double width,
                                                bool parity, std::vector<double>* behind) const {
  RayQuery q;
  q.dir = dir;
  q.inv_dir = inv;
  double back = 0.0;  // how far behind the pad the query starts (outside the bounding box)
  if (parity) {
    // The backward ray o − s·dir leaves the bounding box at s = s1 (if it is in it at all).
    const Eigen::Vector3d lo = bounds_.min(), hi = bounds_.max();
    double s0 = 0.0, s1 = kInf;
    bool in_box = true;
    for (int a = 0; a < 3 && in_box; ++a) {
      double ta = (lo[a] - o[a]) * -inv[a];
      double tb = (hi[a] - o[a]) * -inv[a];
      if (ta > tb) std::swap(ta, tb);
      s0 = std::max(s0, ta);
      s1 = std::min(s1, tb);
      if (s0 > s1) in_box = false;
    }
    if (in_box && s1 > 0.0) back = s1 + 1e-6 * scale_;
    behind->clear();
    q.behind = behind;
  }
  q.origin = o - back * dir;
  q.t_front = back;
  q.t_max = back + width;
  traverse(q);
  PadRay r;
  if (parity && !behind->empty()) {
    std::sort(behind->begin(), behind->end());
    // Hits at the same parameter are one crossing through a shared edge or vertex.
    const double merge_tol = 1e-9 * scale_;
    int crossings = 1;
    for (std::size_t k = 1; k < behind->size(); ++k) {
      if ((*behind)[k] - (*behind)[k - 1] > merge_tol) ++crossings;
    }
    r.inside = crossings % 2 == 1;
  }
  if (q.best >= 0) {
    r.travel = std::max(0.0, q.best_t - back);
    r.tri = q.best;
  }
  return r;
}

GraspContacts ContactFinder::findContacts(const Eigen::Isometry3d& grasp_pose, double width,
                                          const ContactParams& params) const {
  validatePose(grasp_pose);
  if (!(width > 0.0) || !std::isfinite(width)) {
    throw QualityError("findContacts: width must be finite and > 0 (got " + str(width) + ")");
  }
  validateParams(params);

  GraspContacts out;
  out.width = width;
  const Eigen::Vector3d x_axis = grasp_pose.linear().col(0);
  const int n_rays = params.rays_y * params.rays_z;
  // The grid contains the central ray when both counts are odd.
  const int centre = params.rays_y % 2 == 1 && params.rays_z % 2 == 1
                         ? (params.rays_y / 2) * params.rays_z + params.rays_z / 2
                         : -1;
  std::vector<PadRay> rays(static_cast<std::size_t>(n_rays));
  std::vector<Eigen::Vector3d> origins(static_cast<std::size_t>(n_rays));
  std::vector<double> behind;
  behind.reserve(16);
  const bool parity = params.reject_start_inside;

  for (int f = 0; f < 2; ++f) {
    FingerContact& fc = out.fingers[static_cast<std::size_t>(f)];
    const double side = f == 0 ? 1.0 : -1.0;  // finger 0 at +x closes along −x
    const Eigen::Vector3d dir = -side * x_axis;
    fc.closing_direction = dir;
    const Eigen::Vector3d inv = inverse(dir);
    auto pad_point = [&](double y, double z) {
      return Eigen::Vector3d(grasp_pose * Eigen::Vector3d(side * 0.5 * width, y, z));
    };
    bool inside = false;
    double min_travel = kInf;
    // Central ray first: it usually gives the first touch, and then every other ray only needs
    // to look up to min_travel + contact_tolerance (a hit beyond can join neither the patch nor
    // lower the minimum, which only decreases), which prunes most of the BVH behind the surface.
    // kGraspAxis reads the central ray's own hit, so that one always looks the whole opening.
    auto cast = [&](int iy, int iz) {
      const std::size_t r = static_cast<std::size_t>(iy * params.rays_z + iz);
      origins[r] = pad_point(sample(iy, params.rays_y, params.pad_size_y),
                             params.tcp_depth + sample(iz, params.rays_z, params.pad_size_z));
      // (+ a hair of slack so that rounding in `travel` cannot drop a hit at the boundary)
      const double reach = std::min(width, min_travel + params.contact_tolerance + 1e-9 * scale_);
      rays[r] = castPadRay(origins[r], dir, inv, reach, parity, &behind);
      inside = rays[r].inside;
      min_travel = std::min(min_travel, rays[r].travel);
    };
    if (centre >= 0) cast(params.rays_y / 2, params.rays_z / 2);
    for (int iy = 0; iy < params.rays_y && !inside; ++iy) {
      for (int iz = 0; iz < params.rays_z && !inside; ++iz) {
        if (iy * params.rays_z + iz != centre) cast(iy, iz);
      }
    }
    if (inside) {
      fc.status = FingerStatus::kStartsInside;
      continue;
    }
    if (!(min_travel < kInf)) {
      fc.status = FingerStatus::kNoHit;
      continue;
    }
    // Inward normal: along the closing direction whatever the winding.
    auto inward = [&](int tri) {
      const Eigen::Vector3d& n = tris_[static_cast<std::size_t>(tri)].unit_normal;
      return n.dot(dir) >= 0.0 ? n : Eigen::Vector3d(-n);
    };
    // Contact patch: every hit within contact_tolerance of the first one.
    Eigen::Vector3d p_sum = Eigen::Vector3d::Zero(), n_sum = Eigen::Vector3d::Zero();
    int patch = 0;
    int first_tri = -1;
    for (std::size_t r = 0; r < rays.size(); ++r) {
      const double tr = rays[r].travel;
      if (!(tr <= min_travel + params.contact_tolerance)) continue;
      p_sum += origins[r] + tr * dir;
      n_sum += inward(rays[r].tri);
      if (tr == min_travel && first_tri < 0) first_tri = rays[r].tri;
      ++patch;
    }
    fc.status = FingerStatus::kContact;
    fc.position = p_sum / patch;
    const double nn = n_sum.norm();
    fc.normal = nn > 1e-12 ? Eigen::Vector3d(n_sum / nn) : dir;
    fc.travel = min_travel;
    fc.patch_rays = patch;
    fc.triangle = tris_[static_cast<std::size_t>(first_tri)].index;

    if (params.point_model == ContactPointModel::kGraspAxis) {
      Eigen::Vector3d o = Eigen::Vector3d::Zero();
      PadRay axis;
      if (centre >= 0) {
        o = origins[static_cast<std::size_t>(centre)];
        axis = rays[static_cast<std::size_t>(centre)];
      } else {
        o = pad_point(0.0, params.tcp_depth);
        axis = castPadRay(o, dir, inv, width, false, &behind);
      }
      if (axis.tri >= 0) {
        fc.position = o + axis.travel * dir;
        fc.normal = inward(axis.tri);
        fc.triangle = tris_[static_cast<std::size_t>(axis.tri)].index;
        fc.on_axis = true;
      }
    }
  }
  if (out.found()) {
    out.closed_width = std::max(0.0, width - out.fingers[0].travel - out.fingers[1].travel);
  }
  return out;
}

}  // namespace graspldm_ros::quality

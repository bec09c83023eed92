#include "graspldm_ros/perception/occlusion_shadow.h"

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <algorithm>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace graspldm_ros::perception {

namespace {

/// Integer voxel coordinates packed into one key (21 bits each, offset to stay positive).
std::uint64_t voxelKey(const Eigen::Vector3d& p, double edge) {
  const auto c = [edge](double v) {
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / edge)) + (1 << 20)) &
           0x1fffff;
  };
  return (c(p.x()) << 42) | (c(p.y()) << 21) | c(p.z());
}

}  // namespace

void OcclusionShadowParams::validate() const {
  const auto positive = [](double v, const char* name) {
    if (!(std::isfinite(v) && v > 0.0)) {
      throw std::invalid_argument(std::string("OcclusionShadowParams: ") + name +
                                  " must be finite and > 0");
    }
  };
  positive(depth, "depth");
  positive(step, "step");
  positive(voxel, "voxel");
  if (!(std::isfinite(target_clearance) && target_clearance >= 0.0)) {
    throw std::invalid_argument("OcclusionShadowParams: target_clearance must be finite and >= 0");
  }
  if (!std::isfinite(min_z))
    throw std::invalid_argument("OcclusionShadowParams: min_z must be finite");
}

Eigen::Matrix3Xd occlusionShadow(const Eigen::Matrix3Xd& obstacles, const Eigen::Matrix3Xf& target,
                                 const Eigen::Vector3d& camera,
                                 const OcclusionShadowParams& params) {
  params.validate();
  // The target's points on a grid of edge target_clearance: a point is the target's when a
  // target point lies within target_clearance, i.e. in its cell or one of the 26 around it.
  const double edge = std::max(params.target_clearance, 1e-4);
  std::unordered_set<std::uint64_t> target_cells;
  std::vector<Eigen::Vector3d> target_points;
  for (Eigen::Index i = 0; i < target.cols(); ++i) {
    const Eigen::Vector3d p = target.col(i).cast<double>();
    if (!p.allFinite()) continue;
    target_cells.insert(voxelKey(p, edge));
    target_points.push_back(p);
  }
  // Per target cell, its points (for the exact distance test).
  std::unordered_multimap<std::uint64_t, std::size_t> cell_points;
  cell_points.reserve(target_points.size());
  for (std::size_t i = 0; i < target_points.size(); ++i)
    cell_points.emplace(voxelKey(target_points[i], edge), i);
  const double clearance2 = params.target_clearance * params.target_clearance;
  const auto nearTarget = [&](const Eigen::Vector3d& p) {
    if (params.target_clearance <= 0.0 || target_points.empty()) return false;
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          const std::uint64_t key = voxelKey(p + edge * Eigen::Vector3d(dx, dy, dz), edge);
          if (!target_cells.count(key)) continue;
          const auto range = cell_points.equal_range(key);
          for (auto it = range.first; it != range.second; ++it) {
            if ((target_points[it->second] - p).squaredNorm() <= clearance2) return true;
          }
        }
      }
    }
    return false;
  };

  const int steps = std::max(1, static_cast<int>(std::floor(params.depth / params.step + 1e-9)));
  std::unordered_set<std::uint64_t> seen;
  std::vector<Eigen::Vector3d> out;
  for (Eigen::Index i = 0; i < obstacles.cols(); ++i) {
    const Eigen::Vector3d p = obstacles.col(i);
    if (!p.allFinite()) continue;
    const Eigen::Vector3d ray = p - camera;
    const double length = ray.norm();
    if (!(length > 0.0) || nearTarget(p)) continue;
    const Eigen::Vector3d u = ray / length;
    for (int k = 1; k <= steps; ++k) {
      const Eigen::Vector3d q = p + (k * params.step) * u;
      if (q.z() < params.min_z) break;  // rays point away from the camera: only lower from here
      if (seen.insert(voxelKey(q, params.voxel)).second) out.push_back(q);
    }
  }
  Eigen::Matrix3Xd result(3, static_cast<Eigen::Index>(out.size()));
  for (std::size_t i = 0; i < out.size(); ++i) result.col(static_cast<Eigen::Index>(i)) = out[i];
  return result;
}

Eigen::Matrix3Xd columnsBelow(const Eigen::Matrix3Xf& points, double min_z, double step,
                              double voxel) {
  if (!(std::isfinite(step) && step > 0.0 && std::isfinite(voxel) && voxel > 0.0 &&
        std::isfinite(min_z))) {
    throw std::invalid_argument(
        "columnsBelow: step and voxel must be finite and > 0, min_z finite");
  }
  // One column per voxel of the visible points: neighbouring points would repeat it.
  std::unordered_set<std::uint64_t> tops, seen;
  std::vector<Eigen::Vector3d> out;
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    const Eigen::Vector3d p = points.col(i).cast<double>();
    if (!p.allFinite() || !tops.insert(voxelKey(p, voxel)).second) continue;
    for (double z = p.z() - step; z >= min_z; z -= step) {
      const Eigen::Vector3d q(p.x(), p.y(), z);
      if (seen.insert(voxelKey(q, voxel)).second) out.push_back(q);
    }
  }
  Eigen::Matrix3Xd result(3, static_cast<Eigen::Index>(out.size()));
  for (std::size_t i = 0; i < out.size(); ++i) result.col(static_cast<Eigen::Index>(i)) = out[i];
  return result;
}

}  // namespace graspldm_ros::perception

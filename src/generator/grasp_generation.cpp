// The model-free steps of grasp generation (see grasp_generation.h); the model call itself is
// in grasp_generator.cpp so that these build and test without the model library.
#include "graspldm_ros/generator/grasp_generation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>

#include <Eigen/Eigenvalues>

namespace graspldm_ros::generator {

Eigen::Matrix3Xf finitePoints(const Eigen::Matrix3Xf& cloud) {
  Eigen::Matrix3Xf out(3, cloud.cols());
  Eigen::Index n = 0;
  for (Eigen::Index i = 0; i < cloud.cols(); ++i) {
    if (cloud.col(i).allFinite()) out.col(n++) = cloud.col(i);
  }
  out.conservativeResize(3, n);
  return out;
}

Eigen::Vector3d principalExtents(const Eigen::Matrix3Xf& points) {
  if (points.cols() < 2) return Eigen::Vector3d::Zero();
  const Eigen::Matrix3Xd p = points.cast<double>();
  const Eigen::Vector3d mean = p.rowwise().mean();
  const Eigen::Matrix3Xd centred = p.colwise() - mean;
  const Eigen::Matrix3d cov = centred * centred.transpose() / static_cast<double>(p.cols());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  // Eigenvalues ascend: reverse the axes so that the largest spread comes first.
  Eigen::Matrix3d axes = solver.eigenvectors().rowwise().reverse();
  const Eigen::Matrix3Xd projected = axes.transpose() * centred;
  return projected.rowwise().maxCoeff() - projected.rowwise().minCoeff();
}

std::string cloudProblem(const Eigen::Matrix3Xf& finite_points, Eigen::Index given, int min_points,
                         double min_extent) {
  char buffer[160];
  const Eigen::Index n = finite_points.cols();
  if (n == 0) {
    if (given == 0) return "cloud is empty";
    std::snprintf(buffer, sizeof buffer, "cloud has no finite points (%ld given, all NaN/inf)",
                  static_cast<long>(given));
    return buffer;
  }
  if (n < std::max(min_points, 2)) {
    std::snprintf(buffer, sizeof buffer, "cloud has %ld finite points, the model needs at least %d",
                  static_cast<long>(n), std::max(min_points, 2));
    return buffer;
  }
  const Eigen::Vector3d extents = principalExtents(finite_points);
  if (!(extents[0] >= min_extent)) {
    std::snprintf(buffer, sizeof buffer,
                  "all %ld points lie within %.1f mm of each other (need a spread of %.0f mm)",
                  static_cast<long>(n), extents[0] * 1e3, min_extent * 1e3);
    return buffer;
  }
  if (!(extents[1] >= min_extent)) {
    std::snprintf(buffer, sizeof buffer,
                  "points are collinear (%.1f mm across their main axis, need %.0f mm)",
                  extents[1] * 1e3, min_extent * 1e3);
    return buffer;
  }
  return {};
}

std::uint64_t roundSeed(std::uint64_t base, int round) {
  if (round == 0) return base;
  // splitmix64 of (base, round): neighbouring rounds and seeds give unrelated streams.
  std::uint64_t z = base + 0x9E3779B97F4A7C15ull * static_cast<std::uint64_t>(round + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return (z ^ (z >> 31)) & 0x7FFFFFFFFFFFFFFFull;  // stays a valid non-negative int64 seed
}

std::uint64_t randomSeed() {
  std::random_device device;
  const std::uint64_t hi = device(), lo = device();
  return ((hi << 32) ^ lo) & 0x7FFFFFFFFFFFFFFFull;
}

std::vector<core::Grasp> mergeRounds(std::vector<std::vector<core::Grasp>> rounds) {
  std::size_t total = 0;
  for (const auto& r : rounds) total += r.size();
  std::vector<core::Grasp> out;
  out.reserve(total);
  for (auto& r : rounds) std::move(r.begin(), r.end(), std::back_inserter(out));
  return out;
}

void sortByConfidence(std::vector<core::Grasp>& grasps) {
  std::stable_sort(grasps.begin(), grasps.end(), [](const core::Grasp& a, const core::Grasp& b) {
    if (std::isnan(a.confidence)) return false;
    if (std::isnan(b.confidence)) return true;
    return a.confidence > b.confidence;
  });
}

std::size_t applyThreshold(std::vector<core::Grasp>& grasps, double threshold) {
  if (!(threshold > 0)) return 0;
  const auto end = std::remove_if(grasps.begin(), grasps.end(), [&](const core::Grasp& g) {
    return !(g.confidence >= threshold);  // NaN fails too
  });
  const std::size_t removed = static_cast<std::size_t>(grasps.end() - end);
  grasps.erase(end, grasps.end());
  return removed;
}

Eigen::Isometry3d tablePoseFromPlane(const Eigen::Vector4d& plane) {
  const Eigen::Vector3d normal = plane.head<3>();
  const double norm = normal.norm();
  if (!plane.allFinite() || norm < 1e-9) {
    throw GenerationError("table plane needs a finite, non-zero normal");
  }
  const Eigen::Vector3d n = normal / norm;
  const double d = plane[3] / norm;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), n).toRotationMatrix();
  pose.translation() = -d * n;
  return pose;
}

CollisionFilter::CollisionFilter(const core::GripperModel& gripper, const SceneObstacles& obstacles,
                                 const CollisionFilterOptions& options)
    : checker_(gripper), options_(options) {
  if (obstacles.points.cols() > 0) {
    quality::PointCloudOptions cloud_options;
    // Exact balls: the scene changes with every request, and a grid is cheaper to build than
    // an octree for a few thousand points.
    cloud_options.mode = quality::PointCloudMode::kPoints;
    scene_.addPointCloud("scene_cloud", obstacles.points.cast<double>(), options.point_radius,
                         cloud_options);
  }
  if (obstacles.table) {
    const Eigen::Isometry3d pose = tablePoseFromPlane(*obstacles.table);
    scene_.addTable(0.0, "table");
    scene_.setPose("table", pose);
  }
}

std::vector<bool> CollisionFilter::collides(const std::vector<core::Grasp>& grasps) const {
  std::vector<bool> out(grasps.size(), false);
  // An empty scene still goes through the checker: it marks NaN / non-rigid poses invalid.
  const double opening = checker_.preGraspOpening();
  if (options_.check_approach) {
    quality::ApproachOptions approach;
    approach.check.first_contact_only = true;
    const auto reports =
        checker_.checkApproachBatch(grasps, scene_, opening, approach, options_.threads);
    for (std::size_t i = 0; i < grasps.size(); ++i) out[i] = !reports[i].pathFree();
  } else {
    quality::CheckOptions check;
    check.first_contact_only = true;
    const auto reports = checker_.checkBatch(grasps, scene_, opening, check, options_.threads);
    for (std::size_t i = 0; i < grasps.size(); ++i) out[i] = !reports[i].collisionFree();
  }
  return out;
}

std::size_t CollisionFilter::filter(std::vector<core::Grasp>& grasps) const {
  const std::vector<bool> hit = collides(grasps);
  std::vector<core::Grasp> kept;
  kept.reserve(grasps.size());
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    if (!hit[i]) kept.push_back(std::move(grasps[i]));
  }
  const std::size_t removed = grasps.size() - kept.size();
  grasps = std::move(kept);
  return removed;
}

void validateOptions(const GenerationOptions& options) {
  if (options.num_grasps < 1) throw GenerationError("num_grasps must be at least 1");
  if (options.sampling_steps < 1) throw GenerationError("sampling_steps must be at least 1");
  if (options.sampling_rounds < 1) throw GenerationError("sampling_rounds must be at least 1");
  if (options.refine_steps < 0) throw GenerationError("refine_steps must be at least 0");
  if (const std::string why = model::criticPerturbationProblem(options.critic_perturbation);
      !why.empty())
    throw GenerationError(why);
  if (!(options.temperature > 0.0 && options.temperature <= 2.0)) {
    throw GenerationError("temperature must be in (0, 2]");
  }
  if (!(options.confidence_threshold >= 0.0 && options.confidence_threshold <= 1.0)) {
    throw GenerationError("confidence_threshold must be in [0, 1]");
  }
  if (!(options.collision.point_radius > 0.0)) {
    throw GenerationError("collision point_radius must be positive");
  }
}

namespace {

/// `value` of request field `name` into `out` (0 keeps the default); negative or above `limit`
/// throws GenerationError naming the field, the value and the parameter that sets the limit.
void applyCount(const char* name, long long value, int limit, const char* limit_param, int& out) {
  if (value < 0) {
    throw GenerationError(std::string(name) + " " + std::to_string(value) +
                          " is negative (0 = the node's default, " + std::to_string(out) + ")");
  }
  if (value > limit) {
    throw GenerationError(std::string(name) + " " + std::to_string(value) +
                          " is above the limit of " + std::to_string(limit) + " (" + limit_param +
                          ")");
  }
  if (value > 0) out = static_cast<int>(value);
}

}  // namespace

GenerationOptions applyRequest(const GenerationOptions& defaults, const RequestFields& fields,
                               const RequestLimits& limits) {
  GenerationOptions options = defaults;
  applyCount("num_grasps", fields.num_grasps, limits.max_grasps, "~max_grasps", options.num_grasps);
  applyCount("sampling_steps", fields.sampling_steps, limits.max_sampling_steps,
             "~max_sampling_steps", options.sampling_steps);
  applyCount("sampling_rounds", fields.sampling_rounds, limits.max_sampling_rounds,
             "~max_sampling_rounds", options.sampling_rounds);
  const double threshold = fields.confidence_threshold;
  if (!(std::isfinite(threshold) && threshold >= 0.0 && threshold <= 1.0)) {
    char buffer[120];
    std::snprintf(buffer, sizeof buffer,
                  "confidence_threshold %g is not in [0, 1] (0 = the node's default)", threshold);
    throw GenerationError(buffer);
  }
  if (threshold > 0.0) options.confidence_threshold = threshold;
  options.time_budget_s = limits.time_budget_s;
  // The node's own defaults may exceed a limit set below them: the limits bind those too.
  applyCount("the default num_grasps", options.num_grasps, limits.max_grasps, "~max_grasps",
             options.num_grasps);
  applyCount("the default sampling_steps", options.sampling_steps, limits.max_sampling_steps,
             "~max_sampling_steps", options.sampling_steps);
  applyCount("the default sampling_rounds", options.sampling_rounds, limits.max_sampling_rounds,
             "~max_sampling_rounds", options.sampling_rounds);
  return options;
}

bool isFiniteGrasp(const core::Grasp& grasp) {
  if (!grasp.pose.matrix().allFinite() || !std::isfinite(grasp.width) ||
      !std::isfinite(grasp.confidence)) {
    return false;
  }
  for (const auto& [name, value] : grasp.qualities) {
    if (!std::isfinite(value)) return false;
  }
  return core::isRotation(grasp.pose.linear(), 1e-4);
}

std::size_t dropNonFinite(std::vector<core::Grasp>& grasps) {
  const std::size_t before = grasps.size();
  grasps.erase(std::remove_if(grasps.begin(), grasps.end(),
                              [](const core::Grasp& g) { return !isFiniteGrasp(g); }),
               grasps.end());
  return before - grasps.size();
}

std::string GenerationOutput::summary() const {
  std::ostringstream s;
  s.precision(3);
  s << grasps.size() << " grasps (" << sampled << " sampled";
  if (non_finite > 0) s << ", " << non_finite << " non-finite dropped";
  if (below_threshold > 0) s << ", " << below_threshold << " below threshold";
  if (in_collision > 0) s << ", " << in_collision << " in collision";
  s << ")";
  if (!grasps.empty()) s << ", best " << grasps.front().confidence;
  s << ", seed " << seed << ", " << model_ms << " ms model";
  if (filter_ms > 0) s << " + " << filter_ms << " ms collision filter";
  return s.str();
}

}  // namespace graspldm_ros::generator

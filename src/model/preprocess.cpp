#include "graspldm_ros/model/preprocess.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/model/grasp_ldm.h"

namespace graspldm_ros::model {

std::vector<int> farthestPointSampling(const Eigen::Matrix3Xf& points, int count, int start) {
  const int n = static_cast<int>(points.cols());
  count = std::min(count, n);
  std::vector<int> order;
  if (count <= 0) return order;
  order.reserve(count);
  // Squared distance of every point to the selected set, updated per pick: O(count · n).
  std::vector<float> dist(n, std::numeric_limits<float>::infinity());
  int current = start;
  for (int i = 0; i < count; ++i) {
    order.push_back(current);
    const float cx = points(0, current), cy = points(1, current), cz = points(2, current);
    float best = -1.0f;
    int best_index = current;
    const float* p = points.data();
    for (int j = 0; j < n; ++j) {
      const float dx = p[3 * j] - cx, dy = p[3 * j + 1] - cy, dz = p[3 * j + 2] - cz;
      const float d = std::min(dist[j], dx * dx + dy * dy + dz * dz);
      dist[j] = d;
      if (d > best) {
        best = d;
        best_index = j;
      }
    }
    current = best_index;
  }
  return order;
}

std::vector<std::int64_t> nearestNeighbours(const Eigen::Matrix3Xf& points, int num_queries,
                                            int num_candidates, int k) {
  std::vector<std::int64_t> out(static_cast<std::size_t>(num_queries) * k);
  std::vector<std::pair<float, int>> d(num_candidates);
  const int kk = std::min(k, num_candidates);
  for (int q = 0; q < num_queries; ++q) {
    for (int j = 0; j < num_candidates; ++j) {
      d[j] = {(points.col(j) - points.col(q)).squaredNorm(), j};
    }
    // Ties broken by index so that duplicates (padding) give a deterministic order.
    std::partial_sort(d.begin(), d.begin() + kk, d.end());
    for (int i = 0; i < k; ++i) out[static_cast<std::size_t>(q) * k + i] = d[i % kk].second;
  }
  return out;
}

PreparedCloud prepareCloud(const Eigen::Matrix3Xf& cloud, const ModelConfig& config) {
  const EncoderConfig& enc = config.encoder;
  PreparedCloud out;
  std::vector<int> finite;
  finite.reserve(cloud.cols());
  for (int i = 0; i < cloud.cols(); ++i) {
    if (cloud.col(i).allFinite()) finite.push_back(i);
  }
  out.finite_points = static_cast<int>(finite.size());
  if (out.finite_points < std::max(1, enc.min_points)) {
    throw ModelError("cloud has " + std::to_string(out.finite_points) +
                     " finite points; the model needs at least " + std::to_string(enc.min_points));
  }
  Eigen::Matrix3Xf pts(3, finite.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < finite.size(); ++i) {
    pts.col(i) = cloud.col(finite[i]);
    mean += pts.col(i).cast<double>();
  }
  mean /= static_cast<double>(finite.size());
  // Start at the point farthest from the mean: independent of the input order.
  int start = 0;
  float far = -1.0f;
  const Eigen::Vector3f meanf = mean.cast<float>();
  for (int i = 0; i < pts.cols(); ++i) {
    const float d = (pts.col(i) - meanf).squaredNorm();
    if (d > far) {
      far = d;
      start = i;
    }
  }
  const std::vector<int> order = farthestPointSampling(pts, enc.num_points, start);
  out.points.resize(3, enc.num_points);
  for (int i = 0; i < enc.num_points; ++i) out.points.col(i) = pts.col(order[i % order.size()]);
  // Centre on the mean of the kept points: FPS spreads them evenly over the visible surface,
  // so this mean depends less on the sensor's point density than the raw mean does.
  out.centre = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < order.size(); ++i) out.centre += pts.col(order[i]).cast<double>();
  out.centre /= static_cast<double>(order.size());
  const float inv_scale = static_cast<float>(1.0 / config.position_scale);
  out.points = (out.points.colwise() - out.centre.cast<float>()) * inv_scale;
  out.sa1_groups =
      nearestNeighbours(out.points, enc.sa1_centroids, enc.num_points, enc.sa1_neighbours);
  out.sa2_groups =
      nearestNeighbours(out.points, enc.sa2_centroids, enc.sa1_centroids, enc.sa2_neighbours);
  return out;
}

void rotatePreparedCloudZ(PreparedCloud& cloud, double angle) {
  const Eigen::Matrix3f r =
      Eigen::AngleAxisf(static_cast<float>(angle), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  cloud.points = r * cloud.points;
}

namespace {

void writeVector(const Eigen::Vector3d& tcp, const Eigen::Matrix3d& rotation,
                 const ModelConfig& config, float* out) {
  const Eigen::Vector3d t = tcp / config.position_scale;
  for (int i = 0; i < 3; ++i) out[i] = static_cast<float>(t[i]);
  if (config.rotation == "mrp") {
    const Eigen::Vector3d p = core::mrpFromRotation(rotation) / config.mrp_scale;
    for (int i = 0; i < 3; ++i) out[3 + i] = static_cast<float>(p[i]);
  } else {
    const core::Vector6d r6 = core::rotation6dFromRotation(rotation);
    for (int i = 0; i < 6; ++i) out[3 + i] = static_cast<float>(r6[i]);
  }
}

}  // namespace

void graspToVector(const Eigen::Isometry3d& pose, const Eigen::Vector3d& centre,
                   const ModelConfig& config, float* out) {
  const Eigen::Vector3d tcp = pose * Eigen::Vector3d(0, 0, config.tcp_depth) - centre;
  writeVector(tcp, pose.linear(), config, out);
}

void flippedGraspToVector(const Eigen::Isometry3d& pose, const Eigen::Vector3d& centre,
                          const ModelConfig& config, float* out) {
  const Eigen::Vector3d tcp = pose * Eigen::Vector3d(0, 0, config.tcp_depth) - centre;
  // Rz(π): x and y change sign, the approach z stays.
  Eigen::Matrix3d r = pose.linear();
  r.col(0) = -r.col(0);
  r.col(1) = -r.col(1);
  writeVector(tcp, r, config, out);
}

Eigen::Isometry3d vectorToGrasp(const float* v, const Eigen::Vector3d& centre,
                                const ModelConfig& config) {
  Eigen::Matrix3d rotation;
  if (config.rotation == "mrp") {
    Eigen::Vector3d p(v[3], v[4], v[5]);
    p *= config.mrp_scale;
    rotation = p.allFinite() ? core::rotationFromMrp(p) : Eigen::Matrix3d::Identity();
  } else {
    core::Vector6d r6;
    for (int i = 0; i < 6; ++i) r6[i] = v[3 + i];
    try {
      rotation = core::rotationFrom6d(r6);
    } catch (const core::GraspError&) {
      rotation = Eigen::Matrix3d::Identity();  // degenerate output: still a valid rotation
    }
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation;
  const Eigen::Vector3d tcp = Eigen::Vector3d(v[0], v[1], v[2]) * config.position_scale + centre;
  pose.translation() = tcp - rotation.col(2) * config.tcp_depth;
  return pose;
}

}  // namespace graspldm_ros::model

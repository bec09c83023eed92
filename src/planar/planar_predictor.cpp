#include "graspldm_ros/planar/planar_predictor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "graspldm_ros/planar/planar_dataset.h"
#include "graspldm_ros/planar/planar_network.h"

namespace graspldm_ros::planar {

namespace {

constexpr double kPi = 3.14159265358979323846;

bool validDepth(float d) { return std::isfinite(d) && d > 0.0f; }

/// Least-squares plane depth = a·u + b·v + c through the border pixels, refitted twice without
/// the pixels more than 5 mm off (an object reaching into the border, a dropped reading).
bool fitTablePlane(const cv::Mat& depth, int border, Eigen::Vector3d& plane) {
  std::vector<Eigen::Vector3d> samples;  // (u, v, depth)
  for (int v = 0; v < depth.rows; ++v) {
    const float* row = depth.ptr<float>(v);
    const bool edge_row = v < border || v >= depth.rows - border;
    for (int u = 0; u < depth.cols; ++u) {
      if (!edge_row && u >= border && u < depth.cols - border) {
        u = depth.cols - border - 1;  // skip the interior of the row
        continue;
      }
      if (validDepth(row[u])) samples.emplace_back(u, v, row[u]);
    }
  }
  double tolerance = std::numeric_limits<double>::infinity();
  for (int pass = 0; pass < 3; ++pass) {
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    std::size_t used = 0;
    for (const auto& s : samples) {
      const Eigen::Vector3d a(s.x(), s.y(), 1.0);
      if (pass > 0 && std::abs(a.dot(plane) - s.z()) > tolerance) continue;
      ata += a * a.transpose();
      atb += a * s.z();
      ++used;
    }
    if (used < 3) return false;
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(ata);
    if (ldlt.info() != Eigen::Success) return false;
    plane = ldlt.solve(atb);
    if (!plane.allFinite()) return false;
    tolerance = 0.005;
  }
  return true;
}

}  // namespace

std::vector<PlanarGrasp> rankSuccesses(const std::vector<PlanarGrasp>& successes,
                                       const OracleOptions& options) {
  const double r2 = options.neighbour_radius_px * options.neighbour_radius_px;
  const double angle_tol = options.neighbour_angle_deg * kPi / 180.0;
  std::vector<int> neighbours(successes.size(), 0);
  for (std::size_t i = 0; i < successes.size(); ++i) {
    for (std::size_t j = 0; j < successes.size(); ++j) {
      if (i == j) continue;
      const double dx = successes[i].x - successes[j].x, dy = successes[i].y - successes[j].y;
      if (dx * dx + dy * dy <= r2 &&
          angleDistance(successes[i].angle, successes[j].angle) <= angle_tol)
        ++neighbours[i];
    }
  }
  std::vector<std::size_t> order(successes.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return neighbours[a] > neighbours[b]; });
  std::vector<PlanarGrasp> ranked;
  ranked.reserve(successes.size());
  const double most = order.empty() ? 0.0 : neighbours[order.front()];
  for (const std::size_t i : order) {
    PlanarGrasp g = successes[i];
    g.score = (neighbours[i] + 1.0) / (most + 1.0);
    ranked.push_back(g);
  }
  return ranked;
}

cv::Mat objectPixels(const cv::Mat& depth, const GeometricOptions& options) {
  if (depth.empty() || depth.type() != CV_32F)
    throw std::invalid_argument("objectPixels: expected a CV_32F depth image");
  Eigen::Vector3d plane;
  const int border = std::clamp(options.border_px, 1, std::min(depth.rows, depth.cols) / 2);
  if (!fitTablePlane(depth, border, plane)) return {};
  cv::Mat above(depth.size(), CV_8U, cv::Scalar(0));
  for (int v = 0; v < depth.rows; ++v) {
    const float* row = depth.ptr<float>(v);
    unsigned char* out = above.ptr<unsigned char>(v);
    for (int u = 0; u < depth.cols; ++u) {
      const double table = plane.x() * u + plane.y() * v + plane.z();
      if (validDepth(row[u]) && row[u] < table - options.min_height) out[u] = 255;
    }
  }
  // The largest region: specks of noise and a reading of a neighbouring surface do not pull the
  // PCA box off the object.
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(above, labels, stats, centroids, 8, CV_32S);
  int best = 0, best_area = 0;
  for (int i = 1; i < n; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area > best_area) best = i, best_area = area;
  }
  cv::Mat object(depth.size(), CV_8U, cv::Scalar(0));
  if (best > 0) object.setTo(255, labels == best);
  return object;
}

std::vector<PlanarGrasp> geometricGrasps(const cv::Mat& depth, const GeometricOptions& options) {
  const cv::Mat object = objectPixels(depth, options);
  std::vector<Eigen::Vector2d> pixels;
  if (!object.empty()) {
    for (int v = 0; v < object.rows; ++v) {
      const unsigned char* row = object.ptr<unsigned char>(v);
      for (int u = 0; u < object.cols; ++u)
        if (row[u]) pixels.emplace_back(u, v);
    }
  }
  if (static_cast<int>(pixels.size()) < std::max(options.min_pixels, 3)) return {};
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : pixels) mean += p;
  mean /= static_cast<double>(pixels.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& p : pixels) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Eigen::Vector2d minor = eig.eigenvectors().col(0), major = eig.eigenvectors().col(1);
  // A pixel covers ±0.5 px about its centre, so the extent of a region is (max − min) + 1.
  auto extent = [&](const Eigen::Vector2d& axis, double& lo, double& hi) {
    lo = std::numeric_limits<double>::infinity();
    hi = -lo;
    for (const auto& p : pixels) {
      const double s = (p - mean).dot(axis);
      lo = std::min(lo, s);
      hi = std::max(hi, s);
    }
    lo -= 0.5;
    hi += 0.5;
  };
  double lo0, hi0, lo1, hi1;
  extent(minor, lo0, hi0);
  extent(major, lo1, hi1);
  const Eigen::Vector2d centre = mean + 0.5 * (lo0 + hi0) * minor + 0.5 * (lo1 + hi1) * major;

  std::vector<PlanarGrasp> grasps;
  const int num_angles = std::max(options.num_angles, 1);
  for (int k = 0; k < num_angles; ++k) {
    const double a = kPi * k / num_angles;
    const Eigen::Vector2d axis = std::cos(a) * minor + std::sin(a) * major;
    double lo, hi;
    extent(axis, lo, hi);
    PlanarGrasp g;
    g.x = centre.x();
    g.y = centre.y();
    g.angle = canonicalAngle(std::atan2(axis.y(), axis.x()));
    g.width = (hi - lo) + options.margin_px;
    g.jaw = options.jaw_fraction * g.width;
    if (options.max_width_px > 0.0 && g.width > options.max_width_px) continue;
    grasps.push_back(g);
  }
  std::stable_sort(grasps.begin(), grasps.end(),
                   [](const PlanarGrasp& a, const PlanarGrasp& b) { return a.width < b.width; });
  if (!grasps.empty()) {
    const double widest = grasps.back().width + 1.0;
    for (auto& g : grasps) g.score = 1.0 - g.width / widest;
  }
  return grasps;
}

std::vector<PlanarGrasp> OraclePredictor::predict(const PlanarScene& scene) const {
  return rankSuccesses(scene.successes, options_);
}

std::vector<PlanarGrasp> GeometricPredictor::predict(const PlanarScene& scene) const {
  return geometricGrasps(scene.depth, options_);
}

std::unique_ptr<PlanarPredictor> makePlanarPredictor(const std::string& name) {
  if (name == "oracle") return std::make_unique<OraclePredictor>();
  if (name == "geometric") return std::make_unique<GeometricPredictor>();
  if (isPlanarModelDir(name)) return NetworkPredictor::load(name);
  throw std::invalid_argument("unknown planar predictor '" + name +
                              "' (known: oracle, geometric, or a model folder written by "
                              "train_planar: config.yaml + weights.pt)");
}

}  // namespace graspldm_ros::planar

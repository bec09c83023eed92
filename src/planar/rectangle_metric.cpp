#include "graspldm_ros/planar/rectangle_metric.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace graspldm_ros::planar {

namespace {

struct PixelBox {
  int col0, row0, col1, row1;  // inclusive
};

PixelBox boundingBox(const PlanarGrasp& g) {
  double min_x = 1e300, min_y = 1e300, max_x = -1e300, max_y = -1e300;
  for (const auto& c : corners(g)) {
    min_x = std::min(min_x, c.x());
    min_y = std::min(min_y, c.y());
    max_x = std::max(max_x, c.x());
    max_y = std::max(max_y, c.y());
  }
  return {static_cast<int>(std::floor(min_x)), static_cast<int>(std::floor(min_y)),
          static_cast<int>(std::ceil(max_x)), static_cast<int>(std::ceil(max_y))};
}

bool finiteRectangle(const PlanarGrasp& g) {
  return std::isfinite(g.x) && std::isfinite(g.y) && std::isfinite(g.angle) &&
         std::isfinite(g.width) && std::isfinite(g.jaw) && g.width > 0.0 && g.jaw > 0.0;
}

// The local frame, computed once per rectangle for the pixel loop; from the canonical angle so
// that θ and θ + π cover the same pixels despite the half-open bounds.
struct LocalFrame {
  explicit LocalFrame(const PlanarGrasp& g)
      : x(g.x),
        y(g.y),
        c(std::cos(canonicalAngle(g.angle))),
        s(std::sin(canonicalAngle(g.angle))),
        hw(g.width / 2.0),
        hj(g.jaw / 2.0) {}
  bool contains(int col, int row) const {
    const double dx = col - x, dy = row - y;
    const double u = dx * c + dy * s, v = -dx * s + dy * c;
    return u >= -hw && u < hw && v >= -hj && v < hj;
  }
  double x, y, c, s, hw, hj;
};

}  // namespace

bool containsPixel(const PlanarGrasp& g, int col, int row) {
  return LocalFrame(g).contains(col, row);
}

double rectangleIou(const PlanarGrasp& a, const PlanarGrasp& b) {
  if (!finiteRectangle(a) || !finiteRectangle(b)) return 0.0;
  const PixelBox ba = boundingBox(a), bb = boundingBox(b);
  // Disjoint boxes: no intersection, nothing to count.
  if (ba.col1 < bb.col0 || bb.col1 < ba.col0 || ba.row1 < bb.row0 || bb.row1 < ba.row0) return 0.0;
  const LocalFrame fa(a), fb(b);
  const int col0 = std::min(ba.col0, bb.col0), col1 = std::max(ba.col1, bb.col1);
  const int row0 = std::min(ba.row0, bb.row0), row1 = std::max(ba.row1, bb.row1);
  long inter = 0, uni = 0;
  for (int row = row0; row <= row1; ++row) {
    for (int col = col0; col <= col1; ++col) {
      const bool in_a = fa.contains(col, row), in_b = fb.contains(col, row);
      inter += in_a && in_b;
      uni += in_a || in_b;
    }
  }
  return uni > 0 ? static_cast<double>(inter) / static_cast<double>(uni) : 0.0;
}

double exactRectangleIou(const PlanarGrasp& a, const PlanarGrasp& b) {
  if (!finiteRectangle(a) || !finiteRectangle(b)) return 0.0;
  auto polygon = [](const PlanarGrasp& g) {
    std::vector<cv::Point2f> p;
    for (const auto& c : corners(g))
      p.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()));
    return p;
  };
  std::vector<cv::Point2f> pa = polygon(a), pb = polygon(b), inter;
  const double area_i =
      std::max(0.0, static_cast<double>(cv::intersectConvexConvex(pa, pb, inter)));
  const double area_u = a.width * a.jaw + b.width * b.jaw - area_i;
  return area_u > 0.0 ? area_i / area_u : 0.0;
}

void RectangleMetricConfig::validate() const {
  if (!(max_angle_difference >= 0.0 && max_angle_difference <= 3.14159265358979323846 / 2.0))
    throw std::invalid_argument("rectangle metric: max_angle_difference must be in [0, pi/2] rad");
  if (!(jaw_fraction >= 0.0 && std::isfinite(jaw_fraction)))
    throw std::invalid_argument("rectangle metric: jaw_fraction must be >= 0 (0 keeps the jaw)");
  for (double t : thresholds) {
    if (!(t >= 0.0 && t < 1.0))
      throw std::invalid_argument("rectangle metric: every threshold must be in [0, 1)");
  }
}

PlanarGrasp withTestJaw(const PlanarGrasp& prediction, const RectangleMetricConfig& config) {
  PlanarGrasp g = prediction;
  if (config.jaw_fraction > 0.0) g.jaw = config.jaw_fraction * g.width;
  return g;
}

double bestIou(const PlanarGrasp& prediction, const std::vector<PlanarGrasp>& annotated,
               const RectangleMetricConfig& config) {
  const PlanarGrasp p = withTestJaw(prediction, config);
  double best = 0.0;
  for (const auto& a : annotated) {
    // The reference code rejects a pair only when the difference is above 30°.
    if (angleDistance(p.angle, a.angle) > config.max_angle_difference) continue;
    best = std::max(best, rectangleIou(p, a));
  }
  return best;
}

bool isCorrect(const PlanarGrasp& prediction, const std::vector<PlanarGrasp>& annotated,
               double threshold, const RectangleMetricConfig& config) {
  return bestIou(prediction, annotated, config) > threshold;
}

double topPredictionIou(const std::vector<PlanarGrasp>& predictions,
                        const std::vector<PlanarGrasp>& annotated,
                        const RectangleMetricConfig& config) {
  if (predictions.empty()) return 0.0;
  std::size_t top = 0;
  for (std::size_t i = 1; i < predictions.size(); ++i) {
    if (predictions[i].score > predictions[top].score) top = i;
  }
  return bestIou(predictions[top], annotated, config);
}

double accuracyAt(const std::vector<double>& best_ious, double threshold) {
  if (best_ious.empty()) return 0.0;
  const auto n = std::count_if(best_ious.begin(), best_ious.end(),
                               [threshold](double iou) { return iou > threshold; });
  return static_cast<double>(n) / static_cast<double>(best_ious.size());
}

RectangleAccuracy summariseAccuracy(const std::vector<double>& best_ious,
                                    const std::vector<double>& thresholds) {
  RectangleAccuracy out;
  out.thresholds = thresholds;
  out.images = static_cast<int>(best_ious.size());
  for (double t : thresholds) out.accuracy.push_back(accuracyAt(best_ious, t));
  double sum = 0.0;
  for (double iou : best_ious) sum += iou;
  out.mean_iou = best_ious.empty() ? 0.0 : sum / static_cast<double>(best_ious.size());
  return out;
}

}  // namespace graspldm_ros::planar

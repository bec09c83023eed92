// The rectangle metric of the planar grasp-map literature (Cornell / Jacquard, as the GG-CNN and
// GR-ConvNet evaluation code computes it; docs/planar.md "Metrics"):
//  * a predicted rectangle is correct at threshold t when some annotated rectangle is within 30°
//    of it (angleDistance ≤ 30°) and their IoU is > t;
//  * the IoU is counted in pixels: the pixels whose centre lies in each rectangle, on a canvas
//    covering both (what skimage.draw.polygon does in the reference code);
//  * at test time the prediction's jaw size is half its opening ("half jaw"), configurable;
//  * per image the top prediction's best IoU over the angle-compatible annotations (0 when there
//    is none); over a set of images the accuracy at t = 0.25, 0.30, 0.50, 0.75 and IoU-Avg, the
//    mean of those best IoUs (= the integral of accuracy(t) over t in [0, 1]).
// ROS-free.
#ifndef GRASPLDM_ROS_PLANAR_RECTANGLE_METRIC_H
#define GRASPLDM_ROS_PLANAR_RECTANGLE_METRIC_H

#include <string>
#include <vector>

#include "graspldm_ros/planar/planar_grasp.h"

namespace graspldm_ros::planar {

/// Pixels whose centre lies in the rectangle: local coordinates (u, v) along and across the
/// closing axis in [−width/2, width/2) × [−jaw/2, jaw/2). Half-open, so that an axis-aligned
/// rectangle with integer bounds covers exactly width × jaw pixels and two rectangles sharing an
/// edge share no pixel.
bool containsPixel(const PlanarGrasp& g, int col, int row);

/// IoU of two rectangles counted in pixels (containsPixel) over a canvas covering both; no image
/// bounds (a rectangle partly outside the image counts whole). 0 when the union is empty.
double rectangleIou(const PlanarGrasp& a, const PlanarGrasp& b);

/// Exact IoU of the two rectangles as polygons (cv::intersectConvexConvex); the reference for
/// tests: the metric uses rectangleIou().
double exactRectangleIou(const PlanarGrasp& a, const PlanarGrasp& b);

struct RectangleMetricConfig {
  /// Largest angle difference (modulo π) for a match, rad; 30° in the reference code.
  double max_angle_difference = 30.0 * 3.14159265358979323846 / 180.0;
  /// Jaw size of a prediction at test time, as a fraction of its opening (0.5: "half jaw", the
  /// reference code's choice). 0 keeps the predicted jaw.
  double jaw_fraction = 0.5;
  /// IoU thresholds of the accuracy table.
  std::vector<double> thresholds = {0.25, 0.30, 0.50, 0.75};

  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// The prediction with its test-time jaw (RectangleMetricConfig::jaw_fraction).
PlanarGrasp withTestJaw(const PlanarGrasp& prediction, const RectangleMetricConfig& config);

/// Best IoU of `prediction` (its test-time jaw applied) over the annotated rectangles within the
/// angle tolerance; 0 when none is.
double bestIou(const PlanarGrasp& prediction, const std::vector<PlanarGrasp>& annotated,
               const RectangleMetricConfig& config = {});

/// True when some annotated rectangle is within the angle tolerance with IoU > threshold.
bool isCorrect(const PlanarGrasp& prediction, const std::vector<PlanarGrasp>& annotated,
               double threshold, const RectangleMetricConfig& config = {});

/// bestIou() of the highest-scoring prediction (the first on ties); 0 without predictions.
double topPredictionIou(const std::vector<PlanarGrasp>& predictions,
                        const std::vector<PlanarGrasp>& annotated,
                        const RectangleMetricConfig& config = {});

/// Fraction of images whose best IoU is > threshold; 0 for no images.
double accuracyAt(const std::vector<double>& best_ious, double threshold);

/// The accuracy table over a set of images, from each image's topPredictionIou().
struct RectangleAccuracy {
  std::vector<double> thresholds;
  std::vector<double> accuracy;  ///< per threshold, in [0, 1]
  double mean_iou = 0.0;         ///< IoU-Avg: mean of the per-image best IoU
  int images = 0;
};

RectangleAccuracy summariseAccuracy(const std::vector<double>& best_ious,
                                    const std::vector<double>& thresholds = {0.25, 0.30, 0.50,
                                                                             0.75});

}  // namespace graspldm_ros::planar

#endif  // GRASPLDM_ROS_PLANAR_RECTANGLE_METRIC_H

// Planar grasp predictors: a depth image (and, for the oracle only, the scene's labels) in, ranked
// grasp rectangles out (best first, `score` filled). The learned grasp-map networks implement the
// same interface and read only the depth image; the two predictors here are the references the
// evaluation (planar/planar_evaluation.h) compares them with:
//
//  * oracle: the best annotated success, the one in the middle of the widest success region
//    (most successes around its centre at a similar angle). An upper bound: it reads the labels.
//  * geometric: the project's top-down baseline (clutter::TopDownBaseline) done in the image:
//    object pixels are those above the table plane fitted to the image border (never the mask: a
//    network does not get it), their PCA box gives the centre, and closing axes turned from the
//    minor axis in equal steps give candidates with opening = extent along the axis + margin,
//    narrowest first.
//
// Conventions of the rectangles: planar/planar_grasp.h and docs/planar.md. ROS-free.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "graspldm_ros/planar/planar_grasp.h"

namespace graspldm_ros::planar {

struct PlanarScene;

class PlanarPredictor {
 public:
  virtual ~PlanarPredictor() = default;
  virtual std::string name() const = 0;
  /// Ranked grasps for one scene, best first, each with its score; empty when it finds none.
  /// Must not change the predictor (the evaluation calls it from one thread per predictor).
  virtual std::vector<PlanarGrasp> predict(const PlanarScene& scene) const = 0;
};

struct OracleOptions {
  double neighbour_radius_px = 4.0;   ///< successes whose centres lie this close ...
  double neighbour_angle_deg = 15.0;  ///< ... at an angle this close count as neighbours
};

/// The annotated successes ranked by their number of neighbours (most first; ties keep the
/// labels' order); score = (neighbours + 1) / (most neighbours + 1).
std::vector<PlanarGrasp> rankSuccesses(const std::vector<PlanarGrasp>& successes,
                                       const OracleOptions& options = {});

struct GeometricOptions {
  /// A pixel is the object's when its depth is this much (m) nearer than the table plane.
  double min_height = 0.005;
  /// Width (px) of the image border the table plane is fitted to (the object must not fill it).
  int border_px = 8;
  int num_angles = 12;  ///< closing axes tried (15° steps), narrowest extent first
  /// Opening = extent + margin_px; margin in pixels since the predictor sees only the image.
  double margin_px = 6.0;
  /// Jaw size of a candidate = jaw_fraction × opening (the metric's convention at test time).
  double jaw_fraction = 0.5;
  /// Candidates whose opening exceeds this are dropped (≤ 0: no limit).
  double max_width_px = 0.0;
  int min_pixels = 10;  ///< fewer object pixels: no grasp
};

/// The geometric candidates for a depth image (CV_32F metres; 0 or non-finite = no reading).
/// Score = 1 − opening / (widest candidate's opening + 1), so the ranking order is kept.
std::vector<PlanarGrasp> geometricGrasps(const cv::Mat& depth,
                                         const GeometricOptions& options = {});

/// The pixels geometricGrasps() takes as the object's (CV_8U, 255 = object): the largest
/// connected region above the fitted table plane. Empty image when the plane cannot be fitted.
cv::Mat objectPixels(const cv::Mat& depth, const GeometricOptions& options = {});

class OraclePredictor : public PlanarPredictor {
 public:
  explicit OraclePredictor(OracleOptions options = {}) : options_(options) {}
  std::string name() const override { return "oracle"; }
  std::vector<PlanarGrasp> predict(const PlanarScene& scene) const override;

 private:
  OracleOptions options_;
};

class GeometricPredictor : public PlanarPredictor {
 public:
  explicit GeometricPredictor(GeometricOptions options = {}) : options_(options) {}
  std::string name() const override { return "geometric"; }
  std::vector<PlanarGrasp> predict(const PlanarScene& scene) const override;

 private:
  GeometricOptions options_;
};

/// "oracle" or "geometric" with default options, or a model folder written by train_planar
/// (planar/planar_network.h: NetworkPredictor::load, one thread); throws std::invalid_argument
/// naming the known predictors for any other name (PlanarNetworkError for a damaged folder).
std::unique_ptr<PlanarPredictor> makePlanarPredictor(const std::string& name);

}  // namespace graspldm_ros::planar

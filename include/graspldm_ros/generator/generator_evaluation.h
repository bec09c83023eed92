// Evaluation of the generator against the simulator (docs/generator.md), ROS-free.
//
// For every test object and view the generator samples N grasps from the view's cloud; each is
// re-labelled by the GraspEvaluator (Bullet trial, table included): that label is the ground
// truth. The prediction is "confidence ≥ threshold". This header holds the arithmetic on those
// records (tested without a model) and the report writer; evaluation_runner.cpp produces the
// records (needs the model, the dataset and the evaluator).
//
// Definitions
//   success rate        share of generated grasps that succeed (invalid ones count as failures)
//   top-k success       share of successes among the k most confident grasps of each
//                       (object, view), pooled over all of them
//   accuracy(t)         share of grasps whose prediction (confidence ≥ t) equals the label;
//                       per object, and the mean over objects ("mean accuracy vs threshold")
//   precision / recall  positives = predicted success; precision of an empty set is NaN
//   reliability         10 equal confidence bins on [0, 1] (1.0 goes in the last): mean
//                       confidence, success rate and count per bin; ECE = Σ n_b/N |acc − conf|
//   quality errors      per predicted quality against its analytic value (object_in_gripper
//                       against the label): MAE and Pearson r over the finite pairs
//   coverage            share of the dataset's successful grasps that have a generated grasp
//                       within 2 cm (TCP positions) and 20° (rotation angle; a parallel jaw
//                       turned 180° about its approach axis is the same grasp), all views of
//                       the object pooled, in the mesh frame
#pragma once

#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "graspldm_ros/core/grasp.h"

namespace graspldm_ros::generator {

/// One generated grasp with its ground truth.
struct EvaluatedGrasp {
  std::string sampler;  ///< "ldm" | "vae"
  std::string object;
  int view = 0;
  int rank = 0;       ///< 0 = most confident of its (sampler, object, view)
  core::Grasp grasp;  ///< mesh frame; model confidence and predicted qualities
  bool valid = true;  ///< false: the evaluator rejected the grasp (NaN pose, width)
  bool collision_free = false;
  bool success = false;  ///< the label
  /// Ground-truth counterparts of the predicted qualities, keyed like grasp.qualities
  /// (object_in_gripper = the label as 0/1; NaN where undefined, e.g. no contacts).
  std::map<std::string, double> truth;
};

struct Confusion {
  int tp = 0, fp = 0, tn = 0, fn = 0;
  int total() const { return tp + fp + tn + fn; }
  double accuracy() const;   ///< NaN when empty
  double precision() const;  ///< NaN without predicted positives
  double recall() const;     ///< NaN without actual positives
};

Confusion confusion(const std::vector<EvaluatedGrasp>& records, double threshold);

double successRate(const std::vector<EvaluatedGrasp>& records);  ///< NaN when empty
double topKSuccessRate(const std::vector<EvaluatedGrasp>& records, int k);

/// Accuracy at `threshold` per object (std::map: sorted by name).
std::map<std::string, double> perObjectAccuracy(const std::vector<EvaluatedGrasp>& records,
                                                double threshold);
/// Mean over objects of perObjectAccuracy (NaN without records).
double meanObjectAccuracy(const std::vector<EvaluatedGrasp>& records, double threshold);

struct ThresholdPoint {
  double threshold = 0.0;
  double mean_accuracy = 0.0;  ///< over objects
  double accuracy = 0.0;       ///< pooled over grasps
  double precision = 0.0;
  double recall = 0.0;
};
/// 0.1, 0.2, …, 0.9.
std::vector<double> defaultThresholds();
std::vector<ThresholdPoint> thresholdSweep(const std::vector<EvaluatedGrasp>& records,
                                           const std::vector<double>& thresholds);

struct ReliabilityBin {
  double lower = 0.0, upper = 0.0;
  int count = 0;
  double mean_confidence = 0.0;  ///< NaN for an empty bin
  double success_rate = 0.0;     ///< NaN for an empty bin
};
std::vector<ReliabilityBin> reliabilityBins(const std::vector<EvaluatedGrasp>& records,
                                            int bins = 10);
/// Expected calibration error of the bins (0 without grasps).
double expectedCalibrationError(const std::vector<ReliabilityBin>& bins);

struct ErrorStats {
  int count = 0;         ///< finite pairs used
  double mae = 0.0;      ///< NaN when count == 0
  double pearson = 0.0;  ///< NaN when count < 2 or either side is constant
};
ErrorStats errorStats(const std::vector<double>& predicted, const std::vector<double>& truth);
/// errorStats for each name over the records that carry both values.
std::map<std::string, ErrorStats> qualityErrors(const std::vector<EvaluatedGrasp>& records,
                                                const std::vector<std::string>& names);

/// Rotation angle (rad, [0, π]) between two grasps: the smaller of the angle between their
/// rotations and between a's and b's turned 180° about its approach axis (same jaw placement).
double graspAngle(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);
/// Share of `reference` grasps with some `generated` grasp within max_distance (TCP positions,
/// tcp_depth along +z) and max_angle. NaN when reference is empty.
double coverage(const std::vector<Eigen::Isometry3d>& reference,
                const std::vector<Eigen::Isometry3d>& generated, double tcp_depth,
                double max_distance = 0.02, double max_angle = 20.0 * M_PI / 180.0);

/// Everything the report shows for one sampler.
struct SamplerMetrics {
  std::string sampler;
  int grasps = 0;
  int objects = 0;
  double success_rate = 0.0;
  std::map<int, double> top_k;                    ///< k = 1, 5, 10
  Confusion at_half;                              ///< threshold 0.5
  std::map<std::string, double> object_accuracy;  ///< at 0.5
  std::vector<ThresholdPoint> sweep;
  std::vector<ReliabilityBin> reliability;
  double ece = 0.0;
  std::map<std::string, ErrorStats> quality_errors;
  std::map<std::string, double> object_coverage;  ///< from the runner
  double mean_coverage = 0.0;                     ///< NaN without objects
};

/// Metrics of the records of one sampler (records of other samplers are ignored).
SamplerMetrics computeMetrics(const std::vector<EvaluatedGrasp>& records,
                              const std::string& sampler,
                              const std::vector<std::string>& quality_names,
                              const std::map<std::string, double>& object_coverage);

/// Writes into out_dir (created): grasps.csv (one row per record), per_object.csv,
/// threshold_sweep.csv, reliability.csv, quality_errors.csv, the plots per_object_accuracy.png,
/// accuracy_vs_threshold.png, precision_recall.png, reliability.png, then metrics.json and
/// summary.md (`provenance` lines go at the top of the summary and into metrics.json).
/// Throws std::runtime_error when a file cannot be written.
void writeReport(const std::string& out_dir, const std::vector<EvaluatedGrasp>& records,
                 const std::vector<SamplerMetrics>& metrics,
                 const std::vector<std::string>& quality_names,
                 const std::vector<std::pair<std::string, std::string>>& provenance);

}  // namespace graspldm_ros::generator

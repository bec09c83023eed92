// Arithmetic of the generator evaluation (no model): confusion / accuracy sweeps, top-k,
// reliability bins and ECE, quality errors (MAE, Pearson), grasp angle and coverage.
#include "graspldm_ros/generator/generator_evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace graspldm_ros::generator {
namespace {

EvaluatedGrasp record(const std::string& object, double confidence, bool success, int rank = 0,
                      int view = 0, const std::string& sampler = "ldm") {
  EvaluatedGrasp r;
  r.sampler = sampler;
  r.object = object;
  r.view = view;
  r.rank = rank;
  r.grasp.confidence = confidence;
  r.success = success;
  r.collision_free = true;
  return r;
}

// Object a: 4 grasps, object b: 2 grasps.
std::vector<EvaluatedGrasp> sample() {
  return {record("a", 0.9, true, 0),  record("a", 0.7, false, 1), record("a", 0.4, true, 2),
          record("a", 0.1, false, 3), record("b", 0.8, true, 0),  record("b", 0.6, true, 1)};
}

TEST(Confusion, CountsAndRatesAtAThreshold) {
  const Confusion c = confusion(sample(), 0.5);
  EXPECT_EQ(c.tp, 3);  // 0.9 a, 0.8 b, 0.6 b
  EXPECT_EQ(c.fp, 1);  // 0.7 a
  EXPECT_EQ(c.fn, 1);  // 0.4 a
  EXPECT_EQ(c.tn, 1);  // 0.1 a
  EXPECT_DOUBLE_EQ(c.accuracy(), 4.0 / 6);
  EXPECT_DOUBLE_EQ(c.precision(), 3.0 / 4);
  EXPECT_DOUBLE_EQ(c.recall(), 3.0 / 4);
  // Nothing predicted positive: precision undefined, recall 0.
  const Confusion none = confusion(sample(), 0.95);
  EXPECT_TRUE(std::isnan(none.precision()));
  EXPECT_DOUBLE_EQ(none.recall(), 0.0);
  EXPECT_TRUE(std::isnan(Confusion{}.accuracy()));
}

TEST(Confusion, InvalidGraspsAreFailuresAndNanConfidencePredictsFailure) {
  std::vector<EvaluatedGrasp> r{record("a", 0.9, true), record("a", std::nan(""), true)};
  r[0].valid = false;  // rejected by the evaluator: a failure whatever success says
  const Confusion c = confusion(r, 0.5);
  EXPECT_EQ(c.fp, 1);
  EXPECT_EQ(c.fn, 1);
  EXPECT_DOUBLE_EQ(successRate(r), 0.5);
}

TEST(Rates, SuccessAndTopK) {
  const auto r = sample();
  EXPECT_DOUBLE_EQ(successRate(r), 4.0 / 6);
  EXPECT_DOUBLE_EQ(topKSuccessRate(r, 1), 1.0);       // a#0 and b#0 succeed
  EXPECT_DOUBLE_EQ(topKSuccessRate(r, 2), 3.0 / 4);   // a#1 fails
  EXPECT_DOUBLE_EQ(topKSuccessRate(r, 10), 4.0 / 6);  // k beyond the set: all of them
  EXPECT_TRUE(std::isnan(successRate({})));
}

TEST(Accuracy, PerObjectMeanAndSweep) {
  const auto r = sample();
  const auto per_object = perObjectAccuracy(r, 0.5);
  ASSERT_EQ(per_object.size(), 2u);
  EXPECT_DOUBLE_EQ(per_object.at("a"), 0.5);  // 0.9 ✓, 0.7 ✗, 0.4 ✗, 0.1 ✓
  EXPECT_DOUBLE_EQ(per_object.at("b"), 1.0);
  EXPECT_DOUBLE_EQ(meanObjectAccuracy(r, 0.5), 0.75);  // not the pooled 4/6

  const auto thresholds = defaultThresholds();
  ASSERT_EQ(thresholds.size(), 9u);
  EXPECT_DOUBLE_EQ(thresholds.front(), 0.1);
  EXPECT_DOUBLE_EQ(thresholds.back(), 0.9);
  const auto sweep = thresholdSweep(r, thresholds);
  ASSERT_EQ(sweep.size(), 9u);
  EXPECT_DOUBLE_EQ(sweep[4].threshold, 0.5);
  EXPECT_DOUBLE_EQ(sweep[4].mean_accuracy, 0.75);
  EXPECT_DOUBLE_EQ(sweep[4].accuracy, 4.0 / 6);
  // At 0.1 everything is predicted positive: a = 2/4, b = 2/2; recall 1.
  EXPECT_DOUBLE_EQ(sweep[0].mean_accuracy, 0.75);
  EXPECT_DOUBLE_EQ(sweep[0].recall, 1.0);
  EXPECT_DOUBLE_EQ(sweep[0].precision, 4.0 / 6);
  // At 0.9 only a#0: a = 3/4 (0.9 ✓, 0.7 ✓, 0.4 ✗, 0.1 ✓), b = 0.
  EXPECT_DOUBLE_EQ(sweep[8].mean_accuracy, (0.75 + 0.0) / 2);
}

TEST(Reliability, TenBinsWithEdgesAndEce) {
  std::vector<EvaluatedGrasp> r{record("a", 0.05, false), record("a", 0.95, true),
                                record("a", 1.0, true), record("a", 0.95, false),
                                record("a", 0.1, true)};
  const auto bins = reliabilityBins(r, 10);
  ASSERT_EQ(bins.size(), 10u);
  EXPECT_EQ(bins[0].count, 1);
  EXPECT_EQ(bins[1].count, 1);  // 0.1 goes into [0.1, 0.2)
  EXPECT_EQ(bins[9].count, 3);  // 1.0 goes into the last bin
  EXPECT_NEAR(bins[9].mean_confidence, (0.95 + 1.0 + 0.95) / 3, 1e-12);
  EXPECT_NEAR(bins[9].success_rate, 2.0 / 3, 1e-12);
  EXPECT_TRUE(std::isnan(bins[5].mean_confidence));
  EXPECT_EQ(bins[5].count, 0);
  EXPECT_DOUBLE_EQ(bins[3].lower, 0.3);
  EXPECT_DOUBLE_EQ(bins[3].upper, 0.4);
  const double ece = (1 * 0.05 + 1 * 0.9 + 3 * std::abs(2.0 / 3 - (2.9 / 3))) / 5;
  EXPECT_NEAR(expectedCalibrationError(bins), ece, 1e-12);
  EXPECT_DOUBLE_EQ(expectedCalibrationError(reliabilityBins({}, 10)), 0.0);
}

TEST(QualityErrors, MaeAndPearsonOverFinitePairs) {
  const ErrorStats s = errorStats({1, 2, 3, 4, NAN}, {2, 4, 6, 8, 1});
  EXPECT_EQ(s.count, 4);
  EXPECT_DOUBLE_EQ(s.mae, (1 + 2 + 3 + 4) / 4.0);
  EXPECT_NEAR(s.pearson, 1.0, 1e-12);
  EXPECT_NEAR(errorStats({1, 2, 3}, {3, 2, 1}).pearson, -1.0, 1e-12);
  EXPECT_TRUE(std::isnan(errorStats({1, 1, 1}, {1, 2, 3}).pearson));  // constant prediction
  EXPECT_TRUE(std::isnan(errorStats({}, {}).mae));

  auto r = sample();
  for (std::size_t i = 0; i < r.size(); ++i) {
    r[i].grasp.qualities["epsilon"] = 0.1 * i;
    r[i].truth["epsilon"] = 0.1 * i + 0.05;
  }
  r[2].valid = false;  // left out
  const auto errors = qualityErrors(r, {"epsilon", "volume"});
  EXPECT_EQ(errors.at("epsilon").count, 5);
  EXPECT_NEAR(errors.at("epsilon").mae, 0.05, 1e-12);
  EXPECT_NEAR(errors.at("epsilon").pearson, 1.0, 1e-12);
  EXPECT_EQ(errors.at("volume").count, 0);
}

Eigen::Isometry3d pose(const Eigen::Vector3d& t, double angle_z = 0.0, double angle_x = 0.0) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = (Eigen::AngleAxisd(angle_z, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(angle_x, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  p.translation() = t;
  return p;
}

TEST(Coverage, AngleUsesTheJawSymmetry) {
  const double deg = M_PI / 180;
  EXPECT_NEAR(graspAngle(pose({0, 0, 0}), pose({0, 0, 0}, 10 * deg)), 10 * deg, 1e-9);
  // Turned 180° about the approach axis is the same grasp; 170° is 10° away.
  EXPECT_NEAR(graspAngle(pose({0, 0, 0}), pose({0, 0, 0}, M_PI)), 0.0, 1e-6);
  EXPECT_NEAR(graspAngle(pose({0, 0, 0}), pose({0, 0, 0}, 170 * deg)), 10 * deg, 1e-6);
  // A tilted approach axis cannot be undone by the symmetry.
  EXPECT_NEAR(graspAngle(pose({0, 0, 0}), pose({0, 0, 0}, 0, 30 * deg)), 30 * deg, 1e-9);
}

TEST(Coverage, ShareOfReferenceGraspsNearAGeneratedOne) {
  const double deg = M_PI / 180, tcp = 0.1;
  const std::vector<Eigen::Isometry3d> reference{pose({0, 0, 0}), pose({0.1, 0, 0}),
                                                 pose({0.2, 0, 0}), pose({0.3, 0, 0})};
  const std::vector<Eigen::Isometry3d> generated{
      pose({0.015, 0, 0}, 0, 0),       // covers #0 (1.5 cm)
      pose({0.1, 0, 0}, 0, 25 * deg),  // near #1 but 25° off: no
      pose({0.2, 0.0, 0}, M_PI),       // #2 by symmetry
  };
  EXPECT_DOUBLE_EQ(coverage(reference, generated, tcp), 0.5);
  // TCP distance, not base distance: a rotation about x at the base moves the TCP.
  const std::vector<Eigen::Isometry3d> tilted{pose({0.3, 0, 0}, 0, 15 * deg)};
  // TCP moves by 2 · 0.1 · sin(7.5°) ≈ 2.6 cm > 2 cm.
  EXPECT_DOUBLE_EQ(coverage({pose({0.3, 0, 0})}, tilted, tcp), 0.0);
  EXPECT_DOUBLE_EQ(coverage({pose({0.3, 0, 0})}, tilted, 0.0), 1.0);
  EXPECT_TRUE(std::isnan(coverage({}, generated, tcp)));
  EXPECT_DOUBLE_EQ(coverage(reference, {}, tcp), 0.0);
}

TEST(Metrics, PerSamplerAggregation) {
  auto r = sample();
  auto vae = sample();
  for (auto& x : vae) {
    x.sampler = "vae";
    x.success = false;
  }
  r.insert(r.end(), vae.begin(), vae.end());
  const SamplerMetrics ldm = computeMetrics(r, "ldm", {"epsilon"}, {{"a", 0.5}, {"b", NAN}});
  EXPECT_EQ(ldm.grasps, 6);
  EXPECT_EQ(ldm.objects, 2);
  EXPECT_DOUBLE_EQ(ldm.success_rate, 4.0 / 6);
  EXPECT_DOUBLE_EQ(ldm.top_k.at(1), 1.0);
  EXPECT_DOUBLE_EQ(ldm.object_accuracy.at("a"), 0.5);
  EXPECT_EQ(ldm.sweep.size(), 9u);
  EXPECT_EQ(ldm.reliability.size(), 10u);
  EXPECT_DOUBLE_EQ(ldm.mean_coverage, 0.5);  // NaN coverage is left out of the mean
  const SamplerMetrics v = computeMetrics(r, "vae", {"epsilon"}, {});
  EXPECT_DOUBLE_EQ(v.success_rate, 0.0);
  EXPECT_TRUE(std::isnan(v.mean_coverage));
}

}  // namespace
}  // namespace graspldm_ros::generator

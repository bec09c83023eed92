// writeReport(): every table, plot, metrics.json and summary.md is written and consistent with
// the records (hand-made records of two samplers; no model).
#include "graspldm_ros/generator/generator_evaluation.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "../support/temp_dir.h"
#include "graspldm_ros/report/csv.h"

namespace graspldm_ros::generator {
namespace {

std::vector<EvaluatedGrasp> records() {
  std::vector<EvaluatedGrasp> out;
  for (const std::string sampler : {"ldm", "vae"}) {
    for (const std::string object : {"box_000", "mug_001"}) {
      for (int i = 0; i < 10; ++i) {
        EvaluatedGrasp r;
        r.sampler = sampler;
        r.object = object;
        r.rank = i;
        r.grasp.confidence = (19 - i) / 20.0;  // 0.95 … 0.5: bins 0–4 stay empty
        r.grasp.width = 0.04;
        r.grasp.pose.translation() = Eigen::Vector3d(0.01 * i, 0, 0.1);
        r.grasp.qualities = {{"object_in_gripper", r.grasp.confidence}, {"epsilon", 0.01 * i}};
        r.success = sampler == "ldm" ? i < 6 : i % 3 == 0;
        r.collision_free = true;
        r.truth = {{"object_in_gripper", r.success ? 1.0 : 0.0}, {"epsilon", 0.012 * i}};
        out.push_back(r);
      }
    }
  }
  return out;
}

TEST(GeneratorReport, WritesTablesPlotsJsonAndSummary) {
  test_support::TempDir dir("generator_report");
  const auto r = records();
  const std::vector<std::string> names{"object_in_gripper", "epsilon"};
  const std::vector<SamplerMetrics> metrics{
      computeMetrics(r, "ldm", names, {{"box_000", 0.4}, {"mug_001", 0.2}}),
      computeMetrics(r, "vae", names, {{"box_000", 0.1}, {"mug_001", 0.0}})};
  const std::string out = (dir.path() / "report").string();
  writeReport(out, r, metrics, names, {{"model", "models/panda"}, {"split", "test"}});

  for (const char* f :
       {"grasps.csv", "per_object.csv", "threshold_sweep.csv", "reliability.csv",
        "quality_errors.csv", "per_object_accuracy.png", "accuracy_vs_threshold.png",
        "precision_recall.png", "reliability.png", "metrics.json", "summary.md"}) {
    const auto path = std::filesystem::path(out) / f;
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    EXPECT_GT(std::filesystem::file_size(path), 0u) << path;
  }

  const report::CsvTable grasps = report::readCsv(out + "/grasps.csv");
  EXPECT_EQ(grasps.rows.size(), r.size());
  EXPECT_NO_THROW(grasps.column("pred_epsilon"));
  EXPECT_NO_THROW(grasps.column("true_epsilon"));
  EXPECT_EQ(report::readCsv(out + "/threshold_sweep.csv").rows.size(), 18u);
  EXPECT_EQ(report::readCsv(out + "/reliability.csv").rows.size(), 20u);
  EXPECT_EQ(report::readCsv(out + "/per_object.csv").rows.size(), 4u);

  std::ifstream in(out + "/metrics.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j.at("provenance").at("model"), "models/panda");
  const auto& ldm = j.at("samplers").at("ldm");
  EXPECT_EQ(ldm.at("grasps"), 20);
  EXPECT_DOUBLE_EQ(ldm.at("success_rate").get<double>(), 0.6);
  EXPECT_DOUBLE_EQ(ldm.at("top_1_success_rate").get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(ldm.at("mean_coverage").get<double>(), 0.3);
  EXPECT_EQ(ldm.at("threshold_sweep").size(), 9u);
  EXPECT_EQ(ldm.at("reliability").size(), 10u);
  // Empty reliability bins have no mean: null in JSON, never NaN (which JSON cannot hold).
  const auto& bins = j.at("samplers").at("vae").at("reliability");
  EXPECT_EQ(bins.at(0).at("count"), 0);
  EXPECT_TRUE(bins.at(0).at("mean_confidence").is_null());
  int binned = 0;
  for (const auto& bin : bins) binned += bin.at("count").get<int>();
  EXPECT_EQ(binned, 20);
  EXPECT_NEAR(ldm.at("quality_errors").at("epsilon").at("pearson").get<double>(), 1.0, 1e-9);

  std::ifstream summary_file(out + "/summary.md");
  std::stringstream summary;
  summary << summary_file.rdbuf();
  EXPECT_NE(summary.str().find("| metric | ldm | vae |"), std::string::npos) << summary.str();
  EXPECT_NE(summary.str().find("top-10 success"), std::string::npos);
  EXPECT_NE(summary.str().find("60.0 %"), std::string::npos);
}

}  // namespace
}  // namespace graspldm_ros::generator

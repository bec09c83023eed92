// clutter::PickPlanner on real scenes: a simulated packed / pile scene rendered from the
// benchmark's side view and segmented by the perception, grasps from the geometric baseline.
// Target order, retry order after a failure, the grasp memory, the screen's pass order, the
// seeds given to the source, and the attempt records both callers write.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "../support/observed_pick_scene.h"
#include "../support/temp_dir.h"
#include "graspldm_ros/clutter/declutter_results.h"
#include "graspldm_ros/clutter/declutter_runner.h"
#include "graspldm_ros/clutter/pick_planner.h"
#include "graspldm_ros/report/csv.h"

namespace graspldm_ros::clutter {
namespace {

/// A scene as the benchmark sees it: rendered, back-projected, segmented (no noise).
PickScene observe(const std::string& type, std::uint32_t seed, int objects) {
  return test_support::observePickScene(type, seed, objects);
}

/// The baseline, recording what it was asked.
class RecordingSource : public GraspSource {
 public:
  explicit RecordingSource(TopDownBaselineOptions o = {}) : baseline_(o) {}
  std::string name() const override { return "recording baseline"; }
  std::vector<core::Grasp> propose(const GraspQuery& q) override {
    targets.push_back(static_cast<std::size_t>(&q.target - q.scene.targets.data()));
    seeds.push_back(q.seed);
    return baseline_.propose(q);
  }
  std::vector<std::size_t> targets;
  std::vector<std::uint64_t> seeds;

 private:
  TopDownBaseline baseline_;
};

core::GripperModel panda() { return core::GripperModel::load("panda", GRASPLDM_URDF_DIR); }

Eigen::Vector3d tcp(const core::GripperModel& g, const core::Grasp& grasp) {
  return grasp.pose * Eigen::Vector3d(0.0, 0.0, g.tcpDepth());
}

TEST(PickPlanner, TargetsHighestFirstAndTheSourceAskedInThatOrderWithConsecutiveSeeds) {
  const PickScene scene = observe("pile", 3, 5);
  ASSERT_GE(scene.targets.size(), 2u);
  PickPlanner planner(panda(), PickPlannerParams{});
  const std::vector<std::size_t> order = planner.targetOrder(scene);
  ASSERT_EQ(order.size(), scene.targets.size());
  for (std::size_t k = 1; k < order.size(); ++k) {
    EXPECT_GE(scene.targets[order[k - 1]].top, scene.targets[order[k]].top) << k;
  }
  RecordingSource source;
  const PlannedPick pick = planner.plan(scene, source, 500);
  ASSERT_TRUE(pick.found);
  ASSERT_FALSE(source.targets.empty());
  EXPECT_EQ(pick.proposal_calls, static_cast<int>(source.targets.size()));
  for (std::size_t k = 0; k < source.targets.size(); ++k) {
    EXPECT_EQ(source.targets[k], order[k]);  // asked lazily, in the order
    EXPECT_EQ(source.seeds[k], 500u + k);
  }
  // Height selection: the first target asked that has a passing grasp is the one aimed at.
  EXPECT_EQ(pick.target, source.targets.back());
  EXPECT_EQ(pick.pass, ScreenPass::kStrict);
  EXPECT_EQ(pick.label, "cluster_" + std::to_string(scene.targets[pick.target].id));
  EXPECT_GT(pick.candidates, 0);
}

TEST(PickPlanner, AFailedGraspIsNotProposedAgainAndItsTargetIsTriedLast) {
  const PickScene scene = observe("packed", 1, 5);
  ASSERT_GE(scene.targets.size(), 2u);
  const core::GripperModel gripper = panda();
  PickPlanner planner(gripper, PickPlannerParams{});
  RecordingSource source;
  const PlannedPick first = planner.plan(scene, source, 0);
  ASSERT_TRUE(first.found);
  // A success is not remembered: the same plan again.
  planner.recordOutcome(first.grasp, true);
  EXPECT_EQ(planner.numFailures(), 0u);
  const PlannedPick same = planner.plan(scene, source, 0);
  ASSERT_TRUE(same.found);
  EXPECT_TRUE(same.grasp.pose.isApprox(first.grasp.pose));

  planner.recordOutcome(first.grasp, false);
  EXPECT_EQ(planner.numFailures(), 1u);
  const std::vector<std::size_t> order = planner.targetOrder(scene);
  EXPECT_EQ(order.back(), first.target);  // the object with the failed grasp goes last
  const PlannedPick retry = planner.plan(scene, source, 0);
  ASSERT_TRUE(retry.found);
  const PickPlannerParams& p = planner.params();
  const bool near =
      (tcp(gripper, retry.grasp) - tcp(gripper, first.grasp)).norm() <= p.failed_grasp_radius &&
      retry.grasp.pose.linear().col(2).dot(first.grasp.pose.linear().col(2)) >=
          std::cos(p.failed_grasp_angle_deg * M_PI / 180.0);
  EXPECT_FALSE(near) << "the failed grasp came back";
  EXPECT_NE(retry.target, first.target);

  // A new round forgets.
  planner.startRound();
  EXPECT_EQ(planner.numFailures(), 0u);
  const PlannedPick again = planner.plan(scene, source, 0);
  ASSERT_TRUE(again.found);
  EXPECT_TRUE(again.grasp.pose.isApprox(first.grasp.pose));
  EXPECT_EQ(again.target, first.target);
}

TEST(PickPlanner, GraspsTooHighForThePadTestComeFromTheRelaxedPassAfterTheOthers) {
  const PickScene scene = observe("packed", 2, 4);
  ASSERT_FALSE(scene.targets.empty());
  // TCP at the target's very top: no pad dips min_pad_depth below it, so the strict pass and
  // the pass without the shadow fail on every target; the relaxed pass (no pad test) takes one.
  TopDownBaselineOptions high;
  high.grasp_depth = -0.02;
  RecordingSource source(high);
  PickPlannerParams params;
  params.min_pad_depth = 0.05;
  // Pads above the top hold no target point: the pad-contact test (off by default) works in
  // every pass and would refuse these grasps in the relaxed one too; this test is the passes'.
  params.min_closing_points = 0;
  params.min_contact_depth = 0.0;
  PickPlanner planner(panda(), params);
  const PlannedPick pick = planner.plan(scene, source, 0);
  ASSERT_TRUE(pick.found);
  EXPECT_EQ(pick.pass, ScreenPass::kRelaxed);
  EXPECT_NE(pick.label.find(" relaxed"), std::string::npos) << pick.label;
  // Every target was asked once (the passes reuse the proposals).
  EXPECT_EQ(source.targets.size(), scene.targets.size());
  // Without the relaxed fallback's trigger (no strict checks) the same grasps pass at once.
  params.shadow_depth = 0.0;
  params.min_pad_depth = 0.0;
  PickPlanner plain(panda(), params);
  const PlannedPick direct = plain.plan(scene, source, 0);
  ASSERT_TRUE(direct.found);
  EXPECT_EQ(direct.pass, ScreenPass::kStrict);
}

TEST(PickPlanner, UnscreenedTakesTheSourcesFirstGraspOfTheHighestTargetThatHasOne) {
  const PickScene scene = observe("pile", 4, 5);
  ASSERT_FALSE(scene.targets.empty());
  PickPlannerParams params;
  params.screen = false;
  const core::GripperModel gripper = panda();
  PickPlanner planner(gripper, params);
  RecordingSource source;
  const PlannedPick pick = planner.plan(scene, source, 9);
  ASSERT_TRUE(pick.found);
  // The first target in order for which the baseline has a grasp (one too wide has none).
  TopDownBaseline baseline;
  std::vector<core::Grasp> expected;
  std::size_t first = scene.targets.size();
  for (std::size_t t : planner.targetOrder(scene)) {
    expected = baseline.propose(GraspQuery{scene.targets[t], scene, gripper, 9});
    if (!expected.empty()) {
      first = t;
      break;
    }
  }
  ASSERT_LT(first, scene.targets.size());
  EXPECT_EQ(pick.target, first);
  EXPECT_EQ(source.targets.back(), first);
  EXPECT_TRUE(pick.grasp.pose.isApprox(expected.front().pose));
  // No memory without the screen.
  planner.recordOutcome(pick.grasp, false);
  EXPECT_EQ(planner.numFailures(), 0u);
}

TEST(PickPlannerParams, OneSchemaStrictAndTheShippedFileHoldsTheDefaults) {
  const std::string file = std::string(GRASPLDM_URDF_DIR) + "/../config/tools/pick_planner.yaml";
  const PickPlannerParams shipped = PickPlannerParams::fromYaml(file);
  const PickPlannerParams defaults;
  EXPECT_EQ(shipped.screen, defaults.screen);
  EXPECT_EQ(shipped.target_selection, defaults.target_selection);
  EXPECT_DOUBLE_EQ(shipped.collision_point_radius, defaults.collision_point_radius);
  EXPECT_DOUBLE_EQ(shipped.shadow_depth, defaults.shadow_depth);
  EXPECT_DOUBLE_EQ(shipped.approach_push, defaults.approach_push);
  EXPECT_DOUBLE_EQ(shipped.approach_push_step, defaults.approach_push_step);
  EXPECT_DOUBLE_EQ(shipped.min_pad_depth, defaults.min_pad_depth);
  EXPECT_DOUBLE_EQ(shipped.failed_grasp_radius, defaults.failed_grasp_radius);
  EXPECT_DOUBLE_EQ(shipped.failed_grasp_angle_deg, defaults.failed_grasp_angle_deg);
  EXPECT_DOUBLE_EQ(shipped.failed_target_distance, defaults.failed_target_distance);
  EXPECT_EQ(shipped.pass_without_shadow, defaults.pass_without_shadow);
  EXPECT_DOUBLE_EQ(shipped.top_down_first_deg, defaults.top_down_first_deg);
  EXPECT_EQ(shipped.top_down_first_scope, defaults.top_down_first_scope);
  EXPECT_EQ(shipped.fill_below_target, defaults.fill_below_target);
  EXPECT_DOUBLE_EQ(shipped.target_shadow_depth, defaults.target_shadow_depth);
  EXPECT_EQ(shipped.min_closing_points, defaults.min_closing_points);
  EXPECT_EQ(shipped.split_min_points, defaults.split_min_points);
  EXPECT_DOUBLE_EQ(shipped.min_contact_depth, defaults.min_contact_depth);
  EXPECT_EQ(PickPlannerParams::keys().size(), 18u);

  test_support::TempDir dir("pick_planner_yaml");
  const auto error = [&](const std::string& yaml) -> std::string {
    std::ofstream(dir.file("p.yaml")) << yaml;
    try {
      PickPlannerParams::fromYaml(dir.file("p.yaml"));
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_EQ(error("shadow_dept: 0.03\n"),
            "pick planner config " + dir.file("p.yaml") +
                ":1: unknown key 'shadow_dept' (did you mean 'shadow_depth'?)");
  EXPECT_NE(error("target_selection: nearest\n")
                .find("target_selection must be 'height' or 'confidence'"),
            std::string::npos);
  EXPECT_NE(error("top_down_first_scope: everywhere\n")
                .find("top_down_first_scope must be 'scene' or 'target'"),
            std::string::npos);
  EXPECT_NE(error("top_down_first_deg: 200\n").find("top_down_first_deg must be in [0, 180]"),
            std::string::npos);
  EXPECT_EQ(error("approach_push: 0.02\n"), "(no error)");
}

TEST(AttemptCsv, TheBenchmarkAndTheNodeWriteTheSameRows) {
  test_support::TempDir dir("attempt_csv");
  AttemptRecord a;
  a.index = 2;
  a.success = true;
  a.reason = "grasped object_3";
  a.object_name = "object_3";
  a.target = "cluster_1 relaxed";
  a.confidence = 0.5;
  a.num_candidates = 12;
  a.approach_z = -0.5;
  a.width = 0.04;
  a.approach_travel = 0.03;
  a.closed_opening = 0.035;
  a.closed_on = "object_3";
  a.approach_shift = 0.002;
  a.pad_points = 41;
  a.pad_depth = 0.012;
  const RoundKey key{"ldm", "packed", "world", 4, 1};
  {
    AttemptCsv csv(dir.file("node.csv"), true);
    csv.write(key, a);
  }
  {
    AttemptCsv csv(dir.file("node.csv"), true);  // appends to its own file
    csv.write(key, a);
  }
  const report::CsvTable t = report::readCsv(dir.file("node.csv"));
  EXPECT_EQ(t.header, attemptCsvHeader());
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0], attemptCsvRow(key, a));
  EXPECT_EQ(t.rows[0][t.column("target")], "cluster_1 relaxed");
  EXPECT_EQ(t.rows[0][t.column("attempt")], "2");
  // The benchmark's attempts.csv has the same columns.
  RoundRecord r;
  r.key = key;
  r.objects_placed = 1;
  r.attempts = {a};
  {
    DeclutterResults results(dir.file("bench"), false);
    results.append(r);
  }
  const report::CsvTable b = report::readCsv(dir.file("bench") + "/attempts.csv");
  EXPECT_EQ(b.header, attemptCsvHeader());
  ASSERT_EQ(b.rows.size(), 1u);
  EXPECT_EQ(b.rows[0], t.rows[0]);
  EXPECT_EQ(b.rows[0][b.column("approach_z")], "-0.5");
  // Resuming reads the round back, the new columns included.
  DeclutterResults resumed(dir.file("bench"), true);
  ASSERT_EQ(resumed.rounds().size(), 1u);
  ASSERT_EQ(resumed.rounds()[0].attempts.size(), 1u);
  EXPECT_DOUBLE_EQ(resumed.rounds()[0].attempts[0].width, 0.04);
  EXPECT_DOUBLE_EQ(resumed.rounds()[0].attempts[0].approach_travel, 0.03);
  const AttemptRecord& back = resumed.rounds()[0].attempts[0];
  EXPECT_DOUBLE_EQ(back.closed_opening, 0.035);
  EXPECT_EQ(back.closed_on, "object_3");
  EXPECT_DOUBLE_EQ(back.approach_shift, 0.002);
  EXPECT_EQ(back.pad_points, 41);
  EXPECT_DOUBLE_EQ(back.pad_depth, 0.012);
}

}  // namespace
}  // namespace graspldm_ros::clutter

// Declutter bookkeeping: the round-end rules (VGN: empty scene, two failures in a row, no grasp
// found, plus an attempt limit), GSR / DR pooled per seed as VGN computes them, mean ± std over
// seeds, and the IGD Table 1 layout with the drop against dex noise.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "graspldm_ros/clutter/declutter_metrics.h"

namespace graspldm_ros::clutter {
namespace {

AttemptRecord attempt(bool success) {
  AttemptRecord a;
  a.success = success;
  a.reason = success ? "grasped object_1" : "fingers closed on air";
  return a;
}

RoundKey key(const std::string& method, const std::string& scene, const std::string& noise,
             std::uint32_t seed, int round) {
  return {method, scene, noise, seed, round};
}

/// A finished round with the given outcomes.
RoundRecord round(const RoundKey& k, int placed, const std::vector<bool>& outcomes) {
  RoundRecord r;
  r.key = k;
  r.objects_placed = placed;
  for (bool s : outcomes) r.attempts.push_back(attempt(s));
  r.end = RoundEnd::kConsecutiveFailures;
  return r;
}

TEST(RoundState, EndsAfterTwoConsecutiveFailures) {
  RoundState s(key("m", "packed", "dex", 0, 0), 5);
  s.observeObjects(5);
  s.recordAttempt(attempt(false), 5);
  EXPECT_FALSE(s.done());
  s.recordAttempt(attempt(true), 4);  // a success resets the count
  EXPECT_EQ(s.consecutiveFailures(), 0);
  s.recordAttempt(attempt(false), 4);
  EXPECT_FALSE(s.done());
  s.recordAttempt(attempt(false), 4);
  EXPECT_TRUE(s.done());
  EXPECT_EQ(s.end(), RoundEnd::kConsecutiveFailures);
  EXPECT_EQ(s.record().numAttempts(), 4);
  EXPECT_EQ(s.record().successes(), 1);
  EXPECT_EQ(s.record().attempts[3].index, 3);
  EXPECT_THROW(s.recordAttempt(attempt(true)), std::logic_error);
  EXPECT_THROW(s.observeObjects(3), std::logic_error);
}

TEST(RoundState, ClearedWhenTheLastObjectIsTaken) {
  RoundState s(key("m", "pile", "dex", 0, 0), 2);
  s.recordAttempt(attempt(true), 1);
  s.recordAttempt(attempt(false), 1);
  s.recordAttempt(attempt(true), 0);
  EXPECT_EQ(s.end(), RoundEnd::kCleared);
  EXPECT_EQ(s.record().objects_left, 0);
}

TEST(RoundState, ClearedWhenObjectsFellOutOfTheWorkspace) {
  RoundState s(key("m", "pile", "dex", 0, 0), 3);
  s.recordAttempt(attempt(true), 2);
  s.observeObjects(0);  // the other two were pushed out and removed
  EXPECT_EQ(s.end(), RoundEnd::kCleared);
  EXPECT_EQ(s.record().successes(), 1);
}

TEST(RoundState, NoGraspFoundAndEmptyScenes) {
  RoundState s(key("m", "packed", "dex", 0, 0), 5);
  s.observeObjects(5);
  s.recordNoGrasp();
  EXPECT_EQ(s.end(), RoundEnd::kNoGraspFound);
  EXPECT_EQ(s.record().numAttempts(), 0);
  RoundState empty(key("m", "packed", "dex", 0, 1), 0);
  EXPECT_TRUE(empty.done());
  EXPECT_EQ(empty.end(), RoundEnd::kCleared);
}

TEST(RoundState, AttemptLimit) {
  RoundRules rules;
  rules.max_attempts = 3;
  RoundState s(key("m", "packed", "dex", 0, 0), 5, rules);
  s.recordAttempt(attempt(true), 4);
  s.recordAttempt(attempt(false), 4);
  s.recordAttempt(attempt(true), 3);
  EXPECT_EQ(s.end(), RoundEnd::kAttemptLimit);
  // Default limit: 3 × objects placed.
  EXPECT_EQ(RoundState(key("m", "packed", "dex", 0, 0), 5).maxAttempts(), 15);
  RoundRules bad;
  bad.max_consecutive_failures = 0;
  EXPECT_THROW(RoundState(key("m", "packed", "dex", 0, 0), 5, bad), std::invalid_argument);
}

TEST(RoundEndNames, RoundTrip) {
  for (RoundEnd e : {RoundEnd::kRunning, RoundEnd::kCleared, RoundEnd::kConsecutiveFailures,
                     RoundEnd::kNoGraspFound, RoundEnd::kAttemptLimit}) {
    EXPECT_EQ(parseRoundEnd(toString(e)), e);
  }
  EXPECT_THROW(parseRoundEnd("finished"), std::invalid_argument);
}

TEST(DeclutterMetrics, GsrAndDrArePooledOverTheRoundsOfASeed) {
  // Seed 0: round 0 = 3 of 4 grasps on 5 objects, round 1 = 1 of 3 on 4 objects.
  // Pooled: GSR 4 / 7, DR 4 / 9 (averaging per round would give 45.8 / 42.5 instead).
  const std::vector<RoundRecord> rounds = {
      round(key("m", "packed", "dex", 0, 0), 5, {true, true, false, true}),
      round(key("m", "packed", "dex", 0, 1), 4, {false, true, false}),
      round(key("m", "packed", "dex", 1, 0), 5, {true, true, true, true, true}),
  };
  const SeedMetrics s0 = seedMetrics(rounds, 0);
  EXPECT_EQ(s0.rounds, 2);
  EXPECT_EQ(s0.attempts, 7);
  EXPECT_EQ(s0.successes, 4);
  EXPECT_EQ(s0.objects_placed, 9);
  EXPECT_DOUBLE_EQ(s0.gsr, 100.0 * 4 / 7);
  EXPECT_DOUBLE_EQ(s0.dr, 100.0 * 4 / 9);
  const SeedMetrics s1 = seedMetrics(rounds, 1);
  EXPECT_DOUBLE_EQ(s1.gsr, 100.0);
  EXPECT_DOUBLE_EQ(s1.dr, 100.0);

  const std::vector<ConfigMetrics> m = computeMetrics(rounds);
  ASSERT_EQ(m.size(), 1u);
  ASSERT_EQ(m[0].seeds.size(), 2u);
  EXPECT_DOUBLE_EQ(m[0].gsr_mean, 0.5 * (100.0 * 4 / 7 + 100.0));
  // Sample std of two values a, b: |a − b| / √2.
  EXPECT_NEAR(m[0].gsr_std, std::abs(100.0 * 4 / 7 - 100.0) / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(m[0].dr_std, std::abs(100.0 * 4 / 9 - 100.0) / std::sqrt(2.0), 1e-12);
  EXPECT_EQ(m[0].rounds, 3);
  EXPECT_DOUBLE_EQ(m[0].mean_attempts_per_round, 12.0 / 3.0);
}

TEST(DeclutterMetrics, NoAttemptsGiveZeroNotNan) {
  RoundRecord r;
  r.key = key("m", "pile", "dex", 4, 0);
  r.objects_placed = 5;
  r.end = RoundEnd::kNoGraspFound;
  const SeedMetrics s = seedMetrics({r}, 4);
  EXPECT_EQ(s.gsr, 0.0);
  EXPECT_EQ(s.dr, 0.0);
  double mean = 1, sd = 1;
  meanStd({}, mean, sd);
  EXPECT_EQ(mean, 0.0);
  EXPECT_EQ(sd, 0.0);
  meanStd({3.0}, mean, sd);
  EXPECT_EQ(mean, 3.0);
  EXPECT_EQ(sd, 0.0);
}

TEST(ResultsTable, IgdLayoutWithDropAgainstDex) {
  std::vector<RoundRecord> rounds;
  // ldm: packed dex 9/10, packed blur 8/10; pile dex 3/4 (objects 5). baseline: packed dex only.
  std::vector<bool> nine(10, true);
  nine[0] = false;
  std::vector<bool> eight(10, true);
  eight[0] = eight[1] = false;
  rounds.push_back(round(key("ldm", "packed", "dex", 0, 0), 10, nine));
  rounds.push_back(round(key("ldm", "packed", "blur", 0, 0), 10, eight));
  rounds.push_back(round(key("ldm", "pile", "dex", 0, 0), 5, {true, true, false, true}));
  rounds.push_back(round(key("baseline", "packed", "dex", 0, 0), 5, {true, false, false}));
  const ResultsTable t = makeResultsTable(computeMetrics(rounds));
  ASSERT_EQ(t.columns,
            (std::vector<std::string>{"packed GSR", "packed DR", "pile GSR", "pile DR"}));
  ASSERT_EQ(t.rows.size(), 3u);
  // computeMetrics sorts configurations by method: baseline first.
  EXPECT_EQ(t.rows[0].label, "baseline (dex)");
  EXPECT_EQ(t.rows[1].label, "ldm (dex)");
  EXPECT_EQ(t.rows[2].label, "ldm (blur)");
  EXPECT_DOUBLE_EQ(t.rows[1].mean[0], 90.0);
  EXPECT_DOUBLE_EQ(t.rows[2].mean[0], 80.0);
  EXPECT_DOUBLE_EQ(t.rows[2].delta[0], -10.0);
  EXPECT_TRUE(std::isnan(t.rows[1].delta[0]));
  EXPECT_TRUE(std::isnan(t.rows[2].mean[2]));  // blur pile not run
  EXPECT_EQ(t.rows[2].seeds[2], 0);

  const std::string md = t.markdown();
  EXPECT_NE(md.find("| method (noise) | packed GSR | packed DR | pile GSR | pile DR |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| ldm (dex) | 90.0 | 90.0 | 75.0 | 60.0 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| ldm (blur) | 80.0 (−10.0) | 80.0 (−10.0) | – | – |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| baseline (dex) | 33.3 | 20.0 | – | – |"), std::string::npos) << md;

  const auto header = t.csvHeader();
  ASSERT_EQ(header.size(), 3u + 4u * 4u);
  EXPECT_EQ(header[3], "packed_GSR");
  EXPECT_EQ(header[6], "packed_GSR_delta");
  const auto rows = t.csvRows();
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[2][3], "80");
  EXPECT_EQ(rows[2][6], "-10");
  EXPECT_EQ(rows[2][11], "nan");
}

TEST(ResultsTable, CellFormat) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(formatCell(88.14, 0.0, 1, nan), "88.1");
  EXPECT_EQ(formatCell(88.14, 1.26, 5, nan), "88.1 ± 1.3");
  EXPECT_EQ(formatCell(88.1, 0.0, 1, -2.3), "88.1 (−2.3)");
  EXPECT_EQ(formatCell(90.0, 0.0, 1, 0.5), "90.0 (+0.5)");
  EXPECT_EQ(formatCell(90.0, 0.0, 1, -0.01), "90.0 (+0.0)");
  EXPECT_EQ(formatCell(nan, nan, 0, nan), "–");
}

}  // namespace
}  // namespace graspldm_ros::clutter

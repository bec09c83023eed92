// The pick loop's planning half, shared by the declutter benchmark (clutter::DeclutterRunner,
// in-process) and pick_executor_node (through ROS services): for one observed scene it orders
// the targets, asks a GraspSource for each target's grasps, screens them (clutter::GraspScreen:
// strict pass, pass without the shadow, relaxed pass) and returns the grasp to execute; after
// the execution it keeps the failure memory of the round. Both callers execute what it returns
// and write the same attempt records (AttemptCsv).
//
// Order of the targets: highest top first (the top of a pile; ties keep the given order), the
// ones near a grasp that failed earlier in the round last (failed_target_distance).
// target_selection "confidence" instead takes the passing grasp of highest confidence over all
// targets. When no whole target has a passing grasp, large targets are split in two
// (splitTarget: touching objects segmented as one cluster) and the halves screened as targets.
// screen = false executes the source's first grasp on the first target that has one
// (no screen, no memory).
//
// Parameters: PickPlannerParams, one YAML schema (config/tools/pick_planner.yaml; declutter.yaml
// names it as planner_config, pick_executor_node loads it and lets `~` parameters of the same names
// override). docs/pick_pipeline.md measures each step. ROS-free.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "graspldm_ros/clutter/declutter_metrics.h"
#include "graspldm_ros/clutter/grasp_screening.h"
#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/core/gripper_model.h"

namespace YAML {
class Node;
}

namespace graspldm_ros::report {
class CsvWriter;
}

namespace graspldm_ros::clutter {

/// Grasps a pick asks the generator for (pick_executor_node's `~num_grasps`, the benchmark's
/// `--num-grasps`): with the service's two sampling rounds the best 200 of 400. The screen
/// rejects most candidates in clutter; keeping 200 leaves it more of the top-down ones, which
/// hold best from a side view (YCB, 3 x 50 rounds against the best 100 of 200: piles GSR +3.0 /
/// DR +4.9, packed +0.5 / +2.7; the best 100 of 400 instead lost 8 packed points to side grasps;
/// docs/pick_pipeline.md, "Real shapes").
inline constexpr int kPickNumGrasps = 200;

/// Every setting of the planner, with the shipped defaults (config/tools/pick_planner.yaml repeats
/// them; a test checks that both agree).
struct PickPlannerParams {
  bool screen = true;                       ///< false: the source's first grasp, unscreened
  std::string target_selection = "height";  ///< "height" | "confidence"
  double collision_point_radius = 0.002;    ///< m, each obstacle point is a ball of this radius
  double shadow_depth = 0.04;               ///< m behind each visible neighbour point; 0 = off
  double approach_push = 0.01;              ///< m; 0 = the grasp as proposed
  double approach_push_step = 0.005;        ///< m
  double min_pad_depth = 0.008;             ///< m below the target's top; 0 = off
  double failed_grasp_radius = 0.02;        ///< m between TCPs; 0 = no grasp memory
  double failed_grasp_angle_deg = 30.0;     ///< deg between approach axes
  double failed_target_distance = 0.02;     ///< m; 0 = failed targets keep their place
  bool pass_without_shadow = true;          ///< a pass with the pad test, without the shadow
  double top_down_first_deg = 45.0;  ///< deg: approaches this close to vertical first; 0 = off
  std::string top_down_first_scope = "scene";  ///< "scene" | "target" (GraspScreeningParams)
  bool fill_below_target = true;      ///< every pass: the column under the target is occupied
  double target_shadow_depth = 0.02;  ///< m: every pass, the target's own back along the rays
  int min_closing_points = 0;      ///< every pass: target points between the closing pads; 0 = off
  double min_contact_depth = 0.0;  ///< m, every pass: pads overlap the points between them
  /// > 0: when no whole target has a passing grasp, every target of at least this many points
  /// is split in two (splitTarget) and the halves are screened as targets; 0 = off.
  int split_min_points = 200;

  /// Calls f(key, field) for every field, in the YAML file's order: the YAML reader and the
  /// node's `~` parameters use the same names.
  template <typename F>
  void forEachField(F&& f) {
    f("screen", screen);
    f("target_selection", target_selection);
    f("collision_point_radius", collision_point_radius);
    f("shadow_depth", shadow_depth);
    f("approach_push", approach_push);
    f("approach_push_step", approach_push_step);
    f("min_pad_depth", min_pad_depth);
    f("failed_grasp_radius", failed_grasp_radius);
    f("failed_grasp_angle_deg", failed_grasp_angle_deg);
    f("failed_target_distance", failed_target_distance);
    f("pass_without_shadow", pass_without_shadow);
    f("top_down_first_deg", top_down_first_deg);
    f("top_down_first_scope", top_down_first_scope);
    f("fill_below_target", fill_below_target);
    f("target_shadow_depth", target_shadow_depth);
    f("min_closing_points", min_closing_points);
    f("min_contact_depth", min_contact_depth);
    f("split_min_points", split_min_points);
  }
  static std::vector<std::string> keys();

  /// Strict YAML (core/yaml_util.h): any subset of the keys over the defaults; a missing file,
  /// an unknown key or a bad value throws std::runtime_error naming the file, key and line.
  static PickPlannerParams fromYaml(const std::string& path);
  /// A map inside another file (`planner:` in declutter.yaml); `path` is its key path there.
  static PickPlannerParams fromYamlNode(const YAML::Node& node, const std::string& file,
                                        const std::string& path);
  void validate() const;  ///< throws std::invalid_argument naming the field

  /// The screen's parameters; the approach geometry comes from the pick protocol that executes
  /// the grasps (pre-grasp distance, fingers fully open or width + margin).
  GraspScreeningParams screening(double pre_grasp_distance, bool open_fully,
                                 double open_margin) const;
};

/// One object the planner may aim at, world frame (z up).
struct PickTarget {
  int id = 0;               ///< the perception cluster's id (records)
  Eigen::Matrix3Xf points;  ///< its cloud
  double top = 0.0;         ///< world z of its highest point: the order
  std::string label;        ///< extra text for the records ("object_3 cylinder_puck"), may be empty
};

/// What the planner sees of one observation.
struct PickScene {
  std::vector<PickTarget> targets;
  Eigen::Matrix3Xd obstacles =
      Eigen::Matrix3Xd(3, 0);  ///< every observed object point (the screen's)
  double table_height = 0.0;
  std::optional<Eigen::Vector3d> camera;  ///< the depth camera's centre; unset: no shadow
};

/// A cluster in two at the widest gap between its points along their main horizontal axis
/// (within the middle 60 % of them): two touching objects segmented as one come apart there.
/// Both halves keep the id and label; `top` is each half's highest point.
std::array<PickTarget, 2> splitTarget(const PickTarget& target);

/// What a grasp source is asked for.
struct GraspQuery {
  const PickTarget& target;
  const PickScene& scene;
  const core::GripperModel& gripper;
  std::uint64_t seed = 0;  ///< plan()'s seed + the index of this call within the plan
};

/// Proposes grasps (project convention, world frame) for one target, best first.
class GraspSource {
 public:
  virtual ~GraspSource() = default;
  virtual std::string name() const = 0;
  /// Empty: nothing for this target. May throw; the planner then counts it as no grasp.
  virtual std::vector<core::Grasp> propose(const GraspQuery& query) = 0;
};

/// plan()'s answer.
struct PlannedPick {
  bool found = false;
  std::size_t target = 0;  ///< index into PickScene::targets
  core::Grasp grasp;       ///< the (pushed) pose to execute
  ScreenPass pass = ScreenPass::kStrict;
  bool split = false;      ///< aimed at one half of a split target (split_min_points)
  int candidates = 0;      ///< grasps the source proposed in total
  PadContact contact;      ///< the target's observed points between the pads (records)
  int proposal_calls = 0;  ///< targets asked
  /// "cluster_2", "cluster_2 unshadowed" / "cluster_2 relaxed" (the pass that chose it), then
  /// the target's label in brackets when it has one.
  std::string label;
};

class PickPlanner {
 public:
  /// Throws std::invalid_argument for bad parameters.
  PickPlanner(const core::GripperModel& gripper, const PickPlannerParams& params,
              double pre_grasp_distance = 0.05, bool open_fully = true, double open_margin = 0.01);
  ~PickPlanner();

  /// A new round: forgets the failures.
  void startRound();
  /// Indices of scene.targets in the order they are tried (see the top of this file).
  std::vector<std::size_t> targetOrder(const PickScene& scene) const;
  /// The grasp to execute for this observation, or found = false. Source calls get the seeds
  /// seed, seed + 1, ... in the order they are made.
  PlannedPick plan(const PickScene& scene, GraspSource& source, std::uint64_t seed);
  /// After executing `executed` (PlannedPick::grasp): a failure is remembered for the round.
  void recordOutcome(const core::Grasp& executed, bool success);
  std::size_t numFailures() const;

  const PickPlannerParams& params() const { return params_; }
  const GraspScreen& screen() const { return *screen_; }

 private:
  core::GripperModel gripper_;
  PickPlannerParams params_;
  std::unique_ptr<GraspScreen> screen_;            ///< with the shadow
  std::unique_ptr<GraspScreen> screen_no_camera_;  ///< the same without it (no camera known)
};

/// attempts.csv: one row per executed grasp (round key, attempt, success, reason, object, target,
/// final opening, confidence, candidates, planning ms, execution s). The benchmark's output
/// folder and pick_executor_node's ~results_file write it alike.
const std::vector<std::string>& attemptCsvHeader();
std::vector<std::string> attemptCsvRow(const RoundKey& key, const AttemptRecord& attempt);

class AttemptCsv {
 public:
  /// append = true keeps the rows of an existing file with the same header (else throws).
  AttemptCsv(const std::string& path, bool append);
  ~AttemptCsv();
  void write(const RoundKey& key, const AttemptRecord& attempt);

 private:
  std::unique_ptr<report::CsvWriter> csv_;
};

}  // namespace graspldm_ros::clutter

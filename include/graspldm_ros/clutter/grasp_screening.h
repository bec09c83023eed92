// Screening of proposed grasps before one is executed, in a scene seen by one depth camera: the
// fast checks between the generator's ranking and the robot (re-ranking the top candidates).
// clutter::PickPlanner runs it for the declutter benchmark and for pick_executor_node, so that
// both execute the same grasp for the same proposals.
//
// For each grasp, best first:
//  1. approach path (quality::GripperCollisionChecker::checkApproach, pre-grasp distance back
//     along the approach) against the table and the observed obstacle points (balls);
//  2. strict pass only: also against the occlusion shadow of everything but the target
//     (perception/occlusion_shadow.h) — the hidden backs of neighbours;
//  3. approach_push: the deepest of pose + k · step along the approach (k = n .. 0) whose path is
//     free is the one kept; a grasp proposed a centimetre high on a low object otherwise closes
//     over it;
//  4. strict pass only: min_pad_depth — every box of both fingers must dip at least that far
//     below the top of the target (padsReachBelow; top-down: the whole pad), which rejects grasps
//     placed high on a low object or rolled so that one finger rides over it.
// Every pass, when asked: the column below the target's visible points and its own hidden back
// (its points a little further along their camera rays, target_shadow_depth) are occupied, and
// grasps whose pads close on too few target points are skipped (padContact).
// select() runs the strict pass over every target's proposals and, only when nothing passes, the
// relaxed one (1 and 3), so a scene is not given up while a plainly collision-free grasp exists
// (optionally a pass with 4 but without 2 in between: pass_without_shadow).
// Failure memory: grasps near one that failed earlier in the round (rememberFailure) are skipped
// in every pass, and retryOrder() puts the objects with a failed grasp last.
//
// Measured (declutter, models/panda, config/tools/declutter.yaml documents the steps one by one):
// packed / pile GSR under dex noise 85.0 / 71.5 → 90.7 / 83.5 (3 seeds × 10 rounds); with the
// failure memory 92.0 / 84.6 on 5 seeds × 100 rounds.
//
// ROS-free (unit-tested without a master).
#ifndef GRASPLDM_ROS_CLUTTER_GRASP_SCREENING_H
#define GRASPLDM_ROS_CLUTTER_GRASP_SCREENING_H

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/perception/occlusion_shadow.h"
#include "graspldm_ros/quality/gripper_collision.h"

namespace graspldm_ros::clutter {

struct GraspScreeningParams {
  double point_radius = 0.002;        ///< m, each obstacle point is a ball of this radius
  double pre_grasp_distance = 0.05;   ///< m, the approach path checked (VGN's pre-grasp)
  bool open_fully = true;             ///< fingers at the maximum opening, else width + open_margin
  double open_margin = 0.01;          ///< m
  double shadow_depth = 0.0;          ///< m behind each non-target obstacle point; 0 = off
  double approach_push = 0.0;         ///< m; 0 = the grasp as proposed
  double approach_push_step = 0.005;  ///< m
  double min_pad_depth = 0.0;         ///< m below the target's top; 0 = off
  /// > 0: a grasp whose TCP lies within this distance of a grasp that failed earlier in the same
  /// scene (rememberFailure) and whose approach is within failed_grasp_angle of it is skipped:
  /// the same grasp on an object that did not move fails the same way. 0 = no memory.
  double failed_grasp_radius = 0.0;
  double failed_grasp_angle = 0.5236;  ///< rad (30°)
  /// m: an object within this of a failed grasp's TCP counts as tried (failedOn); 0 = the order
  /// of the targets is kept.
  double failed_target_distance = 0.0;
  /// true: when no target passes the strict pass, a pass with the pad test but without the
  /// shadow runs before the relaxed one (noisy images: neighbours' stray points cast shadows).
  bool pass_without_shadow = false;
  /// > 0 (rad): in every pass, grasps whose approach lies within this angle of straight down are
  /// tried first, over all targets, before the others. From one side view a top-down approach
  /// moves through space the camera saw; a side approach sends the far finger through the
  /// target's hidden back (on the YCB set: 93 % of top-down but 47 % of side grasps held).
  double top_down_first = 0.0;
  /// true: the top-down grasps first within each target (the targets keep their order); false:
  /// over all targets before any other grasp.
  bool top_down_first_per_target = false;
  /// Every pass: the target's hidden part below its visible points (perception::columnsBelow)
  /// counts as occupied, so that no finger is sent through it (a can wider than the opening:
  /// its top is seen, the far finger of a side grasp would go through the body below it; with
  /// this the answer for such an object is "no grasp found").
  bool fill_below_target = false;
  /// > 0 (m, needs the camera): every pass also extrudes the target's own visible points this
  /// far along their camera rays (and fills below them with fill_below_target). The hidden back
  /// of a round object (a can or bottle lying down) bulges past the silhouette the camera sees;
  /// without it a grasp centred on the visible part sends its far finger into that bulge.
  double target_shadow_depth = 0.0;
  /// > 0: every pass rejects a grasp (as executed, after the push) with fewer than this many of
  /// the target's observed points in the space the pads sweep when they close
  /// (padContact): fingers closing where the camera saw nothing of the target (beside a
  /// thin object lying flat, past a bottle's narrow cap) close on air.
  int min_closing_points = 0;
  /// > 0 (m): every pass also rejects a grasp whose pads overlap the target points between them
  /// by less than this along the approach (PadContact::depth): the pad test measured from the
  /// points the fingers close on, not from the top of the whole cluster.
  double min_contact_depth = 0.0;

  /// Throws std::invalid_argument naming the field.
  void validate() const;
  /// True when the strict pass checks more than the relaxed one (shadow or pad test on).
  bool hasStrictChecks() const { return shadow_depth > 0.0 || min_pad_depth > 0.0; }
};

/// True when the lowest point of every collision box of both finger links (pad and finger body)
/// lies at world z <= `z`, for `grasp` (world frame) with the fingers at `opening`. For a
/// top-down grasp the whole pad is then below z; for a side grasp the lower part of the finger.
bool padsReachBelow(const core::GripperModel& gripper, const core::Grasp& grasp, double opening,
                    double z);

/// What the camera saw of the target between the pads of `grasp` (world frame) opened to
/// `opening`: `points` = the target points inside the box the two pads sweep when they close
/// (between their inner faces, over the pads' extent along the approach and across it);
/// `depth` = how far the deepest-reaching pad overlaps them along the approach: from the
/// fingertips back to the nearest of those points (0 when there are none). A grasp whose
/// fingertips only graze the target (a thin rim at the tip) has a small depth.
struct PadContact {
  int points = 0;
  double depth = 0.0;  ///< m
};
PadContact padContact(const core::GripperModel& gripper, const core::Grasp& grasp, double opening,
                      const Eigen::Matrix3Xf& points);

/// Which checks a pass runs: strict = all; without shadow = all but the occlusion shadow;
/// relaxed = the approach path (and push) only.
enum class ScreenPass { kStrict, kWithoutShadow, kRelaxed };

/// What select() found: `grasp` is the (pushed) pose to execute.
struct ScreenedGrasp {
  bool found = false;
  std::size_t target = 0;  ///< index into the targets given to select()
  std::size_t index = 0;   ///< index into that target's proposals
  core::Grasp grasp;
  bool relaxed = false;  ///< found by the relaxed pass
  ScreenPass pass = ScreenPass::kStrict;
  bool top_down = false;  ///< found among the top-down grasps tried first (top_down_first)
};

class GraspScreen {
 public:
  /// Throws std::invalid_argument for bad params.
  GraspScreen(const core::GripperModel& gripper, const GraspScreeningParams& params);
  ~GraspScreen();

  /// The scene, world frame (z up): observed obstacle points (every object, NaN skipped), the
  /// table height and the camera centre (for the shadow).
  void setScene(const Eigen::Matrix3Xd& obstacles, double table_height,
                const Eigen::Vector3d& camera);

  /// A grasp (world frame, as executed) that failed: similar ones are skipped until
  /// clearFailures() (both passes; a new scene or round clears it).
  void rememberFailure(const core::Grasp& grasp);
  void clearFailures() { failures_.clear(); }
  std::size_t numFailures() const { return failures_.size(); }
  /// True when `grasp` is near a remembered failure (failed_grasp_radius / _angle).
  bool nearFailure(const core::Grasp& grasp) const;
  /// True when a remembered failure's TCP lies within failed_target_distance of a point of
  /// `target` (world frame): that object was tried and is still there. Callers try such
  /// targets last (a retry on another object succeeds more often than on the same one).
  bool failedOn(const Eigen::Matrix3Xf& target) const;
  /// Stable order of targets 0 .. n − 1 with those failedOn() last.
  std::vector<std::size_t> retryOrder(
      std::size_t n, const std::function<const Eigen::Matrix3Xf&(std::size_t)>& points) const;

  /// The first grasp of `grasps` (best first) that passes, for the target cluster `target`
  /// (world frame, its top = the highest point); `strict` selects the pass. `stop_below`: grasps
  /// with confidence <= it are not tried (for picking the best over several targets).
  ScreenedGrasp first(const std::vector<core::Grasp>& grasps, const Eigen::Matrix3Xf& target,
                      bool strict, double stop_below = -1.0) const;
  /// max_tilt ≥ 0 (rad): only grasps whose approach is within it of straight down (world −z).
  ScreenedGrasp first(const std::vector<core::Grasp>& grasps, const Eigen::Matrix3Xf& target,
                      ScreenPass pass, double stop_below = -1.0, double max_tilt = -1.0) const;

  /// Strict pass over targets 0 .. num_targets − 1, then (if nothing passed and the strict pass
  /// checks more) the relaxed one. proposals(t) returns target t's grasps, best first (called at
  /// most once per target, lazily: with best_over_targets = false the targets after the first
  /// with a passing grasp are never asked); points(t) its cloud (world frame).
  /// best_over_targets = false: the first target with a passing grasp wins (callers order the
  /// targets, e.g. highest first); true: the passing grasp of highest confidence over all.
  /// contact_points(t), when given, is the cloud the pad-contact test counts for target t
  /// instead of points(t): a split half's whole cluster, whose other half the pads may hold.
  ScreenedGrasp select(
      std::size_t num_targets,
      const std::function<std::vector<core::Grasp>(std::size_t)>& proposals,
      const std::function<const Eigen::Matrix3Xf&(std::size_t)>& points, bool best_over_targets,
      const std::function<const Eigen::Matrix3Xf&(std::size_t)>& contact_points = {}) const;
  /// Targets asked for proposals by the last select() and the grasps they returned in total.
  std::size_t lastProposalCalls() const { return last_calls_; }
  std::size_t lastCandidates() const { return last_candidates_; }

  const GraspScreeningParams& params() const { return params_; }
  /// padContact() of `grasp` with the fingers opened as this screen executes it.
  PadContact contact(const core::Grasp& grasp, const Eigen::Matrix3Xf& target) const {
    return padContact(gripper_, grasp, openingFor(grasp), target);
  }

 private:
  /// The scene a pass checks one target against: [0] with the neighbours' shadow, [1] without;
  /// built on first use (the shadow and the column below the target cost more than a check).
  struct TargetScenes {
    std::optional<quality::CollisionScene> scenes[2];
  };
  const quality::CollisionScene& sceneFor(const Eigen::Matrix3Xf& target, ScreenPass pass,
                                          TargetScenes& cache) const;
  /// contact_target: the cloud of the pad-contact test (nullptr = target).
  ScreenedGrasp first(const std::vector<core::Grasp>& grasps, const Eigen::Matrix3Xf& target,
                      ScreenPass pass, double stop_below, double max_tilt, TargetScenes& scenes,
                      const Eigen::Matrix3Xf* contact_target = nullptr) const;
  double openingFor(const core::Grasp& grasp) const;

  core::GripperModel gripper_;
  GraspScreeningParams params_;
  std::unique_ptr<quality::GripperCollisionChecker> checker_;
  quality::CollisionScene scene_;
  Eigen::Matrix3Xd obstacles_;
  Eigen::Vector3d camera_ = Eigen::Vector3d::Zero();
  double table_height_ = 0.0;
  std::vector<core::Grasp> failures_;
  mutable std::size_t last_calls_ = 0, last_candidates_ = 0;
};

}  // namespace graspldm_ros::clutter

#endif  // GRASPLDM_ROS_CLUTTER_GRASP_SCREENING_H

// The generation service core: a raw object cloud in, ranked grasps out. ROS-free.
//
// What generator_node's ~generate_grasps does, minus the messages and tf:
//   1. keep the finite points and reject clouds the model cannot use, with a message that says
//      why (fewer finite points than the model needs, all NaN, all points within 5 mm of each
//      other, or collinear: less than 5 mm across the main axis);
//   2. `sampling_rounds` independent rounds of `num_grasps` samples, round r seeded with
//      roundSeed(seed, r) (seed < 0: a random seed, reported back), sampled in batches of rounds
//      and merged;
//   3. sorted by descending confidence (stable: ties keep sampling order, so a fixed seed gives
//      a fixed ranking), grasps below `confidence_threshold` dropped;
//   4. optionally, grasps whose gripper (fingers fully open, as it approaches) collides with the
//      scene — the observed scene cloud and the table half-space — dropped (FCL, exact balls);
//   5. the best `num_grasps` kept.
// Widths are clamped into the gripper's opening range (the decoder may overshoot slightly).
// Grasps stay in the frame of the input cloud; obstacles must be given in that frame too.
// The pure steps are free functions so they can be tested without a model.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/model/grasp_ldm.h"
#include "graspldm_ros/quality/gripper_collision.h"

namespace graspldm_ros::generator {

/// A request the core cannot serve (bad cloud, bad options); the message is meant for users.
class GenerationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Below this spread (m) a cloud is "all identical" / "collinear" and cannot be grasped from.
inline constexpr double kMinCloudExtent = 0.005;

/// The finite columns of `cloud`, in order.
Eigen::Matrix3Xf finitePoints(const Eigen::Matrix3Xf& cloud);

/// Extents (max − min) of the points along their principal axes, largest first; zeros for
/// fewer than two points.
Eigen::Vector3d principalExtents(const Eigen::Matrix3Xf& points);

/// Empty when `finite_points` (already filtered) can be used, else the reason, e.g.
/// "cloud has no finite points (1000 given, all NaN/inf)", "cloud has 12 finite points, the
/// model needs at least 64", "all 500 points lie within 0.2 mm of each other",
/// "points are collinear (0.3 mm across their main axis)". `given` is the size before filtering.
std::string cloudProblem(const Eigen::Matrix3Xf& finite_points, Eigen::Index given, int min_points,
                         double min_extent = kMinCloudExtent);

/// Seed of sampling round `round` (0, 1, ...): round 0 uses `base` itself, later rounds a
/// splitmix64 mix of both, so rounds are independent and reproducible.
std::uint64_t roundSeed(std::uint64_t base, int round);

/// A fresh random seed (std::random_device), non-negative as an int64.
std::uint64_t randomSeed();

/// Concatenates the rounds in order.
std::vector<core::Grasp> mergeRounds(std::vector<std::vector<core::Grasp>> rounds);

/// Stable sort by descending confidence; NaN confidences go last.
void sortByConfidence(std::vector<core::Grasp>& grasps);

/// Removes grasps with confidence < threshold (and NaN confidences when threshold > 0);
/// returns how many were removed. Order is kept.
std::size_t applyThreshold(std::vector<core::Grasp>& grasps, double threshold);

/// What a grasp must not touch, in the frame of the grasps.
struct SceneObstacles {
  Eigen::Matrix3Xf points;               ///< observed scene (NaN allowed); may be empty
  std::optional<Eigen::Vector4d> table;  ///< a x + b y + c z + d = 0, normal pointing up
};

struct CollisionFilterOptions {
  /// Each scene point is a ball of this radius: about half the perception voxel (5 mm), so a
  /// finger that passes between two surface samples still hits one.
  double point_radius = 0.003;
  /// Also check the approach path (ApproachOptions: 5 cm back, 5 mm steps) — slower.
  bool check_approach = false;
  int threads = 1;
};

/// The scene collision filter: gripper at its pre-grasp (maximum) opening against the cloud
/// (exact balls, quality::PointCloudMode::kPoints) and the table half-space.
class CollisionFilter {
 public:
  /// Throws GenerationError for a table plane with a zero or non-finite normal.
  CollisionFilter(const core::GripperModel& gripper, const SceneObstacles& obstacles,
                  const CollisionFilterOptions& options = {});

  /// One verdict per grasp, true = in collision (an invalid grasp — NaN pose, bad rotation —
  /// counts as colliding: it cannot be executed either).
  std::vector<bool> collides(const std::vector<core::Grasp>& grasps) const;
  /// Removes colliding grasps, keeping order; returns how many were removed.
  std::size_t filter(std::vector<core::Grasp>& grasps) const;

  const quality::CollisionScene& scene() const { return scene_; }

 private:
  quality::GripperCollisionChecker checker_;
  quality::CollisionScene scene_;
  CollisionFilterOptions options_;
};

/// Pose of the table half-space object for a plane a x + b y + c z + d = 0 (normal up): z along
/// the normal, origin at the plane point closest to the frame origin. Throws GenerationError
/// for a zero / non-finite normal.
Eigen::Isometry3d tablePoseFromPlane(const Eigen::Vector4d& plane);

/// Upper bounds on what one request may ask for: every request field beyond them is refused with
/// the limit named, so no request can hold the model (or memory) for long. The defaults keep the
/// longest allowed request to a few seconds on one core; a node exposes each as a parameter.
struct RequestLimits {
  int max_grasps = 1000;  ///< num_grasps (also the samples per round)
  int max_sampling_rounds = 16;
  /// DDIM steps; the default sampler takes 10. Full DDPM (the model's 1000 steps) needs this
  /// raised on purpose: it costs about 1.2 s per round of 100 grasps.
  int max_sampling_steps = 100;
  /// Wall-clock budget of one generate() call, checked before each batch of sampling rounds
  /// (up to 512 samples a batch, so a call ends at most one batch after it); ≤ 0 = no budget.
  double time_budget_s = 10.0;
};

/// The request's own values (0 = the node's default), as they arrive.
struct RequestFields {
  long long num_grasps = 0;
  long long sampling_steps = 0;
  long long sampling_rounds = 0;
  double confidence_threshold = 0.0;  ///< 0 = the default; must be finite, in [0, 1]
};

struct GenerationOptions;

/// `defaults` with the request's non-zero fields applied; throws GenerationError naming the
/// field for a negative, non-finite or out-of-limit value, e.g. "num_grasps 1000000000 is above
/// the limit of 1000 (~max_grasps)". The limits' time budget becomes options.time_budget_s.
GenerationOptions applyRequest(const GenerationOptions& defaults, const RequestFields& fields,
                               const RequestLimits& limits);

/// True when the pose, width, confidence and every quality of `grasp` are finite and the pose's
/// rotation is a rotation.
bool isFiniteGrasp(const core::Grasp& grasp);

/// Removes grasps that are not isFiniteGrasp, keeping order; returns how many were removed.
std::size_t dropNonFinite(std::vector<core::Grasp>& grasps);

/// Sampling rounds of the generator service when a request names none, and of the pick pipeline
/// and the clutter benchmark, which ask as the service does: the best num_grasps of 2 rounds
/// (on YCB packed scenes 4 points of GSR over 1 round; docs/pick_pipeline.md).
inline constexpr int kServiceSamplingRounds = 2;

struct GenerationOptions {
  int num_grasps = 100;     ///< returned at most; also the samples per round
  int sampling_steps = 10;  ///< DDIM steps (≥ the model's diffusion steps: full DDPM)
  int sampling_rounds = 1;  ///< rounds of num_grasps samples merged before ranking
  /// Initial-noise scale of the diffusion sampler (model::SampleOptions::temperature). 0.5 by
  /// default: on the panda test split it raised the share of successful grasps from 46 % (1.0)
  /// to 56 % for 5 points less coverage (docs/model.md).
  double temperature = 0.5;
  /// Confidence from the model's local critic when it has one (model::SampleOptions::use_critic).
  bool use_critic = true;
  /// Critic-gradient pose refinement steps (model::SampleOptions::refine_steps; 0 = off).
  int refine_steps = 0;
  /// Confidence averaged over the grasp and copies moved about its TCP
  /// (model::SampleOptions::critic_perturbation; count 0 = off).
  model::CriticPerturbation critic_perturbation;
  /// The camera's position in the cloud's frame, for a critic that uses it
  /// (model::SampleOptions::camera); unset = unknown.
  std::optional<Eigen::Vector3d> camera;
  double confidence_threshold = 0.0;
  std::int64_t seed = -1;                          ///< < 0: random
  model::Sampler sampler = model::Sampler::kDdim;  ///< kVae for the VAE-only baseline
  bool filter_collisions = false;
  SceneObstacles obstacles;  ///< used when filter_collisions; empty points → table only
  CollisionFilterOptions collision;
  double min_extent = kMinCloudExtent;
  /// Wall-clock budget (s), checked before each batch of sampling rounds (rounds are sampled
  /// together, up to 512 samples a batch); ≤ 0 = none. A call over budget throws
  /// GenerationError naming the budget and the rounds done.
  double time_budget_s = 0.0;
  /// The model's libtorch reference forward, one model call per round
  /// (model::SampleOptions::reference_forward): the benchmarks' same-run baseline.
  bool reference_forward = false;
};

struct GenerationOutput {
  std::vector<core::Grasp> grasps;  ///< ranked, best first, qualities keyed by qualityNames
  std::vector<std::string> quality_names;
  std::uint64_t seed = 0;  ///< the seed of round 0 (the random one when seed < 0)
  int finite_points = 0;
  int sampled = 0;  ///< grasps drawn over all rounds
  int below_threshold = 0;
  int in_collision = 0;
  int non_finite = 0;      ///< samples dropped for a NaN / inf pose, width or score
  double model_ms = 0.0;   ///< wall time inside the model
  double filter_ms = 0.0;  ///< collision filtering
  /// "100 grasps (200 sampled, 2 non-finite dropped, 37 below threshold, 63 in collision), best
  /// 0.93, seed 7, 41.2 ms model + 3.1 ms collision filter"
  std::string summary() const;
};

/// Validates options (throws GenerationError: num_grasps < 1, steps < 1, rounds < 1, threshold
/// outside [0, 1]).
void validateOptions(const GenerationOptions& options);

/// The model plus the gripper the grasps are for.
class GraspGenerator {
 public:
  /// `gripper`: the gripper of the returned grasps (width range, collision filter). When
  /// `model_gripper` is given and is another gripper (a Panda model driving a WidowX), every
  /// grasp is re-targeted with core::mapGraspToGripper (TCP kept, base slid along the approach).
  GraspGenerator(std::shared_ptr<const model::GraspLdm> model, core::GripperModel gripper,
                 std::optional<core::GripperModel> model_gripper = std::nullopt);

  /// Steps 1–5 above; samples with a non-finite pose, width or score are dropped and counted
  /// (GenerationOutput::non_finite). Throws GenerationError for a bad cloud or options, when no
  /// finite sample is left, or when options.time_budget_s runs out; model::ModelError from the
  /// model is rethrown as GenerationError with its message.
  GenerationOutput generate(const Eigen::Matrix3Xf& cloud, const GenerationOptions& options) const;

  const model::GraspLdm& model() const { return *model_; }
  const core::GripperModel& gripper() const { return gripper_; }

 private:
  std::shared_ptr<const model::GraspLdm> model_;
  core::GripperModel gripper_;
  std::optional<core::GripperModel> model_gripper_;  ///< set only when it differs from gripper_
};

}  // namespace graspldm_ros::generator

// GraspGenerator: the model call between the pure steps of grasp_generation.cpp.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "graspldm_ros/generator/grasp_generation.h"

#include "graspldm_ros/core/gripper_mapping.h"

namespace graspldm_ros::generator {

namespace {
double msSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}
}  // namespace

GraspGenerator::GraspGenerator(std::shared_ptr<const model::GraspLdm> model,
                               core::GripperModel gripper,
                               std::optional<core::GripperModel> model_gripper)
    : model_(std::move(model)), gripper_(std::move(gripper)) {
  if (!model_) throw GenerationError("GraspGenerator needs a loaded model");
  if (model_gripper && model_gripper->name() != gripper_.name()) {
    model_gripper_ = std::move(model_gripper);
  }
}

GenerationOutput GraspGenerator::generate(const Eigen::Matrix3Xf& cloud,
                                          const GenerationOptions& options) const {
  validateOptions(options);
  const Eigen::Matrix3Xf points = finitePoints(cloud);
  const std::string problem =
      cloudProblem(points, cloud.cols(), model_->info().min_points, options.min_extent);
  if (!problem.empty()) throw GenerationError(problem);

  GenerationOutput out;
  out.quality_names = model::qualityNames();
  out.finite_points = static_cast<int>(points.cols());
  out.seed = options.seed < 0 ? randomSeed() : static_cast<std::uint64_t>(options.seed);

  // Rounds are sampled together, up to kBatchSamples samples a batch (the model encodes the
  // cloud once per batch and runs one forward for all its samples); the time budget is checked
  // before each batch. The reference forward keeps the former one call per round.
  constexpr int kBatchSamples = 512;
  const int per_batch =
      options.reference_forward ? 1 : std::max(1, kBatchSamples / options.num_grasps);
  std::vector<std::vector<core::Grasp>> rounds;
  const auto start = std::chrono::steady_clock::now();
  try {
    for (int r = 0; r < options.sampling_rounds; r += per_batch) {
      if (options.time_budget_s > 0 && r > 0 && msSince(start) > options.time_budget_s * 1e3) {
        char buffer[160];
        std::snprintf(buffer, sizeof buffer,
                      "time budget of %.3g s (~time_budget) ran out after %d of %d sampling "
                      "rounds; ask for fewer grasps, steps or rounds",
                      options.time_budget_s, r, options.sampling_rounds);
        throw GenerationError(buffer);
      }
      model::SampleOptions sample;
      sample.num_grasps = options.num_grasps;
      sample.sampler = options.sampler;
      sample.steps = options.sampling_steps;
      sample.temperature = options.temperature;
      sample.use_critic = options.use_critic;
      sample.refine_steps = options.refine_steps;
      sample.critic_perturbation = options.critic_perturbation;
      sample.camera = options.camera;
      sample.reference_forward = options.reference_forward;
      for (int k = r; k < std::min(options.sampling_rounds, r + per_batch); ++k)
        sample.round_seeds.push_back(roundSeed(out.seed, k));
      // The finite points only: the model would drop NaNs itself, but this way it sees
      // exactly the cloud that was checked above.
      rounds.push_back(model_->generate(points, sample).grasps);
    }
  } catch (const model::ModelError& e) {
    throw GenerationError(e.what());
  }
  out.model_ms = msSince(start);

  std::vector<core::Grasp> grasps = mergeRounds(std::move(rounds));
  // The decoder's width may overshoot the gripper's range slightly; an executable grasp cannot.
  for (core::Grasp& g : grasps) {
    if (model_gripper_) g = core::mapGraspToGripper(g, *model_gripper_, gripper_);
    if (std::isfinite(g.width)) g.width = gripper_.clampOpening(g.width);
  }
  out.sampled = static_cast<int>(grasps.size());
  // A sample the model could not make finite (it happens for clouds far outside the training
  // distribution) is dropped here, so no caller ever sees a NaN grasp reported as a success.
  out.non_finite = static_cast<int>(dropNonFinite(grasps));
  if (grasps.empty()) {
    throw GenerationError("the model produced no finite grasp for this cloud (" +
                          std::to_string(out.sampled) +
                          " sampled, all with a non-finite pose, width or score)");
  }
  sortByConfidence(grasps);
  out.below_threshold = static_cast<int>(applyThreshold(grasps, options.confidence_threshold));
  if (options.filter_collisions && !grasps.empty()) {
    const auto filter_start = std::chrono::steady_clock::now();
    const CollisionFilter filter(gripper_, options.obstacles, options.collision);
    out.in_collision = static_cast<int>(filter.filter(grasps));
    out.filter_ms = msSince(filter_start);
  }
  if (grasps.size() > static_cast<std::size_t>(options.num_grasps)) {
    grasps.resize(static_cast<std::size_t>(options.num_grasps));
  }
  out.grasps = std::move(grasps);
  return out;
}

}  // namespace graspldm_ros::generator

// runGeneratorEvaluation(): model × dataset × evaluator → records → report.
#include "graspldm_ros/generator/evaluation_runner.h"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/data/grasp_dataset.h"
#include "graspldm_ros/evaluator/grasp_evaluator.h"
#include "graspldm_ros/generator/grasp_generation.h"
#include "graspldm_ros/model/grasp_ldm.h"
#include "graspldm_ros/report/progress.h"

namespace graspldm_ros::generator {

namespace fs = std::filesystem;

namespace {

model::Sampler samplerFor(const std::string& name) {
  if (name == "ldm") return model::Sampler::kDdim;
  if (name == "vae") return model::Sampler::kVae;
  throw std::runtime_error("unknown sampler '" + name + "' (ldm or vae)");
}

/// Ground truth of the analytic qualities under the names the model predicts.
std::map<std::string, double> truthOf(const evaluator::GraspEvaluation& e, bool label) {
  return {{"object_in_gripper", label ? 1.0 : 0.0},
          {"epsilon", e.epsilon},
          {"force_closure", e.force_closure ? 1.0 : 0.0},
          {"volume", e.volume},
          {"distance_to_center", e.distance_to_center}};
}

/// `value` with at most `digits` decimals ("2", "0.5", "3.25"), for the report's settings.
std::string shortNumber(double value, int digits = 3) {
  std::ostringstream out;
  out.precision(digits);
  out << std::fixed << value;
  std::string s = out.str();
  s.erase(s.find_last_not_of('0') + 1);
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

std::string utcNow() {
  const std::time_t t = std::time(nullptr);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buffer;
}

}  // namespace

std::vector<SamplerMetrics> runGeneratorEvaluation(const EvaluationConfig& config) {
  if (config.samplers.empty()) throw std::runtime_error("no sampler selected");
  for (const auto& s : config.samplers) samplerFor(s);  // fail before loading anything
  if (config.num_grasps < 1) throw std::runtime_error("--num-grasps must be at least 1");
  if (config.sampling_rounds < 1) throw std::runtime_error("--sampling-rounds must be at least 1");

  const data::DatasetManifest manifest = data::DatasetManifest::read(config.data_dir);
  std::vector<data::ManifestEntry> objects = manifest.split(config.split);
  if (objects.empty()) {
    throw std::runtime_error("split '" + config.split + "' of " + config.data_dir +
                             "/manifest.json has no objects");
  }
  if (config.max_objects >= 0 && objects.size() > static_cast<std::size_t>(config.max_objects)) {
    objects.resize(static_cast<std::size_t>(config.max_objects));
  }

  model::setNumThreads(config.model_threads);
  std::shared_ptr<const model::GraspLdm> ldm = model::GraspLdm::load(config.model_dir);
  const std::string gripper_name =
      ldm->info().gripper.empty() ? manifest.gripper : ldm->info().gripper;
  if (gripper_name != manifest.gripper) {
    throw std::runtime_error("model " + config.model_dir + " is for gripper '" + gripper_name +
                             "' but dataset " + config.data_dir + " for '" + manifest.gripper +
                             "'");
  }
  const core::GripperModel gripper = core::GripperModel::load(gripper_name, config.urdf_dir);
  const GraspGenerator generator(ldm, gripper);

  evaluator::EvaluatorConfig eval_config;
  if (!config.protocol.empty())
    eval_config.protocol = sim::TrialProtocol::fromYaml(config.protocol);
  eval_config.threads = std::max(1, config.jobs);
  evaluator::GraspEvaluator evaluator(gripper, eval_config);

  // Views are counted from the files (the manifest's num_views may be capped by --views).
  std::vector<EvaluatedGrasp> records;
  std::map<std::string, std::map<std::string, double>>
      coverage_by_sampler;  // sampler → object → share
  std::size_t total = 0;
  for (const auto& entry : objects) {
    const int available = entry.num_views;
    total +=
        static_cast<std::size_t>(config.views < 0 ? available : std::min(available, config.views));
  }
  report::ProgressBar progress("evaluate_generator", total * config.samplers.size(), "views");

  for (std::size_t o = 0; o < objects.size(); ++o) {
    const data::ManifestEntry& entry = objects[o];
    const data::DatasetObject object =
        data::readDatasetObject((fs::path(config.data_dir) / entry.grasp_file).string(), true);
    const auto mesh =
        evaluator.loadObject((fs::path(config.data_dir) / entry.mesh_file).string(), 1.0);

    // The dataset's successes (mesh frame): the reference set of the coverage metric.
    std::vector<Eigen::Isometry3d> reference;
    const std::vector<bool> ok = object.grasps.successMask(data::kBulletGroup);
    for (std::size_t i = 0; i < ok.size(); ++i) {
      if (ok[i]) reference.push_back(core::isometryFromMatrix(object.grasps.transforms[i]));
    }

    const int views = config.views < 0 ? static_cast<int>(object.views.size())
                                       : std::min<int>(config.views, object.views.size());
    std::map<std::string, std::vector<Eigen::Isometry3d>> generated_in_mesh;
    for (int v = 0; v < views; ++v) {
      const data::PartialView& view = object.views[v];
      const Eigen::Isometry3d object_from_world = view.world_from_object.inverse();
      for (std::size_t s = 0; s < config.samplers.size(); ++s) {
        const std::string& sampler = config.samplers[s];
        GenerationOptions options;
        options.num_grasps = config.num_grasps;
        options.sampling_rounds = config.sampling_rounds;
        options.sampling_steps = config.steps;
        options.temperature = config.temperature;
        options.use_critic = config.use_critic;
        options.reference_forward = config.reference_forward;
        options.refine_steps = config.refine_steps;
        options.critic_perturbation = config.critic_perturbation;
        if (config.use_camera) options.camera = view.world_from_camera.translation();
        if (config.filter_collisions) {
          options.filter_collisions = true;
          options.collision.point_radius = config.point_radius;
          options.obstacles.points = view.points;
          options.obstacles.table = Eigen::Vector4d(0.0, 0.0, 1.0, 0.0);  // views: table at z = 0
        }
        options.sampler = samplerFor(sampler);
        options.seed = static_cast<std::int64_t>(config.seed + 1000 * o + 10 * v + s);
        std::vector<core::Grasp> grasps;
        try {
          grasps = generator.generate(view.points, options).grasps;
        } catch (const GenerationError& e) {
          // An unusable view (e.g. a sliver of an occluded object) yields no grasps, not a crash.
          progress.setSuffix(entry.name + " view " + std::to_string(v) + ": " + e.what());
          progress.add();
          continue;
        }
        evaluator::EvaluationRequest request;
        request.object_pose = view.world_from_object;
        request.with_table = true;  // the table is z = 0 of the world, where the views were taken
        request.run_physics = config.run_physics;
        std::vector<core::Grasp> tried = grasps;
        if (config.open_fully) {
          for (core::Grasp& g : tried) g.width = gripper.maxOpening();
        }
        const auto results = evaluator.evaluate(*mesh, tried, request);
        for (std::size_t i = 0; i < grasps.size(); ++i) {
          EvaluatedGrasp r;
          r.sampler = sampler;
          r.object = entry.name;
          r.view = v;
          r.rank = static_cast<int>(i);
          r.grasp = grasps[i];
          r.grasp.pose = object_from_world * grasps[i].pose;
          r.valid = results[i].valid;
          r.collision_free = results[i].collision_free;
          r.success = config.run_physics ? results[i].success
                                         : results[i].collision_free && results[i].force_closure;
          r.truth = truthOf(results[i], r.valid && r.success);
          generated_in_mesh[sampler].push_back(r.grasp.pose);
          records.push_back(std::move(r));
        }
        progress.add();
      }
    }
    for (const auto& sampler : config.samplers) {
      coverage_by_sampler[sampler][entry.name] =
          coverage(reference, generated_in_mesh[sampler], gripper.tcpDepth());
    }
  }
  progress.finish();

  std::vector<SamplerMetrics> metrics;
  for (const auto& sampler : config.samplers) {
    metrics.push_back(
        computeMetrics(records, sampler, model::qualityNames(), coverage_by_sampler[sampler]));
  }
  std::vector<std::pair<std::string, std::string>> provenance{
      {"model", config.model_dir},
      {"model description", ldm->info().description},
      {"dataset", config.data_dir},
      {"split", config.split},
      {"objects", std::to_string(objects.size())},
      {"views per object", std::to_string(config.views)},
      {"grasps per view", std::to_string(config.num_grasps)},
      {"sampling rounds (best num_grasps of rounds x num_grasps kept)",
       std::to_string(config.sampling_rounds)},
      {"DDIM steps (ldm)", std::to_string(config.steps)},
      {"sampling temperature (ldm)", std::to_string(config.temperature)},
      {"confidence", config.use_critic ? "local critic where the model has one" : "VAE class head"},
      {"critic refinement steps", std::to_string(config.refine_steps)},
      {"camera position for the critic",
       config.use_camera ? "given (used by critics with view features)" : "withheld"},
      {"critic perturbations", std::to_string(config.critic_perturbation.count) + " (σ " +
                                   shortNumber(config.critic_perturbation.translation * 1000.0) +
                                   " mm, " + shortNumber(config.critic_perturbation.rotation_deg) +
                                   "°)"},
      {"scene collision filter",
       config.filter_collisions
           ? "on (view cloud as " + shortNumber(config.point_radius * 1000.0) + " mm balls + table)"
           : std::string("off")},
      {"seed", std::to_string(config.seed)},
      {"physics", config.run_physics ? "on" : "off (label = collision-free + force closure)"},
      {"trial opening",
       config.open_fully ? "maximum (as labelled and executed)" : "predicted width"},
      {"date", utcNow()}};
  writeReport(config.out_dir, records, metrics, model::qualityNames(), provenance);
  return metrics;
}

}  // namespace graspldm_ros::generator

// evaluate_generator: generates grasps for the test objects of a dataset, re-labels them in the
// simulator and writes the evaluation report (generator_evaluation.h has the definitions).
// `evaluate_generator --help` lists the options.
#include <cstdlib>
#include <iostream>
#include <string>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/generator/evaluation_runner.h"

namespace {

namespace cli = graspldm_ros::core::cli;

}  // namespace

int main(int argc, char** argv) {
  graspldm_ros::generator::EvaluationConfig config;
  std::string sampler = "both";
  bool no_physics = false, at_predicted_width = false, no_critic = false, no_camera = false;
  const double perturbation_mm = config.critic_perturbation.translation * 1000.0;
  cli::Parser cli(
      "evaluate_generator",
      "Generates grasps for the test objects of a dataset, re-labels them in the simulator "
      "and writes the evaluation report (summary.md, grasps.csv, plots) to --out.");
  cli.add("--model", config.model_dir, "model directory (model.yaml + weights.pt)", "DIR")
      .required();
  cli.add("--data", config.data_dir, "dataset folder written by generate_dataset", "DIR")
      .required();
  cli.out(config.out_dir, "report folder").required();
  cli.add("--sampler", sampler, "which samplers are evaluated", "vae|ldm|both");
  cli.add("--num-grasps", config.num_grasps, "grasps generated per view", 1);
  cli.add("--split", config.split, "dataset split evaluated", "NAME");
  cli.add("--max-objects", config.max_objects, "at most N objects (all when < 0)");
  cli.add("--views", config.views, "partial views per object");
  cli.add("--steps", config.steps, "denoising steps", 1);
  cli.add("--temperature", config.temperature, "initial-noise scale of the sampler", 0.0);
  cli.seed(config.seed);
  cli.jobs(config.jobs, "worker threads re-labelling grasps in the simulator");
  cli.add("--threads", config.model_threads, "torch threads of the model (not an alias of --jobs)",
          1);
  cli.add("--protocol", config.protocol, "grasp-trial protocol YAML", "FILE");
  cli.add("--urdf-dir", config.urdf_dir, "gripper URDF folder", "DIR");
  cli.flag("--no-physics", no_physics, "skip the Bullet re-labelling (analytic metrics only)");
  cli.flag("--at-predicted-width", at_predicted_width,
           "close from the predicted width, not fully open");
  cli.flag("--no-critic", no_critic, "rank by the VAE class head even when the model has a critic");
  cli.flag("--no-camera", no_camera, "do not give the camera position to the model");
  cli.flag("--reference-forward", config.reference_forward,
           "the model's libtorch forward, one call per round (A/B against the fused forward)");
  cli.flag("--filter-collisions", config.filter_collisions,
           "drop grasps that collide with the view's points");
  cli.add("--point-radius", config.point_radius, "radius of a point for --filter-collisions (m)",
          0.0);
  cli.add("--sampling-rounds", config.sampling_rounds, "batches of --num-grasps per view, pooled",
          1);
  cli.add("--refine-steps", config.refine_steps, "critic-guided refinement steps", 0);
  cli.add("--critic-perturbations", config.critic_perturbation.count,
          "critic averaged over K copies moved about the TCP", 0);
  cli.add(
      "--perturbation-mm",
      [&](const std::string& v) {
        config.critic_perturbation.translation =
            cli::parseDouble("--perturbation-mm", v, 0.0) / 1000.0;
      },
      "translation of those copies (mm)", "X", std::to_string(perturbation_mm).substr(0, 4));
  cli.add("--perturbation-deg", config.critic_perturbation.rotation_deg,
          "rotation of those copies (deg)", 0.0);
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  if (no_physics) config.run_physics = false;
  if (at_predicted_width) config.open_fully = false;
  if (no_critic) config.use_critic = false;
  if (no_camera) config.use_camera = false;
  if (sampler == "both")
    config.samplers = {"ldm", "vae"};
  else if (sampler == "ldm" || sampler == "vae")
    config.samplers = {sampler};
  else
    return cli.fail("--sampler: expected vae, ldm or both, got '" + sampler + "'");

  try {
    // Unset ones come from the package's share directory (devel or install space).
    namespace paths = graspldm_ros::paths;
    if (config.urdf_dir.empty()) config.urdf_dir = paths::packagePath("urdf");
    if (config.protocol.empty())
      config.protocol = paths::packagePath("config/tools/trial_protocol.yaml");
    const auto metrics = graspldm_ros::generator::runGeneratorEvaluation(config);
    for (const auto& m : metrics) {
      std::cout << m.sampler << ": grasps=" << m.grasps << " objects=" << m.objects
                << " success=" << m.success_rate << " top1=" << m.top_k.at(1)
                << " top10=" << m.top_k.at(10) << " accuracy@0.5=" << m.at_half.accuracy()
                << " precision=" << m.at_half.precision() << " recall=" << m.at_half.recall()
                << " coverage=" << m.mean_coverage << " ece=" << m.ece << "\n";
    }
    std::cout << "report: " << config.out_dir << "/summary.md\n";
  } catch (const std::exception& e) {
    std::cerr << "evaluate_generator: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

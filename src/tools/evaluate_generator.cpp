// evaluate_generator: generates grasps for the test objects of a dataset, re-labels them in the
// simulator and writes the evaluation report (generator_evaluation.h has the definitions).
//
//   evaluate_generator --model DIR --data DIR --out DIR [--sampler vae|ldm|both]
//                      [--num-grasps 100] [--split test] [--max-objects N] [--views 2]
//                      [--steps 10] [--seed 0] [--jobs 1] [--threads 1] [--no-physics]
//                      [--at-predicted-width] [--temperature 0.5] [--no-critic] [--no-camera]
//                      [--sampling-rounds 1] [--refine-steps 0]
//                      [--critic-perturbations 0] [--perturbation-mm 2] [--perturbation-deg 3]
//                      [--filter-collisions [--point-radius 0.003]]
//                      [--protocol YAML] [--urdf-dir DIR]
#include <cstdlib>
#include <iostream>
#include <string>

#include "graspldm_ros/core/cli_numbers.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/generator/evaluation_runner.h"

namespace {

namespace cli = graspldm_ros::core::cli;

int usage(const char* message) {
  if (message) std::cerr << "evaluate_generator: " << message << "\n";
  std::cerr << "usage: evaluate_generator --model DIR --data DIR --out DIR [--sampler vae|ldm|both]\n"
               "         [--num-grasps 100] [--split test] [--max-objects N] [--views 2]\n"
               "         [--steps 10] [--seed 0] [--jobs 1] [--threads 1] [--no-physics]\n"
               "         [--at-predicted-width] [--temperature 0.5] [--no-critic] [--no-camera]\n"
               "         [--sampling-rounds 1] [--refine-steps 0]\n"
               "         [--critic-perturbations 0] [--perturbation-mm 2] [--perturbation-deg 3]\n"
               "         [--filter-collisions [--point-radius 0.003]]\n"
               "         [--protocol YAML] [--urdf-dir DIR]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  graspldm_ros::generator::EvaluationConfig config;
  std::string sampler = "both";
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
        return argv[++i];
      };
      if (arg == "--model") config.model_dir = value();
      else if (arg == "--data") config.data_dir = value();
      else if (arg == "--out") config.out_dir = value();
      else if (arg == "--sampler") sampler = value();
      else if (arg == "--num-grasps") config.num_grasps = cli::parseInt(arg, value(), 1);
      else if (arg == "--split") config.split = value();
      else if (arg == "--max-objects") config.max_objects = cli::parseInt(arg, value());
      else if (arg == "--views") config.views = cli::parseInt(arg, value());
      else if (arg == "--steps") config.steps = cli::parseInt(arg, value(), 1);
      else if (arg == "--temperature") config.temperature = cli::parseDouble(arg, value(), 0.0);
      else if (arg == "--seed") config.seed = cli::parseUint64(arg, value());
      else if (arg == "--jobs") config.jobs = cli::parseInt(arg, value(), 1);
      else if (arg == "--threads") config.model_threads = cli::parseInt(arg, value(), 1);
      else if (arg == "--protocol") config.protocol = value();
      else if (arg == "--urdf-dir") config.urdf_dir = value();
      else if (arg == "--no-physics") config.run_physics = false;
      else if (arg == "--at-predicted-width") config.open_fully = false;
      else if (arg == "--no-critic") config.use_critic = false;
      else if (arg == "--no-camera") config.use_camera = false;
      else if (arg == "--filter-collisions") config.filter_collisions = true;
      else if (arg == "--point-radius") config.point_radius = cli::parseDouble(arg, value(), 0.0);
      else if (arg == "--sampling-rounds") config.sampling_rounds = cli::parseInt(arg, value(), 1);
      else if (arg == "--refine-steps") config.refine_steps = cli::parseInt(arg, value(), 0);
      else if (arg == "--critic-perturbations") config.critic_perturbation.count = cli::parseInt(arg, value(), 0);
      else if (arg == "--perturbation-mm") config.critic_perturbation.translation = cli::parseDouble(arg, value(), 0.0) / 1000.0;
      else if (arg == "--perturbation-deg") config.critic_perturbation.rotation_deg = cli::parseDouble(arg, value(), 0.0);
      else if (arg == "-h" || arg == "--help") {
        usage(nullptr);
        return 0;
      }
      else return usage(("unknown argument " + arg).c_str());
    }
  } catch (const std::exception& e) {
    return usage(e.what());
  }
  if (config.model_dir.empty() || config.data_dir.empty() || config.out_dir.empty()) {
    return usage("--model, --data and --out are required");
  }
  if (sampler == "both") config.samplers = {"ldm", "vae"};
  else if (sampler == "ldm" || sampler == "vae") config.samplers = {sampler};
  else return usage(("--sampler must be vae, ldm or both, not " + sampler).c_str());

  try {
    // Unset ones come from the package's share directory (devel or install space).
    namespace paths = graspldm_ros::paths;
    if (config.urdf_dir.empty()) config.urdf_dir = paths::packagePath("urdf");
    if (config.protocol.empty()) config.protocol = paths::packagePath("config/tools/trial_protocol.yaml");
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

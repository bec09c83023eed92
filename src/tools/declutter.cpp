// declutter: the clutter-removal benchmark (VGN / GIGA / IGD protocol, docs/pick_pipeline.md) run in-process
// with clutter::DeclutterRunner — no ROS, deterministic, resumable; the LDM through
// generator::GraspGenerator, the generation service's core (clutter/generator_source.h).
//
//   declutter --method ldm --model DIR --scene packed,pile --rounds 100 --seeds 5 --noise dex
//             --sampling-rounds 9 --out results/ldm_n9
//   declutter --method baseline --scene packed --rounds 10 --seeds 2 --out results/baseline
//
// Options (each overrides config/declutter.yaml or --config FILE):
//   --method ldm|baseline   grasp source: the GraspLDM model or the geometric top-down baseline
//   --label NAME            method name in the records (default: ldm, ldm_nN for N > 1, baseline)
//   --model DIR             model directory (model.yaml + weights.pt), for --method ldm
//   --scene LIST            packed | pile | both comma-separated
//   --noise LIST            none dex lateral blur depth stereo (comma-separated)
//   --rounds R --seeds S    R rounds for each of the seeds 0 .. S-1
//   --objects N             objects per scene (5)
//   --gripper NAME          panda | widowx (ldm: the model's gripper)
//   --sampling-rounds N     ldm: N batches of --num-grasps per attempt, the best --num-grasps
//                           of them kept (generator::GraspGenerator, as the service samples)
//   --num-grasps K --steps T --sampler ddim|ddpm|vae --confidence C   ldm sampling
//   --temperature T         ldm: initial-noise scale of the sampler (default 0.5, as the generator)
//   --no-critic             ldm: rank by the VAE class head even when the model has a critic
//   --critic-perturbations K  ldm: critic averaged over K copies moved about the TCP
//   --threads N             torch threads (ldm)
//   --out DIR               attempts.csv, rounds.csv, summary.md/.csv, results.png (resumes)
//   --no-resume             start the output folder afresh
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "graspldm_ros/core/cli_numbers.h"
#include "graspldm_ros/clutter/declutter_runner.h"
#ifdef GRASPLDM_DECLUTTER_WITH_MODEL
#include "graspldm_ros/clutter/generator_source.h"
#include "graspldm_ros/model/grasp_ldm.h"
#endif

namespace clutter = graspldm_ros::clutter;
namespace core = graspldm_ros::core;
namespace cli = graspldm_ros::core::cli;

namespace {

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::string item;
  for (char c : s + ",") {
    if (c == ',') {
      if (!item.empty()) out.push_back(item);
      item.clear();
    } else {
      item += c;
    }
  }
  return out;
}

int usage(const char* why) {
  std::cerr
      << "declutter: " << why << "\n"
      << "usage: declutter [--config FILE] [--method ldm|baseline] [--model DIR] [--scene packed,pile]\n"
      << "       [--noise dex,...] [--rounds R] [--seeds S] [--objects N] [--gripper panda|widowx]\n"
      << "       [--sampling-rounds N] [--num-grasps K] [--steps T] [--sampler ddim|ddpm|vae]\n"
      << "       [--confidence C] [--temperature T] [--no-critic] [--critic-perturbations K]\n"
      << "       [--threads N] [--label NAME]\n"
      << "       [--target-selection height|confidence] [--out DIR] [--no-resume]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  auto value = [&](std::size_t& i) -> std::string {
    if (i + 1 >= args.size()) throw std::invalid_argument(args[i] + " needs a value");
    return args[++i];
  };
  try {
    std::string config_path = std::string(GRASPLDM_PACKAGE_DIR) + "/config/declutter.yaml";
    for (std::size_t i = 0; i < args.size(); ++i) {
      if (args[i] == "--config") config_path = cli::requireFile("--config", value(i));
    }
    // A missing file is an error (naming it), never the built-in defaults.
    clutter::DeclutterConfig config = clutter::DeclutterConfig::fromYaml(config_path);
    if (config.urdf_dir.empty()) config.urdf_dir = std::string(GRASPLDM_PACKAGE_DIR) + "/urdf";
    std::string method = "baseline", model_dir, label, sampler = "ddim";
    int sampling_rounds = 1, num_grasps = 100, steps = 10, threads = 1, perturbations = 0;
    double confidence = 0.0, temperature = 0.5;
    bool gripper_given = false, use_critic = true;
    for (std::size_t i = 0; i < args.size(); ++i) {
      const std::string& a = args[i];
      if (a == "--config")
        ++i;
      else if (a == "--method")
        method = value(i);
      else if (a == "--model")
        model_dir = value(i);
      else if (a == "--label")
        label = value(i);
      else if (a == "--scene")
        config.scenes = split(value(i));
      else if (a == "--noise")
        config.noises = split(value(i));
      else if (a == "--rounds")
        config.rounds = cli::parseInt(a, value(i), 1);
      else if (a == "--seeds") {
        config.seeds.clear();
        for (int s = 0, n = cli::parseInt(a, value(i), 1); s < n; ++s)
          config.seeds.push_back(static_cast<std::uint32_t>(s));
      } else if (a == "--objects")
        config.num_objects = cli::parseInt(a, value(i), 1);
      else if (a == "--gripper") {
        config.gripper = value(i);
        gripper_given = true;
      } else if (a == "--sampling-rounds")
        sampling_rounds = cli::parseInt(a, value(i), 1);
      else if (a == "--num-grasps")
        num_grasps = cli::parseInt(a, value(i), 1);
      else if (a == "--steps")
        steps = cli::parseInt(a, value(i), 1);
      else if (a == "--sampler")
        sampler = value(i);
      else if (a == "--confidence")
        confidence = cli::parseDouble(a, value(i));
      else if (a == "--temperature")
        temperature = cli::parseDouble(a, value(i), 0.0);
      else if (a == "--threads")
        threads = cli::parseInt(a, value(i), 1);
      else if (a == "--no-critic")
        use_critic = false;
      else if (a == "--critic-perturbations")
        perturbations = cli::parseInt(a, value(i), 0);
      else if (a == "--target-selection")
        config.planner.target_selection = value(i);
      else if (a == "--out")
        config.out_dir = value(i);
      else if (a == "--no-resume")
        config.resume = false;
      else if (a == "-h" || a == "--help")
        return usage("help");
      else
        return usage(("unknown option " + a).c_str());
    }
    if (sampling_rounds < 1) return usage("--sampling-rounds must be >= 1");
    if (perturbations < 0) return usage("--critic-perturbations must be >= 0");

    std::unique_ptr<clutter::GraspSource> source;
    if (method == "baseline") {
      config.baseline.table_height = 0.0;
      source = std::make_unique<clutter::TopDownBaseline>(config.baseline);
      config.method = label.empty() ? "baseline" : label;
    } else if (method == "ldm") {
#ifdef GRASPLDM_DECLUTTER_WITH_MODEL
      if (model_dir.empty()) return usage("--method ldm needs --model DIR");
      namespace model = graspldm_ros::model;
      namespace generator = graspldm_ros::generator;
      model::setNumThreads(threads);
      // The service's core and options (generator_node: its defaults with a request's fields).
      generator::GenerationOptions options;
      options.num_grasps = num_grasps;
      options.sampler = model::parseSampler(sampler);
      options.sampling_steps = steps;
      options.sampling_rounds = sampling_rounds;
      options.temperature = temperature;
      options.use_critic = use_critic;
      options.critic_perturbation.count = perturbations;
      options.confidence_threshold = confidence;
      std::shared_ptr<const model::GraspLdm> m = model::GraspLdm::load(model_dir);
      if (!gripper_given) config.gripper = m->info().gripper;
      if (config.gripper != m->info().gripper) {
        return usage(("the model is for the " + m->info().gripper + " gripper").c_str());
      }
      auto gen = std::make_shared<const generator::GraspGenerator>(
          m, core::GripperModel::load(config.gripper, config.urdf_dir));
      auto ldm = std::make_unique<clutter::GeneratorSource>(gen, options);
      source = std::move(ldm);
      config.method = !label.empty()        ? label
                      : sampling_rounds > 1 ? "ldm_n" + std::to_string(sampling_rounds)
                                            : "ldm";
#else
      (void)threads, (void)gripper_given, (void)num_grasps, (void)steps, (void)confidence, (void)temperature, (void)use_critic;
      return usage("this build has no GraspLDM model library (graspldm_model); use --method baseline");
#endif
    } else {
      return usage(("unknown --method " + method).c_str());
    }
    clutter::DeclutterRunner runner(config, *source);
    const std::vector<clutter::RoundRecord> records = runner.run(&std::cout);
    const auto table = clutter::makeResultsTable(clutter::computeMetrics(records));
    std::cout << "\n" << table.markdown();
    if (!config.out_dir.empty()) std::cout << "results in " << config.out_dir << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "declutter: " << e.what() << "\n";
    return 1;
  }
}

// declutter: the clutter-removal benchmark (VGN / GIGA / IGD protocol, DESIGN.md §9) run in-process
// with eval::DeclutterRunner — no ROS, deterministic, resumable.
//
//   declutter --method ldm --model DIR --scene packed,pile --rounds 100 --seeds 5 --noise dex
//             --sampling-rounds 9 --out results/ldm_n9
//   declutter --method baseline --scene packed --rounds 10 --seeds 2 --out results/baseline
//
// Options (each overrides config/tools/declutter.yaml or --config FILE):
//   --method ldm|baseline   grasp source: the GraspLDM model or the geometric top-down baseline
//   --label NAME            method name in the records (default: ldm, ldm_nN for N > 1, baseline)
//   --model DIR             model directory (model.yaml + weights.pt), for --method ldm
//   --scene LIST            packed | pile | both comma-separated
//   --noise LIST            none dex lateral blur depth stereo (comma-separated)
//   --rounds R --seeds S    R rounds for each of the seeds 0 .. S-1
//   --objects N             objects per scene (5)
//   --gripper NAME          panda | widowx (ldm: the model's gripper)
//   --sampling-rounds N     ldm: N batches of --num-grasps per attempt, pooled (IGD's N)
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
#include "graspldm_ros/eval/declutter_runner.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/model/grasp_ldm.h"

namespace eval = graspldm_ros::eval;
namespace core = graspldm_ros::core;
namespace cli = graspldm_ros::core::cli;
namespace paths = graspldm_ros::paths;

namespace {

namespace model = graspldm_ros::model;

/// GraspLDM as a grasp source: N sampling rounds of K grasps on the target cluster, pooled,
/// ranked by confidence, those below the threshold dropped.
class LdmSource : public eval::GraspSource {
 public:
  LdmSource(std::unique_ptr<model::GraspLdm> m, model::SampleOptions options, int rounds, double threshold)
      : model_(std::move(m)), options_(options), rounds_(rounds), threshold_(threshold) {}
  std::string name() const override { return "ldm"; }
  std::vector<core::Grasp> propose(const eval::GraspQuery& q) override {
    std::vector<core::Grasp> all;
    for (int r = 0; r < rounds_; ++r) {
      model::SampleOptions o = options_;
      o.seed = q.seed * 131u + static_cast<std::uint64_t>(r);
      o.camera = q.camera;
      for (core::Grasp& g : model_->generate(q.object.points, o).grasps) {
        if (g.confidence >= threshold_) all.push_back(std::move(g));
      }
    }
    std::stable_sort(all.begin(), all.end(),
                     [](const core::Grasp& a, const core::Grasp& b) { return a.confidence > b.confidence; });
    return all;
  }
  const model::ModelInfo& info() const { return model_->info(); }

 private:
  std::unique_ptr<model::GraspLdm> model_;
  model::SampleOptions options_;
  int rounds_;
  double threshold_;
};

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
    std::string config_path = paths::packagePath("config/tools/declutter.yaml");
    for (std::size_t i = 0; i < args.size(); ++i) {
      if (args[i] == "--config") config_path = cli::requireFile("--config", value(i));
    }
    // A missing file is an error (naming it), never the built-in defaults.
    eval::DeclutterConfig config = eval::DeclutterConfig::fromYaml(config_path);
    if (config.urdf_dir.empty()) config.urdf_dir = paths::packagePath("urdf");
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
        config.target_selection = value(i);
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

    std::unique_ptr<eval::GraspSource> source;
    if (method == "baseline") {
      config.baseline.table_height = 0.0;
      source = std::make_unique<eval::TopDownBaseline>(config.baseline);
      config.method = label.empty() ? "baseline" : label;
    } else if (method == "ldm") {
      if (model_dir.empty()) return usage("--method ldm needs --model DIR");
      model::setNumThreads(threads);
      model::SampleOptions options;
      options.num_grasps = num_grasps;
      options.sampler = model::parseSampler(sampler);
      options.steps = steps;
      options.temperature = temperature;
      options.use_critic = use_critic;
      options.critic_perturbation.count = perturbations;
      auto ldm =
          std::make_unique<LdmSource>(model::GraspLdm::load(model_dir), options, sampling_rounds, confidence);
      if (!gripper_given) config.gripper = ldm->info().gripper;
      if (config.gripper != ldm->info().gripper) {
        return usage(("the model is for the " + ldm->info().gripper + " gripper").c_str());
      }
      source = std::move(ldm);
      config.method = !label.empty()        ? label
                      : sampling_rounds > 1 ? "ldm_n" + std::to_string(sampling_rounds)
                                            : "ldm";
    } else {
      return usage(("unknown --method " + method).c_str());
    }
    eval::DeclutterRunner runner(config, *source);
    const std::vector<eval::RoundRecord> records = runner.run(&std::cout);
    const auto table = eval::makeResultsTable(eval::computeMetrics(records));
    std::cout << "\n" << table.markdown();
    if (!config.out_dir.empty()) std::cout << "results in " << config.out_dir << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "declutter: " << e.what() << "\n";
    return 1;
  }
}

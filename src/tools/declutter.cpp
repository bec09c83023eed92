// declutter: the clutter-removal benchmark (VGN / GIGA / IGD protocol, docs/pick_pipeline.md) run
// in-process with clutter::DeclutterRunner: no ROS, deterministic, resumable; the LDM through
// generator::GraspGenerator, the generation service's core (clutter/generator_source.h). `declutter
// --help` lists the options; each overrides config/tools/declutter.yaml (or --config FILE).
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "graspldm_ros/clutter/declutter_runner.h"
#include "graspldm_ros/clutter/generator_source.h"
#include "graspldm_ros/clutter/planar_source.h"
#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/generator/grasp_generation.h"
#include "graspldm_ros/model/grasp_ldm.h"
#include "graspldm_ros/planar/planar_candidates.h"
#include "graspldm_ros/sim/collision_shapes.h"

namespace clutter = graspldm_ros::clutter;
namespace core = graspldm_ros::core;
namespace cli = graspldm_ros::core::cli;
namespace paths = graspldm_ros::paths;
namespace generator = graspldm_ros::generator;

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

}  // namespace

int main(int argc, char** argv) {
  const auto start = std::chrono::steady_clock::now();
  cli::Parser cli("declutter",
                  "The clutter-removal benchmark run in-process: rounds of packed or piled scenes "
                  "cleared by a grasp source; every option overrides the config file.");
  cli.footer(
      "examples:\n"
      "  declutter --method baseline --scene packed --rounds 10 --seeds 2 --out results/baseline\n"
      "  declutter --method ldm --model DIR --scene packed,pile --rounds 100 --seeds 5 --noise "
      "dex\n"
      "            --sampling-rounds 9 --out results/ldm_n9\n"
      "  declutter --method planar --model models/planar/ggcnn2_panda --scene packed,pile "
      "--out results/planar");
  try {
    // The config's values are the defaults of the options, so it is read first.
    std::string config_path = cli::Parser::peek(argc, argv, "--config")
                                  .value_or(paths::packagePath("config/tools/declutter.yaml"));
    try {
      cli::requireFile("--config", config_path);
    } catch (const cli::BadValue& e) {
      return cli.fail(e.what());
    }
    // A missing file is an error (naming it), never the built-in defaults.
    clutter::DeclutterConfig config = clutter::DeclutterConfig::fromYaml(config_path);
    if (config.urdf_dir.empty()) config.urdf_dir = paths::packagePath("urdf");
    std::string method = "baseline", model_dir, label, sampler = "ddim";
    int sampling_rounds = generator::kServiceSamplingRounds, num_grasps = clutter::kPickNumGrasps,
        steps = 10, threads = 1, perturbations = 0;
    double confidence = 0.0, temperature = 0.5;
    bool use_critic = true, no_resume = false;
    auto join = [](const std::vector<std::string>& v) {
      std::string out;
      for (const auto& s : v) out += (out.empty() ? "" : ",") + s;
      return out;
    };
    cli.config(config_path,
               "benchmark config (scenes, protocol, baseline); its values are the defaults below");
    cli.add("--method", method,
            "grasp source: ldm (the GraspLDM model), planar (a planar network on the top "
            "camera's image) or baseline (geometric top-down)",
            "ldm|planar|baseline");
    cli.add("--label", label,
            "method name in the records (ldm at 2 sampling rounds, ldm_nN for N others, baseline "
            "when empty)",
            "NAME");
    cli.add("--model", model_dir,
            "model directory: --method ldm (model.yaml + weights.pt), --method planar "
            "(train_planar's config.yaml + weights.pt, or geometric)",
            "DIR");
    bool camera_given = false;
    cli.add(
        "--camera",
        [&](const std::string& v) {
          config.camera_view = v;
          camera_given = true;
        },
        "side (GIGA's side view) | top (straight down from top_camera_height above the "
        "workspace centre; planar's default)",
        "VIEW", config.camera_view);
    cli.add(
        "--scene", [&](const std::string& v) { config.scenes = split(v); },
        "scene types, comma-separated: packed, pile", "LIST", join(config.scenes));
    cli.add(
        "--noise", [&](const std::string& v) { config.noises = split(v); },
        "depth noise models, comma-separated: none dex lateral blur depth stereo", "LIST",
        join(config.noises));
    cli.add("--rounds", config.rounds, "rounds for each seed", 1);
    cli.add(
        "--seeds",
        [&](const std::string& v) {
          config.seeds.clear();
          for (int s = 0, n = cli::parseInt("--seeds", v, 1); s < n; ++s)
            config.seeds.push_back(static_cast<std::uint32_t>(s));
        },
        "run the seeds 0 .. S-1", "S", std::to_string(config.seeds.size()));
    cli.add("--objects", config.num_objects, "objects per scene", 1);
    cli.add("--object-set", config.object_set,
            "object set YAML (docs/simulation.md); empty = the built-in primitives", "FILE");
    cli.add("--object-root", config.object_root,
            "folder the object set's relative paths resolve against (default: the set's folder)",
            "DIR");
    bool gripper_given = false;
    cli.add(
        "--gripper",
        [&](const std::string& v) {
          config.gripper = v;
          gripper_given = true;
        },
        "panda | widowx (ldm: the model's gripper)", "NAME", config.gripper);
    cli.add("--sampling-rounds", sampling_rounds,
            "ldm: N batches of --num-grasps per attempt, the best --num-grasps kept (2: as the "
            "service samples)",
            1);
    cli.add("--num-grasps", num_grasps,
            "ldm: grasps per sampling round, and kept (200: as the pick pipeline asks)", 1);
    cli.add("--steps", steps, "ldm: denoising steps", 1);
    cli.add("--sampler", sampler, "ldm: sampler", "ddim|ddpm|vae");
    cli.add("--confidence", confidence, "ldm: grasps below this confidence are dropped");
    cli.add("--temperature", temperature, "ldm: initial-noise scale of the sampler", 0.0);
    cli.flag("--no-critic", use_critic,
             "ldm: rank by the VAE class head even when the model has a critic", false);
    cli.add("--critic-perturbations", perturbations,
            "ldm: critic averaged over K copies moved about the TCP", 0);
    cli.jobs(threads, "torch threads (ldm)").alias("--threads");
    cli.add("--target-selection", config.planner.target_selection, "which object is grasped next",
            "height|confidence");
    cli.add("--shape-cache", config.shape_cache_dir,
            "disk cache of the objects' convex decompositions: auto (~/.cache/graspldm_ros/shapes "
            "or $GRASPLDM_CACHE_DIR/shapes), none, or a folder",
            "DIR");
    cli.out(config.out_dir,
            "attempts.csv, rounds.csv, summary.md/.csv, results.png; resumes a run there");
    cli.resume(config.resume, "skip the rounds already recorded in --out (the default)");
    cli.flag("--no-resume", no_resume, "start the output folder afresh");
    cli.shard(config.shard,
              "only this shard of the rounds (K/N, or slurm: from the array task); join the "
              "shard folders with merge_declutter (docs/cluster.md)");
    if (const auto exit = cli.parse(argc, argv)) return *exit;
    if (no_resume) config.resume = false;

    std::unique_ptr<clutter::GraspSource> source;
    clutter::PlanarSource* planar_source = nullptr;
    if (method == "baseline") {
      config.baseline.table_height = 0.0;
      source = std::make_unique<clutter::TopDownBaseline>(config.baseline);
      config.method = label.empty() ? "baseline" : label;
    } else if (method == "ldm") {
      if (model_dir.empty()) return cli.fail("--method ldm needs --model DIR");
      namespace model = graspldm_ros::model;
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
        return cli.fail("the model is for the " + m->info().gripper + " gripper");
      }
      auto gen = std::make_shared<const generator::GraspGenerator>(
          m, core::GripperModel::load(config.gripper, config.urdf_dir));
      auto ldm = std::make_unique<clutter::GeneratorSource>(gen, options);
      source = std::move(ldm);
      config.method = !label.empty() ? label
                      : sampling_rounds != generator::kServiceSamplingRounds
                          ? "ldm_n" + std::to_string(sampling_rounds)
                          : "ldm";
    } else if (method == "planar") {
      if (model_dir.empty()) return cli.fail("--method planar needs --model DIR (or geometric)");
      if (!camera_given) config.camera_view = "top";
      if (config.camera_view != "top")
        return cli.fail("--method planar needs --camera top (the networks see top-down images)");
      graspldm_ros::model::setNumThreads(threads);
      clutter::PlanarSourceOptions options;
      options.image.window.size = config.planar.window_size;
      options.image.input_size = 320;
      options.image.max_grasps = config.planar.max_grasps;
      options.image.table_z = 0.0;
      options.image.wide_openings =
          graspldm_ros::planar::wideOpeningFromString(config.planar.wide_openings);
      options.image.quality_image = false;
      options.target_radius = config.planar.target_radius;
      graspldm_ros::planar::DenseCandidateOptions dense;
      dense.stride_px = config.planar.stride_px;
      dense.min_distance_px = config.planar.min_distance_px;
      dense.max_candidates = config.planar.max_grasps;
      // The geometric predictor has no Q map: its own candidates.
      auto predictor = graspldm_ros::planar::makeCandidatePredictor(
          model_dir, model_dir == "geometric" ? "peaks" : config.planar.candidates, dense);
      auto planar = std::make_unique<clutter::PlanarSource>(
          std::move(predictor), core::GripperModel::load(config.gripper, config.urdf_dir), options);
      planar_source = planar.get();
      source = std::move(planar);
      config.method = label.empty() ? "planar" : label;
    } else {
      return cli.fail("--method: expected ldm, planar or baseline, got '" + method + "'");
    }
    // Rows of one comparison tell the views apart.
    if (label.empty() && method != "planar" && config.camera_view == "top") config.method += "_top";
    if (!config.shard.isWhole() && config.out_dir.empty()) {
      return cli.fail("--shard needs --out (the shard's folder)");
    }
    clutter::DeclutterRunner runner(config, *source);
    if (planar_source) {
      runner.setObservationHook([planar_source](const clutter::DepthObservation& o) {
        graspldm_ros::planar::CameraImage image;
        image.depth = o.depth;
        image.intrinsics = o.intrinsics;
        image.target_from_camera = o.world_from_camera;
        planar_source->observe(image);
      });
    }
    {
      // What the start cost: the first start of a new object set decomposes its meshes (HACD,
      // minutes for scanned ones); later starts read them from the shape cache.
      const graspldm_ros::sim::SimWorld& world = runner.world();
      std::size_t cached = 0, decomposed = 0;
      for (const auto& spec : world.objectSet()) {
        const auto g = graspldm_ros::sim::objectGeometry(*spec.mesh, world.options().collision);
        if (g->method != "hacd") continue;
        ++(g->from_disk_cache ? cached : decomposed);
      }
      std::cout << "declutter: " << world.objectSet().size() << " object kinds ready after "
                << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
                << " s (HACD: " << cached << " from the shape cache, " << decomposed
                << " decomposed)" << std::endl;
    }
    if (!config.shard.isWhole()) {
      core::ShardRecord record{config.shard, {}};
      for (const clutter::RoundKey& key : runner.roundKeys()) {
        record.items.push_back(clutter::DeclutterRunner::shardKey(key));
      }
      core::writeShardRecord(config.out_dir, record);
    }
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

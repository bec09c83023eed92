// Latency of GraspLDM generation on ONE core: point encoder + DDIM (10 steps) + decoder for 100
// grasps, median and p95 over repeats, next to 1000-step ancestral DDPM in the same run; plus the
// model load time and the peak resident memory (getrusage ru_maxrss). With a critic in the model
// folder the rows include it (column "critic"); more rows time the same call without it and with
// the critic scoring 4 and 16 perturbed copies of every grasp.
//
//   bench_generation [MODEL_DIR] [--repeats N] [--grasps N] [--steps K] [--ddpm-repeats N]
//
// Without MODEL_DIR a randomly initialised model of the default architecture is saved to a
// temporary folder and loaded from there (latency does not depend on the weights).
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/model/grasp_ldm.h"
#include "graspldm_ros/model/training_data.h"

namespace {

using Clock = std::chrono::steady_clock;
namespace m = graspldm_ros::model;

double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double idx = p * (v.size() - 1);
  const auto lo = static_cast<std::size_t>(idx);
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (idx - lo);
}

struct Timings {
  std::vector<double> total, pre, enc, sample, dec, critic;
};

Timings run(const m::GraspLdm& model, const Eigen::Matrix3Xf& cloud, const m::SampleOptions& base,
            int repeats) {
  Timings t;
  for (int r = 0; r < repeats; ++r) {
    m::SampleOptions o = base;
    o.seed = base.seed + r;
    const auto start = Clock::now();
    const m::GenerationResult res = model.generate(cloud, o);
    t.total.push_back(msSince(start));
    t.pre.push_back(res.preprocess_ms);
    t.enc.push_back(res.encode_ms);
    t.sample.push_back(res.sample_ms);
    t.dec.push_back(res.decode_ms);
    t.critic.push_back(res.critic_ms);
  }
  return t;
}

void print(const std::string& name, const Timings& t) {
  std::printf(
      "%-14s total median %8.2f ms  p95 %8.2f ms | preprocess %.2f  encoder %.2f  "
      "sampling %.2f  decoder %.2f  critic %.2f (medians, ms)\n",
      name.c_str(), percentile(t.total, 0.5), percentile(t.total, 0.95), percentile(t.pre, 0.5),
      percentile(t.enc, 0.5), percentile(t.sample, 0.5), percentile(t.dec, 0.5),
      percentile(t.critic, 0.5));
}

}  // namespace

int main(int argc, char** argv) {
  std::string model_dir;
  int repeats = 30, grasps = 100, steps = 10, ddpm_repeats = 3;
  graspldm_ros::core::cli::Parser cli(
      "bench_generation",
      "Timings of GraspLdm::generate on one core (an untrained model when "
      "no MODEL_DIR is given).");
  cli.positional("MODEL_DIR", model_dir, "model directory (an untrained model when empty)");
  cli.add("--repeats", repeats, "timed DDIM/VAE calls", 1);
  cli.add("--grasps", grasps, "grasps per call", 1);
  cli.add("--steps", steps, "denoising steps", 1);
  cli.add("--ddpm-repeats", ddpm_repeats, "timed DDPM calls", 0);
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  m::setNumThreads(1);  // the target is one core
  try {
    std::string dir = model_dir;
    std::string temp;
    if (dir.empty()) {
      temp = (std::filesystem::temp_directory_path() /
              ("bench_generation_" + std::to_string(::getpid())))
                 .string();
      m::GraspLdm::createUntrained(m::ModelConfig{}, 0)->save(temp);
      dir = temp;
    }
    const auto load_start = Clock::now();
    const auto model = m::GraspLdm::load(dir);
    const double load_ms = msSince(load_start);
    if (!temp.empty()) std::filesystem::remove_all(temp);
    const m::ModelInfo& info = model->info();
    // A partial view of a box on the table (~600–1000 points, like a perception object cloud).
    const Eigen::Matrix3Xf cloud = m::makeToyTrainingSet(1, 0, 1, 10, 5).train[0].views[0].points;
    std::printf("model: %s (%s; %lld parameters, %d points, latent %d, T = %d)\n",
                model_dir.empty() ? "random default architecture" : model_dir.c_str(),
                info.description.c_str(), static_cast<long long>(info.num_parameters),
                info.num_points, info.grasp_latent_dim, info.diffusion_steps);
    std::printf("cloud: %ld points; %d grasps per call; 1 thread\n",
                static_cast<long>(cloud.cols()), grasps);
    std::printf("load: %.1f ms\n", load_ms);

    m::SampleOptions o;
    o.num_grasps = grasps;
    o.steps = steps;
    run(*model, cloud, o, 3);  // warm-up (allocator, OpenBLAS buffers)
    const Timings ddim = run(*model, cloud, o, repeats);
    print("ddim-" + std::to_string(steps), ddim);
    if (info.has_critic) {
      o.use_critic = false;
      print("  no critic", run(*model, cloud, o, repeats));
      o.use_critic = true;
      // The critic under execution noise (SampleOptions::critic_perturbation): its cost grows
      // with the copies scored, the rest of the call does not.
      for (int copies : {4, 16}) {
        o.critic_perturbation.count = copies;
        print("  + " + std::to_string(copies) + " copies", run(*model, cloud, o, repeats));
      }
      o.critic_perturbation.count = 0;
    }
    o.sampler = m::Sampler::kVae;
    print("vae (no diff.)", run(*model, cloud, o, repeats));
    if (ddpm_repeats > 0) {
      o.sampler = m::Sampler::kDdpm;
      const Timings ddpm = run(*model, cloud, o, ddpm_repeats);
      print("ddpm-" + std::to_string(info.diffusion_steps), ddpm);
      std::printf("ddpm / ddim total latency: %.1fx\n",
                  percentile(ddpm.total, 0.5) / percentile(ddim.total, 0.5));
    }
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    std::printf("peak memory (ru_maxrss): %.1f MiB\n", usage.ru_maxrss / 1024.0);
  } catch (const std::exception& e) {
    std::cerr << "bench_generation: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

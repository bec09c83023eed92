// Latency of GraspLDM generation on ONE core: point encoder + DDIM (10 steps) + decoder for 100
// grasps, median and p95 over repeats, next to 1000-step ancestral DDPM in the same run; plus the
// model load time and the peak resident memory (getrusage ru_maxrss). With a critic in the model
// folder the rows include it (column "critic"); more rows time the same call without it, two
// sampling rounds in one call (what the generator service does by default: best 100 of 200), and
// the critic scoring 4 and 16 perturbed copies of every grasp.
//
// Every row is timed for the fused forward (the default) and for the libtorch reference forward
// (SampleOptions::reference_forward: the implementation before it, one full call per round),
// call by call in turn so that both see the same machine load; the ratio of the medians follows.
// Besides the wall time, each call's thread CPU time ("cpu": what the call itself ran, without
// the time other processes held the core). The load average is printed before and after.
//
//   bench_generation [MODEL_DIR] [--repeats N] [--grasps N] [--steps K] [--ddpm-repeats N]
//
// Without MODEL_DIR a randomly initialised model of the default architecture is saved to a
// temporary folder and loaded from there (latency does not depend on the weights).
#include <sys/resource.h>
#include <time.h>
#include <cstdlib>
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

/// CPU time of the calling thread: on a shared machine the wall time of a call also counts the
/// time other processes held the core, this does not.
double threadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

struct Timings {
  std::vector<double> total, cpu, pre, enc, sample, dec, critic;
  void add(const m::GenerationResult& res, double ms, double cpu_ms) {
    total.push_back(ms);
    cpu.push_back(cpu_ms);
    pre.push_back(res.preprocess_ms);
    enc.push_back(res.encode_ms);
    sample.push_back(res.sample_ms);
    dec.push_back(res.decode_ms);
    critic.push_back(res.critic_ms);
  }
};

/// `repeats` calls of each option set in turn (seed + r); one Timings per set.
std::vector<Timings> run(const m::GraspLdm& model, const Eigen::Matrix3Xf& cloud,
                         const std::vector<m::SampleOptions>& sets, int repeats) {
  std::vector<Timings> t(sets.size());
  for (int r = 0; r < repeats; ++r) {
    for (std::size_t k = 0; k < sets.size(); ++k) {
      m::SampleOptions o = sets[k];
      o.seed = sets[k].seed + r;
      for (auto& s : o.round_seeds) s += r;
      const auto start = Clock::now();
      const double cpu_start = threadCpuMs();
      const m::GenerationResult res = model.generate(cloud, o);
      t[k].add(res, msSince(start), threadCpuMs() - cpu_start);
    }
  }
  return t;
}

void print(const std::string& name, const Timings& t) {
  std::printf(
      "%-22s total median %8.2f ms  p95 %8.2f ms  cpu %7.2f ms | preprocess %.2f  encoder %.2f  "
      "sampling %.2f  decoder %.2f  critic %.2f (medians, ms)\n",
      name.c_str(), percentile(t.total, 0.5), percentile(t.total, 0.95), percentile(t.cpu, 0.5),
      percentile(t.pre, 0.5), percentile(t.enc, 0.5), percentile(t.sample, 0.5),
      percentile(t.dec, 0.5), percentile(t.critic, 0.5));
}

/// The fused forward and the reference for `o`, in turn; both rows and the ratio of medians.
double compare(const m::GraspLdm& model, const Eigen::Matrix3Xf& cloud, const std::string& name,
               m::SampleOptions o, int repeats) {
  m::SampleOptions reference = o;
  reference.reference_forward = true;
  const std::vector<Timings> t = run(model, cloud, {o, reference}, repeats);
  print(name, t[0]);
  print("  reference (libtorch)", t[1]);
  const double ratio = percentile(t[1].total, 0.5) / percentile(t[0].total, 0.5);
  std::printf("  speed-up %.2fx wall, %.2fx cpu (reference / fused, medians)\n", ratio,
              percentile(t[1].cpu, 0.5) / percentile(t[0].cpu, 0.5));
  return ratio;
}

void printLoad(const char* when) {
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) == 3)
    std::printf("load average %s: %.2f %.2f %.2f\n", when, load[0], load[1], load[2]);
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

    printLoad("at start");
    m::SampleOptions o;
    o.num_grasps = grasps;
    o.steps = steps;
    o.temperature = 0.5;  // the generator's default
    m::SampleOptions warm = o;
    warm.reference_forward = true;
    run(*model, cloud, {o, warm}, 3);  // warm-up (allocator, BLAS buffers, oneDNN kernels)
    compare(*model, cloud, "ddim-" + std::to_string(steps), o, repeats);
    if (info.has_critic) {
      o.use_critic = false;
      compare(*model, cloud, "  no critic", o, repeats);
      o.use_critic = true;
    }
    // Two rounds in one call: the service default (best 100 of 200 by the critic).
    m::SampleOptions two = o;
    two.round_seeds = {o.seed, o.seed + 1000003};
    compare(*model, cloud, "2 rounds (service)", two, repeats);
    if (info.has_critic) {
      // The critic under execution noise (SampleOptions::critic_perturbation): its cost grows
      // with the copies scored, the rest of the call does not.
      for (int copies : {4, 16}) {
        o.critic_perturbation.count = copies;
        compare(*model, cloud, "  + " + std::to_string(copies) + " copies", o,
                std::max(1, repeats / (copies / 2)));
      }
      o.critic_perturbation.count = 0;
    }
    o.sampler = m::Sampler::kVae;
    compare(*model, cloud, "vae (no diff.)", o, repeats);
    if (ddpm_repeats > 0) {
      m::SampleOptions ddim = o;
      ddim.sampler = m::Sampler::kDdim;
      o.sampler = m::Sampler::kDdpm;
      const std::vector<Timings> t = run(*model, cloud, {o, ddim}, ddpm_repeats);
      print("ddpm-" + std::to_string(info.diffusion_steps), t[0]);
      std::printf("ddpm / ddim total latency: %.1fx\n",
                  percentile(t[0].total, 0.5) / percentile(t[1].total, 0.5));
    }
    printLoad("at end");
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    std::printf("peak memory (ru_maxrss): %.1f MiB\n", usage.ru_maxrss / 1024.0);
  } catch (const std::exception& e) {
    std::cerr << "bench_generation: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

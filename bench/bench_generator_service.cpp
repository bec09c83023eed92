// bench_generator_service: round-trip time of generator_node's ~generate_grasps (target: 100
// grasps in ≤ 30 ms on one core), and the same core call in-process for comparison.
//
//   # against a running node (docs/generator.md):
//   roslaunch graspldm_ros generator.launch &
//   rosrun graspldm_ros bench_generator_service [--service /generator/generate_grasps]
//   # in-process, no ROS master:
//   rosrun graspldm_ros bench_generator_service --in-process [--model DIR] [--jobs 1]
//   # the same round trip against a second node running the libtorch reference forward
//   # (~reference_forward true), called in turn with the first one:
//   rosrun graspldm_ros bench_generator_service --baseline-service /baseline/generate_grasps
//
// In-process, every row is timed for the fused forward and for the reference forward
// (GenerationOptions::reference_forward: one libtorch call per round), call by call in turn;
// the ratio of the medians and the load average are printed.
// Common options (--help lists them): --iterations 50, --warmup 3, --num-grasps 100, --steps 10,
// --rounds N (service: default 0 = the node's ~sampling_rounds; in-process: default rows for 1 and
// 2), --filter (with filter_collisions against the object's own cloud + table). The object is the
// visible surface of a 6 × 4 × 10 cm box (≈ 1600 points, the size of a perception cluster). Prints
// median and p95.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <ros/ros.h>

#include "graspldm_ros/GenerateGrasps.h"
#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/generator/grasp_generation.h"
#include "graspldm_ros/ros/cloud_conversions.h"
#include "graspldm_ros/core/package_paths.h"
#include "../test/support/box_cloud.h"

namespace gen = graspldm_ros::generator;

namespace {

Eigen::Matrix3Xf boxCloud() { return graspldm_ros::test_support::tableBoxCloud(); }

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double rank = p * (v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(rank));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (rank - lo) * (v[hi] - v[lo]);
}

void printLoad(const char* when) {
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) == 3)
    std::printf("load average %s: %.2f %.2f %.2f\n", when, load[0], load[1], load[2]);
}

void print(const std::string& what, const std::vector<double>& ms) {
  std::printf("%-34s n=%zu  median %7.2f ms  p95 %7.2f ms  min %7.2f ms\n", what.c_str(), ms.size(),
              percentile(ms, 0.5), percentile(ms, 0.95), percentile(ms, 0.0));
}

struct Options {
  bool in_process = false, filter = false;
  std::string service = "/generator/generate_grasps";
  std::string baseline_service;  ///< "" = none; else called in turn with `service`
  std::string model;             ///< "" = the package's models/panda
  int iterations = 50, warmup = 3, num_grasps = 100, steps = 10, threads = 1;
  int rounds = 0;  ///< service: 0 = the node's ~sampling_rounds; in-process: 0 = both 1 and 2
};

int runService(const Options& o) {
  ros::NodeHandle nh;
  std::vector<std::string> names{o.service};
  if (!o.baseline_service.empty()) names.push_back(o.baseline_service);
  std::vector<ros::ServiceClient> clients;
  for (const std::string& name : names) {
    clients.push_back(nh.serviceClient<graspldm_ros::GenerateGrasps>(name, true));
    if (!clients.back().waitForExistence(ros::Duration(30.0))) {
      std::cerr << "no service " << name << " (start: roslaunch graspldm_ros generator.launch)\n";
      return 1;
    }
  }
  graspldm_ros::GenerateGrasps srv;
  std_msgs::Header header;
  header.frame_id = "world";
  srv.request.cloud = graspldm_ros::conversions::toPointCloud2(boxCloud(), header);
  srv.request.object_id = -1;
  srv.request.num_grasps = o.num_grasps;
  srv.request.sampling_steps = o.steps;
  srv.request.filter_collisions = o.filter;
  srv.request.sampling_rounds = o.rounds;
  printLoad("at start");
  std::vector<std::vector<double>> round_trip(names.size()), model_ms(names.size());
  for (int i = 0; i < o.warmup + o.iterations; ++i) {
    for (std::size_t k = 0; k < clients.size(); ++k) {
      srv.request.seed = i;
      const auto start = std::chrono::steady_clock::now();
      if (!clients[k].call(srv) || !srv.response.success) {
        std::cerr << names[k] << ": call failed: " << srv.response.message << "\n";
        return 1;
      }
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count();
      if (i < o.warmup) continue;
      round_trip[k].push_back(ms);
      model_ms[k].push_back(1000.0 * srv.response.generation_time);
    }
  }
  std::printf(
      "service %s, %d grasps, %d DDIM steps, sampling rounds %s, %zu-point cloud%s "
      "(persistent connection)\n",
      o.service.c_str(), o.num_grasps, o.steps,
      o.rounds > 0 ? std::to_string(o.rounds).c_str() : "(node default)",
      static_cast<std::size_t>(srv.request.cloud.width) * srv.request.cloud.height,
      o.filter ? ", filter_collisions" : "");
  for (std::size_t k = 0; k < names.size(); ++k) {
    print(k == 0 ? "round trip" : "round trip, " + names[k], round_trip[k]);
    print("  of which in the model", model_ms[k]);
  }
  if (names.size() == 2)
    std::printf("baseline / service round trip: %.2fx (medians)\n",
                percentile(round_trip[1], 0.5) / percentile(round_trip[0], 0.5));
  printLoad("at end");
  std::printf("target: median <= 30 ms on one core (node ~threads 1)\n");
  return 0;
}

int runInProcess(const Options& o) {
  const std::string model_dir =
      o.model.empty() ? graspldm_ros::paths::packagePath("models/panda") : o.model;
  graspldm_ros::model::setNumThreads(o.threads);
  auto model = std::shared_ptr<const graspldm_ros::model::GraspLdm>(
      graspldm_ros::model::GraspLdm::load(model_dir));
  const gen::GraspGenerator generator(
      model, graspldm_ros::core::GripperModel::load(model->info().gripper,
                                                    graspldm_ros::paths::packagePath("urdf")));
  const Eigen::Matrix3Xf cloud = boxCloud();
  gen::GenerationOptions options;
  options.num_grasps = o.num_grasps;
  options.sampling_steps = o.steps;
  options.filter_collisions = o.filter;
  options.obstacles.points = cloud;
  options.obstacles.table = Eigen::Vector4d(0, 0, 1, 0);
  std::printf(
      "in-process GraspGenerator::generate, model %s, %d thread(s), %d grasps, %d DDIM "
      "steps, %ld-point cloud%s\n",
      model_dir.c_str(), o.threads, o.num_grasps, o.steps, static_cast<long>(cloud.cols()),
      o.filter ? ", collision filter" : "");
  // Interleaved, so that every setting sees the same machine load: each round count with the
  // fused forward and with the reference forward.
  const std::vector<int> rounds =
      o.rounds > 0 ? std::vector<int>{o.rounds} : std::vector<int>{1, 2};
  const std::size_t rows = 2 * rounds.size();
  std::vector<std::vector<double>> total(rows), model_ms(rows), filter_ms(rows), cpu_ms(rows);
  // Thread CPU time of each call: on a shared machine the wall time also counts the time other
  // processes held the core.
  const auto cpu_now = [] {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
  };
  printLoad("at start");
  for (int i = 0; i < o.warmup + o.iterations; ++i) {
    for (std::size_t r = 0; r < rows; ++r) {
      options.seed = i;
      options.sampling_rounds = rounds[r / 2];
      options.reference_forward = r % 2 == 1;
      const auto start = std::chrono::steady_clock::now();
      const double cpu_start = cpu_now();
      const gen::GenerationOutput out = generator.generate(cloud, options);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count();
      if (i < o.warmup) continue;
      total[r].push_back(ms);
      cpu_ms[r].push_back(cpu_now() - cpu_start);
      model_ms[r].push_back(out.model_ms);
      filter_ms[r].push_back(out.filter_ms);
    }
  }
  for (std::size_t r = 0; r < rows; ++r) {
    print("core call, " + std::to_string(rounds[r / 2]) + " sampling round(s)" +
              (r % 2 ? ", reference" : ""),
          total[r]);
    print("  of which in the model", model_ms[r]);
    if (o.filter) print("  of which collision filter", filter_ms[r]);
    print("  thread cpu time", cpu_ms[r]);
    if (r % 2 == 1)
      std::printf("  reference / fused: %.2fx wall, %.2fx cpu (medians)\n",
                  percentile(total[r], 0.5) / percentile(total[r - 1], 0.5),
                  percentile(cpu_ms[r], 0.5) / percentile(cpu_ms[r - 1], 0.5));
  }
  if (rounds.size() == 2)
    std::printf("2 rounds / 1 round (fused): %.2fx (median)\n",
                percentile(total[2], 0.5) / percentile(total[0], 0.5));
  printLoad("at end");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  graspldm_ros::core::cli::Parser cli("bench_generator_service",
                                      "Round-trip time of generator_node's ~generate_grasps (100 "
                                      "grasps in <= 30 ms on one core), or the "
                                      "same core call in-process; prints median and p95.");
  cli.flag("--in-process", o.in_process, "time the core call in-process (no ROS master)");
  cli.flag("--filter", o.filter, "with filter_collisions against the object's own cloud + table");
  cli.add("--service", o.service, "service called", "NAME");
  cli.add("--baseline-service", o.baseline_service,
          "a second service (e.g. a node with ~reference_forward true) called in turn", "NAME");
  cli.add("--model", o.model, "in-process: model directory", "DIR");
  cli.add("--iterations", o.iterations, "timed calls", 1);
  cli.add("--warmup", o.warmup, "untimed calls first", 0);
  cli.add("--num-grasps", o.num_grasps, "grasps per call", 1);
  cli.add("--steps", o.steps, "denoising steps", 1);
  cli.add("--rounds", o.rounds,
          "sampling rounds (service: 0 = the node's; in-process: 0 = rows for 1 and 2)", 0);
  cli.jobs(o.threads, "in-process: torch threads").alias("--threads");
  // ROS remappings (__name:=..., topic:=...) are ros::init's.
  std::vector<std::string> args;
  ros::removeROSArgs(argc, argv, args);
  args.erase(args.begin());
  if (const auto exit = cli.parse(args)) return *exit;
  try {
    if (o.in_process) return runInProcess(o);
    ros::init(argc, argv, "bench_generator_service", ros::init_options::AnonymousName);
    return runService(o);
  } catch (const std::exception& e) {
    std::cerr << "bench_generator_service: " << e.what() << "\n";
    return 1;
  }
}

// Throughput of the analytic grasp quality library, in grasps per second on one core
// (items_per_second). The evaluator labels ~2000 grasps per object, on meshes of up to ~50k
// triangles, so these are the numbers that decide whether labelling is interactive.
//
// Hull methods: every quality benchmark runs with the fast hull (method 0, the default) and
// with qhull (method 1); the summary printed after the table gives both rates for the same
// wrench sets and their ratio, in CPU time of this thread (robust to a busy machine).
//
// Grasps: random orientations with the TCP jittered ±5 mm around the object centre and an
// opening of 8 cm (Panda), so nearly every grasp finds both contacts (the expensive case).
#include <cstdio>
#include <ctime>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "graspldm_ros/quality/contacts.h"
#include "graspldm_ros/quality/grasp_quality.h"
#include "graspldm_ros/quality/grasp_wrench_space.h"
#include "../test/quality/quality_test_meshes.h"

namespace {

using namespace graspldm_ros::quality;
using graspldm_ros::quality::test::TestMesh;

TestMesh meshFor(int id) {
  switch (id) {
    case 0:
      return test::makeBox(Eigen::Vector3d(0.02, 0.03, 0.04));  // 12 triangles
    case 1:
      return test::makeIcosphere(4, 0.03);  // 5120
    case 2:
      return test::makeUvSphere(50, 100, 0.03);  // 9800 (~10k)
    case 3:
      return test::makeIcosphere(5, 0.03);  // 20480
    default:
      return test::makeUvSphere(112, 224, 0.03);  // 49728 (~50k)
  }
}

std::vector<Eigen::Isometry3d> randomGrasps(int n) {
  std::mt19937 rng(42);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> jitter(-0.005, 0.005);
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < n; ++i) {
    const Eigen::Quaterniond q =
        Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = q.toRotationMatrix();
    const Eigen::Vector3d tcp(jitter(rng), jitter(rng), jitter(rng));
    pose.translation() = tcp - pose.linear().col(2) * 0.1034;
    poses.push_back(pose);
  }
  return poses;
}

void setLabel(benchmark::State& state, const ContactFinder& finder) {
  state.SetLabel(std::to_string(finder.numTriangles()) + " triangles");
}

void BM_Contacts(benchmark::State& state) {
  const TestMesh mesh = meshFor(static_cast<int>(state.range(0)));
  const ContactFinder finder(mesh.vertices, mesh.triangles);
  const std::vector<Eigen::Isometry3d> grasps = randomGrasps(512);
  std::size_t i = 0;
  int found = 0;
  for (auto _ : state) {
    const GraspContacts c = finder.findContacts(grasps[i++ % grasps.size()], 0.08);
    found += c.found();
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["found_frac"] =
      static_cast<double>(found) / static_cast<double>(state.iterations());
  setLabel(state, finder);
}
BENCHMARK(BM_Contacts)->DenseRange(0, 4);

// Same without the parity (start-inside) test, to show what it costs.
void BM_ContactsNoParity(benchmark::State& state) {
  const TestMesh mesh = meshFor(static_cast<int>(state.range(0)));
  const ContactFinder finder(mesh.vertices, mesh.triangles);
  const std::vector<Eigen::Isometry3d> grasps = randomGrasps(512);
  ContactParams params;
  params.reject_start_inside = false;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(finder.findContacts(grasps[i++ % grasps.size()], 0.08, params));
  }
  state.SetItemsProcessed(state.iterations());
  setLabel(state, finder);
}
BENCHMARK(BM_ContactsNoParity)->Arg(2)->Arg(4);

HullMethod methodFor(int id) { return id == 0 ? HullMethod::kFast : HullMethod::kQhull; }

// Contacts + antipodal test + L1 GWS + epsilon + volume: one full label. Args: mesh, method.
void BM_GraspQuality(benchmark::State& state) {
  const TestMesh mesh = meshFor(static_cast<int>(state.range(0)));
  const ContactFinder finder(mesh.vertices, mesh.triangles);
  const Eigen::Vector3d com = Eigen::Vector3d::Zero();
  const double rho = torqueScale(mesh.vertices, com);
  const std::vector<Eigen::Isometry3d> grasps = randomGrasps(512);
  QualityParams params;
  params.hull_method = methodFor(static_cast<int>(state.range(1)));
  std::size_t i = 0;
  int closure = 0;
  for (auto _ : state) {
    const GraspQuality q =
        evaluateGraspQuality(finder, grasps[i++ % grasps.size()], 0.08, com, rho, params);
    closure += q.force_closure;
    benchmark::DoNotOptimize(q);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["fc_frac"] =
      static_cast<double>(closure) / static_cast<double>(state.iterations());
  setLabel(state, finder);
}
BENCHMARK(BM_GraspQuality)->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1}});

// The same with QualityParams::hull_only_if_antipodal (no volume for non-antipodal grasps).
void BM_GraspQualitySkipHull(benchmark::State& state) {
  const TestMesh mesh = meshFor(static_cast<int>(state.range(0)));
  const ContactFinder finder(mesh.vertices, mesh.triangles);
  const Eigen::Vector3d com = Eigen::Vector3d::Zero();
  const double rho = torqueScale(mesh.vertices, com);
  const std::vector<Eigen::Isometry3d> grasps = randomGrasps(512);
  QualityParams params;
  params.hull_only_if_antipodal = true;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        evaluateGraspQuality(finder, grasps[i++ % grasps.size()], 0.08, com, rho, params));
  }
  state.SetItemsProcessed(state.iterations());
  setLabel(state, finder);
}
BENCHMARK(BM_GraspQualitySkipHull)->Arg(0)->Arg(2);

// The wrench hull alone (2 soft contacts × (8 edges + 2 torsion) = 20 wrenches in 6-D).
// Arg: method.
void BM_WrenchHull(benchmark::State& state) {
  const std::vector<WrenchContact> contacts = {
      {Eigen::Vector3d(0.02, 0.001, 0.002), Eigen::Vector3d(-1, 0.05, 0), Eigen::Vector3d::UnitZ()},
      {Eigen::Vector3d(-0.02, 0.0, -0.001), Eigen::Vector3d(1, 0, 0.03), Eigen::Vector3d::UnitZ()}};
  WrenchSpaceParams params;
  params.torsional_friction = 2.0 / 3.0 * 0.5 * 0.005;
  params.hull_method = methodFor(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        graspWrenchSpaceQuality(contacts, Eigen::Vector3d::Zero(), 0.05, params));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_WrenchHull)->Arg(0)->Arg(1);

// One-off cost per object: building the BVH.
void BM_BuildBvh(benchmark::State& state) {
  const TestMesh mesh = meshFor(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    ContactFinder finder(mesh.vertices, mesh.triangles);
    benchmark::DoNotOptimize(finder);
  }
  state.SetLabel(std::to_string(mesh.triangles.cols()) + " triangles");
}
BENCHMARK(BM_BuildBvh)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond);

double threadSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Evaluations per CPU second of `run(i)` over `n` items, repeated for at least `seconds`.
template <typename Run>
double ratePerSecond(int n, double seconds, Run run) {
  const double start = threadSeconds();
  long count = 0;
  double elapsed = 0.0;
  do {
    for (int i = 0; i < n; ++i) run(i);
    count += n;
    elapsed = threadSeconds() - start;
  } while (elapsed < seconds);
  return static_cast<double>(count) / elapsed;
}

void printRates(const char* what, double fast, double qhull) {
  std::printf("%-58s fast %8.0f /s   qhull %7.0f /s   ratio %5.1f\n", what, fast, qhull,
              fast / qhull);
}

// Both hull methods on the same inputs: the wrench sets of 512 random grasps on the
// 10k-triangle sphere (hull only), and the full label on that sphere and on the box.
void printSummary() {
  std::printf("\nSummary (thread CPU time, one core):\n");
  for (int mesh_id : {2, 0}) {
    const TestMesh mesh = meshFor(mesh_id);
    const ContactFinder finder(mesh.vertices, mesh.triangles);
    const Eigen::Vector3d com = Eigen::Vector3d::Zero();
    const double rho = torqueScale(mesh.vertices, com);
    const std::vector<Eigen::Isometry3d> grasps = randomGrasps(512);
    QualityParams params;
    WrenchSpaceParams wp;
    wp.friction = params.friction;
    wp.torsional_friction = 2.0 / 3.0 * params.friction * params.soft_contact_radius;
    std::vector<Matrix6Xd> sets;
    for (const Eigen::Isometry3d& g : grasps) {
      const GraspContacts c = finder.findContacts(g, 0.08);
      if (c.found()) sets.push_back(contactWrenches(wrenchContacts(c, g), com, rho, wp));
    }
    const std::string name =
        std::to_string(finder.numTriangles()) + "-triangle " + (mesh_id == 0 ? "box" : "sphere");
    if (!sets.empty()) {
      double rate[2];
      for (int m = 0; m < 2; ++m) {
        rate[m] = ratePerSecond(static_cast<int>(sets.size()), 0.5, [&](int i) {
          benchmark::DoNotOptimize(wrenchHullQuality(sets[i], methodFor(m)));
        });
      }
      printRates(("wrench hull only (" + name + " grasps)").c_str(), rate[0], rate[1]);
    }
    double rate[2];
    for (int m = 0; m < 2; ++m) {
      QualityParams p = params;
      p.hull_method = methodFor(m);
      rate[m] = ratePerSecond(static_cast<int>(grasps.size()), 0.5, [&](int i) {
        benchmark::DoNotOptimize(evaluateGraspQuality(finder, grasps[i], 0.08, com, rho, p));
      });
    }
    printRates(("full grasp quality (" + name + ")").c_str(), rate[0], rate[1]);
  }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  printSummary();
  return 0;
}

// Checks per second of the FCL gripper collision checker on the shared ACRONYM Mug: the 2000
// stored grasps at the pre-grasp opening (0.08 m), one check per iteration, single thread
// unless named otherwise. items_per_second = checks/s.
#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/core/mesh.h"
#include "graspldm_ros/data/acronym_file.h"
#include "graspldm_ros/quality/gripper_collision.h"
#include "graspldm_ros/core/package_paths.h"

#ifndef GRASPLDM_SHARED_DIR
#error "GRASPLDM_SHARED_DIR must be defined (the shared data folder)"
#endif

namespace {

using namespace graspldm_ros;

struct Fixture {
  Fixture() : checker(core::GripperModel::load("panda", graspldm_ros::paths::packagePath("urdf"))) {
    const std::string root = std::string(GRASPLDM_SHARED_DIR) + "/data/acronym";
    const data::AcronymGrasps file =
        data::readAcronym(root + "/Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903.h5");
    mesh = core::Mesh::load(file.object.meshPath(root), file.object.scale);
    for (const auto& m : file.transforms) {
      core::Grasp g;
      g.pose = core::isometryFromMatrix(m);
      g.width = 0.08;
      grasps.push_back(g);
    }
    // ~2000 points sampled on the surface, area-weighted, fixed seed.
    const auto& v = mesh.vertices();
    const auto& t = mesh.triangles();
    std::vector<double> area(static_cast<size_t>(t.cols()));
    for (Eigen::Index j = 0; j < t.cols(); ++j) {
      area[static_cast<size_t>(j)] =
          (v.col(t(1, j)) - v.col(t(0, j))).cross(v.col(t(2, j)) - v.col(t(0, j))).norm();
    }
    std::mt19937 rng(1);
    std::discrete_distribution<int> pick(area.begin(), area.end());
    std::uniform_real_distribution<double> u(0, 1);
    cloud.resize(3, 2000);
    for (int i = 0; i < cloud.cols(); ++i) {
      const int j = pick(rng);
      double a = u(rng), b = u(rng);
      if (a + b > 1) {
        a = 1 - a;
        b = 1 - b;
      }
      cloud.col(i) = v.col(t(0, j)) + a * (v.col(t(1, j)) - v.col(t(0, j))) +
                     b * (v.col(t(2, j)) - v.col(t(0, j)));
    }
    table_height = mesh.boundingBox().min().z();
  }
  quality::GripperCollisionChecker checker;
  core::Mesh mesh;
  std::vector<core::Grasp> grasps;
  Eigen::Matrix3Xd cloud;
  double table_height = 0.0;
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

void run(benchmark::State& state, const quality::CollisionScene& scene,
         const quality::CheckOptions& options = quality::CheckOptions()) {
  const Fixture& f = fixture();
  std::size_t i = 0, colliding = 0, checks = 0;
  for (auto _ : state) {
    const auto r = f.checker.check(f.grasps[i], scene, 0.08, options);
    colliding += r.in_collision ? 1 : 0;
    ++checks;
    benchmark::DoNotOptimize(r.in_collision);
    i = (i + 1) % f.grasps.size();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));
  state.counters["colliding_share"] = checks ? static_cast<double>(colliding) / checks : 0.0;
}

quality::CollisionScene mugScene(bool table) {
  const Fixture& f = fixture();
  quality::CollisionScene scene;
  scene.addMesh("mug", f.mesh);
  if (table) scene.addTable(f.table_height);
  return scene;
}

void BM_Mug(benchmark::State& state) { run(state, mugScene(false)); }
void BM_MugTable(benchmark::State& state) { run(state, mugScene(true)); }

void BM_MugFirstContactOnly(benchmark::State& state) {
  quality::CheckOptions o;
  o.first_contact_only = true;
  run(state, mugScene(false), o);
}

void BM_MugDistance(benchmark::State& state) {
  quality::CheckOptions o;
  o.compute_distance = true;
  run(state, mugScene(false), o);
}

void cloudBench(benchmark::State& state, quality::PointCloudMode mode, bool table) {
  const Fixture& f = fixture();
  quality::CollisionScene scene;
  quality::PointCloudOptions o;
  o.mode = mode;
  scene.addPointCloud("cloud", f.cloud, 0.002, o);
  if (table) scene.addTable(f.table_height);
  run(state, scene);
}

void BM_CloudPoints2000(benchmark::State& state) {
  cloudBench(state, quality::PointCloudMode::kPoints, false);
}
void BM_CloudOcTree2000(benchmark::State& state) {
  if (!quality::fclHasOctomap()) {
    state.SkipWithError("FCL without octomap");
    return;
  }
  cloudBench(state, quality::PointCloudMode::kOcTree, false);
}
void BM_CloudPoints2000Table(benchmark::State& state) {
  cloudBench(state, quality::PointCloudMode::kPoints, true);
}

void BM_MugApproach(benchmark::State& state) {
  const Fixture& f = fixture();
  const quality::CollisionScene scene = mugScene(false);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto r = f.checker.checkApproach(f.grasps[i], scene, 0.08);
    benchmark::DoNotOptimize(r.path_in_collision);
    i = (i + 1) % f.grasps.size();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()));  // approach checks (11 poses)
}

void BM_MugBatch2000(benchmark::State& state) {
  const Fixture& f = fixture();
  const quality::CollisionScene scene = mugScene(false);
  for (auto _ : state) {
    const auto r = f.checker.checkBatch(f.grasps, scene, 0.08, quality::CheckOptions(),
                                        static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(r.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * f.grasps.size()));
}

void BM_BuildMugScene(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(mugScene(false));
}
void BM_BuildOcTree2000(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) {
    quality::CollisionScene scene;
    scene.addPointCloud("cloud", f.cloud, 0.002);
    benchmark::DoNotOptimize(scene);
  }
}

}  // namespace

BENCHMARK(BM_Mug);
BENCHMARK(BM_MugTable);
BENCHMARK(BM_MugFirstContactOnly);
BENCHMARK(BM_MugDistance);
BENCHMARK(BM_CloudOcTree2000);
BENCHMARK(BM_CloudPoints2000);
BENCHMARK(BM_CloudPoints2000Table);
BENCHMARK(BM_MugApproach);
BENCHMARK(BM_MugBatch2000)->Arg(1)->Arg(2)->UseRealTime();
BENCHMARK(BM_BuildMugScene)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BuildOcTree2000)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();

// The benchmark's LDM source (clutter::GeneratorSource) and the generation service's core
// (generator::GraspGenerator, called as generator_node calls it for a GenerateGrasps request:
// its defaults with the request's fields applied, the request's seed, the camera position)
// give identical grasps for the same seed and request, on a target of a rendered clutter scene.
// With the shipped models/panda; skips, naming the folder, while it has no model.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>

#include "../support/observed_pick_scene.h"
#include "graspldm_ros/clutter/generator_source.h"
#include "graspldm_ros/model/grasp_ldm.h"

namespace graspldm_ros::clutter {
namespace {

const std::string kModelDir = GRASPLDM_MODEL_DIR;

PickScene observe() { return test_support::observePickScene("packed", 7, 5); }

bool sameGrasps(const std::vector<core::Grasp>& a, const std::vector<core::Grasp>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].pose.matrix() != b[i].pose.matrix()) return false;  // bit for bit
    if (a[i].width != b[i].width || a[i].confidence != b[i].confidence) return false;
  }
  return true;
}

TEST(GeneratorSource, SameSeedAndRequestGiveTheServicesGrasps) {
  if (!std::filesystem::exists(kModelDir + "/model.yaml"))
    GTEST_SKIP() << "no model in " << kModelDir;
  model::setNumThreads(1);
  std::shared_ptr<const model::GraspLdm> m = model::GraspLdm::load(kModelDir);
  auto gen = std::make_shared<const generator::GraspGenerator>(
      m, core::GripperModel::load(m->info().gripper, GRASPLDM_URDF_DIR));
  const PickScene scene = observe();
  ASSERT_FALSE(scene.targets.empty());

  // The service: generator_node's defaults (config/nodes/generator.yaml: 2 sampling rounds) and a
  // request as pick_executor_node sends it (the pick's 200 grasps; rounds, steps and threshold
  // default).
  generator::GenerationOptions node_defaults;
  node_defaults.sampling_rounds = generator::kServiceSamplingRounds;
  const generator::GenerationOptions service = generator::applyRequest(
      node_defaults, {kPickNumGrasps, 0, 0, 0.0}, generator::RequestLimits{});
  EXPECT_EQ(service.sampling_rounds, 2);
  EXPECT_EQ(service.num_grasps, 200);
  // The benchmark's source with the declutter tool's settings (--num-grasps 200, --steps 10,
  // --sampling-rounds 2, temperature 0.5, critic on).
  generator::GenerationOptions bench;
  bench.num_grasps = kPickNumGrasps;
  bench.sampling_steps = 10;
  bench.sampling_rounds = generator::kServiceSamplingRounds;
  bench.temperature = 0.5;
  GeneratorSource source(gen, bench);
  const core::GripperModel gripper = gen->gripper();

  for (std::uint64_t seed : {3u, 41u}) {
    const GraspQuery q{scene.targets.front(), scene, gripper, seed};
    const std::vector<core::Grasp> from_bench = source.propose(q);
    generator::GenerationOptions request = service;
    request.seed = static_cast<std::int64_t>(seed);
    request.camera = scene.camera;  // the node looks the camera up in tf
    const std::vector<core::Grasp> from_service =
        gen->generate(scene.targets.front().points, request).grasps;
    ASSERT_FALSE(from_bench.empty());
    EXPECT_EQ(from_bench.size(), from_service.size());
    EXPECT_TRUE(sameGrasps(from_bench, from_service)) << "seed " << seed;
  }
  // Another seed samples other grasps (the comparison above can fail).
  const std::vector<core::Grasp> a =
      source.propose(GraspQuery{scene.targets.front(), scene, gripper, 3});
  const std::vector<core::Grasp> b =
      source.propose(GraspQuery{scene.targets.front(), scene, gripper, 4});
  EXPECT_FALSE(sameGrasps(a, b));
}

}  // namespace
}  // namespace graspldm_ros::clutter

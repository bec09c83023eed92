// GraspLDM as the benchmark's grasp source, through the generation service's own core: each
// query is one generator::GraspGenerator::generate call on the target's cloud with the query's
// seed and the camera position, i.e. what generator_node runs for a GenerateGrasps request with
// that seed (its defaults with the request's fields applied, generator::applyRequest). The same
// seed and request therefore give the same grasps in the benchmark and through the service
// (test/clutter/test_generator_source.cpp checks it).
//
// filter_collisions in the options (off in the benchmark: the planner's screen checks the
// approach path against the same points) filters against the scene's obstacles and the table,
// as the service does against the scene cloud.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "graspldm_ros/clutter/pick_planner.h"
#include "graspldm_ros/generator/grasp_generation.h"

namespace graspldm_ros::clutter {

class GeneratorSource : public GraspSource {
 public:
  /// `options`: every generation setting but the seed, the camera and the obstacles, which come
  /// from each query. Throws std::invalid_argument for a null generator.
  GeneratorSource(std::shared_ptr<const generator::GraspGenerator> generator,
                  generator::GenerationOptions options);
  std::string name() const override { return "ldm"; }
  /// The generator's grasps, best first; throws generator::GenerationError for a cloud the
  /// model cannot use (the planner counts that as no grasp).
  std::vector<core::Grasp> propose(const GraspQuery& query) override;
  /// The options of one query: seed = query.seed, camera = the scene's.
  generator::GenerationOptions optionsFor(const GraspQuery& query) const;

  const generator::GraspGenerator& generator() const { return *generator_; }

 private:
  std::shared_ptr<const generator::GraspGenerator> generator_;
  generator::GenerationOptions options_;
};

}  // namespace graspldm_ros::clutter

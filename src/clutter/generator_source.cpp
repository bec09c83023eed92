#include "graspldm_ros/clutter/generator_source.h"

#include <stdexcept>
#include <utility>

namespace graspldm_ros::clutter {

GeneratorSource::GeneratorSource(std::shared_ptr<const generator::GraspGenerator> generator,
                                 generator::GenerationOptions options)
    : generator_(std::move(generator)), options_(std::move(options)) {
  if (!generator_) throw std::invalid_argument("GeneratorSource needs a generator");
  generator::validateOptions(options_);
}

generator::GenerationOptions GeneratorSource::optionsFor(const GraspQuery& query) const {
  generator::GenerationOptions o = options_;
  // GenerateGrasps' seed is an int64 (< 0 = random): the query's seed as the service gets it.
  o.seed = static_cast<std::int64_t>(query.seed & 0x7fffffffffffffffULL);
  o.camera = query.scene.camera;
  if (o.filter_collisions) {
    o.obstacles.points = query.scene.obstacles.cast<float>();
    o.obstacles.table = Eigen::Vector4d(0.0, 0.0, 1.0, -query.scene.table_height);
  }
  return o;
}

std::vector<core::Grasp> GeneratorSource::propose(const GraspQuery& query) {
  return generator_->generate(query.target.points, optionsFor(query)).grasps;
}

}  // namespace graspldm_ros::clutter

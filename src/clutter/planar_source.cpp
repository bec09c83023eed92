#include "graspldm_ros/clutter/planar_source.h"

#include <stdexcept>

namespace graspldm_ros::clutter {
PlanarSource::PlanarSource(std::unique_ptr<planar::PlanarPredictor> predictor,
                           const core::GripperModel& gripper, PlanarSourceOptions options)
    : detector_(std::move(predictor), planar::gripperRange(gripper), options.image),
      options_(options),
      tcp_depth_(gripper.tcpDepth()) {
  if (!(options_.target_radius > 0.0))
    throw std::invalid_argument("planar source: target_radius must be > 0");
}

void PlanarSource::observe(const planar::CameraImage& image) {
  grasps_.clear();
  last_ = detector_.detect(image);  // throws for a tilted camera: a config error, not a round's
  for (const planar::ImageGrasp& g : last_.grasps) grasps_.push_back(g.grasp);
}

std::vector<core::Grasp> PlanarSource::propose(const GraspQuery& query) {
  const std::size_t t = static_cast<std::size_t>(&query.target - query.scene.targets.data());
  return graspsOnTarget(grasps_, query.scene.targets, t, tcp_depth_, options_.target_radius);
}

}  // namespace graspldm_ros::clutter

// A clutter scene as the benchmark sees it, for tests of the pick planner and its grasp sources:
// the simulated world's scene rendered from the benchmark's side view, back-projected and
// segmented by the perception (no noise).
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspldm_ros/clutter/pick_planner.h"
#include "graspldm_ros/perception/depth_to_cloud.h"
#include "graspldm_ros/perception/object_segmentation.h"
#include "graspldm_ros/sim/pinhole_camera.h"
#include "graspldm_ros/sim/sim_world.h"

namespace graspldm_ros::test_support {

inline clutter::PickScene observePickScene(const std::string& type, std::uint32_t seed,
                                           int objects) {
  sim::SimWorld world;
  world.reset(type, seed, objects);
  const sim::Workspace& ws = world.workspace();
  const Eigen::Isometry3d camera_from_world =
      sim::SphereViewpoint::gigaSideView(ws.origin, ws.size).cameraFromWorld();
  const Eigen::Isometry3f world_from_camera = camera_from_world.inverse().cast<float>();
  const sim::CameraIntrinsics intrinsics;
  cv::Mat depth;
  world.renderDepth(camera_from_world, intrinsics, depth);
  Eigen::Matrix3Xf cloud;
  perception::DepthToCloud(intrinsics).convert(depth, cloud, &world_from_camera);
  perception::SegmentationParams sp;
  sp.setCameraOrigin(world_from_camera.translation());
  const perception::SegmentationResult seg = perception::segmentObjects(cloud, sp);
  clutter::PickScene scene;
  scene.table_height = world.options().table_height;
  scene.camera = world_from_camera.translation().cast<double>();
  scene.obstacles = perception::allObjectPoints(seg).cast<double>();
  for (const auto& o : seg.objects) scene.targets.push_back({o.id, o.points, o.bbox_max.z(), ""});
  return scene;
}

}  // namespace graspldm_ros::test_support

// A planar grasp rectangle from its five numbers, for the planar tests.
#pragma once

#include "graspldm_ros/planar/planar_grasp.h"

namespace graspldm_ros::test_support {

inline planar::PlanarGrasp rect(double x, double y, double angle, double width, double jaw) {
  planar::PlanarGrasp g;
  g.x = x;
  g.y = y;
  g.angle = angle;
  g.width = width;
  g.jaw = jaw;
  return g;
}

}  // namespace graspldm_ros::test_support

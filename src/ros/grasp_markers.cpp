#include "graspldm_ros/ros/grasp_markers.h"

#include <geometry_msgs/Point.h>

namespace graspldm_ros::conversions {

namespace {

geometry_msgs::Point toPoint(const Eigen::Vector3d& v) {
  geometry_msgs::Point p;
  p.x = v.x();
  p.y = v.y();
  p.z = v.z();
  return p;
}

}  // namespace

visualization_msgs::MarkerArray graspMarkers(const std::vector<core::Grasp>& grasps,
                                             const generator::OutlineDimensions& outline,
                                             const std_msgs::Header& header, double line_width) {
  visualization_msgs::MarkerArray markers;
  visualization_msgs::Marker clear;
  clear.header = header;
  clear.action = visualization_msgs::Marker::DELETEALL;
  markers.markers.push_back(clear);
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    visualization_msgs::Marker m;
    m.header = header;
    m.ns = "grasps";
    m.id = static_cast<int>(i);
    m.type = visualization_msgs::Marker::LINE_LIST;
    m.action = visualization_msgs::Marker::ADD;
    m.pose.orientation.w = 1.0;
    m.scale.x = line_width;
    const Eigen::Vector3f c = generator::confidenceColour(grasps[i].confidence);
    m.color.r = c.x();
    m.color.g = c.y();
    m.color.b = c.z();
    m.color.a = 1.0f;
    for (const auto& [a, b] : generator::gripperOutline(grasps[i], outline)) {
      m.points.push_back(toPoint(a));
      m.points.push_back(toPoint(b));
    }
    markers.markers.push_back(m);
  }
  return markers;
}

}  // namespace graspldm_ros::conversions

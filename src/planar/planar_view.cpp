#include "graspldm_ros/planar/planar_view.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace graspldm_ros::planar {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

Eigen::Vector3d PlanarView::pixelToCamera(double u, double v, double depth) const {
  return sim::backProject(intrinsics, u, v, depth);
}

Eigen::Vector3d PlanarView::pixelToWorld(double u, double v, double depth) const {
  return worldFromCamera() * pixelToCamera(u, v, depth);
}

Eigen::Vector2d PlanarView::worldToPixel(const Eigen::Vector3d& world) const {
  return sim::project(intrinsics, camera_from_world * world);
}

double PlanarView::depthOf(const Eigen::Vector3d& world) const {
  return (camera_from_world * world).z();
}

std::optional<Eigen::Vector3d> PlanarView::pixelOnPlane(double u, double v, double world_z) const {
  const Eigen::Isometry3d world_from_camera = worldFromCamera();
  const Eigen::Vector3d origin = world_from_camera.translation();
  const Eigen::Vector3d ray = world_from_camera.linear() * sim::pixelRay(intrinsics, u, v);
  if (std::abs(ray.z()) < 1e-12) return std::nullopt;
  const double t = (world_z - origin.z()) / ray.z();
  if (!(t > 0.0)) return std::nullopt;
  return origin + t * ray;
}

PlanarView PlanarView::cropped(int x0, int y0, int crop_w, int crop_h, int out_w, int out_h) const {
  if (crop_w <= 0 || crop_h <= 0 || out_w <= 0 || out_h <= 0) {
    throw std::invalid_argument("PlanarView::cropped: sizes must be > 0");
  }
  PlanarView out = *this;
  const double sx = static_cast<double>(out_w) / crop_w;
  const double sy = static_cast<double>(out_h) / crop_h;
  out.intrinsics.width = out_w;
  out.intrinsics.height = out_h;
  out.intrinsics.fx = intrinsics.fx * sx;
  out.intrinsics.fy = intrinsics.fy * sy;
  // Pixel centres at integers: u_out = (u_crop + 0.5) s − 0.5 (what cv::resize samples).
  out.intrinsics.cx = (intrinsics.cx - x0 + 0.5) * sx - 0.5;
  out.intrinsics.cy = (intrinsics.cy - y0 + 0.5) * sy - 0.5;
  return out;
}

Eigen::Isometry3d topDownCameraFromWorld(const Eigen::Vector3d& target, double height,
                                         const Eigen::Vector3d& x_axis) {
  if (!(height > 0.0)) throw std::invalid_argument("topDownCameraFromWorld: height must be > 0");
  Eigen::Vector3d x(x_axis.x(), x_axis.y(), 0.0);
  if (x.norm() < 1e-9) throw std::invalid_argument("topDownCameraFromWorld: x_axis is vertical");
  x.normalize();
  const Eigen::Vector3d z = -Eigen::Vector3d::UnitZ();  // optical axis looks down
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  world_from_camera.linear().col(0) = x;
  world_from_camera.linear().col(1) = y;
  world_from_camera.linear().col(2) = z;
  world_from_camera.translation() = target + Eigen::Vector3d(0.0, 0.0, height);
  return world_from_camera.inverse();
}

double medianDepth(const cv::Mat& depth, double u, double v, int window) {
  if (depth.empty() || depth.type() != CV_32FC1) return kNaN;
  if (!std::isfinite(u) || !std::isfinite(v)) return kNaN;
  const int cu = static_cast<int>(std::lround(u)), cv_ = static_cast<int>(std::lround(v));
  const int half = std::max(0, window / 2);
  std::vector<float> values;
  values.reserve(static_cast<std::size_t>((2 * half + 1) * (2 * half + 1)));
  for (int r = cv_ - half; r <= cv_ + half; ++r) {
    if (r < 0 || r >= depth.rows) continue;
    const float* row = depth.ptr<float>(r);
    for (int c = cu - half; c <= cu + half; ++c) {
      if (c < 0 || c >= depth.cols) continue;
      if (std::isfinite(row[c]) && row[c] > 0.0f) values.push_back(row[c]);
    }
  }
  if (values.empty()) return kNaN;
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  double m = values[mid];
  if (values.size() % 2 == 0) {
    const float lower =
        *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
    m = 0.5 * (m + lower);
  }
  return m;
}

double depthScale(const cv::Mat& depth, const PlanarView& view) {
  if (depth.empty() || depth.type() != CV_32FC1) return 1.0;
  std::vector<double> ratios;
  const auto add = [&](int c, int r) {
    const float d = depth.at<float>(r, c);
    if (!std::isfinite(d) || d <= 0.0f) return;
    const auto table = view.pixelOnPlane(c, r, view.table_z);
    if (!table) return;
    const double expected = view.depthOf(*table);
    if (expected > 0.0) ratios.push_back(d / expected);
  };
  const int w = depth.cols, h = depth.rows;
  for (int k = 0; k < 2 && k < h && k < w; ++k) {
    for (int c = 0; c < w; c += 2) {
      add(c, k);
      add(c, h - 1 - k);
    }
    for (int r = 0; r < h; r += 2) {
      add(k, r);
      add(w - 1 - k, r);
    }
  }
  if (ratios.empty()) return 1.0;
  const auto mid = ratios.begin() + static_cast<std::ptrdiff_t>(ratios.size() / 2);
  std::nth_element(ratios.begin(), mid, ratios.end());
  return *mid;
}

double surfaceHeight(const cv::Mat& depth, double u, double v, const PlanarView& view,
                     const GraspHeightRule& rule, double scale) {
  double d = medianDepth(depth, u, v, rule.window);
  if (!std::isfinite(d)) return kNaN;
  if (rule.correct_depth_scale && scale > 0.0) d /= scale;
  return view.pixelToWorld(u, v, d).z();
}

double graspTcpHeight(const cv::Mat& depth, double u, double v, const PlanarView& view,
                      const GraspHeightRule& rule) {
  return graspTcpHeight(depth, u, v, view, rule,
                        rule.correct_depth_scale ? depthScale(depth, view) : 1.0);
}

double graspTcpHeight(const cv::Mat& depth, double u, double v, const PlanarView& view,
                      const GraspHeightRule& rule, double scale) {
  const double floor_z = view.table_z + rule.min_tcp_height;
  const double s = surfaceHeight(depth, u, v, view, rule, scale);
  if (!std::isfinite(s)) {
    // No depth at all: only the table can be assumed (the centre's ray must reach it).
    return view.pixelOnPlane(u, v, view.table_z) ? floor_z : kNaN;
  }
  // Never deeper than half the height seen: the fingers close at the middle of a low object
  // (a sphere at its equator) and grasp_depth below the top of a tall one.
  const double depth_below =
      std::min({rule.grasp_depth, rule.max_depth, 0.5 * std::max(0.0, s - view.table_z)});
  return std::max(s - depth_below, floor_z);
}

double maxGraspDepth(const core::GripperModel& gripper) {
  return std::max(0.0, gripper.palmClearance() - kPalmMargin);
}

GraspHeightRule forGripper(GraspHeightRule rule, const core::GripperModel& gripper) {
  rule.max_depth = std::min(rule.max_depth, maxGraspDepth(gripper));
  return rule;
}

double metresToPixels(const PlanarView& view, double metres, double distance) {
  return metres * view.intrinsics.fx / distance;
}

double pixelsToMetres(const PlanarView& view, double pixels, double distance) {
  return pixels * distance / view.intrinsics.fx;
}

Eigen::Vector3d closingDirection(const PlanarView& view, double u, double v, double angle,
                                 double world_z) {
  // Two points one pixel apart along the image direction, on the TCP's horizontal plane.
  const auto a = view.pixelOnPlane(u, v, world_z);
  const auto b = view.pixelOnPlane(u + std::cos(angle), v + std::sin(angle), world_z);
  if (!a || !b) return Eigen::Vector3d::Constant(kNaN);
  Eigen::Vector3d d = *b - *a;
  d.z() = 0.0;
  const double n = d.norm();
  if (!(n > 1e-12)) return Eigen::Vector3d::Constant(kNaN);
  return d / n;
}

TopDownGrasp toTopDown(const PlanarGrasp& grasp, const cv::Mat& depth, const PlanarView& view,
                       double tcp_depth, const GraspHeightRule& rule) {
  TopDownGrasp out;
  if (!std::isfinite(grasp.x) || !std::isfinite(grasp.y) || !std::isfinite(grasp.angle) ||
      !std::isfinite(grasp.width) || !(grasp.width >= 0.0)) {
    out.problem = "rectangle has NaN or a negative width";
    return out;
  }
  const double scale = rule.correct_depth_scale ? depthScale(depth, view) : 1.0;
  out.surface_z = surfaceHeight(depth, grasp.x, grasp.y, view, rule, scale);
  const double tcp_z = graspTcpHeight(depth, grasp.x, grasp.y, view, rule, scale);
  if (!std::isfinite(tcp_z)) {
    out.problem = "no depth at the centre and its ray misses the table";
    return out;
  }
  const auto tcp = view.pixelOnPlane(grasp.x, grasp.y, tcp_z);
  if (!tcp) {
    out.problem = "the centre's ray does not reach the grasp height";
    return out;
  }
  const Eigen::Vector3d x = closingDirection(view, grasp.x, grasp.y, grasp.angle, tcp_z);
  if (!x.allFinite()) {
    out.problem = "no closing direction at the centre";
    return out;
  }
  const Eigen::Vector3d z = -Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d y = z.cross(x);
  out.tcp = *tcp;
  out.tcp_distance = view.depthOf(*tcp);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear().col(0) = x;
  pose.linear().col(1) = y;
  pose.linear().col(2) = z;
  pose.translation() = *tcp - tcp_depth * z;  // base tcp_depth above the TCP
  out.grasp.pose = pose;
  out.grasp.width = pixelsToMetres(view, grasp.width, out.tcp_distance);
  out.grasp.confidence = grasp.score;
  out.valid = true;
  return out;
}

PlanarGrasp fromTopDown(const core::Grasp& grasp, const PlanarView& view, double tcp_depth,
                        double jaw_metres) {
  const Eigen::Vector3d tcp = grasp.pose.translation() + tcp_depth * grasp.pose.linear().col(2);
  const Eigen::Vector3d x = grasp.pose.linear().col(0);
  const Eigen::Vector2d c = view.worldToPixel(tcp);
  const Eigen::Vector2d e = view.worldToPixel(tcp + 0.01 * x);
  const double distance = view.depthOf(tcp);
  PlanarGrasp out;
  out.x = c.x();
  out.y = c.y();
  out.angle = canonicalAngle(std::atan2(e.y() - c.y(), e.x() - c.x()));
  out.width = metresToPixels(view, grasp.width, distance);
  out.jaw = metresToPixels(view, jaw_metres, distance);
  out.score = grasp.confidence;
  return out;
}

}  // namespace graspldm_ros::planar

#include "graspldm_ros/sim/pinhole_camera.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace graspldm_ros::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string describe(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return out.str();
}

}  // namespace

void CameraIntrinsics::validate() const {
  std::ostringstream problems;
  if (width <= 0 || height <= 0)
    problems << " size " << width << "x" << height << " is not positive;";
  if (!(std::isfinite(fx) && fx > 0.0)) problems << " fx = " << fx << " is not a positive number;";
  if (!(std::isfinite(fy) && fy > 0.0)) problems << " fy = " << fy << " is not a positive number;";
  if (!std::isfinite(cx)) problems << " cx = " << cx << " is not finite;";
  if (!std::isfinite(cy)) problems << " cy = " << cy << " is not finite;";
  const std::string text = problems.str();
  if (!text.empty()) throw std::invalid_argument("invalid camera intrinsics:" + text);
}

Eigen::Matrix3d CameraIntrinsics::matrix() const {
  Eigen::Matrix3d k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

Eigen::Vector2d project(const CameraIntrinsics& intrinsics, const Eigen::Vector3d& point_camera) {
  if (!point_camera.allFinite() || !(point_camera.z() > 0.0)) {
    throw std::invalid_argument("project: point " + describe(point_camera) +
                                " is not in front of the camera (needs finite values and z > 0)");
  }
  return {intrinsics.cx + intrinsics.fx * point_camera.x() / point_camera.z(),
          intrinsics.cy + intrinsics.fy * point_camera.y() / point_camera.z()};
}

Eigen::Vector3d pixelRay(const CameraIntrinsics& intrinsics, double u, double v) {
  return {(u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fy, 1.0};
}

Eigen::Vector3d backProject(const CameraIntrinsics& intrinsics, double u, double v, double depth) {
  return depth * pixelRay(intrinsics, u, v);
}

Eigen::Isometry3d lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up) {
  if (!eye.allFinite() || !target.allFinite() || !up.allFinite()) {
    throw std::invalid_argument("lookAt: eye " + describe(eye) + ", target " + describe(target) +
                                " and up " + describe(up) + " must be finite");
  }
  const Eigen::Vector3d view = target - eye;
  if (view.norm() < 1e-12) {
    throw std::invalid_argument("lookAt: eye and target coincide at " + describe(eye));
  }
  const Eigen::Vector3d forward = view.normalized();
  const Eigen::Vector3d right_raw = forward.cross(up);
  if (up.norm() < 1e-12 || right_raw.norm() < 1e-9 * up.norm()) {
    throw std::invalid_argument("lookAt: up " + describe(up) +
                                " is zero or parallel to the view direction " + describe(forward));
  }
  const Eigen::Vector3d right = right_raw.normalized();
  const Eigen::Vector3d down = forward.cross(right);  // optical y points down in the image

  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  world_from_camera.linear().col(0) = right;
  world_from_camera.linear().col(1) = down;
  world_from_camera.linear().col(2) = forward;
  world_from_camera.translation() = eye;
  return world_from_camera.inverse();
}

Eigen::Vector3d SphereViewpoint::eye() const {
  if (!centre.allFinite() || !std::isfinite(polar) || !std::isfinite(azimuth) ||
      !std::isfinite(radius) || radius <= 0.0) {
    std::ostringstream msg;
    msg << "SphereViewpoint: needs a finite centre and angles and radius > 0 (centre "
        << describe(centre) << ", radius " << radius << ", polar " << polar << ", azimuth "
        << azimuth << ")";
    throw std::invalid_argument(msg.str());
  }
  const double s = std::sin(polar);
  return centre +
         radius * Eigen::Vector3d(s * std::cos(azimuth), s * std::sin(azimuth), std::cos(polar));
}

Eigen::Isometry3d SphereViewpoint::cameraFromWorld() const {
  const Eigen::Vector3d position = eye();
  const Eigen::Vector3d forward = (centre - position).normalized();
  // forward × +z, normalised, is (−sin φ, cos φ, 0) whenever sin θ > 0; using it directly keeps
  // the pose continuous through θ = 0 (straight down), where the cross product vanishes.
  // (For sin θ < 0, i.e. θ outside [0, π], the cross product points the other way.)
  const double side = std::sin(polar) < 0.0 ? -1.0 : 1.0;
  const Eigen::Vector3d right(-side * std::sin(azimuth), side * std::cos(azimuth), 0.0);
  const Eigen::Vector3d down = forward.cross(right);

  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  world_from_camera.linear().col(0) = right;
  world_from_camera.linear().col(1) = down.normalized();
  world_from_camera.linear().col(2) = forward;
  world_from_camera.translation() = position;
  return world_from_camera.inverse();
}

SphereViewpoint SphereViewpoint::gigaSideView(const Eigen::Vector3d& workspace_origin,
                                              double size) {
  SphereViewpoint view;
  view.centre = workspace_origin + Eigen::Vector3d(size / 2.0, size / 2.0, size / 3.0);
  view.radius = 2.0 * size;
  view.polar = kPi / 3.0;
  view.azimuth = -kPi / 2.0;
  return view;
}

SphereViewpoint SphereViewpoint::vgnView(double azimuth, const Eigen::Vector3d& workspace_origin,
                                         double size) {
  SphereViewpoint view;
  view.centre = workspace_origin + Eigen::Vector3d(size / 2.0, size / 2.0, 0.0);
  view.radius = 2.0 * size;
  view.polar = kPi / 6.0;
  view.azimuth = azimuth;
  return view;
}

}  // namespace graspldm_ros::sim

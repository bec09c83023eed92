// A planar (top-down) grasp as a rectangle in a depth image: the parametrisation of the Jacquard
// and Cornell datasets and of the planar grasp-map networks (GG-CNN, GR-ConvNet, UNet).
//
// Conventions (docs/planar.md):
//  * pixels follow sim/pinhole_camera.h: (x, y) = (column, row), pixel centres at integers;
//  * `angle` is the direction of the closing axis in the image, (cos θ, sin θ) in (column, row),
//    i.e. measured from the image's +x axis towards its +y axis (clockwise on screen, since rows
//    grow downwards). This is Jacquard's θ (its grasps.txt stores it in degrees). A grasp is the
//    same grasp at θ and θ + π; canonicalAngle() maps it to [−π/2, π/2);
//  * `width` is the opening: the rectangle's length along the closing axis, in pixels;
//  * `jaw` is the jaw size: the rectangle's extent across the closing axis, in pixels.
// ROS-free on purpose.
#ifndef GRASPLDM_ROS_PLANAR_PLANAR_GRASP_H
#define GRASPLDM_ROS_PLANAR_PLANAR_GRASP_H

#include <array>
#include <cmath>

#include <Eigen/Core>

namespace graspldm_ros::planar {

struct PlanarGrasp {
  double x = 0.0;      ///< centre column, px
  double y = 0.0;      ///< centre row, px
  double angle = 0.0;  ///< closing-axis direction, rad (see the top of the file)
  double width = 0.0;  ///< opening, px
  double jaw = 0.0;    ///< jaw size, px
  /// Predicted quality for a prediction (the Q map's value); 1 for an annotated success.
  double score = 1.0;
};

/// The angle modulo π, in [−π/2, π/2).
inline double canonicalAngle(double angle) {
  const double pi = 3.14159265358979323846;
  double a = std::fmod(angle + pi / 2.0, pi);
  if (a < 0.0) a += pi;
  return a - pi / 2.0;
}

/// Unsigned difference of two grasp angles modulo π, in [0, π/2].
inline double angleDistance(double a, double b) { return std::abs(canonicalAngle(a - b)); }

/// Unit vector of the closing axis in (column, row).
inline Eigen::Vector2d closingAxis(const PlanarGrasp& g) {
  return {std::cos(g.angle), std::sin(g.angle)};
}

/// The rectangle's corners in (column, row), in order around it.
inline std::array<Eigen::Vector2d, 4> corners(const PlanarGrasp& g) {
  const Eigen::Vector2d c(g.x, g.y);
  const Eigen::Vector2d a = closingAxis(g) * (g.width / 2.0);
  const Eigen::Vector2d b =
      Eigen::Vector2d(-closingAxis(g).y(), closingAxis(g).x()) * (g.jaw / 2.0);
  return {c - a - b, c + a - b, c + a + b, c - a + b};
}

}  // namespace graspldm_ros::planar

#endif  // GRASPLDM_ROS_PLANAR_PLANAR_GRASP_H

// Pinhole camera model of the simulated depth camera: intrinsics, projection, back-projection and
// the viewpoints used by VGN / GIGA clutter-removal experiments.
//
// Everything here uses the ROS optical frame (z forward, x right, y down) and the ROS /
// depth_image_proc pixel convention: pixel (u, v) = (column, row) has its centre at the integer
// coordinates (u, v), so a depth d at pixel (u, v) back-projects to x = (u − cx)·d/fx,
// y = (v − cy)·d/fy, z = d. The renderer samples every pixel at exactly that point, so rendering
// and back-projection agree to rounding error. ROS-free on purpose (unit-tested without a master).
#ifndef GRASPLDM_ROS_SIM_PINHOLE_CAMERA_H
#define GRASPLDM_ROS_SIM_PINHOLE_CAMERA_H

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace graspldm_ros::sim {

/// Intrinsics of an ideal (distortion-free) pinhole camera, in pixels.
/// Defaults are VGN's simulated camera (vgn/simulation.py: CameraIntrinsic(640, 480, 540, 540,
/// 320, 240)), the benchmark's camera (docs/simulation.md). cx = width/2, cy = height/2 as in VGN;
/// under the pixel-centre convention above the exact middle of the image is ((w−1)/2, (h−1)/2), but
/// the half-pixel difference is harmless because rendering and back-projection use the same
/// numbers.
struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 540.0;
  double fy = 540.0;
  double cx = 320.0;
  double cy = 240.0;

  /// Throws std::invalid_argument (saying which value is wrong) unless width, height > 0 and
  /// fx, fy > 0, and all values are finite.
  void validate() const;

  /// The 3×3 camera matrix K = [fx 0 cx; 0 fy cy; 0 0 1] (as in sensor_msgs/CameraInfo).
  Eigen::Matrix3d matrix() const;
};

/// Pixel coordinates (u, v) of a point given in the camera optical frame.
/// Throws std::invalid_argument if the point is not in front of the camera (z <= 0) or not finite.
Eigen::Vector2d project(const CameraIntrinsics& intrinsics, const Eigen::Vector3d& point_camera);

/// Direction of the viewing ray through pixel coordinates (u, v), scaled so that its z is 1:
/// the point at depth d on that ray is d · pixelRay(u, v).
Eigen::Vector3d pixelRay(const CameraIntrinsics& intrinsics, double u, double v);

/// Point in the optical frame seen at pixel coordinates (u, v) with depth `depth` (metres along
/// the optical axis, not along the ray): depth · pixelRay(u, v).
Eigen::Vector3d backProject(const CameraIntrinsics& intrinsics, double u, double v, double depth);

/// World → camera-optical-frame transform (maps world points into the camera frame) of a camera
/// at `eye` looking at `target`, with the image "up" (−y of the optical frame) as close to `up`
/// as possible. Same construction as VGN's Transform.look_at. The camera's pose in the world
/// (what tf publishes as world → camera_optical_frame) is the inverse.
/// Throws std::invalid_argument if eye and target coincide or `up` is parallel to the view
/// direction (e.g. looking straight down with up = +z).
Eigen::Isometry3d lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

/// A camera on a sphere around a point of interest, looking at it with world +z as "up":
/// eye = centre + radius · (sin θ cos φ, sin θ sin φ, cos θ), θ = polar angle from world +z
/// (0 = straight down onto the centre), φ = azimuth about +z from world +x.
/// Same parametrisation as VGN's camera_on_sphere. Defaults: GIGA's single side view, which is
/// the clutter benchmark's view ("one side-view camera at r = 0.6 m from the workspace
/// centre") and that GIGA and IGD report their single-view results with:
///   target (s/2, s/2, s/3), r = 2s, θ = π/3, φ = −π/2 for the workspace cube of side s = 0.30 m
///   whose lower corner is the world origin (GIGA simulation.py, `sideview`),
/// i.e. the camera sits at (0.15, −0.370, 0.40) and looks 30° down at (0.15, 0.15, 0.10).
struct SphereViewpoint {
  Eigen::Vector3d centre{0.15, 0.15, 0.10};  ///< look-at point (world frame), metres
  double radius = 0.6;                       ///< distance eye–centre, metres
  double polar = 1.0471975511965976;         ///< θ = π/3, radians from world +z
  double azimuth = -1.5707963267948966;      ///< φ = −π/2, radians about world +z

  /// Camera position in the world frame. Throws std::invalid_argument if radius <= 0 or a value
  /// is not finite.
  Eigen::Vector3d eye() const;

  /// World → camera optical frame. Equal to lookAt(eye(), centre, +z) wherever sin θ ≠ 0, and the
  /// continuous limit of it at θ = 0 or π (image x axis along (−sin φ, cos φ, 0)), so a camera
  /// looking straight down is well defined (VGN's version breaks there).
  /// Throws std::invalid_argument like eye().
  Eigen::Isometry3d cameraFromWorld() const;

  /// GIGA / IGD single side view (the default above) for a workspace cube of side `size` whose
  /// lower corner (table level) is `workspace_origin`.
  static SphereViewpoint gigaSideView(
      const Eigen::Vector3d& workspace_origin = Eigen::Vector3d::Zero(), double size = 0.30);

  /// One view of VGN's multi-view circle: target (s/2, s/2, 0) (centre of the cube's bottom face,
  /// on the table), r = 2s, θ = π/6, φ = `azimuth` (VGN uses φ = 2πk/N for view k of N).
  static SphereViewpoint vgnView(double azimuth,
                                 const Eigen::Vector3d& workspace_origin = Eigen::Vector3d::Zero(),
                                 double size = 0.30);
};

}  // namespace graspldm_ros::sim

#endif  // GRASPLDM_ROS_SIM_PINHOLE_CAMERA_H

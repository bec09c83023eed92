// The camera of a stored planar (top-down) depth image, and the conversions between its pixels
// and the world: planar grasp rectangle <-> 3-D top-down grasp (docs/planar.md, "Dataset").
//
// A PlanarView holds the intrinsics of the STORED image (after the crop around the object and
// the resize to the network's size: a crop shifts cx, cy by the crop's corner, a resize by s
// maps pixel centres u -> (u + 0.5) s - 0.5, so fx, fy scale by s and cx, cy by the same map)
// and camera_from_world (world -> optical frame, sim/pinhole_camera.h conventions: pixel centres
// at integers, depth = z along the optical axis).
//
// Top-down grasp (project gripper convention, core/grasp.h: +z approach, +x closing): the
// approach is world -z; the closing axis is the rectangle's closing direction (cos θ, sin θ) in
// the image, mapped through the camera into the world's horizontal plane at the TCP; θ and θ + π
// give the same grasp. The grasp height follows one rule, graspTcpHeight(), used both for the
// dataset's labels and for the simulated trials of predictions, so the two agree:
//   TCP z = max(s − min(grasp_depth, (s − table z) / 2), table z + min_tcp_height),
// s = the surface z at the centre: the median of the valid depth in a small window around the
// centre, divided by the image's depth scale (depthScale(): the table at the image border
// fixes it), back-projected. (Half the height: a low object is grasped at its middle, a sphere at
// its equator; a tall one grasp_depth below its top, so the palm stays above it.) Opening and jaw
// size convert between metres and pixels at the TCP's distance from the camera (z_tcp in the
// optical frame): px = m · fx / z_tcp. ROS-free.
#pragma once

#include <limits>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/planar/planar_grasp.h"
#include "graspldm_ros/sim/pinhole_camera.h"

namespace graspldm_ros::planar {

struct PlanarView {
  sim::CameraIntrinsics intrinsics;  ///< of the stored image
  Eigen::Isometry3d camera_from_world = Eigen::Isometry3d::Identity();
  double table_z = 0.0;  ///< world z of the table plane (normal +z)

  Eigen::Isometry3d worldFromCamera() const { return camera_from_world.inverse(); }
  /// Optical-frame point at pixel (u, v) with depth d (m along the optical axis).
  Eigen::Vector3d pixelToCamera(double u, double v, double depth) const;
  Eigen::Vector3d pixelToWorld(double u, double v, double depth) const;
  /// Pixel of a world point; throws std::invalid_argument behind the camera.
  Eigen::Vector2d worldToPixel(const Eigen::Vector3d& world) const;
  /// z of a world point in the optical frame (its depth value).
  double depthOf(const Eigen::Vector3d& world) const;
  /// Where the pixel's ray meets the horizontal plane z = `world_z` (nullopt if it never does).
  std::optional<Eigen::Vector3d> pixelOnPlane(double u, double v, double world_z) const;

  /// The view of the image cropped to the window whose top-left pixel is (x0, y0) (in this
  /// view's pixels) of size crop_w × crop_h, then resized to out_w × out_h (pixel-centre map
  /// above, separately per axis).
  PlanarView cropped(int x0, int y0, int crop_w, int crop_h, int out_w, int out_h) const;
};

/// A top-down camera straight above `target` at `height` m, image x along world `x_axis`
/// (projected on the horizontal plane), image y = the optical z (down) × x.
Eigen::Isometry3d topDownCameraFromWorld(const Eigen::Vector3d& target, double height,
                                         const Eigen::Vector3d& x_axis = Eigen::Vector3d::UnitX());

/// The grasp height rule (see the top of the file).
/// The depth scale of an image: the median, over its border (2 frame rows / columns every
/// other pixel, where only the table is seen around a centred object), of measured depth over the
/// table's depth there. 1 for perfect depth; a global gain (dex noise's, ~3 %: 1.5 cm at 0.5 m)
/// shows as its value. 1 when the border has no valid depth.
double depthScale(const cv::Mat& depth, const PlanarView& view);

struct GraspHeightRule {
  double grasp_depth = 0.03;  ///< m, TCP below the surface seen at the centre (at most)
  /// m, cap on grasp_depth from the gripper (maxGraspDepth): the WidowX's hand is 27.6 mm above
  /// its TCP, so 30 mm below a tall object's top would put the hand into it.
  double max_depth = std::numeric_limits<double>::infinity();
  double min_tcp_height = 0.012;  ///< m, lowest TCP above the table (Panda tips: 9 mm below)
  int window = 5;                 ///< px, side of the median window (odd)
  /// Divide the image's depth by depthScale() first (as perception does with the table plane),
  /// so a global depth gain does not move every grasp by centimetres.
  bool correct_depth_scale = true;
};

/// Room left between a grasp's TCP depth and the gripper's hand (m).
inline constexpr double kPalmMargin = 0.005;
/// The deepest a top-down TCP may go below a flat top for this gripper:
/// palmClearance() − kPalmMargin (Panda 0.0324, WidowX 0.0226 m).
double maxGraspDepth(const core::GripperModel& gripper);
/// `rule` with max_depth at most maxGraspDepth(gripper).
GraspHeightRule forGripper(GraspHeightRule rule, const core::GripperModel& gripper);

/// Median of the valid (finite, > 0) depth in the window × window square around (u, v) (the
/// pixel nearest to it), NaN when none is valid.
double medianDepth(const cv::Mat& depth, double u, double v, int window);

/// World z of the TCP for a grasp centred at pixel (u, v) of `depth` (CV_32FC1, metres):
/// the rule above. NaN when the window has no valid depth and the centre's ray misses the table.
double graspTcpHeight(const cv::Mat& depth, double u, double v, const PlanarView& view,
                      const GraspHeightRule& rule = {});
/// Same with the image's depthScale() already known (`scale`; ignored unless
/// rule.correct_depth_scale): for many grasps of one image.
double graspTcpHeight(const cv::Mat& depth, double u, double v, const PlanarView& view,
                      const GraspHeightRule& rule, double scale);
/// World z of the surface seen at (u, v) by the rule's window and scale (NaN: no valid depth).
double surfaceHeight(const cv::Mat& depth, double u, double v, const PlanarView& view,
                     const GraspHeightRule& rule, double scale);

/// Pixels spanned by `metres` at optical depth `distance` (fx), and back.
double metresToPixels(const PlanarView& view, double metres, double distance);
double pixelsToMetres(const PlanarView& view, double pixels, double distance);

/// Unit world direction (horizontal) of the image direction `angle` at pixel (u, v) on the
/// plane z = world_z.
Eigen::Vector3d closingDirection(const PlanarView& view, double u, double v, double angle,
                                 double world_z);

/// A planar grasp as a 3-D top-down grasp.
struct TopDownGrasp {
  bool valid = false;
  std::string problem;  ///< why not valid ("no depth at the centre", ...)
  core::Grasp grasp;    ///< world frame: gripper base pose, width = opening in m
  Eigen::Vector3d tcp = Eigen::Vector3d::Zero();  ///< world
  double surface_z = 0.0;     ///< world z of the surface seen at the centre (NaN: none)
  double tcp_distance = 0.0;  ///< TCP depth in the optical frame (m), for the px <-> m rule
};

/// Planar grasp → top-down grasp, heights from `depth` by `rule`; `tcp_depth` is the gripper's
/// (core::GripperModel::tcpDepth(): base = TCP + tcp_depth · world +z). The opening is
/// pixelsToMetres(width) at the TCP; it is not clamped to the gripper's range here.
TopDownGrasp toTopDown(const PlanarGrasp& grasp, const cv::Mat& depth, const PlanarView& view,
                       double tcp_depth, const GraspHeightRule& rule = {});

/// Top-down grasp (world frame, any yaw; approach assumed ≈ world −z) → rectangle: centre =
/// the TCP's pixel, angle of the projected closing axis (canonical), width = opening in px at
/// the TCP's distance, jaw = `jaw_metres` in px there.
PlanarGrasp fromTopDown(const core::Grasp& grasp, const PlanarView& view, double tcp_depth,
                        double jaw_metres);

}  // namespace graspldm_ros::planar

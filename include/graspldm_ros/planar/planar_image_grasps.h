// Planar grasps for a live camera image: a depth image of any size, its intrinsics and the
// camera's pose in a target frame in, ranked top-down 6-DoF grasps in that frame out. What
// planar_grasp_node runs per request (docs/planar.md, "ROS node"). ROS-free.
//
//  1. The window: a square of `size` camera pixels around a centre (default: the image's
//     centre), shifted inside the image when it reaches over an edge, resized to the predictor's
//     input (input_size², 320 like the dataset) with PlanarView::cropped(), so a rectangle in the
//     input maps to the world exactly as the dataset's labels do. The resize is INTER_AREA over
//     the valid depths only (each input pixel is the mean of the valid camera depths it covers,
//     NaN when none): identical to the dataset's INTER_AREA on a hole-free image, and a real
//     camera's missing pixels do not spread into their neighbours.
//  2. The predictor (planar_predictor.h) ranks rectangles in the input image.
//  3. Each rectangle becomes a top-down grasp by toTopDown() (planar_view.h: the dataset's height
//     rule, TCP at the rectangle's centre, approach = target −z, closing axis mapped through the
//     camera), confidence = the rectangle's score. An opening above the gripper's maximum is
//     dropped (WideOpening::kDrop: the fingers would land on the object) or clamped to it
//     (kClamp); one below the minimum is raised to it. The first `max_grasps` that survive are
//     returned, best first.
//  4. The quality image (optional): Q over the input window, each predicted rectangle's centre
//     third (the binary map's support, docs/planar.md "Ground-truth maps") at its score, the
//     maximum where they overlap. The predictor interface returns rectangles only, so this is
//     rendered from them: for the geometric predictor it is its score, for a network the Q of
//     the grasps it decoded.
//
// The camera must look roughly down: the angle between its optical axis and the target frame's
// −z must not exceed max_tilt_deg (10° by default). The geometry stays exact at any tilt, but
// the predictors are made for top-down images (the dataset's camera looks straight down), and
// the height rule reads the surface along the optical axis.
#pragma once

#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/planar/planar_grasp.h"
#include "graspldm_ros/planar/planar_predictor.h"
#include "graspldm_ros/planar/planar_view.h"
#include "graspldm_ros/sim/pinhole_camera.h"

namespace graspldm_ros::planar {

/// An image or request that cannot be served; the message says why and is meant for the caller.
class ImageGraspError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// What happens to a grasp whose opening exceeds the gripper's maximum.
enum class WideOpening { kDrop, kClamp };

/// "drop" | "clamp"; throws std::invalid_argument for anything else.
WideOpening wideOpeningFromString(const std::string& name);

/// The square of the camera image the predictor sees.
struct ImageWindow {
  int size = 384;  ///< side in camera pixels; 0 = the largest square that fits the image
  /// Centre in camera pixels; NaN = the image centre ((width − 1) / 2, (height − 1) / 2).
  double centre_u = std::numeric_limits<double>::quiet_NaN();
  double centre_v = std::numeric_limits<double>::quiet_NaN();
};

/// Where a window lands in one image: its top-left pixel and side (inside the image).
struct WindowPlacement {
  int x0 = 0, y0 = 0, size = 0;
};

/// The window inside a width × height image: the centre's nearest top-left corner, shifted
/// inside the image. Throws ImageGraspError when the side exceeds the image or is below 8 px,
/// or the centre is not finite and not NaN (a NaN centre means the image centre).
WindowPlacement placeWindow(const ImageWindow& window, int width, int height);

struct GripperRange {
  double min_opening = 0.0;   ///< m
  double max_opening = 0.08;  ///< m
  double tcp_depth = 0.1034;  ///< m, base → TCP along the approach (core::GripperModel::tcpDepth)
  /// m, deepest TCP below a top (maxGraspDepth(); caps height_rule.grasp_depth)
  double max_grasp_depth = std::numeric_limits<double>::infinity();
};

/// The range, TCP depth and maxGraspDepth() of a gripper.
GripperRange gripperRange(const core::GripperModel& gripper);

struct ImageGraspOptions {
  ImageWindow window;
  int input_size = 320;  ///< the predictor's input side (px)
  int max_grasps = 10;   ///< grasps returned at most
  GraspHeightRule height_rule;
  double table_z = 0.0;  ///< z of the table plane in the target frame (normal +z)
  double max_tilt_deg = 10.0;
  /// Fewer valid (finite, > 0) depths than this share of the window's pixels: refused.
  double min_valid_fraction = 0.5;
  WideOpening wide_openings = WideOpening::kDrop;
  bool quality_image = true;  ///< render ImageGraspResult::quality

  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// One camera image: depth in metres (CV_32FC1; NaN or 0 = no reading), the intrinsics of this
/// image and the camera's optical frame in the target frame (what tf gives as target ← camera).
struct CameraImage {
  cv::Mat depth;
  sim::CameraIntrinsics intrinsics;
  Eigen::Isometry3d target_from_camera = Eigen::Isometry3d::Identity();
};

struct ImageGrasp {
  core::Grasp grasp;      ///< target frame, base pose; width = opening after the clamp
  PlanarGrasp rectangle;  ///< as predicted, in the input window's pixels
  Eigen::Vector3d tcp = Eigen::Vector3d::Zero();  ///< target frame
  double surface_z = 0.0;          ///< target z of the surface seen at the centre (NaN: none)
  double predicted_opening = 0.0;  ///< m, before the clamp
  bool clamped = false;            ///< the opening was moved into the gripper's range
};

struct ImageGraspResult {
  std::vector<ImageGrasp> grasps;  ///< best first
  WindowPlacement window;          ///< in the camera image
  cv::Mat input_depth;             ///< CV_32FC1 input_size², what the predictor saw
  PlanarView input_view;           ///< its camera (target frame as the "world")
  cv::Mat quality;                 ///< CV_32FC1 input_size² in [0, 1]; empty when not asked
  double tilt_deg = 0.0;           ///< the camera's tilt from straight down
  double valid_fraction = 0.0;     ///< share of the window's pixels with a depth
  int predicted = 0;               ///< rectangles the predictor returned
  int dropped_wide = 0;            ///< of them dropped: opening above the gripper's maximum
  int dropped_invalid = 0;         ///< ... no height (no depth at the centre, ray misses)
  int clamped = 0;                 ///< of the returned grasps, openings clamped into the range

  /// One line: grasps, window, what was dropped or clamped, tilt.
  std::string summary() const;
};

/// Angle (degrees) between the camera's optical axis and the target frame's −z.
double cameraTiltDeg(const Eigen::Isometry3d& target_from_camera);

/// Area resize over the valid depths only (see the top of the file).
cv::Mat resizeValidDepth(const cv::Mat& depth, int size);

/// The quality image of ranked rectangles (see the top of the file), rows × cols, CV_32FC1.
cv::Mat renderQuality(int rows, int cols, const std::vector<PlanarGrasp>& rectangles);

/// makePlanarPredictor(name), refusing predictors that need more than the image: the oracle
/// reads the scene's grasp labels, which a camera image does not have. Throws
/// std::invalid_argument with what to use instead.
std::unique_ptr<PlanarPredictor> makeImagePredictor(const std::string& name);

/// Runs one predictor on camera images. Holds no per-image state: detect() is const and may be
/// called from several threads when the predictor's predict() may (planar_predictor.h).
class ImageGraspDetector {
 public:
  /// Throws std::invalid_argument for a null predictor, bad options or an empty opening range.
  ImageGraspDetector(std::unique_ptr<PlanarPredictor> predictor, const GripperRange& gripper,
                     const ImageGraspOptions& options);

  const PlanarPredictor& predictor() const { return *predictor_; }
  const ImageGraspOptions& options() const { return options_; }
  const GripperRange& gripper() const { return gripper_; }

  /// With the constructor's options.
  ImageGraspResult detect(const CameraImage& image) const { return detect(image, options_); }
  /// With other options for this image (a request's window or number of grasps). Throws
  /// ImageGraspError for an image it cannot serve (wrong type, intrinsics that do not match its
  /// size, a tilted camera, too few depths, a window that does not fit) and an empty result
  /// is not an error (grasps empty, the summary says why).
  ImageGraspResult detect(const CameraImage& image, const ImageGraspOptions& options) const;

 private:
  std::unique_ptr<PlanarPredictor> predictor_;
  GripperRange gripper_;
  ImageGraspOptions options_;
};

}  // namespace graspldm_ros::planar

// The Jacquard dataset's file layout (docs/planar.md "Jacquard files"): per scene, in a folder per
// object (Jacquard_Dataset_N/<object_id>/),
//   <k>_<object_id>_perfect_depth.tiff  32-bit float depth in metres (1024 × 1024),
//   <k>_<object_id>_grasps.txt          one line x;y;θ;w;h per annotated success: centre
//                                       (column, row) and sizes in pixels, θ in degrees,
//                                       w the opening, h the jaw size,
//   <k>_<object_id>_mask.png            the object's mask (optional here).
// Scanning, reading, writing, and resampling a scene to a square size. ROS-free.
#ifndef GRASPLDM_ROS_PLANAR_JACQUARD_IO_H
#define GRASPLDM_ROS_PLANAR_JACQUARD_IO_H

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "graspldm_ros/planar/planar_grasp.h"

namespace graspldm_ros::planar {

/// A Jacquard file that cannot be read or written; the message names the file (and the line).
class JacquardError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One scene's files: `directory / (prefix + suffix)`.
struct JacquardScene {
  std::filesystem::path directory;
  std::string prefix;     ///< "<k>_<object_id>"
  std::string object_id;  ///< the folder's name
  bool has_mask = false;  ///< whether <prefix>_mask.png exists

  std::filesystem::path depthPath() const { return directory / (prefix + "_perfect_depth.tiff"); }
  std::filesystem::path graspsPath() const { return directory / (prefix + "_grasps.txt"); }
  std::filesystem::path maskPath() const { return directory / (prefix + "_mask.png"); }
};

/// Every scene under `root` (searched recursively): each `<prefix>_perfect_depth.tiff` that has
/// a `<prefix>_grasps.txt` beside it. Sorted by folder (path order), then by the number k in
/// front of the prefix (numerically: 2 before 10), then by prefix, so the list and any index into
/// it are the same on every machine. Throws JacquardError when `root` is not a folder.
std::vector<JacquardScene> scanJacquard(const std::filesystem::path& root);

/// The annotated rectangles of a grasps file, θ converted to radians and canonicalised to
/// [−π/2, π/2) (docs/planar.md "Conventions"); score 1. Blank lines are skipped. A line that is
/// not five finite numbers separated by ';', or has a non-positive w or h, throws JacquardError
/// "FILE:LINE: why".
std::vector<PlanarGrasp> readJacquardGrasps(const std::filesystem::path& path);
/// Parses grasps-file text; `name` stands for the file in errors.
std::vector<PlanarGrasp> parseJacquardGrasps(const std::string& text, const std::string& name);

/// Writes one line x;y;θ;w;h per rectangle (θ in degrees, canonical), with enough digits to read
/// back within 1e-6 px / 1e-6°.
void writeJacquardGrasps(const std::filesystem::path& path, const std::vector<PlanarGrasp>& grasps);

/// A single-channel 32-bit float TIFF (OpenCV imgcodecs, libtiff); anything else throws.
cv::Mat readJacquardDepth(const std::filesystem::path& path);
/// `depth` must be CV_32FC1.
void writeJacquardDepth(const std::filesystem::path& path, const cv::Mat& depth);

/// One scene in memory.
struct JacquardSample {
  cv::Mat depth;  ///< CV_32FC1, metres
  std::vector<PlanarGrasp> grasps;
  cv::Mat mask;  ///< CV_8UC1, empty when the scene has none
};

/// Reads the depth, the grasps and the mask when there is one.
JacquardSample readJacquardScene(const JacquardScene& scene);
/// Writes `sample` as `directory/<prefix>_*` (the folder is created; the mask only when
/// non-empty) and returns the scene's entry.
JacquardScene writeJacquardScene(const std::filesystem::path& directory, const std::string& prefix,
                                 const JacquardSample& sample);

enum class DepthResampling {
  kArea,    ///< cv::INTER_AREA: the mean depth of the pixels each output pixel covers
  kNearest  ///< cv::INTER_NEAREST: one input pixel's depth, no depth is invented
};

/// The sample resampled to size × size: the depth with `depth_resampling` (the mask always
/// nearest), the rectangles' centres mapped pixel centre to pixel centre, x' = (x + ½)·s − ½ with
/// s = size / input size, their opening and jaw scaled by s, their angle kept. The input must be
/// square (Jacquard's are); anything else throws JacquardError.
JacquardSample resampleSquare(const JacquardSample& sample, int size,
                              DepthResampling depth_resampling = DepthResampling::kArea);

}  // namespace graspldm_ros::planar

#endif  // GRASPLDM_ROS_PLANAR_JACQUARD_IO_H

// Depth-image pre-filter run before back-projection (DepthToCloud): per-pixel noise and flying
// pixels are much cheaper to deal with in the image, where neighbours are adjacent in memory,
// than in the cloud. Four stages, each off by default, in this order:
//
//  1. median (median_kernel = 3 or 5): cv::medianBlur of the depth with invalid pixels as 0; a
//     pixel that was invalid stays invalid, and one whose median is 0 (mostly invalid
//     neighbours) becomes invalid. Removes per-pixel noise (the "depth" noise model: N(0, 1 cm);
//     a 5 × 5 median leaves ≈ 3 mm) and isolated outliers (the stray edge pixels of "lateral"
//     and "stereo") while keeping depth steps sharp — a mean or Gaussian would smear them.
//     With median_min_noise > 0 the median is only applied when the image needs it: the per-pixel
//     noise is estimated as σ̂ = 1.4826 · median |d − median(d)| over the valid pixels (robust:
//     depth steps are a small share of them), and below median_min_noise the unfiltered depth is
//     kept. A sensor whose error is a gain or a smooth offset ("dex") or blur has σ̂ well under
//     1 mm, per-pixel noise ("depth") ≈ 9 mm: the median then only runs where it helps (measured:
//     always-on, it cost 12 GSR points on pile scenes with dex noise).
//  2. jump-edge / flying-pixel filter (jump_edge_threshold > 0): a valid pixel of depth d is
//     invalidated when the valid depths in its (2r + 1)² window (r = jump_edge_radius) span more
//     than jump_edge_threshold · d, i.e. max − min > t · d. Mixed depths between a foreground
//     edge and the background behind it (what "blur", "lateral" and "stereo" create, and what a
//     real sensor's flying pixels are) lie on steep ramps along the viewing ray; once back-
//     projected they are points in free space behind the object that join it to the table or to
//     its neighbour and lengthen its shape. The test removes them and an r-pixel rim on both
//     sides of every depth step (a few mm of each silhouette). Scale: a surface seen at angle θ
//     to the ray changes depth by ≈ d / (f tan θ) per pixel; with f = 540 px, t = 0.02 and r = 1
//     keep surfaces steeper than θ ≈ 10° (the table seen from 30° elevation spans 0.6 % of d over
//     3 pixels) and cut every step of more than ≈ 2 % of d (1.2 cm at 0.6 m). The window min
//     and max are taken over the valid pixels inside the image (cv::erode / cv::dilate's
//     semantics), as a column pass and a row pass with the compare.
//  3. hole filling (fill_holes_radius = r > 0): an invalid pixel with a valid pixel within r
//     (Chebyshev) takes the smallest valid depth of its (2r + 1)² window, i.e. the nearest
//     surface around it (RealSense's "nearest from around", one cv::erode). Active stereo loses a
//     band of a few pixels on both sides of every silhouette (its window test), blur and the
//     previous stage cut rims too: without them the fingers' approach is collision-checked
//     against objects that look a few millimetres slimmer than they are and the generator sees
//     clipped shapes. Filling from the nearer side is the conservative choice for collisions: a
//     rim comes back at the foreground's depth, the object grows by at most r pixels (≈ r mm at
//     0.6 m and f = 540 px) and no point is placed in the free space behind it. Holes wider than
//     2r stay holes (out of range, real shadows).
//  4. smoothing (smooth_sigma > 0): Gaussian normalised over the valid pixels (the rims the
//     jump-edge stage removed keep it from mixing across depth steps). Measured no gain in the
//     declutter benchmark on top of the median, so config/tools/declutter.yaml leaves it off.
//
// Choice of r: r = 1 (config/tools/declutter.yaml) keeps ≈ 90 % of the object pixels of clean depth
// and removes most of the mixed edge depths of "blur"; r = 2 also removes the 2–4 px ramps that
// remain but cuts faces seen at < ≈ 20° and may split a lying cylinder under per-pixel noise
// (test_perception checks both).
//
// Input: CV_32FC1 metres (NaN, ±inf, 0, negative invalid) or CV_16UC1 millimetres (0 invalid),
// as DepthToCloud. Output: CV_32FC1 metres with NaN for invalid pixels, ready for
// DepthToCloud::convert. With both stages off the output equals the input (converted to metres,
// invalid → NaN) exactly.
//
// Cost on 640 × 480, one core (bench/bench_perception.cpp prints it next to the previous
// whole-image implementation, which test/perception/reference_perception.h keeps; the outputs
// are bit-identical, test_perception_reference): the noise gate computes the median only at the
// quarter of the pixels it samples (a selection network, eight pixels per AVX2 step) and runs
// the full cv::medianBlur only when it applies it; the jump-edge test is a column and a row
// min / max pass in place instead of copies + cv::erode / cv::dilate. Median 5 gated + r = 1 on
// clean depth ≈ 1.0 ms (previously 2.0). Scratch images are kept between calls: apply()
// allocates nothing once they have the image's size, and a DepthFilter must not be shared
// between threads.
//
// ROS-free on purpose (unit-tested without a master).
#ifndef GRASPLDM_ROS_PERCEPTION_DEPTH_FILTER_H
#define GRASPLDM_ROS_PERCEPTION_DEPTH_FILTER_H

#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>

namespace graspldm_ros::perception {

/// Parameters of DepthFilter, flat (one scalar per ROS parameter, same names in
/// config/nodes/perception.yaml and config/tools/declutter.yaml). Defaults: everything off.
struct DepthFilterParams {
  /// Median window (pixels): 0 or 1 = off, 3 or 5 (OpenCV's float median supports no more).
  int median_kernel = 0;
  /// Apply the median only when the estimated per-pixel noise σ̂ (metres) is at least this;
  /// <= 0 = always (when median_kernel is on).
  float median_min_noise = 0.0f;
  /// Flying-pixel test: invalidate a pixel whose window's valid depths span more than this
  /// fraction of its depth; <= 0 = off. 0.02 suits f ≈ 500–600 px with radius 1.
  float jump_edge_threshold = 0.0f;
  /// Half-size r of the (2r + 1)² window of the flying-pixel test, 1 .. 3.
  int jump_edge_radius = 1;
  /// Hole filling: invalid pixels within this many pixels of a valid one take the smallest valid
  /// depth of their (2r + 1)² window; 0 = off, at most 8.
  int fill_holes_radius = 0;
  /// Gaussian smoothing after the other stages, σ in pixels (window 2·ceil(2σ) + 1), normalised
  /// over the valid pixels only; <= 0 = off.
  float smooth_sigma = 0.0f;

  bool enabled() const {
    return median_kernel > 1 || jump_edge_threshold > 0.0f || fill_holes_radius > 0 ||
           smooth_sigma > 0.0f;
  }
  /// Throws std::invalid_argument naming the parameter: median_kernel not in {0, 1, 3, 5},
  /// jump_edge_threshold or median_min_noise not finite, jump_edge_radius not in [1, 3],
  /// fill_holes_radius not in [0, 8].
  void validate() const;
};

/// What the last apply() did.
struct DepthFilterStats {
  std::size_t input_valid = 0;     ///< valid pixels in the input
  std::size_t median_invalid = 0;  ///< valid pixels the median stage made invalid
  /// σ̂ of the median stage (metres; NaN when the median is off or no pixel is valid).
  double noise_estimate = 0.0;
  bool median_applied = false;        ///< false when off or when σ̂ < median_min_noise
  std::size_t jump_edge_invalid = 0;  ///< valid pixels the flying-pixel test made invalid
  std::size_t holes_filled = 0;       ///< invalid pixels the hole-filling stage gave a depth
  std::size_t output_valid = 0;       ///< valid pixels in the output
  double median_ms = 0.0;
  double jump_edge_ms = 0.0;
  double fill_holes_ms = 0.0;
  double smooth_ms = 0.0;
  double total_ms = 0.0;  ///< including the conversion to metres
};

class DepthFilter {
 public:
  /// Throws std::invalid_argument for invalid params (DepthFilterParams::validate).
  explicit DepthFilter(const DepthFilterParams& params = {});

  const DepthFilterParams& params() const { return params_; }
  const DepthFilterStats& stats() const { return stats_; }

  /// Filters `depth` (CV_32FC1 metres or CV_16UC1 millimetres) into `filtered` (CV_32FC1 metres,
  /// NaN = invalid; reallocated only if its size or type differs; must not be `depth` itself).
  /// Returns the number of valid output pixels. Throws std::invalid_argument for another type,
  /// an empty image or filtered aliasing depth.
  std::size_t apply(const cv::Mat& depth, cv::Mat& filtered);

 private:
  // The stages of apply(), in order (depth_filter.cpp).
  std::size_t toMetres(const cv::Mat& depth, cv::Mat& filtered);
  void medianStage(cv::Mat& filtered);
  double noiseFromFullMedian(const cv::Mat& filtered);
  void cutJumpEdges(cv::Mat& filtered);
  void fillHoles(cv::Mat& filtered);
  void smooth(cv::Mat& filtered);

  DepthFilterParams params_;
  DepthFilterStats stats_;
  cv::Mat metres_, zero_filled_, median_, low_, high_, padded_, samples_;
  cv::Mat kernel_, fill_kernel_;
  std::vector<float> residuals_;
  std::vector<float> rows_;  ///< row buffers of the jump-edge test
};

}  // namespace graspldm_ros::perception

#endif  // GRASPLDM_ROS_PERCEPTION_DEPTH_FILTER_H

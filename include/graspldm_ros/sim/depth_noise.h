// Depth-sensor noise models for the simulated camera, selectable by name with a seed.
//
// Why: grasp networks trained and evaluated on perfect rendered depth overrate themselves; VGN,
// GIGA and IGD report their clutter-removal numbers with "dex" noise, and the other models let
// the evaluation sweep sensor imperfections (docs/simulation.md). Everything here is deterministic
// for a given seed, on every platform (cv::RNG, not the implementation-defined std distributions).
//
// Conventions shared by all models:
//  * input and output are CV_32FC1 depth in metres (docs/conventions.md);
//  * a pixel that is NaN, ±inf or <= 0 on input is invalid; every model except "none" writes
//    invalid pixels as NaN and leaves them invalid (noise never fills holes);
//  * noise never produces depth <= 0: such a result is written as NaN (invalid) instead;
//  * interpolating models (lateral, blur, stereo) weight only valid neighbours, so holes do not
//    grow by the kernel radius and no invalid marker is ever averaged into a depth value.
// ROS-free on purpose (unit-tested without a master).
#ifndef GRASPLDM_ROS_SIM_DEPTH_NOISE_H
#define GRASPLDM_ROS_SIM_DEPTH_NOISE_H

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace graspldm_ros::sim {

/// The noise models (names in parentheses, as accepted by parseDepthNoiseModel()).
enum class DepthNoiseModel {
  kNone,  ///< ("none") identity: the image is returned unchanged, invalid markers included
  kDex,   ///< ("dex") Dex-Net / VGN: global Gamma gain and, half of the time, smooth additive noise
  kLateral,  ///< ("lateral") every pixel resampled at a Gaussian-jittered position (bilinear)
  kBlur,     ///< ("blur") Gaussian smoothing, 5×5, σ = 1.5 px (no randomness)
  kDepth,    ///< ("depth") independent Gaussian noise per pixel along the optical axis
  kStereo,   ///< ("stereo") structured-light / active-stereo simulation (Kinect-simulator style)
};

/// {"none", "dex", "lateral", "blur", "depth", "stereo"}, in enum order.
const std::vector<std::string>& depthNoiseModelNames();

/// Model for a name (exact, lower case). Throws std::invalid_argument naming the valid names.
DepthNoiseModel parseDepthNoiseModel(const std::string& name);

/// The name of a model, e.g. "dex".
std::string toString(DepthNoiseModel model);

/// Parameters of all models; the defaults are the published values (VGN / GIGA / IGD;
/// docs/simulation.md).
struct DepthNoiseParams {
  // dex: depth ← α · depth, α ~ Gamma(shape, scale) once per image (mean shape·scale = 1,
  // std sqrt(shape)·scale ≈ 0.032); then with probability gp_probability add N(0, gp_sigma²)
  // drawn on an (h / gp_downsample) × (w / gp_downsample) grid, bilinearly upsampled (a cheap
  // stand-in for a Gaussian-process field: correlated over ~gp_downsample pixels).
  double dex_gamma_shape = 1000.0;
  double dex_gamma_scale = 0.001;
  double dex_gp_probability = 0.5;
  double dex_gp_sigma = 0.005;  ///< metres
  int dex_gp_downsample = 4;

  // lateral: each pixel takes the bilinearly interpolated value at (u + δu, v + δv),
  // δu, δv ~ N(0, lateral_sigma_px²) independent per pixel. The published range is 0.5–1 px; 0.75
  // px is the middle of that range (and 0.5 px is what "stereo" uses for the same step).
  double lateral_sigma_px = 0.75;

  // blur: Gaussian kernel of blur_kernel × blur_kernel pixels (odd), standard deviation blur_sigma.
  int blur_kernel = 5;
  double blur_sigma = 1.5;

  // depth: depth ← depth + N(0, depth_sigma²), independent per pixel.
  double depth_sigma = 0.01;  ///< metres

  // stereo (after Handa et al. / Bohg et al.'s Kinect simulator, without the projector's dot
  // pattern, i.e. every pixel is a measurement):
  //  1. lateral jitter of σ = stereo_lateral_sigma_px;
  //  2. disparity d = focal · baseline / depth, quantised to 1 / stereo_subpixel px;
  //  3. stereo_window × stereo_window validity filter: a pixel keeps its (quantised) disparity only
  //     if more than stereo_min_inlier_fraction of the window's pixels are valid inliers, an
  //     inlier being |d_j − mean| / (1.44 r_j²) < stereo_inlier_distance (r_j = distance from the
  //     centre, 1 for the centre itself, mean = mean valid disparity of the window). Pixels outside
  //     the image count as invalid. This drops out depth discontinuities, hole borders and a
  //     thin image border (2 px for the 9×9 window), as a real structured-light sensor does;
  //  4. depth = focal · baseline / d; dropped-out pixels become NaN.
  /// Focal length in pixels used for the disparity: set it to CameraIntrinsics::fx.
  double stereo_focal_px = 540.0;
  double stereo_baseline = 0.05;  ///< metres
  double stereo_lateral_sigma_px = 0.5;
  int stereo_subpixel = 8;
  int stereo_window = 9;
  double stereo_inlier_distance = 0.1;            ///< px, after the 1 / (1.44 r²) weighting
  double stereo_min_inlier_fraction = 1.0 / 1.2;  ///< of stereo_window² pixels

  /// Throws std::invalid_argument naming the first parameter that is out of range.
  void validate() const;
};

/// A seeded noise generator: construct once per camera, call apply() once per frame. Successive
/// frames get fresh noise; two generators built with the same model, seed and parameters produce
/// identical sequences. Keeps scratch images, so a frame allocates nothing after the first one.
/// Not thread-safe.
class DepthNoise {
 public:
  /// Throws std::invalid_argument if the parameters are invalid.
  DepthNoise(DepthNoiseModel model, std::uint64_t seed, const DepthNoiseParams& params = {});
  /// Same, with the model by name; throws std::invalid_argument for an unknown name.
  DepthNoise(const std::string& model, std::uint64_t seed, const DepthNoiseParams& params = {});

  DepthNoiseModel model() const { return model_; }
  const DepthNoiseParams& params() const { return params_; }

  /// Restart the random sequence as if newly constructed with `seed`.
  void reseed(std::uint64_t seed);

  /// Adds noise in place. Throws std::invalid_argument unless depth is a non-empty CV_32FC1 image.
  void apply(cv::Mat& depth);

  /// Noisy copy of `depth` (the input is not modified).
  cv::Mat noisy(const cv::Mat& depth);

 private:
  void markInvalid(cv::Mat& depth) const;
  void applyDex(cv::Mat& depth);
  void applyLateral(cv::Mat& depth, double sigma_px);
  void applyBlur(cv::Mat& depth);
  void applyDepth(cv::Mat& depth);
  void applyStereo(cv::Mat& depth);
  double sampleGamma(double shape, double scale);

  DepthNoiseModel model_;
  DepthNoiseParams params_;
  cv::RNG rng_;
  // Scratch images and rows, reused across frames.
  cv::Mat noise_a_, noise_b_, scratch_a_, scratch_b_, scratch_c_, padded_;
  std::vector<float> window_mean_, window_count_, window_tolerance_;
};

}  // namespace graspldm_ros::sim

#endif  // GRASPLDM_ROS_SIM_DEPTH_NOISE_H

#include "graspldm_ros/sim/depth_noise.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace graspldm_ros::sim {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

inline bool isValidDepth(float d) { return std::isfinite(d) && d > 0.0f; }

// cv::RNG is a multiply-with-carry generator whose state must be non-zero and which gives
// correlated starts for nearby states; splitmix64 spreads consecutive seeds over the state space.
std::uint64_t rngStateFromSeed(std::uint64_t seed) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return z != 0 ? z : 1;
}

std::string joinedNames() {
  std::string out;
  for (const std::string& name : depthNoiseModelNames()) {
    if (!out.empty()) out += ", ";
    out += name;
  }
  return out;
}

}  // namespace

const std::vector<std::string>& depthNoiseModelNames() {
  static const std::vector<std::string> names = {"none", "dex",   "lateral",
                                                 "blur", "depth", "stereo"};
  return names;
}

DepthNoiseModel parseDepthNoiseModel(const std::string& name) {
  const std::vector<std::string>& names = depthNoiseModelNames();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<DepthNoiseModel>(i);
  }
  throw std::invalid_argument("unknown depth noise model '" + name +
                              "'; valid names: " + joinedNames());
}

std::string toString(DepthNoiseModel model) {
  const auto index = static_cast<std::size_t>(model);
  const std::vector<std::string>& names = depthNoiseModelNames();
  if (index >= names.size()) throw std::invalid_argument("toString: not a DepthNoiseModel value");
  return names[index];
}

void DepthNoiseParams::validate() const {
  std::ostringstream bad;
  auto positive = [&bad](const char* name, double value) {
    if (!(std::isfinite(value) && value > 0.0)) bad << name << " = " << value << " must be > 0; ";
  };
  auto non_negative = [&bad](const char* name, double value) {
    if (!(std::isfinite(value) && value >= 0.0)) bad << name << " = " << value << " must be >= 0; ";
  };
  positive("dex_gamma_shape", dex_gamma_shape);
  positive("dex_gamma_scale", dex_gamma_scale);
  if (!(dex_gp_probability >= 0.0 && dex_gp_probability <= 1.0)) {
    bad << "dex_gp_probability = " << dex_gp_probability << " must be in [0, 1]; ";
  }
  non_negative("dex_gp_sigma", dex_gp_sigma);
  if (dex_gp_downsample < 1)
    bad << "dex_gp_downsample = " << dex_gp_downsample << " must be >= 1; ";
  non_negative("lateral_sigma_px", lateral_sigma_px);
  if (blur_kernel < 1 || blur_kernel % 2 == 0) {
    bad << "blur_kernel = " << blur_kernel << " must be odd and >= 1; ";
  }
  positive("blur_sigma", blur_sigma);
  non_negative("depth_sigma", depth_sigma);
  positive("stereo_focal_px", stereo_focal_px);
  positive("stereo_baseline", stereo_baseline);
  non_negative("stereo_lateral_sigma_px", stereo_lateral_sigma_px);
  if (stereo_subpixel < 1) bad << "stereo_subpixel = " << stereo_subpixel << " must be >= 1; ";
  if (stereo_window < 1 || stereo_window % 2 == 0) {
    bad << "stereo_window = " << stereo_window << " must be odd and >= 1; ";
  }
  positive("stereo_inlier_distance", stereo_inlier_distance);
  if (!(stereo_min_inlier_fraction >= 0.0 && stereo_min_inlier_fraction < 1.0)) {
    bad << "stereo_min_inlier_fraction = " << stereo_min_inlier_fraction << " must be in [0, 1); ";
  }
  const std::string text = bad.str();
  if (!text.empty()) throw std::invalid_argument("invalid depth noise parameters: " + text);
}

DepthNoise::DepthNoise(DepthNoiseModel model, std::uint64_t seed, const DepthNoiseParams& params)
    : model_(model), params_(params), rng_(rngStateFromSeed(seed)) {
  toString(model_);  // rejects values outside the enum
  params_.validate();
}

DepthNoise::DepthNoise(const std::string& model, std::uint64_t seed, const DepthNoiseParams& params)
    : DepthNoise(parseDepthNoiseModel(model), seed, params) {}

void DepthNoise::reseed(std::uint64_t seed) { rng_ = cv::RNG(rngStateFromSeed(seed)); }

cv::Mat DepthNoise::noisy(const cv::Mat& depth) {
  cv::Mat out = depth.clone();
  apply(out);
  return out;
}

void DepthNoise::apply(cv::Mat& depth) {
  if (depth.empty() || depth.type() != CV_32FC1) {
    throw std::invalid_argument(
        "DepthNoise::apply: expected a non-empty CV_32FC1 depth image (metres), got " +
        (depth.empty() ? std::string("an empty image") : "type " + cv::typeToString(depth.type())));
  }
  if (model_ == DepthNoiseModel::kNone) return;
  markInvalid(depth);
  switch (model_) {
    case DepthNoiseModel::kNone:
      break;
    case DepthNoiseModel::kDex:
      applyDex(depth);
      break;
    case DepthNoiseModel::kLateral:
      applyLateral(depth, params_.lateral_sigma_px);
      break;
    case DepthNoiseModel::kBlur:
      applyBlur(depth);
      break;
    case DepthNoiseModel::kDepth:
      applyDepth(depth);
      break;
    case DepthNoiseModel::kStereo:
      applyStereo(depth);
      break;
  }
}

void DepthNoise::markInvalid(cv::Mat& depth) const {
  for (int y = 0; y < depth.rows; ++y) {
    float* row = depth.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      if (!isValidDepth(row[x])) row[x] = kNaN;
    }
  }
}

double DepthNoise::sampleGamma(double shape, double scale) {
  // Marsaglia & Tsang (2000), "A simple method for generating gamma variables".
  if (shape < 1.0) {
    // Gamma(k) = Gamma(k + 1) · U^(1/k); 1 − uniform keeps U in (0, 1].
    const double u = 1.0 - rng_.uniform(0.0, 1.0);
    return sampleGamma(shape + 1.0, scale) * std::pow(u, 1.0 / shape);
  }
  const double d = shape - 1.0 / 3.0;
  const double c = 1.0 / std::sqrt(9.0 * d);
  for (;;) {
    const double x = rng_.gaussian(1.0);
    double v = 1.0 + c * x;
    if (v <= 0.0) continue;
    v = v * v * v;
    const double u = rng_.uniform(0.0, 1.0);
    if (u < 1.0 - 0.0331 * x * x * x * x) return d * v * scale;
    if (std::log(u) < 0.5 * x * x + d * (1.0 - v + std::log(v))) return d * v * scale;
  }
}

void DepthNoise::applyDex(cv::Mat& depth) {
  const float alpha =
      static_cast<float>(sampleGamma(params_.dex_gamma_shape, params_.dex_gamma_scale));
  const bool add_field = rng_.uniform(0.0, 1.0) < params_.dex_gp_probability;
  if (add_field) {
    const int grid_rows = std::max(1, depth.rows / params_.dex_gp_downsample);
    const int grid_cols = std::max(1, depth.cols / params_.dex_gp_downsample);
    noise_a_.create(grid_rows, grid_cols, CV_32FC1);
    rng_.fill(noise_a_, cv::RNG::NORMAL, cv::Scalar(0.0), cv::Scalar(params_.dex_gp_sigma));
    cv::resize(noise_a_, noise_b_, depth.size(), 0.0, 0.0, cv::INTER_LINEAR);
  }
  for (int y = 0; y < depth.rows; ++y) {
    float* row = depth.ptr<float>(y);
    const float* field = add_field ? noise_b_.ptr<float>(y) : nullptr;
    for (int x = 0; x < depth.cols; ++x) {
      float d = row[x] * alpha;  // NaN stays NaN
      if (field != nullptr) d += field[x];
      row[x] = d > 0.0f ? d : kNaN;  // also maps NaN to NaN
    }
  }
}

void DepthNoise::applyLateral(cv::Mat& depth, double sigma_px) {
  // Our own bilinear resampling rather than cv::remap: cv::remap propagates NaN through taps of
  // weight 0 and quantises the weights to 1/32 px; here invalid taps are left out and the valid
  // ones renormalised (value and validity are interpolated side by side), and an invalid pixel
  // stays invalid.
  const int rows = depth.rows;
  const int cols = depth.cols;
  scratch_a_.create(rows, cols, CV_32FC1);  // depth with invalid → 0
  scratch_b_.create(rows, cols, CV_32FC1);  // validity 1 / 0
  for (int y = 0; y < rows; ++y) {
    const float* d = depth.ptr<float>(y);
    float* value = scratch_a_.ptr<float>(y);
    float* valid = scratch_b_.ptr<float>(y);
    for (int x = 0; x < cols; ++x) {
      const bool ok = !std::isnan(d[x]);
      value[x] = ok ? d[x] : 0.0f;
      valid[x] = ok ? 1.0f : 0.0f;
    }
  }
  noise_a_.create(rows, cols, CV_32FC1);
  noise_b_.create(rows, cols, CV_32FC1);
  rng_.fill(noise_a_, cv::RNG::NORMAL, cv::Scalar(0.0), cv::Scalar(sigma_px));
  rng_.fill(noise_b_, cv::RNG::NORMAL, cv::Scalar(0.0), cv::Scalar(sigma_px));
  const float max_x = static_cast<float>(cols - 1);
  const float max_y = static_cast<float>(rows - 1);
  const std::size_t stride = scratch_a_.step1();
  const float* value = scratch_a_.ptr<float>();
  const float* valid = scratch_b_.ptr<float>();
  for (int y = 0; y < rows; ++y) {
    const float* du = noise_a_.ptr<float>(y);
    const float* dv = noise_b_.ptr<float>(y);
    const float* centre_valid = scratch_b_.ptr<float>(y);
    float* out = depth.ptr<float>(y);
    for (int x = 0; x < cols; ++x) {
      // Border pixels sample the clamped position (replicated border).
      const float sx = std::clamp(static_cast<float>(x) + du[x], 0.0f, max_x);
      const float sy = std::clamp(static_cast<float>(y) + dv[x], 0.0f, max_y);
      // sx, sy >= 0, so truncation is floor; the last column/row interpolates from its left/top.
      const int x0 = std::min(static_cast<int>(sx), std::max(cols - 2, 0));
      const int y0 = std::min(static_cast<int>(sy), std::max(rows - 2, 0));
      const int x1 = std::min(x0 + 1, cols - 1);
      const int y1 = std::min(y0 + 1, rows - 1);
      const float ax = sx - static_cast<float>(x0);
      const float ay = sy - static_cast<float>(y0);
      const std::size_t i00 = y0 * stride + x0, i01 = y0 * stride + x1;
      const std::size_t i10 = y1 * stride + x0, i11 = y1 * stride + x1;
      const float w00 = (1 - ax) * (1 - ay), w01 = ax * (1 - ay), w10 = (1 - ax) * ay,
                  w11 = ax * ay;
      const float sum = w00 * value[i00] + w01 * value[i01] + w10 * value[i10] + w11 * value[i11];
      const float weight =
          w00 * valid[i00] + w01 * valid[i01] + w10 * valid[i10] + w11 * valid[i11];
      // Invalid pixels stay invalid; a valid one jittered wholly into a hole has no measurement.
      out[x] = (centre_valid[x] > 0.0f && weight > 1e-6f) ? sum / weight : kNaN;
    }
  }
}

void DepthNoise::applyBlur(cv::Mat& depth) {
  // Normalised convolution: blur(depth · valid) / blur(valid) at valid pixels.
  scratch_a_.create(depth.size(), CV_32FC1);
  scratch_b_.create(depth.size(), CV_32FC1);
  for (int y = 0; y < depth.rows; ++y) {
    const float* d = depth.ptr<float>(y);
    float* value = scratch_a_.ptr<float>(y);
    float* valid = scratch_b_.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      const bool ok = !std::isnan(d[x]);
      value[x] = ok ? d[x] : 0.0f;
      valid[x] = ok ? 1.0f : 0.0f;
    }
  }
  const cv::Size kernel(params_.blur_kernel, params_.blur_kernel);
  cv::GaussianBlur(scratch_a_, scratch_a_, kernel, params_.blur_sigma, params_.blur_sigma,
                   cv::BORDER_REPLICATE);
  cv::GaussianBlur(scratch_b_, scratch_b_, kernel, params_.blur_sigma, params_.blur_sigma,
                   cv::BORDER_REPLICATE);
  for (int y = 0; y < depth.rows; ++y) {
    float* d = depth.ptr<float>(y);
    const float* value = scratch_a_.ptr<float>(y);
    const float* weight = scratch_b_.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      if (!std::isnan(d[x])) d[x] = value[x] / weight[x];  // weight >= centre tap > 0
    }
  }
}

void DepthNoise::applyDepth(cv::Mat& depth) {
  noise_a_.create(depth.size(), CV_32FC1);
  rng_.fill(noise_a_, cv::RNG::NORMAL, cv::Scalar(0.0), cv::Scalar(params_.depth_sigma));
  for (int y = 0; y < depth.rows; ++y) {
    float* d = depth.ptr<float>(y);
    const float* n = noise_a_.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      const float v = d[x] + n[x];
      d[x] = v > 0.0f ? v : kNaN;
    }
  }
}

void DepthNoise::applyStereo(cv::Mat& depth) {
  applyLateral(depth, params_.stereo_lateral_sigma_px);

  const int rows = depth.rows;
  const int cols = depth.cols;
  const int radius = params_.stereo_window / 2;
  const float fb = static_cast<float>(params_.stereo_focal_px * params_.stereo_baseline);
  const float q = static_cast<float>(params_.stereo_subpixel);

  // Quantised disparity with a NaN border of `radius` pixels (outside the image = invalid).
  padded_.create(rows + 2 * radius, cols + 2 * radius, CV_32FC1);
  padded_.setTo(cv::Scalar(kNaN));
  // Disparity with invalid → 0, and validity, for the window means.
  scratch_b_.create(rows, cols, CV_32FC1);
  scratch_c_.create(rows, cols, CV_32FC1);
  for (int y = 0; y < rows; ++y) {
    const float* d = depth.ptr<float>(y);
    float* padded = padded_.ptr<float>(y + radius) + radius;
    float* value = scratch_b_.ptr<float>(y);
    float* valid = scratch_c_.ptr<float>(y);
    for (int x = 0; x < cols; ++x) {
      float disparity = kNaN;
      if (!std::isnan(d[x])) {
        disparity = std::round(fb / d[x] * q) / q;
        if (!(disparity > 0.0f)) disparity = kNaN;  // beyond the quantiser's range
      }
      padded[x] = disparity;
      const bool ok = !std::isnan(disparity);
      value[x] = ok ? disparity : 0.0f;
      valid[x] = ok ? 1.0f : 0.0f;
    }
  }
  const cv::Size window(params_.stereo_window, params_.stereo_window);
  cv::boxFilter(scratch_b_, scratch_b_, CV_32F, window, cv::Point(-1, -1), false,
                cv::BORDER_CONSTANT);
  cv::boxFilter(scratch_c_, scratch_c_, CV_32F, window, cv::Point(-1, -1), false,
                cv::BORDER_CONSTANT);

  // Per-offset inlier tolerances: |d_j − mean| · w_j < inlier_distance, w_j = 1 / (1.44 r²).
  const int taps = params_.stereo_window * params_.stereo_window;
  std::vector<float>& tolerance = window_tolerance_;
  tolerance.resize(static_cast<std::size_t>(taps));
  for (int dy = -radius, i = 0; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx, ++i) {
      const double r2 = dx * dx + dy * dy;
      tolerance[i] =
          static_cast<float>(params_.stereo_inlier_distance * (r2 == 0.0 ? 1.0 : 1.44 * r2));
    }
  }
  const float needed = static_cast<float>(params_.stereo_min_inlier_fraction * taps);

  window_mean_.resize(static_cast<std::size_t>(cols));   // window mean of one row
  window_count_.resize(static_cast<std::size_t>(cols));  // inlier count of one row
  float* __restrict mean = window_mean_.data();
  float* __restrict count = window_count_.data();
  for (int y = 0; y < rows; ++y) {
    const float* sum = scratch_b_.ptr<float>(y);
    const float* n = scratch_c_.ptr<float>(y);
    for (int x = 0; x < cols; ++x) {
      mean[x] = n[x] > 0.0f ? sum[x] / n[x] : kNaN;
      count[x] = 0.0f;
    }
    // Row-major over the window keeps the row buffers in L1; NaN taps compare false.
    for (int dy = -radius, i = 0; dy <= radius; ++dy) {
      const float* tap_row = padded_.ptr<float>(y + radius + dy) + radius;
      for (int dx = -radius; dx <= radius; ++dx, ++i) {
        const float* __restrict tap = tap_row + dx;
        const float tol = tolerance[i];
        int x = 0;
#if defined(__SSE2__)
        // The window² passes over each row dominate the stereo model and GCC does not vectorise
        // them at -O2, so by hand (the scalar tail below gives bit-identical results).
        const __m128 vtol = _mm_set1_ps(tol);
        const __m128 one = _mm_set1_ps(1.0f);
        const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
        for (; x + 4 <= cols; x += 4) {
          const __m128 diff =
              _mm_and_ps(_mm_sub_ps(_mm_loadu_ps(tap + x), _mm_loadu_ps(mean + x)), abs_mask);
          const __m128 inlier = _mm_cmplt_ps(diff, vtol);  // false for NaN
          _mm_storeu_ps(count + x, _mm_add_ps(_mm_loadu_ps(count + x), _mm_and_ps(inlier, one)));
        }
#endif
        for (; x < cols; ++x) {
          count[x] += std::fabs(tap[x] - mean[x]) < tol ? 1.0f : 0.0f;
        }
      }
    }
    const float* centre = padded_.ptr<float>(y + radius) + radius;
    float* out = depth.ptr<float>(y);
    for (int x = 0; x < cols; ++x) {
      out[x] = (!std::isnan(centre[x]) && count[x] > needed) ? fb / centre[x] : kNaN;
    }
  }
}

}  // namespace graspldm_ros::sim

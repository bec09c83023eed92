#include "graspldm_ros/perception/depth_filter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

#include "depth_pixels.h"

namespace graspldm_ros::perception {

using detail::kInf;
using detail::kNaN;
using detail::metres;
using detail::typeName;

void DepthFilterParams::validate() const {
  if (median_kernel != 0 && median_kernel != 1 && median_kernel != 3 && median_kernel != 5) {
    throw std::invalid_argument(
        "DepthFilterParams: median_kernel must be 0 or 1 (off), 3 or 5, got " +
        std::to_string(median_kernel));
  }
  if (!std::isfinite(jump_edge_threshold)) {
    throw std::invalid_argument("DepthFilterParams: jump_edge_threshold is not finite");
  }
  if (!std::isfinite(median_min_noise)) {
    throw std::invalid_argument("DepthFilterParams: median_min_noise is not finite");
  }
  if (!(std::isfinite(smooth_sigma) && smooth_sigma <= 5.0f)) {
    throw std::invalid_argument("DepthFilterParams: smooth_sigma must be finite and <= 5 px");
  }
  if (fill_holes_radius < 0 || fill_holes_radius > 8) {
    throw std::invalid_argument("DepthFilterParams: fill_holes_radius must be in [0, 8], got " +
                                std::to_string(fill_holes_radius));
  }
  if (jump_edge_radius < 1 || jump_edge_radius > 3) {
    throw std::invalid_argument("DepthFilterParams: jump_edge_radius must be in [1, 3], got " +
                                std::to_string(jump_edge_radius));
  }
}

DepthFilter::DepthFilter(const DepthFilterParams& params) : params_(params) {
  params_.validate();
  const int side = 2 * params_.jump_edge_radius + 1;
  kernel_ = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(side, side));
  const int fill_side = 2 * params_.fill_holes_radius + 1;
  fill_kernel_ = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(fill_side, fill_side));
}

namespace {

using FilterClock = std::chrono::steady_clock;

double msSince(FilterClock::time_point t) {
  return std::chrono::duration<double, std::milli>(FilterClock::now() - t).count();
}

}  // namespace

// The stages run in this order, each on the whole image in place; every stage records its
// counts and time in stats_.

std::size_t DepthFilter::apply(const cv::Mat& depth, cv::Mat& filtered) {
  const auto start = FilterClock::now();
  if (depth.empty()) throw std::invalid_argument("DepthFilter: empty depth image");
  if (depth.type() != CV_32FC1 && depth.type() != CV_16UC1) {
    throw std::invalid_argument(
        "DepthFilter: depth must be CV_32FC1 (metres) or CV_16UC1 (millimetres), got " +
        typeName(depth.type()));
  }
  if (!filtered.empty() && filtered.data == depth.data) {
    throw std::invalid_argument("DepthFilter: the output must not share the input's pixels");
  }
  stats_ = DepthFilterStats{};
  const std::size_t valid = toMetres(depth, filtered);
  stats_.input_valid = valid;
  if (params_.median_kernel > 1) medianStage(filtered);
  if (params_.jump_edge_threshold > 0.0f) cutJumpEdges(filtered);
  if (params_.fill_holes_radius > 0) fillHoles(filtered);
  if (params_.smooth_sigma > 0.0f) smooth(filtered);
  stats_.output_valid =
      valid - stats_.median_invalid - stats_.jump_edge_invalid + stats_.holes_filled;
  stats_.total_ms = msSince(start);
  return stats_.output_valid;
}

/// Metres with NaN for invalid pixels, straight into the output; returns the valid pixels.
std::size_t DepthFilter::toMetres(const cv::Mat& depth, cv::Mat& filtered) {
  const int rows = depth.rows, cols = depth.cols;
  filtered.create(rows, cols, CV_32FC1);
  std::size_t valid = 0;
  for (int v = 0; v < rows; ++v) {
    float* out = filtered.ptr<float>(v);
    if (depth.type() == CV_32FC1) {
      const float* in = depth.ptr<float>(v);
      for (int u = 0; u < cols; ++u) out[u] = metres(in[u]);
    } else {
      const std::uint16_t* in = depth.ptr<std::uint16_t>(v);
      for (int u = 0; u < cols; ++u) out[u] = metres(in[u]);
    }
    for (int u = 0; u < cols; ++u) valid += out[u] == out[u] ? 1u : 0u;
  }
  return valid;
}

/// Median of the valid neighbourhood, applied when median_min_noise is 0 or the estimated noise
/// (MAD of the residual to the median) reaches it.
void DepthFilter::medianStage(cv::Mat& filtered) {
  const auto t = FilterClock::now();
  const int rows = filtered.rows, cols = filtered.cols;
  zero_filled_.create(rows, cols, CV_32FC1);
  for (int v = 0; v < rows; ++v) {
    const float* in = filtered.ptr<float>(v);
    float* z = zero_filled_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) z[u] = in[u] == in[u] ? in[u] : 0.0f;
  }
  cv::medianBlur(zero_filled_, median_, params_.median_kernel);
  // Robust per-pixel noise: MAD of the residual to the median, on every 2nd row and column
  // (a quarter of the pixels is plenty and keeps the nth_element cheap).
  residuals_.clear();
  for (int v = 0; v < rows; v += 2) {
    const float* in = filtered.ptr<float>(v);
    const float* m = median_.ptr<float>(v);
    for (int u = 0; u < cols; u += 2) {
      if (in[u] == in[u] && m[u] > 0.0f) residuals_.push_back(std::abs(in[u] - m[u]));
    }
  }
  double sigma = kNaN;
  if (!residuals_.empty()) {
    const auto mid = residuals_.begin() + static_cast<std::ptrdiff_t>(residuals_.size() / 2);
    std::nth_element(residuals_.begin(), mid, residuals_.end());
    sigma = 1.4826 * static_cast<double>(*mid);
  }
  stats_.noise_estimate = sigma;
  const bool apply_median =
      params_.median_min_noise <= 0.0f || (sigma == sigma && sigma >= params_.median_min_noise);
  stats_.median_applied = apply_median;
  std::size_t lost = 0;
  for (int v = 0; apply_median && v < rows; ++v) {
    float* out = filtered.ptr<float>(v);
    const float* m = median_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      if (out[u] != out[u]) continue;  // invalid stays invalid
      if (m[u] > 0.0f) {
        out[u] = m[u];
      } else {
        out[u] = kNaN;  // mostly invalid neighbourhood
        ++lost;
      }
    }
  }
  stats_.median_invalid = lost;
  stats_.median_ms = msSince(t);
}

/// Invalidates pixels on depth discontinuities (window max − min above threshold × depth).
void DepthFilter::cutJumpEdges(cv::Mat& filtered) {
  const auto t = FilterClock::now();
  const int rows = filtered.rows, cols = filtered.cols;
  // Window min over valid depths (invalid → +inf) and max (invalid → 0).
  low_.create(rows, cols, CV_32FC1);
  high_.create(rows, cols, CV_32FC1);
  for (int v = 0; v < rows; ++v) {
    const float* in = filtered.ptr<float>(v);
    float* lo = low_.ptr<float>(v);
    float* hi = high_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      const bool ok = in[u] == in[u];
      lo[u] = ok ? in[u] : kInf;
      hi[u] = ok ? in[u] : 0.0f;
    }
  }
  cv::erode(low_, zero_filled_, kernel_);
  cv::dilate(high_, median_, kernel_);
  const float threshold = params_.jump_edge_threshold;
  std::size_t cut = 0;
  for (int v = 0; v < rows; ++v) {
    float* out = filtered.ptr<float>(v);
    const float* lo = zero_filled_.ptr<float>(v);
    const float* hi = median_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      const float d = out[u];
      if (d != d) continue;
      if (hi[u] - lo[u] > threshold * d) {
        out[u] = kNaN;
        ++cut;
      }
    }
  }
  stats_.jump_edge_invalid = cut;
  stats_.jump_edge_ms = msSince(t);
}

/// Fills each invalid pixel with the smallest valid depth in its window (the nearest surface).
void DepthFilter::fillHoles(cv::Mat& filtered) {
  const auto t = FilterClock::now();
  const int rows = filtered.rows, cols = filtered.cols;
  // Window min of the valid depths (invalid → +inf), taken only by invalid pixels.
  low_.create(rows, cols, CV_32FC1);
  for (int v = 0; v < rows; ++v) {
    const float* in = filtered.ptr<float>(v);
    float* lo = low_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) lo[u] = in[u] == in[u] ? in[u] : kInf;
  }
  cv::erode(low_, zero_filled_, fill_kernel_, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT,
            cv::Scalar(kInf));
  std::size_t filled = 0;
  for (int v = 0; v < rows; ++v) {
    float* out = filtered.ptr<float>(v);
    const float* lo = zero_filled_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      if (out[u] == out[u] || !(lo[u] < kInf)) continue;
      out[u] = lo[u];
      ++filled;
    }
  }
  stats_.holes_filled = filled;
  stats_.fill_holes_ms = msSince(t);
}

/// Gaussian smoothing of the valid pixels (invalid ones neither change nor contribute).
void DepthFilter::smooth(cv::Mat& filtered) {
  const auto t = FilterClock::now();
  const int rows = filtered.rows, cols = filtered.cols;
  // Normalised convolution: blur(depth · valid) / blur(valid), at valid pixels only.
  low_.create(rows, cols, CV_32FC1);
  high_.create(rows, cols, CV_32FC1);
  for (int v = 0; v < rows; ++v) {
    const float* in = filtered.ptr<float>(v);
    float* value = low_.ptr<float>(v);
    float* weight = high_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      const bool ok = in[u] == in[u];
      value[u] = ok ? in[u] : 0.0f;
      weight[u] = ok ? 1.0f : 0.0f;
    }
  }
  const int side = 2 * static_cast<int>(std::ceil(2.0f * params_.smooth_sigma)) + 1;
  cv::GaussianBlur(low_, zero_filled_, cv::Size(side, side), params_.smooth_sigma,
                   params_.smooth_sigma, cv::BORDER_CONSTANT);
  cv::GaussianBlur(high_, median_, cv::Size(side, side), params_.smooth_sigma, params_.smooth_sigma,
                   cv::BORDER_CONSTANT);
  for (int v = 0; v < rows; ++v) {
    float* out = filtered.ptr<float>(v);
    const float* value = zero_filled_.ptr<float>(v);
    const float* weight = median_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      if (out[u] == out[u]) out[u] = value[u] / weight[u];  // weight >= the centre tap > 0
    }
  }
  stats_.smooth_ms = msSince(t);
}

}  // namespace graspldm_ros::perception

#include "graspldm_ros/perception/depth_filter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <cstring>
#include <string>

#include <opencv2/imgproc.hpp>

#include "depth_pixels.h"
#include "window_median.h"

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

using Floats8 = float __attribute__((vector_size(32)));
using Ints8 = int __attribute__((vector_size(32)));
using Floats4 = float __attribute__((vector_size(16)));
using Ints4 = int __attribute__((vector_size(16)));

/// Medians of the k × k windows at the pixels (v, u) with v and u even, eight such pixels per
/// step: `padded` is the zero-filled image with r = k / 2 replicated rows and columns on each
/// side (cv::medianBlur's BORDER_REPLICATE) and readable up to column 16·ceil(cols / 16) + 2r + 16;
/// `out` gets (rows + 1) / 2 rows of (cols + 1) / 2 medians.
template <int kK>
__attribute__((always_inline)) inline void sampledMediansImpl(const float* padded,
                                                              std::size_t stride, int rows,
                                                              int cols, float* out) {
  constexpr int kN = kK * kK;
  const int out_cols = (cols + 1) / 2;
  const Ints8 even = {0, 2, 4, 6, 8, 10, 12, 14};
  for (int v = 0; v < rows; v += 2) {
    // Image row v − r + dy is padded row v + dy, image column u − r + dx padded column u + dx.
    const float* base = padded + static_cast<std::size_t>(v) * stride;
    float* out_row = out + static_cast<std::size_t>(v / 2) * static_cast<std::size_t>(out_cols);
    for (int u = 0; u < cols; u += 16) {
      Floats8 w[kN];
      for (int dy = 0; dy < kK; ++dy) {
        const float* p = base + static_cast<std::size_t>(dy) * stride + u;
        for (int dx = 0; dx < kK; ++dx) {
          Floats8 a, b;
          std::memcpy(&a, p + dx, sizeof a);
          std::memcpy(&b, p + dx + 8, sizeof b);
          w[dy * kK + dx] = __builtin_shuffle(a, b, even);
        }
      }
      detail::MedianOf<kN>::median(w);
      float m[8];
      std::memcpy(m, &w[kN / 2], sizeof m);
      const int n = std::min(8, out_cols - u / 2);
      std::memcpy(out_row + u / 2, m, static_cast<std::size_t>(n) * sizeof(float));
    }
  }
}

// One clone per instruction set: AVX2 does a step in one instruction per comparator half.
__attribute__((target_clones("avx2", "default"))) void sampledMedians3(const float* padded,
                                                                       std::size_t stride, int rows,
                                                                       int cols, float* out) {
  sampledMediansImpl<3>(padded, stride, rows, cols, out);
}
__attribute__((target_clones("avx2", "default"))) void sampledMedians5(const float* padded,
                                                                       std::size_t stride, int rows,
                                                                       int cols, float* out) {
  sampledMediansImpl<5>(padded, stride, rows, cols, out);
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
/// (MAD of the residual to the median) reaches it. The estimate needs the median at every 2nd row
/// and column only: those come from the selection network above, and the full cv::medianBlur
/// runs only when the median is applied (per-pixel noise; the gate keeps clean, dex and blurred
/// depth unfiltered).
void DepthFilter::medianStage(cv::Mat& filtered) {
  const auto t = FilterClock::now();
  const int rows = filtered.rows, cols = filtered.cols;
  const int k = params_.median_kernel, r = k / 2;
  const bool always = params_.median_min_noise <= 0.0f;
  double sigma = kNaN;
  if (!always) {
    // Zero-filled copy with r replicated rows / columns around it (and slack on the right for
    // the last eight-pixel step).
    const int padded_cols = (cols + 15) / 16 * 16 + 2 * r + 16;
    padded_.create(rows + 2 * r, padded_cols, CV_32FC1);
    for (int pv = 0; pv < rows + 2 * r; ++pv) {
      const float* in = filtered.ptr<float>(std::clamp(pv - r, 0, rows - 1));
      float* z = padded_.ptr<float>(pv);
      for (int u = 0; u < cols; ++u) z[u + r] = in[u] == in[u] ? in[u] : 0.0f;
      for (int u = 0; u < r; ++u) z[u] = z[r];
      for (int u = cols + r; u < padded_cols; ++u) z[u] = z[cols + r - 1];
    }
    const int sample_cols = (cols + 1) / 2;
    samples_.create((rows + 1) / 2, sample_cols, CV_32FC1);
    const std::size_t stride = padded_.step1();
    if (k == 5) {
      sampledMedians5(padded_.ptr<float>(0), stride, rows, cols, samples_.ptr<float>(0));
    } else {
      sampledMedians3(padded_.ptr<float>(0), stride, rows, cols, samples_.ptr<float>(0));
    }
    // Robust per-pixel noise: MAD of the residual to the median, on every 2nd row and column
    // (a quarter of the pixels is plenty and keeps the nth_element cheap).
    residuals_.clear();
    for (int v = 0; v < rows; v += 2) {
      const float* in = filtered.ptr<float>(v);
      const float* m = samples_.ptr<float>(v / 2);
      for (int u = 0; u < cols; u += 2) {
        if (in[u] == in[u] && m[u / 2] > 0.0f) residuals_.push_back(std::abs(in[u] - m[u / 2]));
      }
    }
    if (!residuals_.empty()) {
      const auto mid = residuals_.begin() + static_cast<std::ptrdiff_t>(residuals_.size() / 2);
      std::nth_element(residuals_.begin(), mid, residuals_.end());
      sigma = 1.4826 * static_cast<double>(*mid);
    }
  }
  const bool apply_median = always || (sigma == sigma && sigma >= params_.median_min_noise);
  std::size_t lost = 0;
  if (apply_median) {
    zero_filled_.create(rows, cols, CV_32FC1);
    for (int v = 0; v < rows; ++v) {
      const float* in = filtered.ptr<float>(v);
      float* z = zero_filled_.ptr<float>(v);
      for (int u = 0; u < cols; ++u) z[u] = in[u] == in[u] ? in[u] : 0.0f;
    }
    cv::medianBlur(zero_filled_, median_, k);
    if (always) sigma = noiseFromFullMedian(filtered);
    for (int v = 0; v < rows; ++v) {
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
  }
  stats_.noise_estimate = sigma;
  stats_.median_applied = apply_median;
  stats_.median_invalid = lost;
  stats_.median_ms = msSince(t);
}

/// σ̂ from the full median image (median_ holds cv::medianBlur of the unfiltered depth), for
/// the stats when the median runs unconditionally.
double DepthFilter::noiseFromFullMedian(const cv::Mat& filtered) {
  residuals_.clear();
  for (int v = 0; v < filtered.rows; v += 2) {
    const float* in = filtered.ptr<float>(v);
    const float* m = median_.ptr<float>(v);
    for (int u = 0; u < filtered.cols; u += 2) {
      if (in[u] == in[u] && m[u] > 0.0f) residuals_.push_back(std::abs(in[u] - m[u]));
    }
  }
  if (residuals_.empty()) return kNaN;
  const auto mid = residuals_.begin() + static_cast<std::ptrdiff_t>(residuals_.size() / 2);
  std::nth_element(residuals_.begin(), mid, residuals_.end());
  return 1.4826 * static_cast<double>(*mid);
}

/// The flying-pixel test of cutJumpEdges for a radius known at compile time (so that the window
/// loops unroll and the row loops vectorise).
// Four pixels at a time in GCC vector types (SSE2 width, the baseline): the compiler does not
// if-convert the scalar compare-and-select loops (float compares may trap), a vector select it
// emits as is.
inline Floats4 load4(const float* p) {
  Floats4 x;
  std::memcpy(&x, p, sizeof x);
  return x;
}
inline void store4(float* p, Floats4 x) { std::memcpy(p, &x, sizeof x); }
inline float minOf(float a, float b) { return b < a ? b : a; }
inline float maxOf(float a, float b) { return a < b ? b : a; }

/// The flying-pixel test of cutJumpEdges for a radius known at compile time, one row at a time:
/// the column min / max of rows v − r .. v + r into two row buffers (cache-resident), then the
/// row min / max and the test, in place. Rows above v are read from copies made before they were
/// changed (`saved`: 2r + 1 rows, a ring), so every window sees the unfiltered depths.
template <int kR>
std::size_t jumpEdgePass(cv::Mat& filtered, std::vector<float>& scratch, float threshold) {
  const int rows = filtered.rows, cols = filtered.cols;
  const auto width = static_cast<std::size_t>(cols);
  constexpr int kRing = 2 * kR + 1;
  scratch.resize(width * (kRing + 2));
  float* lo = scratch.data();
  float* hi = lo + width;
  auto saved = [&](int w) { return hi + width + width * static_cast<std::size_t>(w % kRing); };
  const Floats4 inf4 = {kInf, kInf, kInf, kInf};
  const Floats4 zero4 = {};
  const Floats4 nan4 = {kNaN, kNaN, kNaN, kNaN};
  const Floats4 threshold4 = {threshold, threshold, threshold, threshold};
  const int blocks = cols / 4 * 4;
  std::size_t cut = 0;
  for (int v = 0; v < rows; ++v) {
    const int first = std::max(0, v - kR), last = std::min(rows - 1, v + kR);
    // Rows >= v are still unchanged; rows < v come from their saved copies.
    std::memcpy(saved(v), filtered.ptr<float>(v), width * sizeof(float));
    for (int w = first; w <= last; ++w) {
      const float* in = w <= v ? saved(w) : filtered.ptr<float>(w);
      int u = 0;
      for (; u < blocks; u += 4) {
        const Floats4 x = load4(in + u);
        const Floats4 x_lo = x == x ? x : inf4, x_hi = x == x ? x : zero4;
        if (w == first) {
          store4(lo + u, x_lo);
          store4(hi + u, x_hi);
        } else {
          const Floats4 a = load4(lo + u), b = load4(hi + u);
          store4(lo + u, x_lo < a ? x_lo : a);
          store4(hi + u, b < x_hi ? x_hi : b);
        }
      }
      for (; u < cols; ++u) {
        const float x = in[u];
        lo[u] = w == first ? (x == x ? x : kInf) : minOf(lo[u], x == x ? x : kInf);
        hi[u] = w == first ? (x == x ? x : 0.0f) : maxOf(hi[u], x == x ? x : 0.0f);
      }
    }
    float* out = filtered.ptr<float>(v);
    auto one = [&](int u) {
      float window_lo = kInf, window_hi = 0.0f;
      for (int x = std::max(0, u - kR); x <= std::min(cols - 1, u + kR); ++x) {
        window_lo = minOf(window_lo, lo[x]);
        window_hi = maxOf(window_hi, hi[x]);
      }
      const float d = out[u];
      if (d == d && window_hi - window_lo > threshold * d) {
        out[u] = kNaN;
        ++cut;
      }
    };
    int u = 0;
    for (; u < std::min(kR, cols); ++u) one(u);
    Ints4 dropped = {};
    for (; u + 4 + kR <= cols; u += 4) {
      Floats4 window_lo = load4(lo + u - kR), window_hi = load4(hi + u - kR);
      for (int x = 1; x <= 2 * kR; ++x) {
        const Floats4 a = load4(lo + u - kR + x), b = load4(hi + u - kR + x);
        window_lo = a < window_lo ? a : window_lo;
        window_hi = window_hi < b ? b : window_hi;
      }
      const Floats4 d = load4(out + u);
      const Ints4 drop = (d == d) & (window_hi - window_lo > threshold4 * d);
      store4(out + u, drop ? nan4 : d);
      dropped -= drop;  // true lanes are −1
    }
    for (int lane = 0; lane < 4; ++lane) cut += static_cast<std::size_t>(dropped[lane]);
    for (; u < cols; ++u) one(u);
  }
  return cut;
}

/// Invalidates pixels on depth discontinuities (window max − min above threshold × depth): the
/// min / max of the valid depths in the window (invalid → +inf / 0, pixels outside the image
/// left out, as cv::erode / cv::dilate's default border), row by row in place (jumpEdgePass).
void DepthFilter::cutJumpEdges(cv::Mat& filtered) {
  const auto t = FilterClock::now();
  const float threshold = params_.jump_edge_threshold;
  switch (params_.jump_edge_radius) {
    case 1:
      stats_.jump_edge_invalid = jumpEdgePass<1>(filtered, rows_, threshold);
      break;
    case 2:
      stats_.jump_edge_invalid = jumpEdgePass<2>(filtered, rows_, threshold);
      break;
    default:
      stats_.jump_edge_invalid = jumpEdgePass<3>(filtered, rows_, threshold);
      break;
  }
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

#include "fused_kernels.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

// One clone per instruction set, chosen once by the dynamic loader (ifunc): the loops below are
// written so that GCC vectorises them (no calls, no branches in the inner loops; the sums of the
// layer norm through `omp simd` reductions, built with -fopenmp-simd: no OpenMP runtime).
#define GRASPLDM_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))

namespace graspldm_ros::model::kernels {

namespace {

/// e^x for x in float range, within 2 ulp (Cephes' expf polynomial on x − k ln 2, 2^k from the
/// exponent bits): inlined so that the loops that call it vectorise.
inline float expApprox(float x) {
  x = std::min(std::max(x, -87.0f), 88.0f);
  // Round to nearest by the 1.5 · 2^23 trick (std::floor does not vectorise here).
  const float k = (x * 1.44269504088896341f + 12582912.0f) - 12582912.0f;
  const float r = x - k * 0.693359375f + k * 2.12194440e-4f;
  float p = 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  const float y = p * r * r + r + 1.0f;
  const std::int32_t bits = (static_cast<std::int32_t>(k) + 127) << 23;
  return y * __builtin_bit_cast(float, bits);
}

inline float siluOf(float v) { return v / (1.0f + expApprox(-v)); }

}  // namespace

GRASPLDM_CLONES void addBias(float* x, const float* bias, int rows, int cols) {
  for (int r = 0; r < rows; ++r) {
    float* row = x + static_cast<std::size_t>(r) * cols;
    for (int c = 0; c < cols; ++c) row[c] += bias[c];
  }
}

GRASPLDM_CLONES void addBiasRelu(float* x, const float* bias, int rows, int cols) {
  for (int r = 0; r < rows; ++r) {
    float* row = x + static_cast<std::size_t>(r) * cols;
    for (int c = 0; c < cols; ++c) row[c] = std::max(row[c] + bias[c], 0.0f);
  }
}

GRASPLDM_CLONES void addBiasSilu(float* x, const float* bias, int rows, int cols) {
  for (int r = 0; r < rows; ++r) {
    float* row = x + static_cast<std::size_t>(r) * cols;
    for (int c = 0; c < cols; ++c) row[c] = siluOf(row[c] + bias[c]);
  }
}

GRASPLDM_CLONES void silu(float* x, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) x[i] = siluOf(x[i]);
}

GRASPLDM_CLONES void layerNorm(const float* x, float* y, int rows, int cols, const float* weight,
                               const float* bias, float eps, const float* gamma, const float* beta,
                               bool silu_after) {
  const float inv_cols = 1.0f / static_cast<float>(cols);
  for (int r = 0; r < rows; ++r) {
    const float* in = x + static_cast<std::size_t>(r) * cols;
    float* out = y + static_cast<std::size_t>(r) * cols;
    float sum = 0.0f;
#pragma omp simd reduction(+ : sum)
    for (int c = 0; c < cols; ++c) sum += in[c];
    const float mean = sum * inv_cols;
    float sq = 0.0f;
#pragma omp simd reduction(+ : sq)
    for (int c = 0; c < cols; ++c) sq += (in[c] - mean) * (in[c] - mean);
    const float rstd = 1.0f / std::sqrt(sq * inv_cols + eps);
    for (int c = 0; c < cols; ++c) out[c] = (in[c] - mean) * rstd * weight[c] + bias[c];
    if (gamma)
      for (int c = 0; c < cols; ++c) out[c] = out[c] * (1.0f + gamma[c]) + beta[c];
    if (silu_after)
      for (int c = 0; c < cols; ++c) out[c] = siluOf(out[c]);
  }
}

GRASPLDM_CLONES void segmentMax(const float* x, const int* counts, int segments, int cols,
                                float* out) {
  for (int g = 0; g < segments; ++g) {
    float* o = out + static_cast<std::size_t>(g) * cols;
    std::copy_n(x, cols, o);
    x += cols;
    for (int k = 1; k < counts[g]; ++k, x += cols)
      for (int c = 0; c < cols; ++c) o[c] = std::max(o[c], x[c]);
  }
}

GRASPLDM_CLONES void ddimStep(float* x, const float* eps, std::size_t n, float sqrt_one_minus_a,
                              float inv_sqrt_a, float sqrt_a, float inv_sqrt_one_minus_a,
                              float clip, float sqrt_a_prev, float dir) {
  if (clip > 0.0f) {
    for (std::size_t i = 0; i < n; ++i) {
      const float x0 =
          std::min(std::max((x[i] - sqrt_one_minus_a * eps[i]) * inv_sqrt_a, -clip), clip);
      const float e = (x[i] - sqrt_a * x0) * inv_sqrt_one_minus_a;
      x[i] = sqrt_a_prev * x0 + dir * e;
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const float x0 = (x[i] - sqrt_one_minus_a * eps[i]) * inv_sqrt_a;
      x[i] = sqrt_a_prev * x0 + dir * eps[i];
    }
  }
}

GRASPLDM_CLONES void unstandardise(float* x, int rows, int cols, float clip, const float* scale,
                                   const float* shift) {
  for (int r = 0; r < rows; ++r) {
    float* row = x + static_cast<std::size_t>(r) * cols;
    for (int c = 0; c < cols; ++c)
      row[c] = std::min(std::max(row[c], -clip), clip) * scale[c] + shift[c];
  }
}

}  // namespace graspldm_ros::model::kernels

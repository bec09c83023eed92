// Element-wise kernels of the fused inference forward (fused_forward.h): row-major float
// buffers, one thread. Each is compiled for AVX-512, AVX2 and plain x86-64 and picked at load
// time (GCC target_clones), so the library runs on any x86-64 and uses the wide units where they
// are. No torch here.
#pragma once

#include <cstddef>

namespace graspldm_ros::model::kernels {

/// x[r, c] += bias[c].
void addBias(float* x, const float* bias, int rows, int cols);
/// x[r, c] = relu(x[r, c] + bias[c]).
void addBiasRelu(float* x, const float* bias, int rows, int cols);
/// x[r, c] = silu(x[r, c] + bias[c]).
void addBiasSilu(float* x, const float* bias, int rows, int cols);
/// x = silu(x) in place (n values).
void silu(float* x, std::size_t n);

/// y[r] = LayerNorm(x[r]) · weight + bias (biased variance, eps inside the square root), then,
/// when `gamma` is given, FiLM: y · (1 + gamma) + beta (gamma, beta: one row for all rows).
/// With `silu_after` the result goes through SiLU. y may not alias x.
void layerNorm(const float* x, float* y, int rows, int cols, const float* weight, const float* bias,
               float eps, const float* gamma, const float* beta, bool silu_after);

/// out[g, c] = max over the rows of segment g of x[·, c]; segment g has counts[g] ≥ 1 rows, the
/// segments follow each other in x.
void segmentMax(const float* x, const int* counts, int segments, int cols, float* out);

/// One deterministic DDIM step (η = 0) on n values, with the coefficients of ε-prediction:
/// x0 = (x − s1 ε) · inv_s0, clipped to ±clip (clip > 0), ε recomputed from the clipped x0,
/// x ← a_prev_sqrt · x0 + dir · ε.
void ddimStep(float* x, const float* eps, std::size_t n, float sqrt_one_minus_a, float inv_sqrt_a,
              float sqrt_a, float inv_sqrt_one_minus_a, float clip, float sqrt_a_prev, float dir);

/// x = clamp(x, ±clip) · scale[c] + shift[c] (the standardised latent back to the VAE's).
void unstandardise(float* x, int rows, int cols, float clip, const float* scale,
                   const float* shift);

}  // namespace graspldm_ros::model::kernels

// Exact medians of k × k windows (k = 3 or 5) at a subset of pixels, eight pixels at a time:
// the depth filter's noise gate needs the median only at every 2nd row and column, where
// cv::medianBlur would compute all of them (four times the work). Internal to src/perception.
//
// The median is a selection network: Batcher's odd–even merge sort of the next power of two,
// minus the comparators that only move the +inf padding, minus those the middle output does not
// depend on (pruned backwards), generated at compile time. min / max are exact, so the values
// equal cv::medianBlur's (same multiset, same middle element); test_perception checks it.
#pragma once

#include <array>
#include <cstddef>
#include <utility>

namespace graspldm_ros::perception::detail {

/// Comparator list of a median network for n inputs (output: wire n / 2).
struct MedianNetwork {
  static constexpr int kMaxOps = 256;
  int count = 0;
  int lo[kMaxOps] = {};    ///< receives min(lo, hi) ...
  int hi[kMaxOps] = {};    ///< ... and max(lo, hi)
  int kind[kMaxOps] = {};  ///< 0: both outputs needed, 1: only the min, 2: only the max
};

constexpr MedianNetwork makeMedianNetwork(int n) {
  int size = 1;
  while (size < n) size *= 2;
  // Batcher's odd–even merge sort on `size` wires; comparators touching a wire >= n only move
  // +inf padding (always on the higher wire) and are left out.
  MedianNetwork all;
  for (int p = 1; p < size; p *= 2) {
    for (int k = p; k >= 1; k /= 2) {
      for (int j = k % p; j + k < size; j += 2 * k) {
        for (int i = 0; i < k && i + j + k < size; ++i) {
          const int a = i + j, b = i + j + k;
          if (a / (2 * p) != b / (2 * p) || b >= n) continue;
          all.lo[all.count] = a;
          all.hi[all.count] = b;
          ++all.count;
        }
      }
    }
  }
  // Backwards from the middle wire: keep a comparator when one of its outputs is needed.
  bool needed[64] = {};
  needed[n / 2] = true;
  MedianNetwork reversed;
  for (int c = all.count - 1; c >= 0; --c) {
    const int a = all.lo[c], b = all.hi[c];
    if (!needed[a] && !needed[b]) continue;
    reversed.lo[reversed.count] = a;
    reversed.hi[reversed.count] = b;
    reversed.kind[reversed.count] = needed[a] && needed[b] ? 0 : (needed[a] ? 1 : 2);
    ++reversed.count;
    needed[a] = needed[b] = true;
  }
  MedianNetwork net;
  net.count = reversed.count;
  for (int c = 0; c < net.count; ++c) {
    net.lo[c] = reversed.lo[net.count - 1 - c];
    net.hi[c] = reversed.hi[net.count - 1 - c];
    net.kind[c] = reversed.kind[net.count - 1 - c];
  }
  return net;
}

template <int kN>
struct MedianOf {
  static constexpr MedianNetwork kNet = makeMedianNetwork(kN);

  // Vectors only through pointers: no vector passed or returned by value, so a caller compiled
  // for a wider instruction set inlines all of it (no ABI change between targets).
  template <typename V, int kOp>
  __attribute__((always_inline)) static inline void step(V* w) {
    constexpr int a = kNet.lo[kOp], b = kNet.hi[kOp], kind = kNet.kind[kOp];
    const V x = w[a], y = w[b];
    if constexpr (kind != 2) w[a] = x < y ? x : y;
    if constexpr (kind != 1) w[b] = x < y ? y : x;
  }
  template <typename V, std::size_t... kOps>
  __attribute__((always_inline)) static inline void run(V* w, std::index_sequence<kOps...>) {
    (step<V, static_cast<int>(kOps)>(w), ...);
  }
  /// Leaves the median of w[0 .. kN) in w[kN / 2] (lane-wise for vector types); the other
  /// entries are scrambled.
  template <typename V>
  __attribute__((always_inline)) static inline void median(V* w) {
    run(w, std::make_index_sequence<static_cast<std::size_t>(kNet.count)>{});
  }
};

}  // namespace graspldm_ros::perception::detail

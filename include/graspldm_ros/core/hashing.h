// Stable 64-bit hashes for everything that must not depend on the platform or on scheduling:
// object splits, per-object seeds, shard membership, cache keys.
#ifndef GRASPLDM_ROS_CORE_HASHING_H
#define GRASPLDM_ROS_CORE_HASHING_H

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace graspldm_ros::core {

/// FNV-1a, 64 bits, over bytes; feed it in pieces with add().
struct Fnv1a64 {
  std::uint64_t value = 0xcbf29ce484222325ull;
  void add(const void* data, std::size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) {
      value ^= p[i];
      value *= 0x100000001b3ull;
    }
  }
  /// The bytes of a trivially copyable value (same-platform caches only: endianness).
  template <typename T>
  void add(const T& v) {
    add(&v, sizeof(T));
  }
};

/// FNV-1a 64 of a text.
inline std::uint64_t fnv1a64(std::string_view text) {
  Fnv1a64 h;
  h.add(text.data(), text.size());
  return h.value;
}

/// splitmix64's output function: FNV-1a alone leaves the high bits of similar names correlated.
inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace graspldm_ros::core

#endif  // GRASPLDM_ROS_CORE_HASHING_H

// Counts every heap allocation of the executable that includes this header (include it in ONE
// translation unit only: it defines the C allocation functions).
//
// operator new alone is not enough: Eigen matrices and PCL clouds (Eigen::aligned_allocator)
// allocate with std::malloc. Defining malloc & co. in the executable interposes them for every
// library (ELF symbol lookup finds the executable first); each forwards to glibc's own
// implementation (__libc_malloc & co., exported by glibc for exactly this use), so behaviour is
// unchanged and only a relaxed atomic increment is added. glibc-only, like the rest of the
// project's test set-up.
#ifndef GRASPLDM_ROS_TEST_PERCEPTION_ALLOCATION_COUNTER_H
#define GRASPLDM_ROS_TEST_PERCEPTION_ALLOCATION_COUNTER_H

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>

namespace graspldm_ros::testing {
/// Allocations (malloc, calloc, realloc, memalign, posix_memalign, aligned_alloc, and so every
/// operator new) since the start of the program.
inline std::atomic<long> g_heap_allocations{0};
inline long heapAllocations() { return g_heap_allocations.load(std::memory_order_relaxed); }
}  // namespace graspldm_ros::testing

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* p);

inline void countAllocation() noexcept {
  graspldm_ros::testing::g_heap_allocations.fetch_add(1, std::memory_order_relaxed);
}

void* malloc(std::size_t size) noexcept {
  countAllocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  countAllocation();
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  countAllocation();
  return __libc_realloc(p, size);
}
void free(void* p) noexcept { __libc_free(p); }
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  countAllocation();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  countAllocation();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  countAllocation();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr && size != 0) return ENOMEM;
  *out = p;
  return 0;
}
}

#endif  // GRASPLDM_ROS_TEST_PERCEPTION_ALLOCATION_COUNTER_H

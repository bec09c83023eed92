// The worker pool of the batch tools (dataset generation, ACRONYM re-labelling): `jobs` threads
// take the indices 0 .. n-1 one at a time, in order, so slow items do not hold up a fixed share
// of the others. Results are meant to be stored by index, which makes the output the same for
// any number of jobs. Header-only, ROS-free.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace graspldm_ros::core {

/// Calls `body(index, worker)` for every index in [0, n) on min(jobs, n) threads (worker in
/// [0, threads), for per-thread state such as a simulator world); jobs < 1 counts as 1, and one
/// job runs on the calling thread. The first exception thrown by `body` stops the handing out of
/// indices and is rethrown here once every thread has finished.
template <typename Body>
void parallelFor(std::size_t n, int jobs, Body&& body) {
  const std::size_t threads = std::max<std::size_t>(
      1, std::min<std::size_t>(n, static_cast<std::size_t>(std::max(jobs, 1))));
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&](std::size_t w) {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      try {
        body(i, w);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next.store(n);  // no new indices; items already started finish
        return;
      }
    }
  };
  if (threads == 1) {
    worker(0);
  } else {
    std::vector<std::thread> pool;
    pool.reserve(threads);
    for (std::size_t w = 0; w < threads; ++w) pool.emplace_back(worker, w);
    for (auto& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace graspldm_ros::core

// core::parallelFor, the worker pool of dataset generation and evaluate_acronym.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "graspldm_ros/core/worker_pool.h"

namespace core = graspldm_ros::core;

TEST(WorkerPool, EveryIndexRunsOnceOnAtMostJobsWorkers) {
  for (const int jobs : {1, 2, 4}) {
    std::vector<std::atomic<int>> calls(101);
    std::mutex mutex;
    std::set<std::size_t> workers;
    std::set<std::thread::id> threads;
    core::parallelFor(calls.size(), jobs, [&](std::size_t i, std::size_t worker) {
      ++calls[i];
      std::lock_guard<std::mutex> lock(mutex);
      workers.insert(worker);
      threads.insert(std::this_thread::get_id());
    });
    for (const auto& c : calls) EXPECT_EQ(c.load(), 1);
    EXPECT_LE(workers.size(), static_cast<std::size_t>(jobs));
    EXPECT_LT(*workers.rbegin(), static_cast<std::size_t>(jobs));
    EXPECT_EQ(workers.size(), threads.size());  // one worker index per thread
  }
}

TEST(WorkerPool, OneJobRunsInOrderOnTheCallingThread) {
  std::vector<std::size_t> order;
  const std::thread::id caller = std::this_thread::get_id();
  core::parallelFor(5, 0, [&](std::size_t i, std::size_t worker) {
    EXPECT_EQ(worker, 0u);
    EXPECT_EQ(std::this_thread::get_id(), caller);
    order.push_back(i);
  });
  EXPECT_EQ(order, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  int calls = 0;
  core::parallelFor(0, 4, [&](std::size_t, std::size_t) { ++calls; });
  EXPECT_EQ(calls, 0);
}

TEST(WorkerPool, TheFirstExceptionIsRethrownAfterTheWorkersStop) {
  std::atomic<int> after{0};
  EXPECT_THROW(core::parallelFor(1000, 3,
                                 [&](std::size_t i, std::size_t) {
                                   if (i == 10) throw std::runtime_error("item 10");
                                   if (i > 200) ++after;
                                   std::this_thread::sleep_for(std::chrono::microseconds(200));
                                 }),
               std::runtime_error);
  // Indices are no longer handed out once one failed (a few already taken may still run).
  EXPECT_LT(after.load(), 790);
}

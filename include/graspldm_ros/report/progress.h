// Progress line for long jobs (dataset generation, training, evaluation).
//
// On a terminal it redraws one line with \r: label, a bar, done/total, rate and ETA, e.g.
//   dataset [#########.......]  912/2000  45.6 %  3.2 obj/min  ETA 5m12s
// When the stream is not a terminal (CI logs, redirected output) it prints a full line at most
// every `log_interval` seconds and at the end, so logs stay short. The rate is measured over the
// items done in this run (a resumed job that starts at `initial` does not claim their speed).
// Thread-safe: workers may call add() concurrently. ROS-free.
#pragma once

#include <chrono>
#include <cstddef>
#include <iosfwd>
#include <mutex>
#include <string>

namespace graspldm_ros::report {

class ProgressBar {
 public:
  /// `unit` is printed after the rate ("obj", "grasps", "steps"); `per_minute` prints the rate
  /// per minute instead of per second (for slow items such as objects).
  ProgressBar(std::string label, std::size_t total, std::string unit = "it",
              bool per_minute = false, std::ostream* out = nullptr /* std::cerr */,
              double log_interval = 10.0, std::size_t initial = 0);
  ~ProgressBar();  ///< calls finish() if not yet finished

  void add(std::size_t n = 1);
  void set(std::size_t done);
  /// Extra text shown after the ETA (e.g. "loss 0.123").
  void setSuffix(const std::string& suffix);
  /// Prints the final line (with the total time) and a newline; idempotent.
  void finish();

  std::size_t done() const;
  /// Items per second over this run so far (0 before the first item).
  double rate() const;
  /// The line that would be printed now (without \r or newline); for tests.
  std::string line() const;

 private:
  void printLocked(bool force);
  std::string lineLocked() const;

  std::string label_, unit_, suffix_;
  std::size_t total_ = 0, initial_ = 0, done_ = 0;
  bool per_minute_ = false, tty_ = false, finished_ = false;
  std::ostream* out_;
  double log_interval_;
  std::chrono::steady_clock::time_point start_, last_print_;
  mutable std::mutex mutex_;
};

/// "1h02m", "5m12s", "42s" for a number of seconds ("--" when not finite).
std::string formatDuration(double seconds);

}  // namespace graspldm_ros::report

#include "graspldm_ros/report/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

namespace graspldm_ros::report {

namespace {

constexpr int kBarWidth = 20;
// A terminal redraw costs a write; busy workers calling add() need not pay it every item.
constexpr double kTtyRedrawSeconds = 0.1;

double secondsBetween(std::chrono::steady_clock::time_point a,
                      std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

std::string formatRate(double rate) {
  char buffer[32];
  if (rate >= 100.0) {
    std::snprintf(buffer, sizeof(buffer), "%.0f", rate);
  } else if (rate >= 1.0) {
    std::snprintf(buffer, sizeof(buffer), "%.1f", rate);
  } else {
    std::snprintf(buffer, sizeof(buffer), "%.3g", rate);
  }
  return buffer;
}

}  // namespace

std::string formatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0.0) return "--";
  const long long total = std::llround(seconds);
  const long long h = total / 3600, m = (total % 3600) / 60, s = total % 60;
  char buffer[48];
  if (h > 0) {
    // Hours are shown with minutes rounded, so 1h59m59s reads 2h00m, not 1h59m.
    const long long minutes = std::llround(seconds / 60.0);
    std::snprintf(buffer, sizeof(buffer), "%lldh%02lldm", minutes / 60, minutes % 60);
  } else if (m > 0) {
    std::snprintf(buffer, sizeof(buffer), "%lldm%02llds", m, s);
  } else {
    std::snprintf(buffer, sizeof(buffer), "%llds", s);
  }
  return buffer;
}

ProgressBar::ProgressBar(std::string label, std::size_t total, std::string unit, bool per_minute,
                         std::ostream* out, double log_interval, std::size_t initial)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      initial_(initial),
      done_(initial),
      per_minute_(per_minute),
      out_(out ? out : &std::cerr),
      log_interval_(log_interval),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {
  // Only the standard streams have a known file descriptor; any other stream is a log.
  if (out_ == &std::cerr || out_ == &std::clog) {
    tty_ = ::isatty(STDERR_FILENO) != 0;
  } else if (out_ == &std::cout) {
    tty_ = ::isatty(STDOUT_FILENO) != 0;
  }
  if (tty_) {
    std::lock_guard<std::mutex> lock(mutex_);
    printLocked(true);
  }
}

ProgressBar::~ProgressBar() {
  try {
    finish();
  } catch (...) {
    // A destructor must not throw; a failed final line is not worth a terminate().
  }
}

void ProgressBar::add(std::size_t n) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_ += n;
  printLocked(false);
}

void ProgressBar::set(std::size_t done) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_ = done;
  printLocked(false);
}

void ProgressBar::setSuffix(const std::string& suffix) {
  std::lock_guard<std::mutex> lock(mutex_);
  suffix_ = suffix;
}

void ProgressBar::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  const std::string text = lineLocked();
  if (tty_) {
    *out_ << '\r' << text << "\033[K\n";
  } else {
    *out_ << text << '\n';
  }
  out_->flush();
}

std::size_t ProgressBar::done() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return done_;
}

double ProgressBar::rate() const {
  std::lock_guard<std::mutex> lock(mutex_);
  const double elapsed = secondsBetween(start_, std::chrono::steady_clock::now());
  if (done_ <= initial_ || elapsed <= 0.0) return 0.0;
  return static_cast<double>(done_ - initial_) / elapsed;
}

std::string ProgressBar::line() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lineLocked();
}

void ProgressBar::printLocked(bool force) {
  if (finished_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = secondsBetween(last_print_, now);
  if (tty_) {
    if (!force && since < kTtyRedrawSeconds && done_ != total_) return;
    // \033[K clears what a longer previous line left behind.
    *out_ << '\r' << lineLocked() << "\033[K";
  } else {
    if (!force && since < log_interval_) return;
    *out_ << lineLocked() << '\n';
  }
  out_->flush();
  last_print_ = now;
}

std::string ProgressBar::lineLocked() const {
  const double elapsed = secondsBetween(start_, std::chrono::steady_clock::now());
  const std::size_t run_done = done_ > initial_ ? done_ - initial_ : 0;
  const double per_second = elapsed > 0.0 ? static_cast<double>(run_done) / elapsed : 0.0;

  std::string text = label_;
  char buffer[96];
  if (total_ > 0) {
    const double fraction = std::min(1.0, static_cast<double>(done_) / total_);
    const int filled = static_cast<int>(fraction * kBarWidth);
    text += " [" + std::string(filled, '#') + std::string(kBarWidth - filled, '.') + "]";
    const std::string total_text = std::to_string(total_);
    std::snprintf(buffer, sizeof(buffer), "  %*zu/%s  %5.1f %%",
                  static_cast<int>(total_text.size()), done_, total_text.c_str(),
                  100.0 * static_cast<double>(done_) / total_);
    text += buffer;
  } else {
    text += "  " + std::to_string(done_);  // unknown total: count only
  }
  if (run_done > 0) {
    const double shown = per_minute_ ? per_second * 60.0 : per_second;
    text += "  " + formatRate(shown) + " " + unit_ + (per_minute_ ? "/min" : "/s");
  } else {
    text += "  -- " + unit_ + (per_minute_ ? "/min" : "/s");
  }
  if (finished_) {
    text += "  done in " + formatDuration(elapsed);
  } else if (total_ > 0) {
    const double remaining = done_ >= total_ ? 0.0 : static_cast<double>(total_ - done_);
    const double eta = per_second > 0.0 ? remaining / per_second : std::nan("");
    text += "  ETA " + formatDuration(eta);
  }
  if (!suffix_.empty()) text += "  " + suffix_;
  return text;
}

}  // namespace graspldm_ros::report

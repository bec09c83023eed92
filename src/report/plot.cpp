// The figures are drawn by gnuplot (pngcairo: anti-aliased lines, proper fonts, ticks and
// legends). Each call builds one gnuplot script with the data inlined as datablocks, pipes it
// into a gnuplot child process and waits for it; nothing is written but the PNG itself.
#include "graspldm_ros/report/plot.h"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <stdexcept>

extern char** environ;

namespace graspldm_ros::report {

namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Tableau-10: distinguishable hues that survive print and most colour blindness.
const char* const kPalette[] = {"1f77b4", "ff7f0e", "2ca02c", "d62728", "9467bd",
                                "8c564b", "e377c2", "7f7f7f", "bcbd22", "17becf"};

// `opacity` 1 = opaque; gnuplot's "#AARRGGBB" counts transparency in the AA byte.
std::string colour(std::size_t i, double opacity = 1.0) {
  const std::string rgb = kPalette[i % (sizeof(kPalette) / sizeof(kPalette[0]))];
  if (opacity >= 1.0) return "rgb '#" + rgb + "'";
  char aa[3];
  std::snprintf(aa, sizeof(aa), "%02x", static_cast<int>(std::lround(255 * (1.0 - opacity))));
  return "rgb '#" + std::string(aa) + rgb + "'";
}

// A gnuplot single-quoted string: no escapes are interpreted, '' is a quote; a newline would
// end the command, so it becomes a space.
std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "''";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "'";
}

void put(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "NaN";
    return;
  }
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), v);
  out.append(buffer, result.ptr);
}

std::string num(double v) {
  std::string s;
  put(s, v);
  return s;
}

std::string seriesName(const std::string& label, std::size_t i) {
  return label.empty() ? "series " + std::to_string(i + 1) : label;
}

bool usable(double v, bool log) { return std::isfinite(v) && (!log || v > 0.0); }

// Font size in points, so that small figures keep readable proportions.
int fontSize(const PlotOptions& o) {
  return std::clamp(std::min(o.width, o.height * 3 / 2) / 85, 8, 12);
}

void checkSize(const PlotOptions& o) {
  if (o.width < 160 || o.height < 120) {
    throw std::invalid_argument("plot: size " + std::to_string(o.width) + "x" +
                                std::to_string(o.height) + " is below 160x120");
  }
}

void checkSeries(const std::vector<Series>& series) {
  for (std::size_t i = 0; i < series.size(); ++i) {
    if (series[i].x.size() != series[i].y.size()) {
      throw std::invalid_argument("plot: series '" + seriesName(series[i].label, i) + "' has " +
                                  std::to_string(series[i].x.size()) + " x but " +
                                  std::to_string(series[i].y.size()) + " y values");
    }
  }
}

std::string end(std::optional<double> v, bool log) { return v && usable(*v, log) ? num(*v) : "*"; }

// One figure's gnuplot script: the common frame, datablocks and the plot clauses.
class Script {
 public:
  explicit Script(const PlotOptions& o) : font_(fontSize(o)), log_y_(o.log_y) {
    checkSize(o);
    text_ = "set terminal pngcairo size " + std::to_string(o.width) + "," +
            std::to_string(o.height) + " noenhanced font 'DejaVu Sans," + std::to_string(font_) +
            "'\n"
            "set encoding utf8\nset border 3 lc rgb '#404040'\n"
            "set grid back lt 1 lc rgb '#e4e4e4' lw 1\nset tics nomirror out\n"
            "set key outside right top vertical Left reverse noautotitle\nset samples 256\n";
    if (!o.title.empty())
      text_ += "set title " + quote(o.title) + " font '," + std::to_string(font_ + 2) + "'\n";
    if (!o.x_label.empty()) text_ += "set xlabel " + quote(o.x_label) + "\n";
    if (!o.y_label.empty()) text_ += "set ylabel " + quote(o.y_label) + "\n";
    if (o.log_y) text_ += "set logscale y\n";
  }

  int font() const { return font_; }

  // Fixed axis ends (unset = autoscaled to the data); a log axis ignores non-positive ends.
  void ranges(std::optional<double> x_min, std::optional<double> x_max, std::optional<double> y_min,
              std::optional<double> y_max) {
    x_[0] = x_min, x_[1] = x_max, y_[0] = y_min, y_[1] = y_max;
    for (const auto* r : {x_, y_}) {
      const bool log = r == y_ && log_y_;
      if (r[0] && r[1] && usable(*r[0], log) && usable(*r[1], log) && !(*r[1] > *r[0])) {
        throw std::invalid_argument("plot: empty fixed axis range [" + num(*r[0]) + ":" +
                                    num(*r[1]) + "]");
      }
    }
  }
  void dataFunction() { has_data_ = true; }  // a clause such as y = x that needs no datablock
  void set(const std::string& line) { text_ += line + "\n"; }

  // Adds `rows` as a datablock and returns its name.
  std::string data(const std::string& rows) {
    has_data_ = true;
    const std::string name = "$d" + std::to_string(blocks_++);
    text_ += name + " << EOD\n" + rows + "EOD\n";
    return name;
  }

  void plot(const std::string& clause) { clauses_.push_back(clause); }

  // The legend lists the titled clauses. Without any data gnuplot cannot autoscale, so the free
  // axis ends get defaults, and an undefined function draws the empty frame.
  std::string finish(bool legend) {
    std::optional<double> x[2] = {x_[0], x_[1]}, y[2] = {y_[0], y_[1]};
    if (!has_data_) {
      if (!x[0]) x[0] = x[1] ? *x[1] - 1.0 : 0.0;
      if (!x[1]) x[1] = *x[0] + 1.0;
      const bool log = log_y_;
      if (!y[0] || !usable(*y[0], log))
        y[0] = y[1] && usable(*y[1], log) ? (log ? *y[1] / 10 : *y[1] - 1) : (log ? 1.0 : 0.0);
      if (!y[1] || !usable(*y[1], log)) y[1] = log ? *y[0] * 10 : *y[0] + 1.0;
    }
    text_ += "set xrange [" + end(x[0], false) + ":" + end(x[1], false) + "]\n";
    text_ += "set yrange [" + end(y[0], log_y_) + ":" + end(y[1], log_y_) + "]\n";
    if (!legend) text_ += "unset key\n";
    if (clauses_.empty()) clauses_.push_back("NaN notitle");
    text_ += "plot ";
    for (std::size_t i = 0; i < clauses_.size(); ++i) text_ += (i ? ", \\\n  " : "") + clauses_[i];
    return text_ + "\nunset output\n";
  }

 private:
  std::string text_;
  std::vector<std::string> clauses_;
  int font_ = 10;
  bool log_y_ = false;
  bool has_data_ = false;
  int blocks_ = 0;
  std::optional<double> x_[2], y_[2];
};

// Runs gnuplot on `script` with the PNG going to `path`. The script comes through a pipe that
// gnuplot opens as the file /dev/stdin: a file is read in blocks, its stdin byte by byte
// (10x slower on big datablocks). Its stdout and stderr are collected for the error message.
void render(const std::string& path, const std::string& script_body) {
  const auto fail = [&path](const std::string& why) {
    std::error_code ec;
    if (fs::is_regular_file(path, ec)) fs::remove(path, ec);  // no half-written figure
    throw std::runtime_error("cannot write plot '" + path + "': " + why);
  };
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (ext != ".png")
    throw std::runtime_error("cannot write plot '" + path + "': not a .png file name");
  const fs::path file(path);
  if (file.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(file.parent_path(), ec);
    if (ec)
      throw std::runtime_error("cannot create folder for plot '" + path + "': " + ec.message());
  }
  const std::string script = "set output " + quote(path) + "\n" + script_body;

  int in[2], out[2];
  if (pipe2(in, O_CLOEXEC) != 0) fail(std::strerror(errno));
  if (pipe2(out, O_CLOEXEC) != 0) {
    const int e = errno;
    close(in[0]);
    close(in[1]);
    fail(std::strerror(e));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, in[0], STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, out[1], STDERR_FILENO);
  char program[] = "gnuplot", defaults[] = "--default-settings", input[] = "/dev/stdin";
  char* argv[] = {program, defaults, input, nullptr};  // no user init file
  pid_t pid = -1;
  const int spawned = posix_spawnp(&pid, program, &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  close(in[0]);
  close(out[1]);
  if (spawned != 0) {
    close(in[1]);
    close(out[0]);
    fail("cannot run gnuplot (" + std::string(std::strerror(spawned)) +
         "; it comes with the Debian package gnuplot-nox)");
  }
  // A gnuplot that stops reading early must give EPIPE here, not a SIGPIPE that ends the
  // caller: blocked in this thread while writing, a pending one taken back before unblocking.
  sigset_t sigpipe, old_mask;
  sigemptyset(&sigpipe);
  sigaddset(&sigpipe, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &sigpipe, &old_mask);
  fcntl(in[1], F_SETFL, fcntl(in[1], F_GETFL) | O_NONBLOCK);
  bool broken_pipe = false;

  std::string messages;
  std::size_t sent = 0;
  int to_child = in[1];
  for (;;) {
    pollfd fds[2] = {{out[0], POLLIN, 0}, {to_child, POLLOUT, 0}};
    if (poll(fds, to_child >= 0 ? 2 : 1, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (to_child >= 0 && fds[1].revents) {
      const ssize_t k = write(to_child, script.data() + sent, script.size() - sent);
      if (k > 0) sent += static_cast<std::size_t>(k);
      if (k < 0 && errno == EPIPE) broken_pipe = true;
      if (sent == script.size() || (k < 0 && errno != EAGAIN && errno != EINTR)) {
        close(to_child);  // end of file: gnuplot finishes and exits
        to_child = -1;
      }
    }
    if (fds[0].revents) {
      char buffer[4096];
      const ssize_t k = read(out[0], buffer, sizeof(buffer));
      if (k == 0 || (k < 0 && errno != EINTR && errno != EAGAIN)) break;
      if (k > 0 && messages.size() < 65536) messages.append(buffer, static_cast<std::size_t>(k));
    }
  }
  if (to_child >= 0) close(to_child);
  close(out[0]);
  if (broken_pipe) {
    const timespec now{0, 0};
    sigtimedwait(&sigpipe, nullptr, &now);
  }
  pthread_sigmask(SIG_SETMASK, &old_mask, nullptr);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }

  // Its complaint is at the end, the context it echoes before it.
  while (!messages.empty() && std::isspace(static_cast<unsigned char>(messages.back())))
    messages.pop_back();
  if (messages.size() > 1500) messages = "..." + messages.substr(messages.size() - 1500);
  if (WIFSIGNALED(status)) fail("gnuplot was killed by signal " + std::to_string(WTERMSIG(status)));
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    fail("gnuplot failed (exit " + std::to_string(WEXITSTATUS(status)) + "): " + messages);
  }
  std::error_code ec;
  if (fs::file_size(path, ec) == 0 || ec) fail("gnuplot wrote no image: " + messages);
}

// Two columns per row (a third from `extra` unless it is empty); a non-finite value, or a
// non-positive one on a log axis, ends the line: a blank row is a gap for gnuplot.
//
// A curve with more points than `columns` pixel columns can show keeps, per run of points in
// one column, the first, last, lowest and highest: the same picture, a fraction of the data,
// so a million-step log costs about as much as its width.
std::string rows(const std::vector<double>& xs, const std::vector<double>& ys, bool log_y,
                 const std::vector<double>& extra, std::size_t& points, int columns = 0) {
  const auto ok = [&](std::size_t i) { return std::isfinite(xs[i]) && usable(ys[i], log_y); };
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  std::size_t finite = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    if (ok(i)) lo = std::min(lo, xs[i]), hi = std::max(hi, xs[i]), ++finite;
  }
  const bool thin = columns > 0 && finite > 4 * static_cast<std::size_t>(columns) && hi > lo;
  const auto column = [&](std::size_t i) { return std::floor((xs[i] - lo) / (hi - lo) * columns); };

  std::string out;
  out.reserve((thin ? 4 * static_cast<std::size_t>(columns) : finite) * 24);
  points = 0;
  bool gap = true;
  const auto emit = [&](std::size_t i) {
    put(out, xs[i]);
    out += ' ';
    put(out, ys[i]);
    if (!extra.empty()) {
      out += ' ';
      put(out, extra[i]);
    }
    out += '\n';
    gap = false;
    ++points;
  };
  std::vector<std::size_t> run;  // the kept points of the current column, in order
  std::size_t first = 0, low = 0, high = 0, last = 0;
  bool open = false;
  const auto flush = [&]() {
    if (!open) return;
    run = {first, low, high, last};
    std::sort(run.begin(), run.end());
    run.erase(std::unique(run.begin(), run.end()), run.end());
    for (std::size_t i : run) emit(i);
    open = false;
  };
  for (std::size_t i = 0; i < xs.size(); ++i) {
    if (!ok(i)) {
      flush();
      if (!gap) out += '\n';
      gap = true;
      continue;
    }
    if (!thin) {
      emit(i);
      continue;
    }
    if (open && column(i) != column(first)) flush();
    if (!open) {
      first = low = high = i;
      open = true;
    }
    if (ys[i] < ys[low]) low = i;
    if (ys[i] > ys[high]) high = i;
    last = i;
  }
  flush();
  return out;
}

}  // namespace

std::vector<double> movingAverage(const std::vector<double>& values, int window) {
  if (window <= 1) return values;
  std::vector<std::size_t> valid;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (std::isfinite(values[i])) valid.push_back(i);
  }
  // Prefix sums over the finite values only, so a NaN neither poisons nor shrinks the average.
  std::vector<double> prefix(valid.size() + 1, 0.0);
  for (std::size_t k = 0; k < valid.size(); ++k) prefix[k + 1] = prefix[k] + values[valid[k]];
  std::vector<double> out(values.size(), kNaN);
  const std::ptrdiff_t before = (window - 1) / 2, after = window / 2;
  const std::ptrdiff_t count = static_cast<std::ptrdiff_t>(valid.size());
  for (std::ptrdiff_t k = 0; k < count; ++k) {
    const std::ptrdiff_t a = std::max<std::ptrdiff_t>(0, k - before);
    const std::ptrdiff_t b = std::min<std::ptrdiff_t>(count, k + after + 1);
    out[valid[k]] = (prefix[b] - prefix[a]) / static_cast<double>(b - a);
  }
  return out;
}

void saveLinePlot(const std::string& png_path, const std::vector<Series>& series,
                  const PlotOptions& options) {
  checkSeries(series);
  Script script(options);
  script.ranges(options.x_min, options.x_max, options.y_min, options.y_max);
  std::vector<std::string> faint, curves;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const Series& s = series[i];
    const std::string title = " title " + quote(seriesName(s.label, i));
    std::vector<double> masked(s.y.size());
    std::size_t finite = 0;
    for (std::size_t k = 0; k < s.y.size(); ++k) {
      masked[k] = std::isfinite(s.x[k]) && usable(s.y[k], options.log_y) ? s.y[k] : kNaN;
      finite += std::isfinite(masked[k]);
    }
    // Sparse curves (validation every few epochs) get markers and no smoothing, so each of
    // their few points shows.
    const bool sparse = finite <= 40, smooth = options.smooth > 1 && !sparse;
    // Averaged in value space, so a log axis shows the mean loss, not the geometric mean.
    const std::vector<double> averaged =
        smooth ? movingAverage(masked, options.smooth) : std::vector<double>{};
    std::size_t points = 0;
    const std::string block = rows(s.x, s.y, options.log_y, averaged, points, options.width);
    if (points == 0) {  // still in the legend
      curves.push_back("NaN with lines lw 2 lc " + colour(i) + title);
      continue;
    }
    const std::string name = script.data(block);
    if (smooth) {
      faint.push_back(name + " using 1:2 with lines lw 1 lc " + colour(i, 0.3) + " notitle");
      curves.push_back(name + " using 1:3 with lines lw 2 lc " + colour(i) + title);
    } else {
      curves.push_back(name + " using 1:2 with " + (sparse ? "linespoints pt 7 ps 0.8" : "lines") +
                       " lw " + (points > 4000 ? "1" : "2") + " lc " + colour(i) + title);
    }
    // A point between two gaps draws no line: it gets a marker.
    std::vector<double> lone_x, lone_y;
    for (std::size_t k = 0; k < masked.size() && !sparse; ++k) {
      const bool before = k > 0 && std::isfinite(masked[k - 1]),
                 after = k + 1 < masked.size() && std::isfinite(masked[k + 1]);
      if (std::isfinite(masked[k]) && !before && !after)
        lone_x.push_back(s.x[k]), lone_y.push_back(s.y[k]);
    }
    std::size_t lone = 0;
    const std::string lone_rows = rows(lone_x, lone_y, options.log_y, {}, lone);
    if (lone)
      curves.push_back(script.data(lone_rows) + " using 1:2 with points pt 7 ps 0.8 lc " +
                       colour(i) + " notitle");
  }
  // All faint raw curves first, so no series' noise hides another's average.
  for (const auto& c : faint) script.plot(c);
  for (const auto& c : curves) script.plot(c);
  render(png_path, script.finish(series.size() > 1));
}

void saveScatterPlot(const std::string& png_path, const std::vector<Series>& series,
                     const PlotOptions& options, bool diagonal) {
  checkSeries(series);
  Script script(options);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  std::size_t total = 0;
  std::vector<std::pair<std::string, std::size_t>> blocks;
  for (const Series& s : series) {
    std::size_t points = 0;
    blocks.emplace_back(rows(s.x, s.y, options.log_y, {}, points), points);
    total += points;
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      if (!std::isfinite(s.x[k]) || !usable(s.y[k], options.log_y)) continue;
      lo = std::min({lo, s.x[k], s.y[k]});
      hi = std::max({hi, s.x[k], s.y[k]});
    }
  }
  PlotOptions o = options;
  // Predicted against true: one range for both axes, so y = x is the 45° line.
  if (diagonal && !o.log_y && lo < hi && !o.x_min && !o.x_max && !o.y_min && !o.y_max) {
    const double pad = 0.03 * (hi - lo);
    o.x_min = o.y_min = lo - pad;
    o.x_max = o.y_max = hi + pad;
  }
  script.ranges(o.x_min, o.x_max, o.y_min, o.y_max);
  if (diagonal) {
    script.plot("x with lines lw 1 dt 2 lc rgb '#909090' notitle");
    if (total) script.dataFunction();
  }
  const std::string size = total > 5000 ? "0.3" : "0.6";
  for (std::size_t i = 0; i < series.size(); ++i) {
    const std::string title = " title " + quote(seriesName(series[i].label, i));
    const std::string source =
        blocks[i].second ? script.data(blocks[i].first) + " using 1:2" : "NaN";
    script.plot(source + " with points pt 7 ps " + size + " lc " + colour(i) + title);
  }
  render(png_path, script.finish(series.size() > 1));
}

void saveBarChart(const std::string& png_path, const std::vector<std::string>& labels,
                  const std::vector<std::vector<double>>& groups,
                  const std::vector<std::string>& group_names, const PlotOptions& options,
                  const std::vector<std::vector<double>>& errors) {
  if (groups.empty()) throw std::invalid_argument("bar chart: no groups");
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if (groups[g].size() != labels.size()) {
      throw std::invalid_argument("bar chart: group " + std::to_string(g) + " has " +
                                  std::to_string(groups[g].size()) + " values for " +
                                  std::to_string(labels.size()) + " labels");
    }
    if (!errors.empty() && (errors.size() != groups.size() || errors[g].size() != labels.size())) {
      throw std::invalid_argument("bar chart: error bars must have the shape of the groups (" +
                                  std::to_string(groups.size()) + " x " +
                                  std::to_string(labels.size()) + ")");
    }
  }
  if (!group_names.empty() && group_names.size() != groups.size()) {
    throw std::invalid_argument("bar chart: " + std::to_string(group_names.size()) +
                                " group names for " + std::to_string(groups.size()) + " groups");
  }
  Script script(options);
  const std::size_t n = labels.size(), G = groups.size();
  const double slots = static_cast<double>(std::max<std::size_t>(n, 1));

  // Linear bars grow from zero, so zero is always on the axis.
  PlotOptions o = options;
  if (!o.log_y) {
    double lo = 0.0, hi = 0.0;
    for (const auto& g : groups) {
      for (double v : g) {
        if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
      }
    }
    if (!o.y_min && lo == 0.0) o.y_min = 0.0;
    if (!o.y_max && hi == 0.0 && lo < 0.0) o.y_max = 0.0;
  }
  script.ranges(-0.5, slots - 0.5, o.y_min, o.y_max);
  script.set("set grid noxtics ytics");

  // Tick labels: a name per slot; rotated when the widest does not fit its slot, then cut in
  // the middle (object names differ at their ends) and thinned out where slots are too narrow.
  const double char_px = 0.62 * script.font() * 96.0 / 72.0;
  const double slot_px = (options.width - 12.0 * char_px) / slots;
  std::size_t widest = 0;
  for (const auto& l : labels) widest = std::max(widest, l.size());
  const bool vertical = widest * char_px > slot_px - 4.0;
  const std::size_t max_chars =
      vertical ? static_cast<std::size_t>(std::max(5.0, options.height / 3.0 / char_px)) : widest;
  const std::size_t stride =
      vertical ? static_cast<std::size_t>(std::ceil(1.6 * char_px / std::max(slot_px, 1e-3))) : 1;
  std::string tics = "set xtics scale 0 (";
  for (std::size_t i = 0; i < n; i += stride) {
    std::string shown = labels[i];
    if (shown.size() > max_chars) {
      const std::size_t keep = max_chars - 2, head = (keep + 1) / 2, tail = keep / 2;
      shown = shown.substr(0, head) + ".." + shown.substr(shown.size() - tail);
    }
    tics += (i ? ", " : "") + quote(shown) + " " + std::to_string(i);
  }
  script.set(n ? tics + ")" + (vertical ? " rotate by 90 right" : "") : "unset xtics");

  const double bar = 0.8 / static_cast<double>(G);
  script.set("set boxwidth " + num(bar) + " absolute");
  script.set("set style fill solid 0.9 noborder");
  // Values over the bars while there are few enough to read and they fit the bar; error bars
  // would run through them.
  bool spread = false;
  for (const auto& g : errors)
    spread = spread || std::any_of(g.begin(), g.end(), [](double e) { return std::isfinite(e); });
  const bool values = !spread && n * G <= 24 && 4.5 * char_px * 0.9 <= bar * slot_px;
  std::vector<std::string> spreads, texts;
  for (std::size_t g = 0; g < G; ++g) {
    const std::string title =
        " title " + quote(group_names.empty() ? "group " + std::to_string(g + 1) : group_names[g]);
    std::string block;
    std::size_t points = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double v = groups[g][i];
      if (!usable(v, o.log_y)) continue;
      const double e = errors.empty() ? kNaN : std::abs(errors[g][i]);
      put(block, static_cast<double>(i) - 0.4 + bar * (static_cast<double>(g) + 0.5));
      block += ' ';
      put(block, v);
      block += ' ';
      put(block, e);
      block += '\n';
      ++points;
    }
    const std::string fill = colour(G == 1 ? 0 : g);
    if (points == 0) {
      script.plot("NaN with boxes lc " + fill + title);
      continue;
    }
    const std::string name = script.data(block);
    script.plot(name + " using 1:2 with boxes lc " + fill + title);
    // Drawn as capped vectors: gnuplot's yerrorbars leave a hole where the point would be.
    if (spread) {
      spreads.push_back(name +
                        " using 1:($2-$3):(0):(2*$3) with vectors heads size screen 0.008,90 "
                        "lc rgb '#303030' lw 1.2 notitle");
    }
    if (values) {
      texts.push_back(name + " using 1:2:(sprintf('%.3g', $2)) with labels offset 0,0.7 font '," +
                      std::to_string(script.font() - 1) + "' notitle");
    }
  }
  for (const auto& c : spreads) script.plot(c);
  for (const auto& c : texts) script.plot(c);
  render(png_path, script.finish(G > 1));
}

void saveHistogram(const std::string& png_path, const std::vector<Series>& series_values_in_y,
                   int bins, const PlotOptions& options) {
  if (bins < 1) throw std::invalid_argument("histogram: bins must be at least 1");
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& s : series_values_in_y) {
    for (double v : s.y) {
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    }
  }
  if (!(lo <= hi)) lo = 0.0, hi = 1.0;
  if (options.x_min) lo = *options.x_min;
  if (options.x_max) hi = *options.x_max;
  if (!std::isfinite(lo) || !std::isfinite(hi) || hi < lo ||
      (hi == lo && options.x_min && options.x_max)) {
    throw std::invalid_argument("histogram: bad x range");
  }
  if (hi == lo) lo -= 0.5, hi += 0.5;
  PlotOptions o = options;
  if (o.y_label.empty()) o.y_label = "count";
  if (!o.log_y && !o.y_min) o.y_min = 0.0;
  Script script(o);
  script.ranges(lo, hi, o.y_min, o.y_max);
  const double width = (hi - lo) / bins;
  script.set("set boxwidth " + num(width) + " absolute");
  const bool single = series_values_in_y.size() == 1;
  for (std::size_t s = 0; s < series_values_in_y.size(); ++s) {
    std::vector<double> counts(static_cast<std::size_t>(bins), 0.0);
    for (double v : series_values_in_y[s].y) {
      if (!std::isfinite(v) || v < lo || v > hi) continue;
      counts[std::min(bins - 1, static_cast<int>((v - lo) / width))] += 1.0;  // max → last bin
    }
    std::vector<double> centres(counts.size());
    for (int b = 0; b < bins; ++b) centres[b] = lo + width * (b + 0.5);
    std::size_t points = 0;
    const std::string block =
        rows(centres, counts, o.log_y, {}, points);  // empty bins skipped on log
    const std::string title = " title " + quote(seriesName(series_values_in_y[s].label, s));
    // Overlaid distributions are see-through, so each stays visible behind the others.
    const std::string fill = single ? "fs solid 0.55 border lc " + colour(s)
                                    : "fs transparent solid 0.3 border lc " + colour(s);
    script.plot((points ? script.data(block) + " using 1:2" : std::string("NaN")) + " with boxes " +
                fill + " lw " + (single ? "1" : "2") + " lc " + colour(s) + title);
  }
  render(png_path, script.finish(series_values_in_y.size() > 1));
}

}  // namespace graspldm_ros::report

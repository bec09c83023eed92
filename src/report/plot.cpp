#include "graspldm_ros/report/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace graspldm_ros::report {

namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickScale = 0.42;
constexpr double kLabelScale = 0.5;
constexpr double kTitleScale = 0.65;
constexpr int kTickLength = 5;
constexpr int kShift = 4;  // sub-pixel bits for cv::line / cv::circle
constexpr double kSubPixel = 1 << kShift;

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kAxisColor(60, 60, 60);
const cv::Scalar kGridColor(228, 228, 228);
const cv::Scalar kTextColor(30, 30, 30);
const cv::Scalar kDiagonalColor(150, 150, 150);

// Tableau-10 (BGR): distinguishable hues that survive print and most colour blindness.
const cv::Scalar kPalette[] = {
    {180, 119, 31}, {14, 127, 255}, {44, 160, 44},  {40, 39, 214},   {189, 103, 148},
    {75, 86, 140},  {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23}};

cv::Scalar paletteColor(std::size_t i) { return kPalette[i % (sizeof(kPalette) / sizeof(kPalette[0]))]; }

// Mixes a colour with white: `alpha` = 1 keeps it, 0 gives white.
cv::Scalar fade(const cv::Scalar& c, double alpha) {
  return c * alpha + kWhite * (1.0 - alpha);
}

bool finite2(double a, double b) { return std::isfinite(a) && std::isfinite(b); }

// ---- text ------------------------------------------------------------------------------------

int textHeight(double scale) {
  int base = 0;
  return cv::getTextSize("0", kFont, scale, 1, &base).height;
}

int textWidth(const std::string& s, double scale, int thickness = 1) {
  int base = 0;
  return cv::getTextSize(s, kFont, scale, thickness, &base).width;
}

// `org` is the left end of the baseline, as for cv::putText.
void drawText(cv::Mat& img, const std::string& s, cv::Point org, double scale,
              const cv::Scalar& color = kTextColor, int thickness = 1) {
  cv::putText(img, s, org, kFont, scale, color, thickness, cv::LINE_AA);
}

void drawTextCentered(cv::Mat& img, const std::string& s, int cx, int baseline, double scale,
                      const cv::Scalar& color = kTextColor, int thickness = 1) {
  drawText(img, s, {cx - textWidth(s, scale, thickness) / 2, baseline}, scale, color, thickness);
}

// Text reading bottom to top. OpenCV cannot rotate text, so it is drawn on a white tile, the tile
// rotated, and laid over the image with min() (dark ink on white). The tile's horizontal centre
// goes to cx; its top to `y` (or its middle to `y` when `centre_y`).
void drawTextVertical(cv::Mat& img, const std::string& s, int cx, int y, bool centre_y,
                      double scale, const cv::Scalar& color = kTextColor) {
  if (s.empty()) return;
  int base = 0;
  const cv::Size size = cv::getTextSize(s, kFont, scale, 1, &base);
  cv::Mat tile(size.height + base + 4, size.width + 4, CV_8UC3, kWhite);
  cv::putText(tile, s, {2, size.height + 2}, kFont, scale, color, 1, cv::LINE_AA);
  cv::Mat rotated;
  cv::rotate(tile, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  const cv::Rect placed(cx - rotated.cols / 2, centre_y ? y - rotated.rows / 2 : y, rotated.cols,
                        rotated.rows);
  const cv::Rect dst = placed & cv::Rect(0, 0, img.cols, img.rows);
  if (dst.empty()) return;
  const cv::Rect src(dst.x - placed.x, dst.y - placed.y, dst.width, dst.height);
  cv::Mat target = img(dst);
  cv::min(target, rotated(src), target);
}

// ---- axes ------------------------------------------------------------------------------------

double niceStep(double span, int target) {
  const double raw = span / std::max(1, target);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / magnitude;
  const double nice = f <= 1.0 ? 1.0 : f <= 2.0 ? 2.0 : f <= 5.0 ? 5.0 : 10.0;
  return nice * magnitude;
}

std::vector<double> ticksWithStep(double lo, double hi, double step) {
  std::vector<double> ticks;
  if (!(step > 0.0) || !std::isfinite(lo) || !std::isfinite(hi)) return ticks;
  const double first = std::ceil(lo / step - 1e-9);
  const double last = std::floor(hi / step + 1e-9);
  if (last - first > 1000.0) return ticks;  // a degenerate step; no axis wants that many
  for (double k = first; k <= last; k += 1.0) {
    double v = k * step;
    if (std::abs(v) < step * 1e-9) v = 0.0;  // no "-0"
    ticks.push_back(v);
  }
  return ticks;
}

std::string formatTick(double v, double step, double magnitude) {
  char buffer[32];
  if (v == 0.0) return "0";
  if (magnitude >= 1e6 || step < 1e-4) {
    std::snprintf(buffer, sizeof(buffer), "%.4g", v);
  } else {
    const int decimals = std::clamp(static_cast<int>(std::ceil(-std::log10(step) - 1e-9)), 0, 10);
    std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, v);
  }
  return buffer;
}

std::string formatValue(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.3g", v);
  return buffer;
}

// Data extent in axis space (log10 already applied for log axes).
struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool valid() const { return lo <= hi; }
};

struct Axis {
  double lo = 0.0, hi = 1.0;  // in axis space
  bool log = false;
  std::vector<double> ticks;  // in axis space
  std::vector<std::string> labels;
  double toAxis(double v) const {
    if (!std::isfinite(v)) return kNaN;
    if (!log) return v;
    return v > 0.0 ? std::log10(v) : kNaN;  // log axis: non-positive values are skipped
  }
};

// An axis over `data` (axis space). Unfixed ends are rounded out to a tick when `round`.
Axis makeAxis(const Range& data, std::optional<double> fixed_min, std::optional<double> fixed_max,
              bool log, bool round, int target) {
  Axis axis;
  axis.log = log;
  double lo = data.valid() ? data.lo : 0.0;
  double hi = data.valid() ? data.hi : 1.0;
  const double fmin = fixed_min ? axis.toAxis(*fixed_min) : kNaN;
  const double fmax = fixed_max ? axis.toAxis(*fixed_max) : kNaN;
  const bool has_min = std::isfinite(fmin), has_max = std::isfinite(fmax);
  if (has_min) lo = fmin;
  if (has_max) hi = fmax;
  if (!(hi > lo)) {
    if (has_min && has_max) throw std::invalid_argument("plot: empty fixed axis range");
    const double pad = log ? 0.5 : (lo == 0.0 ? 1.0 : std::abs(lo) * 0.1);
    if (has_min) {
      hi = lo + pad;
    } else if (has_max) {
      lo = hi - pad;
    } else {
      lo -= pad;
      hi += pad;
    }
  }
  if (log && hi - lo >= 1.0) {
    // At least a decade: ticks at whole decades (every 1, 2, 5… decades).
    const double step = std::max(1.0, std::round(niceStep(hi - lo, target)));
    if (round && !has_min) lo = std::floor(lo / step) * step;
    if (round && !has_max) hi = std::ceil(hi / step) * step;
    axis.ticks = ticksWithStep(lo, hi, step);
    for (double t : axis.ticks) axis.labels.push_back(formatValue(std::pow(10.0, t)));
  } else if (log) {
    // Less than a decade: linear ticks in value space, placed on the log scale.
    if (round && !has_min) lo -= 0.05 * (hi - lo);
    if (round && !has_max) hi += 0.05 * (hi - lo);
    const double vlo = std::pow(10.0, lo), vhi = std::pow(10.0, hi);
    const double step = niceStep(vhi - vlo, target);
    for (double v : ticksWithStep(vlo, vhi, step)) {
      if (v <= 0.0) continue;
      axis.ticks.push_back(std::log10(v));
      axis.labels.push_back(formatTick(v, step, std::max(std::abs(vlo), std::abs(vhi))));
    }
  } else {
    const double step = niceStep(hi - lo, target);
    if (round && !has_min) lo = std::floor(lo / step + 1e-9) * step;
    if (round && !has_max) hi = std::ceil(hi / step - 1e-9) * step;
    axis.ticks = ticksWithStep(lo, hi, step);
    const double magnitude = std::max(std::abs(lo), std::abs(hi));
    for (double t : axis.ticks) axis.labels.push_back(formatTick(t, step, magnitude));
  }
  axis.lo = lo;
  axis.hi = hi;
  return axis;
}

int xTickTarget(const PlotOptions& o) { return std::clamp((o.width - 120) / 110, 2, 8); }
int yTickTarget(const PlotOptions& o) { return std::clamp((o.height - 100) / 70, 2, 8); }

// ---- frame -----------------------------------------------------------------------------------

struct Frame {
  cv::Mat img;
  cv::Rect plot;
  Axis x, y;
  int x_labels_height = 0;  // room under the plot for the x tick labels

  double px(double v) const { return plot.x + (v - x.lo) / (x.hi - x.lo) * plot.width; }
  double py(double v) const {
    return plot.y + plot.height - (v - y.lo) / (y.hi - y.lo) * plot.height;
  }
  bool inside(double u, double v) const {
    return u >= plot.x && u <= plot.x + plot.width && v >= plot.y && v <= plot.y + plot.height;
  }
};

void checkSize(const PlotOptions& o) {
  if (o.width < 160 || o.height < 120) {
    throw std::invalid_argument("plot: size " + std::to_string(o.width) + "x" +
                                std::to_string(o.height) + " is below 160x120");
  }
}

int leftMargin(const PlotOptions& o, const Axis& y) {
  int widest = 0;
  for (const auto& label : y.labels) widest = std::max(widest, textWidth(label, kTickScale));
  const int y_label = o.y_label.empty() ? 0 : textHeight(kLabelScale) + 14;
  return 10 + y_label + widest + kTickLength + 6;
}

int rightMargin(const Axis* x) {
  // Half of the last x tick label may stick out past the plot.
  int half = 0;
  if (x && !x->labels.empty()) half = textWidth(x->labels.back(), kTickScale) / 2;
  return std::max(18, half + 6);
}

int topMargin(const PlotOptions& o) {
  return o.title.empty() ? 14 : 14 + textHeight(kTitleScale) + 14;
}

// `x_labels_height`: room for the x tick labels (depends on the plot kind).
Frame makeFrame(const PlotOptions& o, Axis x, Axis y, int x_labels_height, bool numeric_x) {
  checkSize(o);
  Frame f;
  f.img = cv::Mat(o.height, o.width, CV_8UC3, kWhite);
  const int left = leftMargin(o, y);
  const int right = rightMargin(numeric_x ? &x : nullptr);
  const int top = topMargin(o);
  const int bottom = x_labels_height + (o.x_label.empty() ? 0 : textHeight(kLabelScale) + 14) + 10;
  f.plot = cv::Rect(left, top, o.width - left - right, o.height - top - bottom);
  if (f.plot.width < 30 || f.plot.height < 30) {
    throw std::invalid_argument("plot: " + std::to_string(o.width) + "x" +
                                std::to_string(o.height) + " leaves no room for the plot area");
  }
  f.x = std::move(x);
  f.y = std::move(y);
  f.x_labels_height = x_labels_height;
  return f;
}

int numericXLabelsHeight() { return kTickLength + 6 + textHeight(kTickScale) + 4; }

void drawAxes(Frame& f, const PlotOptions& o, bool numeric_x) {
  const cv::Rect& p = f.plot;
  const int bottom = p.y + p.height;
  const int tick_h = textHeight(kTickScale);
  for (std::size_t i = 0; i < f.y.ticks.size(); ++i) {
    const int v = static_cast<int>(std::lround(f.py(f.y.ticks[i])));
    if (v < p.y || v > bottom) continue;
    cv::line(f.img, {p.x, v}, {p.x + p.width, v}, kGridColor, 1);
    cv::line(f.img, {p.x - kTickLength, v}, {p.x, v}, kAxisColor, 1);
    const std::string& label = f.y.labels[i];
    drawText(f.img, label, {p.x - kTickLength - 4 - textWidth(label, kTickScale), v + tick_h / 2},
             kTickScale);
  }
  if (numeric_x) {
    for (std::size_t i = 0; i < f.x.ticks.size(); ++i) {
      const int u = static_cast<int>(std::lround(f.px(f.x.ticks[i])));
      if (u < p.x || u > p.x + p.width) continue;
      cv::line(f.img, {u, p.y}, {u, bottom}, kGridColor, 1);
      cv::line(f.img, {u, bottom}, {u, bottom + kTickLength}, kAxisColor, 1);
      drawTextCentered(f.img, f.x.labels[i], u, bottom + kTickLength + 5 + tick_h, kTickScale);
    }
  }
  cv::rectangle(f.img, p, kAxisColor, 1);
  if (!o.x_label.empty()) {
    drawTextCentered(f.img, o.x_label, p.x + p.width / 2,
                     bottom + f.x_labels_height + 6 + textHeight(kLabelScale), kLabelScale);
  }
  if (!o.y_label.empty()) {
    drawTextVertical(f.img, o.y_label, 10 + textHeight(kLabelScale) / 2 + 2, p.y + p.height / 2,
                     true, kLabelScale);
  }
  if (!o.title.empty()) {
    drawTextCentered(f.img, o.title, p.x + p.width / 2, 14 + textHeight(kTitleScale),
                     kTitleScale, kTextColor, 2);
  }
}

cv::Point subPixel(double u, double v) {
  return {static_cast<int>(std::lround(u * kSubPixel)), static_cast<int>(std::lround(v * kSubPixel))};
}

// Liang–Barsky: clips the segment to the rectangle in doubles, so far-off points (a fixed range
// that cuts the data) never overflow OpenCV's int coordinates.
bool clipSegment(double& x0, double& y0, double& x1, double& y1, const cv::Rect& r) {
  const double dx = x1 - x0, dy = y1 - y0;
  double t0 = 0.0, t1 = 1.0;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {x0 - r.x, r.x + r.width - x0, y0 - r.y, r.y + r.height - y0};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0.0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
    if (t0 > t1) return false;
  }
  const double ax = x0 + t0 * dx, ay = y0 + t0 * dy;
  x1 = x0 + t1 * dx;
  y1 = y0 + t1 * dy;
  x0 = ax;
  y0 = ay;
  return true;
}

// A polyline in axis space; non-finite points break it. Points closer than half a pixel to
// the last drawn one are dropped, so a million-step log costs about as much as its width.
void drawPath(Frame& f, const std::vector<double>& xs, const std::vector<double>& ys,
              const cv::Scalar& color, int thickness) {
  const std::size_t n = std::min(xs.size(), ys.size());
  bool have_last = false;
  double lu = 0.0, lv = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!finite2(xs[i], ys[i])) {
      have_last = false;
      continue;
    }
    const double u = f.px(xs[i]), v = f.py(ys[i]);
    const bool next_ok = i + 1 < n && finite2(xs[i + 1], ys[i + 1]);
    if (!have_last) {
      have_last = true;
      lu = u;
      lv = v;
      if (!next_ok && f.inside(u, v)) {  // an isolated point would otherwise be invisible
        cv::circle(f.img, subPixel(u, v), static_cast<int>(thickness * kSubPixel), color, cv::FILLED,
                   cv::LINE_AA, kShift);
      }
      continue;
    }
    if (next_ok && std::abs(u - lu) < 0.5 && std::abs(v - lv) < 0.5) continue;
    double x0 = lu, y0 = lv, x1 = u, y1 = v;
    if (clipSegment(x0, y0, x1, y1, f.plot)) {
      cv::line(f.img, subPixel(x0, y0), subPixel(x1, y1), color, thickness, cv::LINE_AA, kShift);
    }
    lu = u;
    lv = v;
  }
}

// ---- legend ----------------------------------------------------------------------------------

enum class Swatch { kLine, kMarker, kBox };

struct LegendEntry {
  std::string label;
  cv::Scalar color;
  Swatch swatch;
};

// Put in the plot corner with the least ink so it hides as little data as it can.
void drawLegend(Frame& f, const std::vector<LegendEntry>& entries) {
  if (entries.empty()) return;
  const int pad = 6, swatch_w = 22, row_h = textHeight(kTickScale) + 9;
  int widest = 0;
  for (const auto& e : entries) widest = std::max(widest, textWidth(e.label, kTickScale));
  const int w = std::min(pad + swatch_w + 6 + widest + pad, f.plot.width - 4);
  const int h = std::min(pad * 2 + static_cast<int>(entries.size()) * row_h, f.plot.height - 4);
  const cv::Rect& p = f.plot;
  const int m = 8;
  const cv::Point corners[4] = {{p.x + p.width - w - m, p.y + m},
                                {p.x + m, p.y + m},
                                {p.x + p.width - w - m, p.y + p.height - h - m},
                                {p.x + m, p.y + p.height - h - m}};
  cv::Rect best;
  int best_ink = -1;
  cv::Mat gray;
  cv::cvtColor(f.img, gray, cv::COLOR_BGR2GRAY);
  for (const cv::Point& c : corners) {
    const cv::Rect r = cv::Rect(c.x, c.y, w, h) & cv::Rect(0, 0, f.img.cols, f.img.rows);
    if (r.empty()) continue;
    cv::Mat ink;
    cv::compare(gray(r), 215, ink, cv::CMP_LT);  // grid lines (228) are not ink
    const int count = cv::countNonZero(ink);
    if (best_ink < 0 || count < best_ink) {
      best_ink = count;
      best = r;
    }
  }
  if (best_ink < 0) return;
  cv::rectangle(f.img, best, kWhite, cv::FILLED);
  cv::rectangle(f.img, best, cv::Scalar(190, 190, 190), 1);
  const int tick_h = textHeight(kTickScale);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const int cy = best.y + pad + static_cast<int>(i) * row_h + row_h / 2;
    if (cy + row_h / 2 > best.y + best.height) break;
    const int sx = best.x + pad;
    const auto& e = entries[i];
    switch (e.swatch) {
      case Swatch::kLine:
        cv::line(f.img, {sx, cy}, {sx + swatch_w, cy}, e.color, 2, cv::LINE_AA);
        break;
      case Swatch::kMarker:
        cv::circle(f.img, {sx + swatch_w / 2, cy}, 4, e.color, cv::FILLED, cv::LINE_AA);
        break;
      case Swatch::kBox:
        cv::rectangle(f.img, cv::Rect(sx + 3, cy - 5, swatch_w - 6, 10), e.color, cv::FILLED);
        break;
    }
    drawText(f.img, e.label, {sx + swatch_w + 6, cy + tick_h / 2}, kTickScale);
  }
}

// Cuts the middle out of a name ("ycb_obj..name_12"): object names differ at their ends.
std::string shortenMiddle(const std::string& text, int max_width) {
  for (std::size_t keep = text.size(); keep > 0; --keep) {
    const std::size_t head = (keep + 1) / 2, tail = keep / 2;
    const std::string cut = text.substr(0, head) + ".." + text.substr(text.size() - tail);
    if (textWidth(cut, kTickScale) <= max_width) return cut;
  }
  return "..";
}

std::string seriesName(const std::string& label, std::size_t i) {
  return label.empty() ? "series " + std::to_string(i + 1) : label;
}

// ---- output ----------------------------------------------------------------------------------

void writePng(const std::string& path, const cv::Mat& img) {
  const fs::path file(path);
  if (file.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(file.parent_path(), ec);
    if (ec) throw std::runtime_error("cannot create folder for plot '" + path + "': " + ec.message());
  }
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot write plot '" + path + "': " + e.what());
  }
  if (!ok) throw std::runtime_error("cannot write plot '" + path + "'");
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

std::vector<double> toAxis(const Axis& axis, const std::vector<double>& values) {
  std::vector<double> out(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) out[i] = axis.toAxis(values[i]);
  return out;
}

}  // namespace

std::vector<double> niceTicks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo)) return {};
  return ticksWithStep(lo, hi, niceStep(hi - lo, target));
}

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
  checkSize(options);
  Axis probe;
  probe.log = options.log_y;
  Range xr, yr;
  for (const auto& s : series) {
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      const double y = probe.toAxis(s.y[i]);
      if (!finite2(s.x[i], y)) continue;
      xr.add(s.x[i]);
      yr.add(y);
    }
  }
  Axis x = makeAxis(xr, options.x_min, options.x_max, false, true, xTickTarget(options));
  Axis y = makeAxis(yr, options.y_min, options.y_max, options.log_y, true, yTickTarget(options));
  Frame f = makeFrame(options, std::move(x), std::move(y), numericXLabelsHeight(), true);
  drawAxes(f, options, true);

  if (options.smooth > 1) {
    // All faint raw curves first, so no series' noise hides another's average.
    for (std::size_t i = 0; i < series.size(); ++i) {
      drawPath(f, series[i].x, toAxis(f.y, series[i].y), fade(paletteColor(i), 0.3), 1);
    }
  }
  std::vector<LegendEntry> legend;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const auto& s = series[i];
    const cv::Scalar color = paletteColor(i);
    const int thickness = s.x.size() > 4000 ? 1 : 2;
    if (options.smooth > 1) {
      // Averaged in value space, so a log axis shows the mean loss, not the geometric mean.
      std::vector<double> masked(s.y.size());
      for (std::size_t k = 0; k < s.y.size(); ++k) {
        masked[k] = finite2(s.x[k], f.y.toAxis(s.y[k])) ? s.y[k] : kNaN;
      }
      drawPath(f, s.x, toAxis(f.y, movingAverage(masked, options.smooth)), color, 2);
    } else {
      drawPath(f, s.x, toAxis(f.y, s.y), color, thickness);
    }
    legend.push_back({seriesName(s.label, i), color, Swatch::kLine});
  }
  if (series.size() > 1) drawLegend(f, legend);
  writePng(png_path, f.img);
}

void saveScatterPlot(const std::string& png_path, const std::vector<Series>& series,
                     const PlotOptions& options, bool diagonal) {
  checkSeries(series);
  checkSize(options);
  Axis probe;
  probe.log = options.log_y;
  Range xr, yr;
  std::size_t points = 0;
  for (const auto& s : series) {
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      const double y = probe.toAxis(s.y[i]);
      if (!finite2(s.x[i], y)) continue;
      xr.add(s.x[i]);
      yr.add(y);
      ++points;
    }
  }
  // Predicted against true: one range for both axes, so y = x is the 45° line.
  if (diagonal && !options.log_y && xr.valid()) {
    xr.add(yr.lo);
    xr.add(yr.hi);
    yr = xr;
  }
  const bool same_axes = diagonal && !options.log_y && !options.x_min && !options.x_max &&
                         !options.y_min && !options.y_max;
  const int target = same_axes ? std::min(xTickTarget(options), yTickTarget(options)) : 0;
  Axis x = makeAxis(xr, options.x_min, options.x_max, false, true,
                    same_axes ? target : xTickTarget(options));
  Axis y = same_axes ? x
                     : makeAxis(yr, options.y_min, options.y_max, options.log_y, true,
                                yTickTarget(options));
  Frame f = makeFrame(options, std::move(x), std::move(y), numericXLabelsHeight(), true);
  drawAxes(f, options, true);

  if (diagonal) {
    constexpr int kSamples = 256;  // sampled, so the line is right on a log y axis too
    std::vector<double> dx(kSamples), dy(kSamples);
    for (int k = 0; k < kSamples; ++k) {
      dx[k] = f.x.lo + (f.x.hi - f.x.lo) * k / (kSamples - 1);
      dy[k] = f.y.toAxis(dx[k]);
    }
    drawPath(f, dx, dy, kDiagonalColor, 1);
  }
  const double radius = points > 5000 ? 1.5 : 3.0;
  cv::Mat area = f.img(f.plot);  // drawing into the plot area clips markers at its border
  std::vector<LegendEntry> legend;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const auto& s = series[i];
    const cv::Scalar color = paletteColor(i);
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      const double y = f.y.toAxis(s.y[k]);
      if (!finite2(s.x[k], y)) continue;
      const double u = f.px(s.x[k]), v = f.py(y);
      if (!f.inside(u, v)) continue;
      cv::circle(area, subPixel(u - f.plot.x, v - f.plot.y), static_cast<int>(radius * kSubPixel),
                 color, cv::FILLED, cv::LINE_AA, kShift);
    }
    legend.push_back({seriesName(s.label, i), color, Swatch::kMarker});
  }
  if (series.size() > 1) drawLegend(f, legend);
  writePng(png_path, f.img);
}

void saveBarChart(const std::string& png_path, const std::vector<std::string>& labels,
                  const std::vector<std::vector<double>>& groups,
                  const std::vector<std::string>& group_names, const PlotOptions& options) {
  checkSize(options);
  if (groups.empty()) throw std::invalid_argument("bar chart: no groups");
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if (groups[g].size() != labels.size()) {
      throw std::invalid_argument("bar chart: group " + std::to_string(g) + " has " +
                                  std::to_string(groups[g].size()) + " values for " +
                                  std::to_string(labels.size()) + " labels");
    }
  }
  if (!group_names.empty() && group_names.size() != groups.size()) {
    throw std::invalid_argument("bar chart: " + std::to_string(group_names.size()) +
                                " group names for " + std::to_string(groups.size()) + " groups");
  }
  const std::size_t n = labels.size(), G = groups.size();
  Axis probe;
  probe.log = options.log_y;
  Range yr;
  if (!options.log_y) yr.add(0.0);  // bars grow from zero
  for (const auto& g : groups) {
    for (double v : g) yr.add(probe.toAxis(v));
  }
  Axis y = makeAxis(yr, options.y_min, options.y_max, options.log_y, true, yTickTarget(options));
  Axis x;
  x.lo = 0.0;
  x.hi = static_cast<double>(std::max<std::size_t>(n, 1));

  // Label layout needs the slot width, which needs the plot width (left margin from y labels).
  const double plot_w = options.width - leftMargin(options, y) - rightMargin(nullptr);
  const double slot = plot_w / std::max<std::size_t>(n, 1);
  const int tick_h = textHeight(kTickScale);
  int widest = 0;
  for (const auto& l : labels) widest = std::max(widest, textWidth(l, kTickScale));
  const bool vertical = widest > slot - 4;
  std::vector<std::string> shown = labels;
  int labels_h = tick_h + 10;
  std::size_t stride = 1;
  if (vertical) {
    // Long names are cut to a third of the height, so the bars keep most of the image.
    const int max_len = std::max(30, std::min(options.height / 3, 160));
    int longest = 0;
    for (auto& l : shown) {
      if (textWidth(l, kTickScale) > max_len) l = shortenMiddle(l, max_len);
      longest = std::max(longest, textWidth(l, kTickScale));
    }
    labels_h = longest + 10;
    stride = static_cast<std::size_t>(std::ceil((tick_h + 6) / std::max(slot, 1e-3)));
  }
  Frame f = makeFrame(options, std::move(x), std::move(y), labels_h, false);
  drawAxes(f, options, false);

  const cv::Rect& p = f.plot;
  const double slot_px = static_cast<double>(p.width) / std::max<std::size_t>(n, 1);
  const double bar_w = slot_px * 0.8 / static_cast<double>(G);
  const double base = options.log_y ? f.y.lo : std::clamp(0.0, f.y.lo, f.y.hi);
  const double base_v = f.py(base);
  const bool value_labels = n * G <= 24;
  cv::Mat area = f.img(p);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t g = 0; g < G; ++g) {
      const double v = f.y.toAxis(groups[g][i]);
      if (!std::isfinite(v)) continue;
      const double u0 = p.x + slot_px * (i + 0.1) + bar_w * g;
      const double top = std::clamp(f.py(v), static_cast<double>(p.y), static_cast<double>(p.y + p.height));
      const cv::Scalar color = paletteColor(G == 1 ? 0 : g);
      const cv::Rect bar(cv::Point(static_cast<int>(std::lround(u0)) - p.x,
                                   static_cast<int>(std::lround(std::min(top, base_v))) - p.y),
                         cv::Point(static_cast<int>(std::lround(u0 + bar_w)) - p.x,
                                   static_cast<int>(std::lround(std::max(top, base_v))) - p.y));
      cv::rectangle(area, bar & cv::Rect(0, 0, area.cols, area.rows), color, cv::FILLED);
      if (value_labels) {
        const std::string text = formatValue(groups[g][i]);
        if (textWidth(text, kTickScale * 0.9) <= bar_w + slot_px * 0.1) {
          const int cx = static_cast<int>(std::lround(u0 + bar_w / 2));
          const bool above = top <= base_v;
          const int baseline = above ? static_cast<int>(top) - 4 : static_cast<int>(top) + tick_h + 4;
          if (baseline - tick_h >= p.y && baseline <= p.y + p.height) {
            drawTextCentered(f.img, text, cx, baseline, kTickScale * 0.9);
          }
        }
      }
    }
  }
  const int bottom = p.y + p.height;
  for (std::size_t i = 0; i < n; i += stride) {
    const int cx = static_cast<int>(std::lround(p.x + slot_px * (i + 0.5)));
    if (vertical) {
      // Read bottom to top, the end of each name at the axis.
      const int w = textWidth(shown[i], kTickScale);
      drawTextVertical(f.img, shown[i], cx, bottom + 5 + (labels_h - 10 - w), false, kTickScale);
    } else {
      drawTextCentered(f.img, shown[i], cx, bottom + 6 + tick_h, kTickScale);
    }
  }
  if (G > 1) {
    std::vector<LegendEntry> legend;
    for (std::size_t g = 0; g < G; ++g) {
      legend.push_back({group_names.empty() ? "group " + std::to_string(g + 1) : group_names[g],
                        paletteColor(g), Swatch::kBox});
    }
    drawLegend(f, legend);
  }
  writePng(png_path, f.img);
}

void saveHistogram(const std::string& png_path, const std::vector<Series>& series_values_in_y,
                   int bins, const PlotOptions& options) {
  checkSize(options);
  if (bins < 1) throw std::invalid_argument("histogram: bins must be at least 1");
  Range data;
  for (const auto& s : series_values_in_y) {
    for (double v : s.y) data.add(v);
  }
  double lo = options.x_min ? *options.x_min : (data.valid() ? data.lo : 0.0);
  double hi = options.x_max ? *options.x_max : (data.valid() ? data.hi : 1.0);
  if (!std::isfinite(lo) || !std::isfinite(hi) || hi < lo ||
      (hi == lo && options.x_min && options.x_max)) {
    throw std::invalid_argument("histogram: bad x range");
  }
  if (hi == lo) {
    lo -= 0.5;
    hi += 0.5;
  }
  const double width = (hi - lo) / bins;
  std::vector<std::vector<double>> counts(series_values_in_y.size(), std::vector<double>(bins, 0.0));
  for (std::size_t s = 0; s < series_values_in_y.size(); ++s) {
    for (double v : series_values_in_y[s].y) {
      if (!std::isfinite(v) || v < lo || v > hi) continue;
      const int b = std::min(bins - 1, static_cast<int>((v - lo) / width));  // max → last bin
      counts[s][b] += 1.0;
    }
  }
  Axis x = makeAxis(Range{lo, hi}, lo, hi, false, false, xTickTarget(options));
  Axis probe;
  probe.log = options.log_y;
  Range yr;
  if (!options.log_y) yr.add(0.0);
  for (const auto& c : counts) {
    for (double v : c) yr.add(probe.toAxis(v));
  }
  PlotOptions o = options;
  if (o.y_label.empty()) o.y_label = "count";
  Axis y = makeAxis(yr, o.y_min, o.y_max, o.log_y, true, yTickTarget(o));
  Frame f = makeFrame(o, std::move(x), std::move(y), numericXLabelsHeight(), true);
  drawAxes(f, o, true);

  const double base = o.log_y ? f.y.lo : std::clamp(0.0, f.y.lo, f.y.hi);
  const bool single = series_values_in_y.size() == 1;
  cv::Mat area = f.img(f.plot);
  std::vector<LegendEntry> legend;
  for (std::size_t s = 0; s < counts.size(); ++s) {
    const cv::Scalar color = paletteColor(s);
    // Outline as a step path: (edge, count) corners; empty bins drop to the base line.
    std::vector<double> px, py;
    px.push_back(lo);
    py.push_back(base);
    for (int b = 0; b < bins; ++b) {
      const double c = f.y.toAxis(counts[s][b]);
      const double h = std::isfinite(c) ? c : base;
      const double e0 = lo + width * b, e1 = lo + width * (b + 1);
      px.insert(px.end(), {e0, e1});
      py.insert(py.end(), {h, h});
      if (single && std::isfinite(c)) {
        const double u0 = f.px(e0) - f.plot.x, u1 = f.px(e1) - f.plot.x;
        const double v0 = f.py(c) - f.plot.y, v1 = f.py(base) - f.plot.y;
        const cv::Rect bin(cv::Point(static_cast<int>(std::lround(u0)),
                                     static_cast<int>(std::lround(std::max(0.0, std::min(v0, v1))))),
                           cv::Point(static_cast<int>(std::lround(u1)),
                                     static_cast<int>(std::lround(std::min<double>(area.rows, std::max(v0, v1))))));
        cv::rectangle(area, bin & cv::Rect(0, 0, area.cols, area.rows), fade(color, 0.55), cv::FILLED);
      }
    }
    px.push_back(hi);
    py.push_back(base);
    drawPath(f, px, py, color, single ? 1 : 2);
    legend.push_back({seriesName(series_values_in_y[s].label, s), color, Swatch::kBox});
  }
  if (counts.size() > 1) drawLegend(f, legend);
  writePng(png_path, f.img);
}

}  // namespace graspldm_ros::report

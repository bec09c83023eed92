#include "graspldm_ros/planar/grasp_map_figure.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "graspldm_ros/planar/grasp_maps.h"

namespace graspldm_ros::planar {

namespace {

constexpr int kMargin = 8;
constexpr int kLabel = 22;  // label strip above each panel
constexpr int kBar = 14;    // colour bar height
const cv::Scalar kWhite(255, 255, 255), kBlack(0, 0, 0);

void putLabel(cv::Mat& img, const std::string& text, cv::Point origin, double scale = 0.45) {
  cv::putText(img, text, origin, cv::FONT_HERSHEY_SIMPLEX, scale, kBlack, 1, cv::LINE_AA);
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

cv::Mat qualityPanel(const cv::Mat& q) {
  cv::Mat u8, bgr;
  q.convertTo(u8, CV_8U, 255.0);
  cv::applyColorMap(u8, bgr, cv::COLORMAP_VIRIDIS);
  return bgr;
}

int titleHeight(const GraspMapFigureOptions& options) { return options.title.empty() ? 0 : 26; }

}  // namespace

cv::Rect graspMapFigurePanel(const GraspMapFigureOptions& options, cv::Size image, int bin,
                             int column) {
  const int cell_w = image.width + kMargin, cell_h = image.height + kLabel + kMargin;
  return {kMargin + column * cell_w, titleHeight(options) + kMargin + bin * cell_h + kLabel,
          image.width, image.height};
}

cv::Mat depthPanel(const cv::Mat& depth, const std::vector<PlanarGrasp>& grasps) {
  if (depth.empty() || depth.type() != CV_32FC1)
    throw std::invalid_argument("grasp-map figure: the depth must be a non-empty CV_32FC1 image");
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int r = 0; r < depth.rows; ++r) {
    for (int c = 0; c < depth.cols; ++c) {
      const float d = depth.at<float>(r, c);
      if (!std::isfinite(d)) continue;
      lo = std::min(lo, static_cast<double>(d));
      hi = std::max(hi, static_cast<double>(d));
    }
  }
  cv::Mat grey(depth.size(), CV_8UC1, cv::Scalar(0));
  if (lo <= hi) {
    const double span = std::max(hi - lo, 1e-9);
    for (int r = 0; r < depth.rows; ++r) {
      for (int c = 0; c < depth.cols; ++c) {
        const float d = depth.at<float>(r, c);
        // Near is bright; a flat image is mid-grey.
        if (std::isfinite(d))
          grey.at<unsigned char>(r, c) =
              hi > lo ? cv::saturate_cast<unsigned char>(40.0 + 215.0 * (hi - d) / span) : 128;
      }
    }
  }
  cv::Mat bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  const int shift = 4;  // sub-pixel corners
  auto fixed = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround(p.x() * (1 << shift))),
                     static_cast<int>(std::lround(p.y() * (1 << shift))));
  };
  for (const PlanarGrasp& g : grasps) {
    if (!(g.width > 0.0 && g.jaw > 0.0)) continue;
    const auto c = corners(g);  // c0 → c1 runs along the closing axis
    cv::line(bgr, fixed(c[0]), fixed(c[1]), cv::Scalar(0, 200, 0), 1, cv::LINE_AA, shift);
    cv::line(bgr, fixed(c[2]), fixed(c[3]), cv::Scalar(0, 200, 0), 1, cv::LINE_AA, shift);
    cv::line(bgr, fixed(c[1]), fixed(c[2]), cv::Scalar(0, 0, 230), 2, cv::LINE_AA, shift);
    cv::line(bgr, fixed(c[3]), fixed(c[0]), cv::Scalar(0, 0, 230), 2, cv::LINE_AA, shift);
  }
  return bgr;
}

cv::Mat graspMapFigure(const cv::Mat& depth, const std::vector<PlanarGrasp>& grasps,
                       const GraspMapFigureOptions& options) {
  if (depth.empty() || depth.type() != CV_32FC1)
    throw std::invalid_argument("grasp-map figure: the depth must be a non-empty CV_32FC1 image");
  if (options.bins < 1 || !(options.sigma_soft > 0.0) || !(options.sigma_strong > 0.0))
    throw std::invalid_argument("grasp-map figure: need bins >= 1 and sigmas > 0");
  const int n = options.bins, h = depth.rows, w = depth.cols;

  GraspMapConfig config;
  config.bins = n;
  config.map = QualityMap::kBinary;
  const GraspMaps binary = computeGraspMaps(h, w, grasps, config);
  config.map = QualityMap::kSoft;
  config.sigma = options.sigma_soft;
  const GraspMaps soft = computeGraspMaps(h, w, grasps, config);
  config.map = QualityMap::kStrong;
  config.sigma = options.sigma_strong;
  const GraspMaps strong = computeGraspMaps(h, w, grasps, config);

  const int title_h = titleHeight(options);
  const int cell_w = w + kMargin, cell_h = h + kLabel + kMargin;
  const int fig_w = kMargin + 4 * cell_w;
  const int fig_h = title_h + kMargin + n * cell_h + kBar + 2 * kLabel;
  cv::Mat fig(fig_h, fig_w, CV_8UC3, kWhite);
  if (!options.title.empty()) putLabel(fig, options.title, {kMargin, 18}, 0.55);

  for (int b = 0; b < n; ++b) {
    std::vector<PlanarGrasp> in_bin;
    for (const PlanarGrasp& g : grasps) {
      if (angleBin(g.angle, n) == b) in_bin.push_back(g);
    }
    const int y0 = title_h + kMargin + b * cell_h;
    const cv::Mat panels[4] = {depthPanel(depth, in_bin),
                               qualityPanel(binary.channel(GraspMaps::kQuality, b)),
                               qualityPanel(soft.channel(GraspMaps::kQuality, b)),
                               qualityPanel(strong.channel(GraspMaps::kQuality, b))};
    std::string depth_label = "depth, " + std::to_string(in_bin.size()) +
                              (in_bin.size() == 1 ? " rectangle" : " rectangles");
    if (n > 1) {
      depth_label += ", bin " + std::to_string(b) + ": " + number(180.0 * b / n) + "-" +
                     number(180.0 * (b + 1) / n) + " deg";
    }
    const std::string labels[4] = {depth_label, "binary Q",
                                   "soft Q, sigma " + number(options.sigma_soft),
                                   "strong Q, sigma " + number(options.sigma_strong)};
    for (int k = 0; k < 4; ++k) {
      const cv::Rect panel = graspMapFigurePanel(options, depth.size(), b, k);
      putLabel(fig, labels[k], {panel.x, y0 + kLabel - 7});
      panels[k].copyTo(fig(panel));
    }
  }
  // Colour bar of the quality panels, Q from 0 to 1.
  const int bar_x = kMargin + cell_w, bar_w = 3 * cell_w - kMargin;
  const int bar_y = title_h + kMargin + n * cell_h + 4;
  cv::Mat ramp(1, bar_w, CV_8UC1);
  for (int i = 0; i < bar_w; ++i)
    ramp.at<unsigned char>(0, i) =
        cv::saturate_cast<unsigned char>(255.0 * i / std::max(1, bar_w - 1));
  cv::Mat bar;
  cv::applyColorMap(ramp, bar, cv::COLORMAP_VIRIDIS);
  cv::resize(bar, bar, cv::Size(bar_w, kBar), 0, 0, cv::INTER_NEAREST);
  bar.copyTo(fig(cv::Rect(bar_x, bar_y, bar_w, kBar)));
  putLabel(fig, "Q = 0", {bar_x, bar_y + kBar + 16});
  putLabel(fig, "1", {bar_x + bar_w - 10, bar_y + kBar + 16});
  putLabel(fig, "0.5", {bar_x + bar_w / 2 - 12, bar_y + kBar + 16});
  return fig;
}

}  // namespace graspldm_ros::planar

#include "graspldm_ros/planar/grasp_maps.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "graspldm_ros/core/yaml_util.h"

namespace graspldm_ros::planar {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kThird = 1.0 / 3.0;
constexpr double kSoftFloor = 0.9;

using YamlMap = core::yaml::Map<GraspMapConfigError>;

GraspMapConfig fromMap(YamlMap root) {
  GraspMapConfig c;
  std::string map;
  if (root.read("map", map)) {
    try {
      c.map = qualityMapFromName(map);
    } catch (const GraspMapConfigError& e) {
      root.fail("map", "must be binary, soft or strong, got '" + map + "'");
    }
  }
  double sigma = 0.0;
  if (root.read("sigma", sigma)) c.sigma = sigma;
  root.read("bins", c.bins);
  root.read("max_width_px", c.max_width_px);
  root.finish();
  try {
    c.validate();
  } catch (const GraspMapConfigError& e) {
    core::yaml::raise<GraspMapConfigError>(root.source(), 0, e.what());
  }
  return c;
}

}  // namespace

QualityMap qualityMapFromName(const std::string& name) {
  if (name == "binary") return QualityMap::kBinary;
  if (name == "soft") return QualityMap::kSoft;
  if (name == "strong") return QualityMap::kStrong;
  throw GraspMapConfigError("quality map must be binary, soft or strong, got '" + name + "'");
}

std::string qualityMapName(QualityMap map) {
  switch (map) {
    case QualityMap::kBinary:
      return "binary";
    case QualityMap::kSoft:
      return "soft";
    case QualityMap::kStrong:
      return "strong";
  }
  return "binary";
}

double GraspMapConfig::defaultSigma(QualityMap map) {
  switch (map) {
    case QualityMap::kSoft:
      return 2.0;
    case QualityMap::kStrong:
      return 0.5;
    case QualityMap::kBinary:
      break;
  }
  return 1.0;
}

void GraspMapConfig::validate() const {
  if (sigma && !(*sigma > 0.0 && std::isfinite(*sigma)))
    throw GraspMapConfigError("grasp maps: sigma must be a finite number > 0, got " +
                              std::to_string(*sigma));
  if (bins < 1 || bins > 180)
    throw GraspMapConfigError("grasp maps: bins must be in [1, 180], got " + std::to_string(bins));
  if (!(max_width_px > 0.0 && std::isfinite(max_width_px)))
    throw GraspMapConfigError("grasp maps: max_width_px must be a finite number > 0, got " +
                              std::to_string(max_width_px));
}

GraspMapConfig GraspMapConfig::fromYaml(const std::string& path) {
  return fromMap(YamlMap::loadFile(path, "grasp-map config"));
}

GraspMapConfig GraspMapConfig::fromYamlString(const std::string& yaml) {
  return fromMap(YamlMap::loadString(yaml, "grasp-map config"));
}

int angleBin(double angle, int bins) {
  double a = std::fmod(angle, kPi);
  if (a < 0.0) a += kPi;
  if (a >= kPi) a = 0.0;  // fmod's rounding at the wrap
  const int bin = static_cast<int>(std::floor(bins * a / kPi));
  return std::clamp(bin, 0, bins - 1);
}

GraspMaps::GraspMaps(int rows, int cols, int bins) : rows_(rows), cols_(cols), bins_(bins) {
  if (rows < 0 || cols < 0 || bins < 1)
    throw std::invalid_argument("grasp maps: need rows, cols >= 0 and bins >= 1");
  data_.assign(static_cast<std::size_t>(4) * bins * rows * cols, 0.0f);
  // The background angle is 0: cos 2θ = 1.
  for (int b = 0; b < bins; ++b) channel(kCos, b).setTo(1.0f);
}

cv::Mat GraspMaps::channel(Quantity quantity, int bin) {
  if (bin < 0 || bin >= bins_) throw std::out_of_range("grasp maps: bin out of range");
  return cv::Mat(rows_, cols_, CV_32F, data_.data() + index(quantity, bin, 0, 0));
}

cv::Mat GraspMaps::channel(Quantity quantity, int bin) const {
  return const_cast<GraspMaps*>(this)->channel(quantity, bin);
}

bool inSupport(QualityMap map, double xn, double yn) {
  if (!(std::abs(yn) <= 1.0)) return false;
  return std::abs(xn) <= (map == QualityMap::kSoft ? 1.0 : kThird);
}

double rectangleQuality(QualityMap map, double sigma, double xn, double yn) {
  if (!inSupport(map, xn, yn)) return 0.0;
  if (map == QualityMap::kBinary) return 1.0;
  const double g = std::exp(-(xn * xn + yn * yn) / sigma);
  if (map == QualityMap::kSoft && std::abs(xn) <= kThird) return std::max(g, kSoftFloor);
  return g;
}

GraspMaps computeGraspMaps(int rows, int cols, const std::vector<PlanarGrasp>& grasps,
                           const GraspMapConfig& config) {
  config.validate();
  const int bins = config.bins;
  const double sigma = config.effectiveSigma();
  GraspMaps maps(rows, cols, bins);
  // Width of the rectangle that wrote cos / sin / W, per bin and pixel.
  std::vector<double> writer(static_cast<std::size_t>(bins) * rows * cols,
                             std::numeric_limits<double>::infinity());
  for (const PlanarGrasp& g : grasps) {
    if (!(std::isfinite(g.x) && std::isfinite(g.y) && std::isfinite(g.angle) &&
          std::isfinite(g.width) && std::isfinite(g.jaw) && g.width > 0.0 && g.jaw > 0.0))
      continue;
    const int bin = angleBin(g.angle, bins);
    const double c = std::cos(g.angle), s = std::sin(g.angle);
    const double hw = g.width / 2.0, hj = g.jaw / 2.0;
    const float cos2 = static_cast<float>(std::cos(2.0 * g.angle));
    const float sin2 = static_cast<float>(std::sin(2.0 * g.angle));
    const float w = static_cast<float>(std::clamp(g.width / config.max_width_px, 0.0, 1.0));
    // The rectangle's bounding box, clipped to the image.
    const double ex = std::abs(c) * hw + std::abs(s) * hj, ey = std::abs(s) * hw + std::abs(c) * hj;
    const int col0 = std::max(0, static_cast<int>(std::floor(g.x - ex)));
    const int col1 = std::min(cols - 1, static_cast<int>(std::ceil(g.x + ex)));
    const int row0 = std::max(0, static_cast<int>(std::floor(g.y - ey)));
    const int row1 = std::min(rows - 1, static_cast<int>(std::ceil(g.y + ey)));
    for (int row = row0; row <= row1; ++row) {
      for (int col = col0; col <= col1; ++col) {
        const double dx = col - g.x, dy = row - g.y;
        const double xn = (dx * c + dy * s) / hw, yn = (-dx * s + dy * c) / hj;
        if (!inSupport(config.map, xn, yn)) continue;
        float& q = maps.at(GraspMaps::kQuality, bin, row, col);
        q = std::max(q, static_cast<float>(rectangleQuality(config.map, sigma, xn, yn)));
        double& by = writer[(static_cast<std::size_t>(bin) * rows + row) * cols + col];
        if (g.width < by) {
          by = g.width;
          maps.at(GraspMaps::kCos, bin, row, col) = cos2;
          maps.at(GraspMaps::kSin, bin, row, col) = sin2;
          maps.at(GraspMaps::kWidth, bin, row, col) = w;
        }
      }
    }
  }
  return maps;
}

}  // namespace graspldm_ros::planar

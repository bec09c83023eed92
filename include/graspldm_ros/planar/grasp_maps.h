// Ground-truth grasp maps of an image from its annotated rectangles (docs/planar.md
// "Ground-truth maps"): per angle bin the quality Q, cos 2θ, sin 2θ and the normalised opening W,
// as the planar networks (GG-CNN2, GR-ConvNet, UNet) are trained on. Three quality maps:
//  * binary: 1 on the centre third of the rectangle along the closing axis (|x̂| ≤ 1/3), 0 off it;
//  * soft:   exp(−(x̂² + ŷ²)/σ) over the whole rectangle, at least 0.9 on the centre third;
//  * strong: exp(−(x̂² + ŷ²)/σ) on the centre third only;
// with x̂ = u / (width/2), ŷ = v / (jaw/2) the pixel centre's coordinates in the rectangle's frame
// (u along the closing axis), so the rectangle is [−1, 1]².
// ROS-free.
#ifndef GRASPLDM_ROS_PLANAR_GRASP_MAPS_H
#define GRASPLDM_ROS_PLANAR_GRASP_MAPS_H

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "graspldm_ros/planar/planar_grasp.h"

namespace graspldm_ros::planar {

/// A grasp-map config that cannot be used; the message names the field (and the file).
class GraspMapConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class QualityMap { kBinary, kSoft, kStrong };

/// "binary" | "soft" | "strong"; throws GraspMapConfigError for another name.
QualityMap qualityMapFromName(const std::string& name);
std::string qualityMapName(QualityMap map);

struct GraspMapConfig {
  QualityMap map = QualityMap::kBinary;
  /// Divides the squared normalised distance of the Gaussian (soft, strong); unset: the map's
  /// default (defaultSigma). Ignored by binary.
  std::optional<double> sigma;
  /// Angle bins N (1 or 3 in the study): θ' = θ mod π in [0, π), bin = ⌊N θ' / π⌋.
  int bins = 1;
  /// Opening that maps to W = 1, pixels (W = width / max_width_px clamped to [0, 1]).
  double max_width_px = 150.0;

  /// 2 for soft, 0.5 for strong (the study's defaults), 1 for binary (unused).
  static double defaultSigma(QualityMap map);
  double effectiveSigma() const { return sigma ? *sigma : defaultSigma(map); }

  /// Throws GraspMapConfigError naming the bad field.
  void validate() const;

  /// Keys map (binary|soft|strong), sigma, bins, max_width_px, all optional; unknown keys and
  /// bad values throw GraspMapConfigError naming the file and line. Validated.
  static GraspMapConfig fromYaml(const std::string& path);
  static GraspMapConfig fromYamlString(const std::string& yaml);
};

/// The bin of an angle: θ' = θ mod π in [0, π), ⌊N θ'/π⌋ clamped to N − 1.
int angleBin(double angle, int bins);

/// The maps of one image: 4N float channels of rows × cols, one contiguous buffer laid out
/// [channel][row][col] (row-major, CV_32F), channel = quantity · N + bin with the quantities in
/// the order Q, cos 2θ, sin 2θ, W: the N quality maps first, then the N cos maps, and so on,
/// which is the [4N][H][W] tensor of a network with N-channel heads.
/// Where no rectangle writes a pixel, Q = 0, W = 0, sin 2θ = 0 and cos 2θ = 1 (θ = 0), as the
/// reference code's zero angle image gives.
class GraspMaps {
 public:
  enum Quantity { kQuality = 0, kCos = 1, kSin = 2, kWidth = 3 };

  GraspMaps(int rows, int cols, int bins);

  int rows() const { return rows_; }
  int cols() const { return cols_; }
  int bins() const { return bins_; }
  int channels() const { return 4 * bins_; }

  /// The whole buffer, channels() × rows × cols floats.
  const std::vector<float>& data() const { return data_; }
  std::vector<float>& data() { return data_; }

  /// One channel as a CV_32F rows × cols header on the buffer (no copy; valid while this
  /// object lives and is not resized).
  cv::Mat channel(Quantity quantity, int bin);
  cv::Mat channel(Quantity quantity, int bin) const;

  float at(Quantity quantity, int bin, int row, int col) const {
    return data_[index(quantity, bin, row, col)];
  }
  float& at(Quantity quantity, int bin, int row, int col) {
    return data_[index(quantity, bin, row, col)];
  }

 private:
  std::size_t index(Quantity quantity, int bin, int row, int col) const {
    return ((static_cast<std::size_t>(quantity) * bins_ + bin) * rows_ + row) * cols_ + col;
  }
  int rows_, cols_, bins_;
  std::vector<float> data_;
};

/// The quality of one rectangle at normalised coordinates (x̂, ŷ); 0 outside its support.
double rectangleQuality(QualityMap map, double sigma, double xn, double yn);

/// Whether (x̂, ŷ) is in the map's support: the centre third (binary, strong) or the whole
/// rectangle (soft). cos, sin and W are written on the support.
bool inSupport(QualityMap map, double xn, double yn);

/// The maps of a rows × cols image. Each rectangle is written into its angle bin only, on the
/// pixels whose centre is in its support (|x̂| ≤ 1/3 or ≤ 1, |ŷ| ≤ 1, closed). Overlaps: Q is the
/// maximum over the rectangles; cos 2θ, sin 2θ and W come from the smallest-width rectangle whose
/// support covers the pixel (the first of equal widths). Rectangles with a non-positive or
/// non-finite size are skipped. Validates the config.
GraspMaps computeGraspMaps(int rows, int cols, const std::vector<PlanarGrasp>& grasps,
                           const GraspMapConfig& config);

}  // namespace graspldm_ros::planar

#endif  // GRASPLDM_ROS_PLANAR_GRASP_MAPS_H

// The previous perception core, verbatim apart from its namespace (reference_perception.h says
// why it is kept). Do not optimise: it is the baseline.
#include "reference_perception.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>
#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/common/common.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/search/octree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

#include "../../src/perception/depth_pixels.h"

namespace graspldm_ros::perception::reference {

// ---- depth filter

using ::graspldm_ros::perception::detail::kInf;
using ::graspldm_ros::perception::detail::kNaN;
using ::graspldm_ros::perception::detail::metres;
using ::graspldm_ros::perception::detail::typeName;

DepthFilter::DepthFilter(const DepthFilterParams& params) : params_(params) {
  params_.validate();
  const int side = 2 * params_.jump_edge_radius + 1;
  kernel_ = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(side, side));
  const int fill_side = 2 * params_.fill_holes_radius + 1;
  fill_kernel_ = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(fill_side, fill_side));
}

namespace {

using FilterClock = std::chrono::steady_clock;

double filterMsSince(FilterClock::time_point t) {
  return std::chrono::duration<double, std::milli>(FilterClock::now() - t).count();
}

}  // namespace

// The stages run in this order, each on the whole image in place; every stage records its
// counts and time in stats_.

std::size_t DepthFilter::apply(const cv::Mat& depth, cv::Mat& filtered) {
  const auto start = FilterClock::now();
  if (depth.empty()) throw std::invalid_argument("DepthFilter: empty depth image");
  if (depth.type() != CV_32FC1 && depth.type() != CV_16UC1) {
    throw std::invalid_argument(
        "DepthFilter: depth must be CV_32FC1 (metres) or CV_16UC1 (millimetres), got " +
        typeName(depth.type()));
  }
  if (!filtered.empty() && filtered.data == depth.data) {
    throw std::invalid_argument("DepthFilter: the output must not share the input's pixels");
  }
  stats_ = DepthFilterStats{};
  const std::size_t valid = toMetres(depth, filtered);
  stats_.input_valid = valid;
  if (params_.median_kernel > 1) medianStage(filtered);
  if (params_.jump_edge_threshold > 0.0f) cutJumpEdges(filtered);
  if (params_.fill_holes_radius > 0) fillHoles(filtered);
  if (params_.smooth_sigma > 0.0f) smooth(filtered);
  stats_.output_valid =
      valid - stats_.median_invalid - stats_.jump_edge_invalid + stats_.holes_filled;
  stats_.total_ms = filterMsSince(start);
  return stats_.output_valid;
}

/// Metres with NaN for invalid pixels, straight into the output; returns the valid pixels.
std::size_t DepthFilter::toMetres(const cv::Mat& depth, cv::Mat& filtered) {
  const int rows = depth.rows, cols = depth.cols;
  filtered.create(rows, cols, CV_32FC1);
  std::size_t valid = 0;
  for (int v = 0; v < rows; ++v) {
    float* out = filtered.ptr<float>(v);
    if (depth.type() == CV_32FC1) {
      const float* in = depth.ptr<float>(v);
      for (int u = 0; u < cols; ++u) out[u] = metres(in[u]);
    } else {
      const std::uint16_t* in = depth.ptr<std::uint16_t>(v);
      for (int u = 0; u < cols; ++u) out[u] = metres(in[u]);
    }
    for (int u = 0; u < cols; ++u) valid += out[u] == out[u] ? 1u : 0u;
  }
  return valid;
}

/// Median of the valid neighbourhood, applied when median_min_noise is 0 or the estimated noise
/// (MAD of the residual to the median) reaches it.
void DepthFilter::medianStage(cv::Mat& filtered) {
  const auto t = FilterClock::now();
  const int rows = filtered.rows, cols = filtered.cols;
  zero_filled_.create(rows, cols, CV_32FC1);
  for (int v = 0; v < rows; ++v) {
    const float* in = filtered.ptr<float>(v);
    float* z = zero_filled_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) z[u] = in[u] == in[u] ? in[u] : 0.0f;
  }
  cv::medianBlur(zero_filled_, median_, params_.median_kernel);
  // Robust per-pixel noise: MAD of the residual to the median, on every 2nd row and column
  // (a quarter of the pixels is plenty and keeps the nth_element cheap).
  residuals_.clear();
  for (int v = 0; v < rows; v += 2) {
    const float* in = filtered.ptr<float>(v);
    const float* m = median_.ptr<float>(v);
    for (int u = 0; u < cols; u += 2) {
      if (in[u] == in[u] && m[u] > 0.0f) residuals_.push_back(std::abs(in[u] - m[u]));
    }
  }
  double sigma = kNaN;
  if (!residuals_.empty()) {
    const auto mid = residuals_.begin() + static_cast<std::ptrdiff_t>(residuals_.size() / 2);
    std::nth_element(residuals_.begin(), mid, residuals_.end());
    sigma = 1.4826 * static_cast<double>(*mid);
  }
  stats_.noise_estimate = sigma;
  const bool apply_median =
      params_.median_min_noise <= 0.0f || (sigma == sigma && sigma >= params_.median_min_noise);
  stats_.median_applied = apply_median;
  std::size_t lost = 0;
  for (int v = 0; apply_median && v < rows; ++v) {
    float* out = filtered.ptr<float>(v);
    const float* m = median_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      if (out[u] != out[u]) continue;  // invalid stays invalid
      if (m[u] > 0.0f) {
        out[u] = m[u];
      } else {
        out[u] = kNaN;  // mostly invalid neighbourhood
        ++lost;
      }
    }
  }
  stats_.median_invalid = lost;
  stats_.median_ms = filterMsSince(t);
}

/// Invalidates pixels on depth discontinuities (window max − min above threshold × depth).
void DepthFilter::cutJumpEdges(cv::Mat& filtered) {
  const auto t = FilterClock::now();
  const int rows = filtered.rows, cols = filtered.cols;
  // Window min over valid depths (invalid → +inf) and max (invalid → 0).
  low_.create(rows, cols, CV_32FC1);
  high_.create(rows, cols, CV_32FC1);
  for (int v = 0; v < rows; ++v) {
    const float* in = filtered.ptr<float>(v);
    float* lo = low_.ptr<float>(v);
    float* hi = high_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      const bool ok = in[u] == in[u];
      lo[u] = ok ? in[u] : kInf;
      hi[u] = ok ? in[u] : 0.0f;
    }
  }
  cv::erode(low_, zero_filled_, kernel_);
  cv::dilate(high_, median_, kernel_);
  const float threshold = params_.jump_edge_threshold;
  std::size_t cut = 0;
  for (int v = 0; v < rows; ++v) {
    float* out = filtered.ptr<float>(v);
    const float* lo = zero_filled_.ptr<float>(v);
    const float* hi = median_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      const float d = out[u];
      if (d != d) continue;
      if (hi[u] - lo[u] > threshold * d) {
        out[u] = kNaN;
        ++cut;
      }
    }
  }
  stats_.jump_edge_invalid = cut;
  stats_.jump_edge_ms = filterMsSince(t);
}

/// Fills each invalid pixel with the smallest valid depth in its window (the nearest surface).
void DepthFilter::fillHoles(cv::Mat& filtered) {
  const auto t = FilterClock::now();
  const int rows = filtered.rows, cols = filtered.cols;
  // Window min of the valid depths (invalid → +inf), taken only by invalid pixels.
  low_.create(rows, cols, CV_32FC1);
  for (int v = 0; v < rows; ++v) {
    const float* in = filtered.ptr<float>(v);
    float* lo = low_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) lo[u] = in[u] == in[u] ? in[u] : kInf;
  }
  cv::erode(low_, zero_filled_, fill_kernel_, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT,
            cv::Scalar(kInf));
  std::size_t filled = 0;
  for (int v = 0; v < rows; ++v) {
    float* out = filtered.ptr<float>(v);
    const float* lo = zero_filled_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      if (out[u] == out[u] || !(lo[u] < kInf)) continue;
      out[u] = lo[u];
      ++filled;
    }
  }
  stats_.holes_filled = filled;
  stats_.fill_holes_ms = filterMsSince(t);
}

/// Gaussian smoothing of the valid pixels (invalid ones neither change nor contribute).
void DepthFilter::smooth(cv::Mat& filtered) {
  const auto t = FilterClock::now();
  const int rows = filtered.rows, cols = filtered.cols;
  // Normalised convolution: blur(depth · valid) / blur(valid), at valid pixels only.
  low_.create(rows, cols, CV_32FC1);
  high_.create(rows, cols, CV_32FC1);
  for (int v = 0; v < rows; ++v) {
    const float* in = filtered.ptr<float>(v);
    float* value = low_.ptr<float>(v);
    float* weight = high_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      const bool ok = in[u] == in[u];
      value[u] = ok ? in[u] : 0.0f;
      weight[u] = ok ? 1.0f : 0.0f;
    }
  }
  const int side = 2 * static_cast<int>(std::ceil(2.0f * params_.smooth_sigma)) + 1;
  cv::GaussianBlur(low_, zero_filled_, cv::Size(side, side), params_.smooth_sigma,
                   params_.smooth_sigma, cv::BORDER_CONSTANT);
  cv::GaussianBlur(high_, median_, cv::Size(side, side), params_.smooth_sigma, params_.smooth_sigma,
                   cv::BORDER_CONSTANT);
  for (int v = 0; v < rows; ++v) {
    float* out = filtered.ptr<float>(v);
    const float* value = zero_filled_.ptr<float>(v);
    const float* weight = median_.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      if (out[u] == out[u]) out[u] = value[u] / weight[u];  // weight >= the centre tap > 0
    }
  }
  stats_.smooth_ms = filterMsSince(t);
}

// ---- segmentation

namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

bool finite(const pcl::PointXYZ& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

void addMessage(std::string& message, const std::string& note) {
  if (!message.empty()) message += "; ";
  message += note;
}

std::string vec(const Eigen::Vector3f& v) {
  std::ostringstream s;
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}

Eigen::Matrix3Xf toMatrix(const Cloud& cloud) {
  Eigen::Matrix3Xf m(3, static_cast<Eigen::Index>(cloud.size()));
  for (std::size_t i = 0; i < cloud.size(); ++i)
    m.col(static_cast<Eigen::Index>(i)) = cloud[i].getVector3fMap();
  return m;
}

/// Centroid, axis-aligned and PCA boxes of an object's points (at least one point).
void describe(SegmentedObject& object, bool oriented_box) {
  const Eigen::Matrix3Xf& p = object.points;
  const Eigen::Index n = p.cols();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < n; ++i) sum += p.col(i).cast<double>();
  const Eigen::Vector3d mean = sum / static_cast<double>(n);
  object.centroid = mean.cast<float>();
  object.bbox_min = p.rowwise().minCoeff();
  object.bbox_max = p.rowwise().maxCoeff();
  if (!oriented_box) return;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d q = p.col(i).cast<double>() - mean;
    covariance.noalias() += q * q.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
  const Eigen::Matrix3d eigen_axes =
      solver.info() == Eigen::Success ? solver.eigenvectors() : Eigen::Matrix3d::Identity();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d local = eigen_axes.transpose() * (p.col(i).cast<double>() - mean);
    lo = lo.cwiseMin(local);
    hi = hi.cwiseMax(local);
  }
  const Eigen::Vector3d centre = mean + eigen_axes * (0.5 * (lo + hi));
  const Eigen::Vector3d half = 0.5 * (hi - lo);
  // Largest extent first; flipping the last axis for a right-handed frame changes no extent.
  int order[3] = {0, 1, 2};
  std::stable_sort(order, order + 3, [&](int l, int r) { return half[l] > half[r]; });
  Eigen::Matrix3d axes;
  for (int j = 0; j < 3; ++j) {
    axes.col(j) = eigen_axes.col(order[j]);
    object.obb_half_extents[j] = static_cast<float>(half[order[j]]);
  }
  if (axes.determinant() < 0.0) axes.col(2) = -axes.col(2);
  object.obb_rotation = axes.cast<float>();
  object.obb_center = centre.cast<float>();
}

/// Union-find with path halving; union by smaller root index keeps the result independent of
/// the order in which pairs are found.
int findRoot(std::vector<int>& parent, int i) {
  while (parent[static_cast<std::size_t>(i)] != i) {
    const int up = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    parent[static_cast<std::size_t>(i)] = up;
    i = up;
  }
  return i;
}

void unite(std::vector<int>& parent, int a, int b) {
  a = findRoot(parent, a);
  b = findRoot(parent, b);
  if (a == b) return;
  if (a < b) std::swap(a, b);
  parent[static_cast<std::size_t>(a)] = b;
}

bool lessXY(const SegmentedObject& l, const SegmentedObject& r) {
  if (l.centroid.x() != r.centroid.x()) return l.centroid.x() < r.centroid.x();
  return l.centroid.y() < r.centroid.y();
}

}  // namespace

bool euclideanClustersOnGrid(const pcl::PointCloud<pcl::PointXYZ>& cloud, float tolerance,
                             int min_size, int max_size, std::vector<std::vector<int>>& clusters) {
  clusters.clear();
  const std::size_t n = cloud.size();
  if (n == 0) return true;
  constexpr std::uint64_t kBits = 21, kMask = (1u << kBits) - 1u;
  Eigen::Array3f lo = cloud[0].getArray3fMap(), hi = lo;
  for (const auto& p : cloud.points) {
    lo = lo.min(p.getArray3fMap());
    hi = hi.max(p.getArray3fMap());
  }
  // Cells a hair larger than the tolerance, so float rounding never puts two points within the
  // tolerance two cells apart.
  const float inv = 1.0f / (tolerance * 1.0001f);
  if (((hi - lo) * inv >= static_cast<float>(kMask)).any()) return false;

  // Points sorted by cell key (x in the low bits, z in the high bits).
  std::vector<std::pair<std::uint64_t, int>> sorted(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Array3f c = (cloud[i].getArray3fMap() - lo) * inv;
    const auto ix = static_cast<std::uint64_t>(c.x()), iy = static_cast<std::uint64_t>(c.y()),
               iz = static_cast<std::uint64_t>(c.z());
    sorted[i] = {ix | (iy << kBits) | (iz << (2 * kBits)), static_cast<int>(i)};
  }
  std::sort(sorted.begin(), sorted.end());
  struct Cell {
    std::uint64_t key;
    int begin, end;  // range in `sorted`
  };
  std::vector<Cell> cells;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i + 1;
    while (j < n && sorted[j].first == sorted[i].first) ++j;
    cells.push_back({sorted[i].first, static_cast<int>(i), static_cast<int>(j)});
    i = j;
  }

  // Coordinates in sorted order (contiguous per cell, so the pair loops stream and vectorise).
  std::vector<float> xs(n), ys(n), zs(n);
  for (std::size_t s = 0; s < n; ++s) {
    const auto& p = cloud[static_cast<std::size_t>(sorted[s].second)];
    xs[s] = p.x;
    ys[s] = p.y;
    zs[s] = p.z;
  }
  // Float squared distance against the double radius², as PCL's octree radius search; the
  // union-find is only touched for close pairs whose roots still differ.
  const double radius2 = static_cast<double>(tolerance) * static_cast<double>(tolerance);
  std::vector<int> parent(n);  // over positions in `sorted`
  for (std::size_t i = 0; i < n; ++i) parent[i] = static_cast<int>(i);
  auto join = [&](int a, int b_begin, int b_end) {
    const float x = xs[static_cast<std::size_t>(a)], y = ys[static_cast<std::size_t>(a)],
                z = zs[static_cast<std::size_t>(a)];
    int root = findRoot(parent, a);
    for (int b = b_begin; b < b_end; ++b) {
      const auto j = static_cast<std::size_t>(b);
      const float dx = xs[j] - x, dy = ys[j] - y, dz = zs[j] - z;
      if (static_cast<double>(dx * dx + dy * dy + dz * dz) > radius2) continue;
      const int other = findRoot(parent, b);
      if (other == root) continue;
      unite(parent, root, other);
      root = std::min(root, other);
    }
  };
  // The 13 neighbours "after" a cell in key order; each unordered pair of cells is visited once.
  static const int kForward[13][3] = {{1, 0, 0},  {-1, 1, 0}, {0, 1, 0},  {1, 1, 0}, {-1, -1, 1},
                                      {0, -1, 1}, {1, -1, 1}, {-1, 0, 1}, {0, 0, 1}, {1, 0, 1},
                                      {-1, 1, 1}, {0, 1, 1},  {1, 1, 1}};
  const Cell* cells_begin = cells.data();
  for (const Cell& cell : cells) {
    for (int a = cell.begin; a < cell.end; ++a) join(a, a + 1, cell.end);
    const auto ix = static_cast<std::int64_t>(cell.key & kMask),
               iy = static_cast<std::int64_t>((cell.key >> kBits) & kMask),
               iz = static_cast<std::int64_t>(cell.key >> (2 * kBits));
    // Neighbours lie after this cell in key order: search only there.
    const Cell* search_begin = &cell + 1;
    for (const auto& o : kForward) {
      const std::int64_t jx = ix + o[0], jy = iy + o[1], jz = iz + o[2];
      if (jx < 0 || jy < 0 || jx > static_cast<std::int64_t>(kMask) ||
          jy > static_cast<std::int64_t>(kMask))
        continue;
      const std::uint64_t key = static_cast<std::uint64_t>(jx) |
                                (static_cast<std::uint64_t>(jy) << kBits) |
                                (static_cast<std::uint64_t>(jz) << (2 * kBits));
      const Cell* it = std::lower_bound(search_begin, cells_begin + cells.size(), key,
                                        [](const Cell& c, std::uint64_t k) { return c.key < k; });
      if (it == cells_begin + cells.size() || it->key != key) continue;
      search_begin = it;  // the offsets are in increasing key order
      for (int a = cell.begin; a < cell.end; ++a) join(a, it->begin, it->end);
    }
  }

  // Components in order of their smallest original index, members in increasing index order.
  std::vector<int> position(n);
  for (std::size_t s = 0; s < n; ++s)
    position[static_cast<std::size_t>(sorted[s].second)] = static_cast<int>(s);
  std::vector<int> size(n, 0);
  for (std::size_t s = 0; s < n; ++s)
    ++size[static_cast<std::size_t>(findRoot(parent, static_cast<int>(s)))];
  std::vector<int> cluster_of_root(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const auto root = static_cast<std::size_t>(findRoot(parent, position[i]));
    if (size[root] < min_size || size[root] > max_size) continue;
    if (cluster_of_root[root] < 0) {
      cluster_of_root[root] = static_cast<int>(clusters.size());
      clusters.emplace_back();
      clusters.back().reserve(static_cast<std::size_t>(size[root]));
    }
    clusters[static_cast<std::size_t>(cluster_of_root[root])].push_back(static_cast<int>(i));
  }
  return true;
}

namespace {
SegmentationResult segmentOnce(const pcl::PointCloud<pcl::PointXYZ>& cloud_in_world,
                               const SegmentationParams& params);
}  // namespace

SegmentationResult segmentObjects(const pcl::PointCloud<pcl::PointXYZ>& cloud_in_world,
                                  const SegmentationParams& params) {
  params.validate();
  if (!params.correct_depth_scale) return segmentOnce(cloud_in_world, params);
  const auto start = Clock::now();
  SegmentationParams once = params;
  once.correct_depth_scale = false;
  SegmentationResult first = segmentOnce(cloud_in_world, once);
  if (!first.table.found) {
    addMessage(first.message, "depth scale not corrected (no table plane)");
    return first;
  }
  // Ray from C through T = (crop centre x, y, table_height); a gain α maps T to C + α (T − C),
  // which lies on the fitted plane: n·(C + α v) + d = 0.
  const Eigen::Vector3f c = params.cameraOrigin();
  const Eigen::Vector3f target(0.5f * (params.crop_min_x + params.crop_max_x),
                               0.5f * (params.crop_min_y + params.crop_max_y), params.table_height);
  const Eigen::Vector3d v = (target - c).cast<double>();
  const Eigen::Vector3d n = first.table.normal().cast<double>();
  const double nv = n.dot(v);
  const double alpha = nv != 0.0
                           ? -(n.dot(c.cast<double>()) + static_cast<double>(first.table.d)) / nv
                           : std::numeric_limits<double>::quiet_NaN();
  if (!std::isfinite(alpha) || !(std::abs(alpha - 1.0) <= params.max_depth_scale_error)) {
    addMessage(first.message, "depth scale not corrected: estimated gain " + std::to_string(alpha) +
                                  " is implausible (|gain - 1| > max_depth_scale_error " +
                                  std::to_string(params.max_depth_scale_error) +
                                  "; wrong camera origin?)");
    return first;
  }
  Cloud rescaled;
  rescaled.reserve(cloud_in_world.size());
  const Eigen::Vector3d cd = c.cast<double>();
  const double inv = 1.0 / alpha;
  for (const auto& p : cloud_in_world.points) {
    if (!finite(p)) continue;
    const Eigen::Vector3d q = cd + (p.getVector3fMap().cast<double>() - cd) * inv;
    rescaled.push_back(pcl::PointXYZ(static_cast<float>(q.x()), static_cast<float>(q.y()),
                                     static_cast<float>(q.z())));
  }
  rescaled.is_dense = true;
  SegmentationResult result = segmentOnce(rescaled, once);
  result.input_points = first.input_points;
  result.finite_points = first.finite_points;
  result.depth_scale = static_cast<float>(alpha);
  result.timings.total_ms = msSince(start);
  return result;
}

namespace {

// The stages of segmentOnce, in order; each records its points, timing and problems in `result`.

/// Crop: one pass, finite test + inclusive axis-aligned box test, the semantics of pcl::CropBox
/// (no rotation / translation) on an organised or unorganised cloud. pcl::CropBox itself is not
/// used because it allocates and fills three index arrays of the full input size per call
/// (307 200 for 640 × 480): 7–13 ms a frame on our machines against 0.5 ms for this loop
/// (bench/bench_perception.cpp; the test checks both give the same points). nullptr when
/// nothing is left (the message says why).
Cloud::Ptr cropToWorkspace(const pcl::PointCloud<pcl::PointXYZ>& cloud_in_world,
                           const SegmentationParams& params, SegmentationResult& result) {
  const auto t = Clock::now();
  const Eigen::Array3f box_lo = params.cropMin().array(), box_hi = params.cropMax().array();
  auto cropped = std::make_shared<Cloud>();
  // Reserving the input size only maps address space; growing by doubling instead would copy
  // and page-fault several times per frame (4 ms instead of 0.5 ms here).
  cropped->reserve(cloud_in_world.size());
  std::size_t finite_count = 0;
  for (const auto& p : cloud_in_world.points) {
    if (!finite(p)) continue;
    ++finite_count;
    const Eigen::Array3f q = p.getArray3fMap();
    if ((q >= box_lo).all() && (q <= box_hi).all()) cropped->push_back(p);
  }
  cropped->is_dense = true;
  result.finite_points = finite_count;
  result.cropped_points = cropped->size();
  result.timings.crop_ms = msSince(t);
  if (finite_count == 0) {
    addMessage(result.message, "input cloud has no finite points (" +
                                   std::to_string(result.input_points) +
                                   " points, all NaN/inf: no valid depth?)");
    return nullptr;
  }
  if (cropped->empty()) {
    addMessage(result.message,
               "no points inside the workspace crop box " + vec(params.cropMin()) + " .. " +
                   vec(params.cropMax()) + " (" + std::to_string(finite_count) +
                   " finite points outside it: wrong camera -> world transform or crop box?)");
    return nullptr;
  }
  return cropped;
}

/// Voxel grid of the cropped points (the cropped cloud itself when voxel_leaf is 0 or the grid
/// would overflow PCL's voxel index).
Cloud::Ptr voxelGrid(const Cloud::Ptr& cropped, const SegmentationParams& params,
                     SegmentationResult& result) {
  const auto t = Clock::now();
  Cloud::Ptr scene = cropped;
  if (params.voxel_leaf > 0.0f) {
    Eigen::Vector4f lo, hi;
    pcl::getMinMax3D(*cropped, lo, hi);
    const double inv = 1.0 / params.voxel_leaf;
    const double voxels = (std::floor((hi[0] - lo[0]) * inv) + 1.0) *
                          (std::floor((hi[1] - lo[1]) * inv) + 1.0) *
                          (std::floor((hi[2] - lo[2]) * inv) + 1.0);
    if (voxels > static_cast<double>(std::numeric_limits<std::int32_t>::max())) {
      addMessage(result.message,
                 "voxel grid skipped: leaf " + std::to_string(params.voxel_leaf) +
                     " m is too small for the cropped extent (PCL's voxel index would overflow)");
    } else {
      scene = std::make_shared<Cloud>();
      pcl::VoxelGrid<pcl::PointXYZ> grid;
      grid.setInputCloud(cropped);
      grid.setLeafSize(params.voxel_leaf, params.voxel_leaf, params.voxel_leaf);
      grid.filter(*scene);
    }
  }
  result.timings.voxel_ms = msSince(t);
  return scene;
}

/// RANSAC plane with a normal near the expected one, checked against the inlier count and the
/// expected height. Returns "" when the table is found, else why not.
std::string fitTablePlane(const Cloud::Ptr& scene, const SegmentationParams& params,
                          SegmentationResult& result) {
  const Eigen::Vector3f expected = params.tableNormal().normalized();
  if (scene->size() < 3) return "only " + std::to_string(scene->size()) + " points to fit";
  pcl::SACSegmentation<pcl::PointXYZ> sac(/*random=*/false);  // fixed seed 12345, see header
  sac.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setAxis(expected);
  sac.setEpsAngle(params.table_angle_tolerance);
  sac.setDistanceThreshold(params.table_distance_threshold);
  sac.setMaxIterations(params.table_max_iterations);
  sac.setOptimizeCoefficients(true);
  sac.setNumberOfThreads(-1);  // sequential: the parallel loop's result depends on scheduling
  sac.setInputCloud(scene);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  sac.segment(inliers, coefficients);
  if (coefficients.values.size() != 4 || inliers.indices.empty()) {
    return "RANSAC found no plane with a normal within " +
           std::to_string(params.table_angle_tolerance * 57.29578f) + " deg of " + vec(expected);
  }
  Eigen::Vector4f c(coefficients.values[0], coefficients.values[1], coefficients.values[2],
                    coefficients.values[3]);
  const float norm = c.head<3>().norm();
  if (norm > 0.0f) c /= norm;
  if (c.head<3>().dot(expected) < 0.0f) c = -c;
  result.table.a = c[0];
  result.table.b = c[1];
  result.table.c = c[2];
  result.table.d = c[3];
  result.table.inlier_count = inliers.indices.size();
  const float centre_x = 0.5f * (params.crop_min_x + params.crop_max_x);
  const float centre_y = 0.5f * (params.crop_min_y + params.crop_max_y);
  const float height = result.table.heightAt(centre_x, centre_y);
  if (static_cast<int>(inliers.indices.size()) < params.table_min_inliers) {
    return "best plane has " + std::to_string(inliers.indices.size()) +
           " inliers < table_min_inliers " + std::to_string(params.table_min_inliers);
  }
  if (params.table_height_tolerance > 0.0f &&
      !(std::abs(height - params.table_height) <= params.table_height_tolerance)) {
    return "best plane lies at z = " + std::to_string(height) +
           ", more than table_height_tolerance " + std::to_string(params.table_height_tolerance) +
           " from table_height " + std::to_string(params.table_height);
  }
  result.table.found = true;
  return "";
}

void findTable(const Cloud::Ptr& scene, const SegmentationParams& params,
               SegmentationResult& result) {
  const auto t = Clock::now();
  const std::string table_problem = fitTablePlane(scene, params, result);
  result.timings.table_ms = msSince(t);
  if (!result.table.found) {
    addMessage(result.message, "no table found (" + table_problem +
                                   "); clustering the points above z > " +
                                   std::to_string(params.table_height + params.table_band) +
                                   " (table_height + table_band)");
  }
}

/// The points at least table_band above the table (above table_height + table_band without one).
Cloud::Ptr removeTable(const Cloud::Ptr& scene, const SegmentationParams& params,
                       SegmentationResult& result) {
  const auto t = Clock::now();
  auto keep = std::make_shared<pcl::PointIndices>();
  keep->indices.reserve(scene->size());
  const float fallback_z = params.table_height + params.table_band;
  for (std::size_t i = 0; i < scene->size(); ++i) {
    const Eigen::Vector3f p = (*scene)[i].getVector3fMap();
    const bool above = result.table.found ? result.table.signedDistance(p) >= params.table_band
                                          : p.z() > fallback_z;
    if (above) keep->indices.push_back(static_cast<pcl::index_t>(i));
  }
  auto objects_cloud = std::make_shared<Cloud>();
  {
    pcl::ExtractIndices<pcl::PointXYZ> extract;
    extract.setInputCloud(scene);
    extract.setIndices(keep);
    extract.setNegative(false);
    extract.filter(*objects_cloud);
  }
  result.above_table_points = objects_cloud->size();
  result.timings.table_removal_ms = msSince(t);
  return objects_cloud;
}

/// Euclidean clusters (point indices): on the grid when asked and it fits, else with PCL's
/// octree or kd-tree.
std::vector<std::vector<int>> clusterObjects(const Cloud::Ptr& objects_cloud,
                                             const SegmentationParams& params,
                                             SegmentationResult& result) {
  const auto t = Clock::now();
  std::vector<std::vector<int>> clusters;
  bool grid_done = false;
  if (!objects_cloud->empty() && params.cluster_search == ClusterSearch::kGrid) {
    grid_done = reference::euclideanClustersOnGrid(*objects_cloud, params.cluster_tolerance,
                                                   params.min_cluster_size, params.max_cluster_size,
                                                   clusters);
    if (!grid_done)
      addMessage(result.message,
                 "cluster grid too large for the cloud's extent; used PCL's octree");
  }
  if (!objects_cloud->empty() && !grid_done) {
    pcl::search::Search<pcl::PointXYZ>::Ptr tree;
    if (params.cluster_search == ClusterSearch::kKdTree) {
      tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
    } else {
      tree = std::make_shared<pcl::search::Octree<pcl::PointXYZ>>(2.0 * params.cluster_tolerance);
    }
    tree->setInputCloud(objects_cloud);
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
    ec.setClusterTolerance(params.cluster_tolerance);
    ec.setMinClusterSize(params.min_cluster_size);
    ec.setMaxClusterSize(params.max_cluster_size);
    ec.setSearchMethod(tree);
    ec.setInputCloud(objects_cloud);
    std::vector<pcl::PointIndices> pcl_clusters;
    ec.extract(pcl_clusters);
    for (const auto& c : pcl_clusters) clusters.emplace_back(c.indices.begin(), c.indices.end());
  }
  result.timings.cluster_ms = msSince(t);
  return clusters;
}

/// One described object per cluster, ordered (by size or position) and numbered; the scene
/// points go to the result as well.
void describeObjects(const std::vector<std::vector<int>>& clusters, const Cloud& objects_cloud,
                     const Cloud& scene, const SegmentationParams& params,
                     SegmentationResult& result) {
  const auto t = Clock::now();
  result.objects.resize(clusters.size());
  for (std::size_t k = 0; k < clusters.size(); ++k) {
    SegmentedObject& object = result.objects[k];
    const auto& indices = clusters[k];
    object.points.resize(3, static_cast<Eigen::Index>(indices.size()));
    for (std::size_t i = 0; i < indices.size(); ++i) {
      object.points.col(static_cast<Eigen::Index>(i)) =
          objects_cloud[static_cast<std::size_t>(indices[i])].getVector3fMap();
    }
    describe(object, params.compute_oriented_box);
  }
  if (params.order == ObjectOrder::kSize) {
    std::stable_sort(result.objects.begin(), result.objects.end(),
                     [](const SegmentedObject& l, const SegmentedObject& r) {
                       if (l.points.cols() != r.points.cols())
                         return l.points.cols() > r.points.cols();
                       return lessXY(l, r);
                     });
  } else {
    std::stable_sort(result.objects.begin(), result.objects.end(), lessXY);
  }
  for (std::size_t k = 0; k < result.objects.size(); ++k)
    result.objects[k].id = static_cast<int>(k);
  if (result.objects.empty()) {
    addMessage(result.message, "no objects found: " + std::to_string(result.above_table_points) +
                                   " points above the table, no cluster of " +
                                   std::to_string(params.min_cluster_size) + " to " +
                                   std::to_string(params.max_cluster_size) + " points");
  }
  result.scene = toMatrix(scene);
  result.timings.objects_ms = msSince(t);
}

SegmentationResult segmentOnce(const pcl::PointCloud<pcl::PointXYZ>& cloud_in_world,
                               const SegmentationParams& params) {
  const auto start = Clock::now();
  SegmentationResult result;
  result.input_points = cloud_in_world.size();
  auto finish = [&]() -> SegmentationResult {
    result.timings.total_ms = msSince(start);
    return std::move(result);
  };
  if (cloud_in_world.empty()) {
    addMessage(result.message, "input cloud is empty");
    return finish();
  }

  const char* stage = "crop";
  try {
    const Cloud::Ptr cropped = cropToWorkspace(cloud_in_world, params, result);
    if (!cropped) return finish();
    stage = "voxel grid";
    const Cloud::Ptr scene = voxelGrid(cropped, params, result);
    stage = "table plane fit";
    findTable(scene, params, result);
    stage = "table removal";
    const Cloud::Ptr objects_cloud = removeTable(scene, params, result);
    stage = "clustering";
    const auto clusters = clusterObjects(objects_cloud, params, result);
    stage = "object description";
    describeObjects(clusters, *objects_cloud, *scene, params, result);
  } catch (const std::exception& e) {
    // PCL reports some failures by throwing (pcl::PCLException); never let them escape a frame.
    result.objects.clear();
    addMessage(result.message, std::string("PCL failed in the ") + stage + " stage: " + e.what());
  }
  return finish();
}
}  // namespace

SegmentationResult segmentObjects(const Eigen::Matrix3Xf& points_in_world,
                                  const SegmentationParams& params) {
  const auto start = Clock::now();
  Cloud cloud;
  cloud.reserve(static_cast<std::size_t>(points_in_world.cols()));
  for (Eigen::Index i = 0; i < points_in_world.cols(); ++i) {
    const auto p = points_in_world.col(i);
    if (p.allFinite()) cloud.push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }
  cloud.is_dense = true;
  const double copy_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  SegmentationResult result = reference::segmentObjects(cloud, params);
  result.input_points = static_cast<std::size_t>(points_in_world.cols());
  result.timings.crop_ms += copy_ms;
  result.timings.total_ms += copy_ms;
  if (cloud.empty() && points_in_world.cols() > 0) {
    // The PCL overload only saw an empty cloud; say what was really wrong.
    result.message = "input cloud has no finite points (" + std::to_string(points_in_world.cols()) +
                     " points, all NaN/inf: no valid depth?)";
  }
  return result;
}

}  // namespace graspldm_ros::perception::reference

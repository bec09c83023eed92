#include "graspldm_ros/perception/object_segmentation.h"
#include "graspldm_ros/perception/depth_segmenter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <Eigen/Eigenvalues>
#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/common/common.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_perpendicular_plane.h>
#include <pcl/search/kdtree.h>
#include <pcl/search/octree.h>
#include <pcl/segmentation/extract_clusters.h>

namespace graspldm_ros::perception {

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

void requireFinite(float value, const char* name) {
  if (!std::isfinite(value))
    throw std::invalid_argument(std::string("SegmentationParams: ") + name + " is not finite");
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

void SegmentationParams::validate() const {
  const std::pair<float, const char*> values[] = {
      {crop_min_x, "crop_min_x"},
      {crop_min_y, "crop_min_y"},
      {crop_min_z, "crop_min_z"},
      {crop_max_x, "crop_max_x"},
      {crop_max_y, "crop_max_y"},
      {crop_max_z, "crop_max_z"},
      {voxel_leaf, "voxel_leaf"},
      {table_distance_threshold, "table_distance_threshold"},
      {table_normal_x, "table_normal_x"},
      {table_normal_y, "table_normal_y"},
      {table_normal_z, "table_normal_z"},
      {table_angle_tolerance, "table_angle_tolerance"},
      {table_height_tolerance, "table_height_tolerance"},
      {table_band, "table_band"},
      {table_height, "table_height"},
      {cluster_tolerance, "cluster_tolerance"},
      {max_depth_scale_error, "max_depth_scale_error"},
      {camera_x, "camera_x"},
      {camera_y, "camera_y"},
      {camera_z, "camera_z"}};
  for (const auto& [value, name] : values) requireFinite(value, name);
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("SegmentationParams: " + what);
  };
  if (crop_min_x > crop_max_x || crop_min_y > crop_max_y || crop_min_z > crop_max_z) {
    fail("crop box min " + vec(cropMin()) + " exceeds max " + vec(cropMax()));
  }
  if (voxel_leaf > 0.0f && voxel_leaf < 5e-4f) fail("voxel_leaf must be <= 0 (off) or >= 0.0005 m");
  if (!(table_distance_threshold > 0.0f)) fail("table_distance_threshold must be > 0");
  if (table_max_iterations < 1) fail("table_max_iterations must be >= 1");
  if (!(tableNormal().norm() > 0.0f)) fail("table normal (table_normal_x/y/z) must not be zero");
  if (!(table_angle_tolerance > 0.0f && table_angle_tolerance <= 1.5707964f)) {
    fail("table_angle_tolerance must be in (0, pi/2] rad");
  }
  if (table_min_inliers < 3) fail("table_min_inliers must be >= 3");
  if (table_band < table_distance_threshold) fail("table_band must be >= table_distance_threshold");
  if (!(cluster_tolerance > 0.0f)) fail("cluster_tolerance must be > 0");
  if (min_cluster_size < 1) fail("min_cluster_size must be >= 1");
  if (max_cluster_size < min_cluster_size) fail("max_cluster_size must be >= min_cluster_size");
  if (!(max_depth_scale_error > 0.0f && max_depth_scale_error < 1.0f))
    fail("max_depth_scale_error must be in (0, 1)");
}

float TablePlane::heightAt(float x, float y) const {
  if (c == 0.0f) return std::numeric_limits<float>::quiet_NaN();
  return -(a * x + b * y + d) / c;
}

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

  // Cell coordinates packed with just the bits the extent needs (x lowest, z highest), so that
  // key order is (z, y, x) order and a stable radix sort of the points by key takes two or three
  // passes; ties keep the point order.
  const Eigen::Array3f extent = (hi - lo) * inv;
  auto bitsFor = [](float cells) {
    int bits = 1;
    while (bits < static_cast<int>(kBits) && static_cast<float>(std::uint64_t{1} << bits) <= cells)
      ++bits;
    return bits;
  };
  const int bx = bitsFor(extent.x()), by = bitsFor(extent.y()), bz = bitsFor(extent.z());
  const std::uint64_t max_x = (std::uint64_t{1} << bx) - 1, max_y = (std::uint64_t{1} << by) - 1,
                      max_z = (std::uint64_t{1} << bz) - 1;
  auto keyOf = [&](std::uint64_t ix, std::uint64_t iy, std::uint64_t iz) {
    return ix | (iy << bx) | (iz << (bx + by));
  };
  thread_local std::vector<std::pair<std::uint64_t, int>> sorted, scratch;
  sorted.resize(n);
  scratch.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Array3f c = (cloud[i].getArray3fMap() - lo) * inv;
    sorted[i] = {keyOf(static_cast<std::uint64_t>(c.x()), static_cast<std::uint64_t>(c.y()),
                       static_cast<std::uint64_t>(c.z())),
                 static_cast<int>(i)};
  }
  {
    constexpr int kDigit = 11;
    constexpr std::size_t kBuckets = std::size_t{1} << kDigit;
    std::vector<std::uint32_t> count(kBuckets);
    for (int shift = 0; shift < bx + by + bz; shift += kDigit) {
      std::fill(count.begin(), count.end(), 0u);
      for (const auto& s : sorted) ++count[(s.first >> shift) & (kBuckets - 1)];
      std::uint32_t sum = 0;
      for (auto& c : count) {
        const std::uint32_t here = c;
        c = sum;
        sum += here;
      }
      for (const auto& s : sorted) scratch[count[(s.first >> shift) & (kBuckets - 1)]++] = s;
      sorted.swap(scratch);
    }
  }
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
  // The 13 neighbours "after" a cell in key order, as five rows of cells (dy, dz) with
  // dx = −1 .. 1 (only dx = 1 in the cell's own row); each unordered pair of cells is visited
  // once. Over the cells in key order each row's first candidate key only grows, so one cursor
  // per row walks the cell list once instead of a binary search per neighbour.
  static const int kRows[5][2] = {{0, 0}, {1, 0}, {-1, 1}, {0, 1}, {1, 1}};
  std::size_t cursor[5] = {0, 0, 0, 0, 0};
  const std::size_t cell_count = cells.size();
  for (std::size_t c = 0; c < cell_count; ++c) {
    const Cell& cell = cells[c];
    for (int a = cell.begin; a < cell.end; ++a) join(a, a + 1, cell.end);
    const std::uint64_t ix = cell.key & max_x, iy = (cell.key >> bx) & max_y,
                        iz = cell.key >> (bx + by);
    for (int r = 0; r < 5; ++r) {
      const std::int64_t jy = static_cast<std::int64_t>(iy) + kRows[r][0];
      const std::uint64_t jz = iz + static_cast<std::uint64_t>(kRows[r][1]);
      if (jy < 0 || static_cast<std::uint64_t>(jy) > max_y || jz > max_z) continue;
      const std::uint64_t x_lo = r == 0 ? ix + 1 : (ix > 0 ? ix - 1 : 0);
      const std::uint64_t x_hi = std::min(ix + 1, max_x);
      if (x_lo > x_hi) continue;
      const std::uint64_t key_lo = keyOf(x_lo, static_cast<std::uint64_t>(jy), jz);
      const std::uint64_t key_hi = keyOf(x_hi, static_cast<std::uint64_t>(jy), jz);
      std::size_t& q = cursor[r];
      while (q < cell_count && cells[q].key < key_lo) ++q;
      for (std::size_t o = q; o < cell_count && cells[o].key <= key_hi; ++o) {
        for (int a = cell.begin; a < cell.end; ++a) join(a, cells[o].begin, cells[o].end);
      }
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

bool cropProblems(const SegmentationParams& params, SegmentationResult& result);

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
  return cropProblems(params, result) ? nullptr : cropped;
}

/// Adds the message for a crop that left nothing; true if so.
bool cropProblems(const SegmentationParams& params, SegmentationResult& result) {
  const std::size_t finite_count = result.finite_points;
  if (finite_count == 0) {
    addMessage(result.message, "input cloud has no finite points (" +
                                   std::to_string(result.input_points) +
                                   " points, all NaN/inf: no valid depth?)");
    return true;
  }
  if (result.cropped_points == 0) {
    addMessage(result.message,
               "no points inside the workspace crop box " + vec(params.cropMin()) + " .. " +
                   vec(params.cropMax()) + " (" + std::to_string(finite_count) +
                   " finite points outside it: wrong camera -> world transform or crop box?)");
    return true;
  }
  return false;
}

/// pcl::VoxelGrid<PointXYZ>'s output without its sort: the same voxels (PCL's float index
/// arithmetic), in the same order (by PCL's voxel index, i.e. by z, y, x cell), each the centroid
/// of its points; the points of a voxel are summed in input order (a stable radix sort), where
/// PCL sums them in the order its unstable sort leaves them, so a centroid of three or more
/// points may differ from PCL's in the last bits (test_perception bounds it).
void voxelCentroids(const Cloud& in, float leaf, const Eigen::Vector4f& min_p,
                    const Eigen::Vector4f& max_p, Cloud& out) {
  const float inv = 1.0f / leaf;
  const int min_b0 = static_cast<int>(std::floor(min_p[0] * inv));
  const int min_b1 = static_cast<int>(std::floor(min_p[1] * inv));
  const int min_b2 = static_cast<int>(std::floor(min_p[2] * inv));
  const int div0 = static_cast<int>(std::floor(max_p[0] * inv)) - min_b0 + 1;
  const int div1 = static_cast<int>(std::floor(max_p[1] * inv)) - min_b1 + 1;
  const std::size_t n = in.size();
  // Keys: voxel index in the high 32 bits, point index in the low ones. The buffers stay with
  // the thread between calls (a frame's worth; fresh ones cost more in page faults and zeroing
  // than the sort itself).
  thread_local std::vector<std::uint64_t> keys, scratch;
  if (keys.size() < n) {
    keys.resize(n);
    scratch.resize(n);
  }
  std::uint32_t max_idx = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const pcl::PointXYZ& p = in[i];
    const int i0 = static_cast<int>(std::floor(p.x * inv) - static_cast<float>(min_b0));
    const int i1 = static_cast<int>(std::floor(p.y * inv) - static_cast<float>(min_b1));
    const int i2 = static_cast<int>(std::floor(p.z * inv) - static_cast<float>(min_b2));
    const auto idx = static_cast<std::uint32_t>(i0 + i1 * div0 + i2 * div0 * div1);
    max_idx = std::max(max_idx, idx);
    keys[i] = (static_cast<std::uint64_t>(idx) << 32) | static_cast<std::uint64_t>(i);
  }
  // LSD radix sort on the voxel index, 11 bits per pass, as many passes as its bits need.
  constexpr int kDigit = 11;
  constexpr std::size_t kBuckets = std::size_t{1} << kDigit;
  thread_local std::vector<std::uint32_t> count(kBuckets);
  for (int shift = 32; shift < 64 && (static_cast<std::uint64_t>(max_idx) << 32 >> shift) != 0;
       shift += kDigit) {
    std::fill(count.begin(), count.end(), 0u);
    for (std::size_t i = 0; i < n; ++i) ++count[(keys[i] >> shift) & (kBuckets - 1)];
    std::uint32_t sum = 0;
    for (auto& c : count) {
      const std::uint32_t here = c;
      c = sum;
      sum += here;
    }
    for (std::size_t i = 0; i < n; ++i)
      scratch[count[(keys[i] >> shift) & (kBuckets - 1)]++] = keys[i];
    keys.swap(scratch);
  }
  out.clear();
  out.reserve(n);
  for (std::size_t i = 0; i < n;) {
    const std::uint64_t voxel = keys[i] >> 32;
    float x = 0.0f, y = 0.0f, z = 0.0f;
    std::size_t j = i;
    for (; j < n && (keys[j] >> 32) == voxel; ++j) {
      const pcl::PointXYZ& p = in[static_cast<std::size_t>(keys[j] & 0xffffffffu)];
      x += p.x;
      y += p.y;
      z += p.z;
    }
    const auto count_in_voxel = static_cast<float>(j - i);
    out.push_back(pcl::PointXYZ(x / count_in_voxel, y / count_in_voxel, z / count_in_voxel));
    i = j;
  }
  out.width = static_cast<std::uint32_t>(out.size());
  out.height = 1;
  out.is_dense = true;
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
      // Reused per thread: only this call holds it (RANSAC's reference ends with the call).
      thread_local Cloud::Ptr voxels = std::make_shared<Cloud>();
      if (voxels.use_count() > 1) voxels = std::make_shared<Cloud>();
      scene = voxels;
      voxelCentroids(*cropped, params.voxel_leaf, lo, hi, *scene);
    }
  }
  result.timings.voxel_ms = msSince(t);
  return scene;
}

/// PCL's perpendicular-plane model with its two per-iteration loops (count and select the
/// points within the threshold) over a structure-of-arrays copy of the cloud, four points per
/// step, instead of one Eigen::Vector4f per point through the index list. The distance is the
/// same float arithmetic as Eigen's VectorXf · Vector4f in SampleConsensusModelPlane (products,
/// then (p0 + p2) + (p1 + p3)) and the same comparison with the double threshold, so counts,
/// inliers and everything RANSAC derives from them are PCL's (test_perception_reference checks
/// points placed on the threshold, and whole frames against SACSegmentation).
class PlaneModel : public pcl::SampleConsensusModelPerpendicularPlane<pcl::PointXYZ> {
 public:
  using Base = pcl::SampleConsensusModelPerpendicularPlane<pcl::PointXYZ>;

  PlaneModel(const Cloud::ConstPtr& cloud, const pcl::Indices& indices)
      : Base(cloud, indices, /*random=*/false) {
    const std::size_t n = indices.size();
    const std::size_t padded = (n + 3) / 4 * 4;
    xs_.assign(padded, 0.0f);
    ys_.assign(padded, 0.0f);
    zs_.assign(padded, 0.0f);
    for (std::size_t i = 0; i < n; ++i) {
      const pcl::PointXYZ& p = (*cloud)[static_cast<std::size_t>(indices[i])];
      xs_[i] = p.x;
      ys_[i] = p.y;
      zs_[i] = p.z;
    }
  }

  std::size_t countWithinDistance(const Eigen::VectorXf& model_coefficients,
                                  const double threshold) const override {
    if (!isModelValid(model_coefficients)) return 0;
    std::size_t count = 0;
    scan(model_coefficients, threshold, [&](std::size_t, float) { ++count; });
    return count;
  }

  void selectWithinDistance(const Eigen::VectorXf& model_coefficients, const double threshold,
                            pcl::Indices& inliers) override {
    inliers.clear();
    error_sqr_dists_.clear();
    if (!isModelValid(model_coefficients)) return;
    inliers.reserve(indices_->size());
    error_sqr_dists_.reserve(indices_->size());
    scan(model_coefficients, threshold, [&](std::size_t i, float distance) {
      inliers.push_back((*indices_)[i]);
      error_sqr_dists_.push_back(static_cast<double>(distance));
    });
  }

 private:
  using Floats4 = float __attribute__((vector_size(16)));
  using Ints4 = int __attribute__((vector_size(16)));

  /// Calls hit(i, distance) for every point i (in index order) with distance < threshold.
  template <typename Hit>
  void scan(const Eigen::VectorXf& c, double threshold, Hit&& hit) const {
    // float d < double t  <=>  d < t_f when t_f = t exactly, else d <= t_f (t_f: the largest
    // float not above t).
    float bound = static_cast<float>(threshold);
    if (static_cast<double>(bound) > threshold) bound = std::nextafter(bound, 0.0f);
    const bool strict = static_cast<double>(bound) == threshold;
    const float c0 = c[0], c1 = c[1], c2 = c[2], c3 = c[3];
    const Floats4 a = {c0, c0, c0, c0}, b = {c1, c1, c1, c1}, g = {c2, c2, c2, c2},
                  h = {c3, c3, c3, c3}, t = {bound, bound, bound, bound};
    const Floats4 sign = {-0.0f, -0.0f, -0.0f, -0.0f};
    const std::size_t n = indices_->size();
    for (std::size_t i = 0; i < n; i += 4) {
      Floats4 x, y, z;
      std::memcpy(&x, &xs_[i], sizeof x);
      std::memcpy(&y, &ys_[i], sizeof y);
      std::memcpy(&z, &zs_[i], sizeof z);
      const Floats4 d = (a * x + g * z) + (b * y + h);
      Ints4 bits;
      std::memcpy(&bits, &d, sizeof bits);
      Ints4 sign_bits;
      std::memcpy(&sign_bits, &sign, sizeof sign_bits);
      bits &= ~sign_bits;
      Floats4 distance;
      std::memcpy(&distance, &bits, sizeof distance);
      const Ints4 in = strict ? (distance < t) : (distance <= t);
      if ((in[0] | in[1] | in[2] | in[3]) == 0) continue;
      for (std::size_t k = 0; k < 4 && i + k < n; ++k) {
        if (in[k]) hit(i + k, distance[k]);
      }
    }
  }

  std::vector<float> xs_, ys_, zs_;
};

/// RANSAC plane with a normal near the expected one, checked against the inlier count and the
/// expected height. Returns "" when the table is found, else why not.
std::string fitTablePlane(const Cloud::Ptr& scene, const SegmentationParams& params,
                          SegmentationResult& result) {
  const Eigen::Vector3f expected = params.tableNormal().normalized();
  if (scene->size() < 3) return "only " + std::to_string(scene->size()) + " points to fit";
  // pcl::SACSegmentation::segment's steps for SACMODEL_PERPENDICULAR_PLANE + SAC_RANSAC with
  // optimised coefficients, on PlaneModel: the model seeded with the fixed 12345 (random =
  // false, see header), RANSAC sequential (the parallel loop's result depends on scheduling).
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  {
    const double threshold = params.table_distance_threshold;
    pcl::Indices all(scene->size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<pcl::index_t>(i);
    const auto model = std::make_shared<PlaneModel>(scene, all);
    if (expected != Eigen::Vector3f::Zero() && model->getAxis() != expected)
      model->setAxis(expected);
    const double eps = params.table_angle_tolerance;
    if (eps != 0.0 && model->getEpsAngle() != eps) model->setEpsAngle(eps);
    pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, threshold);
    if (ransac.getProbability() != 0.99) ransac.setProbability(0.99);
    if (ransac.getMaxIterations() != params.table_max_iterations)
      ransac.setMaxIterations(params.table_max_iterations);
    if (ransac.getNumberOfThreads() != -1) ransac.setNumberOfThreads(-1);
    if (ransac.computeModel(0)) {
      ransac.getInliers(inliers.indices);
      Eigen::VectorXf coeff(model->getModelSize());
      ransac.getModelCoefficients(coeff);
      Eigen::VectorXf refined(model->getModelSize());
      model->optimizeModelCoefficients(inliers.indices, coeff, refined);
      coefficients.values.assign(refined.data(), refined.data() + refined.size());
      model->selectWithinDistance(refined, threshold, inliers.indices);
    }
  }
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
    grid_done = euclideanClustersOnGrid(*objects_cloud, params.cluster_tolerance,
                                        params.min_cluster_size, params.max_cluster_size, clusters);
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

void segmentCropped(const Cloud::Ptr& cropped, const SegmentationParams& params,
                    SegmentationResult& result);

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

  const Cloud::Ptr cropped = cropToWorkspace(cloud_in_world, params, result);
  if (cropped) segmentCropped(cropped, params, result);
  return finish();
}

/// The stages after the crop.
void segmentCropped(const Cloud::Ptr& cropped, const SegmentationParams& params,
                    SegmentationResult& result) {
  const char* stage = "voxel grid";
  try {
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
  SegmentationResult result = segmentObjects(cloud, params);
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

struct DepthSegmenter::Buffers {
  Cloud organised;  ///< only for correct_depth_scale
  Cloud::Ptr cropped = std::make_shared<Cloud>();
};

DepthSegmenter::DepthSegmenter(const CameraIntrinsics& intrinsics)
    : converter_(intrinsics), buffers_(std::make_unique<Buffers>()) {}

DepthSegmenter::~DepthSegmenter() = default;

SegmentationResult DepthSegmenter::segment(const cv::Mat& depth,
                                           const Eigen::Isometry3f& world_from_camera,
                                           const SegmentationParams& params) {
  params.validate();
  if (params.correct_depth_scale) {
    converter_.convert(depth, buffers_->organised, &world_from_camera);
    return segmentObjects(buffers_->organised, params);
  }
  const auto start = Clock::now();
  const std::size_t pixels = static_cast<std::size_t>(converter_.intrinsics().width) *
                             static_cast<std::size_t>(converter_.intrinsics().height);
  if (inside_.size() != 4 * pixels) inside_.resize(4 * pixels);
  std::size_t inside = 0;
  SegmentationResult result;
  result.input_points = pixels;
  result.finite_points = converter_.convertInBox(depth, world_from_camera, params.cropMin(),
                                                 params.cropMax(), inside_.data(), inside);
  // Kept between frames (its size changes little from frame to frame); a new one if a caller
  // still holds the last frame's.
  if (buffers_->cropped.use_count() > 1) buffers_->cropped = std::make_shared<Cloud>();
  const Cloud::Ptr& cropped = buffers_->cropped;
  cropped->resize(inside);
  static_assert(sizeof(pcl::PointXYZ) == 4 * sizeof(float), "PointXYZ is x, y, z, padding");
  std::copy(inside_.begin(), inside_.begin() + static_cast<std::ptrdiff_t>(4 * inside),
            reinterpret_cast<float*>(cropped->points.data()));
  cropped->is_dense = true;
  result.cropped_points = inside;
  result.timings.crop_ms = msSince(start);
  if (!cropProblems(params, result)) segmentCropped(cropped, params, result);
  result.timings.total_ms = msSince(start);
  return result;
}

Eigen::Matrix3Xf allObjectPoints(const SegmentationResult& result) {
  Eigen::Index total = 0;
  for (const SegmentedObject& object : result.objects) total += object.points.cols();
  Eigen::Matrix3Xf all(3, total);
  Eigen::Index at = 0;
  for (const SegmentedObject& object : result.objects) {
    all.middleCols(at, object.points.cols()) = object.points;
    at += object.points.cols();
  }
  return all;
}

}  // namespace graspldm_ros::perception

#include "graspldm_ros/perception/depth_to_cloud.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "depth_pixels.h"

namespace graspldm_ros::perception {

namespace {

using detail::metres;
using detail::typeName;

/// The one pass. kTransform: apply p' = R·p + t; kStride: floats between points.
template <typename T, bool kTransform, std::size_t kStride>
std::size_t backProject(const cv::Mat& depth, const float* column_factor, const float* row_factor,
                        const Eigen::Isometry3f& transform, float* out) {
  const int width = depth.cols;
  const int height = depth.rows;
  const Eigen::Matrix3f r = transform.linear();
  const Eigen::Vector3f t = transform.translation();
  const float r00 = r(0, 0), r10 = r(1, 0), r20 = r(2, 0);
  const float tx = t.x(), ty = t.y(), tz = t.z();
  std::size_t valid = 0;
  for (int v = 0; v < height; ++v) {
    const T* row = depth.ptr<T>(v);
    const float rf = row_factor[v];
    // Ray of pixel (u, v) in the target frame: R·(cf_u, rf_v, 1) = cf_u·R.col(0) + (rf_v·R.col(1) +
    // R.col(2)).
    const float bx = kTransform ? rf * r(0, 1) + r(0, 2) : 0.0f;
    const float by = kTransform ? rf * r(1, 1) + r(1, 2) : 0.0f;
    const float bz = kTransform ? rf * r(2, 1) + r(2, 2) : 0.0f;
    float* p = out + static_cast<std::size_t>(v) * static_cast<std::size_t>(width) * kStride;
    std::size_t row_valid = 0;
    for (int u = 0; u < width; ++u, p += kStride) {
      const float d = metres(row[u]);  // NaN if invalid: NaN propagates through the products
      row_valid += (d == d) ? 1u : 0u;
      const float cf = column_factor[u];
      if constexpr (kTransform) {
        p[0] = d * (cf * r00 + bx) + tx;
        p[1] = d * (cf * r10 + by) + ty;
        p[2] = d * (cf * r20 + bz) + tz;
      } else {
        p[0] = cf * d;
        p[1] = rf * d;
        p[2] = d;
      }
      // A full 16-byte point (PCL's homogeneous 1) lets the compiler store it in one go.
      if constexpr (kStride == 4) p[3] = 1.0f;
    }
    valid += row_valid;
  }
  return valid;
}

using Floats4 = float __attribute__((vector_size(16)));
using Ints4 = int __attribute__((vector_size(16)));

/// Four depths in metres (metres() of each, NaN if invalid).
inline Floats4 metres4(const float* raw) {
  Floats4 d;
  std::memcpy(&d, raw, sizeof d);
  const Floats4 inf = {detail::kInf, detail::kInf, detail::kInf, detail::kInf};
  const Floats4 nan = {detail::kNaN, detail::kNaN, detail::kNaN, detail::kNaN};
  const Floats4 zero = {};
  return (d > zero) & (d < inf) ? d : nan;
}
inline Floats4 metres4(const std::uint16_t* raw) {
  using Shorts4 = std::uint16_t __attribute__((vector_size(8)));
  Shorts4 s;
  std::memcpy(&s, raw, sizeof s);
  const Ints4 wide = __builtin_convertvector(s, Ints4);
  const Floats4 d = 0.001f * __builtin_convertvector(wide, Floats4);
  const Floats4 nan = {detail::kNaN, detail::kNaN, detail::kNaN, detail::kNaN};
  return wide != 0 ? d : nan;
}

/// backProject<T, true, 4> keeping only the finite points inside the box: the same arithmetic,
/// four pixels per step; most pixels of a table-top view fall outside the box, and a step whose
/// four do is skipped after one test.
template <typename T>
std::size_t backProjectInBox(const cv::Mat& depth, const float* column_factor,
                             const float* row_factor, const Eigen::Isometry3f& transform,
                             const Eigen::Vector3f& box_min, const Eigen::Vector3f& box_max,
                             float* out, std::size_t& inside) {
  const int width = depth.cols;
  const int height = depth.rows;
  const Eigen::Matrix3f r = transform.linear();
  const Eigen::Vector3f t = transform.translation();
  auto splat = [](float x) { return Floats4{x, x, x, x}; };
  const Floats4 r00 = splat(r(0, 0)), r10 = splat(r(1, 0)), r20 = splat(r(2, 0));
  const Floats4 tx = splat(t.x()), ty = splat(t.y()), tz = splat(t.z());
  const Floats4 lx = splat(box_min.x()), ly = splat(box_min.y()), lz = splat(box_min.z());
  const Floats4 hx = splat(box_max.x()), hy = splat(box_max.y()), hz = splat(box_max.z());
  const Floats4 zero = {};
  std::size_t kept = 0;
  Ints4 valid4 = {};
  float x[4], y[4], z[4];
  auto keep = [&](float px, float py, float pz) {
    float* p = out + 4 * kept;
    p[0] = px;
    p[1] = py;
    p[2] = pz;
    p[3] = 1.0f;
    ++kept;
  };
  std::size_t tail_valid = 0;
  for (int v = 0; v < height; ++v) {
    const T* row = depth.ptr<T>(v);
    const float rf = row_factor[v];
    const float bx_s = rf * r(0, 1) + r(0, 2);
    const float by_s = rf * r(1, 1) + r(1, 2);
    const float bz_s = rf * r(2, 1) + r(2, 2);
    const Floats4 bx = splat(bx_s), by = splat(by_s), bz = splat(bz_s);
    int u = 0;
    for (; u + 4 <= width; u += 4) {
      const Floats4 d = metres4(row + u);
      Floats4 cf;
      std::memcpy(&cf, column_factor + u, sizeof cf);
      const Floats4 px = d * (cf * r00 + bx) + tx;
      const Floats4 py = d * (cf * r10 + by) + ty;
      const Floats4 pz = d * (cf * r20 + bz) + tz;
      valid4 -= d == d;  // true lanes are −1
      // Finite: p − p is 0 (NaN for NaN and ±inf).
      const Ints4 in = ((px - px) == zero) & ((py - py) == zero) & ((pz - pz) == zero) &
                       (px >= lx) & (py >= ly) & (pz >= lz) & (px <= hx) & (py <= hy) & (pz <= hz);
      if ((in[0] | in[1] | in[2] | in[3]) == 0) continue;
      std::memcpy(x, &px, sizeof x);
      std::memcpy(y, &py, sizeof y);
      std::memcpy(z, &pz, sizeof z);
      for (int k = 0; k < 4; ++k) {
        if (in[k]) keep(x[k], y[k], z[k]);
      }
    }
    for (; u < width; ++u) {
      const float d = metres(row[u]);
      if (d != d) continue;
      ++tail_valid;
      const float cf = column_factor[u];
      const float px = d * (cf * r(0, 0) + bx_s) + t.x();
      const float py = d * (cf * r(1, 0) + by_s) + t.y();
      const float pz = d * (cf * r(2, 0) + bz_s) + t.z();
      if (std::isfinite(px) && std::isfinite(py) && std::isfinite(pz) && px >= box_min.x() &&
          py >= box_min.y() && pz >= box_min.z() && px <= box_max.x() && py <= box_max.y() &&
          pz <= box_max.z())
        keep(px, py, pz);
    }
  }
  inside = kept;
  std::size_t valid = tail_valid;
  for (int k = 0; k < 4; ++k) valid += static_cast<std::size_t>(valid4[k]);
  return valid;
}

template <typename T, std::size_t kStride>
std::size_t dispatchTransform(const cv::Mat& depth, const float* cf, const float* rf,
                              const Eigen::Isometry3f* transform, float* out) {
  if (transform != nullptr) return backProject<T, true, kStride>(depth, cf, rf, *transform, out);
  return backProject<T, false, kStride>(depth, cf, rf, Eigen::Isometry3f::Identity(), out);
}

template <std::size_t kStride>
std::size_t dispatch(const cv::Mat& depth, const float* cf, const float* rf,
                     const Eigen::Isometry3f* transform, float* out) {
  if (depth.type() == CV_32FC1)
    return dispatchTransform<float, kStride>(depth, cf, rf, transform, out);
  return dispatchTransform<std::uint16_t, kStride>(depth, cf, rf, transform, out);
}

}  // namespace

DepthToCloud::DepthToCloud(const CameraIntrinsics& intrinsics) : intrinsics_(intrinsics) {
  const auto& k = intrinsics;
  if (k.width <= 0 || k.height <= 0) {
    throw std::invalid_argument("DepthToCloud: image size must be positive, got " +
                                std::to_string(k.width) + " x " + std::to_string(k.height));
  }
  if (!(std::isfinite(k.fx) && k.fx > 0.0) || !(std::isfinite(k.fy) && k.fy > 0.0)) {
    throw std::invalid_argument("DepthToCloud: fx and fy must be finite and > 0, got fx = " +
                                std::to_string(k.fx) + ", fy = " + std::to_string(k.fy));
  }
  if (!std::isfinite(k.cx) || !std::isfinite(k.cy)) {
    throw std::invalid_argument("DepthToCloud: cx and cy must be finite");
  }
  column_factor_.resize(static_cast<std::size_t>(k.width));
  row_factor_.resize(static_cast<std::size_t>(k.height));
  // Computed in double, rounded once: the float factor is the correctly rounded (u − cx)/fx.
  for (int u = 0; u < k.width; ++u)
    column_factor_[static_cast<std::size_t>(u)] = static_cast<float>((u - k.cx) / k.fx);
  for (int v = 0; v < k.height; ++v)
    row_factor_[static_cast<std::size_t>(v)] = static_cast<float>((v - k.cy) / k.fy);
}

void DepthToCloud::checkDepth(const cv::Mat& depth) const {
  if (depth.type() != CV_32FC1 && depth.type() != CV_16UC1) {
    throw std::invalid_argument(
        "DepthToCloud: depth must be CV_32FC1 (metres) or CV_16UC1 (millimetres), got " +
        typeName(depth.type()));
  }
  if (depth.cols != intrinsics_.width || depth.rows != intrinsics_.height) {
    throw std::invalid_argument("DepthToCloud: depth image is " + std::to_string(depth.cols) +
                                " x " + std::to_string(depth.rows) + " but the camera is " +
                                std::to_string(intrinsics_.width) + " x " +
                                std::to_string(intrinsics_.height));
  }
}

std::size_t DepthToCloud::convert(const cv::Mat& depth, float* xyz, std::size_t stride_floats,
                                  const Eigen::Isometry3f* target_from_camera) const {
  checkDepth(depth);
  if (xyz == nullptr) throw std::invalid_argument("DepthToCloud: output buffer is null");
  const float* cf = column_factor_.data();
  const float* rf = row_factor_.data();
  if (stride_floats == 3) return dispatch<3>(depth, cf, rf, target_from_camera, xyz);
  if (stride_floats == 4) return dispatch<4>(depth, cf, rf, target_from_camera, xyz);
  throw std::invalid_argument("DepthToCloud: stride_floats must be 3 or 4, got " +
                              std::to_string(stride_floats));
}

std::size_t DepthToCloud::convertInBox(const cv::Mat& depth,
                                       const Eigen::Isometry3f& target_from_camera,
                                       const Eigen::Vector3f& box_min,
                                       const Eigen::Vector3f& box_max, float* xyz1,
                                       std::size_t& inside) const {
  checkDepth(depth);
  if (xyz1 == nullptr) throw std::invalid_argument("DepthToCloud: output buffer is null");
  const float* cf = column_factor_.data();
  const float* rf = row_factor_.data();
  if (depth.type() == CV_32FC1) {
    return backProjectInBox<float>(depth, cf, rf, target_from_camera, box_min, box_max, xyz1,
                                   inside);
  }
  return backProjectInBox<std::uint16_t>(depth, cf, rf, target_from_camera, box_min, box_max, xyz1,
                                         inside);
}

std::size_t DepthToCloud::convert(const cv::Mat& depth, Eigen::Matrix3Xf& points,
                                  const Eigen::Isometry3f* target_from_camera) const {
  checkDepth(depth);
  const Eigen::Index n = static_cast<Eigen::Index>(intrinsics_.width) * intrinsics_.height;
  if (points.cols() != n) points.resize(3, n);
  return convert(depth, points.data(), 3, target_from_camera);
}

std::size_t DepthToCloud::convert(const cv::Mat& depth, pcl::PointCloud<pcl::PointXYZ>& cloud,
                                  const Eigen::Isometry3f* target_from_camera) const {
  checkDepth(depth);
  const std::size_t n =
      static_cast<std::size_t>(intrinsics_.width) * static_cast<std::size_t>(intrinsics_.height);
  if (cloud.size() != n) cloud.resize(n);
  cloud.width = static_cast<std::uint32_t>(intrinsics_.width);
  cloud.height = static_cast<std::uint32_t>(intrinsics_.height);
  static_assert(sizeof(pcl::PointXYZ) == 4 * sizeof(float),
                "pcl::PointXYZ is expected to be x, y, z, padding");
  const std::size_t valid =
      convert(depth, reinterpret_cast<float*>(cloud.points.data()), 4, target_from_camera);
  cloud.is_dense = (valid == n);
  return valid;
}

std::size_t depthToCloud(const cv::Mat& depth, const CameraIntrinsics& intrinsics,
                         Eigen::Matrix3Xf& points, const Eigen::Isometry3f* target_from_camera) {
  return DepthToCloud(intrinsics).convert(depth, points, target_from_camera);
}

std::size_t depthToCloud(const cv::Mat& depth, const CameraIntrinsics& intrinsics,
                         pcl::PointCloud<pcl::PointXYZ>& cloud,
                         const Eigen::Isometry3f* target_from_camera) {
  return DepthToCloud(intrinsics).convert(depth, cloud, target_from_camera);
}

}  // namespace graspldm_ros::perception

#include "graspldm_ros/ros/cloud_conversions.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include <sensor_msgs/point_cloud2_iterator.h>

namespace graspldm_ros {
namespace conversions {

sensor_msgs::PointCloud2 toPointCloud2(const Eigen::Matrix3Xf& points,
                                       const std_msgs::Header& header) {
  sensor_msgs::PointCloud2 cloud;
  cloud.header = header;
  sensor_msgs::PointCloud2Modifier modifier(cloud);
  modifier.setPointCloud2FieldsByString(1, "xyz");
  modifier.resize(static_cast<std::size_t>(points.cols()));
  cloud.height = 1;
  cloud.width = static_cast<uint32_t>(points.cols());
  cloud.is_dense = points.allFinite();
  // setPointCloud2FieldsByString("xyz") pads each point to 16 bytes.
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    std::memcpy(&cloud.data[static_cast<std::size_t>(i) * cloud.point_step], points.col(i).data(),
                3 * sizeof(float));
  }
  return cloud;
}

namespace {

constexpr bool kHostIsBigEndian = __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__;

/// Size in bytes of a PointField datatype; 0 for a number that is not one.
std::size_t datatypeSize(uint8_t datatype) {
  switch (datatype) {
    case sensor_msgs::PointField::INT8:
    case sensor_msgs::PointField::UINT8:
      return 1;
    case sensor_msgs::PointField::INT16:
    case sensor_msgs::PointField::UINT16:
      return 2;
    case sensor_msgs::PointField::INT32:
    case sensor_msgs::PointField::UINT32:
    case sensor_msgs::PointField::FLOAT32:
      return 4;
    case sensor_msgs::PointField::FLOAT64:
      return 8;
    default:
      return 0;
  }
}

struct FieldReader {
  std::size_t offset = 0;
  uint8_t datatype = 0;
  bool swap = false;

  double read(const uint8_t* point) const {
    uint8_t bytes[8];
    const std::size_t size = datatype == sensor_msgs::PointField::FLOAT32 ? 4 : 8;
    std::memcpy(bytes, point + offset, size);
    if (swap) std::reverse(bytes, bytes + size);
    if (size == 4) {
      float value;
      std::memcpy(&value, bytes, sizeof value);
      return value;
    }
    double value;
    std::memcpy(&value, bytes, sizeof value);
    return value;
  }
};

/// The reader for field `name`, or the problem with it (empty reader offset when none).
std::string findField(const sensor_msgs::PointCloud2& cloud, const std::string& name,
                      FieldReader& reader) {
  int found = 0;
  for (const auto& field : cloud.fields) {
    if (field.name != name) continue;
    ++found;
    const std::size_t size = datatypeSize(field.datatype);
    if (size == 0) {
      return "field '" + name + "' has datatype " + std::to_string(field.datatype) +
             ", which is not a sensor_msgs/PointField type";
    }
    if (field.datatype != sensor_msgs::PointField::FLOAT32 &&
        field.datatype != sensor_msgs::PointField::FLOAT64) {
      return "field '" + name + "' is not float32 or float64 (datatype " +
             std::to_string(field.datatype) + ")";
    }
    if (field.count < 1) return "field '" + name + "' has count 0";
    // 64-bit sums: offset and count are 32-bit and may be anything.
    const std::uint64_t end =
        static_cast<std::uint64_t>(field.offset) + static_cast<std::uint64_t>(size) * field.count;
    if (end > cloud.point_step) {
      return "field '" + name + "' (offset " + std::to_string(field.offset) + ", " +
             std::to_string(size * field.count) + " bytes) ends past point_step " +
             std::to_string(cloud.point_step);
    }
    reader = FieldReader{field.offset, field.datatype,
                         static_cast<bool>(cloud.is_bigendian) != kHostIsBigEndian};
  }
  if (found == 0) return "point cloud has no '" + name + "' field";
  if (found > 1) return "point cloud has " + std::to_string(found) + " '" + name + "' fields";
  return {};
}

std::string layoutProblem(const sensor_msgs::PointCloud2& cloud, const CloudLimits& limits,
                          FieldReader (&readers)[3]) {
  const std::uint64_t count = static_cast<std::uint64_t>(cloud.width) * cloud.height;
  if (count > limits.max_points) {
    return "cloud has " + std::to_string(count) + " points (" + std::to_string(cloud.width) +
           " x " + std::to_string(cloud.height) + "), more than the limit of " +
           std::to_string(limits.max_points);
  }
  if (count == 0) return {};
  if (cloud.point_step == 0) return "point_step is 0";
  const char* names[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    if (std::string why = findField(cloud, names[i], readers[i]); !why.empty()) return why;
  }
  const std::uint64_t row_bytes = static_cast<std::uint64_t>(cloud.width) * cloud.point_step;
  if (cloud.row_step < row_bytes) {
    return "row_step " + std::to_string(cloud.row_step) +
           " is less than width x point_step = " + std::to_string(row_bytes);
  }
  const std::uint64_t expected = static_cast<std::uint64_t>(cloud.row_step) * cloud.height;
  if (cloud.data.size() != expected) {
    return "data has " + std::to_string(cloud.data.size()) +
           " bytes, row_step x height = " + std::to_string(expected);
  }
  return {};
}

}  // namespace

std::string cloudLayoutProblem(const sensor_msgs::PointCloud2& cloud, const CloudLimits& limits) {
  FieldReader readers[3];
  return layoutProblem(cloud, limits, readers);
}

Eigen::Matrix3Xf fromPointCloud2(const sensor_msgs::PointCloud2& cloud, const CloudLimits& limits) {
  FieldReader readers[3];
  if (const std::string why = layoutProblem(cloud, limits, readers); !why.empty()) {
    throw CloudError(why);
  }
  const std::size_t count = static_cast<std::size_t>(cloud.width) * cloud.height;
  if (count == 0) return Eigen::Matrix3Xf(3, 0);
  Eigen::Matrix3Xf points(3, static_cast<Eigen::Index>(count));
  Eigen::Index kept = 0;
  for (uint32_t row = 0; row < cloud.height; ++row) {
    const uint8_t* row_data = cloud.data.data() + static_cast<std::size_t>(row) * cloud.row_step;
    for (uint32_t col = 0; col < cloud.width; ++col) {
      const uint8_t* point = row_data + static_cast<std::size_t>(col) * cloud.point_step;
      const double x = readers[0].read(point), y = readers[1].read(point),
                   z = readers[2].read(point);
      if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z))) continue;
      // The range test runs on the values as stored: a float64 beyond float's range would
      // otherwise become inf and be dropped without a word.
      if (std::max({std::abs(x), std::abs(y), std::abs(z)}) > limits.max_range) {
        char buffer[200];
        std::snprintf(buffer, sizeof buffer,
                      "point %zu (row %u, column %u) at (%.3g, %.3g, %.3g) lies beyond the limit "
                      "of %.0f m from the frame's origin",
                      static_cast<std::size_t>(row) * cloud.width + col, row, col, x, y, z,
                      limits.max_range);
        throw CloudError(buffer);
      }
      points.col(kept++) = Eigen::Vector3d(x, y, z).cast<float>();
    }
  }
  points.conservativeResize(3, kept);
  return points;
}

}  // namespace conversions
}  // namespace graspldm_ros

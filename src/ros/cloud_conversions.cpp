#include "graspldm_ros/ros/cloud_conversions.h"

#include <cmath>
#include <cstring>
#include <stdexcept>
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

struct FieldReader {
  uint32_t offset = 0;
  uint8_t datatype = 0;
  double read(const uint8_t* point) const {
    if (datatype == sensor_msgs::PointField::FLOAT32) {
      float value;
      std::memcpy(&value, point + offset, sizeof(value));
      return value;
    }
    double value;
    std::memcpy(&value, point + offset, sizeof(value));
    return value;
  }
};

FieldReader findField(const sensor_msgs::PointCloud2& cloud, const std::string& name) {
  for (const auto& field : cloud.fields) {
    if (field.name != name) continue;
    if (field.datatype != sensor_msgs::PointField::FLOAT32 &&
        field.datatype != sensor_msgs::PointField::FLOAT64) {
      throw std::invalid_argument("point cloud field '" + name + "' is not float32 or float64");
    }
    return FieldReader{field.offset, field.datatype};
  }
  throw std::invalid_argument("point cloud has no '" + name + "' field");
}

}  // namespace

Eigen::Matrix3Xf fromPointCloud2(const sensor_msgs::PointCloud2& cloud) {
  const std::size_t count = static_cast<std::size_t>(cloud.width) * cloud.height;
  if (count == 0) return Eigen::Matrix3Xf(3, 0);
  const FieldReader x = findField(cloud, "x"), y = findField(cloud, "y"), z = findField(cloud, "z");
  if (cloud.row_step < static_cast<std::size_t>(cloud.width) * cloud.point_step ||
      cloud.data.size() < static_cast<std::size_t>(cloud.row_step) * cloud.height) {
    throw std::invalid_argument("point cloud data is shorter than width x height x point_step");
  }
  Eigen::Matrix3Xf points(3, static_cast<Eigen::Index>(count));
  Eigen::Index kept = 0;
  for (uint32_t row = 0; row < cloud.height; ++row) {
    const uint8_t* row_data = cloud.data.data() + static_cast<std::size_t>(row) * cloud.row_step;
    for (uint32_t col = 0; col < cloud.width; ++col) {
      const uint8_t* point = row_data + static_cast<std::size_t>(col) * cloud.point_step;
      const Eigen::Vector3f p(static_cast<float>(x.read(point)), static_cast<float>(y.read(point)),
                              static_cast<float>(z.read(point)));
      if (p.allFinite()) points.col(kept++) = p;
    }
  }
  points.conservativeResize(3, kept);
  return points;
}

}  // namespace conversions
}  // namespace graspldm_ros

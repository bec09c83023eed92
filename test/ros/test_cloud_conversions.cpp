// PointCloud2 ↔ Eigen on clouds shaped like real sensor output: organised with NaNs, float64
// fields, padded point steps, and malformed messages.
#include <cmath>

#include <gtest/gtest.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include "graspldm_ros/ros/cloud_conversions.h"

namespace conv = graspldm_ros::conversions;

TEST(CloudConversions, RoundTripDropsNaNs) {
  Eigen::Matrix3Xf points(3, 4);
  points << 0.1f, 0.2f, NAN, 0.4f,  //
      1.0f, 2.0f, 3.0f, 4.0f,       //
      -1.0f, -2.0f, -3.0f, -4.0f;
  std_msgs::Header header;
  header.frame_id = "world";
  const sensor_msgs::PointCloud2 cloud = conv::toPointCloud2(points, header);
  EXPECT_EQ(cloud.width, 4u);
  EXPECT_EQ(cloud.height, 1u);
  EXPECT_FALSE(cloud.is_dense);
  EXPECT_EQ(cloud.header.frame_id, "world");
  const Eigen::Matrix3Xf back = conv::fromPointCloud2(cloud);
  ASSERT_EQ(back.cols(), 3);
  EXPECT_EQ(back.col(0), points.col(0));
  EXPECT_EQ(back.col(1), points.col(1));
  EXPECT_EQ(back.col(2), points.col(3));
}

TEST(CloudConversions, ReadsOrganisedFloat64CloudsWithExtraFields) {
  sensor_msgs::PointCloud2 cloud;
  sensor_msgs::PointCloud2Modifier modifier(cloud);
  modifier.setPointCloud2Fields(4, "x", 1, sensor_msgs::PointField::FLOAT64, "y", 1,
                                sensor_msgs::PointField::FLOAT64, "z", 1,
                                sensor_msgs::PointField::FLOAT64, "intensity", 1,
                                sensor_msgs::PointField::FLOAT32);
  cloud.height = 2;
  cloud.width = 3;
  cloud.row_step = cloud.width * cloud.point_step;
  cloud.data.resize(cloud.row_step * cloud.height);
  sensor_msgs::PointCloud2Iterator<double> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
  for (int i = 0; i < 6; ++i, ++x, ++y, ++z) {
    *x = i;
    *y = 2 * i;
    *z = i == 4 ? std::nan("") : 0.5;
  }
  const Eigen::Matrix3Xf points = conv::fromPointCloud2(cloud);
  ASSERT_EQ(points.cols(), 5);
  EXPECT_FLOAT_EQ(points(0, 4), 5.0f);
  EXPECT_FLOAT_EQ(points(1, 4), 10.0f);
}

TEST(CloudConversions, MalformedCloudsAreRejected) {
  sensor_msgs::PointCloud2 no_z;
  sensor_msgs::PointCloud2Modifier modifier(no_z);
  modifier.setPointCloud2Fields(2, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1,
                                sensor_msgs::PointField::FLOAT32);
  modifier.resize(2);
  EXPECT_THROW(conv::fromPointCloud2(no_z), std::invalid_argument);

  sensor_msgs::PointCloud2 truncated = conv::toPointCloud2(Eigen::Matrix3Xf::Zero(3, 10), {});
  truncated.data.resize(truncated.data.size() / 2);
  EXPECT_THROW(conv::fromPointCloud2(truncated), std::invalid_argument);

  EXPECT_EQ(conv::fromPointCloud2(sensor_msgs::PointCloud2()).cols(), 0);
}

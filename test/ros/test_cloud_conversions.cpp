// PointCloud2 ↔ Eigen on clouds shaped like real sensor output: organised with NaNs, float64
// fields, padded point steps, and malformed messages.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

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
  modifier.setPointCloud2Fields(
      4, "x", 1, sensor_msgs::PointField::FLOAT64, "y", 1, sensor_msgs::PointField::FLOAT64, "z", 1,
      sensor_msgs::PointField::FLOAT64, "intensity", 1, sensor_msgs::PointField::FLOAT32);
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

namespace {

sensor_msgs::PointField field(const std::string& name, uint32_t offset, uint8_t datatype,
                              uint32_t count = 1) {
  sensor_msgs::PointField f;
  f.name = name;
  f.offset = offset;
  f.datatype = datatype;
  f.count = count;
  return f;
}

/// x, y, z float32 at 0, 4, 8 with the given point step; data sized to match.
sensor_msgs::PointCloud2 xyzCloud(uint32_t width, uint32_t point_step = 16) {
  sensor_msgs::PointCloud2 cloud;
  cloud.height = 1;
  cloud.width = width;
  cloud.fields = {field("x", 0, sensor_msgs::PointField::FLOAT32),
                  field("y", 4, sensor_msgs::PointField::FLOAT32),
                  field("z", 8, sensor_msgs::PointField::FLOAT32)};
  cloud.point_step = point_step;
  cloud.row_step = width * point_step;
  cloud.data.assign(static_cast<std::size_t>(cloud.row_step), 0);
  return cloud;
}

/// The CloudError message of reading `cloud` ("" when it reads).
std::string readError(const sensor_msgs::PointCloud2& cloud, conv::CloudLimits limits = {}) {
  try {
    conv::fromPointCloud2(cloud, limits);
  } catch (const conv::CloudError& e) {
    EXPECT_EQ(conv::cloudLayoutProblem(cloud, limits).empty(),
              std::string(e.what()).find("beyond the limit") != std::string::npos)
        << "the layout check and the reader disagree: " << e.what();
    return e.what();
  }
  return {};
}

}  // namespace

TEST(CloudReader, LayoutsThatDoNotMatchTheDataAreRefusedBeforeAnyRead) {
  // The request that crashed generator_node: 1000 points, point_step 0, no data.
  sensor_msgs::PointCloud2 zero_step = xyzCloud(1000);
  zero_step.point_step = 0;
  zero_step.row_step = 0;
  zero_step.data.clear();
  EXPECT_EQ(readError(zero_step), "point_step is 0");

  sensor_msgs::PointCloud2 huge_offset = xyzCloud(10);
  huge_offset.fields[0].offset = 0x7FFFFFF0u;
  EXPECT_NE(
      readError(huge_offset).find("field 'x' (offset 2147483632, 4 bytes) ends past point_step 16"),
      std::string::npos);

  sensor_msgs::PointCloud2 past_step = xyzCloud(10);
  past_step.fields[2] = field("z", 4096, sensor_msgs::PointField::FLOAT64);
  EXPECT_NE(readError(past_step).find("'z'"), std::string::npos);

  sensor_msgs::PointCloud2 overhang = xyzCloud(10);  // a float64 at 12 needs 20 bytes of 16
  overhang.fields[2] = field("z", 12, sensor_msgs::PointField::FLOAT64);
  EXPECT_NE(readError(overhang).find("ends past point_step"), std::string::npos);

  sensor_msgs::PointCloud2 counted = xyzCloud(10);  // count 2 × float32 at 8 ends at 16: fine
  counted.fields[2].count = 2;
  EXPECT_EQ(readError(counted), "");
  counted.fields[2].count = 3;
  EXPECT_NE(readError(counted).find("ends past point_step"), std::string::npos);
  counted.fields[2].count = 0;
  EXPECT_EQ(readError(counted), "field 'z' has count 0");

  sensor_msgs::PointCloud2 short_rows = xyzCloud(10);
  short_rows.row_step = 100;
  EXPECT_EQ(readError(short_rows), "row_step 100 is less than width x point_step = 160");

  sensor_msgs::PointCloud2 short_data = xyzCloud(10);
  short_data.data.resize(159);
  EXPECT_EQ(readError(short_data), "data has 159 bytes, row_step x height = 160");
  sensor_msgs::PointCloud2 long_data = xyzCloud(10);
  long_data.data.resize(161);
  EXPECT_EQ(readError(long_data), "data has 161 bytes, row_step x height = 160");

  // width × height wraps in 32 bits (65536² = 2³²): must not look like an empty cloud.
  sensor_msgs::PointCloud2 wrapping = xyzCloud(0);
  wrapping.width = 65536;
  wrapping.height = 65536;
  EXPECT_NE(readError(wrapping).find("4294967296 points"), std::string::npos);
}

TEST(CloudReader, FieldsMustBeThereOnceAsFloats) {
  sensor_msgs::PointCloud2 twice = xyzCloud(4);
  twice.fields.push_back(field("x", 12, sensor_msgs::PointField::FLOAT32));
  EXPECT_EQ(readError(twice), "point cloud has 2 'x' fields");

  sensor_msgs::PointCloud2 none = xyzCloud(4);
  none.fields.erase(none.fields.begin() + 1);
  EXPECT_EQ(readError(none), "point cloud has no 'y' field");

  sensor_msgs::PointCloud2 bogus = xyzCloud(4);
  bogus.fields[0].datatype = 42;
  EXPECT_EQ(readError(bogus),
            "field 'x' has datatype 42, which is not a sensor_msgs/PointField type");

  sensor_msgs::PointCloud2 integer = xyzCloud(4);
  integer.fields[1].datatype = sensor_msgs::PointField::INT32;
  EXPECT_EQ(readError(integer), "field 'y' is not float32 or float64 (datatype 5)");
}

TEST(CloudReader, BigEndianDataIsConverted) {
  Eigen::Matrix3Xf points(3, 2);
  points << 0.25f, -1.5f,  //
      2.0f, 3.125f,        //
      0.5f, 7.0f;
  sensor_msgs::PointCloud2 cloud = conv::toPointCloud2(points, {});
  for (std::size_t i = 0; i + 4 <= cloud.data.size(); i += 4) {
    std::reverse(cloud.data.begin() + static_cast<long>(i),
                 cloud.data.begin() + static_cast<long>(i) + 4);
  }
  cloud.is_bigendian = true;
  const Eigen::Matrix3Xf back = conv::fromPointCloud2(cloud);
  ASSERT_EQ(back.cols(), 2);
  EXPECT_EQ(back, points);
  cloud.is_bigendian = false;  // the same bytes read the wrong way are other numbers
  EXPECT_FALSE(conv::fromPointCloud2(cloud).isApprox(points));
}

TEST(CloudReader, PointsBeyondTheRangeAndCloudsBeyondTheSizeAreRefused) {
  Eigen::Matrix3Xf points = Eigen::Matrix3Xf::Constant(3, 5, 0.1f);
  points(1, 3) = 1e20f;  // finite, but no sensor sees it
  EXPECT_NE(
      readError(conv::toPointCloud2(points, {}))
          .find("point 3 (row 0, column 3) at (0.1, 1e+20, 0.1) lies beyond the limit of 100 m"),
      std::string::npos);

  // float64 beyond float's range would become inf and silently vanish: refused as well.
  sensor_msgs::PointCloud2 wide;
  sensor_msgs::PointCloud2Modifier modifier(wide);
  modifier.setPointCloud2Fields(3, "x", 1, sensor_msgs::PointField::FLOAT64, "y", 1,
                                sensor_msgs::PointField::FLOAT64, "z", 1,
                                sensor_msgs::PointField::FLOAT64);
  modifier.resize(1);
  sensor_msgs::PointCloud2Iterator<double> x(wide, "x");
  *x = 1e300;
  EXPECT_NE(readError(wide).find("beyond the limit"), std::string::npos);

  conv::CloudLimits limits;
  limits.max_range = 200.0;
  points(1, 3) = 150.0f;
  EXPECT_EQ(readError(conv::toPointCloud2(points, {}), limits), "");
  limits.max_points = 4;
  EXPECT_EQ(readError(conv::toPointCloud2(points, {}), limits),
            "cloud has 5 points (5 x 1), more than the limit of 4");
}

// Valid clouds with 0–3 random mutations of their layout and random bytes: every one either
// reads (finite points within range, no more than given) or throws CloudError; the sanitizer
// build of this test turns any stray read into a failure.
TEST(CloudReader, RandomLayoutsNeverReadOutOfBounds) {
  std::mt19937 rng(7);
  auto pick = [&](std::initializer_list<uint32_t> values) {
    return *(values.begin() +
             std::uniform_int_distribution<std::size_t>(0, values.size() - 1)(rng));
  };
  int read = 0, refused = 0;
  for (int i = 0; i < 10000; ++i) {
    sensor_msgs::PointCloud2 cloud = xyzCloud(pick({1, 2, 7, 100}), pick({12, 16, 24}));
    cloud.height = pick({1, 1, 3});
    cloud.row_step = cloud.width * cloud.point_step;
    cloud.is_bigendian = rng() % 2;
    const int mutations = static_cast<int>(rng() % 4);
    for (int m = 0; m < mutations; ++m) {
      switch (rng() % 9) {
        case 0:
          cloud.width = pick({0, 65536, 0xFFFFFFFFu});
          break;
        case 1:
          cloud.height = pick({0, 65536, 0xFFFFFFFFu});
          break;
        case 2:
          cloud.point_step = pick({0, 1, 4, 8, 0xFFFFFFFFu});
          break;
        case 3:
          cloud.row_step = pick({0, 1, 15, 0xFFFFFFFFu});
          break;
        case 4:
          cloud.fields[rng() % 3].offset = pick({1, 9, 13, 4096, 0x7FFFFFF0u, 0xFFFFFFFFu});
          break;
        case 5:
          cloud.fields[rng() % 3].datatype = static_cast<uint8_t>(pick({0, 1, 5, 8, 9, 200}));
          break;
        case 6:
          cloud.fields[rng() % 3].count = pick({0, 2, 0x40000000u, 0xFFFFFFFFu});
          break;
        case 7:
          cloud.fields[rng() % 3].name = pick({0, 1}) ? "x" : "w";
          break;
        default:
          cloud.data.resize(pick({0, 1, 15, 16, 4096}));
          break;
      }
    }
    if (cloud.data.size() == static_cast<std::size_t>(cloud.row_step) * cloud.height ||
        rng() % 4 == 0) {
      cloud.data.resize(std::min<std::size_t>(std::size_t{cloud.row_step} * cloud.height, 1 << 14));
    }
    for (auto& b : cloud.data) b = static_cast<uint8_t>(rng() % 8 == 0 ? rng() : rng() % 4 + 60);
    try {
      const Eigen::Matrix3Xf points = conv::fromPointCloud2(cloud);
      ASSERT_TRUE(points.allFinite());
      ASSERT_LE(points.cols(), static_cast<Eigen::Index>(std::size_t{cloud.width} * cloud.height));
      if (points.cols() > 0) {
        ASSERT_LE(points.cwiseAbs().maxCoeff(), 100.0f);
      }
      ++read;
    } catch (const conv::CloudError&) {
      ++refused;
    }
  }
  EXPECT_GT(read, 1000);
  EXPECT_GT(refused, 2500);
}

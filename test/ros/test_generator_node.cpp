// rostest: generator_node's ~generate_grasps — a cloud in, ranked grasps out on the service, on
// ~grasps and as ~grasp_markers; object_id from a DetectedObjects published here; poses in
// another tf frame; and bad requests answered with success = false and a reason.
// Skips (with the path) while the trained model is absent (generator_node.test).
#include <cmath>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <ros/ros.h>
#include <visualization_msgs/MarkerArray.h>

#include "graspldm_ros/DetectedObjects.h"
#include "graspldm_ros/GenerateGrasps.h"
#include "graspldm_ros/ros/cloud_conversions.h"
#include "graspldm_ros/ros/grasp_msg_conversions.h"
#include "../support/box_cloud.h"
#include "../support/model_dir.h"

namespace conv = graspldm_ros::conversions;

namespace {

/// Visible faces of a 6 × 4 × 10 cm box standing at (0.1, 0.05) on the table, in `frame`.
sensor_msgs::PointCloud2 boxCloud(const std::string& frame = "world") {
  const Eigen::Matrix3Xf m = graspldm_ros::test_support::tableBoxCloud();
  std_msgs::Header header;
  header.frame_id = frame;
  return conv::toPointCloud2(m, header);
}

class GeneratorNodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_dir_ = graspldm_ros::test_support::modelParam();
    const std::string missing = graspldm_ros::test_support::missingModelReason(model_dir_);
    if (!missing.empty()) GTEST_SKIP() << missing;
    client_ = nh_.serviceClient<graspldm_ros::GenerateGrasps>("/generator/generate_grasps");
    ASSERT_TRUE(client_.waitForExistence(ros::Duration(60.0))) << "service did not come up";
    markers_sub_ =
        nh_.subscribe("/generator/grasp_markers", 1, &GeneratorNodeTest::onMarkers, this);
    grasps_sub_ = nh_.subscribe("/generator/grasps", 1, &GeneratorNodeTest::onGrasps, this);
  }

  graspldm_ros::GenerateGrasps request(const sensor_msgs::PointCloud2& cloud, int n = 20) {
    graspldm_ros::GenerateGrasps srv;
    srv.request.cloud = cloud;
    srv.request.object_id = -1;
    srv.request.num_grasps = n;
    srv.request.seed = 5;
    return srv;
  }

  void onMarkers(const visualization_msgs::MarkerArrayConstPtr& m) { markers_ = m; }
  void onGrasps(const graspldm_ros::GraspArrayConstPtr& g) { grasps_ = g; }

  /// Waits (the AsyncSpinner delivers messages) until `done` or 10 s.
  template <typename F>
  bool spinUntil(F done) {
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(10.0);
    while (!done() && ros::WallTime::now() < deadline) ros::WallDuration(0.02).sleep();
    return done();
  }

  ros::NodeHandle nh_;
  ros::ServiceClient client_;
  ros::Subscriber markers_sub_, grasps_sub_;
  visualization_msgs::MarkerArrayConstPtr markers_;
  graspldm_ros::GraspArrayConstPtr grasps_;
  std::string model_dir_;
};

TEST_F(GeneratorNodeTest, CloudGivesRankedGraspsTopicAndMarkers) {
  graspldm_ros::GenerateGrasps srv = request(boxCloud(), 20);
  ASSERT_TRUE(client_.call(srv));
  ASSERT_TRUE(srv.response.success) << srv.response.message;
  const auto& array = srv.response.grasps;
  EXPECT_EQ(array.header.frame_id, "world");
  EXPECT_EQ(array.grasps.size(), 20u);
  EXPECT_EQ(array.quality_names.size(), 5u);
  EXPECT_FALSE(array.gripper.empty());
  EXPECT_GT(srv.response.generation_time, 0.0f);
  for (std::size_t i = 0; i < array.grasps.size(); ++i) {
    if (i > 0) {
      EXPECT_GE(array.grasps[i - 1].confidence, array.grasps[i].confidence);
    }
    EXPECT_EQ(array.grasps[i].qualities.size(), array.quality_names.size());
  }
  EXPECT_NE(srv.response.message.find("seed 5"), std::string::npos) << srv.response.message;

  ASSERT_TRUE(spinUntil([&] { return grasps_ && markers_ && grasps_->grasps.size() == 20; }));
  EXPECT_EQ(grasps_->header.frame_id, "world");
  ASSERT_EQ(markers_->markers.size(), 21u);  // DELETEALL + one per grasp
  EXPECT_EQ(markers_->markers[0].action, visualization_msgs::Marker::DELETEALL);
  const auto& best = markers_->markers[1];
  EXPECT_EQ(best.type, visualization_msgs::Marker::LINE_LIST);
  EXPECT_EQ(best.points.size(), 8u);  // stem, palm, two fingers
  EXPECT_EQ(best.header.frame_id, "world");
  // Colour runs red → green with confidence: the best is at least as green as the worst.
  EXPECT_GE(best.color.g, markers_->markers.back().color.g);
}

TEST_F(GeneratorNodeTest, TargetFrameTransformsTheSameGrasps) {
  graspldm_ros::GenerateGrasps world = request(boxCloud(), 10);
  graspldm_ros::GenerateGrasps camera = world;
  camera.request.target_frame = "camera";
  ASSERT_TRUE(client_.call(world));
  ASSERT_TRUE(client_.call(camera));
  ASSERT_TRUE(world.response.success) << world.response.message;
  ASSERT_TRUE(camera.response.success) << camera.response.message;
  EXPECT_EQ(camera.response.grasps.header.frame_id, "camera");
  ASSERT_EQ(world.response.grasps.grasps.size(), camera.response.grasps.grasps.size());
  // camera = world shifted 1 m along x and turned 90° about z (generator_node.test).
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  world_from_camera.translation() = Eigen::Vector3d(1, 0, 0);
  world_from_camera.linear() =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (std::size_t i = 0; i < world.response.grasps.grasps.size(); ++i) {
    const Eigen::Isometry3d in_world = conv::fromPoseMsg(world.response.grasps.grasps[i].pose);
    const Eigen::Isometry3d in_camera = conv::fromPoseMsg(camera.response.grasps.grasps[i].pose);
    EXPECT_TRUE((world_from_camera * in_camera).isApprox(in_world, 1e-4)) << i;
  }
  // A cloud given in the camera frame is generated there and returned in the world frame.
  graspldm_ros::GenerateGrasps from_camera = request(boxCloud("camera"), 10);
  from_camera.request.target_frame = "world";
  ASSERT_TRUE(client_.call(from_camera));
  ASSERT_TRUE(from_camera.response.success) << from_camera.response.message;
  EXPECT_EQ(from_camera.response.grasps.header.frame_id, "world");
}

TEST_F(GeneratorNodeTest, ObjectIdUsesTheLatestDetectedObjects) {
  ros::Publisher pub =
      nh_.advertise<graspldm_ros::DetectedObjects>("/perception_node/objects", 1, true);
  graspldm_ros::DetectedObjects objects;
  objects.header.frame_id = "world";
  objects.table_found = true;
  objects.table_plane = {0.0f, 0.0f, 1.0f, 0.0f};
  for (int id : {0, 1}) {
    graspldm_ros::DetectedObject o;
    o.id = id;
    o.cloud = boxCloud();
    objects.objects.push_back(o);
  }
  pub.publish(objects);

  graspldm_ros::GenerateGrasps srv;
  srv.request.object_id = 1;
  srv.request.num_grasps = 10;
  srv.request.filter_collisions = true;  // no scene cloud: the object's own cloud + the table
  // The node may not have the message yet: retry for a few seconds.
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(10.0);
  do {
    ASSERT_TRUE(client_.call(srv));
    if (srv.response.success) break;
    ros::WallDuration(0.2).sleep();
  } while (ros::WallTime::now() < deadline);
  ASSERT_TRUE(srv.response.success) << srv.response.message;
  EXPECT_EQ(srv.response.grasps.header.frame_id, "world");
  EXPECT_LE(srv.response.grasps.grasps.size(), 10u);
  EXPECT_NE(srv.response.message.find("the table"), std::string::npos) << srv.response.message;

  graspldm_ros::GenerateGrasps unknown;
  unknown.request.object_id = 7;
  ASSERT_TRUE(client_.call(unknown));
  EXPECT_FALSE(unknown.response.success);
  EXPECT_NE(unknown.response.message.find("id 7"), std::string::npos) << unknown.response.message;
  EXPECT_NE(unknown.response.message.find("0, 1"), std::string::npos) << unknown.response.message;
}

TEST_F(GeneratorNodeTest, BadRequestsAreAnsweredWithAReason) {
  graspldm_ros::GenerateGrasps empty;
  empty.request.object_id = -1;
  ASSERT_TRUE(client_.call(empty));
  EXPECT_FALSE(empty.response.success);
  EXPECT_NE(empty.response.message.find("empty cloud"), std::string::npos)
      << empty.response.message;

  Eigen::Matrix3Xf nan(3, 200);
  nan.setConstant(std::numeric_limits<float>::quiet_NaN());
  std_msgs::Header header;
  header.frame_id = "world";
  graspldm_ros::GenerateGrasps nan_only = request(conv::toPointCloud2(nan, header));
  ASSERT_TRUE(client_.call(nan_only));
  EXPECT_FALSE(nan_only.response.success);
  EXPECT_NE(nan_only.response.message.find("no finite points"), std::string::npos)
      << nan_only.response.message;

  graspldm_ros::GenerateGrasps frame = request(boxCloud());
  frame.request.target_frame = "no_such_frame";
  ASSERT_TRUE(client_.call(frame));
  EXPECT_FALSE(frame.response.success);
  EXPECT_NE(frame.response.message.find("no_such_frame"), std::string::npos)
      << frame.response.message;
  EXPECT_TRUE(frame.response.grasps.grasps.empty());
}

// The requests that crashed the node, returned NaN grasps as a success or ran for minutes: each
// is answered with success = false and a reason now, and the node keeps serving.
TEST_F(GeneratorNodeTest, HostileRequestsAreRefusedAndTheNodeKeepsServing) {
  auto field = [](const std::string& name, uint32_t offset, uint8_t datatype) {
    sensor_msgs::PointField f;
    f.name = name;
    f.offset = offset;
    f.datatype = datatype;
    f.count = 1;
    return f;
  };
  auto refused = [&](graspldm_ros::GenerateGrasps srv, const std::string& expected) {
    ASSERT_TRUE(client_.call(srv))
        << "no answer: the node died on a request expecting " << expected;
    EXPECT_FALSE(srv.response.success) << srv.response.message;
    EXPECT_NE(srv.response.message.find(expected), std::string::npos) << srv.response.message;
    EXPECT_TRUE(srv.response.grasps.grasps.empty());
    EXPECT_LE(srv.response.message.size(), 1100u);
  };

  // 1000 points, point_step 0, no data (a segfault before).
  graspldm_ros::GenerateGrasps zero_step = request(boxCloud());
  zero_step.request.cloud.height = 1;
  zero_step.request.cloud.width = 1000;
  zero_step.request.cloud.fields = {field("x", 0, 7), field("y", 4, 7), field("z", 8, 7)};
  zero_step.request.cloud.point_step = 0;
  zero_step.request.cloud.row_step = 0;
  zero_step.request.cloud.data.clear();
  refused(zero_step, "point_step is 0");

  graspldm_ros::GenerateGrasps huge_offset = request(boxCloud());
  huge_offset.request.cloud.fields[2].offset = 0x7FFFFFF0u;
  refused(huge_offset, "ends past point_step");

  graspldm_ros::GenerateGrasps past_step = request(boxCloud());
  past_step.request.cloud.fields[2] = field("z", 4096, sensor_msgs::PointField::FLOAT64);
  refused(past_step, "ends past point_step");

  // Finite but absurd coordinates gave 100 all-NaN grasps as a success.
  Eigen::Matrix3Xf far = graspldm_ros::test_support::tableBoxCloud() * 1e20f;
  std_msgs::Header header;
  header.frame_id = "world";
  refused(request(conv::toPointCloud2(far, header)), "beyond the limit of 100 m");

  // The big-endian flag is honoured: the same bytes read the other way are other numbers, and
  // here such absurd ones that the cloud is refused.
  graspldm_ros::GenerateGrasps big_endian = request(boxCloud());
  big_endian.request.cloud.is_bigendian = true;
  ASSERT_TRUE(client_.call(big_endian));
  EXPECT_FALSE(big_endian.response.success) << big_endian.response.message;

  graspldm_ros::GenerateGrasps rounds = request(boxCloud());
  rounds.request.sampling_rounds = 1000000;
  refused(rounds, "sampling_rounds 1000000 is above the limit of 16 (~max_sampling_rounds)");
  graspldm_ros::GenerateGrasps many = request(boxCloud());
  many.request.num_grasps = 1000000000;
  refused(many, "num_grasps 1000000000 is above the limit of 1000 (~max_grasps)");
  graspldm_ros::GenerateGrasps steps = request(boxCloud());
  steps.request.sampling_steps = 1000000;
  refused(steps, "sampling_steps 1000000 is above the limit of 100 (~max_sampling_steps)");
  graspldm_ros::GenerateGrasps negative = request(boxCloud());
  negative.request.num_grasps = -3;
  refused(negative, "num_grasps -3 is negative");
  graspldm_ros::GenerateGrasps nan_threshold = request(boxCloud());
  nan_threshold.request.confidence_threshold = std::numeric_limits<float>::quiet_NaN();
  refused(nan_threshold, "confidence_threshold nan is not in [0, 1]");

  // An echoed frame name does not make the reply grow with the request.
  graspldm_ros::GenerateGrasps long_frame = request(boxCloud());
  long_frame.request.target_frame = std::string(5000, 'f');
  refused(long_frame, "bytes cut]");

  // Still serving, and every grasp it returns is finite.
  graspldm_ros::GenerateGrasps good = request(boxCloud(), 10);
  ASSERT_TRUE(client_.call(good));
  ASSERT_TRUE(good.response.success) << good.response.message;
  for (const auto& g : good.response.grasps.grasps) {
    EXPECT_TRUE(std::isfinite(g.pose.position.x) && std::isfinite(g.width) &&
                std::isfinite(g.confidence));
  }
}

// One long request (1000 grasps x 16 rounds) does not hold a short one up for longer than
// ~busy_timeout (0.5 s in generator_node.test): the short one is answered "busy" at once and
// served as soon as the long one is done.
TEST_F(GeneratorNodeTest, ALongRequestDoesNotHoldOthersUpBeyondTheBusyTimeout) {
  graspldm_ros::GenerateGrasps long_request = request(boxCloud(), 1000);
  long_request.request.sampling_rounds = 16;
  bool long_ok = false;
  std::thread worker([&] { long_ok = client_.call(long_request); });
  ros::WallDuration(0.5).sleep();  // the long one holds the model now
  graspldm_ros::GenerateGrasps quick = request(boxCloud(), 5);
  ros::ServiceClient second =
      nh_.serviceClient<graspldm_ros::GenerateGrasps>("/generator/generate_grasps");
  const ros::WallTime start = ros::WallTime::now();
  ASSERT_TRUE(second.call(quick));
  const double waited = (ros::WallTime::now() - start).toSec();
  worker.join();
  ASSERT_TRUE(long_ok);
  if (!long_request.response.success) {
    // On a slow machine the long one may run out of its time budget instead; say so.
    EXPECT_NE(long_request.response.message.find("time budget"), std::string::npos)
        << long_request.response.message;
  }
  if (quick.response.success) {
    GTEST_SKIP() << "the long request finished within " << waited << " s; nothing to wait for";
  }
  EXPECT_NE(quick.response.message.find("busy"), std::string::npos) << quick.response.message;
  EXPECT_LT(waited, 2.0);
  graspldm_ros::GenerateGrasps again = request(boxCloud(), 5);
  ASSERT_TRUE(second.call(again));
  EXPECT_TRUE(again.response.success) << again.response.message;
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_generator_node");
  ros::AsyncSpinner spinner(1);  // the subscriptions fill while the test calls the service
  spinner.start();
  return RUN_ALL_TESTS();
}

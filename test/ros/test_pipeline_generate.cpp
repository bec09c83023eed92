// rostest (pipeline_generate.test): sim_world_node → perception_node → generator_node →
// evaluator_node. Grasps generated for a detected object come back in the requested frame, and
// most of the ten most confident succeed in the evaluator's Bullet trial on the world object
// the detection belongs to. Skips (with the path) while the trained model is absent.
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <ros/ros.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/transform_listener.h>

#include "graspldm_ros/DetectedObjects.h"
#include "graspldm_ros/EvaluateGrasps.h"
#include "graspldm_ros/GenerateGrasps.h"
#include "../support/model_dir.h"

namespace {

class PipelineTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_dir_ = graspldm_ros::test_support::modelParam();
    const std::string missing = graspldm_ros::test_support::missingModelReason(model_dir_);
    if (!missing.empty()) GTEST_SKIP() << missing;
    generate_ = nh_.serviceClient<graspldm_ros::GenerateGrasps>("/generator/generate_grasps");
    evaluate_ = nh_.serviceClient<graspldm_ros::EvaluateGrasps>("/evaluator/evaluate_grasps");
    ASSERT_TRUE(generate_.waitForExistence(ros::Duration(90.0))) << "generator did not come up";
    ASSERT_TRUE(evaluate_.waitForExistence(ros::Duration(30.0))) << "evaluator did not come up";
    objects_sub_ = nh_.subscribe("/perception_node/objects", 1, &PipelineTest::onObjects, this);
  }

  void onObjects(const graspldm_ros::DetectedObjectsConstPtr& msg) {
    if (!msg->objects.empty()) objects_ = msg;
  }

  ros::NodeHandle nh_;
  ros::ServiceClient generate_, evaluate_;
  ros::Subscriber objects_sub_;
  graspldm_ros::DetectedObjectsConstPtr objects_;
  std::string model_dir_;
};

TEST_F(PipelineTest, TopGraspsOfADetectedObjectSucceed) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(30.0);
  while (!objects_ && ros::WallTime::now() < deadline) ros::WallDuration(0.1).sleep();
  ASSERT_TRUE(objects_) << "perception_node published no object";
  const graspldm_ros::DetectedObjectsConstPtr objects = objects_;
  // The biggest cluster: the object itself, not a sliver of it.
  const graspldm_ros::DetectedObject* target = &objects->objects.front();
  for (const auto& o : objects->objects) {
    if (o.cloud.width * o.cloud.height > target->cloud.width * target->cloud.height) target = &o;
  }

  graspldm_ros::GenerateGrasps srv;
  srv.request.object_id = target->id;
  srv.request.num_grasps = 50;
  srv.request.seed = 1;
  srv.request.target_frame = "world";
  srv.request.filter_collisions = true;
  // The generator looks object_id up in the latest DetectedObjects it received itself; its
  // subscription may connect after the message this test saw, so give it a few frames (2 Hz).
  const ros::WallTime seen_deadline = ros::WallTime::now() + ros::WallDuration(10.0);
  do {
    ASSERT_TRUE(generate_.call(srv));
    if (srv.response.success ||
        srv.response.message.find("no DetectedObjects arrived yet") == std::string::npos)
      break;
    ros::WallDuration(0.25).sleep();
  } while (ros::WallTime::now() < seen_deadline);
  ASSERT_TRUE(srv.response.success) << srv.response.message;
  const graspldm_ros::GraspArray& grasps = srv.response.grasps;
  EXPECT_EQ(grasps.header.frame_id, "world");
  ASSERT_GE(grasps.grasps.size(), 10u) << srv.response.message;

  // The same request in the camera frame comes back in that frame.
  graspldm_ros::GenerateGrasps in_camera = srv;
  in_camera.request.target_frame = "camera_depth_optical_frame";
  ASSERT_TRUE(generate_.call(in_camera));
  ASSERT_TRUE(in_camera.response.success) << in_camera.response.message;
  EXPECT_EQ(in_camera.response.grasps.header.frame_id, "camera_depth_optical_frame");

  // Which world object is it? The one whose frame is nearest the detection's centroid.
  std::vector<std::string> names;
  ASSERT_TRUE(ros::param::get("/sim_world/objects", names) && !names.empty());
  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer);
  std::string name;
  double best = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d centroid(target->centroid.x, target->centroid.y, target->centroid.z);
  for (const auto& n : names) {
    const Eigen::Isometry3d pose =
        tf2::transformToEigen(buffer.lookupTransform("world", n, ros::Time(0), ros::Duration(5.0)));
    const double d = (pose.translation() - centroid).head<2>().norm();
    if (d < best) {
      best = d;
      name = n;
    }
  }
  ASSERT_LT(best, 0.1) << "no world object near the detection";

  graspldm_ros::EvaluateGrasps eval;
  eval.request.object_name = name;
  eval.request.with_table = true;
  eval.request.run_physics = true;
  eval.request.grasps = grasps;
  eval.request.grasps.grasps.resize(10);  // the ten most confident
  // Tried fully open, as the pick pipeline executes them and the dataset was labelled: the
  // generated width is the predicted contact width, and a trial starting there puts a finger
  // into the object whenever it is a few mm short (docs/model.md).
  for (auto& g : eval.request.grasps.grasps) g.width = 0.08f;
  ASSERT_TRUE(evaluate_.call(eval));
  ASSERT_TRUE(eval.response.success) << eval.response.message;
  int successes = 0;
  for (const auto& r : eval.response.results) successes += r.success;
  EXPECT_GE(successes, 6) << eval.response.message << "; generator: " << srv.response.message;
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_pipeline_generate");
  ros::AsyncSpinner spinner(1);
  spinner.start();
  return RUN_ALL_TESTS();
}

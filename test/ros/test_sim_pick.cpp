// rostest (sim_pick.test): launch/sim_pick.launch end to end — sim_world_node, perception_node,
// generator_node and pick_executor_node run one short packed round. Checked from outside: the
// executor's ~status lines (round start, executed attempts, round end, the outcome line), and
// for every object reported picked, that the world no longer holds it (~remove_object refuses
// it). With expect_pick (the shipped model) at least one object must be picked; a test model
// only checks the plumbing. Skips (with the path) while the model directory is absent.
// With method planar (sim_pick_planar.test) planar_grasp_node serves the grasps in place of
// generator_node. With ~gripper (sim_pick_widowx.test, sim_pick_planar_widowx.test) the model,
// the generator (or planar node) and the executor must all be that gripper's, and the world must
// hold the object set sim_pick.launch picks for it.
#include <filesystem>
#include <fstream>
#include <mutex>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <ros/ros.h>
#include <std_msgs/String.h>

#include "graspldm_ros/RemoveObject.h"

namespace {

class SimPickTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ros::NodeHandle pnh("~");
    pnh.param<std::string>("model", model_dir_, "");
    pnh.param("expect_pick", expect_pick_, true);
    pnh.param("timeout", timeout_, 200.0);
    pnh.param<std::string>("method", method_, "ldm");
    pnh.param<std::string>("gripper", gripper_, "");
    pnh.param<std::string>("object_set", object_set_, "");
    const std::string model_file = method_ == "planar" ? "/config.yaml" : "/model.yaml";
    if (!std::filesystem::exists(model_dir_ + model_file)) {
      GTEST_SKIP() << "no trained model at '" << model_dir_
                   << "' (generator_node exits without one; models/panda is shipped by the lead)";
    }
    status_sub_ = nh_.subscribe("/pick_executor/status", 50, &SimPickTest::onStatus, this);
  }

  void onStatus(const std_msgs::String::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    lines_.push_back(msg->data);
  }

  /// Waits for the outcome line; returns all lines so far.
  std::vector<std::string> waitForDone(std::string& done_line) {
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_);
    while (ros::ok() && ros::WallTime::now() < deadline) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        for (const auto& line : lines_) {
          if (line.rfind("pick pipeline done:", 0) == 0) {
            done_line = line;
            return lines_;
          }
        }
      }
      ros::WallDuration(0.1).sleep();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    return lines_;
  }

  ros::NodeHandle nh_;
  ros::Subscriber status_sub_;
  std::mutex mutex_;
  std::vector<std::string> lines_;
  std::string model_dir_, method_;
  bool expect_pick_ = true;
  double timeout_ = 200.0;
  std::string gripper_, object_set_;
};

std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += "\n  " + l;
  return out;
}

/// The `gripper:` line of a model.yaml ("" when absent).
std::string modelGripper(const std::string& model_dir) {
  std::ifstream in(model_dir + "/model.yaml");
  std::string line;
  const std::regex re(R"(^gripper:\s*(\S+)\s*$)");
  std::smatch m;
  while (std::getline(in, line))
    if (std::regex_match(line, m, re)) return m[1];
  return "";
}

TEST_F(SimPickTest, EveryNodeUsesTheRequestedGripper) {
  if (gripper_.empty()) GTEST_SKIP() << "no ~gripper to check";
  // A planar network's folder names no gripper: the node that runs it does.
  const bool planar = method_ == "planar";
  if (!planar) {
    EXPECT_EQ(modelGripper(model_dir_), gripper_) << model_dir_;
  }
  ros::NodeHandle nh;
  std::string executor, source, object_set;
  EXPECT_TRUE(nh.getParam("/pick_executor/gripper", executor));
  EXPECT_TRUE(nh.getParam(planar ? "/planar_grasps/gripper" : "/generator_node/gripper", source));
  EXPECT_EQ(executor, gripper_);
  EXPECT_EQ(source, gripper_);
  EXPECT_TRUE(nh.getParam("/sim_world/object_set", object_set));
  if (!object_set_.empty()) {
    EXPECT_EQ(std::filesystem::path(object_set).filename(), object_set_) << object_set;
  }
}

TEST_F(SimPickTest, OneRoundPicksAndRemovesObjects) {
  std::string done;
  const std::vector<std::string> lines = waitForDone(done);
  ASSERT_FALSE(done.empty()) << "no outcome line within " << timeout_
                             << " s; status:" << joined(lines);

  // "pick pipeline done: 1 round(s), K/M objects picked in A attempt(s): GSR x %, DR y %"
  const std::regex done_re(
      R"(pick pipeline done: (\d+) round\(s\), (\d+)/(\d+) objects picked in (\d+) attempt\(s\): )"
      R"(GSR ([0-9.]+) %, DR ([0-9.]+) %)");
  std::smatch m;
  ASSERT_TRUE(std::regex_match(done, m, done_re)) << done;
  const int rounds = std::stoi(m[1]), picked = std::stoi(m[2]), placed = std::stoi(m[3]);
  const int attempts = std::stoi(m[4]);
  EXPECT_EQ(rounds, 1);
  // 3 requested; packed placement may drop one that does not fit.
  EXPECT_GE(placed, 1);
  EXPECT_LE(placed, 3);
  EXPECT_LE(picked, attempts);
  EXPECT_LE(attempts, 3) << "max_attempts is at most 3";

  // Every executed attempt has its line; the round has a start and an end.
  const std::regex attempt_re(R"(round 0 attempt (\d+): (success \((\S+)\)|failure) on .*)");
  const std::regex end_re(
      R"(round 0 ended \((cleared|consecutive_failures|no_grasp_found|attempt_limit)\): .*)");
  int attempt_lines = 0, end_lines = 0, start_lines = 0;
  std::vector<std::string> picked_names;
  for (const auto& line : lines) {
    if (std::regex_match(line, m, attempt_re)) {
      EXPECT_EQ(std::stoi(m[1]), attempt_lines) << line;
      ++attempt_lines;
      if (m[3].matched) picked_names.push_back(m[3]);
    } else if (std::regex_match(line, end_re)) {
      ++end_lines;
    } else if (line.find("round 0: " + std::to_string(placed) + " objects placed") == 0) {
      ++start_lines;
    }
  }
  EXPECT_EQ(start_lines, 1) << joined(lines);
  EXPECT_EQ(end_lines, 1) << joined(lines);
  EXPECT_EQ(attempt_lines, attempts) << joined(lines);
  EXPECT_EQ(static_cast<int>(picked_names.size()), picked) << joined(lines);
  if (attempts == 0) {
    EXPECT_NE(joined(lines).find("no grasp"), std::string::npos)
        << "a round without attempts must say why" << joined(lines);
  }

  // A picked object has left the world: removing it again is refused.
  ros::ServiceClient remove =
      nh_.serviceClient<graspldm_ros::RemoveObject>("/sim_world/remove_object");
  ASSERT_TRUE(remove.waitForExistence(ros::Duration(10.0)));
  for (const auto& name : picked_names) {
    graspldm_ros::RemoveObject srv;
    srv.request.name = name;
    ASSERT_TRUE(remove.call(srv));
    EXPECT_FALSE(srv.response.success)
        << name << " is still in the world: " << srv.response.message;
  }

  // The method's grasp service served the executor, the other one is not running.
  const bool planar = method_ == "planar";
  EXPECT_TRUE(ros::service::exists("/planar_grasps/detect_grasps", false) == planar);
  EXPECT_TRUE(ros::service::exists("/generator_node/generate_grasps", false) == !planar);

  if (expect_pick_) {
    EXPECT_GE(picked, 1) << "the shipped model picked nothing:" << joined(lines);
  }
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_sim_pick");
  ros::AsyncSpinner spinner(1);
  spinner.start();
  return RUN_ALL_TESTS();
}

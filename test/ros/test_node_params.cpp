// Strict ~ parameters: types are not converted behind the user's back and unknown names (typos)
// are reported with the known ones. Runs on XmlRpc values, without a ROS master.
#include "graspldm_ros/ros/node_params.h"
#include "graspldm_ros/ros/reply_text.h"

#include <gtest/gtest.h>

namespace gp = graspldm_ros::params;

namespace {

XmlRpc::XmlRpcValue parameters() {
  XmlRpc::XmlRpcValue v;
  v["threads"] = 2;
  v["temperature"] = 1;  // an int where a double is read: fine
  v["use_critic"] = std::string("no");
  v["model"] = std::string("models/panda");
  v["num_grasp"] = 30;  // typo of num_grasps
  v["camera"]["fx"] = 540.5;
  v["camera"]["fy"] = 540.5;
  v["camera"]["fz"] = 1.0;  // unknown, nested
  v["roots"][0] = std::string("/a");
  v["roots"][1] = 3;
  return v;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const gp::ParamError& e) {
    return e.what();
  }
  return {};
}

}  // namespace

TEST(NodeParams, TypesAreCheckedAndNothingIsConvertedSilently) {
  gp::ParamReader p(parameters(), "/generator");
  int threads = 1;
  EXPECT_TRUE(p.get("threads", threads));
  EXPECT_EQ(threads, 2);
  double temperature = 0.5;
  EXPECT_TRUE(p.get("temperature", temperature));
  EXPECT_DOUBLE_EQ(temperature, 1.0);
  double fx = 0;
  EXPECT_TRUE(p.get("camera/fx", fx));
  EXPECT_DOUBLE_EQ(fx, 540.5);
  int absent = 7;
  EXPECT_FALSE(p.get("not_set", absent));
  EXPECT_EQ(absent, 7);

  bool critic = true;
  EXPECT_EQ(errorOf([&] { p.get("use_critic", critic); }),
            "parameter /generator/use_critic must be a bool (true / false), got a string ('no')");
  EXPECT_TRUE(critic);
  EXPECT_EQ(errorOf([&] { p.get("camera/fy", threads); }),
            "parameter /generator/camera/fy must be an int, got a double (540.5)");
  std::string model;
  EXPECT_EQ(errorOf([&] { p.get("threads", model); }),
            "parameter /generator/threads must be a string, got an int (2)");
  std::vector<std::string> roots;
  EXPECT_EQ(errorOf([&] { p.get("roots", roots); }),
            "parameter /generator/roots[1] must be a string, got an int (3)");
  EXPECT_EQ(errorOf([&] { p.require("missing", model, "the model directory"); }),
            "/generator/missing is not set (the model directory)");
}

TEST(NodeParams, UnknownNamesAreReportedWithTheKnownOnes) {
  gp::ParamReader p(parameters(), "/generator");
  int threads = 1, n = 100;
  double fx = 0, fy = 0;
  std::string model;
  p.get("threads", threads);
  p.get("num_grasps", n);
  p.get("camera/fx", fx);
  p.get("camera/fy", fy);
  p.get("model", model);
  p.allow({"temperature", "use_critic", "roots"});
  EXPECT_EQ(errorOf([&] { p.rejectUnknown(); }),
            "unknown parameters /generator/camera/fz, /generator/num_grasp (known: camera/fx, "
            "camera/fy, model, num_grasps, roots, temperature, threads, use_critic; set "
            "~allow_unknown_parameters: true to only warn)");

  // A map read as a whole covers everything below it; the escape hatch turns errors into names.
  XmlRpc::XmlRpcValue values = parameters();
  values["allow_unknown_parameters"] = true;
  gp::ParamReader lenient(values, "/generator");
  XmlRpc::XmlRpcValue camera;
  lenient.get("camera", camera);
  lenient.allow({"threads", "temperature", "use_critic", "model", "roots"});
  EXPECT_EQ(lenient.rejectUnknown(), std::vector<std::string>{"num_grasp"});
}

TEST(ReplyText, BoundedValidUtf8) {
  namespace conv = graspldm_ros::conversions;
  EXPECT_EQ(conv::replyText("plain reply"), "plain reply");
  EXPECT_EQ(conv::replyText(std::string(5000, 'f'), 100),
            std::string(100, 'f') + " [4900 bytes cut]");
  // A multi-byte character is never cut in half; invalid bytes and controls become '?'.
  EXPECT_EQ(conv::replyText("ab\xc3\xbc", 3), "ab [2 bytes cut]");
  EXPECT_EQ(conv::replyText("a\xc3\xbc"), "a\xc3\xbc");
  EXPECT_EQ(conv::replyText("x\xff\xc3y\x01z\n"), "x??y?z\n");
}

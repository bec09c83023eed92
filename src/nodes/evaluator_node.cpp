// evaluator_node: service ~evaluate_grasps (graspldm_ros/EvaluateGrasps) — FCL collision check,
// Bullet grasp trial and analytic metrics for every grasp of a request.
//
// Parameters  ~urdf_dir (the package's urdf/), ~grippers ([panda, widowx]: loaded at start-up),
//             ~protocol (trial protocol YAML; default config/trial_protocol.yaml), ~threads (1),
//             ~density (150), ~friction (1.0), ~sim_world (namespace of sim_world_node,
//             /sim_world), ~tf_timeout (1 s).
// Objects: a mesh file (mesh_path, mesh_scale, object_pose in the grasps' frame) or a named
// object of the simulated world (object_name: its mesh from <sim_world>/object_meshes/<name>,
// its pose from tf at the grasps' stamp). Meshes are loaded once and reused.
#include <cmath>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <ros/package.h>
#include <ros/ros.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/transform_listener.h>

#include "graspldm_ros/EvaluateGrasps.h"
#include "graspldm_ros/evaluator/grasp_evaluator.h"
#include "graspldm_ros/ros/grasp_msg_conversions.h"

namespace ge = graspldm_ros::evaluator;
namespace gc = graspldm_ros::core;
namespace conv = graspldm_ros::conversions;

namespace {

graspldm_ros::GraspEvaluation toMsg(const ge::GraspEvaluation& e) {
  graspldm_ros::GraspEvaluation msg;
  msg.valid = e.valid;
  msg.message = e.message;
  msg.collision_free = e.collision_free;
  msg.success = e.success;
  msg.object_motion_during_closing_linear = static_cast<float>(e.motion_closing_linear);
  msg.object_motion_during_closing_angular = static_cast<float>(e.motion_closing_angular);
  msg.object_motion_during_shaking_linear = static_cast<float>(e.motion_shaking_linear);
  msg.object_motion_during_shaking_angular = static_cast<float>(e.motion_shaking_angular);
  msg.antipodal = e.antipodal;
  msg.force_closure = e.force_closure;
  msg.epsilon = static_cast<float>(e.epsilon);
  msg.volume = static_cast<float>(e.volume);
  msg.distance_to_center = static_cast<float>(e.distance_to_center);
  return msg;
}

class EvaluatorNode {
 public:
  explicit EvaluatorNode(ros::NodeHandle pnh) : tf_listener_(tf_buffer_) {
    const std::string package = ros::package::getPath("graspldm_ros");
    std::string urdf_dir, protocol_path;
    std::vector<std::string> grippers{"panda", "widowx"};
    pnh.param<std::string>("urdf_dir", urdf_dir, package + "/urdf");
    pnh.param<std::string>("protocol", protocol_path, package + "/config/trial_protocol.yaml");
    pnh.param("grippers", grippers, grippers);
    ge::EvaluatorConfig config;
    config.protocol = graspldm_ros::sim::TrialProtocol::fromYaml(protocol_path);
    pnh.param("threads", config.threads, 1);
    pnh.param("density", config.density, config.density);
    pnh.param("friction", config.friction, config.friction);
    pnh.param<std::string>("sim_world", sim_world_ns_, "/sim_world");
    pnh.param("tf_timeout", tf_timeout_, 1.0);
    for (const auto& name : grippers) {
      evaluators_.emplace(name, std::make_unique<ge::GraspEvaluator>(
                                    gc::GripperModel::load(name, urdf_dir), config));
    }
    service_ = pnh.advertiseService("evaluate_grasps", &EvaluatorNode::evaluate, this);
    ROS_INFO("evaluator_node: %zu grippers, protocol %s, %d thread(s)", evaluators_.size(),
             protocol_path.c_str(), config.threads);
  }

 private:
  bool evaluate(graspldm_ros::EvaluateGrasps::Request& request,
                graspldm_ros::EvaluateGrasps::Response& response) {
    response.success = false;
    const std::string gripper = request.grasps.gripper.empty() ? "panda" : request.grasps.gripper;
    const auto found = evaluators_.find(gripper);
    if (found == evaluators_.end()) {
      response.message = "unknown gripper '" + gripper + "' (loaded: " + loadedNames() + ")";
      return true;
    }
    ge::GraspEvaluator& evaluator = *found->second;
    if (request.mesh_path.empty() && request.object_name.empty()) {
      response.message = "give mesh_path (a mesh file) or object_name (a simulated world object)";
      return true;
    }
    try {
      std::string mesh_path = request.mesh_path;
      double scale = request.mesh_scale > 0 ? request.mesh_scale : 1.0;
      ge::EvaluationRequest options;
      if (!mesh_path.empty()) {
        options.object_pose = conv::fromPoseMsg(request.object_pose);
      } else {
        const std::string param = sim_world_ns_ + "/object_meshes/" + request.object_name;
        if (!ros::param::get(param, mesh_path)) {
          response.message = "no world object '" + request.object_name + "' (" + param +
                             " is not set: is sim_world_node running, and the name right?)";
          return true;
        }
        scale = 1.0;
        const std::string frame = request.grasps.header.frame_id;
        options.object_pose = tf2::transformToEigen(tf_buffer_.lookupTransform(
            frame, request.object_name, request.grasps.header.stamp, ros::Duration(tf_timeout_)));
      }
      const auto object = evaluator.loadObject(mesh_path, scale);

      options.with_table = request.with_table;
      options.run_physics = request.run_physics;

      // A grasp that cannot even be converted (zero quaternion, NaN) is reported, not fatal.
      std::vector<gc::Grasp> grasps(request.grasps.grasps.size());
      std::vector<std::string> conversion_errors(grasps.size());
      for (std::size_t i = 0; i < grasps.size(); ++i) {
        try {
          grasps[i] = conv::fromMsg(request.grasps.grasps[i], request.grasps.quality_names);
        } catch (const std::exception& e) {
          conversion_errors[i] = e.what();
          grasps[i].width = std::nan("");  // rejected as invalid by the evaluator
        }
      }
      const ros::WallTime start = ros::WallTime::now();
      const auto results = evaluator.evaluate(*object, grasps, options);
      int successes = 0, collisions = 0, invalid = 0;
      for (std::size_t i = 0; i < results.size(); ++i) {
        response.results.push_back(toMsg(results[i]));
        if (!conversion_errors[i].empty()) {
          response.results.back().message = "invalid grasp: " + conversion_errors[i];
        }
        successes += results[i].success;
        collisions += results[i].valid && !results[i].collision_free;
        invalid += !results[i].valid;
      }
      std::ostringstream summary;
      summary.precision(3);
      summary << results.size() << " grasps: " << successes << " succeeded, " << collisions
              << " collide, " << invalid << " invalid ("
              << (ros::WallTime::now() - start).toSec() << " s)";
      response.message = summary.str();
      response.success = true;
    } catch (const std::exception& e) {
      response.message = e.what();
    }
    return true;
  }

  std::string loadedNames() const {
    std::string names;
    for (const auto& entry : evaluators_) names += (names.empty() ? "" : ", ") + entry.first;
    return names;
  }

  std::map<std::string, std::unique_ptr<ge::GraspEvaluator>> evaluators_;
  ros::ServiceServer service_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  std::string sim_world_ns_;
  double tf_timeout_ = 1.0;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "evaluator_node");
  try {
    EvaluatorNode node{ros::NodeHandle("~")};
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("evaluator_node: %s", e.what());
    return 1;
  }
  return 0;
}

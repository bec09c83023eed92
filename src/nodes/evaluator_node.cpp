// evaluator_node: service ~evaluate_grasps (graspldm_ros/EvaluateGrasps) — FCL collision check,
// Bullet grasp trial and analytic metrics for every grasp of a request.
//
// Parameters  ~urdf_dir (the package's urdf/), ~grippers ([panda, widowx]: loaded at start-up),
//             ~protocol (trial protocol YAML; default config/tools/trial_protocol.yaml),
//             ~threads (1),
//             ~density (150), ~friction (1.0), ~sim_world (namespace of sim_world_node,
//             /sim_world), ~tf_timeout (1 s).
// Limits      ~mesh_roots (list; default: the package's share folder and the simulated world's
//             mesh folder, $ROS_HOME/graspldm_sim_world): mesh files are opened only when they
//             resolve to a file below one of them, every other path is answered "not under any
//             configured mesh root"; ~max_mesh_mib (256 MiB a file), ~max_grasps (10000 per
//             request), ~time_budget (30 s: grasps not started by then are returned as not
//             evaluated), ~busy_timeout (5 s, then "busy"), ~cache_mib (256 MiB of loaded
//             objects, least recently used evicted). Unknown ~ parameters and wrong types are
//             start-up errors.
// Objects: a mesh file (mesh_path, mesh_scale, object_pose in the grasps' frame) or a named
// object of the simulated world (object_name: its mesh from <sim_world>/object_meshes/<name>,
// its pose from tf at the grasps' stamp). Meshes are loaded once and reused.
#include <malloc.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/transform_listener.h>

#include "graspldm_ros/EvaluateGrasps.h"
#include "graspldm_ros/core/mesh_roots.h"
#include "graspldm_ros/evaluator/grasp_evaluator.h"
#include "graspldm_ros/ros/grasp_msg_conversions.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/ros/node_params.h"
#include "graspldm_ros/ros/reply_text.h"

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

/// Where sim_world_node writes its objects' meshes by default (its ~mesh_dir).
std::string defaultSimWorldMeshDir() {
  const char* ros_home = std::getenv("ROS_HOME");
  const char* home = std::getenv("HOME");
  return (ros_home ? std::string(ros_home) : std::string(home ? home : "/tmp") + "/.ros") +
         "/graspldm_sim_world";
}

/// A request that cannot be served as a whole; its message goes into the response.
struct RequestError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class EvaluatorNode {
 public:
  explicit EvaluatorNode(ros::NodeHandle pnh)
      : tf_listener_(tf_buffer_), mesh_roots_(std::vector<std::string>{}) {
    const std::string package = graspldm_ros::paths::packageDir();
    graspldm_ros::params::ParamReader p(pnh);
    std::string urdf_dir = package + "/urdf";
    std::string protocol_path = package + "/config/tools/trial_protocol.yaml";
    std::vector<std::string> grippers{"panda", "widowx"};
    std::vector<std::string> roots{package, defaultSimWorldMeshDir()};
    p.get("urdf_dir", urdf_dir);
    p.get("protocol", protocol_path);
    p.get("grippers", grippers);
    p.get("mesh_roots", roots);
    ge::EvaluatorConfig config;
    p.get("threads", config.threads);
    p.get("density", config.density);
    p.get("friction", config.friction);
    p.get("sim_world", sim_world_ns_);
    p.get("tf_timeout", tf_timeout_);
    p.get("max_grasps", max_grasps_);
    p.get("time_budget", time_budget_);
    p.get("busy_timeout", busy_timeout_);
    int service_threads = 4;
    p.get("service_threads", service_threads);
    double max_mesh_mib = 256.0, cache_mib = 256.0;
    p.get("max_mesh_mib", max_mesh_mib);
    p.get("cache_mib", cache_mib);
    for (const std::string& unknown : p.rejectUnknown()) {
      ROS_WARN("evaluator_node: ignoring unknown parameter %s/%s", p.ns().c_str(), unknown.c_str());
    }
    if (config.threads < 1 || service_threads < 1 || max_grasps_ < 1 || !(max_mesh_mib > 0) ||
        !(cache_mib >= 0) || !(busy_timeout_ >= 0) || !(tf_timeout_ >= 0) ||
        !(config.density > 0) || !(config.friction > 0)) {
      throw std::runtime_error(
          "~threads, ~service_threads, ~max_grasps must be at least 1, "
          "~max_mesh_mib, ~density, ~friction positive, ~cache_mib, "
          "~busy_timeout, ~tf_timeout not negative");
    }
    max_mesh_bytes_ = static_cast<std::uintmax_t>(max_mesh_mib * (1 << 20));
    config.cache_bytes = static_cast<std::size_t>(cache_mib * (1 << 20));
    // The sim world may not have written its folder yet: create it so it can be a root.
    std::error_code ec;
    std::filesystem::create_directories(defaultSimWorldMeshDir(), ec);
    mesh_roots_ = graspldm_ros::core::MeshRoots(roots);
    for (const auto& missing : mesh_roots_.missing()) {
      ROS_WARN("evaluator_node: mesh root '%s' is not a folder; left out", missing.c_str());
    }
    config.protocol = graspldm_ros::sim::TrialProtocol::fromYaml(protocol_path);
    for (const auto& name : grippers) {
      evaluators_.emplace(name, std::make_unique<ge::GraspEvaluator>(
                                    gc::GripperModel::load(name, urdf_dir), config));
    }
    ros::AdvertiseServiceOptions options =
        ros::AdvertiseServiceOptions::create<graspldm_ros::EvaluateGrasps>(
            "evaluate_grasps",
            [this](graspldm_ros::EvaluateGrasps::Request& request,
                   graspldm_ros::EvaluateGrasps::Response& response) {
              return evaluate(request, response);
            },
            ros::VoidConstPtr(), &service_queue_);
    service_ = pnh.advertiseService(options);
    spinner_ = std::make_unique<ros::AsyncSpinner>(service_threads, &service_queue_);
    spinner_->start();
    std::string root_list;
    for (const auto& r : mesh_roots_.roots()) root_list += (root_list.empty() ? "" : ", ") + r;
    ROS_INFO("evaluator_node: %zu grippers, protocol %s, %d thread(s); mesh roots: %s",
             evaluators_.size(), protocol_path.c_str(), config.threads, root_list.c_str());
  }

  ~EvaluatorNode() {
    if (spinner_) spinner_->stop();
  }

 private:
  bool evaluate(graspldm_ros::EvaluateGrasps::Request& request,
                graspldm_ros::EvaluateGrasps::Response& response) {
    response.success = false;
    std::unique_lock<std::timed_mutex> lock(busy_mutex_, std::defer_lock);
    if (!lock.try_lock_for(std::chrono::duration<double>(busy_timeout_))) {
      char buffer[200];
      std::snprintf(buffer, sizeof buffer,
                    "busy: another evaluation is running (each is limited to ~time_budget "
                    "%.3g s); waited ~busy_timeout %.3g s, try again",
                    time_budget_, busy_timeout_);
      response.message = buffer;
      return true;
    }
    try {
      serve(request, response);
      response.success = true;
    } catch (const RequestError& e) {
      response.message = e.what();
    } catch (const gc::MeshError& e) {
      response.message = e.what();  // never e.detail(): the importer may quote the file
    } catch (const std::bad_alloc&) {
      response.message = "evaluation failed: out of memory";
    } catch (const std::exception& e) {
      const std::string what = e.what();
      response.message =
          "evaluation failed: " + what.substr(0, std::min<std::size_t>(what.find('\n'), 300));
    }
    if (!response.success) response.results.clear();
    response.message = conv::replyText(response.message);
    for (auto& result : response.results) result.message = conv::replyText(result.message, 300);
    if (built_object_) malloc_trim(0);
    built_object_ = false;
    return true;
  }

  /// A mesh path from a request or the world's parameters, confined to ~mesh_roots.
  std::string confinedPath(const std::string& requested) const {
    const auto resolved = mesh_roots_.resolve(requested, max_mesh_bytes_);
    if (!resolved.problem.empty()) {
      if (resolved.problem == graspldm_ros::core::kOutsideMeshRoots) {
        throw RequestError("mesh_path is " + std::string(graspldm_ros::core::kOutsideMeshRoots) +
                           " (~mesh_roots)");
      }
      throw RequestError(resolved.problem);
    }
    return resolved.path;
  }

  void serve(const graspldm_ros::EvaluateGrasps::Request& request,
             graspldm_ros::EvaluateGrasps::Response& response) {
    const std::string gripper = request.grasps.gripper.empty() ? "panda" : request.grasps.gripper;
    const auto found = evaluators_.find(gripper);
    if (found == evaluators_.end()) {
      throw RequestError("unknown gripper '" + gripper.substr(0, 64) +
                         "' (loaded: " + loadedNames() + ")");
    }
    ge::GraspEvaluator& evaluator = *found->second;
    if (request.mesh_path.empty() && request.object_name.empty()) {
      throw RequestError("give mesh_path (a mesh file) or object_name (a simulated world object)");
    }
    if (request.grasps.grasps.size() > static_cast<std::size_t>(max_grasps_)) {
      throw RequestError(std::to_string(request.grasps.grasps.size()) +
                         " grasps is above the limit of " + std::to_string(max_grasps_) +
                         " per request (~max_grasps)");
    }
    std::string mesh_path;
    double scale = 1.0;
    ge::EvaluationRequest options;
    if (!request.mesh_path.empty()) {
      if (!(std::isfinite(request.mesh_scale) && request.mesh_scale >= 0.0 &&
            request.mesh_scale <= 1000.0)) {
        char buffer[120];
        std::snprintf(buffer, sizeof buffer, "mesh_scale %g must be in (0, 1000] (0 = 1)",
                      request.mesh_scale);
        throw RequestError(buffer);
      }
      scale = request.mesh_scale > 0 ? request.mesh_scale : 1.0;
      mesh_path = confinedPath(request.mesh_path);
      try {
        options.object_pose = conv::fromPoseMsg(request.object_pose);
      } catch (const std::exception& e) {
        throw RequestError(std::string("object_pose: ") + e.what());
      }
    } else {
      if (request.object_name.size() > 256 ||
          request.object_name.find_first_not_of(
              "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") !=
              std::string::npos) {
        throw RequestError("object_name must be a world object's frame name (letters, digits, _)");
      }
      const std::string param = sim_world_ns_ + "/object_meshes/" + request.object_name;
      std::string world_path;
      if (!ros::param::get(param, world_path)) {
        throw RequestError("no world object '" + request.object_name + "' (" + param +
                           " is not set: is sim_world_node running, and the name right?)");
      }
      mesh_path = confinedPath(world_path);
      const std::string frame = request.grasps.header.frame_id;
      try {
        options.object_pose = tf2::transformToEigen(tf_buffer_.lookupTransform(
            frame, request.object_name, request.grasps.header.stamp, ros::Duration(tf_timeout_)));
      } catch (const tf2::TransformException& e) {
        throw RequestError("cannot look up object '" + request.object_name + "' in frame '" +
                           frame.substr(0, 64) + "': " + e.what());
      }
    }
    if (!options.object_pose.matrix().allFinite()) {
      throw RequestError("object_pose is not a finite pose");
    }
    const std::size_t cached_before = evaluator.cachedBytes();
    const auto object = evaluator.loadObject(mesh_path, scale);
    // Building an object (decomposition, BVH) leaves freed temporaries in the heap; hand them
    // back so that RSS follows the cache's budget.
    built_object_ = evaluator.cachedBytes() != cached_before;

    options.with_table = request.with_table;
    options.run_physics = request.run_physics;
    const auto start = std::chrono::steady_clock::now();
    if (time_budget_ > 0) {
      options.deadline = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                     std::chrono::duration<double>(time_budget_));
    }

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
    const auto results = evaluator.evaluate(*object, grasps, options);
    int successes = 0, collisions = 0, invalid = 0, skipped = 0;
    for (std::size_t i = 0; i < results.size(); ++i) {
      response.results.push_back(toMsg(results[i]));
      if (!conversion_errors[i].empty()) {
        response.results.back().message = "invalid grasp: " + conversion_errors[i];
      }
      successes += results[i].success;
      collisions += results[i].valid && !results[i].collision_free;
      const bool not_run = !results[i].valid && results[i].message.rfind("not evaluated", 0) == 0;
      skipped += not_run;
      invalid += !results[i].valid && !not_run;
    }
    std::ostringstream summary;
    summary.precision(3);
    summary << results.size() << " grasps: " << successes << " succeeded, " << collisions
            << " collide, " << invalid << " invalid";
    if (skipped > 0)
      summary << ", " << skipped << " not evaluated (~time_budget " << time_budget_ << " s)";
    summary << " ("
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
            << " s)";
    response.message = summary.str();
  }

  std::string loadedNames() const {
    std::string names;
    for (const auto& entry : evaluators_) names += (names.empty() ? "" : ", ") + entry.first;
    return names;
  }

  std::map<std::string, std::unique_ptr<ge::GraspEvaluator>> evaluators_;
  ros::CallbackQueue service_queue_;
  ros::ServiceServer service_;
  std::unique_ptr<ros::AsyncSpinner> spinner_;
  std::timed_mutex busy_mutex_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  graspldm_ros::core::MeshRoots mesh_roots_;
  std::uintmax_t max_mesh_bytes_ = std::uintmax_t{256} << 20;
  std::string sim_world_ns_ = "/sim_world";
  double tf_timeout_ = 1.0, time_budget_ = 30.0, busy_timeout_ = 5.0;
  int max_grasps_ = 10000;
  bool built_object_ = false;  ///< this request built (and cached) a new object
};

}  // namespace

int main(int argc, char** argv) {
  // One malloc arena: objects are built on the service threads, and glibc keeps a thread
  // arena's freed decomposition temporaries where malloc_trim cannot return them (measured:
  // RSS after 20 new objects 272 MB with per-thread arenas, 98 MB with one).
  mallopt(M_ARENA_MAX, 1);
  ros::init(argc, argv, "evaluator_node");
  // Held outside the try, so that a start-up error is still printed (see generator_node).
  ros::NodeHandle pnh("~");
  try {
    EvaluatorNode node{pnh};
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("evaluator_node: %s", e.what());
    return 1;
  }
  return 0;
}

// pick_executor_node: the simulated pick pipeline's driver (issue 8, DESIGN.md §9).
//
// Per round: reset the world's scene, then per attempt
//   wait for a perception result newer than the last action → choose a target object (the
//   highest one first: in a pile it is the one on top) → ask the generator for grasps on it →
//   screen them (eval::GraspScreen, the same checks as the declutter benchmark: approach path
//   against every detected object and the table, the occlusion shadow of the other objects seen
//   from the camera, the deepest free pose up to ~approach_push along the approach, both pads
//   ~min_pad_depth below the target's top; the next object when none passes, and a relaxed pass
//   without shadow and pad test when no object has a passing grasp; grasps near one that failed
//   earlier in the round are skipped) → execute the first that
//   passes in the Bullet world (sim_world's ~execute_grasp: pre-grasp 5 cm back, approach,
//   close, lift 10 cm, success check; the grasped object is removed) → update the round
//   (eval::RoundState: cleared, 2 consecutive failures, no grasp found).
// Everything goes through topics and services, so the same node drives any world that offers
// them.
//
// Interfaces (relative names, remapped in launch/sim_pick.launch)
//   subscribes  objects (graspldm_ros/DetectedObjects), obstacle_cloud (PointCloud2, optional:
//               perception_node's hole-filled objects; the screen's obstacles when one with the
//               objects' stamp arrived, else the objects' own clouds)
//   calls       reset_scene (ResetScene), execute_grasp (ExecuteGrasp),
//               generate_grasps (GenerateGrasps)
//   publishes   ~status (std_msgs/String, latched: one line per event),
//               ~executed_grasp (visualization_msgs/MarkerArray, latched)
// Parameters   ~gripper (panda), ~rounds (1), ~scene_type ("" = the world's), ~seed (-1 = the
//              world's; round r uses seed + r), ~num_objects (0 = the world's), ~reset_scene
//              (true), ~max_attempts (0 = objects placed + 2), ~max_consecutive_failures (2),
//              ~num_grasps (100), ~sampling_steps (0 = generator default), ~sampling_rounds (1),
//              ~confidence_threshold (0), ~filter_collisions (true), ~seed_grasps (0),
//              ~settle_time (0.5 s after an action before a new image counts),
//              ~perception_timeout (10 s), ~service_timeout (60 s),
//              ~results_file ("" = none: CSV of attempts), ~shutdown_when_done (false),
//              ~screen (true), ~urdf_dir (the package's urdf/), ~camera_frame
//              (camera_depth_optical_frame: the shadow's viewpoint, from tf), ~table_height (0),
//              ~collision_point_radius (0.002), ~pre_grasp_distance (0.05), ~shadow_depth (0.04),
//              ~approach_push (0.01), ~approach_push_step (0.005), ~min_pad_depth (0.008),
//              ~failed_grasp_radius (0.02 m, 0 = off), ~failed_grasp_angle_deg (30),
//              ~failed_target_distance (0.02 m: objects with a failed grasp tried last),
//              ~pass_without_shadow (true: a pass without the shadow before the relaxed one),
//              ~best_over_objects (false: highest object first; true: best grasp of all).
//              config/nodes/pick_executor.yaml documents each.
// Status lines (also ROS_INFO): "round R: <reset summary>", "round R: N objects placed, ...",
//   "round R attempt A: success (object_3) | failure on cluster C, ...: <executor's reason>",
//   "round R ended (<RoundEnd>): ...", and last the outcome line
//   "pick pipeline done: 1 round(s), K/N objects picked in A attempt(s): GSR x %, DR y %"
//   (scripts/demo.sh and test_sim_pick parse these formats).
// Exit code: 0 when at least one object was picked, 1 when none, 2 when the services were
// missing or a scene could not be set up.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/String.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include "graspldm_ros/DetectedObjects.h"
#include "graspldm_ros/ExecuteGrasp.h"
#include "graspldm_ros/GenerateGrasps.h"
#include "graspldm_ros/ResetScene.h"
#include "graspldm_ros/eval/declutter_metrics.h"
#include "graspldm_ros/eval/grasp_screening.h"
#include "graspldm_ros/ros/cloud_conversions.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/ros/node_params.h"
#include "graspldm_ros/ros/grasp_msg_conversions.h"

namespace ev = graspldm_ros::eval;
namespace gc = graspldm_ros::core;
namespace conv = graspldm_ros::conversions;

namespace {

class PickExecutorNode {
 public:
  PickExecutorNode(ros::NodeHandle nh, ros::NodeHandle pnh) : nh_(nh), tf_listener_(tf_buffer_) {
    graspldm_ros::params::ParamReader reader(pnh);
    reader.param<std::string>("gripper", gripper_, "panda");
    reader.param("rounds", rounds_, 1);
    reader.param<std::string>("scene_type", scene_type_, "");
    reader.param("seed", seed_, -1);
    reader.param("num_objects", num_objects_, 0);
    reader.param("reset_scene", reset_scene_, true);
    reader.param("max_attempts", max_attempts_, 0);
    reader.param("max_consecutive_failures", rules_.max_consecutive_failures, 2);
    reader.param("num_grasps", num_grasps_, 100);
    reader.param("sampling_steps", sampling_steps_, 0);
    reader.param("sampling_rounds", sampling_rounds_, 1);
    reader.param("confidence_threshold", confidence_threshold_, 0.0);
    reader.param("filter_collisions", filter_collisions_, true);
    reader.param("seed_grasps", seed_grasps_, 0);
    reader.param("settle_time", settle_time_, 0.5);
    reader.param("perception_timeout", perception_timeout_, 10.0);
    reader.param("service_timeout", service_timeout_, 60.0);
    reader.param<std::string>("results_file", results_file_, "");
    reader.param("shutdown_when_done", shutdown_when_done_, false);

    reader.param("screen", screen_enabled_, true);
    reader.param("best_over_objects", best_over_objects_, false);
    reader.param<std::string>("camera_frame", camera_frame_, "camera_depth_optical_frame");
    reader.param("table_height", table_height_, 0.0);
    if (screen_enabled_) {
      ev::GraspScreeningParams sp;
      reader.param("collision_point_radius", sp.point_radius, sp.point_radius);
      reader.param("pre_grasp_distance", sp.pre_grasp_distance, sp.pre_grasp_distance);
      sp.shadow_depth = 0.04;
      sp.approach_push = 0.01;
      sp.min_pad_depth = 0.008;
      reader.param("shadow_depth", sp.shadow_depth, sp.shadow_depth);
      reader.param("approach_push", sp.approach_push, sp.approach_push);
      reader.param("approach_push_step", sp.approach_push_step, sp.approach_push_step);
      reader.param("min_pad_depth", sp.min_pad_depth, sp.min_pad_depth);
      sp.failed_grasp_radius = 0.02;
      double failed_angle_deg = sp.failed_grasp_angle * 180.0 / M_PI;
      reader.param("failed_grasp_radius", sp.failed_grasp_radius, sp.failed_grasp_radius);
      reader.param("failed_grasp_angle_deg", failed_angle_deg, failed_angle_deg);
      sp.failed_grasp_angle = failed_angle_deg * M_PI / 180.0;
      sp.failed_target_distance = 0.02;
      reader.param("failed_target_distance", sp.failed_target_distance, sp.failed_target_distance);
      sp.pass_without_shadow = true;
      reader.param("pass_without_shadow", sp.pass_without_shadow, sp.pass_without_shadow);
      const std::string urdf_dir =
          reader.param<std::string>("urdf_dir", graspldm_ros::paths::packageDir() + "/urdf");
      // Throws (and the node exits with the message) for bad parameters or an unknown gripper.
      const gc::GripperModel model = gc::GripperModel::load(gripper_, urdf_dir);
      screen_ = std::make_unique<ev::GraspScreen>(model, sp);
      ev::GraspScreeningParams no_shadow = sp;
      no_shadow.shadow_depth = 0.0;
      screen_without_camera_ = std::make_unique<ev::GraspScreen>(model, no_shadow);
    }
    if (!screen_enabled_) {  // the screen's parameters are valid names even when it is off
      reader.allow({"collision_point_radius", "pre_grasp_distance", "shadow_depth", "approach_push",
                    "approach_push_step", "min_pad_depth", "failed_grasp_radius",
                    "failed_grasp_angle_deg", "failed_target_distance", "pass_without_shadow",
                    "urdf_dir"});
    }
    for (const std::string& unknown : reader.rejectUnknown()) {
      ROS_WARN("pick_executor: ignoring unknown parameter %s/%s", reader.ns().c_str(),
               unknown.c_str());
    }

    status_pub_ = pnh.advertise<std_msgs::String>("status", 20, true);
    marker_pub_ = pnh.advertise<visualization_msgs::MarkerArray>("executed_grasp", 1, true);
    objects_sub_ = nh.subscribe("objects", 1, &PickExecutorNode::onObjects, this);
    obstacles_sub_ = nh.subscribe("obstacle_cloud", 2, &PickExecutorNode::onObstacles, this);
    reset_client_ = nh.serviceClient<graspldm_ros::ResetScene>("reset_scene");
    execute_client_ = nh.serviceClient<graspldm_ros::ExecuteGrasp>("execute_grasp");
    generate_client_ = nh.serviceClient<graspldm_ros::GenerateGrasps>("generate_grasps");
  }

  /// Runs every round; returns the process exit code (0 when at least one object was picked).
  int run() {
    const ros::Duration timeout(service_timeout_);
    for (auto* client : {&execute_client_, &generate_client_}) {
      if (!client->waitForExistence(timeout)) {
        status("service " + client->getService() + " not available after " +
               std::to_string(static_cast<int>(service_timeout_)) + " s");
        return 2;
      }
    }
    if (reset_scene_ && !reset_client_.waitForExistence(timeout)) {
      status("service " + reset_client_.getService() + " not available");
      return 2;
    }
    std::vector<ev::RoundRecord> records;
    for (int r = 0; r < rounds_ && ros::ok(); ++r) {
      ev::RoundRecord record;
      if (!runRound(r, record)) return 2;  // the world could not be set up: no outcome to report
      records.push_back(record);
    }
    if (records.empty()) {
      status("no round run (~rounds " + std::to_string(rounds_) + ")");
      return 2;
    }

    int attempts = 0, successes = 0, placed = 0;
    for (const auto& record : records) {
      attempts += record.numAttempts();
      successes += record.successes();
      placed += record.objects_placed;
    }
    char line[256];
    std::snprintf(line, sizeof(line),
                  "pick pipeline done: %d round(s), %d/%d objects picked in %d attempt(s): "
                  "GSR %.1f %%, DR %.1f %%",
                  static_cast<int>(records.size()), successes, placed, attempts,
                  attempts > 0 ? 100.0 * successes / attempts : 0.0,
                  placed > 0 ? 100.0 * successes / placed : 0.0);
    status(line);
    return successes > 0 ? 0 : 1;
  }

  bool shutdownWhenDone() const { return shutdown_when_done_; }

 private:
  /// One round into `out`; false when the scene could not be reset or observed.
  bool runRound(int round, ev::RoundRecord& out) {
    const std::string tag = "round " + std::to_string(round);
    int placed = 0;
    if (reset_scene_) {
      graspldm_ros::ResetScene reset;
      reset.request.scene_type = scene_type_;
      reset.request.seed = seed_ < 0 ? -1 : seed_ + round;
      reset.request.num_objects = num_objects_;
      if (!reset_client_.call(reset) || !reset.response.success) {
        status(tag + ": reset_scene failed: " + reset.response.message);
        return false;
      }
      placed = static_cast<int>(reset.response.object_names.size());
      status(tag + ": " + reset.response.message);
    }
    last_action_ = ros::Time::now();
    graspldm_ros::DetectedObjects objects;
    if (!reset_scene_) {
      // Driving a world we do not reset: the first perception result says what is there.
      if (!waitForObjects(objects)) {
        status(tag + ": no perception result within " +
               std::to_string(static_cast<int>(perception_timeout_)) + " s");
        return false;
      }
      placed = static_cast<int>(objects.objects.size());
    }
    ev::RoundRules rules = rules_;
    rules.max_attempts = max_attempts_ > 0 ? max_attempts_ : placed + 2;
    ev::RoundState state(key(round), placed, rules);  // 0 placed: ends at once as cleared
    int remaining = placed;
    status(tag + ": " + std::to_string(placed) + " objects placed, at most " +
           std::to_string(state.maxAttempts()) + " attempts");
    const ros::WallTime round_start = ros::WallTime::now();
    forEachScreen([](ev::GraspScreen& s) { s.clearFailures(); });

    while (!state.done() && ros::ok()) {
      if (!waitForObjects(objects)) {
        status(tag + ": no perception result within " +
               std::to_string(static_cast<int>(perception_timeout_)) + " s");
        state.recordNoGrasp();
        break;
      }
      if (!reset_scene_) remaining = static_cast<int>(objects.objects.size());
      if (objects.objects.empty()) {
        // Perception sees nothing although the world may still hold objects (fallen over the
        // edge, hidden): nothing to aim at ends the round like "no grasp found".
        if (remaining == 0) {
          state.observeObjects(0);
        } else {
          status(tag + ": perception found no object (" + objects.message + ")");
          state.recordNoGrasp();
        }
        break;
      }
      ev::AttemptRecord attempt;
      attempt.index = state.record().numAttempts();
      gc::Grasp best;
      std::string gripper;
      const ros::WallTime plan_start = ros::WallTime::now();
      if (!planGrasp(objects, attempt, best, gripper)) {
        status(tag + ": no grasp found on any of " + std::to_string(objects.objects.size()) +
               " objects");
        state.recordNoGrasp();
        break;
      }
      attempt.planning_ms = (ros::WallTime::now() - plan_start).toSec() * 1e3;

      graspldm_ros::ExecuteGrasp execute;
      execute.request.grasp_pose.header.frame_id = objects.header.frame_id;
      execute.request.grasp_pose.header.stamp = ros::Time::now();
      const graspldm_ros::Grasp best_msg = conv::toMsg(best, {});
      execute.request.grasp_pose.pose = best_msg.pose;
      execute.request.width = best_msg.width;
      execute.request.gripper = gripper;
      execute.request.remove_grasped_object = true;
      publishExecutedGrasp(execute.request.grasp_pose, best_msg);
      const ros::WallTime exec_start = ros::WallTime::now();
      if (!execute_client_.call(execute)) {
        status(tag + ": execute_grasp call failed");
        state.recordNoGrasp();
        break;
      }
      attempt.execution_s = (ros::WallTime::now() - exec_start).toSec();
      attempt.success = execute.response.success;
      attempt.reason = execute.response.message;
      attempt.object_name = execute.response.object_name;
      attempt.final_opening = execute.response.final_opening;
      if (attempt.success) --remaining;
      // The same grasp on an object that did not move fails the same way: not again this round.
      if (!attempt.success) forEachScreen([&](ev::GraspScreen& s) { s.rememberFailure(best); });
      last_action_ = ros::Time::now();
      // Fixed layout: test_sim_pick reads "success (<object>)" back.
      char line[256];
      std::snprintf(line, sizeof(line), " attempt %d: %s on %s, confidence %.2f, %d candidates, "
                    "planned in %.0f ms: ", attempt.index,
                    attempt.success ? ("success (" + attempt.object_name + ")").c_str() : "failure",
                    attempt.target.c_str(), attempt.confidence, attempt.num_candidates,
                    attempt.planning_ms);
      status(tag + line + attempt.reason);
      writeAttempt(round, attempt);
      state.recordAttempt(attempt, reset_scene_ ? remaining : -1);
    }
    state.record().objects_left = remaining;
    state.record().wall_time = (ros::WallTime::now() - round_start).toSec();
    out = state.record();
    char line[160];
    std::snprintf(line, sizeof(line), " ended (%s): %d/%d picked in %d attempt(s), %.1f s",
                  ev::toString(out.end).c_str(), out.successes(), out.objects_placed,
                  out.numAttempts(), out.wall_time);
    status(tag + line);
    return true;
  }

  /// Generator call for one object: its grasps (target frame = the objects' frame), best first.
  std::vector<gc::Grasp> requestGrasps(const graspldm_ros::DetectedObjects& objects,
                                       const graspldm_ros::DetectedObject& object, std::string& gripper) {
    graspldm_ros::GenerateGrasps generate;
    generate.request.cloud = object.cloud;
    generate.request.cloud.header = objects.header;
    generate.request.object_id = -1;
    generate.request.num_grasps = num_grasps_;
    generate.request.sampling_steps = sampling_steps_;
    generate.request.sampling_rounds = sampling_rounds_;
    generate.request.confidence_threshold = static_cast<float>(confidence_threshold_);
    generate.request.seed = seed_grasps_ + next_grasp_seed_++;
    generate.request.target_frame = objects.header.frame_id;
    generate.request.filter_collisions = filter_collisions_;
    if (!generate_client_.call(generate)) {
      status("generate_grasps call failed");
      return {};
    }
    if (!generate.response.success || generate.response.grasps.grasps.empty()) {
      status("no grasp on cluster " + std::to_string(object.id) + ": " + generate.response.message);
      return {};
    }
    const std::string& returned = generate.response.grasps.gripper;
    if (!returned.empty()) gripper = returned;
    // The generator returns grasps sorted by confidence: the first is the best.
    return conv::fromMsg(generate.response.grasps);
  }

  /// The screen for this frame: with the camera's position from tf for the shadow, or without
  /// the shadow when tf has no camera (a warning says so).
  const ev::GraspScreen& prepareScreen(const graspldm_ros::DetectedObjects& objects,
                                       const std::vector<Eigen::Matrix3Xf>& clouds) {
    Eigen::Matrix3Xd obstacles;
    const sensor_msgs::PointCloud2::ConstPtr filled = obstaclesAt(objects.header.stamp);
    if (filled && filled->header.frame_id == objects.header.frame_id) {
      obstacles = conv::fromPointCloud2(*filled).cast<double>();
    } else {
      Eigen::Index n = 0;
      for (const auto& c : clouds) n += c.cols();
      obstacles.resize(3, n);
      n = 0;
      for (const auto& c : clouds) {
        obstacles.middleCols(n, c.cols()) = c.cast<double>();
        n += c.cols();
      }
    }
    Eigen::Vector3d camera = Eigen::Vector3d::Zero();
    bool have_camera = false;
    try {
      const geometry_msgs::TransformStamped t = tf_buffer_.lookupTransform(
          objects.header.frame_id, camera_frame_, objects.header.stamp, ros::Duration(0.5));
      camera = tf2::transformToEigen(t).translation();
      have_camera = true;
    } catch (const tf2::TransformException& e) {
      ROS_WARN_THROTTLE(10.0, "pick_executor: no camera pose (%s): grasps screened without the occlusion shadow",
                        e.what());
    }
    ev::GraspScreen& screen = have_camera ? *screen_ : *screen_without_camera_;
    screen.setScene(obstacles, table_height_, camera);
    return screen;
  }

  template <typename F>
  void forEachScreen(F f) {
    if (screen_) f(*screen_);
    if (screen_without_camera_) f(*screen_without_camera_);
  }

  /// Tries the objects from the highest down until one has a grasp that passes the screen.
  bool planGrasp(const graspldm_ros::DetectedObjects& objects, ev::AttemptRecord& attempt,
                 gc::Grasp& best, std::string& gripper) {
    std::vector<const graspldm_ros::DetectedObject*> order;
    for (const auto& object : objects.objects) order.push_back(&object);
    std::stable_sort(order.begin(), order.end(), [](const auto* a, const auto* b) {
      return a->bbox_max.z > b->bbox_max.z;
    });
    gripper = gripper_;
    if (!screen_) {  // ~screen false: the generator's first grasp on the highest object that has one
      for (const auto* object : order) {
        const std::vector<gc::Grasp> grasps = requestGrasps(objects, *object, gripper);
        if (grasps.empty()) continue;
        best = grasps.front();
        attempt.target = "cluster " + std::to_string(object->id);
        attempt.confidence = best.confidence;
        attempt.num_candidates = static_cast<int>(grasps.size());
        return true;
      }
      return false;
    }
    std::vector<Eigen::Matrix3Xf> clouds;
    for (const auto* object : order) {
      try {
        clouds.push_back(conv::fromPointCloud2(object->cloud));
      } catch (const std::invalid_argument& e) {
        status("cluster " + std::to_string(object->id) + ": unusable cloud (" + e.what() + ")");
        clouds.emplace_back(3, 0);
      }
    }
    const ev::GraspScreen& screen = prepareScreen(objects, clouds);
    if (screen.numFailures() > 0) {  // objects with a failed grasp this round go last
      const std::vector<std::size_t> retry =
          screen.retryOrder(order.size(), [&](std::size_t t) -> const Eigen::Matrix3Xf& { return clouds[t]; });
      std::vector<const graspldm_ros::DetectedObject*> o;
      std::vector<Eigen::Matrix3Xf> c;
      for (std::size_t t : retry) o.push_back(order[t]), c.push_back(std::move(clouds[t]));
      order.swap(o);
      clouds.swap(c);
    }
    const ev::ScreenedGrasp pick = screen.select(
        order.size(), [&](std::size_t t) { return requestGrasps(objects, *order[t], gripper); },
        [&](std::size_t t) -> const Eigen::Matrix3Xf& { return clouds[t]; }, best_over_objects_);
    attempt.num_candidates = static_cast<int>(screen.lastCandidates());
    if (!pick.found) return false;
    best = pick.grasp;
    attempt.target = "cluster " + std::to_string(order[pick.target]->id) + (pick.relaxed ? " (relaxed)" : "");
    attempt.confidence = best.confidence;
    return true;
  }

  /// Waits for a DetectedObjects message stamped at least settle_time after the last action.
  bool waitForObjects(graspldm_ros::DetectedObjects& out) {
    const ros::Time not_before = last_action_ + ros::Duration(settle_time_);
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(perception_timeout_);
    while (ros::ok() && ros::WallTime::now() < deadline) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (have_objects_ && latest_.header.stamp >= not_before) {
          out = latest_;
          return true;
        }
      }
      ros::WallDuration(0.01).sleep();
    }
    return false;
  }

  void onObstacles(const sensor_msgs::PointCloud2::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    obstacles_[msg->header.stamp] = msg;
    while (obstacles_.size() > 4) obstacles_.erase(obstacles_.begin());
  }

  /// perception_node's obstacle cloud for this stamp, waiting up to 0.3 s for it once one was
  /// ever received; null when there is none.
  sensor_msgs::PointCloud2::ConstPtr obstaclesAt(const ros::Time& stamp) {
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(0.3);
    while (ros::ok()) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        const auto it = obstacles_.find(stamp);
        if (it != obstacles_.end()) return it->second;
        if (obstacles_.empty() || ros::WallTime::now() > deadline) return nullptr;
      }
      ros::WallDuration(0.005).sleep();
    }
    return nullptr;
  }

  void onObjects(const graspldm_ros::DetectedObjects::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    latest_ = *msg;
    have_objects_ = true;
  }

  ev::RoundKey key(int round) const {
    ev::RoundKey k;
    k.method = "ldm";
    k.scene = scene_type_.empty() ? "world" : scene_type_;
    k.noise = "world";
    k.seed = static_cast<std::uint32_t>(std::max(seed_, 0));
    k.round = round;
    return k;
  }

  void status(const std::string& text) {
    ROS_INFO_STREAM("pick_executor: " << text);
    std_msgs::String msg;
    msg.data = text;
    status_pub_.publish(msg);
  }

  void writeAttempt(int round, const ev::AttemptRecord& a) {
    if (results_file_.empty()) return;
    const bool fresh = !std::ifstream(results_file_).good();
    std::ofstream out(results_file_, std::ios::app);
    if (fresh) {
      out << "round,attempt,success,object,confidence,candidates,planning_ms,execution_s,reason\n";
    }
    out << round << ',' << a.index << ',' << (a.success ? 1 : 0) << ',' << a.object_name << ','
        << a.confidence << ',' << a.num_candidates << ',' << a.planning_ms << ',' << a.execution_s
        << ",\"" << a.reason << "\"\n";
  }

  void publishExecutedGrasp(const geometry_msgs::PoseStamped& pose,
                            const graspldm_ros::Grasp& grasp) {
    visualization_msgs::MarkerArray markers;
    visualization_msgs::Marker clear;
    clear.action = visualization_msgs::Marker::DELETEALL;
    markers.markers.push_back(clear);
    visualization_msgs::Marker arrow;
    arrow.header = pose.header;
    arrow.ns = "executed_grasp";
    arrow.id = 0;
    arrow.type = visualization_msgs::Marker::ARROW;  // along the approach axis (+x of an arrow)
    arrow.action = visualization_msgs::Marker::ADD;
    arrow.pose = pose.pose;
    // The arrow points along its +x; rotate the gripper's +z onto it: q · Ry(−90°).
    const double s = std::sqrt(0.5);
    const auto& q = pose.pose.orientation;
    arrow.pose.orientation.w = s * (q.w + q.y);
    arrow.pose.orientation.x = s * (q.x + q.z);
    arrow.pose.orientation.y = s * (q.y - q.w);
    arrow.pose.orientation.z = s * (q.z - q.x);
    arrow.scale.x = 0.1034;
    arrow.scale.y = 0.006;
    arrow.scale.z = 0.01;
    arrow.color.r = 1.0f - grasp.confidence;
    arrow.color.g = grasp.confidence;
    arrow.color.b = 0.2f;
    arrow.color.a = 1.0f;
    markers.markers.push_back(arrow);
    marker_pub_.publish(markers);
  }

  ros::NodeHandle nh_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  std::unique_ptr<ev::GraspScreen> screen_, screen_without_camera_;
  bool screen_enabled_ = true, best_over_objects_ = false;
  std::string camera_frame_;
  double table_height_ = 0.0;
  ros::Publisher status_pub_, marker_pub_;
  ros::Subscriber objects_sub_, obstacles_sub_;
  std::map<ros::Time, sensor_msgs::PointCloud2::ConstPtr> obstacles_;
  ros::ServiceClient reset_client_, execute_client_, generate_client_;
  std::string gripper_, scene_type_, results_file_;
  int rounds_ = 1, seed_ = -1, num_objects_ = 0, max_attempts_ = 0;
  int num_grasps_ = 100, sampling_steps_ = 0, sampling_rounds_ = 1, seed_grasps_ = 0;
  bool reset_scene_ = true, filter_collisions_ = true, shutdown_when_done_ = false;
  double confidence_threshold_ = 0.0, settle_time_ = 0.5, perception_timeout_ = 10.0;
  double service_timeout_ = 60.0;
  ev::RoundRules rules_;
  std::int64_t next_grasp_seed_ = 0;
  ros::Time last_action_;
  std::mutex mutex_;
  graspldm_ros::DetectedObjects latest_;
  bool have_objects_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "pick_executor");
  ros::NodeHandle nh, pnh("~");
  std::unique_ptr<PickExecutorNode> holder;
  try {
    holder = std::make_unique<PickExecutorNode>(nh, pnh);
  } catch (const std::exception& e) {
    ROS_FATAL("pick_executor: %s", e.what());
    return 1;
  }
  PickExecutorNode& node = *holder;
  ros::AsyncSpinner spinner(1);  // the objects callback runs while run() blocks in service calls
  spinner.start();
  const int code = node.run();
  if (node.shutdownWhenDone()) {
    ros::WallDuration(0.5).sleep();  // lets the latched last status reach late subscribers
    ros::shutdown();
    return code;
  }
  ros::waitForShutdown();
  return code;
}

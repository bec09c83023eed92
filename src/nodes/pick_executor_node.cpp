// pick_executor_node: the simulated pick pipeline's driver (docs/pick_pipeline.md).
//
// Per round: reset the world's scene, then per attempt
//   wait for a perception result newer than the last action → clutter::PickPlanner, the planner
//   the declutter benchmark runs (clutter/pick_planner.h: target order, grasps from the
//   generator's ~generate_grasps per target, or with ~grasp_source detect_planar_grasps one
//   planar_grasp_node ~detect_grasps call per image whose grasps go to the cluster their TCP
//   lies on (clutter/grasp_assignment.h, as declutter --method planar), the grasp screen,
//   failure memory) → execute the
//   grasp it returns in the Bullet world (sim_world's ~execute_grasp: pre-grasp 5 cm back,
//   approach, close, lift 10 cm, success check; the grasped object is removed) → update the
//   round (clutter::RoundState: cleared, 2 consecutive failures, no grasp found).
// This node converts messages and reads parameters; everything goes through topics and
// services, so the same node drives any world that offers them.
//
// Interfaces (relative names, remapped in launch/sim_pick.launch)
//   subscribes  objects (graspldm_ros/DetectedObjects), obstacle_cloud (PointCloud2, optional:
//               perception_node's hole-filled objects; the screen's obstacles when one with the
//               objects' stamp arrived, else the objects' own clouds)
//   calls       reset_scene (ResetScene), execute_grasp (ExecuteGrasp),
//               generate_grasps (GenerateGrasps) or detect_planar_grasps (DetectPlanarGrasps)
//   publishes   ~status (std_msgs/String, latched: one line per event),
//               ~executed_grasp (visualization_msgs/MarkerArray, latched)
// Parameters   ~gripper (panda), ~rounds (1), ~scene_type ("" = the world's), ~seed (-1 = the
//              world's; round r uses seed + r), ~num_objects (0 = the world's), ~reset_scene
//              (true), ~max_attempts (0 = 3 × objects placed, as the benchmark),
//              ~max_consecutive_failures (2), ~num_grasps (200), ~sampling_steps (0 = generator
//              default), ~sampling_rounds (0 = generator default, 2), ~confidence_threshold (0),
//              ~filter_collisions (true), ~seed_grasps (0), ~grasp_source (generate_grasps |
//              detect_planar_grasps), ~planar_num_grasps (100), ~planar_target_radius (0.01 m),
//              ~settle_time (0.5 s after an action before a new image counts), ~perception_timeout
//              (10 s), ~service_timeout (120 s), ~results_file ("" = none: attempts.csv rows, as
//              the benchmark writes them), ~shutdown_when_done (false), ~urdf_dir (the package's
//              urdf/), ~camera_frame (camera_depth_optical_frame: the shadow's viewpoint, from tf),
//              ~table_height (0), ~pre_grasp_distance (0.05), ~planner_config ("" =
//              config/tools/pick_planner.yaml) and every key of that file
//              (~screen, ~shadow_depth, ~failed_grasp_radius, ...), which overrides the file.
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
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/String.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include "graspldm_ros/DetectedObjects.h"
#include "graspldm_ros/DetectPlanarGrasps.h"
#include "graspldm_ros/ExecuteGrasp.h"
#include "graspldm_ros/GenerateGrasps.h"
#include "graspldm_ros/ResetScene.h"
#include "graspldm_ros/clutter/declutter_metrics.h"
#include "graspldm_ros/clutter/grasp_assignment.h"
#include "graspldm_ros/clutter/pick_planner.h"
#include "graspldm_ros/ros/cloud_conversions.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/ros/node_params.h"
#include "graspldm_ros/ros/grasp_msg_conversions.h"

namespace cl = graspldm_ros::clutter;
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
    reader.param("num_grasps", num_grasps_, cl::kPickNumGrasps);
    reader.param("sampling_steps", sampling_steps_, 0);
    reader.param("sampling_rounds", sampling_rounds_, 0);
    reader.param("confidence_threshold", confidence_threshold_, 0.0);
    reader.param("filter_collisions", filter_collisions_, true);
    reader.param("seed_grasps", seed_grasps_, 0);
    reader.param<std::string>("grasp_source", grasp_source_, "generate_grasps");
    reader.param("planar_num_grasps", planar_num_grasps_, 100);
    reader.param("planar_target_radius", planar_target_radius_, 0.01);
    if (grasp_source_ != "generate_grasps" && grasp_source_ != "detect_planar_grasps")
      throw std::invalid_argument(
          "~grasp_source must be generate_grasps or detect_planar_grasps, got '" + grasp_source_ +
          "'");
    if (planar_num_grasps_ < 1 || !(planar_target_radius_ > 0.0))
      throw std::invalid_argument("~planar_num_grasps must be >= 1 and ~planar_target_radius > 0");
    reader.param("settle_time", settle_time_, 0.5);
    reader.param("perception_timeout", perception_timeout_, 10.0);
    // config/nodes/pick_executor.yaml sets 120 s (the model loads first); the same fallback here.
    reader.param("service_timeout", service_timeout_, 120.0);
    reader.param<std::string>("results_file", results_file_, "");
    // The benchmark's attempts.csv columns; an existing file with other columns is an error.
    if (!results_file_.empty()) results_ = std::make_unique<cl::AttemptCsv>(results_file_, true);
    reader.param("shutdown_when_done", shutdown_when_done_, false);
    reader.param<std::string>("camera_frame", camera_frame_, "camera_depth_optical_frame");
    reader.param("table_height", table_height_, 0.0);
    double pre_grasp_distance = 0.05;
    reader.param("pre_grasp_distance", pre_grasp_distance, pre_grasp_distance);
    // The planner's keys and defaults are config/tools/pick_planner.yaml's (the benchmark's too);
    // a `~` parameter of the same name overrides the file.
    const std::string package = graspldm_ros::paths::packageDir();
    std::string planner_config = reader.param<std::string>("planner_config", "");
    if (planner_config.empty()) planner_config = package + "/config/tools/pick_planner.yaml";
    cl::PickPlannerParams planner = cl::PickPlannerParams::fromYaml(planner_config);
    planner.forEachField([&](const char* key, auto& field) { reader.param(key, field, field); });
    const std::string urdf_dir = reader.param<std::string>("urdf_dir", package + "/urdf");
    // Throws (and the node exits with the message) for bad parameters or an unknown gripper.
    const gc::GripperModel model = gc::GripperModel::load(gripper_, urdf_dir);
    planner_ = std::make_unique<cl::PickPlanner>(model, planner, pre_grasp_distance);
    tcp_depth_ = model.tcpDepth();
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
    detect_client_ = nh.serviceClient<graspldm_ros::DetectPlanarGrasps>("detect_planar_grasps");
  }

  /// Runs every round; returns the process exit code (0 when at least one object was picked).
  int run() {
    const ros::Duration timeout(service_timeout_);
    for (auto* client : {&execute_client_, planar() ? &detect_client_ : &generate_client_}) {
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
    std::vector<cl::RoundRecord> records;
    for (int r = 0; r < rounds_ && ros::ok(); ++r) {
      cl::RoundRecord record;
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
  bool runRound(int round, cl::RoundRecord& out) {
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
    cl::RoundRules rules = rules_;
    rules.max_attempts = max_attempts_;  // 0: RoundState's default, as in the benchmark
    cl::RoundState state(key(round), placed, rules);  // 0 placed: ends at once as cleared
    int remaining = placed;
    status(tag + ": " + std::to_string(placed) + " objects placed, at most " +
           std::to_string(state.maxAttempts()) + " attempts");
    const ros::WallTime round_start = ros::WallTime::now();
    planner_->startRound();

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
      cl::AttemptRecord attempt;
      attempt.index = state.record().numAttempts();
      gc::Grasp best;
      std::string gripper, aimed;
      const ros::WallTime plan_start = ros::WallTime::now();
      if (!planGrasp(objects, attempt, best, gripper, aimed)) {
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
      attempt.approach_z = best.pose.linear()(2, 2);
      attempt.width = best.width;
      if (attempt.success) --remaining;
      // The same grasp on an object that did not move fails the same way: not again this round.
      planner_->recordOutcome(best, attempt.success);
      last_action_ = ros::Time::now();
      // Fixed layout: test_sim_pick reads "success (<object>)" back.
      char line[256];
      std::snprintf(line, sizeof(line),
                    " attempt %d: %s on %s, confidence %.2f, %d candidates, "
                    "planned in %.0f ms: ",
                    attempt.index,
                    attempt.success ? ("success (" + attempt.object_name + ")").c_str() : "failure",
                    aimed.c_str(), attempt.confidence, attempt.num_candidates, attempt.planning_ms);
      status(tag + line + attempt.reason);
      if (results_) results_->write(key(round), attempt);
      state.recordAttempt(attempt, reset_scene_ ? remaining : -1);
    }
    state.record().objects_left = remaining;
    state.record().wall_time = (ros::WallTime::now() - round_start).toSec();
    out = state.record();
    char line[160];
    std::snprintf(line, sizeof(line), " ended (%s): %d/%d picked in %d attempt(s), %.1f s",
                  cl::toString(out.end).c_str(), out.successes(), out.objects_placed,
                  out.numAttempts(), out.wall_time);
    status(tag + line);
    return true;
  }

  /// Generator call for one object: its grasps (target frame = the objects' frame), best first.
  std::vector<gc::Grasp> requestGrasps(const graspldm_ros::DetectedObjects& objects,
                                       const graspldm_ros::DetectedObject& object,
                                       std::int64_t seed, std::string& gripper) {
    graspldm_ros::GenerateGrasps generate;
    generate.request.cloud = object.cloud;
    generate.request.cloud.header = objects.header;
    generate.request.object_id = -1;
    generate.request.num_grasps = num_grasps_;
    generate.request.sampling_steps = sampling_steps_;
    generate.request.sampling_rounds = sampling_rounds_;
    generate.request.confidence_threshold = static_cast<float>(confidence_threshold_);
    generate.request.seed = seed;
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

  bool planar() const { return grasp_source_ == "detect_planar_grasps"; }

  /// planar_grasp_node's grasps on its latest image (target frame = the objects' frame, else
  /// none), best first.
  std::vector<gc::Grasp> detectPlanarGrasps(const graspldm_ros::DetectedObjects& objects) {
    graspldm_ros::DetectPlanarGrasps detect;  // empty depth: the node's latest image
    detect.request.num_grasps = planar_num_grasps_;
    if (!detect_client_.call(detect)) {
      status("detect_planar_grasps call failed");
      return {};
    }
    if (!detect.response.success) {
      status("no planar grasps: " + detect.response.message);
      return {};
    }
    if (detect.response.grasps.header.frame_id != objects.header.frame_id) {
      status("planar grasps in '" + detect.response.grasps.header.frame_id + "', objects in '" +
             objects.header.frame_id + "': set the planar node's ~target_frame to the objects'");
      return {};
    }
    return conv::fromMsg(detect.response.grasps);
  }

  /// The planner's grasp source for the planar node: one detection per image, each target gets
  /// the grasps whose TCP lies on it.
  class PlanarServiceSource : public cl::GraspSource {
   public:
    PlanarServiceSource(std::vector<gc::Grasp> grasps, double tcp_depth, double radius)
        : grasps_(std::move(grasps)), tcp_depth_(tcp_depth), radius_(radius) {}
    std::string name() const override { return "detect_planar_grasps"; }
    std::vector<gc::Grasp> propose(const cl::GraspQuery& q) override {
      const std::size_t t = static_cast<std::size_t>(&q.target - q.scene.targets.data());
      return cl::graspsOnTarget(grasps_, q.scene.targets, t, tcp_depth_, radius_);
    }

   private:
    std::vector<gc::Grasp> grasps_;
    double tcp_depth_, radius_;
  };

  /// The planner's grasp source: one generate_grasps call per target.
  class ServiceSource : public cl::GraspSource {
   public:
    ServiceSource(PickExecutorNode& node, const graspldm_ros::DetectedObjects& objects,
                  const std::vector<const graspldm_ros::DetectedObject*>& targets,
                  std::string& gripper)
        : node_(node), objects_(objects), targets_(targets), gripper_(gripper) {}
    std::string name() const override { return "generate_grasps"; }
    std::vector<gc::Grasp> propose(const cl::GraspQuery& q) override {
      const std::size_t t = static_cast<std::size_t>(&q.target - q.scene.targets.data());
      return node_.requestGrasps(objects_, *targets_.at(t), static_cast<std::int64_t>(q.seed),
                                 gripper_);
    }

   private:
    PickExecutorNode& node_;
    const graspldm_ros::DetectedObjects& objects_;
    const std::vector<const graspldm_ros::DetectedObject*>& targets_;
    std::string& gripper_;
  };

  /// The planner's view of a perception result: the objects' clouds, the obstacles (the
  /// hole-filled cloud of the same image, else the objects' own clouds) and the camera's
  /// position from tf (unknown: screened without the shadow, a warning says so).
  cl::PickScene makeScene(const graspldm_ros::DetectedObjects& objects) {
    cl::PickScene scene;
    scene.table_height = table_height_;
    Eigen::Index n = 0;
    for (const auto& object : objects.objects) {
      cl::PickTarget t;
      t.id = object.id;
      t.top = object.bbox_max.z;
      try {
        t.points = conv::fromPointCloud2(object.cloud);
      } catch (const std::invalid_argument& e) {
        status("cluster " + std::to_string(object.id) + ": unusable cloud (" + e.what() + ")");
        t.points.resize(3, 0);
      }
      n += t.points.cols();
      scene.targets.push_back(std::move(t));
    }
    if (!planner_->params().screen) return scene;
    const sensor_msgs::PointCloud2::ConstPtr filled = obstaclesAt(objects.header.stamp);
    if (filled && filled->header.frame_id == objects.header.frame_id) {
      scene.obstacles = conv::fromPointCloud2(*filled).cast<double>();
    } else {
      scene.obstacles.resize(3, n);
      n = 0;
      for (const cl::PickTarget& t : scene.targets) {
        scene.obstacles.middleCols(n, t.points.cols()) = t.points.cast<double>();
        n += t.points.cols();
      }
    }
    try {
      const geometry_msgs::TransformStamped t = tf_buffer_.lookupTransform(
          objects.header.frame_id, camera_frame_, objects.header.stamp, ros::Duration(0.5));
      scene.camera = tf2::transformToEigen(t).translation();
    } catch (const tf2::TransformException& e) {
      ROS_WARN_THROTTLE(
          10.0, "pick_executor: no camera pose (%s): grasps screened without the occlusion shadow",
          e.what());
    }
    return scene;
  }

  /// The planner's grasp for this perception result; false when no object has one. `aimed`:
  /// the status lines' "cluster C" (with the pass that chose it).
  bool planGrasp(const graspldm_ros::DetectedObjects& objects, cl::AttemptRecord& attempt,
                 gc::Grasp& best, std::string& gripper, std::string& aimed) {
    const cl::PickScene scene = makeScene(objects);
    std::vector<const graspldm_ros::DetectedObject*> targets;
    for (const auto& object : objects.objects) targets.push_back(&object);
    gripper = gripper_;
    ServiceSource ldm(*this, objects, targets, gripper);
    std::unique_ptr<PlanarServiceSource> planar_source;
    if (planar()) {
      planar_source = std::make_unique<PlanarServiceSource>(detectPlanarGrasps(objects), tcp_depth_,
                                                            planar_target_radius_);
    }
    cl::GraspSource& source = planar_source ? static_cast<cl::GraspSource&>(*planar_source) : ldm;
    // Request seeds: ~seed_grasps, then +1 per generate_grasps call of the run.
    const cl::PlannedPick pick =
        planner_->plan(scene, source, static_cast<std::uint64_t>(seed_grasps_ + next_grasp_seed_));
    next_grasp_seed_ += pick.proposal_calls;
    attempt.num_candidates = pick.candidates;
    if (!pick.found) return false;
    best = pick.grasp;
    attempt.target = pick.label;
    attempt.confidence = best.confidence;
    attempt.pad_points = pick.contact.points;
    attempt.pad_depth = pick.contact.depth;
    aimed = "cluster " + std::to_string(scene.targets[pick.target].id) +
            (pick.pass == cl::ScreenPass::kRelaxed         ? " (relaxed)"
             : pick.pass == cl::ScreenPass::kWithoutShadow ? " (unshadowed)"
                                                           : "");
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

  cl::RoundKey key(int round) const {
    cl::RoundKey k;
    k.method = planar() ? "planar" : "ldm";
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
  std::unique_ptr<cl::PickPlanner> planner_;
  std::unique_ptr<cl::AttemptCsv> results_;  ///< ~results_file, appended
  std::string camera_frame_;
  double table_height_ = 0.0;
  ros::Publisher status_pub_, marker_pub_;
  ros::Subscriber objects_sub_, obstacles_sub_;
  std::map<ros::Time, sensor_msgs::PointCloud2::ConstPtr> obstacles_;
  ros::ServiceClient reset_client_, execute_client_, generate_client_, detect_client_;
  std::string grasp_source_;
  int planar_num_grasps_ = 100;
  double planar_target_radius_ = 0.01, tcp_depth_ = 0.1034;
  std::string gripper_, scene_type_, results_file_;
  int rounds_ = 1, seed_ = -1, num_objects_ = 0, max_attempts_ = 0;
  int num_grasps_ = cl::kPickNumGrasps, sampling_steps_ = 0, sampling_rounds_ = 0, seed_grasps_ = 0;
  bool reset_scene_ = true, filter_collisions_ = true, shutdown_when_done_ = false;
  double confidence_threshold_ = 0.0, settle_time_ = 0.5, perception_timeout_ = 10.0;
  double service_timeout_ = 60.0;
  cl::RoundRules rules_;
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

// generator_node: service ~generate_grasps (graspldm_ros/GenerateGrasps) — GraspLDM grasps for a
// cloud or a detected object, ranked by confidence, optionally without scene collisions.
//
// Parameters  ~model (model directory, required; loaded once at start-up), ~threads (1),
//             ~num_grasps (100), ~sampling_steps (10), ~sampling_rounds (2), ~temperature (0.5),
//             ~confidence_threshold (0): the defaults for request fields left at 0;
//             ~use_critic (true): confidence from the model's local critic when it has one;
//             ~refine_steps (0): critic-gradient pose refinement steps per grasp;
//             ~critic_perturbations (0): confidence averaged over this many moved copies;
//             ~reference_forward (false): the model's libtorch forward, one call per sampling
//             round (the benchmarks' baseline; the default fused forward is ≈ 2× faster);
//             ~camera_frame (camera_depth_optical_frame): where the cloud was seen from, for
//             a critic with view features (looked up in the cloud's frame at its stamp;
//             unknown when tf has no such frame, and the response says so);
//             ~gripper (the model's): grasps for another gripper are re-targeted (TCP kept);
//             ~urdf_dir (the package's urdf/), ~tf_timeout (0.5 s), ~point_radius (0.003 m,
//             scene points as balls), ~check_approach (false: also the 5 cm approach path),
//             ~marker_line_width (0.002 m).
// Limits      ~max_grasps (1000), ~max_sampling_rounds (16), ~max_sampling_steps (100),
//             ~max_cloud_points (1e6), ~max_point_range (100 m): request fields beyond them are
//             refused with the limit named; ~time_budget (10 s, checked before each batch of
//             rounds); ~busy_timeout (5 s): a request that finds another one running waits this
//             long, then is refused as busy. Unknown ~ parameters and wrong types are start-up
//             errors.
// Subscribes  perception_node/objects (DetectedObjects: object_id requests, table plane) and
//             perception_node/scene_cloud (PointCloud2: the collision filter's obstacles).
// Publishes   ~grasps (GraspArray, the last response) and ~grasp_markers (MarkerArray: DELETEALL,
//             then one gripper-shaped LINE_LIST per grasp, red → green by confidence).
// config/nodes/generator.yaml documents every parameter; docs/generator.md the service.
#include <malloc.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include "graspldm_ros/DetectedObjects.h"
#include "graspldm_ros/GenerateGrasps.h"
#include "graspldm_ros/GraspArray.h"
#include "graspldm_ros/generator/grasp_generation.h"
#include "graspldm_ros/generator/grasp_geometry.h"
#include "graspldm_ros/model/grasp_ldm.h"
#include "graspldm_ros/ros/cloud_conversions.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/ros/grasp_markers.h"
#include "graspldm_ros/ros/grasp_msg_conversions.h"
#include "graspldm_ros/ros/node_params.h"
#include "graspldm_ros/ros/reply_text.h"

namespace gen = graspldm_ros::generator;
namespace gm = graspldm_ros::model;
namespace gc = graspldm_ros::core;
namespace conv = graspldm_ros::conversions;
namespace params = graspldm_ros::params;

namespace {

/// A request that cannot be served; its message goes into the response.
struct RequestError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Plane a x + b y + c z + d = 0 given in frame A → the same plane in frame B (T = B ← A).
Eigen::Vector4d transformPlane(const Eigen::Vector4d& plane, const Eigen::Isometry3d& b_from_a) {
  const Eigen::Vector3d n = b_from_a.linear() * plane.head<3>();
  Eigen::Vector4d out;
  out << n, plane[3] - n.dot(b_from_a.translation());
  return out;
}

class GeneratorNode {
 public:
  GeneratorNode(ros::NodeHandle nh, ros::NodeHandle pnh) : tf_listener_(tf_buffer_) {
    params::ParamReader p(pnh);
    std::string model_dir;
    p.require("model", model_dir, "the model directory, e.g. models/panda");
    if (!std::filesystem::is_directory(model_dir)) {
      throw std::runtime_error("model directory '" + model_dir + "' (~model) does not exist");
    }
    int threads = 1, service_threads = 4;
    p.get("threads", threads);
    p.get("service_threads", service_threads);
    p.get("num_grasps", defaults_.num_grasps);
    defaults_.sampling_rounds = gen::kServiceSamplingRounds;
    p.get("sampling_steps", defaults_.sampling_steps);
    p.get("sampling_rounds", defaults_.sampling_rounds);
    p.get("temperature", defaults_.temperature);
    p.get("confidence_threshold", defaults_.confidence_threshold);
    p.get("use_critic", defaults_.use_critic);
    p.get("refine_steps", defaults_.refine_steps);
    p.get("critic_perturbations", defaults_.critic_perturbation.count);
    p.get("reference_forward", defaults_.reference_forward);
    p.get("point_radius", defaults_.collision.point_radius);
    p.get("check_approach", defaults_.collision.check_approach);
    p.get("tf_timeout", tf_timeout_);
    p.get("camera_frame", camera_frame_);
    p.get("marker_line_width", line_width_);
    p.get("max_grasps", limits_.max_grasps);
    p.get("max_sampling_rounds", limits_.max_sampling_rounds);
    p.get("max_sampling_steps", limits_.max_sampling_steps);
    p.get("time_budget", limits_.time_budget_s);
    p.get("busy_timeout", busy_timeout_);
    int max_points = static_cast<int>(cloud_limits_.max_points);
    p.get("max_cloud_points", max_points);
    p.get("max_point_range", cloud_limits_.max_range);
    std::string urdf_dir = graspldm_ros::paths::packageDir() + "/urdf", gripper;
    p.get("urdf_dir", urdf_dir);
    const bool gripper_set = p.get("gripper", gripper);
    for (const std::string& unknown : p.rejectUnknown()) {
      ROS_WARN("generator_node: ignoring unknown parameter %s/%s", p.ns().c_str(), unknown.c_str());
    }
    if (threads < 1 || service_threads < 1 || max_points < 1 || !(cloud_limits_.max_range > 0) ||
        limits_.max_grasps < 1 || limits_.max_sampling_rounds < 1 ||
        limits_.max_sampling_steps < 1 || !(busy_timeout_ >= 0) || !(tf_timeout_ >= 0)) {
      throw std::runtime_error(
          "~threads, ~service_threads, ~max_* must be at least 1 and "
          "~max_point_range, ~busy_timeout, ~tf_timeout not negative");
    }
    cloud_limits_.max_points = static_cast<std::size_t>(max_points);
    gen::validateOptions(defaults_);  // a bad parameter fails at start-up, not per request
    gen::applyRequest(defaults_, {}, limits_);  // so do defaults above the limits

    gm::setNumThreads(threads);
    std::shared_ptr<const gm::GraspLdm> model = gm::GraspLdm::load(model_dir);
    const std::string model_gripper =
        model->info().gripper.empty() ? "panda" : model->info().gripper;
    if (!gripper_set) gripper = model_gripper;
    generator_ =
        std::make_unique<gen::GraspGenerator>(model, gc::GripperModel::load(gripper, urdf_dir),
                                              gc::GripperModel::load(model_gripper, urdf_dir));
    outline_ = gen::outlineDimensions(generator_->gripper());

    objects_sub_ = nh.subscribe("perception_node/objects", 1, &GeneratorNode::onObjects, this);
    scene_sub_ = nh.subscribe("perception_node/scene_cloud", 1, &GeneratorNode::onScene, this);
    grasps_pub_ = pnh.advertise<graspldm_ros::GraspArray>("grasps", 1, true);
    markers_pub_ = pnh.advertise<visualization_msgs::MarkerArray>("grasp_markers", 1, true);
    // The service has its own queue and threads: a request that waits for the model (or is
    // refused as busy) never holds up the topic callbacks, and vice versa.
    ros::AdvertiseServiceOptions service_options =
        ros::AdvertiseServiceOptions::create<graspldm_ros::GenerateGrasps>(
            "generate_grasps",
            [this](graspldm_ros::GenerateGrasps::Request& request,
                   graspldm_ros::GenerateGrasps::Response& response) {
              return generate(request, response);
            },
            ros::VoidConstPtr(), &service_queue_);
    service_ = pnh.advertiseService(service_options);
    service_spinner_ = std::make_unique<ros::AsyncSpinner>(service_threads, &service_queue_);
    service_spinner_->start();
    ROS_INFO(
        "generator_node: model %s (%s, %lld parameters), grasps for %s, %d thread(s); "
        "objects from %s",
        model_dir.c_str(), model_gripper.c_str(),
        static_cast<long long>(model->info().num_parameters), gripper.c_str(), threads,
        objects_sub_.getTopic().c_str());
  }

  ~GeneratorNode() {
    if (service_spinner_) service_spinner_->stop();
  }

 private:
  void onObjects(const graspldm_ros::DetectedObjectsConstPtr& msg) {
    std::lock_guard<std::mutex> lock(latest_mutex_);
    objects_ = msg;
  }
  void onScene(const sensor_msgs::PointCloud2ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(latest_mutex_);
    scene_ = msg;
  }

  /// The points of a cloud from outside, through the one validated reader.
  Eigen::Matrix3Xf readCloud(const sensor_msgs::PointCloud2& cloud, const char* what) const {
    try {
      return conv::fromPointCloud2(cloud, cloud_limits_);
    } catch (const conv::CloudError& e) {
      throw RequestError(std::string("unusable ") + what + ": " + e.what() +
                         " (limits: ~max_cloud_points, ~max_point_range)");
    }
  }

  /// target ← source at `stamp` (latest when 0); throws RequestError with tf's reason.
  Eigen::Isometry3d lookup(const std::string& target, const std::string& source,
                           const ros::Time& stamp) {
    if (target == source) return Eigen::Isometry3d::Identity();
    try {
      return tf2::transformToEigen(
          tf_buffer_.lookupTransform(target, source, stamp, ros::Duration(tf_timeout_)));
    } catch (const tf2::TransformException& e) {
      throw RequestError("cannot transform from '" + source + "' to '" + target + "': " + e.what());
    }
  }

  /// The request's cloud, or the cloud of the requested detected object.
  sensor_msgs::PointCloud2 requestCloud(
      const graspldm_ros::GenerateGrasps::Request& request,
      const graspldm_ros::DetectedObjectsConstPtr& objects) const {
    // 64 bits: width × height may wrap to 0 in 32 and hide a cloud behind object_id.
    if (static_cast<std::uint64_t>(request.cloud.width) * request.cloud.height > 0 ||
        !request.cloud.data.empty()) {
      return request.cloud;
    }
    if (request.object_id < 0) {
      throw RequestError(
          "the request has an empty cloud and no object_id: give a cloud or the id "
          "of a detected object");
    }
    if (!objects) {
      throw RequestError("the request has an empty cloud, and no DetectedObjects arrived yet on " +
                         objects_sub_.getTopic() + " to look object_id " +
                         std::to_string(request.object_id) + " up in");
    }
    std::string ids;
    for (const auto& object : objects->objects) {
      if (object.id == request.object_id) {
        sensor_msgs::PointCloud2 cloud = object.cloud;
        if (cloud.header.frame_id.empty()) cloud.header = objects->header;
        return cloud;
      }
      ids += (ids.empty() ? "" : ", ") + std::to_string(object.id);
    }
    throw RequestError("no object with id " + std::to_string(request.object_id) +
                       " in the latest perception output (ids: " + (ids.empty() ? "none" : ids) +
                       ")");
  }

  /// Scene cloud and table of the latest perception output, in `frame`; the object's own cloud
  /// when no scene cloud has arrived.
  gen::SceneObstacles obstacles(const std::string& frame, const ros::Time& stamp,
                                const Eigen::Matrix3Xf& object_points,
                                const graspldm_ros::DetectedObjectsConstPtr& objects,
                                const sensor_msgs::PointCloud2ConstPtr& scene, std::string& note) {
    gen::SceneObstacles out;
    if (scene) {
      const Eigen::Isometry3f T = lookup(frame, scene->header.frame_id, stamp).cast<float>();
      out.points = T * readCloud(*scene, "scene cloud");
      note = "scene cloud of " + std::to_string(out.points.cols()) + " points";
    } else {
      out.points = object_points;
      note = "the object's own cloud (no scene cloud received on " + scene_sub_.getTopic() + ")";
    }
    if (objects && objects->table_found) {
      const Eigen::Vector4d plane(objects->table_plane[0], objects->table_plane[1],
                                  objects->table_plane[2], objects->table_plane[3]);
      out.table = transformPlane(plane, lookup(frame, objects->header.frame_id, stamp));
      note += " and the table";
    }
    return out;
  }

  /// The camera's position in `frame` for a critic that uses it; unset (with `note` saying
  /// why) when the model does not need it or tf does not know the camera frame.
  std::optional<Eigen::Vector3d> cameraPosition(const std::string& frame, const ros::Time& stamp,
                                                std::string& note) {
    if (!generator_->model().info().critic_uses_camera) return std::nullopt;
    if (camera_frame_.empty() || frame.empty()) {
      note = "; camera position unknown (~camera_frame or the cloud's frame is empty)";
      return std::nullopt;
    }
    try {
      return lookup(frame, camera_frame_, stamp).translation();
    } catch (const RequestError& e) {  // not fatal: the critic then scores without it
      note = "; camera position unknown (" + std::string(e.what()) + ")";
      return std::nullopt;
    }
  }

  bool generate(graspldm_ros::GenerateGrasps::Request& request,
                graspldm_ros::GenerateGrasps::Response& response) {
    response.success = false;
    // One request at a time holds the model; the others wait up to ~busy_timeout, then are
    // told why instead of queueing behind a long request.
    std::unique_lock<std::timed_mutex> model_lock(model_mutex_, std::defer_lock);
    if (!model_lock.try_lock_for(std::chrono::duration<double>(busy_timeout_))) {
      const double running =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - running_since_.load())
              .count();
      char buffer[200];
      std::snprintf(buffer, sizeof buffer,
                    "busy: another request has been generating for %.1f s (each is limited to "
                    "~time_budget %.3g s); waited ~busy_timeout %.3g s, try again",
                    running, limits_.time_budget_s, busy_timeout_);
      response.message = buffer;
      ROS_WARN("generator_node: %s", response.message.c_str());
      return true;
    }
    running_since_ = std::chrono::steady_clock::now();
    std::size_t work = 0;
    try {
      graspldm_ros::DetectedObjectsConstPtr objects;
      sensor_msgs::PointCloud2ConstPtr scene;
      {
        std::lock_guard<std::mutex> lock(latest_mutex_);
        objects = objects_;
        scene = scene_;
      }
      const sensor_msgs::PointCloud2 cloud = requestCloud(request, objects);
      const std::string& cloud_frame = cloud.header.frame_id;
      const std::string target = request.target_frame.empty() ? cloud_frame : request.target_frame;
      if (cloud_frame.empty() && !request.target_frame.empty()) {
        throw RequestError("the cloud has no header.frame_id, so it cannot be transformed to '" +
                           request.target_frame + "'");
      }
      // Fields and frames first: a bad request must not cost a model run.
      gen::GenerationOptions options;
      try {
        options = gen::applyRequest(defaults_,
                                    {request.num_grasps, request.sampling_steps,
                                     request.sampling_rounds, request.confidence_threshold},
                                    limits_);
      } catch (const gen::GenerationError& e) {
        throw RequestError(e.what());
      }
      const Eigen::Matrix3Xf points = readCloud(cloud, "cloud");
      const Eigen::Isometry3d target_from_cloud = lookup(target, cloud_frame, cloud.header.stamp);

      work = static_cast<std::size_t>(points.cols()) +
             static_cast<std::size_t>(options.num_grasps) * options.sampling_rounds * 100;
      const std::string problem =
          gen::cloudProblem(points, cloud.width * cloud.height,
                            generator_->model().info().min_points, defaults_.min_extent);
      if (!problem.empty()) throw RequestError(problem);

      options.seed = request.seed;
      options.filter_collisions = request.filter_collisions;
      std::string obstacle_note;
      if (request.filter_collisions) {
        options.obstacles =
            obstacles(cloud_frame, cloud.header.stamp, points, objects, scene, obstacle_note);
      }

      std::string camera_note;
      options.camera = cameraPosition(cloud_frame, cloud.header.stamp, camera_note);

      const gen::GenerationOutput out = generator_->generate(points, options);

      std::vector<gc::Grasp> grasps = out.grasps;
      for (gc::Grasp& g : grasps) g.pose = target_from_cloud * g.pose;
      // The transform is finite (tf checks it), but a reply must never carry a NaN.
      const std::size_t dropped = gen::dropNonFinite(grasps);
      if (grasps.empty())
        throw RequestError("no finite grasp left after the transform to '" + target + "'");
      std_msgs::Header header;
      header.frame_id = target;
      header.stamp = cloud.header.stamp.isZero() ? ros::Time::now() : cloud.header.stamp;
      response.grasps =
          conv::toMsg(grasps, out.quality_names, generator_->gripper().name(), header);
      response.generation_time = static_cast<float>(out.model_ms / 1000.0);
      response.message =
          out.summary() +
          (dropped > 0 ? "; " + std::to_string(dropped) + " non-finite after the transform dropped"
                       : "") +
          (request.filter_collisions ? "; filtered against " + obstacle_note : "") + camera_note;
      response.success = true;
      grasps_pub_.publish(response.grasps);
      publishMarkers(grasps, header);
      ROS_DEBUG("generator_node: %s", response.message.c_str());
    } catch (const RequestError& e) {
      response.message = e.what();
    } catch (const gen::GenerationError& e) {
      response.message = e.what();
    } catch (const std::bad_alloc&) {
      response.message = "generation failed: out of memory (lower num_grasps / sampling_rounds)";
      ROS_ERROR("generator_node: %s", response.message.c_str());
    } catch (const std::exception& e) {
      // Library errors (torch's carry a stack trace with addresses) stay in the node's log;
      // the caller gets their first line.
      const std::string what = e.what();
      response.message =
          "generation failed: " + what.substr(0, std::min<std::size_t>(what.find('\n'), 300));
      ROS_ERROR("generator_node: generation failed: %s", what.c_str());
    }
    // Frame names and paths from the request may be echoed: the reply stays bounded.
    response.message = conv::replyText(response.message);
    // A large request leaves freed pages in the heap; hand them back so RSS returns.
    if (work > 200000) malloc_trim(0);
    if (!response.success) ROS_WARN("generator_node: %s", response.message.c_str());
    return true;
  }

  void publishMarkers(const std::vector<gc::Grasp>& grasps, const std_msgs::Header& header) {
    markers_pub_.publish(conv::graspMarkers(grasps, outline_, header, line_width_));
  }

  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  std::unique_ptr<gen::GraspGenerator> generator_;
  gen::GenerationOptions defaults_;
  gen::RequestLimits limits_;
  conv::CloudLimits cloud_limits_;
  double busy_timeout_ = 5.0;
  ros::CallbackQueue service_queue_;
  std::unique_ptr<ros::AsyncSpinner> service_spinner_;
  std::timed_mutex model_mutex_;
  std::atomic<std::chrono::steady_clock::time_point> running_since_{
      std::chrono::steady_clock::now()};
  std::mutex latest_mutex_;  ///< objects_ and scene_ (topic thread vs service threads)
  gen::OutlineDimensions outline_;
  double tf_timeout_ = 0.5, line_width_ = 0.002;
  std::string camera_frame_;
  ros::Subscriber objects_sub_, scene_sub_;
  ros::Publisher grasps_pub_, markers_pub_;
  ros::ServiceServer service_;
  graspldm_ros::DetectedObjectsConstPtr objects_;
  sensor_msgs::PointCloud2ConstPtr scene_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "generator_node");
  // Held outside the try: when the last NodeHandle goes, roscpp shuts down and with it the
  // console, and the fatal message below would never be printed.
  ros::NodeHandle nh, pnh("~");
  try {
    GeneratorNode node{nh, pnh};
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("generator_node: %s", e.what());
    return 1;
  }
  return 0;
}

// sim_world_node: the simulated clutter world (sim::SimWorld: Bullet + table + objects) seen by
// one simulated depth camera, as a ROS camera driver would publish it.
//
// Publishes   depth/image_raw (sensor_msgs/Image 32FC1, metres, NaN = no return; image_transport)
//             depth/camera_info (same stamp; pinhole K / P, zero plumb_bob D, identity R)
//             instance_mask (32SC1 object id per pixel, 0 = table / background; ~publish_mask)
//             ~object_markers (latched MarkerArray: each object's mesh in its frame, the table)
//             tf2: static world → table and world → camera optical frame; world → object_<id>
//             at every camera frame, stamped like the image (a removed object's frame stops).
// Services    ~reset_scene (graspldm_ros/ResetScene), ~remove_object (graspldm_ros/RemoveObject):
//             bad input (unknown scene type, count outside 1..20, unknown object) gives
//             success = false and a message saying what was wrong; nothing changes then.
//             ~execute_grasp (graspldm_ros/ExecuteGrasp): a free-floating Panda / WidowX gripper
//             executes the grasp in this world (sim::PickSimulator, VGN's pre-grasp / approach /
//             close / lift protocol of ~pick_config); the objects are stepped with it, the
//             gripper leaves the world afterwards, and a grasped object is removed on request
//             (its tf frame stops). Poses must be in ~world_frame (or have an empty frame).
// Parameters  ~scene_type (packed | pile | single), ~seed, ~num_objects, ~rate (camera Hz),
//             ~physics_rate (Bullet steps per simulated second), ~camera/* (intrinsics, pose as a
//             sphere viewpoint or eye + look_at, clip range), ~depth_noise + ~noise_seed,
//             ~world_frame / ~table_frame / ~camera_frame, ~publish_mask, ~object_set /
//             ~object_meshes / ~object_root (docs/simulation.md, object sets),
//             ~workspace/*; config/nodes/sim_world.yaml documents each with its default;
//             ~pick_config (config/tools/pick_execution.yaml of the package), ~urdf_dir (its
//             urdf/).
// Also sets   ~objects (list of the object frame names now in the world) and
//             ~object_meshes/<name> (an OBJ of that object in its frame, under ~mesh_dir,
//             default $ROS_HOME/graspldm_sim_world) after every change.
//
// Time: everything runs in ros::WallTimer callbacks on the single-threaded spinner (services and
// frames never overlap). Physics runs in real time: before each frame the world is advanced by
// the wall time since the previous frame (capped at ~max_catch_up, so a stall does not freeze
// the node), in fixed 1/physics_rate steps. Stamps are ros::Time::now(), so the node works with
// /use_sim_time false; with /use_sim_time true a /clock source is needed, as for any driver.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <boost/make_shared.hpp>
#include <cv_bridge/cv_bridge.h>
#include <geometry_msgs/TransformStamped.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include "graspldm_ros/core/user_cache.h"
#include "graspldm_ros/ExecuteGrasp.h"
#include "graspldm_ros/RemoveObject.h"
#include "graspldm_ros/ResetScene.h"
#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/ros/node_params.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/sim/depth_noise.h"
#include "graspldm_ros/sim/pick_execution.h"
#include "graspldm_ros/sim/pinhole_camera.h"
#include "graspldm_ros/sim/object_set.h"
#include "graspldm_ros/sim/scene_builder.h"
#include "graspldm_ros/sim/sim_world.h"

namespace sim = graspldm_ros::sim;

namespace {

/// A 3-vector parameter; `fallback` when unset. Throws for a wrong size or type.
Eigen::Vector3d vectorParam(graspldm_ros::params::ParamReader& params, const std::string& name,
                            const Eigen::Vector3d& fallback) {
  std::vector<double> v;
  if (!params.get(name, v)) return fallback;
  if (v.size() != 3) {
    throw std::invalid_argument("~" + name + " must be a list of 3 numbers, got " +
                                std::to_string(v.size()));
  }
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

/// A ROS parameter as the plain YAML tree the object-set loader reads.
YAML::Node toYaml(XmlRpc::XmlRpcValue& v) {
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return YAML::Node(static_cast<bool>(v) ? "true" : "false");
    case XmlRpc::XmlRpcValue::TypeInt:
      return YAML::Node(std::to_string(static_cast<int>(v)));
    case XmlRpc::XmlRpcValue::TypeDouble: {
      std::ostringstream out;
      out.precision(17);
      out << static_cast<double>(v);
      return YAML::Node(out.str());
    }
    case XmlRpc::XmlRpcValue::TypeString:
      return YAML::Node(static_cast<std::string>(v));
    case XmlRpc::XmlRpcValue::TypeArray: {
      YAML::Node list(YAML::NodeType::Sequence);
      for (int i = 0; i < v.size(); ++i) list.push_back(toYaml(v[i]));
      return list;
    }
    case XmlRpc::XmlRpcValue::TypeStruct: {
      YAML::Node map(YAML::NodeType::Map);
      for (auto& entry : v) map[entry.first] = toYaml(entry.second);
      return map;
    }
    default:
      return YAML::Node();
  }
}

/// ~object_set (a set file) or ~object_meshes (the same list inline), both in the schema of
/// sim/object_set.h; neither (or an empty ~object_meshes) = the built-in primitives. Relative
/// paths resolve against ~object_root when set, else the set file's folder (or the working
/// directory for ~object_meshes).
std::vector<sim::ObjectSpec> loadObjectSet(graspldm_ros::params::ParamReader& params,
                                           double density, double friction) {
  const sim::ObjectSetDefaults defaults{density, friction};
  std::string file, root;
  params.param<std::string>("object_set", file, "");
  params.param<std::string>("object_root", root, "");
  XmlRpc::XmlRpcValue list;
  // An empty list (config/nodes/sim_world.yaml's default) counts as unset.
  const bool inline_list = params.get("object_meshes", list) &&
                           !(list.getType() == XmlRpc::XmlRpcValue::TypeArray && list.size() == 0);
  if (!file.empty()) {
    if (inline_list) throw std::invalid_argument("set ~object_set or ~object_meshes, not both");
    return sim::loadObjectSetFile(file, root, defaults);
  }
  if (!inline_list) return sim::makeObjectSet(sim::builtinPrimitives(), density, friction);
  return sim::loadObjectSetList(toYaml(list), "sim_world_node", "~object_meshes", root, defaults);
}

class SimWorldNode {
 public:
  SimWorldNode(ros::NodeHandle nh, ros::NodeHandle pnh) : nh_(nh), pnh_(pnh), it_(nh) {
    graspldm_ros::params::ParamReader reader(pnh_);
    reader.param<std::string>("scene_type", scene_type_, "packed");
    reader.param("seed", seed_, 0);
    reader.param("num_objects", num_objects_, 5);
    reader.param("rate", rate_, 5.0);
    reader.param("physics_rate", physics_rate_, 240.0);
    reader.param("max_catch_up", max_catch_up_, 0.5);
    reader.param<std::string>("world_frame", world_frame_, "world");
    reader.param<std::string>("table_frame", table_frame_, "table");
    reader.param<std::string>("camera_frame", camera_frame_, "camera_depth_optical_frame");
    reader.param("publish_mask", publish_mask_, true);
    const char* ros_home = std::getenv("ROS_HOME");
    const char* home = std::getenv("HOME");
    const std::string default_mesh_dir =
        (ros_home ? std::string(ros_home) : std::string(home ? home : "/tmp") + "/.ros") +
        "/graspldm_sim_world";
    reader.param<std::string>("mesh_dir", mesh_dir_, default_mesh_dir);
    std::string noise_model;
    reader.param<std::string>("depth_noise", noise_model, "none");
    reader.param("noise_seed", noise_seed_, 0);
    const std::string package = graspldm_ros::paths::packageDir();
    reader.param<std::string>("urdf_dir", urdf_dir_, package + "/urdf");
    std::string pick_config;
    reader.param<std::string>("pick_config", pick_config,
                              package + "/config/tools/pick_execution.yaml");
    // A missing config is an error, never a silent fall-back to built-in defaults.
    pick_params_ = sim::PickExecutionParams::fromYaml(pick_config);
    if (!(rate_ > 0.0)) throw std::invalid_argument("~rate must be positive");
    if (!(physics_rate_ > 0.0)) throw std::invalid_argument("~physics_rate must be positive");
    if (seed_ < 0) throw std::invalid_argument("~seed must be >= 0");
    if (noise_seed_ < 0) throw std::invalid_argument("~noise_seed must be >= 0");

    // Camera: intrinsics, then the pose (eye + look_at if both are given, else a sphere view).
    reader.param("camera/width", intrinsics_.width, 640);
    reader.param("camera/height", intrinsics_.height, 480);
    reader.param("camera/fx", intrinsics_.fx, 540.0);
    reader.param("camera/fy", intrinsics_.fy, 540.0);
    reader.param("camera/cx", intrinsics_.cx, -1.0);
    reader.param("camera/cy", intrinsics_.cy, -1.0);
    if (intrinsics_.cx < 0) intrinsics_.cx = 0.5 * intrinsics_.width;
    if (intrinsics_.cy < 0) intrinsics_.cy = 0.5 * intrinsics_.height;
    intrinsics_.validate();

    sim::SimWorldOptions options;
    options.time_step = 1.0 / physics_rate_;
    reader.param("camera/z_near", options.render.z_near, options.render.z_near);
    reader.param("camera/z_far", options.render.z_far, options.render.z_far);
    options.scene.workspace.origin =
        vectorParam(reader, "workspace/origin", options.scene.workspace.origin);
    reader.param("workspace/size", options.scene.workspace.size, options.scene.workspace.size);
    options.table_height = options.scene.workspace.origin.z();
    double density = 150.0, friction = 0.75;
    reader.param("density", density, density);
    reader.param("friction", friction, friction);
    options.object_set = loadObjectSet(reader, density, friction);
    // Scanned meshes take tens of seconds of HACD each: keep their decompositions on disk.
    std::string shape_cache = "auto";
    reader.param("shape_cache_dir", shape_cache, shape_cache);
    options.collision.cache_dir = graspldm_ros::core::resolveCacheDir(shape_cache, "shapes");

    const sim::Workspace& ws = options.scene.workspace;
    sim::SphereViewpoint view = sim::SphereViewpoint::gigaSideView(ws.origin, ws.size);
    reader.param("camera/radius", view.radius, view.radius);
    reader.param("camera/polar", view.polar, view.polar);
    reader.param("camera/azimuth", view.azimuth, view.azimuth);
    view.centre = vectorParam(reader, "camera/target", view.centre);
    std::vector<double> unused;
    const bool has_eye = reader.get("camera/eye", unused),
               has_look = reader.get("camera/look_at", unused);
    if (has_eye || has_look) {
      camera_from_world_ = sim::lookAt(vectorParam(reader, "camera/eye", view.eye()),
                                       vectorParam(reader, "camera/look_at", view.centre));
    } else {
      camera_from_world_ = view.cameraFromWorld();
    }

    // Written by this node itself (a restarted node finds them): ~objects, ~object_meshes/<name>.
    reader.allow({"objects", "image_transport"});
    for (const std::string& unknown : reader.rejectUnknown()) {
      ROS_WARN("sim_world: ignoring unknown parameter %s/%s", reader.ns().c_str(), unknown.c_str());
    }
    world_ = std::make_unique<sim::SimWorld>(options);
    noise_ =
        std::make_unique<sim::DepthNoise>(noise_model, static_cast<std::uint64_t>(noise_seed_));

    const sim::SceneReport report =
        world_->reset(scene_type_, static_cast<std::uint32_t>(seed_), num_objects_);
    ROS_INFO_STREAM("sim_world: " << report.summary());
    logRemoved(report);

    camera_pub_ = it_.advertiseCamera("depth/image_raw", 1);
    if (publish_mask_) mask_pub_ = it_.advertise("instance_mask", 1);
    markers_pub_ = pnh_.advertise<visualization_msgs::MarkerArray>("object_markers", 1, true);
    reset_srv_ = pnh_.advertiseService("reset_scene", &SimWorldNode::onReset, this);
    remove_srv_ = pnh_.advertiseService("remove_object", &SimWorldNode::onRemove, this);
    execute_srv_ = pnh_.advertiseService("execute_grasp", &SimWorldNode::onExecute, this);

    publishStaticTf();
    sceneChanged();
    last_step_ = ros::WallTime::now();
    timer_ = nh_.createWallTimer(ros::WallDuration(1.0 / rate_), &SimWorldNode::onFrame, this);
    ROS_INFO_STREAM("sim_world: publishing "
                    << intrinsics_.width << "x" << intrinsics_.height << " depth at " << rate_
                    << " Hz (noise " << noise_model << "), physics at " << physics_rate_ << " Hz");
  }

 private:
  void onFrame(const ros::WallTimerEvent&) {
    const ros::WallTime now = ros::WallTime::now();
    world_->step(std::min(max_catch_up_, std::max(0.0, (now - last_step_).toSec())));
    last_step_ = now;

    // The mask costs a little extra per frame: render it only when someone listens.
    const bool want_mask = publish_mask_ && mask_pub_.getNumSubscribers() > 0;
    world_->renderDepth(camera_from_world_, intrinsics_, depth_, want_mask ? &mask_ : nullptr);
    noise_->apply(depth_);
    const ros::Time stamp = ros::Time::now();

    std_msgs::Header header;
    header.stamp = stamp;
    header.frame_id = camera_frame_;
    sensor_msgs::ImagePtr image =
        cv_bridge::CvImage(header, sensor_msgs::image_encodings::TYPE_32FC1, depth_).toImageMsg();
    sensor_msgs::CameraInfoPtr info =
        boost::make_shared<sensor_msgs::CameraInfo>(cameraInfo(header));
    camera_pub_.publish(image, info);
    if (want_mask) {
      mask_pub_.publish(
          cv_bridge::CvImage(header, sensor_msgs::image_encodings::TYPE_32SC1, mask_).toImageMsg());
    }

    std::vector<geometry_msgs::TransformStamped> transforms;
    for (const sim::ObjectPose& p : world_->objectPoses()) {
      geometry_msgs::TransformStamped t = tf2::eigenToTransform(p.pose);
      t.header.stamp = stamp;
      t.header.frame_id = world_frame_;
      t.child_frame_id = p.name;
      transforms.push_back(t);
    }
    if (!transforms.empty()) tf_.sendTransform(transforms);
  }

  sensor_msgs::CameraInfo cameraInfo(const std_msgs::Header& header) const {
    sensor_msgs::CameraInfo info;
    info.header = header;
    info.width = static_cast<std::uint32_t>(intrinsics_.width);
    info.height = static_cast<std::uint32_t>(intrinsics_.height);
    info.distortion_model = "plumb_bob";
    info.D.assign(5, 0.0);
    info.K = {
        intrinsics_.fx, 0.0, intrinsics_.cx, 0.0, intrinsics_.fy, intrinsics_.cy, 0.0, 0.0, 1.0};
    info.R = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
    info.P = {intrinsics_.fx,
              0.0,
              intrinsics_.cx,
              0.0,
              0.0,
              intrinsics_.fy,
              intrinsics_.cy,
              0.0,
              0.0,
              0.0,
              1.0,
              0.0};
    return info;
  }

  void publishStaticTf() {
    const ros::Time stamp = ros::Time::now();
    geometry_msgs::TransformStamped table = tf2::eigenToTransform(
        Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, world_->options().table_height)));
    table.header.stamp = stamp;
    table.header.frame_id = world_frame_;
    table.child_frame_id = table_frame_;
    // tf publishes the camera's pose in the world: the inverse of world → optical frame.
    geometry_msgs::TransformStamped camera = tf2::eigenToTransform(camera_from_world_.inverse());
    camera.header.stamp = stamp;
    camera.header.frame_id = world_frame_;
    camera.child_frame_id = camera_frame_;
    static_tf_.sendTransform(std::vector<geometry_msgs::TransformStamped>{table, camera});
  }

  /// ~object_meshes/<name>: an OBJ file of each object's mesh (in its object_<id> frame), so
  /// the evaluator can check grasps on a named world object. Files are named by the mesh
  /// content, so a path never changes meaning when a reset reuses an object name.
  void publishObjectMeshes(const std::vector<std::string>& names) {
    pnh_.deleteParam("object_meshes");
    for (const std::string& name : names) {
      const sim::SimObject& object = world_->object(name);
      const std::string path = mesh_dir_ + "/" + (object.type.empty() ? "mesh" : object.type) +
                               "_" + sim::geometryCacheKey(*object.mesh, {}) + ".obj";
      try {
        if (!std::filesystem::exists(path)) {
          std::filesystem::create_directories(mesh_dir_);
          const std::string tmp = path + ".tmp";
          object.mesh->save(tmp);
          std::filesystem::rename(tmp, path);
        }
        pnh_.setParam("object_meshes/" + name, path);
      } catch (const std::exception& e) {
        ROS_WARN("sim_world_node: cannot write the mesh of %s to %s: %s", name.c_str(),
                 path.c_str(), e.what());
      }
    }
  }

  /// After any change of the object set: ~objects and the rviz markers.
  void sceneChanged() {
    const std::vector<std::string> names = world_->objectNames();
    pnh_.setParam("objects", names);
    publishObjectMeshes(names);

    visualization_msgs::MarkerArray markers;
    visualization_msgs::Marker clear;
    clear.action = visualization_msgs::Marker::DELETEALL;
    markers.markers.push_back(clear);

    const sim::Workspace& ws = world_->workspace();
    visualization_msgs::Marker table;
    table.header.frame_id = table_frame_;
    table.ns = "table";
    table.type = visualization_msgs::Marker::CUBE;
    table.action = visualization_msgs::Marker::ADD;
    table.pose.position.x = ws.origin.x() + 0.5 * ws.size;
    table.pose.position.y = ws.origin.y() + 0.5 * ws.size;
    table.pose.position.z = -0.005;
    table.pose.orientation.w = 1.0;
    table.scale.x = table.scale.y = 3.0 * ws.size;
    table.scale.z = 0.01;
    table.color.r = table.color.g = table.color.b = 0.6f;
    table.color.a = 1.0f;
    markers.markers.push_back(table);

    for (const std::string& name : names) {
      const sim::SimObject& object = world_->object(name);
      visualization_msgs::Marker m;
      m.header.frame_id = name;
      m.ns = "objects";
      m.id = object.id;
      m.type = visualization_msgs::Marker::TRIANGLE_LIST;
      m.action = visualization_msgs::Marker::ADD;
      m.pose.orientation.w = 1.0;
      m.scale.x = m.scale.y = m.scale.z = 1.0;
      // A distinct hue per id (golden-angle steps), fully saturated.
      const double hue = std::fmod(object.id * 0.618033988749895, 1.0) * 6.0;
      const double x = 1.0 - std::abs(std::fmod(hue, 2.0) - 1.0);
      const int sector = static_cast<int>(hue);
      const double rgb[6][3] = {{1, x, 0}, {x, 1, 0}, {0, 1, x}, {0, x, 1}, {x, 0, 1}, {1, 0, x}};
      m.color.r = static_cast<float>(rgb[sector][0]);
      m.color.g = static_cast<float>(rgb[sector][1]);
      m.color.b = static_cast<float>(rgb[sector][2]);
      m.color.a = 1.0f;
      const Eigen::Matrix3Xd& v = object.mesh->vertices();
      const Eigen::Matrix3Xi& f = object.mesh->triangles();
      m.points.reserve(static_cast<std::size_t>(f.size()));
      for (Eigen::Index t = 0; t < f.cols(); ++t) {
        for (int c = 0; c < 3; ++c) {
          geometry_msgs::Point p;
          p.x = v(0, f(c, t));
          p.y = v(1, f(c, t));
          p.z = v(2, f(c, t));
          m.points.push_back(p);
        }
      }
      markers.markers.push_back(m);
    }
    markers_pub_.publish(markers);
  }

  void logRemoved(const sim::SceneReport& report) const {
    for (const sim::RemovedObject& r : report.removed) {
      ROS_WARN_STREAM("sim_world: removed " << r.name << " (" << r.type << "): " << r.reason);
    }
  }

  bool onReset(graspldm_ros::ResetScene::Request& req, graspldm_ros::ResetScene::Response& res) {
    const std::string type = req.scene_type.empty() ? scene_type_ : req.scene_type;
    const int seed = req.seed < 0 ? seed_ : req.seed;
    const int count = req.num_objects == 0 ? num_objects_ : req.num_objects;
    try {
      const sim::SceneReport report = world_->reset(type, static_cast<std::uint32_t>(seed), count);
      res.success = true;
      res.message = report.summary();
      res.object_names = report.object_names;
      for (const sim::RemovedObject& r : report.removed) {
        res.message += "; removed " + r.name + " (" + r.type + "): " + r.reason;
      }
      logRemoved(report);
      ROS_INFO_STREAM("sim_world: reset: " << report.summary());
    } catch (const std::exception& e) {
      res.success = false;
      res.message = std::string("reset_scene: ") + e.what();
      ROS_WARN_STREAM("sim_world: " << res.message);
      sceneChanged();  // bad input leaves the world as it was; anything else may have changed it
      return true;
    }
    noise_->reseed(static_cast<std::uint64_t>(noise_seed_));  // reproducible first frame
    last_step_ = ros::WallTime::now();
    sceneChanged();
    return true;
  }

  bool onRemove(graspldm_ros::RemoveObject::Request& req,
                graspldm_ros::RemoveObject::Response& res) {
    try {
      const std::string type = world_->object(req.name).type;
      world_->removeObject(req.name);
      res.success = true;
      std::ostringstream os;
      os << "removed " << req.name << " (" << type << "); " << world_->numObjects()
         << " objects left";
      res.message = os.str();
      ROS_INFO_STREAM("sim_world: " << res.message);
    } catch (const std::exception& e) {
      res.success = false;
      res.message = std::string("remove_object: ") + e.what();
      ROS_WARN_STREAM("sim_world: " << res.message);
      return true;
    }
    sceneChanged();
    return true;
  }

  /// The executor for a gripper name ("" = panda), built on first use.
  const sim::PickSimulator& executor(std::string name) {
    std::transform(name.begin(), name.end(), name.begin(), ::tolower);
    if (name.empty()) name = "panda";
    auto it = executors_.find(name);
    if (it == executors_.end()) {
      if (graspldm_ros::core::GripperModel::urdfFileName(name).empty()) {
        throw std::invalid_argument("unknown gripper '" + name + "' (panda, widowx)");
      }
      const auto model = graspldm_ros::core::GripperModel::load(name, urdf_dir_);
      it =
          executors_.emplace(name, std::make_unique<sim::PickSimulator>(model, pick_params_)).first;
    }
    return *it->second;
  }

  bool onExecute(graspldm_ros::ExecuteGrasp::Request& req,
                 graspldm_ros::ExecuteGrasp::Response& res) {
    res.success = false;
    res.final_opening = 0.0f;
    const std::string& frame = req.grasp_pose.header.frame_id;
    if (!frame.empty() && frame != world_frame_) {
      res.message =
          "execute_grasp: the pose must be in '" + world_frame_ + "', got '" + frame + "'";
      ROS_WARN_STREAM("sim_world: " << res.message);
      return true;
    }
    graspldm_ros::core::Grasp grasp;
    tf2::fromMsg(req.grasp_pose.pose, grasp.pose);
    grasp.width = req.width;
    sim::PickResult result;
    try {
      result = executor(req.gripper).execute(*world_, grasp, req.remove_grasped_object);
    } catch (const std::exception& e) {
      res.message = std::string("execute_grasp: ") + e.what();
      ROS_WARN_STREAM("sim_world: " << res.message);
      return true;
    }
    // The pick advanced the world itself: the next frame must not add its wall time again.
    last_step_ = ros::WallTime::now();
    res.success = result.success;
    res.message = result.reason;
    res.object_name = result.object_name;
    res.final_opening = static_cast<float>(result.final_opening);
    ROS_INFO_STREAM("sim_world: execute_grasp: "
                    << result.reason << " (" << result.sim_time << " s simulated, "
                    << result.wall_time << " s wall)"
                    << (result.object_removed ? "; removed " + result.object_name : std::string()));
    if (result.object_removed) sceneChanged();
    return true;
  }

  ros::NodeHandle nh_, pnh_;
  image_transport::ImageTransport it_;
  image_transport::CameraPublisher camera_pub_;
  image_transport::Publisher mask_pub_;
  ros::Publisher markers_pub_;
  ros::ServiceServer reset_srv_, remove_srv_, execute_srv_;
  tf2_ros::TransformBroadcaster tf_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
  ros::WallTimer timer_;
  ros::WallTime last_step_;

  std::string scene_type_, world_frame_, table_frame_, camera_frame_;
  std::string mesh_dir_;  ///< where ~object_meshes files are written
  int seed_ = 0, num_objects_ = 5, noise_seed_ = 0;
  double rate_ = 5.0, physics_rate_ = 240.0, max_catch_up_ = 0.5;
  bool publish_mask_ = true;
  sim::CameraIntrinsics intrinsics_;
  Eigen::Isometry3d camera_from_world_ = Eigen::Isometry3d::Identity();
  std::unique_ptr<sim::SimWorld> world_;
  std::unique_ptr<sim::DepthNoise> noise_;
  cv::Mat depth_, mask_;
  std::string urdf_dir_;
  sim::PickExecutionParams pick_params_;
  std::map<std::string, std::unique_ptr<sim::PickSimulator>> executors_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "sim_world");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  std::unique_ptr<SimWorldNode> node;
  try {
    node = std::make_unique<SimWorldNode>(nh, pnh);
  } catch (const std::exception& e) {
    ROS_FATAL_STREAM("sim_world: " << e.what());
    return 1;
  }
  ros::spin();
  return 0;
}

// planar_grasp_node: service ~detect_grasps (graspldm_ros/DetectPlanarGrasps): top-down grasps
// from one depth image with a planar grasp predictor (planar/planar_image_grasps.h), in
// ~target_frame. docs/planar.md, "ROS node", explains what it does; docs/interfaces.md lists the
// topics and parameters.
//
// Subscribes  depth/image_raw (32FC1 m or 16UC1 mm, via image_transport) and depth/camera_info,
//             synchronised by stamp; the latest pair is kept for requests without an image.
// Publishes   ~grasps (GraspArray, latched: the last response), ~grasp_markers (MarkerArray,
//             gripper outlines as generator_node draws them) and, with ~publish_quality, ~quality
//             (mono8 input_size² image of the window the predictor saw, Q · 255).
// Parameters  ~model (geometric: a name makePlanarPredictor knows, or a trained model directory;
//             the oracle is refused: it needs labels), ~candidates (peaks: the network's local
//             maxima; dense: its best Q-map pixels per angle bin, planar/planar_candidates.h, for
//             a caller that screens them), ~target_frame (world), ~gripper (panda),
//             ~urdf_dir, ~num_grasps (10), ~max_grasps (100), ~window_size (384 px),
//             ~window_centre ([] = the image centre), ~input_size (320), ~table_height (0 m),
//             ~grasp_depth (0.03 m), ~min_tcp_height (0.012 m), ~depth_window (5 px),
//             ~correct_depth_scale (true), ~max_tilt_deg (10), ~min_valid_fraction (0.5),
//             ~wide_openings (drop | clamp), ~publish_quality (true), ~tf_timeout (0.5 s),
//             ~queue_size (5), ~marker_line_width (0.002 m), ~max_image_pixels (16777216).
//             Unknown ~ parameters and wrong types are start-up errors (ros/node_params.h).
//
// A request that cannot be served (no image yet, a wrong encoding, too few depths, an unknown
// frame, a tilted camera, ...) gets success false and the reason; the node keeps serving.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <cv_bridge/cv_bridge.h>
#include <image_transport/image_transport.h>
#include <image_transport/subscriber_filter.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/synchronizer.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include "graspldm_ros/DetectPlanarGrasps.h"
#include "graspldm_ros/GraspArray.h"
#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/core/package_paths.h"
#include "graspldm_ros/generator/grasp_geometry.h"
#include "graspldm_ros/planar/planar_candidates.h"
#include "graspldm_ros/planar/planar_image_grasps.h"
#include "graspldm_ros/ros/depth_image_conversions.h"
#include "graspldm_ros/ros/grasp_markers.h"
#include "graspldm_ros/ros/grasp_msg_conversions.h"
#include "graspldm_ros/ros/node_params.h"
#include "graspldm_ros/ros/reply_text.h"

namespace planar = graspldm_ros::planar;
namespace gc = graspldm_ros::core;
namespace conv = graspldm_ros::conversions;
namespace params = graspldm_ros::params;
namespace enc = sensor_msgs::image_encodings;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A request that cannot be served; its message goes into the response.
struct RequestError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class PlanarGraspNode {
 public:
  PlanarGraspNode(ros::NodeHandle nh, ros::NodeHandle pnh) : it_(nh), tf_listener_(tf_buffer_) {
    params::ParamReader p(pnh);
    std::string model = "geometric", gripper_name = "panda", wide = "drop", candidates = "peaks";
    std::string urdf_dir = graspldm_ros::paths::packageDir() + "/urdf";
    planar::ImageGraspOptions options;
    options.max_grasps = 10;
    std::vector<double> centre;
    int queue_size = 5, max_pixels = max_pixels_;
    p.get("model", model);
    p.get("candidates", candidates);
    p.get("target_frame", target_frame_);
    p.get("gripper", gripper_name);
    p.get("urdf_dir", urdf_dir);
    p.get("num_grasps", options.max_grasps);
    p.get("max_grasps", max_grasps_);
    p.get("window_size", options.window.size);
    p.get("window_centre", centre);
    p.get("input_size", options.input_size);
    p.get("table_height", options.table_z);
    p.get("grasp_depth", options.height_rule.grasp_depth);
    p.get("min_tcp_height", options.height_rule.min_tcp_height);
    p.get("depth_window", options.height_rule.window);
    p.get("correct_depth_scale", options.height_rule.correct_depth_scale);
    p.get("max_tilt_deg", options.max_tilt_deg);
    p.get("min_valid_fraction", options.min_valid_fraction);
    p.get("wide_openings", wide);
    p.get("publish_quality", options.quality_image);
    p.get("tf_timeout", tf_timeout_);
    p.get("queue_size", queue_size);
    p.get("marker_line_width", line_width_);
    p.get("max_image_pixels", max_pixels);
    p.allow({"image_transport"});  // read by image_transport's subscriber
    for (const std::string& unknown : p.rejectUnknown()) {
      ROS_WARN("planar_grasp_node: ignoring unknown parameter %s/%s", p.ns().c_str(),
               unknown.c_str());
    }
    if (!centre.empty()) {
      if (centre.size() != 2 || !(centre[0] >= 0.0) || !(centre[1] >= 0.0))
        throw std::invalid_argument(
            "~window_centre must be [] (the image centre) or [u, v] with u, v >= 0 pixels");
      options.window.centre_u = centre[0];
      options.window.centre_v = centre[1];
    }
    if (max_grasps_ < 1 || options.max_grasps > max_grasps_ || max_pixels < 64 || queue_size < 1 ||
        !(tf_timeout_ >= 0.0) || !(line_width_ > 0.0))
      throw std::invalid_argument(
          "~max_grasps must be >= 1 and >= ~num_grasps, ~max_image_pixels >= 64, ~queue_size "
          ">= 1, ~tf_timeout >= 0 and ~marker_line_width > 0");
    if (target_frame_.empty()) throw std::invalid_argument("~target_frame must not be empty");
    max_pixels_ = max_pixels;
    options.wide_openings = planar::wideOpeningFromString(wide);
    publish_quality_ = options.quality_image;

    const gc::GripperModel gripper = gc::GripperModel::load(gripper_name, urdf_dir);
    gripper_name_ = gripper.name();
    outline_ = graspldm_ros::generator::outlineDimensions(gripper);
    const planar::GripperRange range = planar::gripperRange(gripper);
    planar::DenseCandidateOptions dense;
    dense.max_candidates = max_grasps_;  // a request asks for at most this many
    detector_ = std::make_unique<planar::ImageGraspDetector>(
        planar::makeCandidatePredictor(model, candidates, dense), range, options);

    grasps_pub_ = pnh.advertise<graspldm_ros::GraspArray>("grasps", 1, true);
    markers_pub_ = pnh.advertise<visualization_msgs::MarkerArray>("grasp_markers", 1, true);
    if (publish_quality_) quality_pub_ = pnh.advertise<sensor_msgs::Image>("quality", 1, true);
    depth_sub_.subscribe(it_, "depth/image_raw", 1);
    info_sub_.subscribe(nh, "depth/camera_info", 1);
    sync_ = std::make_unique<Sync>(Policy(queue_size), depth_sub_, info_sub_);
    sync_->registerCallback(&PlanarGraspNode::onDepth, this);
    service_ = pnh.advertiseService("detect_grasps", &PlanarGraspNode::detect, this);
    ROS_INFO("planar_grasp_node: predictor %s, %s gripper, grasps in '%s'; images from %s + %s",
             detector_->predictor().name().c_str(), gripper_name_.c_str(), target_frame_.c_str(),
             depth_sub_.getTopic().c_str(), info_sub_.getTopic().c_str());
  }

 private:
  using Policy =
      message_filters::sync_policies::ApproximateTime<sensor_msgs::Image, sensor_msgs::CameraInfo>;
  using Sync = message_filters::Synchronizer<Policy>;

  void onDepth(const sensor_msgs::ImageConstPtr& image,
               const sensor_msgs::CameraInfoConstPtr& info) {
    std::lock_guard<std::mutex> lock(latest_mutex_);
    latest_image_ = image;
    latest_info_ = info;
  }

  /// The image as CV_32FC1 metres, after checking its encoding and layout against `info`.
  cv::Mat depthMetres(const sensor_msgs::Image& image, const sensor_msgs::CameraInfo& info) const {
    if (static_cast<std::uint64_t>(image.width) * image.height >
        static_cast<std::uint64_t>(max_pixels_))
      throw RequestError("the depth image has " + std::to_string(image.width) + "x" +
                         std::to_string(image.height) + " pixels, above ~max_image_pixels " +
                         std::to_string(max_pixels_));
    cv::Mat metres;
    try {
      metres = conv::depthImageMetres(image, static_cast<std::uint64_t>(max_pixels_));
    } catch (const conv::DepthImageError& e) {
      throw RequestError(e.what());
    }
    if (image.width != info.width || image.height != info.height)
      throw RequestError("the depth image is " + std::to_string(image.width) + "x" +
                         std::to_string(image.height) + " but its CameraInfo says " +
                         std::to_string(info.width) + "x" + std::to_string(info.height));
    return metres;
  }

  Eigen::Isometry3d lookup(const std::string& source, const ros::Time& stamp) {
    if (source.empty())
      throw RequestError("the depth image has no header.frame_id, so it cannot be placed in '" +
                         target_frame_ + "'");
    if (source == target_frame_) return Eigen::Isometry3d::Identity();
    try {
      return tf2::transformToEigen(
          tf_buffer_.lookupTransform(target_frame_, source, stamp, ros::Duration(tf_timeout_)));
    } catch (const tf2::TransformException& e) {
      throw RequestError("cannot transform from the image's frame '" + source + "' to '" +
                         target_frame_ + "': " + e.what());
    }
  }

  bool detect(graspldm_ros::DetectPlanarGrasps::Request& request,
              graspldm_ros::DetectPlanarGrasps::Response& response) {
    response.success = false;
    try {
      sensor_msgs::ImageConstPtr image;
      sensor_msgs::CameraInfoConstPtr info;
      if (!request.depth.data.empty()) {
        image = boost::make_shared<sensor_msgs::Image>(request.depth);
        info = boost::make_shared<sensor_msgs::CameraInfo>(request.camera_info);
      } else {
        std::lock_guard<std::mutex> lock(latest_mutex_);
        image = latest_image_;
        info = latest_info_;
      }
      if (!image)
        throw RequestError("no depth image + CameraInfo pair received yet on " +
                           depth_sub_.getTopic() + " and " + info_sub_.getTopic() +
                           " (or give one in the request)");

      planar::ImageGraspOptions options = detector_->options();
      if (request.num_grasps < 0 || request.num_grasps > max_grasps_)
        throw RequestError("num_grasps " + std::to_string(request.num_grasps) +
                           " is outside [0, ~max_grasps " + std::to_string(max_grasps_) + "]");
      if (request.num_grasps > 0) options.max_grasps = request.num_grasps;
      if (request.window_size < 0)
        throw RequestError("window_size must be >= 0 (0 = the node's window)");
      if (request.window_size > 0) {
        if (!std::isfinite(request.window_u) || !std::isfinite(request.window_v))
          throw RequestError("window_u and window_v must be finite (< 0 = the image centre)");
        options.window.size = request.window_size;
        options.window.centre_u = request.window_u >= 0.0f ? request.window_u : kNaN;
        options.window.centre_v = request.window_v >= 0.0f ? request.window_v : kNaN;
      }

      planar::CameraImage camera;
      camera.depth = depthMetres(*image, *info);
      camera.intrinsics.width = static_cast<int>(info->width);
      camera.intrinsics.height = static_cast<int>(info->height);
      camera.intrinsics.fx = info->K[0];
      camera.intrinsics.fy = info->K[4];
      camera.intrinsics.cx = info->K[2];
      camera.intrinsics.cy = info->K[5];
      camera.target_from_camera = lookup(image->header.frame_id, image->header.stamp);

      const planar::ImageGraspResult result = detector_->detect(camera, options);
      std::vector<gc::Grasp> grasps;
      grasps.reserve(result.grasps.size());
      for (const auto& g : result.grasps) grasps.push_back(g.grasp);
      std_msgs::Header header;
      header.frame_id = target_frame_;
      header.stamp = image->header.stamp.isZero() ? ros::Time::now() : image->header.stamp;
      response.grasps = conv::toMsg(grasps, {}, gripper_name_, header);
      response.success = true;
      response.message = detector_->predictor().name() + ": " + result.summary();
      grasps_pub_.publish(response.grasps);
      markers_pub_.publish(conv::graspMarkers(grasps, outline_, header, line_width_));
      if (publish_quality_) publishQuality(result.quality, image->header);
    } catch (const RequestError& e) {
      response.message = e.what();
    } catch (const planar::ImageGraspError& e) {
      response.message = e.what();
    } catch (const std::invalid_argument& e) {  // options of the request (ImageGraspOptions)
      response.message = e.what();
    } catch (const std::exception& e) {
      const std::string what = e.what();
      response.message =
          "detection failed: " + what.substr(0, std::min<std::size_t>(what.find('\n'), 300));
      ROS_ERROR("planar_grasp_node: detection failed: %s", what.c_str());
    }
    response.message = conv::replyText(response.message);
    if (!response.success) ROS_WARN("planar_grasp_node: %s", response.message.c_str());
    return true;
  }

  void publishQuality(const cv::Mat& quality, const std_msgs::Header& image_header) {
    if (quality.empty()) return;
    cv::Mat mono;
    quality.convertTo(mono, CV_8UC1, 255.0);
    cv_bridge::CvImage out(image_header, enc::MONO8, mono);
    quality_pub_.publish(out.toImageMsg());
  }

  image_transport::ImageTransport it_;
  image_transport::SubscriberFilter depth_sub_;
  message_filters::Subscriber<sensor_msgs::CameraInfo> info_sub_;
  std::unique_ptr<Sync> sync_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  std::unique_ptr<planar::ImageGraspDetector> detector_;
  graspldm_ros::generator::OutlineDimensions outline_;
  std::string target_frame_ = "world", gripper_name_;
  double tf_timeout_ = 0.5, line_width_ = 0.002;
  int max_grasps_ = 100, max_pixels_ = 4096 * 4096;
  bool publish_quality_ = true;
  ros::Publisher grasps_pub_, markers_pub_, quality_pub_;
  ros::ServiceServer service_;
  std::mutex latest_mutex_;
  sensor_msgs::ImageConstPtr latest_image_;
  sensor_msgs::CameraInfoConstPtr latest_info_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "planar_grasp_node");
  // Held outside the try: a start-up error must still be printed (the console lives with them).
  ros::NodeHandle nh, pnh("~");
  try {
    PlanarGraspNode node{nh, pnh};
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("planar_grasp_node: %s", e.what());
    return 1;
  }
  return 0;
}

// perception_node: depth image + CameraInfo → organised cloud → tf2 to ~target_frame at the
// image stamp → crop → voxel grid → table removal → object clusters.
//
// Subscribes  depth/image_raw (32FC1 m or 16UC1 mm, via image_transport) and depth/camera_info,
//             synchronised by stamp — remap them to a real RGB-D camera's topics.
// Publishes   ~scene_cloud (PointCloud2, cropped + voxelised), ~objects (DetectedObjects with
//             a cloud per object), ~object_cloud (every object's points in one PointCloud2, for
//             rviz), ~object_markers (MarkerArray of bounding boxes) and, with
//             ~obstacle_fill_holes_radius > 0, ~obstacle_cloud (every object's points segmented
//             again from the image with its holes filled from the nearer side: the rims stereo
//             and the flying-pixel test cut come back; for collision checks, published just
//             before ~objects with the same stamp).
// Parameters  ~target_frame (world), ~queue_size, ~tf_timeout, ~warn_period, and every field of
//             perception::SegmentationParams under the same name (config/nodes/perception.yaml).
//             ~median_kernel (0), ~median_min_noise (0), ~jump_edge_threshold (0),
//             ~jump_edge_radius (1), ~fill_holes_radius (0), ~smooth_sigma (0): the depth
//             pre-filter run before back-projection (perception/depth_filter.h; all off by default,
//             so clean depth goes through unchanged). ~obstacle_fill_holes_radius (0 = no
//             ~obstacle_cloud): r of that fill (1 .. 8). ~correct_depth_scale (false) undoes a
//             depth gain from the table plane, with the camera origin from the image's tf
//             (camera_x/y/z are not parameters).
//
// Bad input never stops the node: an unsupported encoding, an image whose size differs from its
// CameraInfo (or whose data is shorter than step × height), unusable intrinsics, a missing
// transform and a frame without a single valid depth each log their own ROS_WARN_THROTTLE
// (one per ~warn_period s per kind, so one problem cannot hide another) and publish nothing for
// that frame.
#include <memory>
#include <string>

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

#include "graspldm_ros/DetectedObjects.h"
#include "graspldm_ros/perception/depth_filter.h"
#include "graspldm_ros/perception/depth_segmenter.h"
#include "graspldm_ros/perception/depth_to_cloud.h"
#include "graspldm_ros/perception/object_segmentation.h"
#include "graspldm_ros/ros/cloud_conversions.h"
#include "graspldm_ros/ros/node_params.h"

namespace gp = graspldm_ros::perception;
namespace conv = graspldm_ros::conversions;

namespace {

gp::SegmentationParams loadParams(graspldm_ros::params::ParamReader& pnh) {
  gp::SegmentationParams p;
  auto get = [&](const char* name, float& value) {
    double v = value;
    pnh.param(name, v, v);
    value = static_cast<float>(v);
  };
  get("crop_min_x", p.crop_min_x);
  get("crop_min_y", p.crop_min_y);
  get("crop_min_z", p.crop_min_z);
  get("crop_max_x", p.crop_max_x);
  get("crop_max_y", p.crop_max_y);
  get("crop_max_z", p.crop_max_z);
  get("voxel_leaf", p.voxel_leaf);
  get("table_distance_threshold", p.table_distance_threshold);
  pnh.param("table_max_iterations", p.table_max_iterations, p.table_max_iterations);
  get("table_normal_x", p.table_normal_x);
  get("table_normal_y", p.table_normal_y);
  get("table_normal_z", p.table_normal_z);
  get("table_angle_tolerance", p.table_angle_tolerance);
  pnh.param("table_min_inliers", p.table_min_inliers, p.table_min_inliers);
  get("table_height_tolerance", p.table_height_tolerance);
  get("table_band", p.table_band);
  get("table_height", p.table_height);
  get("cluster_tolerance", p.cluster_tolerance);
  pnh.param("min_cluster_size", p.min_cluster_size, p.min_cluster_size);
  pnh.param("max_cluster_size", p.max_cluster_size, p.max_cluster_size);
  // Undo a depth gain (dex noise, docs/simulation.md) from the table plane; the camera origin is
  // taken per frame from the tf looked up for the image.
  pnh.param("correct_depth_scale", p.correct_depth_scale, p.correct_depth_scale);
  std::string order = "centroid";
  pnh.param<std::string>("object_order", order, order);
  if (order != "centroid" && order != "size") {
    throw std::invalid_argument("~object_order must be 'centroid' or 'size', got '" + order + "'");
  }
  p.order = order == "size" ? gp::ObjectOrder::kSize : gp::ObjectOrder::kCentroidXY;
  std::string method = "grid";
  pnh.param<std::string>("cluster_method", method, method);
  if (method == "grid") {
    p.cluster_search = gp::ClusterSearch::kGrid;
  } else if (method == "octree") {
    p.cluster_search = gp::ClusterSearch::kOctree;
  } else if (method == "kdtree") {
    p.cluster_search = gp::ClusterSearch::kKdTree;
  } else {
    throw std::invalid_argument("~cluster_method must be 'grid', 'octree' or 'kdtree', got '" +
                                method + "'");
  }
  p.validate();
  return p;
}

gp::DepthFilterParams loadFilterParams(graspldm_ros::params::ParamReader& pnh) {
  gp::DepthFilterParams p;
  pnh.param("median_kernel", p.median_kernel, p.median_kernel);
  double v = p.median_min_noise;
  pnh.param("median_min_noise", v, v);
  p.median_min_noise = static_cast<float>(v);
  v = p.jump_edge_threshold;
  pnh.param("jump_edge_threshold", v, v);
  p.jump_edge_threshold = static_cast<float>(v);
  pnh.param("jump_edge_radius", p.jump_edge_radius, p.jump_edge_radius);
  pnh.param("fill_holes_radius", p.fill_holes_radius, p.fill_holes_radius);
  v = p.smooth_sigma;
  pnh.param("smooth_sigma", v, v);
  p.smooth_sigma = static_cast<float>(v);
  p.validate();
  return p;
}

/// The depth filter's stages plus hole filling of ~obstacle_fill_holes_radius (0 = none).
gp::DepthFilterParams obstacleFilterParams(graspldm_ros::params::ParamReader& pnh,
                                           gp::DepthFilterParams p) {
  pnh.param("obstacle_fill_holes_radius", p.fill_holes_radius, 0);
  p.validate();
  return p;
}

geometry_msgs::Point toPoint(const Eigen::Vector3f& v) {
  geometry_msgs::Point p;
  p.x = v.x();
  p.y = v.y();
  p.z = v.z();
  return p;
}

class PerceptionNode {
 public:
  /// `reader` holds pnh's parameters; the caller rejects unknown ones after construction.
  PerceptionNode(ros::NodeHandle nh, ros::NodeHandle pnh, graspldm_ros::params::ParamReader& reader)
      : it_(nh),
        tf_listener_(tf_buffer_),
        params_(loadParams(reader)),
        filter_(loadFilterParams(reader)),
        obstacle_filter_(obstacleFilterParams(reader, filter_.params())) {
    reader.param<std::string>("target_frame", target_frame_, "world");
    reader.param("tf_timeout", tf_timeout_, 0.2);
    reader.param("warn_period", warn_period_, 5.0);
    int queue_size = 5;
    reader.param("queue_size", queue_size, queue_size);
    reader.allow({"image_transport"});  // read by image_transport's subscriber

    scene_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("scene_cloud", 1);
    objects_pub_ = pnh.advertise<graspldm_ros::DetectedObjects>("objects", 1);
    markers_pub_ = pnh.advertise<visualization_msgs::MarkerArray>("object_markers", 1);
    object_cloud_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("object_cloud", 1);
    if (obstacle_filter_.params().fill_holes_radius > 0) {
      obstacle_pub_ = pnh.advertise<sensor_msgs::PointCloud2>("obstacle_cloud", 1);
    }

    depth_sub_.subscribe(it_, "depth/image_raw", 1);
    info_sub_.subscribe(nh, "depth/camera_info", 1);
    sync_ = std::make_unique<Sync>(Policy(queue_size), depth_sub_, info_sub_);
    sync_->registerCallback(&PerceptionNode::onDepth, this);
    ROS_INFO("perception_node: %s + %s -> objects in '%s'", depth_sub_.getTopic().c_str(),
             info_sub_.getTopic().c_str(), target_frame_.c_str());
  }

 private:
  using Policy =
      message_filters::sync_policies::ApproximateTime<sensor_msgs::Image, sensor_msgs::CameraInfo>;
  using Sync = message_filters::Synchronizer<Policy>;

  void onDepth(const sensor_msgs::ImageConstPtr& image,
               const sensor_msgs::CameraInfoConstPtr& info) {
    namespace enc = sensor_msgs::image_encodings;
    const double period = warn_period_;
    if (image->encoding != enc::TYPE_32FC1 && image->encoding != enc::TYPE_16UC1) {
      ROS_WARN_THROTTLE(
          period,
          "perception_node: dropped a depth image with encoding '%s' (need 32FC1 metres or "
          "16UC1 millimetres)",
          image->encoding.c_str());
      return;
    }
    if (image->width != info->width || image->height != info->height) {
      ROS_WARN_THROTTLE(
          period, "perception_node: dropped a depth image of %ux%u: its CameraInfo says %ux%u",
          image->width, image->height, info->width, info->height);
      return;
    }
    const std::size_t bytes_per_pixel = image->encoding == enc::TYPE_32FC1 ? 4 : 2;
    if (image->width == 0 || image->height == 0 || image->step < image->width * bytes_per_pixel ||
        image->data.size() < static_cast<std::size_t>(image->step) * image->height) {
      ROS_WARN_THROTTLE(
          period, "perception_node: dropped a malformed %ux%u depth image (step %u, %zu bytes)",
          image->width, image->height, image->step, image->data.size());
      return;
    }
    gp::CameraIntrinsics intrinsics;
    intrinsics.width = static_cast<int>(info->width);
    intrinsics.height = static_cast<int>(info->height);
    intrinsics.fx = info->K[0];
    intrinsics.fy = info->K[4];
    intrinsics.cx = info->K[2];
    intrinsics.cy = info->K[5];
    try {
      const gp::CameraIntrinsics* current =
          segmenter_ ? &segmenter_->converter().intrinsics() : nullptr;
      if (!current || current->width != intrinsics.width || current->height != intrinsics.height ||
          current->fx != intrinsics.fx || current->fy != intrinsics.fy ||
          current->cx != intrinsics.cx || current->cy != intrinsics.cy) {
        segmenter_.reset();
        segmenter_ = std::make_unique<gp::DepthSegmenter>(intrinsics);
      }
    } catch (const std::exception& e) {
      ROS_WARN_THROTTLE(period, "perception_node: unusable CameraInfo: %s", e.what());
      return;
    }
    geometry_msgs::TransformStamped tf;
    try {
      tf = tf_buffer_.lookupTransform(target_frame_, image->header.frame_id, image->header.stamp,
                                      ros::Duration(tf_timeout_));
    } catch (const tf2::TransformException& e) {
      ROS_WARN_THROTTLE(period, "perception_node: no transform %s <- '%s' at %.3f: %s",
                        target_frame_.c_str(), image->header.frame_id.c_str(),
                        image->header.stamp.toSec(), e.what());
      return;
    }
    try {
      const cv_bridge::CvImageConstPtr depth = cv_bridge::toCvShare(image);
      const Eigen::Isometry3f world_from_camera = tf2::transformToEigen(tf).cast<float>();
      const cv::Mat* input = &depth->image;
      if (filter_.params().enabled()) {
        filter_.apply(depth->image, filtered_);
        input = &filtered_;
      }
      params_.setCameraOrigin(world_from_camera.translation());
      // Back-projection fused with the crop, buffers kept between frames (depth_segmenter.h).
      const gp::SegmentationResult result = segmenter_->segment(*input, world_from_camera, params_);
      if (result.finite_points == 0) {
        ROS_WARN_THROTTLE(period,
                          "perception_node: depth image at %.3f has no valid pixel (all NaN / 0)",
                          image->header.stamp.toSec());
        return;
      }
      if (obstacle_pub_) publishObstacles(depth->image, world_from_camera, image->header.stamp);
      publish(result, image->header.stamp);
    } catch (const std::exception& e) {
      ROS_WARN_THROTTLE(period, "perception_node: dropped a depth image (%s, %ux%u): %s",
                        image->encoding.c_str(), image->width, image->height, e.what());
    }
  }

  /// ~obstacle_cloud: the objects of the hole-filled image, all in one cloud.
  void publishObstacles(const cv::Mat& depth, const Eigen::Isometry3f& world_from_camera,
                        const ros::Time& stamp) {
    obstacle_filter_.apply(depth, obstacle_depth_);
    std_msgs::Header header;
    header.stamp = stamp;
    header.frame_id = target_frame_;
    obstacle_pub_.publish(conv::toPointCloud2(
        gp::allObjectPoints(segmenter_->segment(obstacle_depth_, world_from_camera, params_)),
        header));
  }

  void publish(const gp::SegmentationResult& result, const ros::Time& stamp) {
    std_msgs::Header header;
    header.stamp = stamp;
    header.frame_id = target_frame_;
    scene_pub_.publish(conv::toPointCloud2(result.scene, header));

    graspldm_ros::DetectedObjects msg;
    msg.header = header;
    msg.table_found = result.table.found;
    msg.table_plane = {result.table.a, result.table.b, result.table.c, result.table.d};
    msg.message = result.message;
    visualization_msgs::MarkerArray markers;
    visualization_msgs::Marker clear;
    clear.action = visualization_msgs::Marker::DELETEALL;
    markers.markers.push_back(clear);
    for (const auto& object : result.objects) {
      graspldm_ros::DetectedObject out;
      out.id = object.id;
      out.centroid = toPoint(object.centroid);
      out.bbox_min = toPoint(object.bbox_min);
      out.bbox_max = toPoint(object.bbox_max);
      Eigen::Isometry3d box = Eigen::Isometry3d::Identity();
      box.linear() = object.obb_rotation.cast<double>();
      box.translation() = object.obb_center.cast<double>();
      out.box_pose = tf2::toMsg(box);
      out.box_size.x = 2 * object.obb_half_extents.x();
      out.box_size.y = 2 * object.obb_half_extents.y();
      out.box_size.z = 2 * object.obb_half_extents.z();
      out.cloud = conv::toPointCloud2(object.points, header);
      msg.objects.push_back(out);

      visualization_msgs::Marker marker;
      marker.header = header;
      marker.ns = "objects";
      marker.id = object.id;
      marker.type = visualization_msgs::Marker::CUBE;
      marker.pose = out.box_pose;
      marker.scale = out.box_size;
      marker.color.r = 0.2f;
      marker.color.g = 0.8f;
      marker.color.b = 0.3f;
      marker.color.a = 0.4f;
      markers.markers.push_back(marker);
    }
    objects_pub_.publish(msg);
    markers_pub_.publish(markers);
    if (object_cloud_pub_.getNumSubscribers() > 0) {
      object_cloud_pub_.publish(conv::toPointCloud2(gp::allObjectPoints(result), header));
    }
    ROS_DEBUG("perception_node: %zu objects in %.1f ms%s%s", result.objects.size(),
              result.timings.total_ms, result.message.empty() ? "" : ": ", result.message.c_str());
  }

  image_transport::ImageTransport it_;
  image_transport::SubscriberFilter depth_sub_;
  message_filters::Subscriber<sensor_msgs::CameraInfo> info_sub_;
  std::unique_ptr<Sync> sync_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  ros::Publisher scene_pub_, objects_pub_, markers_pub_, object_cloud_pub_, obstacle_pub_;
  gp::SegmentationParams params_;
  gp::DepthFilter filter_;
  gp::DepthFilter
      obstacle_filter_;  // filter_'s stages + hole filling (~obstacle_fill_holes_radius)
  cv::Mat filtered_, obstacle_depth_;
  std::string target_frame_;
  double tf_timeout_ = 0.2;
  double warn_period_ = 5.0;
  std::unique_ptr<gp::DepthSegmenter> segmenter_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "perception_node");
  ros::NodeHandle nh, pnh("~");  // held outside the try so that a start-up error is printed
  try {
    graspldm_ros::params::ParamReader reader(pnh);
    PerceptionNode node{nh, pnh, reader};
    for (const std::string& unknown : reader.rejectUnknown()) {
      ROS_WARN("perception_node: ignoring unknown parameter %s/%s", reader.ns().c_str(),
               unknown.c_str());
    }
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("perception_node: %s", e.what());
    return 1;
  }
  return 0;
}

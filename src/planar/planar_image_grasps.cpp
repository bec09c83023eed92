#include "graspldm_ros/planar/planar_image_grasps.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "graspldm_ros/planar/planar_dataset.h"

namespace graspldm_ros::planar {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMinWindow = 8;

bool validDepth(float d) { return std::isfinite(d) && d > 0.0f; }

std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, fmt, a, b, c);
  return buffer;
}

}  // namespace

WideOpening wideOpeningFromString(const std::string& name) {
  if (name == "drop") return WideOpening::kDrop;
  if (name == "clamp") return WideOpening::kClamp;
  throw std::invalid_argument("wide openings must be 'drop' or 'clamp', got '" + name + "'");
}

void ImageGraspOptions::validate() const {
  if (window.size < 0) throw std::invalid_argument("window size must be >= 0 (0 = fit the image)");
  if (input_size < kMinWindow || input_size > 4096)
    throw std::invalid_argument("input_size must be in [8, 4096], got " +
                                std::to_string(input_size));
  if (max_grasps < 1) throw std::invalid_argument("max_grasps must be >= 1");
  if (!(height_rule.grasp_depth >= 0.0) || !std::isfinite(height_rule.grasp_depth))
    throw std::invalid_argument("grasp_depth must be finite and >= 0");
  if (!(height_rule.min_tcp_height >= 0.0) || !std::isfinite(height_rule.min_tcp_height))
    throw std::invalid_argument("min_tcp_height must be finite and >= 0");
  if (height_rule.window < 1 || height_rule.window % 2 == 0 || height_rule.window > 51)
    throw std::invalid_argument("depth_window must be odd, 1 .. 51");
  if (!std::isfinite(table_z)) throw std::invalid_argument("table height must be finite");
  if (!(max_tilt_deg >= 0.0 && max_tilt_deg < 90.0))
    throw std::invalid_argument("max_tilt_deg must be in [0, 90)");
  if (!(min_valid_fraction >= 0.0 && min_valid_fraction <= 1.0))
    throw std::invalid_argument("min_valid_fraction must be in [0, 1]");
}

WindowPlacement placeWindow(const ImageWindow& window, int width, int height) {
  const int fit = std::min(width, height);
  const int size = window.size == 0 ? fit : window.size;
  if (size < kMinWindow)
    throw ImageGraspError("the window of " + std::to_string(size) + " px is below " +
                          std::to_string(kMinWindow) + " px");
  if (size > fit)
    throw ImageGraspError("the window of " + std::to_string(size) + " px does not fit the " +
                          std::to_string(width) + "x" + std::to_string(height) +
                          " image (0 = the largest square that fits)");
  const bool u_set = !std::isnan(window.centre_u), v_set = !std::isnan(window.centre_v);
  if ((u_set && !std::isfinite(window.centre_u)) || (v_set && !std::isfinite(window.centre_v)))
    throw ImageGraspError("the window centre must be finite");
  const double cu = u_set ? window.centre_u : 0.5 * (width - 1);
  const double cv = v_set ? window.centre_v : 0.5 * (height - 1);
  // Pixel centres of the window: x0 .. x0 + size − 1, middle at x0 + (size − 1) / 2.
  const auto corner = [&](double c, int extent) {
    const double x0 = std::round(c - 0.5 * (size - 1));
    return static_cast<int>(std::clamp(x0, 0.0, static_cast<double>(extent - size)));
  };
  return {corner(cu, width), corner(cv, height), size};
}

double cameraTiltDeg(const Eigen::Isometry3d& target_from_camera) {
  const Eigen::Vector3d axis = target_from_camera.linear().col(2).normalized();
  const double c = std::clamp(-axis.z(), -1.0, 1.0);
  return std::acos(c) * 180.0 / kPi;
}

cv::Mat resizeValidDepth(const cv::Mat& depth, int size) {
  const cv::Size out(size, size);
  bool all_valid = true;
  for (int r = 0; r < depth.rows && all_valid; ++r) {
    const float* in = depth.ptr<float>(r);
    for (int c = 0; c < depth.cols; ++c) {
      if (!validDepth(in[c])) {
        all_valid = false;
        break;
      }
    }
  }
  cv::Mat result;
  if (all_valid) {  // the common case of a simulated or hole-free image: the plain area resize
    cv::resize(depth, result, out, 0, 0, cv::INTER_AREA);
    return result;
  }
  // (depth · valid, valid) in one two-channel image, one resize, then the weighted mean.
  cv::Mat pair(depth.size(), CV_32FC2);
  for (int r = 0; r < depth.rows; ++r) {
    const float* in = depth.ptr<float>(r);
    cv::Vec2f* p = pair.ptr<cv::Vec2f>(r);
    for (int c = 0; c < depth.cols; ++c) {
      const bool ok = validDepth(in[c]);
      p[c] = cv::Vec2f(ok ? in[c] : 0.0f, ok ? 1.0f : 0.0f);
    }
  }
  cv::Mat resized;
  cv::resize(pair, resized, out, 0, 0, cv::INTER_AREA);
  result.create(out, CV_32FC1);
  for (int r = 0; r < size; ++r) {
    const cv::Vec2f* p = resized.ptr<cv::Vec2f>(r);
    float* o = result.ptr<float>(r);
    for (int c = 0; c < size; ++c) {
      // 1e-6: a weight that is rounding noise of an all-invalid area is no reading.
      o[c] = p[c][1] > 1e-6f ? p[c][0] / p[c][1] : std::numeric_limits<float>::quiet_NaN();
    }
  }
  return result;
}

cv::Mat renderQuality(int rows, int cols, const std::vector<PlanarGrasp>& rectangles) {
  cv::Mat q(rows, cols, CV_32FC1, cv::Scalar(0.0f));
  for (const PlanarGrasp& g : rectangles) {
    if (!std::isfinite(g.x) || !std::isfinite(g.y) || !std::isfinite(g.angle) || !(g.width > 0.0) ||
        !(g.jaw > 0.0) || !std::isfinite(g.score))
      continue;
    const float score = static_cast<float>(std::clamp(g.score, 0.0, 1.0));
    const double ca = std::cos(g.angle), sa = std::sin(g.angle);
    const double half_u = g.width / 6.0, half_v = g.jaw / 2.0;  // centre third × full jaw
    const double reach = std::hypot(half_u, half_v) + 1.0;
    const int r0 = std::max(0, static_cast<int>(std::floor(g.y - reach)));
    const int r1 = std::min(rows - 1, static_cast<int>(std::ceil(g.y + reach)));
    const int c0 = std::max(0, static_cast<int>(std::floor(g.x - reach)));
    const int c1 = std::min(cols - 1, static_cast<int>(std::ceil(g.x + reach)));
    for (int r = r0; r <= r1; ++r) {
      float* row = q.ptr<float>(r);
      for (int c = c0; c <= c1; ++c) {
        const double dx = c - g.x, dy = r - g.y;
        const double u = dx * ca + dy * sa, v = -dx * sa + dy * ca;
        if (std::abs(u) <= half_u && std::abs(v) <= half_v) row[c] = std::max(row[c], score);
      }
    }
  }
  return q;
}

std::unique_ptr<PlanarPredictor> makeImagePredictor(const std::string& name) {
  if (name == "oracle")
    throw std::invalid_argument(
        "the 'oracle' planar predictor reads a dataset scene's grasp labels, which a camera "
        "image does not have: use 'geometric' or a trained model directory");
  return makePlanarPredictor(name);
}

std::string ImageGraspResult::summary() const {
  std::ostringstream out;
  out << grasps.size() << " grasp(s) of " << predicted << " predicted in the " << window.size
      << " px window at (" << window.x0 << ", " << window.y0 << ")";
  if (dropped_wide > 0) out << "; " << dropped_wide << " dropped: opening above the gripper's";
  if (dropped_invalid > 0) out << "; " << dropped_invalid << " dropped: no grasp height";
  if (clamped > 0) out << "; " << clamped << " opening(s) clamped into the gripper's range";
  out << format("; camera tilt %.1f deg, %.0f %% of the window with depth", tilt_deg,
                100.0 * valid_fraction);
  return out.str();
}

GripperRange gripperRange(const core::GripperModel& gripper) {
  GripperRange r;
  r.min_opening = gripper.minOpening();
  r.max_opening = gripper.maxOpening();
  r.tcp_depth = gripper.tcpDepth();
  r.max_grasp_depth = maxGraspDepth(gripper);
  return r;
}

ImageGraspDetector::ImageGraspDetector(std::unique_ptr<PlanarPredictor> predictor,
                                       const GripperRange& gripper,
                                       const ImageGraspOptions& options)
    : predictor_(std::move(predictor)), gripper_(gripper), options_(options) {
  if (!predictor_) throw std::invalid_argument("ImageGraspDetector: no predictor");
  if (!(gripper_.min_opening >= 0.0) || !(gripper_.max_opening > gripper_.min_opening) ||
      !std::isfinite(gripper_.max_opening) || !std::isfinite(gripper_.tcp_depth))
    throw std::invalid_argument("ImageGraspDetector: the gripper's opening range is empty");
  options_.validate();
}

ImageGraspResult ImageGraspDetector::detect(const CameraImage& image,
                                            const ImageGraspOptions& options) const {
  options.validate();
  if (image.depth.empty() || image.depth.type() != CV_32FC1)
    throw ImageGraspError(
        "the depth image must be CV_32FC1 metres (got an empty image or "
        "another type)");
  const sim::CameraIntrinsics& k = image.intrinsics;
  try {
    k.validate();
  } catch (const std::invalid_argument& e) {
    throw ImageGraspError(std::string("unusable camera intrinsics: ") + e.what());
  }
  // A principal point far outside the image puts every pixel's ray at a grazing angle: the
  // window is then no top-down view whatever the camera's tilt, and the height rule would place
  // grasps kilometres away. Cropped calibrations keep it near the image; allow one image size
  // beyond each edge.
  if (!(k.cx >= -k.width && k.cx <= 2.0 * k.width && k.cy >= -k.height && k.cy <= 2.0 * k.height))
    throw ImageGraspError(
        format("unusable camera intrinsics: the principal point (%.6g, %.6g) "
               "is more than one image size outside the image",
               k.cx, k.cy));
  if (k.width != image.depth.cols || k.height != image.depth.rows)
    throw ImageGraspError("the depth image is " + std::to_string(image.depth.cols) + "x" +
                          std::to_string(image.depth.rows) + " but its intrinsics say " +
                          std::to_string(k.width) + "x" + std::to_string(k.height));
  if (!image.target_from_camera.matrix().allFinite() ||
      !core::isRotation(image.target_from_camera.linear(), 1e-4))
    throw ImageGraspError("the camera pose is not a finite rigid transform");

  ImageGraspResult result;
  result.tilt_deg = cameraTiltDeg(image.target_from_camera);
  if (!(result.tilt_deg <= options.max_tilt_deg))
    throw ImageGraspError(
        format("the camera is tilted %.1f deg from looking straight down the target frame's -z "
               "(limit %.1f deg): the planar predictors need a top-down view",
               result.tilt_deg, options.max_tilt_deg));

  result.window = placeWindow(options.window, k.width, k.height);
  const WindowPlacement& w = result.window;
  const cv::Mat crop = image.depth(cv::Rect(w.x0, w.y0, w.size, w.size));
  int valid = 0;
  for (int r = 0; r < crop.rows; ++r) {
    const float* row = crop.ptr<float>(r);
    for (int c = 0; c < crop.cols; ++c) valid += validDepth(row[c]) ? 1 : 0;
  }
  result.valid_fraction = static_cast<double>(valid) / (static_cast<double>(w.size) * w.size);
  if (valid == 0 || result.valid_fraction < options.min_valid_fraction)
    throw ImageGraspError(format(
        "only %.1f %% of the window's pixels have a depth (NaN or 0 elsewhere; at least %.0f %% "
        "needed)",
        100.0 * result.valid_fraction, 100.0 * options.min_valid_fraction));

  PlanarView camera;
  camera.intrinsics = k;
  camera.camera_from_world = image.target_from_camera.inverse();
  camera.table_z = options.table_z;
  const int n = options.input_size;
  result.input_view = camera.cropped(w.x0, w.y0, w.size, w.size, n, n);
  result.input_depth = resizeValidDepth(crop, n);

  PlanarScene scene;
  scene.object = "camera";
  scene.depth = result.input_depth;
  scene.view = result.input_view;
  const std::vector<PlanarGrasp> ranked = predictor_->predict(scene);
  result.predicted = static_cast<int>(ranked.size());
  if (options.quality_image) result.quality = renderQuality(n, n, ranked);

  GraspHeightRule height_rule = options.height_rule;
  height_rule.max_depth = std::min(height_rule.max_depth, gripper_.max_grasp_depth);
  for (const PlanarGrasp& rectangle : ranked) {
    if (static_cast<int>(result.grasps.size()) >= options.max_grasps) break;
    const TopDownGrasp top = toTopDown(rectangle, result.input_depth, result.input_view,
                                       gripper_.tcp_depth, height_rule);
    if (!top.valid || !top.grasp.pose.matrix().allFinite() || !std::isfinite(top.grasp.width)) {
      ++result.dropped_invalid;
      continue;
    }
    ImageGrasp out;
    out.grasp = top.grasp;
    out.rectangle = rectangle;
    out.tcp = top.tcp;
    out.surface_z = top.surface_z;
    out.predicted_opening = top.grasp.width;
    constexpr double tolerance = 1e-9;  // as core::GripperModel::kOpeningTolerance
    if (out.predicted_opening > gripper_.max_opening + tolerance) {
      if (options.wide_openings == WideOpening::kDrop) {
        ++result.dropped_wide;
        continue;
      }
      out.grasp.width = gripper_.max_opening;
      out.clamped = true;
    } else if (out.predicted_opening < gripper_.min_opening - tolerance) {
      out.grasp.width = gripper_.min_opening;
      out.clamped = true;
    }
    out.grasp.confidence = std::clamp(rectangle.score, 0.0, 1.0);
    result.clamped += out.clamped ? 1 : 0;
    result.grasps.push_back(out);
  }
  return result;
}

}  // namespace graspldm_ros::planar

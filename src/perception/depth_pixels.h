// Pixel helpers shared by the depth front end (depth_to_cloud.cpp, depth_filter.cpp): the
// depth encodings of depth_image_proc (32FC1 metres, 16UC1 millimetres; 0 / NaN / inf invalid).
// Internal to src/perception.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include <opencv2/core.hpp>

namespace graspldm_ros::perception::detail {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

/// Depth in metres, or NaN if the pixel is invalid. Branch-free so that the loops vectorise.
inline float metres(float raw) { return (raw > 0.0f && raw < kInf) ? raw : kNaN; }
inline float metres(std::uint16_t raw) {
  return raw != 0 ? 0.001f * static_cast<float>(raw) : kNaN;
}

/// "CV_32FC1" etc. for error messages.
inline std::string typeName(int type) {
  switch (type) {
    case CV_8UC1:
      return "CV_8UC1";
    case CV_8UC3:
      return "CV_8UC3";
    case CV_16UC1:
      return "CV_16UC1";
    case CV_16SC1:
      return "CV_16SC1";
    case CV_32SC1:
      return "CV_32SC1";
    case CV_32FC1:
      return "CV_32FC1";
    case CV_64FC1:
      return "CV_64FC1";
    default:
      return "OpenCV type " + std::to_string(type);
  }
}

}  // namespace graspldm_ros::perception::detail

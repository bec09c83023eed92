// The one exception type of the analytic grasp quality library (graspldm_ros::quality).
//
// A separate header so that every part of the library (contacts, wrench space, the combined
// metric) can throw it without pulling in the others.
#pragma once

#include <stdexcept>

namespace graspldm_ros::quality {

/// Thrown for invalid input: an empty or malformed mesh, a non-finite pose, a width ≤ 0, a
/// negative friction coefficient, fewer than three cone edges, a torque scale ≤ 0, ...
/// Degenerate *geometry* (a grasp that misses, a flat wrench hull) is never an error: it is
/// reported in the result structs instead, because it is an ordinary outcome for a sampled grasp.
class QualityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace graspldm_ros::quality

// The project's grasp type and the pose representations the rest of the code converts between.
//
// Convention (docs/conventions.md): a grasp pose is the pose of the gripper base frame with +z the
// approach direction and +x the finger closing axis (the ACRONYM convention for the Panda hand).
// The point between the finger pads (TCP) lies `tcp_depth` along +z.
#pragma once

#include <map>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace graspldm_ros {
namespace core {

/// Thrown for a pose or rotation that cannot represent a rigid grasp.
class GraspError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

using Vector6d = Eigen::Matrix<double, 6, 1>;

/// One parallel-jaw grasp.
struct Grasp {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< gripper base frame, see above
  double width = 0.0;                                      ///< finger opening, m
  double confidence = 0.0;                  ///< sigmoid of the classifier logit, [0, 1]
  std::map<std::string, double> qualities;  ///< named qualities (object_in_gripper, epsilon, ...)
};

/// Default tolerance for "is this a rotation matrix": |RᵀR − I|∞ and |det R − 1|.
constexpr double kRotationTolerance = 1e-6;

/// True when `rotation` is orthonormal with determinant +1 within `tolerance`.
bool isRotation(const Eigen::Matrix3d& rotation, double tolerance = kRotationTolerance);

/// ACRONYM 4×4 homogeneous transform → isometry. Throws GraspError when the last row is not
/// (0 0 0 1), an entry is not finite, or the rotation block is not orthonormal.
Eigen::Isometry3d isometryFromMatrix(const Eigen::Matrix4d& matrix,
                                     double tolerance = kRotationTolerance);

/// Isometry → 4×4 homogeneous transform (exactly representable, so lossless).
Eigen::Matrix4d matrixFromIsometry(const Eigen::Isometry3d& pose);

/// Modified Rodrigues parameters p = q_xyz / (1 + q_w) of a rotation, with the quaternion sign
/// chosen so q_w ≥ 0 and therefore |p| ≤ 1 (the canonical one of the two MRP sets).
Eigen::Vector3d mrpFromRotation(const Eigen::Matrix3d& rotation);

/// Rotation from any MRP vector (the shadow set with |p| > 1 is accepted too).
Eigen::Matrix3d rotationFromMrp(const Eigen::Vector3d& mrp);

/// Maps an MRP vector to its canonical set (|p| ≤ 1) representing the same rotation.
Eigen::Vector3d canonicalMrp(const Eigen::Vector3d& mrp);

/// [t, MRP]: the 6-vector the reference GraspLDM learns on (before its t/0.05, MRP/0.5 scaling).
Vector6d translationMrpFromPose(const Eigen::Isometry3d& pose);
Eigen::Isometry3d poseFromTranslationMrp(const Vector6d& t_mrp);

/// 6D rotation representation (Zhou et al. 2019): the first two columns of R, stacked.
Vector6d rotation6dFromRotation(const Eigen::Matrix3d& rotation);

/// Rotation from a 6D vector by Gram–Schmidt; works for any non-degenerate (unnormalised) input,
/// as produced by a network. Throws GraspError when the two columns are (nearly) parallel.
Eigen::Matrix3d rotationFrom6d(const Vector6d& r6);

/// Pose of the TCP (the point between the finger pads) for a grasp pose.
Eigen::Isometry3d tcpPose(const Eigen::Isometry3d& grasp_pose, double tcp_depth);

/// Re-targets a grasp to a gripper with another TCP depth (e.g. Panda 0.1034 m → WidowX
/// 0.093575 m): the TCP pose is kept, so the fingers close on the same points, and the base is
/// moved along the approach axis. Width is clamped into [min_width, max_width] of the target.
Grasp mapGraspTcpDepth(const Grasp& grasp, double from_tcp_depth, double to_tcp_depth,
                       double to_min_width, double to_max_width);

/// Empty when the grasp can be executed by a gripper with the given opening range; otherwise a
/// short reason ("width 0.12 m outside [0, 0.08]", "pose has NaN", "rotation not orthonormal").
std::string graspProblem(const Grasp& grasp, double min_width, double max_width);

}  // namespace core
}  // namespace graspldm_ros

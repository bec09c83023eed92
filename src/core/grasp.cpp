#include "graspldm_ros/core/grasp.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace graspldm_ros {
namespace core {

bool isRotation(const Eigen::Matrix3d& rotation, double tolerance) {
  if (!rotation.allFinite()) return false;
  const double orthogonality =
      (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return orthogonality <= tolerance && std::abs(rotation.determinant() - 1.0) <= tolerance;
}

Eigen::Isometry3d isometryFromMatrix(const Eigen::Matrix4d& matrix, double tolerance) {
  if (!matrix.allFinite()) throw GraspError("transform has non-finite entries");
  const Eigen::RowVector4d last_row = matrix.row(3);
  if ((last_row - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > tolerance) {
    std::ostringstream msg;
    msg << "transform is not homogeneous: last row is [" << last_row << "], expected [0 0 0 1]";
    throw GraspError(msg.str());
  }
  const Eigen::Matrix3d rotation = matrix.topLeftCorner<3, 3>();
  if (!isRotation(rotation, tolerance)) {
    std::ostringstream msg;
    msg << "transform rotation is not orthonormal with det +1 (|RᵀR − I|∞ = "
        << (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff()
        << ", det = " << rotation.determinant() << ")";
    throw GraspError(msg.str());
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation;
  pose.translation() = matrix.topRightCorner<3, 1>();
  return pose;
}

Eigen::Matrix4d matrixFromIsometry(const Eigen::Isometry3d& pose) {
  Eigen::Matrix4d matrix = Eigen::Matrix4d::Identity();
  matrix.topLeftCorner<3, 3>() = pose.linear();
  matrix.topRightCorner<3, 1>() = pose.translation();
  return matrix;
}

Eigen::Vector3d mrpFromRotation(const Eigen::Matrix3d& rotation) {
  Eigen::Quaterniond q(rotation);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // q and −q are the same rotation; pick |p| ≤ 1
  return q.vec() / (1.0 + q.w());
}

Eigen::Matrix3d rotationFromMrp(const Eigen::Vector3d& mrp) {
  if (!mrp.allFinite()) throw GraspError("MRP vector has non-finite entries");
  const double n2 = mrp.squaredNorm();
  const Eigen::Quaterniond q((1.0 - n2) / (1.0 + n2), 2.0 * mrp.x() / (1.0 + n2),
                             2.0 * mrp.y() / (1.0 + n2), 2.0 * mrp.z() / (1.0 + n2));
  return q.normalized().toRotationMatrix();
}

Eigen::Vector3d canonicalMrp(const Eigen::Vector3d& mrp) {
  const double n2 = mrp.squaredNorm();
  return n2 > 1.0 ? Eigen::Vector3d(-mrp / n2) : mrp;
}

Vector6d translationMrpFromPose(const Eigen::Isometry3d& pose) {
  Vector6d t_mrp;
  t_mrp << pose.translation(), mrpFromRotation(pose.linear());
  return t_mrp;
}

Eigen::Isometry3d poseFromTranslationMrp(const Vector6d& t_mrp) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotationFromMrp(t_mrp.tail<3>());
  pose.translation() = t_mrp.head<3>();
  return pose;
}

Vector6d rotation6dFromRotation(const Eigen::Matrix3d& rotation) {
  Vector6d r6;
  r6 << rotation.col(0), rotation.col(1);
  return r6;
}

Eigen::Matrix3d rotationFrom6d(const Vector6d& r6) {
  if (!r6.allFinite()) throw GraspError("6D rotation has non-finite entries");
  const Eigen::Vector3d a1 = r6.head<3>();
  const Eigen::Vector3d a2 = r6.tail<3>();
  constexpr double kMinNorm = 1e-9;
  if (a1.norm() < kMinNorm) throw GraspError("6D rotation: first column is zero");
  const Eigen::Vector3d b1 = a1.normalized();
  const Eigen::Vector3d a2_perp = a2 - b1.dot(a2) * b1;
  if (a2_perp.norm() < kMinNorm * std::max(1.0, a2.norm())) {
    throw GraspError("6D rotation: the two columns are parallel");
  }
  const Eigen::Vector3d b2 = a2_perp.normalized();
  Eigen::Matrix3d rotation;
  rotation << b1, b2, b1.cross(b2);
  return rotation;
}

Eigen::Isometry3d tcpPose(const Eigen::Isometry3d& grasp_pose, double tcp_depth) {
  return grasp_pose * Eigen::Translation3d(0, 0, tcp_depth);
}

Grasp mapGraspTcpDepth(const Grasp& grasp, double from_tcp_depth, double to_tcp_depth,
                       double to_min_width, double to_max_width) {
  Grasp mapped = grasp;
  mapped.pose = tcpPose(grasp.pose, from_tcp_depth) * Eigen::Translation3d(0, 0, -to_tcp_depth);
  mapped.width = std::clamp(grasp.width, to_min_width, to_max_width);
  return mapped;
}

std::string graspProblem(const Grasp& grasp, double min_width, double max_width) {
  std::ostringstream msg;
  if (!grasp.pose.matrix().allFinite()) return "pose has non-finite entries";
  if (!isRotation(grasp.pose.linear(), 1e-4)) return "pose rotation is not orthonormal";
  if (!std::isfinite(grasp.width)) return "width is not finite";
  constexpr double kWidthSlack = 1e-6;  // float32 messages round the limits
  if (grasp.width < min_width - kWidthSlack || grasp.width > max_width + kWidthSlack) {
    msg << "width " << grasp.width << " m outside [" << min_width << ", " << max_width << "] m";
    return msg.str();
  }
  return {};
}

}  // namespace core
}  // namespace graspldm_ros

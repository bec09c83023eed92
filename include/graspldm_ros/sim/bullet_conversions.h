// Eigen ↔ Bullet for poses and vectors. Bullet is built in single precision here, so these
// round to float on the way in; fromBt renormalises the quaternion so a pose read back is
// exactly rigid.
#pragma once

#include <Eigen/Geometry>
#include <LinearMath/btTransform.h>

namespace graspldm_ros::sim {

inline btVector3 toBt(const Eigen::Vector3d& v) {
  return btVector3(static_cast<btScalar>(v.x()), static_cast<btScalar>(v.y()),
                   static_cast<btScalar>(v.z()));
}

inline btTransform toBt(const Eigen::Isometry3d& pose) {
  const Eigen::Quaterniond q(pose.linear());
  return btTransform(btQuaternion(static_cast<btScalar>(q.x()), static_cast<btScalar>(q.y()),
                                  static_cast<btScalar>(q.z()), static_cast<btScalar>(q.w())),
                     toBt(pose.translation()));
}

inline Eigen::Isometry3d fromBt(const btTransform& t) {
  const btQuaternion q = t.getRotation();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  const btVector3& o = t.getOrigin();
  pose.translation() = Eigen::Vector3d(o.x(), o.y(), o.z());
  return pose;
}

}  // namespace graspldm_ros::sim

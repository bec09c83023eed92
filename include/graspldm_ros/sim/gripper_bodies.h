// A free-floating parallel-jaw gripper as Bullet bodies, built from a core::GripperModel, for any
// btDiscreteDynamicsWorld (the pick executor puts it into the shared SimWorld).
//
// Construction (the same model as the grasp trial, sim/grasp_trial.h, which could switch to this
// builder later):
//   - hand: every collision box of the model except the two fingers' links, one kinematic body
//     in the grasp frame (+z approach, +x closing). Moved by moveHandTo(): the hand keeps its
//     start pose during a step with exactly the velocity that reaches the target at the step's
//     end, and is put there afterwards, so the fingers' joints never see the hand one step ahead;
//   - fingers: each finger link's boxes, one dynamic body in the link's principal frame (URDF
//     inertial; a large rotational inertia stands in for the finger's rail), on a prismatic
//     joint (btGeneric6DofSpring2Constraint, one free motorised linear axis with the URDF limits)
//     whose velocity motor is capped at the finger force (URDF effort by default);
//   - a coupling row keeps both fingers at the same distance from the hand's centre, like the
//     URDF mimic joint (without it a clamped object and both fingers drift along x together).
// Every body uses the collision group kGripperGroup and does not collide with its own group.
//
// GripperShapes is immutable once built (share it between executions); GripperBodies adds the
// bodies and constraints to a world and removes them again in its destructor.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "graspldm_ros/core/gripper_model.h"

class btCollisionObject;
class btCollisionShape;
class btCompoundShape;
class btDiscreteDynamicsWorld;
class btGeneric6DofSpring2Constraint;
class btRigidBody;
class btTypedConstraint;

namespace graspldm_ros::sim {

/// Bullet collision filter group of the gripper bodies (not one of Bullet's predefined groups).
constexpr int kGripperGroup = 1 << 6;

struct GripperBodyOptions {
  double finger_force = -1.0;  ///< N per finger; <= 0: the URDF effort of the finger joint
  /// Upper bound on the finger force (N, <= 0: none): the URDF effort is a joint limit, not the
  /// grip a hand applies (Franka Hand: 70 N continuous for both fingers, the URDF says 100 N each).
  double max_finger_force = -1.0;
  double finger_mass = -1.0;        ///< kg per finger; <= 0: the URDF inertial
  double finger_inertia = 0.1;      ///< kg m², each principal moment; <= 0: the URDF inertial
  double friction = 1.0;            ///< Bullet multiplies it with the other body's friction
  double margin = 0.0005;           ///< m, collision margin of the boxes (kept inside them)
  bool polyhedral_features = true;  ///< face-clipping contact manifolds for the boxes
  bool couple_fingers = true;       ///< mimic-joint coupling row (see the top of this file)
};

/// The gripper's Bullet shapes and mass properties, built once from the model.
class GripperShapes {
 public:
  struct Finger {
    std::string link;
    int side = +1;                     ///< +1: on the +x side of the grasp frame (opens towards +x)
    btCompoundShape* shape = nullptr;  ///< boxes in the body (principal) frame
    Eigen::Isometry3d body_in_link = Eigen::Isometry3d::Identity();
    double mass = 0.0;
    Eigen::Vector3d moments = Eigen::Vector3d::Zero();
    double force = 0.0;  ///< N, motor limit
  };

  /// Throws core::GripperModelError for a model without two finger pads.
  GripperShapes(core::GripperModel gripper, const GripperBodyOptions& options = {});
  ~GripperShapes();
  GripperShapes(const GripperShapes&) = delete;
  GripperShapes& operator=(const GripperShapes&) = delete;

  const core::GripperModel& gripper() const { return gripper_; }
  const GripperBodyOptions& options() const { return options_; }
  btCompoundShape* handShape() const { return hand_shape_; }
  const std::array<Finger, 2>& fingers() const { return fingers_; }

 private:
  core::GripperModel gripper_;
  GripperBodyOptions options_;
  std::vector<std::unique_ptr<btCollisionShape>> owned_;  ///< children first, compounds last
  btCompoundShape* hand_shape_ = nullptr;
  std::array<Finger, 2> fingers_;
};

/// One gripper instance in a world. Not copyable; the world and the shapes must outlive it.
class GripperBodies {
 public:
  /// Adds the hand at `grasp_pose` (grasp frame in the world) with the fingers at `opening`
  /// (clamped into the model's range), at rest, motors holding. `collides_with` is the filter
  /// mask (kGripperGroup is always taken out of it).
  GripperBodies(btDiscreteDynamicsWorld& world, const GripperShapes& shapes,
                const Eigen::Isometry3d& grasp_pose, double opening, int collides_with = -1);
  /// Removes every body and constraint it added.
  ~GripperBodies();
  GripperBodies(const GripperBodies&) = delete;
  GripperBodies& operator=(const GripperBodies&) = delete;

  /// Call before one world step: the hand will be at `target` (grasp frame) after it.
  void moveHandTo(const Eigen::Isometry3d& target);
  /// Call after the step: puts the hand where moveHandTo() said (no-op without a pending move).
  void finishStep();
  /// Grasp-frame pose of the hand now.
  Eigen::Isometry3d handPose() const;

  /// Finger motors: each finger moves at `speed` m/s along its opening direction (negative =
  /// closing) with at most the finger force.
  void setFingerSpeed(double speed);
  /// Distance between the pad faces now, m.
  double opening() const;

  btRigidBody* hand() const { return bodies_[0].get(); }
  btRigidBody* finger(int k) const { return bodies_[static_cast<std::size_t>(1 + k)].get(); }
  /// The three bodies (hand, finger 0, finger 1).
  std::array<btRigidBody*, 3> bodies() const { return {hand(), finger(0), finger(1)}; }
  bool isGripperBody(const btCollisionObject* object) const;

  const GripperShapes& shapes() const { return shapes_; }

 private:
  btDiscreteDynamicsWorld& world_;
  const GripperShapes& shapes_;
  double opening0_ = 0.0;
  std::array<std::unique_ptr<btRigidBody>, 3> bodies_;
  std::array<btGeneric6DofSpring2Constraint*, 2> joints_{};
  std::vector<std::unique_ptr<btTypedConstraint>> constraints_;
  bool pending_ = false;
  Eigen::Isometry3d target_ = Eigen::Isometry3d::Identity();
};

}  // namespace graspldm_ros::sim

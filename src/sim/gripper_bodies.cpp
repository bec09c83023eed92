#include "graspldm_ros/sim/gripper_bodies.h"

#include <BulletDynamics/ConstraintSolver/btGeneric6DofSpring2Constraint.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "graspldm_ros/sim/bullet_conversions.h"

namespace graspldm_ros::sim {
namespace {

/// One velocity row s0 − s1 = 0, s_k = side_k · d · (p_k − hand · ref_k) with d the hand's
/// closing axis: both fingers move by the same amount relative to the (kinematic) hand.
class FingerCoupling : public btTypedConstraint {
 public:
  FingerCoupling(btRigidBody& f0, btRigidBody& f1, const btRigidBody& hand, const btVector3& ref0,
                 const btVector3& ref1, int side0, int side1)
      : btTypedConstraint(D6_CONSTRAINT_TYPE, f0, f1),
        hand_(hand),
        ref0_(ref0),
        ref1_(ref1),
        side0_(static_cast<btScalar>(side0)),
        side1_(static_cast<btScalar>(side1)) {}

  void getInfo1(btConstraintInfo1* info) override {
    info->m_numConstraintRows = 1;
    info->nub = 0;
  }

  void getInfo2(btConstraintInfo2* info) override {
    const btTransform& h = hand_.getWorldTransform();
    const btVector3 d = h.getBasis().getColumn(0);
    const btVector3 p0 = m_rbA.getCenterOfMassPosition();
    const btVector3 p1 = m_rbB.getCenterOfMassPosition();
    const btScalar error = side0_ * d.dot(p0 - h * ref0_) - side1_ * d.dot(p1 - h * ref1_);
    const btVector3 j0 = side0_ * d;
    const btVector3 j1 = -side1_ * d;
    for (int i = 0; i < 3; ++i) {
      info->m_J1linearAxis[i] = j0[i];
      info->m_J2linearAxis[i] = j1[i];
    }
    // Target: the row's value if both fingers moved rigidly with the hand.
    const btVector3 v = hand_.getLinearVelocity();
    const btVector3 w = hand_.getAngularVelocity();
    const btVector3 o = h.getOrigin();
    const btScalar carried = j0.dot(v + w.cross(p0 - o)) + j1.dot(v + w.cross(p1 - o));
    info->m_constraintError[0] = carried - info->fps * info->erp * error;
  }

  void setParam(int, btScalar, int) override {}
  btScalar getParam(int, int) const override { return 0; }

 private:
  const btRigidBody& hand_;
  btVector3 ref0_, ref1_;
  btScalar side0_, side1_;
};

std::unique_ptr<btRigidBody> makeBody(double mass, btCollisionShape* shape, const btTransform& pose,
                                      const btVector3& inertia, double friction) {
  btRigidBody::btRigidBodyConstructionInfo info(static_cast<btScalar>(mass), nullptr, shape,
                                                inertia);
  info.m_startWorldTransform = pose;
  info.m_friction = static_cast<btScalar>(friction);
  auto body = std::make_unique<btRigidBody>(info);
  body->setActivationState(DISABLE_DEACTIVATION);
  body->setUserIndex(-1);  // SimWorld::objectIdOf() → 0: not an object
  return body;
}

}  // namespace

// ---- GripperShapes ----------------------------------------------------------------------------

GripperShapes::GripperShapes(core::GripperModel gripper, const GripperBodyOptions& options)
    : gripper_(std::move(gripper)), options_(options) {
  const double w = gripper_.minOpening();
  const std::vector<core::CollisionBox> boxes = gripper_.collisionBoxes(w);
  auto makeBox = [&](const core::CollisionBox& b) {
    auto box = std::make_unique<btBoxShape>(toBt(0.5 * b.size));
    box->setMargin(static_cast<btScalar>(std::min(options_.margin, 0.25 * b.size.minCoeff())));
    if (options_.polyhedral_features) box->initializePolyhedralFeatures();
    btBoxShape* raw = box.get();
    owned_.push_back(std::move(box));
    return raw;
  };
  auto hand = std::make_unique<btCompoundShape>();
  hand_shape_ = hand.get();
  for (std::size_t k = 0; k < 2; ++k) {
    Finger& f = fingers_[k];
    f.link = gripper_.padLinks()[k];
    f.side = k == 0 ? +1 : -1;
    const core::LinkInertial& in = gripper_.inertial(f.link);
    Eigen::Vector3d com = Eigen::Vector3d::Zero();
    Eigen::Matrix3d inertia = Eigen::Matrix3d::Identity() * 1e-6;
    if (in.present && in.mass > 0.0) {
      f.mass = in.mass;
      com = in.origin.translation();
      inertia = in.origin.linear() * in.inertia * in.origin.linear().transpose();
    } else {
      f.mass = 0.0;
      for (const auto& b : boxes) {
        if (b.link == f.link) f.mass += 1000.0 * b.size.prod();  // water density stand-in
      }
      f.mass = std::max(f.mass, 1e-3);
    }
    if (options_.finger_mass > 0.0) {
      inertia *= options_.finger_mass / f.mass;
      f.mass = options_.finger_mass;
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(inertia);
    Eigen::Matrix3d axes = eig.eigenvectors();
    if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
    f.moments = eig.eigenvalues().cwiseMax(1e-9);
    if (options_.finger_inertia > 0.0) f.moments.setConstant(options_.finger_inertia);
    f.body_in_link.linear() = axes;
    f.body_in_link.translation() = com;
    const Eigen::Isometry3d body_in_grasp = gripper_.linkPose(f.link, w) * f.body_in_link;
    auto compound = std::make_unique<btCompoundShape>();
    f.shape = compound.get();
    for (const auto& b : boxes) {
      if (b.link == f.link)
        f.shape->addChildShape(toBt(body_in_grasp.inverse() * b.pose), makeBox(b));
    }
    owned_.push_back(std::move(compound));
    f.force = gripper_.drivingJoint().effort;
    for (const auto& j : gripper_.fingerJoints()) {
      if (j.child_link == f.link && j.effort > 0.0) f.force = j.effort;
    }
    if (options_.finger_force > 0.0) f.force = options_.finger_force;
    if (options_.max_finger_force > 0.0) f.force = std::min(f.force, options_.max_finger_force);
  }
  for (const auto& b : boxes) {
    if (b.link == fingers_[0].link || b.link == fingers_[1].link) continue;
    hand_shape_->addChildShape(toBt(b.pose), makeBox(b));
  }
  owned_.push_back(std::move(hand));
}

GripperShapes::~GripperShapes() {
  // Compounds before their children (they were pushed after them).
  while (!owned_.empty()) owned_.pop_back();
}

// ---- GripperBodies ----------------------------------------------------------------------------

GripperBodies::GripperBodies(btDiscreteDynamicsWorld& world, const GripperShapes& shapes,
                             const Eigen::Isometry3d& grasp_pose, double opening, int collides_with)
    : world_(world), shapes_(shapes) {
  const core::GripperModel& g = shapes.gripper();
  opening0_ = g.clampOpening(opening);
  const int mask = collides_with & ~kGripperGroup;
  const double mu = shapes.options().friction;

  bodies_[0] = makeBody(0.0, shapes.handShape(), toBt(grasp_pose), btVector3(0, 0, 0), mu);
  btRigidBody* hand = bodies_[0].get();
  hand->setCollisionFlags(hand->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
  world_.addRigidBody(hand, kGripperGroup, mask);

  std::array<btVector3, 2> refs;
  for (std::size_t k = 0; k < 2; ++k) {
    const GripperShapes::Finger& f = shapes.fingers()[k];
    const Eigen::Isometry3d body_in_grasp = g.linkPose(f.link, opening0_) * f.body_in_link;
    refs[k] = toBt(body_in_grasp.translation());
    bodies_[1 + k] =
        makeBody(f.mass, f.shape, toBt(grasp_pose * body_in_grasp), toBt(f.moments), mu);
    btRigidBody* body = bodies_[1 + k].get();
    world_.addRigidBody(body, kGripperGroup, mask);
    // Joint frame: x along this finger's opening direction, at the body's start position;
    // joint position 0 = opening0_.
    Eigen::Isometry3d frame_in_hand = Eigen::Isometry3d::Identity();
    if (f.side < 0)
      frame_in_hand.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    frame_in_hand.translation() = body_in_grasp.translation();
    const Eigen::Isometry3d frame_in_finger = body_in_grasp.inverse() * frame_in_hand;
    auto dof = std::make_unique<btGeneric6DofSpring2Constraint>(*hand, *body, toBt(frame_in_hand),
                                                                toBt(frame_in_finger));
    dof->setLinearLowerLimit(
        btVector3(static_cast<btScalar>(0.5 * (g.minOpening() - opening0_)), 0, 0));
    dof->setLinearUpperLimit(
        btVector3(static_cast<btScalar>(0.5 * (g.maxOpening() - opening0_)), 0, 0));
    dof->setAngularLowerLimit(btVector3(0, 0, 0));
    dof->setAngularUpperLimit(btVector3(0, 0, 0));
    dof->enableMotor(0, true);
    dof->setTargetVelocity(0, 0);
    dof->setMaxMotorForce(0, static_cast<btScalar>(f.force));
    joints_[k] = dof.get();
    world_.addConstraint(dof.get(), true);
    constraints_.push_back(std::move(dof));
  }
  if (shapes.options().couple_fingers) {
    auto coupling =
        std::make_unique<FingerCoupling>(*finger(0), *finger(1), *hand, refs[0], refs[1],
                                         shapes.fingers()[0].side, shapes.fingers()[1].side);
    world_.addConstraint(coupling.get(), true);
    constraints_.push_back(std::move(coupling));
  }
}

GripperBodies::~GripperBodies() {
  for (auto it = constraints_.rbegin(); it != constraints_.rend(); ++it)
    world_.removeConstraint(it->get());
  constraints_.clear();
  for (auto& b : bodies_) {
    if (b) world_.removeRigidBody(b.get());
  }
}

void GripperBodies::moveHandTo(const Eigen::Isometry3d& target) {
  // Bullet gives a kinematic body the velocity (world − interpolation transform) / dt at the
  // start of the step; a virtual "previous" pose as far behind as the target is ahead yields
  // the exact velocity while the hand stays at its current pose for the step.
  const btTransform now = hand()->getWorldTransform();
  const Eigen::Isometry3d current = fromBt(now);
  Eigen::Isometry3d behind = Eigen::Isometry3d::Identity();
  behind.translation() = 2.0 * current.translation() - target.translation();
  behind.linear() = current.linear() * target.linear().transpose() * current.linear();
  hand()->setInterpolationWorldTransform(toBt(behind));
  target_ = target;
  pending_ = true;
}

void GripperBodies::finishStep() {
  if (!pending_) return;
  hand()->setWorldTransform(toBt(target_));
  hand()->setInterpolationWorldTransform(hand()->getWorldTransform());
  pending_ = false;
}

Eigen::Isometry3d GripperBodies::handPose() const { return fromBt(hand()->getWorldTransform()); }

void GripperBodies::setFingerSpeed(double speed) {
  // The 6-DoF motor drives v_hand − v_finger along the axis: the finger moves at minus the target.
  for (auto* j : joints_) j->setTargetVelocity(0, static_cast<btScalar>(-speed));
}

double GripperBodies::opening() const {
  double o = opening0_;
  for (auto* j : joints_) {
    j->calculateTransforms();
    o += j->getRelativePivotPosition(0);
  }
  return o;
}

bool GripperBodies::isGripperBody(const btCollisionObject* object) const {
  return object == hand() || object == finger(0) || object == finger(1);
}

}  // namespace graspldm_ros::sim

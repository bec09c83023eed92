#include "graspldm_ros/core/yaml_util.h"
#include "graspldm_ros/sim/pick_execution.h"

#include <btBulletDynamicsCommon.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <map>

#include "graspldm_ros/sim/bullet_conversions.h"
#include "graspldm_ros/sim/sim_world.h"

namespace graspldm_ros::sim {
namespace {

// ---- YAML -------------------------------------------------------------------------------------

constexpr const char* kYamlPrefix = "pick execution parameters";
using YamlMap = core::yaml::Map<PickExecutionError>;

// Each section (motion, fingers, world, success) may be left out and its keys written at the
// top level instead.
PickExecutionParams parse(YamlMap root) {
  PickExecutionParams p;
  if (root.empty()) return p;
  YamlMap m = root.sectionOr("motion");
  m.read("pre_grasp_distance", p.pre_grasp_distance);
  m.read("approach_speed", p.approach_speed);
  std::string rule;
  m.read("approach_contact", rule);
  if (rule == "stop")
    p.approach_contact = PickExecutionParams::ApproachContact::kStop;
  else if (rule == "ignore")
    p.approach_contact = PickExecutionParams::ApproachContact::kIgnore;
  else if (!rule.empty())
    m.fail("approach_contact", "must be 'stop' or 'ignore', got '" + rule + "'");
  m.read("contact_distance", p.contact_distance);
  std::string lift;
  m.read("lift_mode", lift);
  if (lift == "world_z")
    p.lift_mode = PickExecutionParams::LiftMode::kWorldZ;
  else if (lift == "retreat")
    p.lift_mode = PickExecutionParams::LiftMode::kRetreat;
  else if (lift == "vgn")
    p.lift_mode = PickExecutionParams::LiftMode::kVgn;
  else if (!lift.empty())
    m.fail("lift_mode", "must be world_z, retreat or vgn, got '" + lift + "'");
  m.read("lift_distance", p.lift_distance);
  m.read("lift_speed", p.lift_speed);
  m.read("hold_duration", p.hold_duration);

  YamlMap f = root.sectionOr("fingers");
  f.read("open_fully", p.open_fully);
  f.read("open_margin", p.open_margin);
  f.read("finger_speed", p.finger_speed);
  f.read("close_duration", p.close_duration);
  f.read("stall_window", p.stall_window);
  f.read("stall_tolerance", p.stall_tolerance);
  f.read("finger_force", p.gripper.finger_force);
  f.read("max_finger_force", p.gripper.max_finger_force);
  f.read("finger_mass", p.gripper.finger_mass);
  f.read("finger_inertia", p.gripper.finger_inertia);
  f.read("friction", p.gripper.friction);
  f.read("margin", p.gripper.margin);
  f.read("couple_fingers", p.gripper.couple_fingers);

  YamlMap w = root.sectionOr("world");
  w.read("solver_iterations", p.solver_iterations);

  YamlMap s = root.sectionOr("success");
  s.read("contact_tolerance", p.contact_tolerance);
  s.read("min_opening", p.min_opening);
  s.read("min_opening_fraction", p.min_opening_fraction);
  root.finish();
  try {
    p.validate();
  } catch (const PickExecutionError& e) {
    core::yaml::raise<PickExecutionError>(root.source(), 0, e.what());
  }
  return p;
}

// ---- contacts ---------------------------------------------------------------------------------

/// Smallest signed distance per other collision object (gripper bodies excluded by the filter).
struct ContactCollector : btCollisionWorld::ContactResultCallback {
  const btCollisionObject* self = nullptr;
  std::map<const btCollisionObject*, double> distance;
  explicit ContactCollector(double threshold) {
    m_closestDistanceThreshold = static_cast<btScalar>(threshold);
    m_collisionFilterGroup = kGripperGroup;
    m_collisionFilterMask = ~kGripperGroup;
  }
  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper* a, int, int,
                           const btCollisionObjectWrapper* b, int, int) override {
    const btCollisionObject* other =
        a->getCollisionObject() == self ? b->getCollisionObject() : a->getCollisionObject();
    auto it = distance.find(other);
    const double d = cp.getDistance();
    if (it == distance.end())
      distance.emplace(other, d);
    else
      it->second = std::min(it->second, d);
    return 0;
  }
};

struct PairDistance : btCollisionWorld::ContactResultCallback {
  double min_distance = std::numeric_limits<double>::infinity();
  explicit PairDistance(double threshold) {
    m_closestDistanceThreshold = static_cast<btScalar>(threshold);
  }
  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper*, int, int,
                           const btCollisionObjectWrapper*, int, int) override {
    min_distance = std::min(min_distance, static_cast<double>(cp.getDistance()));
    return 0;
  }
};

std::string nameOf(SimWorld& world, const btCollisionObject* object) {
  if (object == world.tableBody()) return "table";
  const int id = SimWorld::objectIdOf(object);
  return id > 0 ? "object_" + std::to_string(id) : "static";
}

/// The first thing (in a deterministic order: table, then object ids, then the rest) that one
/// of the gripper bodies is closer to than `distance`; "" when none.
std::string firstContact(SimWorld& world, const GripperBodies& gripper, double distance) {
  std::string best;
  int best_rank = std::numeric_limits<int>::max();
  for (btRigidBody* body : gripper.bodies()) {
    ContactCollector collector(std::max(0.0, distance));
    collector.self = body;
    world.dynamicsWorld().contactTest(body, collector);
    for (const auto& [object, d] : collector.distance) {
      if (!(d < distance)) continue;
      const int id = SimWorld::objectIdOf(object);
      const int rank = object == world.tableBody() ? 0
                       : id > 0                    ? id
                                                   : std::numeric_limits<int>::max() - 1;
      if (rank < best_rank) {
        best_rank = rank;
        best = nameOf(world, object);
      }
    }
  }
  return best;
}

/// Smallest distance between a and b: from the contact manifolds of the last step (what the
/// solver used) and a fresh query (contactPairTest alone misses some compound–compound
/// contacts, e.g. a box held between the pads).
double pairDistance(SimWorld& world, btCollisionObject* a, btCollisionObject* b, double threshold) {
  PairDistance cb(threshold);
  world.dynamicsWorld().contactPairTest(a, b, cb);
  double d = cb.min_distance;
  btDispatcher* dispatcher = world.dynamicsWorld().getDispatcher();
  for (int m = 0; m < dispatcher->getNumManifolds(); ++m) {
    const btPersistentManifold* man = dispatcher->getManifoldByIndexInternal(m);
    const bool pair = (man->getBody0() == a && man->getBody1() == b) ||
                      (man->getBody0() == b && man->getBody1() == a);
    if (!pair) continue;
    for (int c = 0; c < man->getNumContacts(); ++c) {
      d = std::min(d, static_cast<double>(man->getContactPoint(c).getDistance()));
    }
  }
  return d;
}

bool finite(const GripperBodies& g) {
  for (btRigidBody* b : g.bodies()) {
    const btVector3& o = b->getWorldTransform().getOrigin();
    if (!std::isfinite(o.x()) || !std::isfinite(o.y()) || !std::isfinite(o.z())) return false;
  }
  return std::isfinite(g.opening());
}

/// Restores the solver iterations on every way out of execute().
struct SolverIterationsGuard {
  btContactSolverInfo& info;
  int saved;
  SolverIterationsGuard(btContactSolverInfo& i, int iterations)
      : info(i), saved(i.m_numIterations) {
    if (iterations > 0) info.m_numIterations = iterations;
  }
  ~SolverIterationsGuard() { info.m_numIterations = saved; }
};

void positive(double v, const char* what) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw PickExecutionError(std::string(what) + " must be positive and finite, got " +
                             std::to_string(v));
  }
}
void nonNegative(double v, const char* what) {
  if (!(v >= 0.0) || !std::isfinite(v)) {
    throw PickExecutionError(std::string(what) + " must be >= 0 and finite, got " +
                             std::to_string(v));
  }
}

/// The objects the fingers touch (within `tolerance`): the nearest one touching both ("" when
/// none) and how many others touch one finger only.
struct FingerContacts {
  std::string both;
  int one_finger = 0;
};
FingerContacts fingerContacts(SimWorld& world, const GripperBodies& gripper, double tolerance) {
  const double threshold = std::max(tolerance, 0.0);
  FingerContacts c;
  double nearest = std::numeric_limits<double>::infinity();
  for (const std::string& name : world.objectNames()) {
    btRigidBody* body = world.body(name);
    const double d0 = pairDistance(world, body, gripper.finger(0), threshold);
    const double d1 = pairDistance(world, body, gripper.finger(1), threshold);
    const bool t0 = d0 < tolerance, t1 = d1 < tolerance;
    if (t0 && t1 && d0 + d1 < nearest) {
      c.both = name;
      nearest = d0 + d1;
    } else if (t0 || t1) {
      ++c.one_finger;
    }
  }
  return c;
}

}  // namespace

// ---- parameters -------------------------------------------------------------------------------

void PickExecutionParams::validate() const {
  nonNegative(pre_grasp_distance, "pre_grasp_distance");
  positive(approach_speed, "approach_speed");
  if (!std::isfinite(contact_distance) || std::abs(contact_distance) > 0.01) {
    throw PickExecutionError("contact_distance must be within [-0.01, 0.01] m");
  }
  nonNegative(lift_distance, "lift_distance");
  positive(lift_speed, "lift_speed");
  nonNegative(hold_duration, "hold_duration");
  nonNegative(open_margin, "open_margin");
  positive(finger_speed, "finger_speed");
  positive(close_duration, "close_duration");
  positive(stall_window, "stall_window");
  nonNegative(stall_tolerance, "stall_tolerance");
  if (!std::isfinite(gripper.finger_force) || !std::isfinite(gripper.max_finger_force) ||
      !std::isfinite(gripper.finger_mass) || !std::isfinite(gripper.finger_inertia)) {
    throw PickExecutionError("finger_force / finger_mass / finger_inertia must be finite");
  }
  nonNegative(gripper.friction, "friction");
  nonNegative(gripper.margin, "margin");
  if (solver_iterations < 0) throw PickExecutionError("solver_iterations must be >= 0");
  nonNegative(contact_tolerance, "contact_tolerance");
  nonNegative(min_opening, "min_opening");
  if (!(min_opening_fraction >= 0.0 && min_opening_fraction < 1.0)) {
    throw PickExecutionError("min_opening_fraction must be in [0, 1)");
  }
}

PickExecutionParams PickExecutionParams::fromYaml(const std::string& path) {
  return parse(YamlMap::loadFile(path, kYamlPrefix));
}

PickExecutionParams PickExecutionParams::fromYamlString(const std::string& yaml) {
  return parse(YamlMap::loadString(yaml, kYamlPrefix));
}

PickExecutionParams PickExecutionParams::fromYamlNode(const YAML::Node& node,
                                                      const std::string& file,
                                                      const std::string& path) {
  return parse(YamlMap(node, {kYamlPrefix, file}, path));
}

std::string toString(PickExecutionParams::LiftMode mode) {
  switch (mode) {
    case PickExecutionParams::LiftMode::kWorldZ:
      return "world_z";
    case PickExecutionParams::LiftMode::kRetreat:
      return "retreat";
    case PickExecutionParams::LiftMode::kVgn:
      return "vgn";
  }
  return "?";
}

std::string toString(PickResult::Outcome outcome) {
  using O = PickResult::Outcome;
  switch (outcome) {
    case O::kSuccess:
      return "success";
    case O::kInvalidGrasp:
      return "invalid_grasp";
    case O::kCollisionAtPreGrasp:
      return "collision_at_pre_grasp";
    case O::kCollisionDuringApproach:
      return "collision_during_approach";
    case O::kClosedOnAir:
      return "closed_on_air";
    case O::kObjectLost:
      return "object_lost";
    case O::kDiverged:
      return "diverged";
  }
  return "?";
}

// ---- executor ---------------------------------------------------------------------------------

PickSimulator::PickSimulator(const core::GripperModel& gripper, const PickExecutionParams& params)
    : params_(params) {
  params_.validate();
  shapes_ = std::make_unique<GripperShapes>(gripper, params_.gripper);
}

PickSimulator::~PickSimulator() = default;

double PickSimulator::successOpening() const {
  // Measured from the fully closed opening: a WidowX's pads stop 12 mm apart, so an empty close
  // ends above 10 % of its 56 mm maximum and would read as an object dropped.
  const core::GripperModel& g = gripper();
  return g.minOpening() + std::max(params_.min_opening, params_.min_opening_fraction *
                                                            (g.maxOpening() - g.minOpening()));
}

PickResult PickSimulator::execute(SimWorld& world, const core::Grasp& grasp,
                                  bool remove_grasped_object) const {
  const auto wall_start = std::chrono::steady_clock::now();
  // Everything with the gripper in the world happens inside this lambda: its GripperBodies leave
  // the world on every way out (returns and exceptions) before anything else is changed.
  PickResult result = [&]() {
    PickResult r;
    const PickExecutionParams& p = params_;
    const core::GripperModel& g = gripper();
    auto finish = [&](PickResult::Outcome outcome, std::string reason) {
      r.outcome = outcome;
      r.success = outcome == PickResult::Outcome::kSuccess;
      r.reason = std::move(reason);
      return r;
    };
    if (!grasp.pose.matrix().allFinite() || !core::isRotation(grasp.pose.linear(), 1e-4) ||
        (!p.open_fully && !std::isfinite(grasp.width))) {
      return finish(PickResult::Outcome::kInvalidGrasp,
                    "invalid grasp: pose or width not finite / not rigid");
    }
    Eigen::Isometry3d target = grasp.pose;
    target.linear() = Eigen::Quaterniond(grasp.pose.linear()).normalized().toRotationMatrix();
    const double opening0 =
        p.open_fully ? g.maxOpening() : g.clampOpening(grasp.width + p.open_margin);
    r.final_opening = opening0;
    const Eigen::Vector3d approach = target.linear().col(2);
    const Eigen::Isometry3d pre = Eigen::Translation3d(-p.pre_grasp_distance * approach) * target;
    const double dt = world.options().time_step;

    SolverIterationsGuard iterations(world.dynamicsWorld().getSolverInfo(), p.solver_iterations);
    GripperBodies gripper(world.dynamicsWorld(), *shapes_, pre, opening0);
    auto step = [&]() {
      world.stepFixed(1);
      gripper.finishStep();
      ++r.steps;
      r.sim_time += dt;
    };

    // 1. pre-grasp
    const std::string at_pre = firstContact(world, gripper, p.contact_distance);
    if (!at_pre.empty()) {
      r.contact_name = at_pre;
      return finish(
          PickResult::Outcome::kCollisionAtPreGrasp,
          "collision at pre-grasp with " + std::string(at_pre == "table" ? "the " : "") + at_pre);
    }

    // 2. approach: uniform steps that land exactly on the grasp pose.
    std::vector<ObjectPose> before_approach = world.objectPoses();
    const auto record_shift = [&]() {
      for (const ObjectPose& o : before_approach) {
        const Eigen::Vector3d now = world.objectPose(o.name).translation();
        r.approach_shift = std::max(r.approach_shift, (now - o.pose.translation()).norm());
      }
    };
    const int approach_steps =
        p.pre_grasp_distance > 0.0
            ? static_cast<int>(std::ceil(p.pre_grasp_distance / (p.approach_speed * dt) - 1e-9))
            : 0;
    for (int k = 1; k <= approach_steps; ++k) {
      const double travelled = p.pre_grasp_distance * k / approach_steps;
      gripper.moveHandTo(Eigen::Translation3d(-(p.pre_grasp_distance - travelled) * approach) *
                         target);
      step();
      r.approach_time += dt;
      r.approach_distance = travelled;
      if (p.approach_contact == PickExecutionParams::ApproachContact::kStop) {
        const std::string hit = firstContact(world, gripper, p.contact_distance);
        if (!hit.empty()) {
          r.contact_name = hit;
          record_shift();
          return finish(
              PickResult::Outcome::kCollisionDuringApproach,
              "collision during approach with " + std::string(hit == "table" ? "the " : "") + hit);
        }
      }
    }

    record_shift();
    // 3. close until stalled or the time is up.
    gripper.setFingerSpeed(-p.finger_speed);
    const int window = std::max(1, static_cast<int>(std::lround(p.stall_window / dt)));
    const int close_steps = std::max(1, static_cast<int>(std::lround(p.close_duration / dt)));
    std::deque<double> history{gripper.opening()};
    for (int k = 0; k < close_steps; ++k) {
      step();
      r.close_time += dt;
      history.push_back(gripper.opening());
      if (static_cast<int>(history.size()) > window + 1) history.pop_front();
      if (static_cast<int>(history.size()) == window + 1 &&
          std::abs(history.front() - history.back()) < p.stall_tolerance) {
        break;
      }
    }
    if (!finite(gripper))
      return finish(PickResult::Outcome::kDiverged, "simulation diverged while closing");
    r.closed_opening = gripper.opening();
    r.closed_on = fingerContacts(world, gripper, p.contact_tolerance).both;

    // 4. lift (the motors keep squeezing), then hold.
    Eigen::Vector3d lift_dir = Eigen::Vector3d::UnitZ();
    if (p.lift_mode == PickExecutionParams::LiftMode::kRetreat) {
      lift_dir = -approach;
    } else if (p.lift_mode == PickExecutionParams::LiftMode::kVgn) {
      // VGN: grasps within 60° of top-down retreat along the approach, others lift straight up.
      if (approach.dot(-Eigen::Vector3d::UnitZ()) >= std::cos(M_PI / 3.0)) lift_dir = -approach;
    }
    const Eigen::Isometry3d closed_pose = gripper.handPose();
    const int lift_steps =
        p.lift_distance > 0.0
            ? static_cast<int>(std::ceil(p.lift_distance / (p.lift_speed * dt) - 1e-9))
            : 0;
    for (int k = 1; k <= lift_steps; ++k) {
      gripper.moveHandTo(Eigen::Translation3d(p.lift_distance * k / lift_steps * lift_dir) *
                         closed_pose);
      step();
      r.lift_time += dt;
    }
    const int hold_steps = static_cast<int>(std::lround(p.hold_duration / dt));
    for (int k = 0; k < hold_steps; ++k) step();
    if (!finite(gripper))
      return finish(PickResult::Outcome::kDiverged, "simulation diverged while lifting");

    // 5. what is between the fingers?
    r.final_opening = gripper.opening();
    const FingerContacts contacts = fingerContacts(world, gripper, p.contact_tolerance);
    const std::string& held = contacts.both;
    const int one_finger = contacts.one_finger;
    const bool open = r.final_opening > successOpening();
    if (!held.empty() && open) {
      r.object_name = held;
      r.grasped_pose = world.objectPose(held);
      return finish(PickResult::Outcome::kSuccess, "grasped " + held);
    }
    if (!open) return finish(PickResult::Outcome::kClosedOnAir, "fingers closed on air");
    return finish(PickResult::Outcome::kObjectLost,
                  one_finger > 0 ? "object touching one finger only" : "object lost");
  }();
  // The gripper has left the world; removing the object wakes the others.
  if (result.success && remove_grasped_object) {
    world.removeObject(result.object_name);
    result.object_removed = true;
  }
  result.wall_time =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return result;
}

}  // namespace graspldm_ros::sim

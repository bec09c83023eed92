#include "graspldm_ros/planar/planar_trial.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "graspldm_ros/quality/gripper_collision.h"

namespace graspldm_ros::planar {

std::string toString(PlanarOutcome outcome) {
  switch (outcome) {
    case PlanarOutcome::kSuccess:
      return "success";
    case PlanarOutcome::kCollision:
      return "collision";
    case PlanarOutcome::kClosedOnAir:
      return "closed_on_air";
    case PlanarOutcome::kSlipped:
      return "slipped";
    case PlanarOutcome::kInvalid:
      return "invalid";
  }
  return "invalid";
}

PlanarOutcome parsePlanarOutcome(const std::string& name) {
  for (PlanarOutcome o :
       {PlanarOutcome::kSuccess, PlanarOutcome::kCollision, PlanarOutcome::kClosedOnAir,
        PlanarOutcome::kSlipped, PlanarOutcome::kInvalid}) {
    if (toString(o) == name) return o;
  }
  throw std::invalid_argument("unknown planar outcome '" + name +
                              "' (success, collision, closed_on_air, slipped, invalid)");
}

struct PlanarTrialRunner::Impl {
  Impl(const core::GripperModel& g, const sim::TrialProtocol& p, const PlanarTrialOptions& o)
      : gripper(g), protocol(p), options(o), checker(g) {
    options.height = forGripper(options.height, g);
  }

  core::GripperModel gripper;
  sim::TrialProtocol protocol;
  PlanarTrialOptions options;
  quality::GripperCollisionChecker checker;
  std::unique_ptr<sim::GraspTrialRunner> trial;
  quality::CollisionScene scene;
  Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();
  bool has_scene = false;
};

PlanarTrialRunner::PlanarTrialRunner(const core::GripperModel& gripper,
                                     const sim::TrialProtocol& protocol,
                                     const PlanarTrialOptions& options)
    : impl_(std::make_unique<Impl>(gripper, protocol, options)) {
  impl_->protocol.validate();
}

PlanarTrialRunner::~PlanarTrialRunner() = default;

sim::TrialProtocol PlanarTrialRunner::loadProtocol(const std::string& package_dir) {
  return sim::TrialProtocol::fromYaml(package_dir + "/config/tools/planar_trial_protocol.yaml");
}

void PlanarTrialRunner::setScene(const core::Mesh& mesh, const Eigen::Isometry3d& world_from_object,
                                 double density, double friction, double table_z) {
  Impl& m = *impl_;
  m.has_scene = false;
  sim::TrialProtocol p = m.protocol;
  p.with_table = true;
  p.table_normal = Eigen::Vector3d::UnitZ();
  p.table_offset = table_z;
  m.trial = std::make_unique<sim::GraspTrialRunner>(m.gripper, p);
  m.trial->setObject(mesh, density, friction, world_from_object);
  m.scene = quality::CollisionScene();
  m.scene.addMesh("object", mesh, world_from_object);
  m.scene.addTable(table_z);
  m.world_from_object = world_from_object;
  m.has_scene = true;
}

bool PlanarTrialRunner::hasScene() const { return impl_->has_scene; }

std::string PlanarTrialRunner::precheck(const core::Grasp& world_grasp) const {
  const Impl& m = *impl_;
  if (!m.has_scene) return "no scene set";
  if (m.options.approach_distance < 0.0) return "";
  const double opening = m.gripper.clampOpening(world_grasp.width);
  quality::ApproachOptions approach;
  approach.distance = m.options.approach_distance;
  approach.step = std::max(1e-4, m.options.approach_step);
  approach.check.first_contact_only = true;
  if (m.options.approach_distance == 0.0) {
    quality::CheckOptions check;
    check.first_contact_only = true;
    const quality::CollisionReport r = m.checker.check(world_grasp, m.scene, opening, check);
    if (!r.valid) return "invalid: " + r.message;
    if (r.in_collision) return "grasp pose in collision (" + r.colliding.front() + ")";
    return "";
  }
  const quality::ApproachReport r =
      m.checker.checkApproach(world_grasp, m.scene, opening, approach);
  if (!r.valid) return "invalid: " + r.message;
  if (r.path_in_collision) {
    std::ostringstream why;
    why.precision(3);
    why << "approach collision " << r.first_contact_offset * 100.0 << " cm above the grasp";
    if (!r.colliding.empty()) why << " (" << r.colliding.front() << ")";
    return why.str();
  }
  return "";
}

PlanarTrialResult PlanarTrialRunner::run(const PlanarGrasp& grasp, const cv::Mat& depth,
                                         const PlanarView& view) const {
  return run(toTopDown(grasp, depth, view, impl_->gripper.tcpDepth(), impl_->options.height));
}

PlanarTrialResult PlanarTrialRunner::run(const TopDownGrasp& grasp) const {
  const Impl& m = *impl_;
  PlanarTrialResult out;
  out.top_down = grasp;
  if (!m.has_scene) {
    out.reason = "no scene set";
    return out;
  }
  if (!grasp.valid) {
    out.reason = grasp.problem;
    return out;
  }
  const double w = grasp.grasp.width;
  if (!(w >= m.gripper.minOpening() - 1e-9 && w <= m.gripper.maxOpening() + 1e-9)) {
    std::ostringstream why;
    why.precision(3);
    why << "opening " << w * 1000.0 << " mm outside [" << m.gripper.minOpening() * 1000.0 << ", "
        << m.gripper.maxOpening() * 1000.0 << "] mm";
    out.reason = why.str();
    return out;
  }
  const std::string blocked = precheck(grasp.grasp);
  if (!blocked.empty()) {
    out.outcome =
        blocked.rfind("invalid", 0) == 0 ? PlanarOutcome::kInvalid : PlanarOutcome::kCollision;
    out.reason = blocked;
    return out;
  }
  if (!m.options.physics) {
    out.outcome = PlanarOutcome::kSuccess;
    return out;
  }
  core::Grasp in_object = grasp.grasp;
  in_object.pose = m.world_from_object.inverse() * grasp.grasp.pose;
  in_object.width = m.gripper.clampOpening(w);
  out.trial = m.trial->run(in_object);
  out.simulated = true;
  const sim::TrialResult& t = out.trial;
  if (t.success) {
    out.outcome = PlanarOutcome::kSuccess;
  } else if (!t.valid) {
    out.outcome = PlanarOutcome::kInvalid;
  } else if (t.initial_contact) {
    out.outcome = PlanarOutcome::kCollision;
  } else if (t.rejected_by_real_mesh || t.pad_contacts_closed > 0) {
    // Held at the end of closing, lost afterwards (or held by a hull, not the mesh).
    out.outcome = PlanarOutcome::kSlipped;
  } else {
    out.outcome = PlanarOutcome::kClosedOnAir;
  }
  out.reason = t.failure_reason;
  return out;
}

const core::GripperModel& PlanarTrialRunner::gripper() const { return impl_->gripper; }
const sim::TrialProtocol& PlanarTrialRunner::protocol() const { return impl_->protocol; }
const PlanarTrialOptions& PlanarTrialRunner::options() const { return impl_->options; }

double PlanarTrialRunner::padSize() const {
  const auto pads = impl_->gripper.fingerPadBoxes(impl_->gripper.maxOpening());
  // Extent across the closing axis (grasp y) of the pad box, in the grasp frame.
  return 2.0 * pads[0].halfExtentAlong(Eigen::Vector3d::UnitY());
}

}  // namespace graspldm_ros::planar

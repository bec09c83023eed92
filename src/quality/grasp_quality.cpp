#include "graspldm_ros/quality/grasp_quality.h"

#include <cmath>
#include <sstream>
#include <string>

namespace graspldm_ros::quality {
namespace {

std::string str(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void requireFound(const GraspContacts& contacts, const char* what) {
  if (!contacts.found()) {
    throw QualityError(std::string(what) + ": both finger contacts are needed (found() is false)");
  }
}

// Unit grasp axis u from finger 0's contact towards finger 1's.
Eigen::Vector3d graspAxis(const GraspContacts& contacts) {
  const Eigen::Vector3d diff = contacts.fingers[1].position - contacts.fingers[0].position;
  const double len = diff.norm();
  if (len > 1e-12) return diff / len;
  return contacts.fingers[0].closing_direction.normalized();
}

double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));  // accurate near 0 and π, unlike acos
}

void validateQualityParams(const QualityParams& p) {
  if (!(p.friction >= 0.0) || !std::isfinite(p.friction)) {
    throw QualityError("QualityParams: friction must be finite and >= 0 (got " + str(p.friction) +
                       ")");
  }
  if (!(p.soft_contact_radius >= 0.0) || !std::isfinite(p.soft_contact_radius)) {
    throw QualityError("QualityParams: soft_contact_radius must be finite and >= 0 (got " +
                       str(p.soft_contact_radius) + ")");
  }
}

WrenchSpaceParams wrenchParams(const QualityParams& p, double friction) {
  WrenchSpaceParams w;
  w.friction = friction;
  w.num_cone_edges = p.num_cone_edges;
  // Uniform pressure on a disc of radius a: the largest twist it resists is (2/3)·μ·a·f_n.
  w.torsional_friction = 2.0 / 3.0 * friction * p.soft_contact_radius;
  w.normalization = p.normalization;
  w.hull_method = p.hull_method;
  return w;
}

}  // namespace

std::array<double, 2> antipodalAngles(const GraspContacts& contacts) {
  requireFound(contacts, "antipodalAngles");
  const Eigen::Vector3d u = graspAxis(contacts);
  return {angleBetween(contacts.fingers[0].normal, u),
          angleBetween(contacts.fingers[1].normal, -u)};
}

bool isAntipodal(const GraspContacts& contacts, double friction) {
  if (!(friction >= 0.0) || !std::isfinite(friction)) {
    throw QualityError("isAntipodal: friction must be finite and >= 0 (got " + str(friction) + ")");
  }
  if (!contacts.found()) return false;
  const std::array<double, 2> a = antipodalAngles(contacts);
  // A hair of slack so that an exactly antipodal grasp passes at μ = 0.
  const double limit = std::atan(friction) + 1e-12;
  return a[0] <= limit && a[1] <= limit;
}

double distanceToGraspAxis(const GraspContacts& contacts, const Eigen::Vector3d& point) {
  requireFound(contacts, "distanceToGraspAxis");
  const Eigen::Vector3d u = graspAxis(contacts);
  return (point - contacts.fingers[0].position).cross(u).norm();
}

std::vector<WrenchContact> wrenchContacts(const GraspContacts& contacts,
                                          const Eigen::Isometry3d& grasp_pose) {
  requireFound(contacts, "wrenchContacts");
  const Eigen::Vector3d approach = grasp_pose.linear().col(2);
  std::vector<WrenchContact> out(2);
  for (std::size_t i = 0; i < 2; ++i) {
    out[i].position = contacts.fingers[i].position;
    out[i].normal = contacts.fingers[i].normal;
    out[i].tangent = approach;
  }
  return out;
}

GraspQuality qualityFromContacts(const GraspContacts& contacts, const Eigen::Isometry3d& grasp_pose,
                                 const Eigen::Vector3d& center_of_mass, double torque_scale,
                                 const QualityParams& params) {
  validateQualityParams(params);
  if (!grasp_pose.matrix().allFinite())
    throw QualityError("grasp pose has a NaN or infinite entry");
  if (!center_of_mass.allFinite()) throw QualityError("centre of mass is not finite");
  if (!(torque_scale > 0.0) || !std::isfinite(torque_scale)) {
    throw QualityError("torque scale rho must be finite and > 0 (got " + str(torque_scale) + ")");
  }
  if (params.num_cone_edges < 3) {
    throw QualityError("QualityParams: need at least 3 friction cone edges (got " +
                       std::to_string(params.num_cone_edges) + ")");
  }
  GraspQuality q;
  q.contacts = contacts;
  q.contacts_found = contacts.found();
  if (!q.contacts_found) return q;
  q.antipodal_angles = antipodalAngles(contacts);
  q.antipodal = isAntipodal(contacts, params.friction);
  q.distance_to_center = distanceToGraspAxis(contacts, center_of_mass);
  if (params.hull_only_if_antipodal && !q.antipodal) {
    q.wrench_space.note = "hull skipped: not antipodal, so not in force closure";
    return q;
  }
  q.wrench_space = graspWrenchSpaceQuality(wrenchContacts(contacts, grasp_pose), center_of_mass,
                                           torque_scale, wrenchParams(params, params.friction));
  q.force_closure = q.wrench_space.force_closure;
  q.epsilon = q.wrench_space.epsilon;
  q.volume = q.wrench_space.volume;
  return q;
}

GraspQuality evaluateGraspQuality(const ContactFinder& finder, const Eigen::Isometry3d& grasp_pose,
                                  double width, const Eigen::Vector3d& center_of_mass,
                                  double torque_scale, const QualityParams& params) {
  validateQualityParams(params);
  const GraspContacts contacts = finder.findContacts(grasp_pose, width, params.contact);
  return qualityFromContacts(contacts, grasp_pose, center_of_mass, torque_scale, params);
}

std::optional<double> graspNetScore(const GraspContacts& contacts,
                                    const Eigen::Isometry3d& grasp_pose,
                                    const Eigen::Vector3d& center_of_mass, double torque_scale,
                                    GraspNetTest test, const QualityParams& params) {
  if (!contacts.found()) return std::nullopt;
  std::vector<WrenchContact> wc;
  if (test == GraspNetTest::kWrenchSpace) wc = wrenchContacts(contacts, grasp_pose);
  for (int k = 1; k <= 6; ++k) {
    const double mu = 0.2 * k;
    bool closed = false;
    if (test == GraspNetTest::kAntipodal) {
      closed = isAntipodal(contacts, mu);
    } else {
      closed = graspWrenchSpaceQuality(wc, center_of_mass, torque_scale, wrenchParams(params, mu))
                   .force_closure;
    }
    if (closed) return mu;
  }
  return std::nullopt;
}

}  // namespace graspldm_ros::quality

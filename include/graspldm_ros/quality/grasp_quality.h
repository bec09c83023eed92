// Analytic quality of one parallel-jaw grasp on a mesh: the labels the evaluator and the
// dataset tools attach to a grasp (docs/evaluation.md: epsilon, force_closure, volume,
// distance_to_center), plus the antipodal test and the GraspNet-1Billion friction score.
//
// One call = close the pads on the mesh (contacts.h), then the wrench space of the two
// contacts (grasp_wrench_space.h). ROS-free; thread-safe (no shared mutable state).
#pragma once

#include <array>
#include <limits>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "graspldm_ros/quality/contacts.h"
#include "graspldm_ros/quality/grasp_wrench_space.h"
#include "graspldm_ros/quality/quality_error.h"

namespace graspldm_ros::quality {

struct QualityParams {
  double friction = 0.5;   ///< μ, Coulomb friction between pad and object (≥ 0)
  int num_cone_edges = 8;  ///< m, edges of the linearised friction cone (≥ 3)
  /// Radius a of the pad's contact patch for torsional friction γ = (2/3)·μ·a (soft finger),
  /// m. Needed for 6-D force closure with two contacts (see grasp_wrench_space.h); 0 = hard
  /// point contacts, with which a two-finger grasp is never in force closure.
  double soft_contact_radius = 0.005;
  ForceNormalization normalization = ForceNormalization::kUnitForce;
  HullMethod hull_method = HullMethod::kFast;  ///< see grasp_wrench_space.h
  ContactParams contact;                       ///< pad geometry and ray grid (Panda by default)
  /// Skip the wrench hull (most of the time per grasp) when the antipodal test fails.
  /// force_closure = false and epsilon = 0 are then still exact: two soft-finger contacts are
  /// in force closure only if the grasp axis lies inside both friction cones (Nguyen 1988),
  /// and the linearised cone is inscribed in the circular one. Only `volume` is lost (0).
  /// Off by default so that every grasp with contacts gets its volume.
  bool hull_only_if_antipodal = false;
};

/// Everything known about one grasp. Qualities other than contacts_found are meaningful only
/// when contacts_found; otherwise they are false / 0, and distance_to_center is NaN.
struct GraspQuality {
  bool contacts_found = false;  ///< both pads touched the object within the opening
  bool antipodal = false;       ///< both normals within atan μ of the grasp axis (see below)
  bool force_closure = false;   ///< origin strictly inside the L1 GWS
  double epsilon = 0.0;         ///< Ferrari–Canny L1 (0 unless force_closure)
  double volume = 0.0;          ///< GWS volume
  /// Distance from the centre of mass to the line through the two contacts, m (lower = better).
  double distance_to_center = std::numeric_limits<double>::quiet_NaN();
  /// angle(n₁, u) and angle(n₂, −u), rad; NaN without contacts (see antipodalAngles()).
  std::array<double, 2> antipodal_angles{std::numeric_limits<double>::quiet_NaN(),
                                         std::numeric_limits<double>::quiet_NaN()};
  GraspContacts contacts;           ///< the two finger contacts (and the closed width)
  WrenchSpaceQuality wrench_space;  ///< details: rank, facets, why degenerate
};

/// Angles between each inward normal and the direction towards the other contact:
/// u = (p₂ − p₁)/|p₂ − p₁| with p₁ = finger 0's contact (the +x finger), so angle(n₁, u) and
/// angle(n₂, −u). With INWARD normals both are ≈ 0 for a perfect antipodal grasp (n₁ points
/// from p₁ into the object, i.e. towards p₂). If the contacts coincide (a zero-thickness
/// sheet) u is finger 0's closing direction. Throws QualityError unless contacts.found().
std::array<double, 2> antipodalAngles(const GraspContacts& contacts);

/// Two-finger antipodal test: both antipodalAngles() ≤ atan μ (each normal inside the other
/// contact's friction cone, the "antipodality trick" of Nguyen / Dex-Net / GraspNet).
/// False when the contacts are not found.
bool isAntipodal(const GraspContacts& contacts, double friction);

/// Distance from `point` to the line through the two contacts (finger 0's closing direction
/// if they coincide). Throws QualityError unless contacts.found().
double distanceToGraspAxis(const GraspContacts& contacts, const Eigen::Vector3d& point);

/// The two contacts as wrench-space input; t1 is referenced to the grasp's approach axis so
/// the metrics rotate exactly with the setup. Throws QualityError unless contacts.found().
std::vector<WrenchContact> wrenchContacts(const GraspContacts& contacts,
                                          const Eigen::Isometry3d& grasp_pose);

/// All qualities for contacts already found (e.g. to try several μ without re-casting).
GraspQuality qualityFromContacts(const GraspContacts& contacts, const Eigen::Isometry3d& grasp_pose,
                                 const Eigen::Vector3d& center_of_mass, double torque_scale,
                                 const QualityParams& params = QualityParams());

/// Closes the gripper at `grasp_pose` with opening `width` on the mesh in `finder` and
/// computes every quality. `center_of_mass` and `torque_scale` (ρ, see torqueScale()) are
/// the object's, in the mesh frame. Throws QualityError for invalid input (non-finite or
/// non-rigid pose, width ≤ 0, μ < 0, m < 3, ρ ≤ 0, ...); a grasp that misses is not an error.
GraspQuality evaluateGraspQuality(const ContactFinder& finder, const Eigen::Isometry3d& grasp_pose,
                                  double width, const Eigen::Vector3d& center_of_mass,
                                  double torque_scale,
                                  const QualityParams& params = QualityParams());

/// How graspNetScore() decides "in force closure" at a given μ.
enum class GraspNetTest {
  kAntipodal,    ///< the antipodal test, as GraspNet-1Billion's own labelling code does
  kWrenchSpace,  ///< the 6-D GWS of qualityFromContacts() (soft contacts from params)
};

/// GraspNet-1Billion's score: the smallest μ in {0.2, 0.4, …, 1.2} at which the grasp is in
/// force closure (lower = more robust: the grasp holds with less friction). nullopt when the
/// contacts are not found or no μ ≤ 1.2 suffices. `params.friction` is ignored.
std::optional<double> graspNetScore(const GraspContacts& contacts,
                                    const Eigen::Isometry3d& grasp_pose,
                                    const Eigen::Vector3d& center_of_mass, double torque_scale,
                                    GraspNetTest test = GraspNetTest::kAntipodal,
                                    const QualityParams& params = QualityParams());

}  // namespace graspldm_ros::quality

// Grasp candidates for dataset generation, ACRONYM-style antipodal sampling.
//
// Antipodal candidate:
//   1. a surface point p, area-weighted over the triangles, and the inward normal −n there;
//   2. a closing direction d within `sample_cone_angle` of −n (a random tilt, so the dataset is
//      not made of perfectly normal grasps only), cast as a ray from p through the object; the
//      far side q is one of the surfaces where the ray leaves the solid within the opening,
//      chosen at random (a mug's near wall gives a rim grasp, its far wall a whole-body one);
//   3. rejected when |q − p| is outside [min opening + margin, max opening − margin] of the
//      gripper, or when the surface normals at p and q are not both within atan μ of d (each
//      normal inside the friction cone: the two-finger antipodal test of docs/evaluation.md). With
//      refine_closing, a pair that fails the friction test gets one more ray from p, along the
//      bisector of −n_p and n_q (the closing direction both contacts agree on); its own far
//      side must pass the same width and friction tests. Smooth sloped or curved shapes (cones,
//      ellipsoids, faceted blobs) need this: a ray tilted from a sloped side meets a far side
//      tilted the other way, so without it almost every sample there is rejected;
//   4. pose: closing axis x = d, approach z ⟂ x at a random roll about x, TCP at the midpoint
//      (p + q) / 2 moved by a random depth offset along z; base = TCP − tcp_depth · z. On a
//      table the roll is drawn uniformly among those that keep the base above the table (the
//      distribution of rejection sampling, without spending surface samples on it).
// Negatives: a share of random poses near the surface (random rotation, TCP within a few cm of a
// random surface point) that are mostly failures, so the classifier sees what bad grasps are.
//
// The object rests on a table in its mesh frame (z up, bottom at z = 0; see object_library.h).
// With `resting_on_table`, a candidate whose base lies below the table plane (it would approach
// through the table) is rejected, and the table is part of the FCL scene. Every kept candidate
// is FCL-checked at the pre-grasp (maximum) opening; colliding ones are kept as labelled failures
// (collision_free = false), up to `max_colliding_fraction` of the antipodal quota.
//
// Deterministic: the same mesh, config and seed give the same candidates bit for bit (own
// uniform / normal transforms of a 64-bit Mersenne Twister, no std:: distributions).
// ROS-free. A sampler is immutable; sample() may be called from several threads.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/core/mesh.h"
#include "graspldm_ros/quality/contacts.h"
#include "graspldm_ros/quality/gripper_collision.h"

namespace graspldm_ros::data {

struct SamplerConfig {
  int num_grasps = 1000;           ///< candidates per object (antipodal + negatives)
  double negative_fraction = 0.1;  ///< share of random near-surface poses
  double friction = 0.5;           ///< μ of the antipodal test at sampling time (cone atan μ)
  /// Max tilt of the closing direction away from the inward normal, rad (≤ atan μ).
  double sample_cone_angle = 0.25;
  double width_margin = 0.005;      ///< far-side width ≤ max opening − margin, ≥ min + margin
  double min_width = 0.0005;        ///< thinner hits (edges, corners) are skipped, m
  double max_depth_offset = 0.008;  ///< TCP offset along the approach, uniform in ±this, m
  /// Of the antipodal quota, at most this share may collide at the pre-grasp opening (they are
  /// kept as failures); more colliding candidates are dropped and only counted.
  double max_colliding_fraction = 0.3;
  double negative_offset_sigma = 0.02;  ///< TCP of a negative: surface point + N(0, σ²) per axis
  bool resting_on_table = true;         ///< table z ≤ 0 of the mesh frame (see the file comment)
  int max_attempts_per_grasp = 60;      ///< gives up after num_grasps × this surface samples
  /// When the first ray's pair fails the friction test, cast once more along the bisector of
  /// the two inward normals (see the file comment); false: reject at once.
  bool refine_closing = true;

  /// Throws std::invalid_argument naming the first bad value.
  void validate() const;
};

enum class CandidateKind : std::uint8_t { kAntipodal, kNegative };

struct GraspCandidate {
  core::Grasp grasp;  ///< base pose in the mesh frame, width = the gripper's max opening
  CandidateKind kind = CandidateKind::kAntipodal;
  bool collision_free = false;  ///< FCL at the pre-grasp opening (object and table)
  /// Antipodal candidates: the two surface points (p, q) and their outward unit normals.
  Eigen::Vector3d contacts[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  Eigen::Vector3d normals[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  double width = 0.0;  ///< |q − p| of an antipodal candidate, m
};

struct SamplerStats {
  std::size_t surface_samples = 0;    ///< antipodal attempts
  std::size_t rejected_no_hit = 0;    ///< the ray found no far side within the opening
  std::size_t rejected_width = 0;     ///< wider than the gripper opens (minus the margin)
  std::size_t rejected_thin = 0;      ///< thinner than min_width / the minimum opening
  std::size_t rejected_friction = 0;  ///< a normal outside the friction cone (after refining)
  std::size_t refined = 0;            ///< kept pairs found by the bisector re-cast
  std::size_t rejected_below_table = 0;
  std::size_t colliding_kept = 0;     ///< antipodal, colliding, kept as failures
  std::size_t colliding_dropped = 0;  ///< antipodal, colliding, over the share
  std::size_t antipodal = 0;          ///< kept antipodal candidates
  std::size_t negatives = 0;          ///< kept negatives
  std::size_t negatives_colliding = 0;
};

class GraspSampler {
 public:
  /// Throws std::invalid_argument for an invalid config.
  GraspSampler(const core::GripperModel& gripper, SamplerConfig config);

  /// Candidates for `mesh` (closed, outward-wound, metres, resting pose), antipodal ones first
  /// then negatives; fewer than num_grasps if the object does not give enough within the
  /// attempt budget. `finder` must be built from the same mesh (the evaluator's can be shared).
  std::vector<GraspCandidate> sample(const core::Mesh& mesh, const quality::ContactFinder& finder,
                                     std::uint64_t seed, SamplerStats* stats = nullptr) const;
  /// Same, building the ray-cast BVH itself.
  std::vector<GraspCandidate> sample(const core::Mesh& mesh, std::uint64_t seed,
                                     SamplerStats* stats = nullptr) const;

  const SamplerConfig& config() const { return config_; }
  const core::GripperModel& gripper() const { return gripper_; }

 private:
  core::GripperModel gripper_;
  SamplerConfig config_;
  quality::GripperCollisionChecker collision_;
};

/// Seeds that do not depend on scheduling: FNV-1a of the text mixed with `base` (splitmix64).
std::uint64_t seedFromName(const std::string& name, std::uint64_t base = 0);
/// An independent stream `index` of `seed` (splitmix64 of both).
std::uint64_t subSeed(std::uint64_t seed, std::uint64_t index);

/// Deterministic random numbers on a 64-bit Mersenne Twister (same sequence on every platform).
class Random {
 public:
  explicit Random(std::uint64_t seed);
  double uniform();                      ///< [0, 1)
  double uniform(double lo, double hi);  ///< [lo, hi)
  double normal();                       ///< N(0, 1), Box–Muller
  std::uint64_t next() { return engine_(); }
  Eigen::Quaterniond rotation();  ///< uniform on SO(3)

 private:
  std::mt19937_64 engine_;  // the standard fixes its output sequence, unlike distributions'
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace graspldm_ros::data

// The L1 grasp wrench space (GWS) of a set of frictional contacts and the metrics read off it:
// force closure, the Ferrari–Canny epsilon and the hull volume (docs/evaluation.md).
//
// Convention. Contact i has position p_i and unit INWARD normal n_i (pointing into the object,
// the direction the finger pushes). Its friction cone is linearised by m edges
//     f_ij = n_i + μ (cos θ_j t1_i + sin θ_j t2_i),   θ_j = 2πj/m,
// and each edge becomes the wrench w_ij = [f_ij ; (p_i − c) × f_ij / ρ] (c: centre of mass,
// ρ: torque scale, usually the largest vertex distance from c, so that forces and torques are
// commensurate and the metric does not depend on the object's size).
//
// Normalisation (ForceNormalization::kUnitForce, the default): every edge is scaled to unit
// length, f_ij /= |f_ij| = √(1 + μ²). That is Ferrari & Canny's L1 GWS: the convex hull of the
// primitive wrenches is the set of wrenches the grasp can apply with Σ_i |f_i| ≤ 1, and epsilon
// is the magnitude of the smallest wrench (in the worst direction) it can resist under that
// budget. kUnitNormalForce keeps the edges as written above (Σ normal forces ≤ 1, GraspIt's
// convention); it gives larger epsilons by up to √(1 + μ²).
//
// Soft contacts. Two point contacts can never be in 6-D force closure: a force through p_1 or
// p_2 has no moment about the line p_1p_2, so the wrench hull is flat. A finger pad is a patch,
// though, and resists a twist about its normal up to γ·f_n (γ, the torsional friction, a
// length: (2/3)·μ·a for a disc of radius a under uniform pressure). With torsional_friction > 0
// each contact adds the two primitives [n_i ; ((p_i − c) × n_i ± γ n_i) / ρ] (linear coupling of
// tangential force and torsion, the usual linearised soft-finger model).
//
// The hull is computed by a small Quickhull specialised for these ≤ 64-point 6-D sets
// (HullMethod::kFast, the default: ~12× faster than a qhull run, src/quality/
// wrench_hull_fast.cpp) or by qhull (reentrant libqhull_r, the reference). The fast path gives
// up whenever a decision is not clear-cut (near-coplanar points beyond rounding, nearly flat
// sets) and qhull then answers, so both give the same metrics up to rounding. qhull runs
// quietly: its messages go to /dev/null and its errors become flags in WrenchSpaceQuality,
// never exceptions or output.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "graspldm_ros/quality/quality_error.h"

namespace graspldm_ros::quality {

using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;

enum class ForceNormalization {
  kUnitForce,        ///< |f_ij| = 1: Ferrari–Canny L1 (Σ |f_i| ≤ 1). Default.
  kUnitNormalForce,  ///< f_ij · n_i = 1: Σ normal forces ≤ 1 (GraspIt's L1).
};

/// One contact for the wrench space.
struct WrenchContact {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< p_i, m
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   ///< n_i, inward; normalised internally
  /// Reference for the first tangent t1 (projected onto the plane ⟂ n_i). Passing a direction
  /// tied to the grasp (e.g. its approach axis) makes the linearised cone rotate with the
  /// setup, so the metrics are exactly invariant to rotating everything; zero (or parallel to
  /// n_i) picks a fixed world axis, which is only invariant up to the linearisation (~1 %).
  Eigen::Vector3d tangent = Eigen::Vector3d::Zero();
};

/// How the hull is computed (see the top of this file).
enum class HullMethod {
  kFast,   ///< specialised Quickhull, falling back to qhull when unsure. Default.
  kQhull,  ///< qhull only (the reference).
};

struct WrenchSpaceParams {
  double friction = 0.5;            ///< μ ≥ 0
  int num_cone_edges = 8;           ///< m ≥ 3
  double torsional_friction = 0.0;  ///< γ ≥ 0, m; 0 = hard point contacts
  ForceNormalization normalization = ForceNormalization::kUnitForce;
  HullMethod hull_method = HullMethod::kFast;
};

/// Metrics of one wrench hull.
struct WrenchSpaceQuality {
  /// The origin lies strictly inside the hull (by more than a relative 1e-9).
  bool force_closure = false;
  /// Ferrari–Canny: distance from the origin to the nearest facet plane; 0 unless force_closure.
  double epsilon = 0.0;
  /// 6-D volume of the hull; 0 when degenerate.
  double volume = 0.0;
  /// The wrenches do not span 6-D (e.g. μ = 0 and no torsion), or qhull failed: no hull.
  bool degenerate = false;
  int rank = 0;            ///< numerical rank of the wrench set (6 unless degenerate)
  int num_facets = 0;      ///< hull facets (0 when degenerate)
  std::string note;        ///< why degenerate, e.g. "wrenches span only 5 of 6 dimensions"
  bool fast_path = false;  ///< the fast hull answered (false: qhull did, or no hull)
};

/// The primitive wrenches (one column each, contact by contact: m cone edges, then the two
/// torsion primitives if γ > 0). Throws QualityError for a non-finite or zero normal, μ < 0,
/// m < 3, γ < 0, or ρ ≤ 0.
Matrix6Xd contactWrenches(const std::vector<WrenchContact>& contacts,
                          const Eigen::Vector3d& center_of_mass, double torque_scale,
                          const WrenchSpaceParams& params = WrenchSpaceParams());

/// Force closure, epsilon and volume of the convex hull of the given wrenches (columns). The
/// general entry point, used directly by tests with hand-made wrench sets. Never throws for
/// degenerate sets (see WrenchSpaceQuality::degenerate); throws QualityError for non-finite
/// input.
WrenchSpaceQuality wrenchHullQuality(const Matrix6Xd& wrenches,
                                     HullMethod method = HullMethod::kFast);

/// contactWrenches() followed by wrenchHullQuality().
WrenchSpaceQuality graspWrenchSpaceQuality(const std::vector<WrenchContact>& contacts,
                                           const Eigen::Vector3d& center_of_mass,
                                           double torque_scale,
                                           const WrenchSpaceParams& params = WrenchSpaceParams());

/// ρ = the largest distance of a vertex from `center_of_mass` (the usual torque scale).
/// Throws QualityError when there are no vertices or the result is not > 0.
double torqueScale(const Eigen::Matrix3Xd& vertices, const Eigen::Vector3d& center_of_mass);

}  // namespace graspldm_ros::quality

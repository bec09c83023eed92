#include "graspldm_ros/quality/grasp_wrench_space.h"

#include "graspldm_ros/core/quiet_stream.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <csetjmp>
#include <sstream>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "wrench_hull_fast.h"

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace graspldm_ros::quality {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string str(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

using graspldm_ros::core::quietStream;

// Result of one qhull run, plain data so that nothing with a destructor lives across setjmp.
struct HullRun {
  int exitcode = 0;
  int num_facets = 0;
  double min_offset_distance = 0.0;  // min over facets of (−offset): origin's distance to the plane
  double volume = 0.0;
};

// C-style on purpose: qhull reports errors by longjmp to qh->errexit, which must not cross C++
// objects with destructors.
void runQhull(double* points, int num_points, const char* command, FILE* err, HullRun* run) {
  qhT qh_qh;
  qhT* qh = &qh_qh;
  qh_zero(qh, err);
  char options[32];
  std::snprintf(options, sizeof(options), "%s", command);
  run->exitcode = qh_new_qhull(qh, 6, num_points, points, False, options, nullptr, err);
  if (run->exitcode == 0) {
    qh->NOerrexit = False;
    const int code = setjmp(qh->errexit);
    if (code == 0) {
      facetT* facet;
      double min_dist = HUGE_VAL;
      int count = 0;
      FORALLfacets {
        // Interior points have normal·x + offset < 0, so the origin's signed distance inside
        // the facet's half-space is −offset.
        const double d = -facet->offset;
        if (d < min_dist) min_dist = d;
        ++count;
      }
      qh_getarea(qh, qh->facet_list);
      run->num_facets = count;
      run->min_offset_distance = min_dist;
      run->volume = qh->totvol;
    } else {
      run->exitcode = code;
    }
    qh->NOerrexit = True;
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
}

const char* qhullExitMeaning(int code) {
  switch (code) {
    case qh_ERRinput:
      return "input inconsistency";
    case qh_ERRsingular:
      return "singular input (the wrenches are flat)";
    case qh_ERRprec:
      return "precision error";
    case qh_ERRmem:
      return "out of memory";
    case qh_ERRqhull:
      return "internal error";
    case qh_ERRtopology:
      return "topology error";
    case qh_ERRwide:
      return "wide facet error";
    default:
      return "error";
  }
}

// Orthonormal t1, t2 ⟂ n (unit), t1 from the hint when it has a usable component ⟂ n.
void tangents(const Eigen::Vector3d& n, const Eigen::Vector3d& hint, Eigen::Vector3d* t1,
              Eigen::Vector3d* t2) {
  Eigen::Vector3d t = hint - hint.dot(n) * n;
  if (!(t.norm() > 1e-6 * std::max(1.0, hint.norm()))) {
    int k = 0;  // the axis least aligned with n
    n.cwiseAbs().minCoeff(&k);
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
    t = e - e.dot(n) * n;
  }
  *t1 = t.normalized();
  *t2 = n.cross(*t1);
}

}  // namespace

Matrix6Xd contactWrenches(const std::vector<WrenchContact>& contacts,
                          const Eigen::Vector3d& center_of_mass, double torque_scale,
                          const WrenchSpaceParams& params) {
  if (!(params.friction >= 0.0) || !std::isfinite(params.friction)) {
    throw QualityError("wrench space: friction must be finite and >= 0 (got " +
                       str(params.friction) + ")");
  }
  if (params.num_cone_edges < 3) {
    throw QualityError("wrench space: need at least 3 friction cone edges (got " +
                       std::to_string(params.num_cone_edges) + ")");
  }
  if (!(params.torsional_friction >= 0.0) || !std::isfinite(params.torsional_friction)) {
    throw QualityError("wrench space: torsional_friction must be finite and >= 0 (got " +
                       str(params.torsional_friction) + ")");
  }
  if (!(torque_scale > 0.0) || !std::isfinite(torque_scale)) {
    throw QualityError("wrench space: torque scale rho must be finite and > 0 (got " +
                       str(torque_scale) + ")");
  }
  if (!center_of_mass.allFinite()) throw QualityError("wrench space: centre of mass is not finite");

  const int m = params.num_cone_edges;
  const bool soft = params.torsional_friction > 0.0;
  const int per_contact = m + (soft ? 2 : 0);
  const double mu = params.friction;
  const double edge_scale =
      params.normalization == ForceNormalization::kUnitForce ? 1.0 / std::sqrt(1.0 + mu * mu) : 1.0;
  const double inv_rho = 1.0 / torque_scale;

  Matrix6Xd w(6, static_cast<Eigen::Index>(contacts.size()) * per_contact);
  Eigen::Index col = 0;
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    const WrenchContact& c = contacts[i];
    if (!c.position.allFinite() || !c.normal.allFinite() || !c.tangent.allFinite()) {
      throw QualityError("wrench space: contact " + std::to_string(i) + " is not finite");
    }
    const double nn = c.normal.norm();
    if (!(nn > 1e-12)) {
      throw QualityError("wrench space: contact " + std::to_string(i) + " has a zero normal");
    }
    const Eigen::Vector3d n = c.normal / nn;
    Eigen::Vector3d t1, t2;
    tangents(n, c.tangent, &t1, &t2);
    const Eigen::Vector3d r = c.position - center_of_mass;
    for (int j = 0; j < m; ++j) {
      const double theta = 2.0 * kPi * j / m;
      const Eigen::Vector3d f =
          edge_scale * (n + mu * (std::cos(theta) * t1 + std::sin(theta) * t2));
      w.col(col).head<3>() = f;
      w.col(col).tail<3>() = r.cross(f) * inv_rho;
      ++col;
    }
    if (soft) {
      const Eigen::Vector3d torque = r.cross(n);
      for (double sign : {1.0, -1.0}) {
        w.col(col).head<3>() = n;
        w.col(col).tail<3>() = (torque + sign * params.torsional_friction * n) * inv_rho;
        ++col;
      }
    }
  }
  return w;
}

WrenchSpaceQuality wrenchHullQuality(const Matrix6Xd& wrenches, HullMethod method) {
  if (!wrenches.allFinite()) throw QualityError("wrench hull: a wrench is not finite");
  WrenchSpaceQuality q;
  const Eigen::Index n = wrenches.cols();
  if (n < 7) {
    q.degenerate = true;
    q.rank = 0;
    q.note = "a 6-D hull needs at least 7 wrenches (got " + std::to_string(n) + ")";
    if (n > 0) {
      const Matrix6Xd centred = wrenches.colwise() - wrenches.rowwise().mean();
      q.rank = static_cast<int>(Eigen::JacobiSVD<Matrix6Xd>(centred).rank());
    }
    return q;
  }
  // Affine rank first: flat sets (μ = 0, two hard contacts, ...) are the common degenerate
  // case, and checking here is cheaper and clearer than letting qhull fail on them.
  const double scale = wrenches.colwise().norm().maxCoeff();
  if (!(scale > 0.0)) {
    q.degenerate = true;
    q.note = "all wrenches are zero";
    return q;
  }
  // The fast path certifies full rank itself and declines anything near-flat, so the SVD
  // below still decides every degenerate case.
  if (method == HullMethod::kFast && detail::fastWrenchHull(wrenches, scale, &q)) {
    q.fast_path = true;
    return q;
  }
  q = WrenchSpaceQuality();
  const Matrix6Xd centred = wrenches.colwise() - wrenches.rowwise().mean();
  Eigen::JacobiSVD<Matrix6Xd> svd(centred);
  const auto& sv = svd.singularValues();
  int rank = 0;
  for (Eigen::Index k = 0; k < sv.size(); ++k) {
    if (sv[k] > 1e-9 * scale * std::sqrt(static_cast<double>(n))) ++rank;
  }
  q.rank = rank;
  if (rank < 6) {
    q.degenerate = true;
    q.note = "wrenches span only " + std::to_string(rank) + " of 6 dimensions";
    return q;
  }

  Matrix6Xd points = wrenches;  // qhull keeps pointers into the array while it runs
  // Without pre-merging ('Q0') qhull is about twice as fast on these small 6-D sets; it stops
  // with a precision error when facets are (nearly) coplanar, as in symmetric grasps, and then
  // the default (merging, 'Qx' in 6-D) run handles them.
  HullRun run;
  runQhull(points.data(), static_cast<int>(n), "qhull Q0", quietStream(), &run);
  if (run.exitcode != 0) {
    run = HullRun();
    points = wrenches;
    runQhull(points.data(), static_cast<int>(n), "qhull", quietStream(), &run);
  }
  if (run.exitcode != 0) {
    q.degenerate = true;
    q.note = std::string("qhull failed (exit code ") + std::to_string(run.exitcode) + ": " +
             qhullExitMeaning(run.exitcode) + ")";
    return q;
  }
  q.num_facets = run.num_facets;
  q.volume = run.volume;
  q.force_closure = run.min_offset_distance > 1e-9 * scale;
  q.epsilon = q.force_closure ? run.min_offset_distance : 0.0;
  return q;
}

WrenchSpaceQuality graspWrenchSpaceQuality(const std::vector<WrenchContact>& contacts,
                                           const Eigen::Vector3d& center_of_mass,
                                           double torque_scale, const WrenchSpaceParams& params) {
  return wrenchHullQuality(contactWrenches(contacts, center_of_mass, torque_scale, params),
                           params.hull_method);
}

double torqueScale(const Eigen::Matrix3Xd& vertices, const Eigen::Vector3d& center_of_mass) {
  if (vertices.cols() == 0) throw QualityError("torqueScale: no vertices");
  if (!vertices.allFinite() || !center_of_mass.allFinite()) {
    throw QualityError("torqueScale: vertices and centre of mass must be finite");
  }
  const double rho = (vertices.colwise() - center_of_mass).colwise().norm().maxCoeff();
  if (!(rho > 0.0)) throw QualityError("torqueScale: every vertex is at the centre of mass");
  return rho;
}

}  // namespace graspldm_ros::quality

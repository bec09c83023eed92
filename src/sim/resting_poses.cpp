#include "graspldm_ros/sim/resting_poses.h"

#include "graspldm_ros/core/quiet_stream.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include <libqhull_r/qhull_ra.h>

namespace graspldm_ros::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Facet {
  Eigen::Vector3d normal;  // outward, unit
  double offset = 0.0;     // plane normal·x = offset
  std::vector<int> vertices;
  std::vector<int> neighbours;  // facet indices
};

/// The hull's facets (qhull merges exactly coplanar ones; the rest is done below). Plain C
/// control flow around qhull: it reports errors by longjmp inside qh_new_qhull.
bool hullFacets(const Eigen::Matrix3Xd& vertices, std::vector<Facet>& facets) {
  if (vertices.cols() < 4) return false;
  std::vector<double> points(vertices.data(), vertices.data() + vertices.size());
  qhT qh_qh;
  qhT* qh = &qh_qh;
  FILE* err = core::quietStream();
  qh_zero(qh, err);
  char options[] = "qhull";
  const bool ok = qh_new_qhull(qh, 3, static_cast<int>(vertices.cols()), points.data(), False,
                               options, nullptr, err) == 0;
  if (ok) {
    std::map<unsigned int, int> index;
    facetT* facet;
    FORALLfacets { index[facet->id] = static_cast<int>(index.size()); }
    FORALLfacets {
      Facet f;
      f.normal = Eigen::Vector3d(facet->normal[0], facet->normal[1], facet->normal[2]);
      f.offset = -facet->offset;
      vertexT *vertex, **vertexp;
      FOREACHvertex_(facet->vertices) { f.vertices.push_back(qh_pointid(qh, vertex->point)); }
      facetT *neighbor, **neighborp;
      FOREACHneighbor_(facet) { f.neighbours.push_back(index[neighbor->id]); }
      std::sort(f.vertices.begin(), f.vertices.end());
      std::sort(f.neighbours.begin(), f.neighbours.end());
      facets.push_back(std::move(f));
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  return ok && facets.size() >= 4;
}

/// Convex polygon of `points` projected on the plane with `normal`: 3-D corners in
/// counter-clockwise order seen from outside (from +normal). Andrew's monotone chain.
std::vector<Eigen::Vector3d> polygon(const std::vector<Eigen::Vector3d>& points,
                                     const Eigen::Vector3d& normal, double offset) {
  const Eigen::Vector3d e1 = normal.unitOrthogonal();
  const Eigen::Vector3d e2 = normal.cross(e1);
  std::vector<std::pair<Eigen::Vector2d, std::size_t>> q;
  for (std::size_t i = 0; i < points.size(); ++i) {
    q.push_back({Eigen::Vector2d(points[i].dot(e1), points[i].dot(e2)), i});
  }
  std::sort(q.begin(), q.end(), [](const auto& a, const auto& b) {
    return a.first.x() < b.first.x() || (a.first.x() == b.first.x() && a.first.y() < b.first.y());
  });
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> hull(2 * q.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], q[i].first) <= 0.0) --k;
    hull[k++] = q[i].first;
  }
  for (std::size_t i = q.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], q[i].first) <= 0.0) --k;
    hull[k++] = q[i].first;
  }
  hull.resize(k > 1 ? k - 1 : k);
  std::vector<Eigen::Vector3d> corners;
  for (const Eigen::Vector2d& h : hull)
    corners.push_back(h.x() * e1 + h.y() * e2 + offset * normal);
  return corners;
}

double polygonArea(const std::vector<Eigen::Vector3d>& corners, const Eigen::Vector3d& normal) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < corners.size(); ++i) {
    sum += corners[i].cross(corners[(i + 1) % corners.size()]);
  }
  return 0.5 * sum.dot(normal);
}

/// Solid angle of a convex polygon seen from `eye` (a fan of triangles).
double polygonSolidAngle(const std::vector<Eigen::Vector3d>& corners, const Eigen::Vector3d& eye) {
  double total = 0.0;
  for (std::size_t i = 1; i + 1 < corners.size(); ++i) {
    const Eigen::Vector3d a = corners[0] - eye, b = corners[i] - eye, c = corners[i + 1] - eye;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    total += 2.0 * std::atan2(a.dot(b.cross(c)),
                              la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la);
  }
  return std::abs(total);
}

/// A merged hull face.
struct Face {
  std::vector<int> facets;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  double offset = 0.0;
  std::vector<Eigen::Vector3d> corners;
  double area = 0.0;
  double solid_angle = 0.0;
  double com_height = 0.0;
  double tip_angle = 0.0;
  Eigen::Vector3d tip_direction = Eigen::Vector3d::Zero();  // in-plane, towards the nearest edge
  std::vector<int> neighbours;
};

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits)
    << (std::abs(v) < 0.5 * std::pow(10.0, -digits) ? 0.0 : v);
  return s.str();
}

}  // namespace

std::vector<std::string> RestingAnalysis::describe() const {
  std::vector<std::string> lines;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const RestingPose& p = poses[i];
    lines.push_back("p " + fixed(p.probability, 3) + "  face-down normal (" +
                    fixed(p.normal.x(), 3) + ", " + fixed(p.normal.y(), 3) + ", " +
                    fixed(p.normal.z(), 3) + ")  COM height " + fixed(p.com_height, 4) +
                    " m  tips at " + fixed(p.tip_angle * 180.0 / kPi, 1) + " deg" +
                    (static_cast<int>(i) == upright ? "  (upright)" : ""));
  }
  return lines;
}

RestingAnalysis restingPoses(const core::Mesh& mesh, const Eigen::Vector3d& com,
                             const RestingOptions& options) {
  const auto angle_ok = [](double a) { return std::isfinite(a) && a >= 0.0 && a < 0.5 * kPi; };
  if (!angle_ok(options.coplanar_angle) || !angle_ok(options.min_tip_angle) ||
      !angle_ok(options.max_upright_tilt)) {
    throw std::invalid_argument("RestingOptions: angles must be in [0, pi/2)");
  }
  if (!com.allFinite()) throw std::invalid_argument("restingPoses: the COM is not finite");
  std::vector<Facet> facets;
  if (!hullFacets(mesh.vertices(), facets)) {
    throw core::MeshError("resting poses need a convex hull with a volume; this mesh is flat");
  }
  const Eigen::Matrix3Xd& v = mesh.vertices();
  for (const Facet& f : facets) {
    if (!(f.offset - f.normal.dot(com) > 0.0)) {
      throw std::invalid_argument("restingPoses: the centre of mass is not inside the hull");
    }
  }

  // Facet polygons and areas; merged faces grow from the largest facet first.
  std::vector<double> facet_area(facets.size());
  std::vector<std::vector<Eigen::Vector3d>> facet_corners(facets.size());
  for (std::size_t i = 0; i < facets.size(); ++i) {
    std::vector<Eigen::Vector3d> points;
    for (const int k : facets[i].vertices) points.push_back(v.col(k));
    facet_corners[i] = polygon(points, facets[i].normal, facets[i].offset);
    facet_area[i] = polygonArea(facet_corners[i], facets[i].normal);
  }
  std::vector<std::size_t> order(facets.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return facet_area[a] > facet_area[b]; });
  const double cos_merge = std::cos(options.coplanar_angle);
  std::vector<int> face_of(facets.size(), -1);
  std::vector<Face> faces;
  for (const std::size_t seed : order) {
    if (face_of[seed] >= 0) continue;
    const int id = static_cast<int>(faces.size());
    Face face;
    std::vector<std::size_t> stack{seed};
    face_of[seed] = id;
    while (!stack.empty()) {
      const std::size_t f = stack.back();
      stack.pop_back();
      face.facets.push_back(static_cast<int>(f));
      for (const int n : facets[f].neighbours) {
        const auto u = static_cast<std::size_t>(n);
        if (face_of[u] < 0 && facets[u].normal.dot(facets[seed].normal) >= cos_merge) {
          face_of[u] = id;
          stack.push_back(u);
        }
      }
    }
    std::sort(face.facets.begin(), face.facets.end());
    faces.push_back(std::move(face));
  }

  // Each face: its plane (area-weighted normal, supporting offset), support polygon, the share
  // of directions it covers from the COM and its stability.
  for (std::size_t id = 0; id < faces.size(); ++id) {
    Face& face = faces[id];
    std::vector<Eigen::Vector3d> points;
    for (const int f : face.facets) {
      const auto u = static_cast<std::size_t>(f);
      face.normal += facet_area[u] * facets[u].normal;
      face.solid_angle += polygonSolidAngle(facet_corners[u], com);
      for (const int k : facets[u].vertices) points.push_back(v.col(k));
      for (const int n : facets[u].neighbours) {
        const int other = face_of[static_cast<std::size_t>(n)];
        if (other != static_cast<int>(id)) face.neighbours.push_back(other);
      }
    }
    std::sort(face.neighbours.begin(), face.neighbours.end());
    face.neighbours.erase(std::unique(face.neighbours.begin(), face.neighbours.end()),
                          face.neighbours.end());
    face.normal.normalize();
    face.offset = -std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& p : points) face.offset = std::max(face.offset, face.normal.dot(p));
    face.corners = polygon(points, face.normal, face.offset);
    face.area = polygonArea(face.corners, face.normal);
    face.com_height = face.offset - face.normal.dot(com);
    // Signed distance of the COM's foot to the polygon's edges (positive inside).
    const Eigen::Vector3d foot = com + face.com_height * face.normal;
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < face.corners.size(); ++i) {
      const Eigen::Vector3d& a = face.corners[i];
      const Eigen::Vector3d& b = face.corners[(i + 1) % face.corners.size()];
      const Eigen::Vector3d inward = face.normal.cross(b - a).normalized();
      const double distance = (foot - a).dot(inward);
      if (distance < nearest) nearest = distance, face.tip_direction = -inward;
    }
    face.tip_angle = std::atan2(nearest, face.com_height);
  }

  // Where each face ends. Tipping over an edge lowers the COM (it turns about the edge, already
  // past it), so a face passes its share to a lower neighbour, and every chain ends. A face
  // rests when it is stable with the margin, or when no neighbour is lower (a round side whose
  // strips all hold the COM just inside: it lies there, rolling aside).
  const double lower_by = 1e-9 * (v.rowwise().maxCoeff() - v.rowwise().minCoeff()).norm();
  std::vector<int> next(faces.size(), -1);
  for (std::size_t id = 0; id < faces.size(); ++id) {
    if (faces[id].tip_angle >= options.min_tip_angle) continue;
    double best_dot = -std::numeric_limits<double>::infinity();
    for (const int n : faces[id].neighbours) {
      const Face& other = faces[static_cast<std::size_t>(n)];
      if (!(other.com_height < faces[id].com_height - lower_by)) continue;
      const double d = other.normal.dot(faces[id].tip_direction);
      if (d > best_dot) best_dot = d, next[id] = n;
    }
  }
  std::vector<int> end(faces.size(), -1);
  std::vector<bool> rests(faces.size(), false);
  for (std::size_t id = 0; id < faces.size(); ++id) {
    int at = static_cast<int>(id);
    while (next[static_cast<std::size_t>(at)] >= 0) at = next[static_cast<std::size_t>(at)];
    end[id] = at;
    rests[static_cast<std::size_t>(at)] = true;
  }

  std::vector<double> probability(faces.size(), 0.0);
  double total = 0.0;
  for (std::size_t id = 0; id < faces.size(); ++id) {
    probability[static_cast<std::size_t>(end[id])] += faces[id].solid_angle;
    total += faces[id].solid_angle;
  }

  RestingAnalysis result;
  result.com = com;
  result.faces = faces.size();
  std::vector<int> ids;
  for (std::size_t id = 0; id < faces.size(); ++id) {
    // A merged face can end a chain without holding the COM (its neighbours are no lower, yet
    // the COM's foot lies outside it): no pose; its share is spread by the normalisation.
    if (rests[id] && faces[id].tip_angle >= 0.0) ids.push_back(static_cast<int>(id));
  }
  double kept = 0.0;
  for (const int id : ids) kept += probability[static_cast<std::size_t>(id)];
  if (kept > 0.0) total = kept;
  std::stable_sort(ids.begin(), ids.end(), [&](int a, int b) {
    return probability[static_cast<std::size_t>(a)] > probability[static_cast<std::size_t>(b)];
  });
  for (const int id : ids) {
    const Face& face = faces[static_cast<std::size_t>(id)];
    RestingPose pose;
    pose.normal = face.normal;
    pose.probability = probability[static_cast<std::size_t>(id)] / total;
    pose.com_height = face.com_height;
    pose.tip_angle = face.tip_angle;
    pose.area = face.area;
    pose.hull_facets = face.facets.size();
    const Eigen::Matrix3d r =
        Eigen::Quaterniond::FromTwoVectors(face.normal, -Eigen::Vector3d::UnitZ())
            .toRotationMatrix();
    pose.pose.linear() = r;
    const Eigen::Vector3d c = r * com;
    pose.pose.translation() = Eigen::Vector3d(-c.x(), -c.y(), -(r * v).row(2).minCoeff());
    result.poses.push_back(pose);
  }

  // Upright: the face straight below the COM (the ray along −z leaves the hull through it),
  // then wherever that face tips to.
  int below = -1;
  double nearest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < facets.size(); ++i) {
    if (!(facets[i].normal.z() < 0.0)) continue;
    const double t = (facets[i].offset - facets[i].normal.dot(com)) / -facets[i].normal.z();
    if (t < nearest) nearest = t, below = static_cast<int>(i);
  }
  if (below >= 0) {
    const int settles = end[static_cast<std::size_t>(face_of[static_cast<std::size_t>(below)])];
    const Eigen::Vector3d& n = faces[static_cast<std::size_t>(settles)].normal;
    const double tilt = std::acos(std::clamp(-n.z(), -1.0, 1.0));
    const auto found = std::find(ids.begin(), ids.end(), settles);
    if (tilt <= options.max_upright_tilt && found != ids.end()) {
      result.upright = static_cast<int>(found - ids.begin());
      result.upright_tilt = tilt;
    }
  }
  return result;
}

RestingAnalysis restingPoses(const core::Mesh& mesh, const RestingOptions& options) {
  if (mesh.check().closed) return restingPoses(mesh, mesh.centerOfMass(), options);
  // The hull's centre of mass: the solid the simulation takes for an open mesh.
  std::vector<Facet> facets;
  if (!hullFacets(mesh.vertices(), facets)) {
    throw core::MeshError("resting poses need a convex hull with a volume; this mesh is flat");
  }
  const Eigen::Vector3d inside = mesh.vertices().rowwise().mean();
  double volume = 0.0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (const Facet& f : facets) {
    std::vector<Eigen::Vector3d> points;
    for (const int k : f.vertices) points.push_back(mesh.vertices().col(k));
    const std::vector<Eigen::Vector3d> c = polygon(points, f.normal, f.offset);
    for (std::size_t i = 1; i + 1 < c.size(); ++i) {
      const double tet =
          std::abs((c[0] - inside).dot((c[i] - inside).cross(c[i + 1] - inside))) / 6.0;
      volume += tet;
      moment += tet * (inside + c[0] + c[i] + c[i + 1]) / 4.0;
    }
  }
  return restingPoses(mesh, moment / volume, options);
}

}  // namespace graspldm_ros::sim

#include "graspldm_ros/core/mesh_repair.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <stdexcept>

namespace graspldm_ros::core {
namespace {

/// Same bounds as core::diagnose: an extent above this says millimetres, and a triangle whose
/// doubled area is below this fraction of its longest edge squared has none.
constexpr double kLargestPlausibleExtent = 2.0;
constexpr double kDegenerateRelativeArea = 1e-10;

using Face = std::array<int, 3>;

std::string count(std::size_t n, const std::string& one, const std::string& many) {
  return std::to_string(n) + ' ' + (n == 1 ? one : many);
}

std::string number(double value) {
  std::ostringstream s;
  s.precision(4);
  s << value;
  return s.str();
}

std::uint64_t edgeKey(int a, int b) {
  const auto u = static_cast<std::uint64_t>(std::min(a, b));
  const auto w = static_cast<std::uint64_t>(std::max(a, b));
  return u << 32 | w;
}

/// Edge uses sorted by edge (so that every walk below visits in a fixed order), with the
/// components (connected through any shared edge) and the manifold neighbours of each face.
struct Topology {
  struct Use {
    std::uint64_t key;
    int face;
    int from, to;  // the face traverses the edge from → to
    bool operator<(const Use& o) const { return key < o.key || (key == o.key && face < o.face); }
  };
  std::vector<Use> uses;
  /// (neighbour, same direction) over edges with exactly two uses.
  TriangleNeighbours neighbours;
  std::vector<int> component;  ///< per face, numbered in order of the first face
  int num_components = 0;
  std::vector<bool> component_closed;  ///< no boundary or non-manifold edge in it

  explicit Topology(const std::vector<Face>& faces) {
    uses.reserve(3 * faces.size());
    for (std::size_t f = 0; f < faces.size(); ++f) {
      for (std::size_t k = 0; k < 3; ++k) {
        const int a = faces[f][k], b = faces[f][(k + 1) % 3];
        uses.push_back({edgeKey(a, b), static_cast<int>(f), a, b});
      }
    }
    std::sort(uses.begin(), uses.end());
    std::vector<int> parent(faces.size());
    std::iota(parent.begin(), parent.end(), 0);
    const auto root = [&](int i) {
      while (parent[static_cast<std::size_t>(i)] != i) {
        i = parent[static_cast<std::size_t>(i)] =
            parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
      }
      return i;
    };
    neighbours.assign(faces.size(), {});
    std::vector<std::pair<int, bool>> open_faces;  // faces on a boundary / non-manifold edge
    for (std::size_t i = 0; i < uses.size();) {
      std::size_t j = i;
      while (j < uses.size() && uses[j].key == uses[i].key) ++j;
      for (std::size_t k = i + 1; k < j; ++k) {
        const int a = root(uses[i].face), b = root(uses[k].face);
        parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
      }
      if (j - i == 2) {
        const bool same = uses[i].from == uses[i + 1].from;
        neighbours[static_cast<std::size_t>(uses[i].face)].push_back({uses[i + 1].face, same});
        neighbours[static_cast<std::size_t>(uses[i + 1].face)].push_back({uses[i].face, same});
      } else {
        open_faces.push_back({uses[i].face, false});
      }
      i = j;
    }
    component.assign(faces.size(), -1);
    std::vector<int> label(faces.size(), -1);
    for (std::size_t f = 0; f < faces.size(); ++f) {
      int& l = label[static_cast<std::size_t>(root(static_cast<int>(f)))];
      if (l < 0) l = num_components++;
      component[f] = l;
    }
    component_closed.assign(static_cast<std::size_t>(num_components), true);
    for (const auto& [face, unused] : open_faces) {
      component_closed[static_cast<std::size_t>(component[static_cast<std::size_t>(face)])] = false;
    }
  }
};

double faceArea(const std::vector<Eigen::Vector3d>& p, const Face& f) {
  return 0.5 * (p[static_cast<std::size_t>(f[1])] - p[static_cast<std::size_t>(f[0])])
                   .cross(p[static_cast<std::size_t>(f[2])] - p[static_cast<std::size_t>(f[0])])
                   .norm();
}

/// Signed volume of the faces of component `c` about `origin`.
double signedVolume(const std::vector<Eigen::Vector3d>& p, const std::vector<Face>& faces,
                    const std::vector<int>& component, int c, const Eigen::Vector3d& origin) {
  double volume = 0.0;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (component[f] != c) continue;
    const Eigen::Vector3d a = p[static_cast<std::size_t>(faces[f][0])] - origin;
    const Eigen::Vector3d b = p[static_cast<std::size_t>(faces[f][1])] - origin;
    const Eigen::Vector3d d = p[static_cast<std::size_t>(faces[f][2])] - origin;
    volume += a.dot(b.cross(d)) / 6.0;
  }
  return volume;
}

/// Winding number of component `c` around `q`.
double componentWinding(const std::vector<Eigen::Vector3d>& p, const std::vector<Face>& faces,
                        const std::vector<int>& component, int c, const Eigen::Vector3d& q) {
  double total = 0.0;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (component[f] != c) continue;
    total += triangleSolidAngle(p[static_cast<std::size_t>(faces[f][0])] - q,
                                p[static_cast<std::size_t>(faces[f][1])] - q,
                                p[static_cast<std::size_t>(faces[f][2])] - q);
  }
  return total / (4.0 * M_PI);
}

/// Fan-fills the simple boundary loops of at most `max_edges` edges whose fan does not fold.
/// Returns (holes filled, their edges in total); appends centroid vertices to `p`.
std::pair<std::size_t, std::size_t> fillHoles(std::vector<Eigen::Vector3d>& p,
                                              std::vector<Face>& faces, int max_edges) {
  const Topology topo(faces);
  // Boundary half-edges as the faces traverse them; the fill traverses them the other way.
  std::map<int, std::vector<int>> outgoing;  // from → to
  std::map<int, int> incoming;
  for (std::size_t i = 0; i < topo.uses.size();) {
    std::size_t j = i;
    while (j < topo.uses.size() && topo.uses[j].key == topo.uses[i].key) ++j;
    if (j - i == 1) {
      outgoing[topo.uses[i].from].push_back(topo.uses[i].to);
      ++incoming[topo.uses[i].to];
    }
    i = j;
  }
  // A vertex where several holes meet (or a non-manifold edge ends) makes the loop ambiguous.
  const auto simple = [&](int vertex) {
    const auto out = outgoing.find(vertex);
    const auto in = incoming.find(vertex);
    return out != outgoing.end() && out->second.size() == 1 && in != incoming.end() &&
           in->second == 1;
  };
  std::set<int> visited;
  std::size_t holes = 0, edges = 0;
  for (const auto& [start, targets] : outgoing) {
    if (visited.count(start) || !simple(start)) continue;
    std::vector<int> loop{start};
    bool ok = true;
    for (int v = targets.front(); v != start; v = outgoing[v].front()) {
      if (!simple(v) || visited.count(v) || static_cast<int>(loop.size()) >= max_edges) {
        ok = false;
        break;
      }
      loop.push_back(v);
    }
    for (const int v : loop) visited.insert(v);
    if (!ok || loop.size() < 3) continue;
    const std::size_t n = loop.size();
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const int v : loop) centre += p[static_cast<std::size_t>(v)];
    centre /= static_cast<double>(n);
    // Fan triangle i traverses loop[i+1] → loop[i] → centre; all must face one way.
    std::vector<Eigen::Vector3d> normals(n);
    Eigen::Vector3d total = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d& a = p[static_cast<std::size_t>(loop[(i + 1) % n])];
      const Eigen::Vector3d& b = p[static_cast<std::size_t>(loop[i])];
      normals[i] = (b - a).cross(centre - a);
      total += normals[i];
    }
    if (!(total.norm() > 0.0)) continue;
    const bool folds = std::any_of(normals.begin(), normals.end(), [&](const Eigen::Vector3d& m) {
      return !(m.dot(total) > kDegenerateRelativeArea * total.squaredNorm());
    });
    if (folds) continue;
    if (n == 3) {
      faces.push_back({loop[1], loop[0], loop[2]});
    } else {
      const int c = static_cast<int>(p.size());
      p.push_back(centre);
      for (std::size_t i = 0; i < n; ++i) faces.push_back({loop[(i + 1) % n], loop[i], c});
    }
    ++holes;
    edges += n;
  }
  return {holes, edges};
}

}  // namespace

UnitPolicy parseUnitPolicy(const std::string& name) {
  if (name == "auto") return UnitPolicy::kAuto;
  if (name == "keep") return UnitPolicy::kKeep;
  throw std::invalid_argument("unknown unit policy '" + name + "' (valid: auto, keep)");
}

double triangleSolidAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                          const Eigen::Vector3d& c) {
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  const double numerator = a.dot(b.cross(c));
  const double denominator = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
  return 2.0 * std::atan2(numerator, denominator);
}

double windingNumber(const Mesh& mesh, const Eigen::Vector3d& point) {
  double total = 0.0;
  for (Eigen::Index t = 0; t < mesh.triangles().cols(); ++t) {
    total += triangleSolidAngle(mesh.vertices().col(mesh.triangles()(0, t)) - point,
                                mesh.vertices().col(mesh.triangles()(1, t)) - point,
                                mesh.vertices().col(mesh.triangles()(2, t)) - point);
  }
  return total / (4.0 * M_PI);
}

std::string MeshRepairResult::summary() const {
  std::string text;
  for (std::size_t i = 0; i < applied.size(); ++i) text += (i ? ", " : "") + applied[i];
  std::string state;
  if (after.verdict == MeshVerdict::kOk) {
    if (!applied.empty()) state = "closed now";
  } else if (after.verdict == MeshVerdict::kPhysicsOnly) {
    state = after.non_manifold_edges
                ? "non-manifold (" + std::to_string(after.boundary_edges) + " boundary, " +
                      std::to_string(after.non_manifold_edges) + " non-manifold edges)"
                : "open (" + count(after.boundary_edges, "boundary edge", "boundary edges") + ")";
    state += ": mass from its convex hull";
  } else {
    state = after.reason;
  }
  if (!after.scale_warning.empty()) state += (state.empty() ? "" : "; ") + after.scale_warning;
  if (text.empty()) return state;
  return state.empty() ? text : text + ": " + state;
}

MeshRepairResult repairMesh(const Mesh& mesh, const MeshRepairOptions& options) {
  MeshRepairResult result;
  result.before = diagnose(mesh);
  if (result.before.verdict == MeshVerdict::kUnusable) {
    throw MeshError("unusable mesh: " + result.before.reason);
  }
  Eigen::Matrix3Xd vertices = mesh.vertices();

  // 1. Units: a table-top object is not metres across.
  const double largest = result.before.extent.maxCoeff();
  if (options.unit_policy == UnitPolicy::kAuto && largest > kLargestPlausibleExtent) {
    result.unit_scale = 0.001;
    vertices *= result.unit_scale;
    result.applied.push_back("rescaled by 0.001 (largest extent " + number(largest) +
                             ", taken as millimetres)");
  }

  // 2. Weld near-duplicates; the first vertex of a cluster keeps its position.
  Eigen::AlignedBox3d box;
  for (Eigen::Index i = 0; i < vertices.cols(); ++i) box.extend(vertices.col(i));
  std::size_t merged = 0;
  const std::vector<int> remap =
      weldVertices(vertices, kWeldRelativeTolerance * box.sizes().norm(), merged);
  std::vector<Eigen::Vector3d> p;
  for (Eigen::Index i = 0; i < vertices.cols(); ++i) {
    if (remap[static_cast<std::size_t>(i)] == static_cast<int>(p.size())) {
      p.push_back(vertices.col(i));
    }
  }
  if (merged) {
    result.applied.push_back("merged " + count(merged, "duplicate vertex", "duplicate vertices"));
  }

  // 3. Degenerate and repeated triangles: no normal, or an edge used three times.
  std::vector<Face> faces;
  std::set<Face> seen;
  std::size_t degenerate = 0, repeated = 0;
  for (Eigen::Index t = 0; t < mesh.triangles().cols(); ++t) {
    Face f{};
    for (int k = 0; k < 3; ++k) {
      f[static_cast<std::size_t>(k)] = remap[static_cast<std::size_t>(mesh.triangles()(k, t))];
    }
    const Eigen::Vector3d& a = p[static_cast<std::size_t>(f[0])];
    const Eigen::Vector3d& b = p[static_cast<std::size_t>(f[1])];
    const Eigen::Vector3d& c = p[static_cast<std::size_t>(f[2])];
    const double longest =
        std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    if (f[0] == f[1] || f[1] == f[2] || f[2] == f[0] ||
        !((b - a).cross(c - a).norm() > kDegenerateRelativeArea * longest)) {
      ++degenerate;
      continue;
    }
    Face sorted = f;
    std::sort(sorted.begin(), sorted.end());
    if (!seen.insert(sorted).second) {
      ++repeated;
      continue;
    }
    faces.push_back(f);
  }
  if (faces.empty()) throw MeshError("unusable mesh: every triangle is degenerate");
  if (degenerate) {
    result.applied.push_back("dropped " +
                             count(degenerate, "degenerate triangle", "degenerate triangles"));
  }
  if (repeated) {
    result.applied.push_back("dropped " +
                             count(repeated, "repeated triangle", "repeated triangles"));
  }

  // 4. Debris: small pieces apart from the object (never the largest one).
  {
    const Topology topo(faces);
    if (topo.num_components > 1 && options.min_component_area_share > 0.0) {
      std::vector<double> area(static_cast<std::size_t>(topo.num_components), 0.0);
      double total = 0.0;
      for (std::size_t f = 0; f < faces.size(); ++f) {
        const double a = faceArea(p, faces[f]);
        area[static_cast<std::size_t>(topo.component[f])] += a;
        total += a;
      }
      const auto biggest =
          static_cast<int>(std::max_element(area.begin(), area.end()) - area.begin());
      std::vector<bool> drop(area.size(), false);
      std::size_t dropped = 0;
      double dropped_area = 0.0;
      for (std::size_t c = 0; c < area.size(); ++c) {
        if (static_cast<int>(c) != biggest && area[c] < options.min_component_area_share * total) {
          drop[c] = true;
          ++dropped;
          dropped_area += area[c];
        }
      }
      if (dropped) {
        std::vector<Face> kept;
        for (std::size_t f = 0; f < faces.size(); ++f) {
          if (!drop[static_cast<std::size_t>(topo.component[f])]) kept.push_back(faces[f]);
        }
        faces.swap(kept);
        std::ostringstream share;
        share.precision(2);
        share << std::fixed << 100.0 * dropped_area / total;
        result.applied.push_back("dropped " +
                                 count(dropped, "small component", "small components") + " (" +
                                 share.str() + " % of the area)");
      }
    }
  }

  // 5. Consistent orientation per patch: the minority of each patch turns to agree.
  {
    const Topology topo(faces);
    const std::vector<bool> flip = minorityOrientation(topo.neighbours);
    std::size_t flipped = 0;
    for (std::size_t t = 0; t < faces.size(); ++t) {
      if (!flip[t]) continue;
      std::swap(faces[t][1], faces[t][2]);
      ++flipped;
    }
    if (flipped) {
      result.applied.push_back("reoriented " +
                               count(flipped, "flipped triangle", "flipped triangles"));
    }
  }

  // 6. Holes.
  if (options.fill_holes) {
    const auto [holes, edges] = fillHoles(p, faces, options.max_hole_edges);
    if (holes) {
      result.applied.push_back("filled " + count(holes, "hole", "holes") + " (" +
                               count(edges, "edge", "edges") + ")");
    }
  }

  // 7. Outwards: positive volume, except closed components nested in an odd number of others.
  {
    const Topology topo(faces);
    const auto n = static_cast<std::size_t>(topo.num_components);
    std::vector<Eigen::AlignedBox3d> boxes(n);
    std::vector<int> first_vertex(n, -1);
    for (std::size_t f = 0; f < faces.size(); ++f) {
      const auto c = static_cast<std::size_t>(topo.component[f]);
      for (const int v : faces[f]) boxes[c].extend(p[static_cast<std::size_t>(v)]);
      if (first_vertex[c] < 0) first_vertex[c] = faces[f][0];
    }
    std::size_t turned = 0, cavities = 0;
    for (std::size_t c = 0; c < n; ++c) {
      int depth = 0;
      if (topo.component_closed[c]) {
        for (std::size_t o = 0; o < n; ++o) {
          if (o == c || !topo.component_closed[o] || !boxes[o].contains(boxes[c])) continue;
          const Eigen::Vector3d q = p[static_cast<std::size_t>(first_vertex[c])];
          if (std::abs(componentWinding(p, faces, topo.component, static_cast<int>(o), q)) > 0.5) {
            ++depth;
          }
        }
      }
      const bool cavity = depth % 2 == 1;
      cavities += cavity;
      const double volume =
          signedVolume(p, faces, topo.component, static_cast<int>(c), boxes[c].center());
      if ((volume < 0.0) != cavity) {
        for (std::size_t f = 0; f < faces.size(); ++f) {
          if (topo.component[f] == static_cast<int>(c)) std::swap(faces[f][1], faces[f][2]);
        }
        ++turned;
      }
    }
    if (turned) {
      result.applied.push_back(n == 1 ? std::string("flipped the inverted mesh")
                                      : "turned " + count(turned, "component", "components") +
                                            " the right way out");
    }
    if (cavities) {
      result.applied.push_back("kept " + count(cavities, "inner shell", "inner shells") +
                               " facing inwards (cavities)");
    }
  }

  // A mesh that needed nothing comes back as it was, vertex order included (same scenes).
  if (result.applied.empty()) {
    result.mesh = mesh;
    result.after = result.before;
    return result;
  }
  // Compact: vertices in order of first use.
  std::vector<int> index(p.size(), -1);
  std::vector<Eigen::Vector3d> kept;
  Eigen::Matrix3Xi triangles(3, static_cast<Eigen::Index>(faces.size()));
  for (std::size_t f = 0; f < faces.size(); ++f) {
    for (std::size_t k = 0; k < 3; ++k) {
      int& i = index[static_cast<std::size_t>(faces[f][k])];
      if (i < 0) {
        i = static_cast<int>(kept.size());
        kept.push_back(p[static_cast<std::size_t>(faces[f][k])]);
      }
      triangles(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(f)) = i;
    }
  }
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(kept.size()));
  for (std::size_t i = 0; i < kept.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = kept[i];
  result.mesh = Mesh::fromArrays(out, triangles);
  result.after = diagnose(result.mesh);
  return result;
}

}  // namespace graspldm_ros::core

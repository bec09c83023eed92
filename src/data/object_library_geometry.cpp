#include "object_library_geometry.h"

#include "graspldm_ros/core/quiet_stream.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <csetjmp>
#include <map>
#include <stdexcept>
#include <tuple>

#include <Eigen/Geometry>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace graspldm_ros::data::geometry {

int MeshBuilder::addVertex(const Eigen::Vector3d& p) {
  vertices_.push_back(p);
  return static_cast<int>(vertices_.size()) - 1;
}

void MeshBuilder::addTriangle(int a, int b, int c) { triangles_.push_back({a, b, c}); }

void MeshBuilder::addQuad(int a, int b, int c, int d) {
  addTriangle(a, b, c);
  addTriangle(a, c, d);
}

void MeshBuilder::addQuadFacing(int a, int b, int c, int d, const Eigen::Vector3d& outward) {
  const Eigen::Vector3d n = (vertex(b) - vertex(a)).cross(vertex(c) - vertex(a));
  if (n.dot(outward) >= 0.0) {
    addQuad(a, b, c, d);
  } else {
    addQuad(a, d, c, b);
  }
}

bool MeshBuilder::hasDirectedEdge(int a, int b) const {
  for (const auto& t : triangles_) {
    for (int k = 0; k < 3; ++k) {
      if (t[static_cast<std::size_t>(k)] == a && t[static_cast<std::size_t>((k + 1) % 3)] == b)
        return true;
    }
  }
  return false;
}

core::Mesh MeshBuilder::build() const {
  // Renumber in order of first use so unused vertices vanish and the order is deterministic.
  std::vector<int> remap(vertices_.size(), -1);
  std::vector<int> order;
  for (const auto& t : triangles_) {
    for (int i : t) {
      if (remap[static_cast<std::size_t>(i)] < 0) {
        remap[static_cast<std::size_t>(i)] = static_cast<int>(order.size());
        order.push_back(i);
      }
    }
  }
  Eigen::Matrix3Xd v(3, static_cast<Eigen::Index>(order.size()));
  for (std::size_t k = 0; k < order.size(); ++k) {
    v.col(static_cast<Eigen::Index>(k)) = vertices_[static_cast<std::size_t>(order[k])];
  }
  Eigen::Matrix3Xi t(3, static_cast<Eigen::Index>(triangles_.size()));
  for (std::size_t k = 0; k < triangles_.size(); ++k) {
    for (int c = 0; c < 3; ++c) {
      t(c, static_cast<Eigen::Index>(k)) =
          remap[static_cast<std::size_t>(triangles_[k][static_cast<std::size_t>(c)])];
    }
  }
  return core::Mesh::fromArrays(v, t);
}

void appendSteps(std::vector<double>& values, double a, double b, double max_step) {
  const int n = std::max(1, static_cast<int>(std::ceil(std::abs(b - a) / max_step - 1e-9)));
  for (int i = 1; i < n; ++i) values.push_back(a + (b - a) * i / n);
  values.push_back(b);
}

void appendLine(Profile& profile, const Eigen::Vector2d& to, double max_step) {
  const Eigen::Vector2d from = profile.back();
  const int n = std::max(1, static_cast<int>(std::ceil((to - from).norm() / max_step - 1e-9)));
  for (int i = 1; i < n; ++i) profile.push_back(from + (to - from) * (static_cast<double>(i) / n));
  profile.push_back(to);
}

std::vector<std::vector<int>> revolve(MeshBuilder& builder, const Profile& profile, int segments,
                                      bool closed_loop, const std::function<bool(int, int)>& skip) {
  const int m = static_cast<int>(profile.size());
  std::vector<bool> pole(static_cast<std::size_t>(m), false);
  if (!closed_loop) {
    if (profile.front().x() != 0.0 || profile.back().x() != 0.0) {
      throw std::logic_error("revolve: an open profile must start and end on the axis");
    }
    pole.front() = pole.back() = true;
  }
  std::vector<double> c(static_cast<std::size_t>(segments)), s(c.size());
  for (int j = 0; j < segments; ++j) {
    const double a = 2.0 * M_PI * j / segments;
    c[static_cast<std::size_t>(j)] = std::cos(a);
    s[static_cast<std::size_t>(j)] = std::sin(a);
  }
  std::vector<std::vector<int>> rows(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) {
    const double r = profile[static_cast<std::size_t>(i)].x();
    const double z = profile[static_cast<std::size_t>(i)].y();
    auto& row = rows[static_cast<std::size_t>(i)];
    if (pole[static_cast<std::size_t>(i)]) {
      row.assign(static_cast<std::size_t>(segments), builder.addVertex({0.0, 0.0, z}));
      continue;
    }
    if (!(r > 0.0)) throw std::logic_error("revolve: interior profile point on the axis");
    for (int j = 0; j < segments; ++j) {
      row.push_back(builder.addVertex(
          {r * c[static_cast<std::size_t>(j)], r * s[static_cast<std::size_t>(j)], z}));
    }
  }
  // Column j runs counter-clockwise about z and the profile has the solid on its left, so
  // (column step) × (profile step) points outwards: quads a → b → c → d below are outward.
  const int spans = closed_loop ? m : m - 1;
  for (int i = 0; i < spans; ++i) {
    const int i1 = (i + 1) % m;
    const auto& lo = rows[static_cast<std::size_t>(i)];
    const auto& hi = rows[static_cast<std::size_t>(i1)];
    for (int j = 0; j < segments; ++j) {
      if (skip && skip(i, j)) continue;
      const int j1 = (j + 1) % segments;
      const int a = lo[static_cast<std::size_t>(j)], b = lo[static_cast<std::size_t>(j1)];
      const int cc = hi[static_cast<std::size_t>(j1)], d = hi[static_cast<std::size_t>(j)];
      if (pole[static_cast<std::size_t>(i)]) {
        builder.addTriangle(a, cc, d);
      } else if (pole[static_cast<std::size_t>(i1)]) {
        builder.addTriangle(a, b, cc);
      } else {
        builder.addQuad(a, b, cc, d);
      }
    }
  }
  return rows;
}

void latLongSurface(MeshBuilder& builder, int rows, int columns,
                    const std::function<Eigen::Vector3d(int, int)>& point) {
  const int bottom = builder.addVertex(point(0, 0));
  std::vector<std::vector<int>> ring(static_cast<std::size_t>(rows));
  ring.front().assign(static_cast<std::size_t>(columns), bottom);
  for (int i = 1; i + 1 < rows; ++i) {
    for (int j = 0; j < columns; ++j)
      ring[static_cast<std::size_t>(i)].push_back(builder.addVertex(point(i, j)));
  }
  ring.back().assign(static_cast<std::size_t>(columns), builder.addVertex(point(rows - 1, 0)));
  for (int i = 0; i + 1 < rows; ++i) {
    const auto& lo = ring[static_cast<std::size_t>(i)];
    const auto& hi = ring[static_cast<std::size_t>(i + 1)];
    for (int j = 0; j < columns; ++j) {
      const auto j0 = static_cast<std::size_t>(j), j1 = static_cast<std::size_t>((j + 1) % columns);
      if (i == 0) {
        builder.addTriangle(lo[j0], hi[j1], hi[j0]);
      } else if (i + 2 == rows) {
        builder.addTriangle(lo[j0], lo[j1], hi[j1]);
      } else {
        builder.addQuad(lo[j0], lo[j1], hi[j1], hi[j0]);
      }
    }
  }
}

void connectRings(MeshBuilder& builder, const std::vector<std::vector<int>>& rings) {
  for (std::size_t r = 0; r + 1 < rings.size(); ++r) {
    const auto& p = rings[r];
    const auto& q = rings[r + 1];
    const std::size_t n = p.size();
    if (q.size() != n) throw std::logic_error("connectRings: rings of different sizes");
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t k1 = (k + 1) % n;
      builder.addQuad(p[k], p[k1], q[k1], q[k]);
    }
  }
}

core::Mesh extrudeCells(const std::vector<double>& xs, const std::vector<double>& zs,
                        const std::function<bool(double, double)>& inside, double depth,
                        int y_segments) {
  const int nx = static_cast<int>(xs.size()) - 1, nz = static_cast<int>(zs.size()) - 1;
  std::vector<char> filled(static_cast<std::size_t>(nx * nz), 0);
  auto cell = [&](int i, int j) -> bool {
    if (i < 0 || j < 0 || i >= nx || j >= nz) return false;
    return filled[static_cast<std::size_t>(i * nz + j)] != 0;
  };
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < nz; ++j) {
      const double x =
          0.5 * (xs[static_cast<std::size_t>(i)] + xs[static_cast<std::size_t>(i + 1)]);
      const double z =
          0.5 * (zs[static_cast<std::size_t>(j)] + zs[static_cast<std::size_t>(j + 1)]);
      filled[static_cast<std::size_t>(i * nz + j)] = inside(x, z) ? 1 : 0;
    }
  }
  std::vector<double> ys{-0.5 * depth};
  for (int k = 1; k < y_segments; ++k) ys.push_back(-0.5 * depth + depth * k / y_segments);
  ys.push_back(0.5 * depth);

  MeshBuilder builder;
  std::map<std::tuple<int, int, int>, int> lattice;  // (i, k, j) → vertex: one per lattice point
  auto at = [&](int i, int k, int j) {
    const auto key = std::make_tuple(i, k, j);
    const auto it = lattice.find(key);
    if (it != lattice.end()) return it->second;
    const int v =
        builder.addVertex({xs[static_cast<std::size_t>(i)], ys[static_cast<std::size_t>(k)],
                           zs[static_cast<std::size_t>(j)]});
    lattice.emplace(key, v);
    return v;
  };
  const int ny = y_segments;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < nz; ++j) {
      if (!cell(i, j)) continue;
      builder.addQuadFacing(at(i, 0, j), at(i + 1, 0, j), at(i + 1, 0, j + 1), at(i, 0, j + 1),
                            -Eigen::Vector3d::UnitY());
      builder.addQuadFacing(at(i, ny, j), at(i + 1, ny, j), at(i + 1, ny, j + 1), at(i, ny, j + 1),
                            Eigen::Vector3d::UnitY());
    }
  }
  // Side walls wherever a filled cell meets an empty one, as strips across the depth.
  for (int i = 0; i <= nx; ++i) {
    for (int j = 0; j < nz; ++j) {
      const bool left = cell(i - 1, j), right = cell(i, j);
      if (left == right) continue;
      const Eigen::Vector3d out(left ? 1.0 : -1.0, 0.0, 0.0);
      for (int k = 0; k < ny; ++k) {
        builder.addQuadFacing(at(i, k, j), at(i, k + 1, j), at(i, k + 1, j + 1), at(i, k, j + 1),
                              out);
      }
    }
  }
  for (int j = 0; j <= nz; ++j) {
    for (int i = 0; i < nx; ++i) {
      const bool below = cell(i, j - 1), above = cell(i, j);
      if (below == above) continue;
      const Eigen::Vector3d out(0.0, 0.0, below ? 1.0 : -1.0);
      for (int k = 0; k < ny; ++k) {
        builder.addQuadFacing(at(i, k, j), at(i + 1, k, j), at(i + 1, k + 1, j), at(i, k + 1, j),
                              out);
      }
    }
  }
  return builder.build();
}

namespace {

using graspldm_ros::core::quietStream;

// C-style: qhull reports errors by longjmp, which must not cross C++ objects with destructors.
// Writes up to max_triangles facets (3 point ids each, outward) and returns their count, or -1.
int hullTriangles(double* points, int num_points, int* out, int max_triangles) {
  qhT qh_qh;
  qhT* qh = &qh_qh;
  FILE* err = quietStream();
  qh_zero(qh, err);
  char options[] = "qhull Qt";
  int count = -1;
  const int exitcode = qh_new_qhull(qh, 3, num_points, points, False, options, nullptr, err);
  if (exitcode == 0) {
    qh->NOerrexit = False;
    if (setjmp(qh->errexit) == 0) {
      count = 0;
      facetT* facet;
      FORALLfacets {
        if (count >= max_triangles || qh_setsize(qh, facet->vertices) != 3) {
          count = -1;
          break;
        }
        int k = 0;
        vertexT *vertex, **vertexp;
        FOREACHvertex_(facet->vertices) { out[3 * count + k++] = qh_pointid(qh, vertex->point); }
        // Wind the triangle along the facet's outward normal.
        const double* a = points + 3 * out[3 * count];
        const double* b = points + 3 * out[3 * count + 1];
        const double* c = points + 3 * out[3 * count + 2];
        const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                             u[0] * w[1] - u[1] * w[0]};
        if (n[0] * facet->normal[0] + n[1] * facet->normal[1] + n[2] * facet->normal[2] < 0.0) {
          const int tmp = out[3 * count + 1];
          out[3 * count + 1] = out[3 * count + 2];
          out[3 * count + 2] = tmp;
        }
        ++count;
      }
    }
    qh->NOerrexit = True;
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  return count;
}

double cross2(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

}  // namespace

core::Mesh convexHull(const std::vector<Eigen::Vector3d>& points) {
  const int n = static_cast<int>(points.size());
  if (n < 4) return core::Mesh();
  std::vector<double> coords;
  coords.reserve(3 * points.size());
  for (const auto& p : points) coords.insert(coords.end(), {p.x(), p.y(), p.z()});
  const int max_triangles = 2 * n;  // a 3-D hull of n points has at most 2n − 4 facets
  std::vector<int> ids(static_cast<std::size_t>(3 * max_triangles));
  const int count = hullTriangles(coords.data(), n, ids.data(), max_triangles);
  if (count <= 0) return core::Mesh();
  MeshBuilder builder;
  std::vector<int> vertex_of(points.size(), -1);
  for (int t = 0; t < count; ++t) {
    int v[3];
    for (int k = 0; k < 3; ++k) {
      const auto id = static_cast<std::size_t>(ids[static_cast<std::size_t>(3 * t + k)]);
      if (vertex_of[id] < 0) vertex_of[id] = builder.addVertex(points[id]);
      v[k] = vertex_of[id];
    }
    builder.addTriangle(v[0], v[1], v[2]);
  }
  return builder.build();
}

core::Mesh subdivide(const core::Mesh& mesh) {
  MeshBuilder builder;
  const Eigen::Matrix3Xd& v = mesh.vertices();
  const Eigen::Matrix3Xi& t = mesh.triangles();
  for (Eigen::Index i = 0; i < v.cols(); ++i) builder.addVertex(v.col(i));
  std::map<std::pair<int, int>, int> midpoint;
  auto mid = [&](int a, int b) {
    const std::pair<int, int> key(std::min(a, b), std::max(a, b));
    const auto it = midpoint.find(key);
    if (it != midpoint.end()) return it->second;
    const int m = builder.addVertex(0.5 * (v.col(a) + v.col(b)));
    midpoint.emplace(key, m);
    return m;
  };
  for (Eigen::Index i = 0; i < t.cols(); ++i) {
    const int a = t(0, i), b = t(1, i), c = t(2, i);
    const int ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
    builder.addTriangle(a, ab, ca);
    builder.addTriangle(ab, b, bc);
    builder.addTriangle(ca, bc, c);
    builder.addTriangle(ab, bc, ca);
  }
  return builder.build();
}

double minHorizontalWidth(const Eigen::Matrix3Xd& vertices) {
  std::vector<Eigen::Vector2d> p;
  p.reserve(static_cast<std::size_t>(vertices.cols()));
  for (Eigen::Index i = 0; i < vertices.cols(); ++i) p.emplace_back(vertices(0, i), vertices(1, i));
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return 0.0;
  // Andrew's monotone chain.
  std::vector<Eigen::Vector2d> hull(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross2(hull[k - 2], hull[k - 1], p[i]) <= 0.0) --k;
    hull[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, lower = k + 1; i > 0; --i) {
    while (k >= lower && cross2(hull[k - 2], hull[k - 1], p[i - 1]) <= 0.0) --k;
    hull[k++] = p[i - 1];
  }
  hull.resize(k - 1);
  // The minimum width of a convex polygon is attained perpendicular to one of its edges.
  double best = INFINITY;
  for (std::size_t e = 0; e < hull.size(); ++e) {
    const Eigen::Vector2d a = hull[e], b = hull[(e + 1) % hull.size()];
    const Eigen::Vector2d n = Eigen::Vector2d(b.y() - a.y(), a.x() - b.x()).normalized();
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& q : hull) {
      const double d = n.dot(q - a);
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    best = std::min(best, hi - lo);
  }
  return best;
}

void stitchTube(MeshBuilder& builder, std::vector<int> loop, const Eigen::Vector3d& u,
                const Eigen::Vector3d& v, const std::vector<TubeRing>& rings,
                const Eigen::Vector3d& end) {
  if (loop.size() < 3) throw std::logic_error("stitchTube: an opening needs 3 vertices");
  // connectRings runs the first ring's quads along loop[k] → loop[k + 1]; the surface round
  // the opening must run the other way.
  if (builder.hasDirectedEdge(loop[0], loop[1])) std::reverse(loop.begin(), loop.end());
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int i : loop) centroid += builder.vertex(i);
  centroid /= static_cast<double>(loop.size());
  double hu = 0.0, hv = 0.0;
  for (int i : loop) {
    hu = std::max(hu, std::abs((builder.vertex(i) - centroid).dot(u)));
    hv = std::max(hv, std::abs((builder.vertex(i) - centroid).dot(v)));
  }
  std::vector<Eigen::Vector2d> dirs;
  for (int i : loop) {
    const Eigen::Vector3d d = builder.vertex(i) - centroid;
    const double a = std::atan2(d.dot(v) / hv, d.dot(u) / hu);
    dirs.emplace_back(std::cos(a), std::sin(a));
  }
  std::vector<std::vector<int>> all{loop};
  for (const TubeRing& ring : rings) {
    std::vector<int> next;
    for (const Eigen::Vector2d& d : dirs) {
      next.push_back(builder.addVertex(ring.centre + ring.radius * (d.x() * u + d.y() * v)));
    }
    all.push_back(next);
  }
  connectRings(builder, all);
  const int tip = builder.addVertex(end);
  const auto& last = all.back();
  for (std::size_t k = 0; k < last.size(); ++k) {
    builder.addTriangle(last[k], last[(k + 1) % last.size()], tip);
  }
}

std::vector<int> gridOpening(const std::vector<std::vector<int>>& grid, int i0, int i1, int j0,
                             int j1) {
  const int n = static_cast<int>(grid.front().size());
  auto at = [&](int i, int j) {
    return grid[static_cast<std::size_t>(i)][static_cast<std::size_t>(((j % n) + n) % n)];
  };
  std::vector<int> loop;
  for (int j = j0; j < j1; ++j) loop.push_back(at(i0, j));
  for (int i = i0; i < i1; ++i) loop.push_back(at(i, j1));
  for (int j = j1; j > j0; --j) loop.push_back(at(i1, j));
  for (int i = i1; i > i0; --i) loop.push_back(at(i, j0));
  return loop;
}

core::Mesh extrudeRegion(const std::function<double(double, double)>& f, double x0, double y0,
                         double x1, double y1, double cell, double thickness) {
  const int nx = std::max(2, static_cast<int>(std::ceil((x1 - x0) / cell - 1e-9)));
  const int ny = std::max(2, static_cast<int>(std::ceil((y1 - y0) / cell - 1e-9)));
  const double hx = (x1 - x0) / nx, hy = (y1 - y0) / ny;
  auto px = [&](int i) { return x0 + hx * i; };
  auto py = [&](int j) { return y0 + hy * j; };
  std::vector<double> value(static_cast<std::size_t>((nx + 1) * (ny + 1)));
  auto F = [&](int i, int j) -> double& {
    return value[static_cast<std::size_t>(i * (ny + 1) + j)];
  };
  for (int i = 0; i <= nx; ++i) {
    for (int j = 0; j <= ny; ++j) {
      F(i, j) = f(px(i), py(j));
      if ((i == 0 || j == 0 || i == nx || j == ny) && F(i, j) < 0.0) {
        throw std::logic_error("extrudeRegion: the region reaches the box's border");
      }
    }
  }
  MeshBuilder builder;
  // Top and bottom vertex of each inside corner and each sign-changing edge, made once.
  std::map<std::tuple<int, int, int>, std::pair<int, int>> made;
  auto pair = [&](const Eigen::Vector2d& p) {
    return std::make_pair(builder.addVertex({p.x(), p.y(), thickness}),
                          builder.addVertex({p.x(), p.y(), 0.0}));
  };
  auto corner = [&](int i, int j) {
    const auto key = std::make_tuple(0, i, j);
    auto it = made.find(key);
    if (it == made.end()) it = made.emplace(key, pair({px(i), py(j)})).first;
    return it->second;
  };
  // Edge from (i, j) to (i + di, j + dj); kept 2 % away from either end so that no two
  // vertices coincide when f vanishes at a corner.
  auto crossing = [&](int i, int j, int di, int dj) {
    const auto key = std::make_tuple(di ? 1 : 2, i, j);
    auto it = made.find(key);
    if (it == made.end()) {
      const double fa = F(i, j), fb = F(i + di, j + dj);
      const double t = std::clamp(fa / (fa - fb), 0.02, 0.98);
      it = made.emplace(key, pair({px(i) + t * hx * di, py(j) + t * hy * dj})).first;
    }
    return it->second;
  };
  struct Item {
    std::pair<int, int> v;
    bool edge;
  };
  auto emit = [&](const std::vector<Item>& poly) {
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
      builder.addTriangle(poly[0].v.first, poly[k].v.first, poly[k + 1].v.first);
      builder.addTriangle(poly[0].v.second, poly[k + 1].v.second, poly[k].v.second);
    }
    for (std::size_t k = 0; k < poly.size(); ++k) {
      const Item& a = poly[k];
      const Item& b = poly[(k + 1) % poly.size()];
      if (a.edge && b.edge) builder.addQuad(a.v.second, b.v.second, b.v.first, a.v.first);
    }
  };
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      // Corners and edges counter-clockwise from (i, j).
      const int ci[4] = {i, i + 1, i + 1, i}, cj[4] = {j, j, j + 1, j + 1};
      bool in[4];
      for (int k = 0; k < 4; ++k) in[k] = F(ci[k], cj[k]) < 0.0;
      std::vector<Item> walk;
      for (int k = 0; k < 4; ++k) {
        const int k1 = (k + 1) % 4;
        if (in[k]) walk.push_back({corner(ci[k], cj[k]), false});
        if (in[k] != in[k1]) {
          // Each edge keyed from its lower-left end.
          const int ai = std::min(ci[k], ci[k1]), aj = std::min(cj[k], cj[k1]);
          walk.push_back(
              {crossing(ai, aj, ci[k] != ci[k1] ? 1 : 0, cj[k] != cj[k1] ? 1 : 0), true});
        }
      }
      if (walk.empty()) continue;
      const bool saddle = in[0] == in[2] && in[1] == in[3] && in[0] != in[1];
      if (saddle && !(f(px(i) + 0.5 * hx, py(j) + 0.5 * hy) < 0.0)) {
        // Two separate corners: a triangle each (the walk is edge, corner, edge round each).
        const std::size_t n = walk.size();
        for (std::size_t k = 0; k < n; ++k) {
          if (!walk[k].edge) emit({walk[(k + n - 1) % n], walk[k], walk[(k + 1) % n]});
        }
      } else {
        emit(walk);
      }
    }
  }
  return builder.build();
}

void ringStack(MeshBuilder& builder, int rows, int columns, const Eigen::Vector3d& bottom,
               const Eigen::Vector3d& top, const std::function<Eigen::Vector3d(int, int)>& ring) {
  latLongSurface(builder, rows + 2, columns, [&](int i, int j) -> Eigen::Vector3d {
    if (i == 0) return bottom;
    if (i == rows + 1) return top;
    return ring(i - 1, j);
  });
}

core::Mesh placeOnTable(const core::Mesh& mesh) {
  const Eigen::AlignedBox3d box = mesh.boundingBox();
  Eigen::Isometry3d shift = Eigen::Isometry3d::Identity();
  shift.translation() << -0.5 * (box.min().x() + box.max().x()),
      -0.5 * (box.min().y() + box.max().y()), -box.min().z();
  return mesh.transformed(shift);
}

}  // namespace graspldm_ros::data::geometry

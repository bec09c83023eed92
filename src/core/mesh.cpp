#include "graspldm_ros/core/mesh.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <system_error>
#include <vector>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

namespace graspldm_ros::core {
namespace {

/// A triangle counts as degenerate when twice its area is below this fraction of its longest
/// edge squared, i.e. its vertices are collinear up to rounding. Single-precision input
/// (assimp) rounds collinear points to ~1e-7 relative, so the bound sits well above that.
constexpr double kDegenerateRelativeArea = 1e-10;

/// "1 boundary edge", "3 boundary edges"; `many` overrides the regular plural.
std::string plural(std::size_t n, const std::string& one, const std::string& many = "") {
  return std::to_string(n) + ' ' + (n == 1 ? one : (many.empty() ? one + 's' : many));
}

/// Walks the assimp node tree, appending every referenced mesh with its accumulated transform.
void collect(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent,
             std::vector<std::array<double, 3>>& positions,
             std::vector<std::array<int, 3>>& faces) {
  const aiMatrix4x4 transform = parent * node.mTransformation;
  for (unsigned int m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[m]];
    const int offset = static_cast<int>(positions.size());
    for (unsigned int v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D p = transform * mesh.mVertices[v];
      positions.push_back(
          {static_cast<double>(p.x), static_cast<double>(p.y), static_cast<double>(p.z)});
    }
    for (unsigned int f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no volume
      faces.push_back({offset + static_cast<int>(face.mIndices[0]),
                       offset + static_cast<int>(face.mIndices[1]),
                       offset + static_cast<int>(face.mIndices[2])});
    }
  }
  for (unsigned int c = 0; c < node.mNumChildren; ++c) {
    collect(scene, *node.mChildren[c], transform, positions, faces);
  }
}

/// Integrals over the solid enclosed by the mesh (signed by orientation), relative to `origin`.
struct Moments {
  double volume = 0.0;                               // ∫ dV
  Eigen::Vector3d first = Eigen::Vector3d::Zero();   // ∫ x dV
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // ∫ x xᵀ dV
};

/// Sums the exact integrals over the signed tetrahedra (origin, a, b, c). For a tetrahedron
/// with vertices p0..p3: ∫x dV = V·Σp/4, ∫x xᵀ dV = V/20·(Σ p pᵀ + (Σp)(Σp)ᵀ); p0 = origin = 0.
/// Integrating about a point inside the bounding box keeps cancellation small for meshes far
/// from their own origin.
Moments integrate(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles,
                  const Eigen::Vector3d& origin) {
  Moments m;
  for (Eigen::Index t = 0; t < triangles.cols(); ++t) {
    const Eigen::Vector3d a = vertices.col(triangles(0, t)) - origin;
    const Eigen::Vector3d b = vertices.col(triangles(1, t)) - origin;
    const Eigen::Vector3d c = vertices.col(triangles(2, t)) - origin;
    const double v = a.dot(b.cross(c)) / 6.0;
    const Eigen::Vector3d s = a + b + c;
    m.volume += v;
    m.first += v / 4.0 * s;
    m.second +=
        v / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  return m;
}

void writeNumber(std::ostream& out, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);  // shortest round trip
  out.write(buffer, result.ptr - buffer);
}

}  // namespace

std::string MeshCheck::describe() const {
  std::ostringstream s;
  if (closed) {
    s << "closed: ";
  } else {
    std::vector<std::string> problems;
    if (num_triangles == 0) problems.push_back("no triangles");
    if (boundary_edges) problems.push_back(plural(boundary_edges, "boundary edge"));
    if (non_manifold_edges) problems.push_back(plural(non_manifold_edges, "non-manifold edge"));
    if (inconsistent_edges) {
      problems.push_back(plural(inconsistent_edges, "inconsistently oriented edge"));
    }
    if (degenerate_triangles) {
      problems.push_back(plural(degenerate_triangles, "degenerate triangle"));
    }
    s << "not closed: ";
    for (std::size_t i = 0; i < problems.size(); ++i) s << (i ? ", " : "") << problems[i];
    s << " (of ";
  }
  s << plural(num_triangles, "triangle") << ", " << plural(num_vertices, "vertex", "vertices");
  if (!closed) s << ')';
  return s.str();
}

Mesh Mesh::load(const std::string& path, double scale) {
  if (!(scale > 0.0) || !std::isfinite(scale)) {
    throw MeshError("Mesh::load('" + path + "'): scale must be positive and finite");
  }
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw MeshError("mesh file '" + path + "' does not exist");
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw MeshError("mesh file '" + path + "' is not a regular file");
  }
  Assimp::Importer importer;
  // JoinIdenticalVertices merges only vertices whose attributes are all equal; positions shared
  // by corners with different normals/UVs (and across sub-meshes) are merged below.
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
  if (scene == nullptr || scene->mRootNode == nullptr ||
      (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0) {
    const std::string extension = std::filesystem::path(path).extension().string().substr(0, 16);
    throw MeshError("cannot read mesh file '" + path + "': not a mesh the importer can parse (" +
                        (extension.empty() ? std::string("no extension") : "'" + extension + "'") +
                        ", " + std::to_string(std::filesystem::file_size(path, ec)) + " bytes)",
                    importer.GetErrorString());
  }
  std::vector<std::array<double, 3>> positions;
  std::vector<std::array<int, 3>> faces;
  collect(*scene, *scene->mRootNode, aiMatrix4x4(), positions, faces);
  if (faces.empty()) {
    throw MeshError("mesh file '" + path + "' contains no triangles");
  }

  // Merge vertices with exactly equal positions (std::map also equates +0.0 and -0.0).
  std::map<std::array<double, 3>, int> index_of;
  std::vector<int> remap(positions.size());
  std::vector<std::array<double, 3>> unique;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const auto [it, inserted] = index_of.emplace(positions[i], static_cast<int>(unique.size()));
    if (inserted) unique.push_back(positions[i]);
    remap[i] = it->second;
  }
  // Keep only vertices referenced by a triangle, in order of first use.
  std::vector<int> used(unique.size(), -1);
  Eigen::Matrix3Xi triangles(3, static_cast<Eigen::Index>(faces.size()));
  std::vector<std::array<double, 3>> kept;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    for (std::size_t k = 0; k < 3; ++k) {
      const auto merged = static_cast<std::size_t>(remap[static_cast<std::size_t>(faces[f][k])]);
      int& u = used[merged];
      if (u < 0) {
        u = static_cast<int>(kept.size());
        kept.push_back(unique[merged]);
      }
      triangles(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(f)) = u;
    }
  }
  Eigen::Matrix3Xd vertices(3, static_cast<Eigen::Index>(kept.size()));
  for (std::size_t i = 0; i < kept.size(); ++i) {
    vertices.col(static_cast<Eigen::Index>(i)) =
        scale * Eigen::Vector3d(kept[i][0], kept[i][1], kept[i][2]);
  }
  return Mesh(std::move(vertices), std::move(triangles));
}

Mesh Mesh::fromArrays(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles) {
  if (!vertices.allFinite()) {
    throw MeshError("Mesh::fromArrays: vertices contain NaN or infinite values");
  }
  if (triangles.size() > 0) {
    const int lo = triangles.minCoeff();
    const int hi = triangles.maxCoeff();
    if (lo < 0 || hi >= vertices.cols()) {
      throw MeshError("Mesh::fromArrays: triangle index out of range [0, " +
                      std::to_string(vertices.cols()) + "): found " +
                      std::to_string(lo < 0 ? lo : hi));
    }
  }
  return Mesh(vertices, triangles);
}

void Mesh::save(const std::string& path) const {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw MeshError("cannot open '" + path + "' for writing");
  out << "# graspldm_ros mesh: " << numVertices() << " vertices, " << numTriangles()
      << " triangles\n";
  for (Eigen::Index i = 0; i < vertices_.cols(); ++i) {
    out << "v ";
    writeNumber(out, vertices_(0, i));
    out << ' ';
    writeNumber(out, vertices_(1, i));
    out << ' ';
    writeNumber(out, vertices_(2, i));
    out << '\n';
  }
  for (Eigen::Index t = 0; t < triangles_.cols(); ++t) {
    out << "f " << triangles_(0, t) + 1 << ' ' << triangles_(1, t) + 1 << ' '
        << triangles_(2, t) + 1 << '\n';
  }
  out.flush();
  if (!out) throw MeshError("error while writing mesh file '" + path + "'");
}

MeshCheck Mesh::check() const {
  MeshCheck result;
  result.num_vertices = numVertices();
  result.num_triangles = numTriangles();

  // Directed edges keyed by their undirected vertex pair; `forward` tells which way round.
  struct Edge {
    std::uint64_t key;
    bool forward;
    bool operator<(const Edge& other) const { return key < other.key; }
  };
  std::vector<Edge> edges;
  edges.reserve(3 * numTriangles());
  for (Eigen::Index t = 0; t < triangles_.cols(); ++t) {
    const int i0 = triangles_(0, t), i1 = triangles_(1, t), i2 = triangles_(2, t);
    const Eigen::Vector3d a = vertices_.col(i0), b = vertices_.col(i1), c = vertices_.col(i2);
    const double longest =
        std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    const double twice_area = (b - a).cross(c - a).norm();
    if (i0 == i1 || i1 == i2 || i2 == i0) {
      ++result.degenerate_triangles;
      continue;  // a triangle with a repeated index has no proper edges to pair up
    }
    if (!(twice_area > kDegenerateRelativeArea * longest)) ++result.degenerate_triangles;
    const std::array<int, 3> idx{i0, i1, i2};
    for (int k = 0; k < 3; ++k) {
      const auto u = static_cast<std::uint64_t>(idx[static_cast<std::size_t>(k)]);
      const auto v = static_cast<std::uint64_t>(idx[static_cast<std::size_t>((k + 1) % 3)]);
      edges.push_back({std::min(u, v) << 32 | std::max(u, v), u < v});
    }
  }
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    std::size_t forward = 0;
    while (j < edges.size() && edges[j].key == edges[i].key) forward += edges[j++].forward;
    const std::size_t uses = j - i;
    ++result.num_edges;
    if (uses == 1) {
      ++result.boundary_edges;
    } else if (uses > 2) {
      ++result.non_manifold_edges;
    } else if (forward != 1) {
      ++result.inconsistent_edges;
    }
    i = j;
  }
  result.closed = result.num_triangles > 0 && result.boundary_edges == 0 &&
                  result.non_manifold_edges == 0 && result.inconsistent_edges == 0 &&
                  result.degenerate_triangles == 0;
  return result;
}

MassProperties Mesh::massProperties(double density) const {
  if (!std::isfinite(density) || density <= 0.0) {
    throw MeshError("Mesh::massProperties: density must be positive and finite");
  }
  const MeshCheck report = check();
  if (!report.closed) {
    throw MeshError("mass properties need a closed mesh; this one is " + report.describe());
  }
  const Eigen::Vector3d origin = boundingBox().center();
  Moments m = integrate(vertices_, triangles_, origin);
  MassProperties result;
  if (m.volume < 0.0) {
    // Closed and consistently oriented, but inwards: integrals of the flipped mesh are negated.
    m.volume = -m.volume;
    m.first = -m.first;
    m.second = -m.second;
    result.flipped = true;
    result.note = "mesh was oriented inwards (negative signed volume); flipped";
  }
  if (!(m.volume > 0.0)) {
    throw MeshError("mass properties need a positive volume; this closed mesh encloses none");
  }
  const Eigen::Vector3d c = m.first / m.volume;  // relative to `origin`
  const Eigen::Matrix3d covariance = m.second - m.volume * c * c.transpose();  // about the COM
  result.volume = m.volume;
  result.mass = density * m.volume;
  result.com = origin + c;
  result.inertia = density * (covariance.trace() * Eigen::Matrix3d::Identity() - covariance);
  result.inertia = 0.5 * (result.inertia + result.inertia.transpose()).eval();
  return result;
}

double Mesh::volume() const { return massProperties(1.0).volume; }

Eigen::Vector3d Mesh::centerOfMass() const { return massProperties(1.0).com; }

Eigen::Matrix3d Mesh::inertia(double density) const { return massProperties(density).inertia; }

double Mesh::surfaceArea() const {
  double area = 0.0;
  for (Eigen::Index t = 0; t < triangles_.cols(); ++t) {
    const Eigen::Vector3d a = vertices_.col(triangles_(0, t));
    area += 0.5 *
            (vertices_.col(triangles_(1, t)) - a).cross(vertices_.col(triangles_(2, t)) - a).norm();
  }
  return area;
}

Eigen::AlignedBox3d Mesh::boundingBox() const {
  Eigen::AlignedBox3d box;  // empty by default
  for (Eigen::Index i = 0; i < vertices_.cols(); ++i) box.extend(vertices_.col(i));
  return box;
}

Mesh Mesh::transformed(const Eigen::Isometry3d& pose) const {
  Eigen::Matrix3Xd moved = (pose.linear() * vertices_).colwise() + pose.translation();
  return Mesh(std::move(moved), triangles_);
}

Mesh Mesh::scaled(double factor) const {
  if (!(factor > 0.0) || !std::isfinite(factor)) {
    throw MeshError("Mesh::scaled: factor must be positive and finite, got " +
                    std::to_string(factor));
  }
  return Mesh(factor * vertices_, triangles_);
}

Mesh Mesh::flipped() const {
  Eigen::Matrix3Xi reversed = triangles_;
  reversed.row(1).swap(reversed.row(2));
  return Mesh(vertices_, std::move(reversed));
}

}  // namespace graspldm_ros::core

#include "graspldm_ros/core/mesh_roots.h"

#include <filesystem>
#include <system_error>

namespace graspldm_ros::core {

namespace fs = std::filesystem;

namespace {

/// `path` resolved as far as it exists (symlinks of the existing prefix followed, the rest
/// normalised); empty on any error.
fs::path resolved(const fs::path& path) {
  std::error_code ec;
  fs::path out = fs::weakly_canonical(path, ec);
  return ec ? fs::path() : out;
}

/// True when `path` is `root` or lies below it (both resolved).
bool isUnder(const fs::path& path, const fs::path& root) {
  auto p = path.begin();
  for (auto r = root.begin(); r != root.end(); ++r, ++p) {
    if (r->empty()) continue;  // a trailing separator
    if (p == path.end() || *p != *r) return false;
  }
  return true;
}

}  // namespace

MeshRoots::MeshRoots(const std::vector<std::string>& roots) {
  for (const std::string& root : roots) {
    std::error_code ec;
    const fs::path canonical = root.empty() ? fs::path() : fs::canonical(root, ec);
    if (root.empty() || ec || !fs::is_directory(canonical, ec)) {
      missing_.push_back(root);
      continue;
    }
    roots_.push_back(canonical.string());
  }
}

MeshRoots::Resolved MeshRoots::resolve(const std::string& requested,
                                       std::uintmax_t max_bytes) const {
  Resolved out;
  out.problem = kOutsideMeshRoots;
  // NUL bytes (possible in a ROS string) would cut the path short in the C APIs below.
  if (requested.empty() || requested.find('\0') != std::string::npos || requested.size() > 4096) {
    return out;
  }
  std::vector<fs::path> candidates;
  if (fs::path(requested).is_absolute()) {
    candidates.push_back(requested);
  } else {
    for (const std::string& root : roots_) candidates.push_back(fs::path(root) / requested);
  }
  for (const fs::path& candidate : candidates) {
    const fs::path path = resolved(candidate);
    if (path.empty()) continue;
    for (const std::string& root : roots_) {
      if (!isUnder(path, root)) continue;
      std::error_code ec;
      out.path = path.string();
      if (!fs::exists(path, ec)) {
        out.problem = "mesh file '" + requested + "' does not exist";
      } else if (!fs::is_regular_file(path, ec)) {
        out.problem = "mesh file '" + requested + "' is not a regular file";
      } else if (fs::file_size(path, ec) > max_bytes) {
        out.problem = "mesh file '" + requested + "' is larger than the limit of " +
                      std::to_string(max_bytes >> 20) + " MiB";
      } else {
        out.problem.clear();
        return out;
      }
      if (fs::path(requested).is_absolute()) return out;
      break;  // a relative path: try the next root before answering
    }
  }
  if (!out.problem.empty() && out.problem != kOutsideMeshRoots) {
    out.path.clear();
    return out;
  }
  out.path.clear();
  out.problem = kOutsideMeshRoots;
  return out;
}

}  // namespace graspldm_ros::core

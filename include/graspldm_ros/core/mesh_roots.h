// Confinement of mesh paths that arrive in requests: a path is served only when it resolves
// (symlinks and ".." followed) to a regular file under one of the configured root folders.
// Every other path gets the same answer, whether it exists or not, so a caller learns nothing
// about files outside the roots.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace graspldm_ros::core {

/// The one answer for a path outside every root (or under none that exists).
inline constexpr const char* kOutsideMeshRoots = "not under any configured mesh root";

class MeshRoots {
 public:
  /// Roots are resolved once here; a root that does not exist (or is not a folder) is left out
  /// and listed in missing().
  explicit MeshRoots(const std::vector<std::string>& roots);

  struct Resolved {
    std::string path;     ///< the resolved path; empty when refused
    std::string problem;  ///< empty when `path` may be loaded
  };

  /// Resolves `requested`: an absolute path as it is, a relative one against each root in turn.
  /// Outside every root → problem kOutsideMeshRoots (the same whether it exists or not); under a
  /// root but missing, not a regular file, or larger than `max_bytes` → a problem naming the
  /// requested path.
  Resolved resolve(const std::string& requested, std::uintmax_t max_bytes) const;

  const std::vector<std::string>& roots() const { return roots_; }
  const std::vector<std::string>& missing() const { return missing_; }

 private:
  std::vector<std::string> roots_;
  std::vector<std::string> missing_;
};

}  // namespace graspldm_ros::core

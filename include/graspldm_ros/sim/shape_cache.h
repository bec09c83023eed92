// The on-disk cache of convex decompositions (sim::objectGeometry), shared by every tool and
// node: declutter, sim_world_node, evaluator_node, the dataset generators, evaluate_trials,
// evaluate_acronym, evaluate_planar and inspect_assets all read and fill the same folder,
// core::userCacheDir("shapes") unless told otherwise (docs/simulation.md, "Shape cache").
//
// One file per key, "<key>.hulls", where the key (sim::geometryCacheKey) hashes the mesh's vertex
// and index arrays and every decomposition option, so a changed mesh or option is a new entry
// and never a stale hit. An entry holds the convex pieces as doubles (bit-exact: a hit gives the
// same pieces as the computation) and a checksum over all of it: a truncated, overwritten or
// renamed file reads as a miss, is recomputed and replaced.
//
// Several processes may fill one folder at once: each writes to a file of its own and renames it
// into place (atomic on one file system), so a reader sees a whole entry or none; a per-key lock
// file (flock) makes a second process wait for the first one's decomposition instead of
// computing it again. ROS-free, no Bullet.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace graspldm_ros::sim {

/// The shared cache: core::userCacheDir("shapes") ($GRASPLDM_CACHE_DIR/shapes, else
/// $XDG_CACHE_HOME/graspldm_ros/shapes, else ~/.cache/graspldm_ros/shapes); "" when none of
/// those variables is set.
std::string defaultShapeCacheDir();

/// "auto" → defaultShapeCacheDir(); "" or "none" → "" (no disk cache); a folder unchanged.
std::string resolveShapeCacheDir(const std::string& value);

/// The entry's file in `dir` for a 16-hex-digit key.
std::string shapeCacheFile(const std::string& dir, const std::string& key);

/// Reads an entry: false (and `hulls` untouched) when the file is missing, from another format
/// version, for another key, truncated, fails its checksum or holds non-finite numbers.
bool readShapeCacheEntry(const std::string& path, const std::string& key,
                         std::vector<Eigen::Matrix3Xd>& hulls);

/// Writes an entry atomically (a temporary file of this process, then rename), creating the
/// folder. False when it could not be written; a cache that cannot be written is not an error.
bool writeShapeCacheEntry(const std::string& path, const std::string& key,
                          const std::vector<Eigen::Matrix3Xd>& hulls);

/// Holds an exclusive lock on "<dir>/<key>.lock" while alive (blocks until it gets it), so that
/// one process computes a key while the others wait for its entry. Without the lock (read-only
/// folder, no such folder and none can be made) it holds nothing: the callers then compute.
class ShapeCacheLock {
 public:
  ShapeCacheLock(const std::string& dir, const std::string& key);
  ~ShapeCacheLock();
  ShapeCacheLock(const ShapeCacheLock&) = delete;
  ShapeCacheLock& operator=(const ShapeCacheLock&) = delete;
  bool held() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

/// What a cache folder holds.
struct ShapeCacheReport {
  std::string dir;
  std::size_t entries = 0;   ///< readable entries
  std::size_t invalid = 0;   ///< .hulls files that do not read (old format, corrupt)
  std::size_t other = 0;     ///< lock files and leftover temporary files
  std::uintmax_t bytes = 0;  ///< all of the above
  std::size_t hulls = 0;     ///< pieces in the readable entries
  /// "DIR: N entries (H hulls), M invalid, K other files, X MiB"; "no cache folder" when absent.
  std::string describe() const;
};

/// Scans `dir` (every entry is read and checked).
ShapeCacheReport shapeCacheReport(const std::string& dir);

/// Removes the cache's files from `dir` (entries, lock and temporary files; nothing else) and
/// returns how many. Safe while other processes use the folder: they recompute what is gone.
std::size_t clearShapeCache(const std::string& dir);

}  // namespace graspldm_ros::sim

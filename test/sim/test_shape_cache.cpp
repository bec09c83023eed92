// The shared on-disk cache of convex decompositions (sim/shape_cache.h) as objectGeometry() uses
// it: hits and misses, damaged entries, keys, the dataset's own copy, several processes filling
// one folder at once, the report and --clear.
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "../support/temp_dir.h"
#include "graspldm_ros/core/mesh_primitives.h"
#include "graspldm_ros/sim/collision_shapes.h"
#include "graspldm_ros/sim/shape_cache.h"

namespace gs = graspldm_ros::sim;
namespace fs = std::filesystem;
using graspldm_ros::test_support::TempDir;

namespace {

/// A cylinder forced through HACD: the only method whose pieces go to disk, and fast.
gs::CollisionShapeOptions hacdInto(const std::string& dir) {
  gs::CollisionShapeOptions o;
  o.method = gs::CollisionShapeOptions::Method::kHacd;
  o.cache_dir = dir;
  return o;
}

graspldm_ros::core::Mesh cylinder() { return graspldm_ros::core::makeCylinder(0.03, 0.10, 16); }

std::string entryOf(const std::string& dir, const graspldm_ros::core::Mesh& mesh,
                    const gs::CollisionShapeOptions& o) {
  return gs::shapeCacheFile(dir, gs::geometryCacheKey(mesh, o));
}

void expectSameHulls(const gs::ObjectGeometry& a, const gs::ObjectGeometry& b) {
  ASSERT_EQ(a.hulls.size(), b.hulls.size());
  for (std::size_t i = 0; i < a.hulls.size(); ++i) EXPECT_EQ(a.hulls[i], b.hulls[i]);  // bitwise
}

std::vector<char> bytesOf(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeBytes(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

/// Runs `body` in a child process; its exit status (0 = passed).
template <typename F>
pid_t spawn(F body) {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(body() ? 0 : 1);
  return pid;
}

int exitStatus(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

}  // namespace

TEST(ShapeCache, MissThenHitWithTheSamePieces) {
  TempDir dir("shape_cache");
  const auto mesh = cylinder();
  const auto o = hacdInto(dir.path().string());
  gs::clearGeometryCache();
  const auto first = gs::objectGeometry(mesh, o);
  EXPECT_EQ(first->method, "hacd");
  EXPECT_FALSE(first->from_disk_cache);
  EXPECT_EQ(gs::objectGeometry(mesh, o), first);  // memory
  EXPECT_TRUE(fs::exists(entryOf(dir.path().string(), mesh, o)));
  gs::clearGeometryCache();
  const auto second = gs::objectGeometry(mesh, o);
  EXPECT_TRUE(second->from_disk_cache);
  expectSameHulls(*first, *second);
  EXPECT_EQ(second->pieces_volume, first->pieces_volume);
  // The computation without any cache gives the same pieces as the hit.
  auto none = o;
  none.cache_dir = "none";
  expectSameHulls(gs::computeObjectGeometry(mesh, none), *second);
  gs::clearGeometryCache();
}

TEST(ShapeCache, AutoIsTheUserCacheFolder) {
  TempDir dir("shape_cache_home");
  const char* before = std::getenv("GRASPLDM_CACHE_DIR");
  const std::string saved = before ? before : "";
  ::setenv("GRASPLDM_CACHE_DIR", dir.path().c_str(), 1);
  EXPECT_EQ(gs::defaultShapeCacheDir(), (dir.path() / "shapes").string());
  EXPECT_EQ(gs::resolveShapeCacheDir("auto"), (dir.path() / "shapes").string());
  EXPECT_EQ(gs::resolveShapeCacheDir("none"), "");
  EXPECT_EQ(gs::resolveShapeCacheDir(""), "");
  EXPECT_EQ(gs::resolveShapeCacheDir("/x/y"), "/x/y");
  EXPECT_EQ(gs::CollisionShapeOptions().cache_dir, "auto");  // every user shares it by default
  const auto mesh = cylinder();
  const auto o = hacdInto("auto");
  gs::clearGeometryCache();
  gs::objectGeometry(mesh, o);
  EXPECT_TRUE(fs::exists(entryOf((dir.path() / "shapes").string(), mesh, o)));
  gs::clearGeometryCache();
  if (before) {
    ::setenv("GRASPLDM_CACHE_DIR", saved.c_str(), 1);
  } else {
    ::unsetenv("GRASPLDM_CACHE_DIR");
  }
}

TEST(ShapeCache, DamagedEntriesAreRecomputedAndReplaced) {
  TempDir dir("shape_cache_damage");
  const auto mesh = cylinder();
  const auto o = hacdInto(dir.path().string());
  const std::string file = entryOf(dir.path().string(), mesh, o);
  gs::clearGeometryCache();
  const auto good = gs::objectGeometry(mesh, o);
  const std::vector<char> original = bytesOf(file);
  ASSERT_GT(original.size(), 100u);

  std::vector<std::vector<char>> damaged;
  damaged.push_back({});                                                          // empty
  damaged.push_back({original.begin(), original.begin() + original.size() / 2});  // truncated
  damaged.push_back(original);
  damaged.back()[original.size() / 2] ^= 0x10;  // one flipped bit in a coordinate
  damaged.push_back(original);
  damaged.back().push_back('x');  // trailing byte
  for (std::size_t k = 0; k < damaged.size(); ++k) {
    SCOPED_TRACE("damage " + std::to_string(k));
    writeBytes(file, damaged[k]);
    std::vector<Eigen::Matrix3Xd> hulls;
    EXPECT_FALSE(gs::readShapeCacheEntry(file, gs::geometryCacheKey(mesh, o), hulls));
    gs::clearGeometryCache();
    const auto again = gs::objectGeometry(mesh, o);
    EXPECT_FALSE(again->from_disk_cache);
    expectSameHulls(*good, *again);
    EXPECT_EQ(bytesOf(file), original);  // rewritten whole
  }
  // A sound entry under another key's name is not that key's entry.
  auto other = o;
  other.hacd_concavity = 0.05;
  const std::string other_file = entryOf(dir.path().string(), mesh, other);
  fs::copy_file(file, other_file);
  std::vector<Eigen::Matrix3Xd> hulls;
  EXPECT_FALSE(gs::readShapeCacheEntry(other_file, gs::geometryCacheKey(mesh, other), hulls));
  gs::clearGeometryCache();
}

TEST(ShapeCache, KeyFollowsMeshAndOptionsButNotFolders) {
  const auto mesh = cylinder();
  const auto o = hacdInto("/a");
  const std::string key = gs::geometryCacheKey(mesh, o);
  EXPECT_EQ(key.size(), 16u);
  auto moved = mesh.vertices();
  moved(0, 0) += 1e-9;
  EXPECT_NE(gs::geometryCacheKey(graspldm_ros::core::Mesh::fromArrays(moved, mesh.triangles()), o),
            key);
  EXPECT_NE(gs::geometryCacheKey(mesh.scaled(1.1), o), key);
  for (int k = 0; k < 6; ++k) {
    auto c = o;
    if (k == 0) c.hacd_concavity = 0.02;
    if (k == 1) c.hacd_min_clusters = 3;
    if (k == 2) c.hacd_vertices_per_hull = 32;
    if (k == 3) c.max_hull_vertices = 32;
    if (k == 4) c.hacd_add_extra_dist_points = false;
    if (k == 5) c.method = gs::CollisionShapeOptions::Method::kAuto;
    EXPECT_NE(gs::geometryCacheKey(mesh, c), key) << "option " << k;
  }
  auto folders = o;
  folders.cache_dir = "/b";
  folders.dataset_cache_dir = "/c";
  EXPECT_EQ(gs::geometryCacheKey(mesh, folders), key);
}

TEST(ShapeCache, DatasetCopyIsReadFirstAndFilledFromTheSharedCache) {
  TempDir shared("shape_cache_shared"), local("shape_cache_local");
  const auto mesh = cylinder();
  auto o = hacdInto(shared.path().string());
  gs::clearGeometryCache();
  const auto made = gs::objectGeometry(mesh, o);  // shared only
  const std::string local_file = entryOf(local.path().string(), mesh, o);
  EXPECT_FALSE(fs::exists(local_file));
  o.dataset_cache_dir = local.path().string();
  gs::clearGeometryCache();
  const auto copied = gs::objectGeometry(mesh, o);
  EXPECT_TRUE(copied->from_disk_cache);
  EXPECT_EQ(bytesOf(local_file), bytesOf(entryOf(shared.path().string(), mesh, o)));
  // The dataset's copy alone is enough (shared cache off or cleared).
  o.cache_dir = "none";
  gs::clearGeometryCache();
  const auto pinned = gs::objectGeometry(mesh, o);
  EXPECT_TRUE(pinned->from_disk_cache);
  expectSameHulls(*made, *pinned);
  gs::clearGeometryCache();
}

TEST(ShapeCache, ThreadsAskingForOneKeyShareOneComputation) {
  TempDir dir("shape_cache_threads");
  const auto mesh = cylinder();
  const auto o = hacdInto(dir.path().string());
  gs::clearGeometryCache();
  std::vector<std::shared_ptr<const gs::ObjectGeometry>> got(4);
  std::vector<std::thread> threads;
  for (auto& g : got) threads.emplace_back([&] { g = gs::objectGeometry(mesh, o); });
  for (auto& t : threads) t.join();
  for (const auto& g : got) EXPECT_EQ(g, got[0]);
  gs::clearGeometryCache();
}

TEST(ShapeCache, TwoProcessesFillingOneFolder) {
  TempDir dir("shape_cache_procs");
  const std::string d = dir.path().string();
  std::vector<graspldm_ros::core::Mesh> meshes;
  for (int k = 0; k < 4; ++k) meshes.push_back(cylinder().scaled(1.0 + 0.1 * k));
  const auto o = hacdInto(d);
  // Both start together on the same meshes, each with its own memory cache.
  const auto fill = [&] {
    gs::clearGeometryCache();
    for (const auto& m : meshes) {
      if (gs::objectGeometry(m, o)->hulls.empty()) return false;
    }
    return true;
  };
  const pid_t a = spawn(fill), b = spawn(fill);
  EXPECT_EQ(exitStatus(a), 0);
  EXPECT_EQ(exitStatus(b), 0);
  const gs::ShapeCacheReport report = gs::shapeCacheReport(d);
  EXPECT_EQ(report.entries, meshes.size()) << report.describe();
  EXPECT_EQ(report.invalid, 0u) << report.describe();
  for (const auto& e : fs::directory_iterator(d)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
  }
  gs::clearGeometryCache();
  for (const auto& m : meshes) {
    const auto g = gs::objectGeometry(m, o);
    EXPECT_TRUE(g->from_disk_cache);
    auto none = o;
    none.cache_dir = "none";
    expectSameHulls(gs::computeObjectGeometry(m, none), *g);
  }
  gs::clearGeometryCache();
}

TEST(ShapeCache, ConcurrentWritersNeverPublishAPartialEntry) {
  // Two processes rewrite one key with different pieces as fast as they can while a third reads:
  // every read that succeeds is one writer's entry, whole.
  TempDir dir("shape_cache_race");
  const std::string key = "0123456789abcdef";
  const std::string file = gs::shapeCacheFile(dir.path().string(), key);
  const std::vector<Eigen::Matrix3Xd> small{Eigen::Matrix3Xd::Constant(3, 4, 1.0)};
  const std::vector<Eigen::Matrix3Xd> large(20, Eigen::Matrix3Xd::Constant(3, 500, 2.0));
  ASSERT_TRUE(gs::writeShapeCacheEntry(file, key, small));
  const auto writer = [&](const std::vector<Eigen::Matrix3Xd>& hulls) {
    return [&file, &key, hulls] {
      for (int i = 0; i < 200; ++i) {
        if (!gs::writeShapeCacheEntry(file, key, hulls)) return false;
      }
      return true;
    };
  };
  const pid_t a = spawn(writer(small)), b = spawn(writer(large));
  const pid_t reader = spawn([&] {
    int reads = 0;
    for (int i = 0; i < 1000; ++i) {
      std::vector<Eigen::Matrix3Xd> hulls;
      if (!gs::readShapeCacheEntry(file, key, hulls)) return false;  // always a whole entry
      if (hulls != small && hulls != large) return false;
      ++reads;
    }
    return reads == 1000;
  });
  EXPECT_EQ(exitStatus(a), 0);
  EXPECT_EQ(exitStatus(b), 0);
  EXPECT_EQ(exitStatus(reader), 0);
}

TEST(ShapeCache, SecondProcessWaitsForTheFirstOnesEntry) {
  TempDir dir("shape_cache_lock");
  const std::string d = dir.path().string();
  const auto mesh = cylinder();
  const auto o = hacdInto(d);
  const std::string key = gs::geometryCacheKey(mesh, o);
  auto none = o;
  none.cache_dir = "none";
  const gs::ObjectGeometry made = gs::computeObjectGeometry(mesh, none);
  // The child starts before the lock is taken (a forked child would inherit a held flock) and
  // asks once this process "is decomposing" the mesh: it must take the entry written under the
  // lock, not compute its own.
  int go[2];
  ASSERT_EQ(::pipe(go), 0);
  const pid_t child = spawn([&] {
    char c;
    if (::read(go[0], &c, 1) != 1) return false;
    gs::clearGeometryCache();
    return gs::objectGeometry(mesh, o)->from_disk_cache;
  });
  {
    const gs::ShapeCacheLock lock(d, key);
    ASSERT_TRUE(lock.held());
    ASSERT_EQ(::write(go[1], "x", 1), 1);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    ASSERT_TRUE(gs::writeShapeCacheEntry(gs::shapeCacheFile(d, key), key, made.hulls));
  }
  ::close(go[0]);
  ::close(go[1]);
  EXPECT_EQ(exitStatus(child), 0);
}

TEST(ShapeCache, ReportAndClear) {
  TempDir dir("shape_cache_report");
  const std::string d = dir.path().string();
  EXPECT_EQ(gs::shapeCacheReport((dir.path() / "absent").string()).entries, 0u);
  const auto o = hacdInto(d);
  gs::clearGeometryCache();
  gs::objectGeometry(cylinder(), o);
  gs::objectGeometry(cylinder().scaled(2.0), o);
  writeBytes(d + "/feedfeedfeedfeed.hulls", {'x'});
  writeBytes(d + "/notes.txt", {'x'});  // not the cache's: counted nowhere, kept
  const gs::ShapeCacheReport report = gs::shapeCacheReport(d);
  EXPECT_EQ(report.entries, 2u) << report.describe();
  EXPECT_EQ(report.invalid, 1u) << report.describe();
  EXPECT_GE(report.hulls, 2u);
  EXPECT_GT(report.bytes, 0u);
  EXPECT_NE(report.describe().find("2 entries"), std::string::npos) << report.describe();
  EXPECT_GE(gs::clearShapeCache(d), 3u);
  const gs::ShapeCacheReport after = gs::shapeCacheReport(d);
  EXPECT_EQ(after.entries + after.invalid + after.other, 0u) << after.describe();
  EXPECT_TRUE(fs::exists(d + "/notes.txt"));
  gs::clearGeometryCache();
}

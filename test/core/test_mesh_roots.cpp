// Mesh-path confinement: what a request may open, on a real folder tree with symlinks, "..",
// a file outside the roots and its missing twin (the two must get the same answer).
#include "graspldm_ros/core/mesh_roots.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "../support/temp_dir.h"

namespace gc = graspldm_ros::core;
namespace fs = std::filesystem;

namespace {

void write(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

}  // namespace

TEST(MeshRoots, OnlyFilesThatResolveBelowARootAreServed) {
  graspldm_ros::test_support::TempDir dir("mesh_roots");
  const fs::path root = dir.path() / "meshes", outside = dir.path() / "private";
  write(root / "mug.obj", "v 0 0 0\n");
  write(root / "sub" / "box.stl", "solid box\n");
  write(outside / "secret.stl", "solid secret\n");
  fs::create_symlink(outside / "secret.stl", root / "link_out.stl");  // leads outside
  fs::create_symlink(root / "mug.obj", outside / "link_in.obj");      // leads inside
  fs::create_directory_symlink(outside, root / "dir_out");

  const gc::MeshRoots roots({root.string(), (dir.path() / "missing_root").string()});
  ASSERT_EQ(roots.roots().size(), 1u);
  ASSERT_EQ(roots.missing().size(), 1u);
  const std::uintmax_t limit = 1 << 20;

  // Served: a file below the root, by absolute or relative path, through ".." that stays inside,
  // and through a link from outside that resolves inside.
  for (const std::string& ok :
       {(root / "mug.obj").string(), std::string("mug.obj"), std::string("sub/box.stl"),
        (root / "sub" / ".." / "mug.obj").string(), (outside / "link_in.obj").string()}) {
    const auto r = roots.resolve(ok, limit);
    EXPECT_EQ(r.problem, "") << ok;
    EXPECT_EQ(fs::path(r.path).filename(),
              fs::path(ok).filename() == "box.stl" ? "box.stl" : "mug.obj")
        << ok;
  }
  // Refused alike, existing or not: outside, "..", links out, odd strings.
  for (const std::string& bad :
       {(outside / "secret.stl").string(), (outside / "no_such.stl").string(),
        std::string("/etc/shadow"), std::string("/etc/no_such_file"),
        std::string("../private/secret.stl"), std::string("../private/no_such.stl"),
        (root / ".." / "private" / "secret.stl").string(), std::string("link_out.stl"),
        std::string("dir_out/secret.stl"), std::string("dir_out/no_such.stl"), std::string(""),
        std::string("mug.obj\0/etc/shadow", 20), std::string(5000, 'a')}) {
    const auto r = roots.resolve(bad, limit);
    EXPECT_EQ(r.problem, gc::kOutsideMeshRoots) << bad;
    EXPECT_EQ(r.path, "") << bad;
  }
  // Below a root, the problem may be told.
  EXPECT_EQ(roots.resolve("nothing.obj", limit).problem, "mesh file 'nothing.obj' does not exist");
  EXPECT_EQ(roots.resolve("sub", limit).problem, "mesh file 'sub' is not a regular file");
  EXPECT_EQ(roots.resolve("mug.obj", 4).problem,
            "mesh file 'mug.obj' is larger than the limit of 0 MiB");
}

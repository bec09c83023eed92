// Procedural object library: every family over many seeds and several grippers' limits gives
// closed, outward, graspable meshes; primitives match closed-form mass properties; objects are
// deterministic; splits are stable; config errors name the key.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <set>
#include <string>

#include "graspldm_ros/core/mesh_diagnosis.h"
#include "graspldm_ros/core/mesh_primitives.h"
#include "graspldm_ros/data/object_library.h"

namespace gc = graspldm_ros::core;
namespace gd = graspldm_ros::data;

namespace {

const std::string kConfigDir = std::string(GRASPLDM_URDF_DIR) + "/../config/tools";

gd::ObjectLibraryConfig limits(double min_width, double max_width, double max_extent) {
  gd::ObjectLibraryConfig c;
  c.min_graspable_width = min_width;
  c.max_graspable_width = max_width;
  c.max_extent = max_extent;
  return c;
}

gd::ObjectDescriptor object(const std::string& family, std::uint64_t seed) {
  gd::ObjectDescriptor d;
  d.family = family;
  d.seed = seed;
  d.name = gd::objectName(family, seed);
  d.split = gd::splitOf(d.name, 0.1, 0.1);
  return d;
}

// Independent of graspableWidth(): the support function sampled over 0.1° steps.
double sampledMinWidth(const gc::Mesh& mesh) {
  double best = INFINITY;
  for (int k = 0; k < 1800; ++k) {
    const double a = M_PI * k / 1800.0;
    const Eigen::RowVector3d d(std::cos(a), std::sin(a), 0.0);
    const Eigen::RowVectorXd s = d * mesh.vertices();
    best = std::min(best, s.maxCoeff() - s.minCoeff());
  }
  return best;
}

// Connected components of the triangles (sharing a vertex index).
int components(const gc::Mesh& mesh) {
  std::vector<int> parent(mesh.numVertices());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x)
      x = parent[static_cast<std::size_t>(x)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    return x;
  };
  const auto& t = mesh.triangles();
  for (Eigen::Index i = 0; i < t.cols(); ++i) {
    parent[static_cast<std::size_t>(find(t(1, i)))] = find(t(0, i));
    parent[static_cast<std::size_t>(find(t(2, i)))] = find(t(0, i));
  }
  std::set<int> roots;
  for (Eigen::Index i = 0; i < t.cols(); ++i) roots.insert(find(t(0, i)));
  return static_cast<int>(roots.size());
}

// Checks everything buildObjectMesh promises, measured here rather than trusted.
void expectGoodObject(const gc::Mesh& mesh, const gd::ObjectLibraryConfig& config,
                      const std::string& name, int holes = 0) {
  SCOPED_TRACE(name);
  const gc::MeshCheck check = mesh.check();
  ASSERT_TRUE(check.closed) << check.describe();
  EXPECT_EQ(check.degenerate_triangles, 0u);
  const gc::MassProperties mass = mesh.massProperties(150.0);
  EXPECT_FALSE(mass.flipped) << mass.note;
  EXPECT_GT(mass.volume, 0.0);
  EXPECT_GE(mesh.numTriangles(), 200u);
  EXPECT_LE(mesh.numTriangles(), 4000u);
  EXPECT_EQ(components(mesh), 1);
  // The diagnosis a user's mesh gets agrees: one watertight, outward piece.
  const gc::MeshDiagnosis diagnosis = gc::diagnose(mesh);
  EXPECT_EQ(diagnosis.verdict, gc::MeshVerdict::kOk) << diagnosis.reason;
  EXPECT_TRUE(diagnosis.watertight);
  EXPECT_EQ(diagnosis.components, 1u);
  EXPECT_EQ(diagnosis.flipped_triangles, 0u);
  EXPECT_EQ(diagnosis.duplicate_vertices, 0u);
  // Topology: genus 1 for the ring and the mug (handle stitched in), one per hole in a plate,
  // a sphere otherwise (a single stitched tube, as on the handled family's, adds no genus).
  const long euler = static_cast<long>(check.num_vertices) - static_cast<long>(check.num_edges) +
                     static_cast<long>(check.num_triangles);
  const std::string object_name = name.substr(0, name.find(' '));
  const std::string family = object_name.substr(0, object_name.rfind('_'));
  const bool ring = family == "torus" || family == "mug";
  EXPECT_EQ(euler, ring ? 0 : 2 - 2 * holes);
  // Frame: resting on z = 0, bounding box centred on the z axis.
  const Eigen::AlignedBox3d box = mesh.boundingBox();
  EXPECT_NEAR(box.min().z(), 0.0, 1e-12);
  EXPECT_NEAR(box.min().x() + box.max().x(), 0.0, 1e-12);
  EXPECT_NEAR(box.min().y() + box.max().y(), 0.0, 1e-12);
  EXPECT_LE(box.sizes().maxCoeff(), config.max_extent);
  // Graspable: exact hull width agrees with the sampled support function, inside the range.
  const double width = gd::graspableWidth(mesh);
  const double sampled = sampledMinWidth(mesh);
  EXPECT_LE(width, sampled + 1e-12);
  EXPECT_LE(sampled, width * (1.0 + 1e-3));
  if (gd::familyFitsOpening(family)) {
    EXPECT_GE(width, config.min_graspable_width);
    EXPECT_LE(width, config.max_graspable_width);
  } else {
    EXPECT_LE(width, config.max_extent);
  }
}

}  // namespace

TEST(ObjectLibrary, FamiliesAndNames) {
  const std::vector<std::string> expected = {
      "box",         "cylinder",  "sphere",   "capsule",     "cone",
      "torus",       "mug",       "bowl",     "bottle",      "superquadric",
      "convex_blob", "l_shape",   "t_shape",  "curved_tube", "flat_plate",
      "handled",     "large_box", "wide_can", "flat_bottle", "bumpy_blob"};
  EXPECT_EQ(gd::objectFamilies(), expected);
  EXPECT_EQ(gd::objectName("mug", 17), "mug_00017");
  EXPECT_EQ(gd::objectName("box", 123456), "box_123456");
}

TEST(ObjectLibrary, GraspableWidthIsTheNarrowestHorizontalWidth) {
  // A 4 × 7 cm box turned 30° about z: narrowest width 4 cm whatever the turn.
  Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
  turn.linear() = Eigen::AngleAxisd(M_PI / 6.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const gc::Mesh box = gc::makeBox(Eigen::Vector3d(0.02, 0.035, 0.05), 2).transformed(turn);
  EXPECT_NEAR(gd::graspableWidth(box), 0.04, 1e-12);
  // Regular 48-gon cylinder: width between flats is 2r cos(π/48).
  const gc::Mesh cyl = gc::makeCylinder(0.03, 0.1, 48);
  EXPECT_NEAR(gd::graspableWidth(cyl), 0.06 * std::cos(M_PI / 48.0), 1e-12);
}

// The heart of it: every family × 40 seeds × four grippers' limits.
TEST(ObjectLibrary, EveryFamilyIsWatertightOutwardAndGraspable) {
  const std::vector<gd::ObjectLibraryConfig> configs = {
      gd::ObjectLibraryConfig::fromYamlFile(kConfigDir + "/objects_panda.yaml"),
      gd::ObjectLibraryConfig::fromYamlFile(kConfigDir + "/objects_widowx.yaml"),
      limits(0.005, 0.03, 0.08),  // smallest gripper validate() accepts
      limits(0.05, 0.15, 0.30)};  // a wide one
  for (const auto& config : configs) {
    for (const auto& family : gd::objectFamilies()) {
      for (std::uint64_t seed = 0; seed < 40; ++seed) {
        const gd::ObjectDescriptor d = object(family, 1000 + seed);
        gc::Mesh mesh;
        ASSERT_NO_THROW(mesh = gd::buildObjectMesh(d, config)) << d.name;
        const auto params = gd::objectParameters(d, config);
        const auto holes = params.find("holes");
        expectGoodObject(mesh, config,
                         d.name + " (" + config.gripper + ", max width " +
                             std::to_string(config.max_graspable_width) + ")",
                         holes == params.end() ? 0 : static_cast<int>(holes->second));
        if (HasFatalFailure()) return;
      }
    }
  }
}

TEST(ObjectLibrary, PrimitivesMatchClosedFormMassProperties) {
  const gd::ObjectLibraryConfig config;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    {
      const auto d = object("box", seed);
      const auto p = gd::objectParameters(d, config);
      const double x = p.at("size_x"), y = p.at("size_y"), z = p.at("size_z");
      const gc::MassProperties m = gd::buildObjectMesh(d, config).massProperties(150.0);
      EXPECT_NEAR(m.volume / (x * y * z), 1.0, 1e-12);
      EXPECT_NEAR(m.com.z(), 0.5 * z, 1e-12);
      EXPECT_NEAR(m.com.head<2>().norm(), 0.0, 1e-12);
      EXPECT_NEAR(m.inertia(0, 0) / (m.mass * (y * y + z * z) / 12.0), 1.0, 1e-9);
      EXPECT_NEAR(m.inertia(2, 2) / (m.mass * (x * x + y * y) / 12.0), 1.0, 1e-9);
    }
    {
      const auto d = object("cylinder", seed);
      const auto p = gd::objectParameters(d, config);
      const double r = p.at("radius"), h = p.at("height");
      const gc::MassProperties m = gd::buildObjectMesh(d, config).massProperties(150.0);
      EXPECT_NEAR(m.volume / (M_PI * r * r * h), 1.0, 0.01);
      EXPECT_NEAR(m.com.z(), 0.5 * h, 1e-9);
      EXPECT_NEAR(m.inertia(2, 2) / (0.5 * m.mass * r * r), 1.0, 0.01);
    }
    {
      const auto d = object("sphere", seed);
      const double r = gd::objectParameters(d, config).at("radius");
      const gc::MassProperties m = gd::buildObjectMesh(d, config).massProperties(150.0);
      EXPECT_NEAR(m.volume / (4.0 / 3.0 * M_PI * r * r * r), 1.0, 0.01);
      EXPECT_NEAR(m.inertia(0, 0) / (0.4 * m.mass * r * r), 1.0, 0.02);
    }
    {
      const auto d = object("cone", seed);
      const auto p = gd::objectParameters(d, config);
      const double r1 = p.at("bottom_radius"), r2 = p.at("top_radius"), h = p.at("height");
      EXPECT_NEAR(gd::buildObjectMesh(d, config).volume() /
                      (M_PI * h / 3.0 * (r1 * r1 + r1 * r2 + r2 * r2)),
                  1.0, 0.01);
    }
    {
      const auto d = object("torus", seed);
      const auto p = gd::objectParameters(d, config);
      const double big = p.at("major_radius"), r = p.at("minor_radius");
      EXPECT_NEAR(gd::buildObjectMesh(d, config).volume() / (2.0 * M_PI * M_PI * big * r * r), 1.0,
                  0.01);
    }
    {
      const auto d = object("capsule", seed);
      const auto p = gd::objectParameters(d, config);
      const double r = p.at("radius"), l = p.at("length");
      EXPECT_NEAR(gd::buildObjectMesh(d, config).volume() /
                      (M_PI * r * r * l + 4.0 / 3.0 * M_PI * r * r * r),
                  1.0, 0.01);
    }
  }
}

// The handle is one tube stitched into the wall: its volume is added once, not double counted.
TEST(ObjectLibrary, MugVolumeIsCupPlusHandleOnce) {
  const gd::ObjectLibraryConfig config;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    const auto d = object("mug", seed);
    const auto p = gd::objectParameters(d, config);
    const double R = p.at("radius"), H = p.at("height"), t = p.at("wall"), tb = p.at("bottom");
    const double cup = M_PI * R * R * H - M_PI * (R - t) * (R - t) * (H - tb);
    const double a = p.at("handle_reach");
    const double b = 0.5 * (p.at("handle_top") - p.at("handle_bottom"));
    const double half_ellipse =
        0.5 * M_PI * (3.0 * (a + b) - std::sqrt((3.0 * a + b) * (a + 3.0 * b)));
    const double hy = 0.85 * R * std::sin(4.0 * M_PI / p.at("segments"));
    const double hn = 0.85 * p.at("handle_half_height");
    const double handle = M_PI * hy * hn * (half_ellipse + 2.0 * p.at("handle_offset"));
    const double volume = gd::buildObjectMesh(d, config).volume();
    EXPECT_NEAR(volume / (cup + handle), 1.0, 0.03) << d.name;
    EXPECT_GT(volume - cup * 0.99, 0.5 * handle) << d.name;  // the handle is there
  }
}

TEST(ObjectLibrary, ObjectsAreDeterministic) {
  const gd::ObjectLibraryConfig config;
  for (const auto& family : gd::objectFamilies()) {
    const gc::Mesh a = gd::buildObjectMesh(object(family, 7), config);
    const gc::Mesh b = gd::buildObjectMesh(object(family, 7), config);
    const gc::Mesh c = gd::buildObjectMesh(object(family, 8), config);
    ASSERT_EQ(a.vertices().cols(), b.vertices().cols()) << family;
    EXPECT_TRUE((a.vertices().array() == b.vertices().array()).all()) << family;
    EXPECT_TRUE((a.triangles().array() == b.triangles().array()).all()) << family;
    EXPECT_TRUE(a.vertices().cols() != c.vertices().cols() ||
                !(a.vertices().array() == c.vertices().array()).all())
        << family;
  }
  // Golden values: only arithmetic on std::mt19937_64's standard output goes into a box, so
  // these hold bit for bit on any standard library; a change here changes every dataset.
  const auto p = gd::objectParameters(object("box", 0), config);
  EXPECT_DOUBLE_EQ(p.at("size_x"), 0.024713070365635321);
  EXPECT_DOUBLE_EQ(p.at("size_y"), 0.031940145195451929);
  EXPECT_DOUBLE_EQ(p.at("size_z"), 0.073382342263343822);
}

TEST(ObjectLibrary, SurvivesAnObjRoundTrip) {
  const gd::ObjectLibraryConfig config;
  const std::string dir = testing::TempDir() + "objlib_roundtrip";
  std::filesystem::create_directories(dir);
  for (const auto& family : gd::objectFamilies()) {
    const gc::Mesh mesh = gd::buildObjectMesh(object(family, 3), config);
    const std::string path = dir + "/" + family + ".obj";
    mesh.save(path);
    const gc::Mesh loaded = gc::Mesh::load(path);  // assimp: single precision
    EXPECT_TRUE(loaded.check().closed) << family << ": " << loaded.check().describe();
    EXPECT_EQ(loaded.numTriangles(), mesh.numTriangles()) << family;
    EXPECT_NEAR(loaded.volume() / mesh.volume(), 1.0, 1e-5) << family;
  }
  std::filesystem::remove_all(dir);
}

TEST(ObjectLibrary, SplitsAreStableAndRoughlyTheFractions) {
  std::map<std::string, int> n;
  for (int k = 0; k < 1000; ++k) {
    const std::string name = gd::objectName(gd::objectFamilies()[k % 13], 1000 + k);
    const std::string split = gd::splitOf(name, 0.1, 0.15);
    EXPECT_EQ(split, gd::splitOf(name, 0.1, 0.15));
    ++n[split];
  }
  // Binomial: 3σ ≈ 0.029 (val) and 0.034 (test) of 1000.
  EXPECT_NEAR(n["val"] / 1000.0, 0.10, 0.03);
  EXPECT_NEAR(n["test"] / 1000.0, 0.15, 0.035);
  EXPECT_EQ(n["train"] + n["val"] + n["test"], 1000);
  EXPECT_EQ(gd::splitOf("mug_00017", 0.0, 0.0), "train");
  EXPECT_EQ(gd::splitOf("mug_00017", 0.0, 1.0), "test");

  // Listing: order, seeds, names; adding objects leaves the existing ones (and splits) alone.
  gd::ObjectLibraryConfig config;
  config.seed = 100;
  config.counts = {{"mug", 3}, {"box", 2}};
  const auto few = gd::listObjects(config);
  ASSERT_EQ(few.size(), 5u);
  EXPECT_EQ(few[0].name, "box_00100");
  EXPECT_EQ(few[1].name, "box_00101");
  EXPECT_EQ(few[2].name, "mug_00100");
  EXPECT_EQ(few[4].seed, 102u);
  config.counts = {{"mug", 30}, {"box", 20}, {"torus", 4}};
  const auto many = gd::listObjects(config);
  ASSERT_EQ(many.size(), 54u);
  for (const auto& d : few) {
    const auto it = std::find_if(many.begin(), many.end(),
                                 [&](const gd::ObjectDescriptor& m) { return m.name == d.name; });
    ASSERT_NE(it, many.end());
    EXPECT_EQ(it->split, d.split);
    EXPECT_EQ(it->split, gd::splitOf(d.name, config.val_fraction, config.test_fraction));
  }
}

TEST(ObjectLibrary, ReferenceConfigsLoad) {
  const auto panda = gd::ObjectLibraryConfig::fromYamlFile(kConfigDir + "/objects_panda.yaml");
  EXPECT_EQ(panda.gripper, "panda");
  EXPECT_DOUBLE_EQ(panda.max_graspable_width, 0.07);
  EXPECT_EQ(panda.counts.size(), gd::objectFamilies().size());  // every family present
  EXPECT_EQ(gd::listObjects(panda).size(), 344u);
  const auto widowx = gd::ObjectLibraryConfig::fromYamlFile(kConfigDir + "/objects_widowx.yaml");
  EXPECT_EQ(widowx.gripper, "widowx");
  EXPECT_EQ(gd::listObjects(widowx).size(), 172u);
  // Partial sections keep the defaults; the other sections of a dataset config are left to it.
  const auto partial = gd::ObjectLibraryConfig::fromYamlString(
      "sampling: {grasps: 100}\nobjects:\n  seed: 9\n  counts: {mug: 2}\n");
  EXPECT_EQ(partial.seed, 9u);
  EXPECT_EQ(partial.counts.at("mug"), 2);
  EXPECT_DOUBLE_EQ(partial.max_graspable_width, gd::ObjectLibraryConfig().max_graspable_width);
}

TEST(ObjectLibrary, ConfigErrorsNameTheKey) {
  auto message = [](const std::string& yaml) -> std::string {
    try {
      gd::ObjectLibraryConfig::fromYamlString(yaml);
    } catch (const gd::ObjectLibraryError& e) {
      return e.what();
    }
    return "(no error)";
  };
  auto expectNamed = [&](const std::string& yaml, const std::string& key) {
    const std::string m = message(yaml);
    EXPECT_NE(m.find(key), std::string::npos) << "yaml: " << yaml << "\nmessage: " << m;
  };
  expectNamed("dataset: {}\n", "objects");
  expectNamed("objects: [1, 2]\n", "objects");
  expectNamed("objects: {counts: {spoon: 3}}\n", "objects.counts.spoon");
  expectNamed("objects: {counts: {box: -1}}\n", "objects.counts.box");
  expectNamed("objects: {counts: {box: 2.5}}\n", "objects.counts.box");
  expectNamed("objects: {counts: [box]}\n", "objects.counts");
  expectNamed("objects: {max_extent: abc}\n", "objects.max_extent");
  expectNamed("objects: {max_extent: 0.05}\n", "objects.max_extent");
  expectNamed("objects: {seed: -4}\n", "objects.seed");
  expectNamed("objects: {colour: red}\n", "objects.colour");
  expectNamed("objects: {min_graspable_width: 0.08}\n", "objects.max_graspable_width");
  expectNamed("objects: {min_graspable_width: [1]}\n", "objects.min_graspable_width");
  expectNamed("objects: {val_fraction: 1.5}\n", "objects.val_fraction");
  expectNamed("objects: {val_fraction: 0.6, test_fraction: 0.6}\n", "objects.test_fraction");
  EXPECT_THROW(gd::ObjectLibraryConfig::fromYamlFile("/nonexistent/objects.yaml"),
               gd::ObjectLibraryError);
  // Unknown keys: the file, the key path, the line and the closest known key.
  EXPECT_EQ(message("objects:\n  seed: 1\n  max_extnt: 0.2\n"),
            "object library config (string):3: unknown key 'objects.max_extnt' (did you mean "
            "'max_extent'?)");
  EXPECT_EQ(message("objects: {seed: 1}\nsamplin: {}\n"),
            "object library config (string):2: unknown key 'samplin' (did you mean 'sampling'?)");
  EXPECT_EQ(message("objects:\n  seed: 1\n  max_extent: wide\n"),
            "object library config (string):3: 'objects.max_extent' must be a number, got 'wide'");
  EXPECT_EQ(
      message("objects: {counts: {box: lots}}\n"),
      "object library config (string):1: 'objects.counts.box' must be a non-negative integer, "
      "got 'lots'");
  try {
    gd::ObjectLibraryConfig::fromYamlFile("/nonexistent/objects.yaml");
  } catch (const gd::ObjectLibraryError& e) {
    EXPECT_STREQ(e.what(),
                 "object library config /nonexistent/objects.yaml: cannot read the file "
                 "(missing or unreadable)");
  }
  EXPECT_THROW(gd::buildObjectMesh(object("spoon", 1), gd::ObjectLibraryConfig()),
               gd::ObjectLibraryError);
  gd::ObjectLibraryConfig bad;
  bad.max_extent = 0.01;
  EXPECT_THROW(gd::listObjects(bad), gd::ObjectLibraryError);
  EXPECT_THROW(gd::buildObjectMesh(object("box", 1), bad), gd::ObjectLibraryError);
}

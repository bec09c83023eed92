// Unit tests for the ACRONYM reader/writer on the shared example file: schema, lossless round
// trips, and the validation errors a bad file must produce.
#include "graspldm_ros/data/acronym_file.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>

#include <Eigen/Geometry>
#include <H5Cpp.h>
#include <gtest/gtest.h>

#include "../support/temp_dir.h"

#ifndef GRASPLDM_SHARED_DIR
#error "GRASPLDM_SHARED_DIR must be defined (path of the shared folder with data/acronym)"
#endif

namespace graspldm_ros::data {
namespace {

namespace fs = std::filesystem;

const std::string kRoot = std::string(GRASPLDM_SHARED_DIR) + "/data/acronym";
const std::string kExample =
    kRoot + "/Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903.h5";

using graspldm_ros::test_support::TempDir;

/// Runs `body` expecting an AcronymError whose message contains every string in `needles`.
template <typename Body>
void expectError(Body body, std::initializer_list<std::string> needles) {
  try {
    body();
    ADD_FAILURE() << "expected AcronymError";
  } catch (const AcronymError& e) {
    const std::string msg = e.what();
    for (const std::string& n : needles) {
      EXPECT_NE(msg.find(n), std::string::npos) << "'" << n << "' not in: " << msg;
    }
  }
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Overwrites (deletes and recreates) a 1-D or N-D f64 dataset of an existing file.
void replaceDataset(const std::string& path, const std::string& name,
                    const std::vector<hsize_t>& dims, const std::vector<double>& values) {
  H5::H5File file(path, H5F_ACC_RDWR);
  if (H5Lexists(file.getId(), name.c_str(), H5P_DEFAULT) > 0) file.unlink(name);
  H5::DataSpace space(static_cast<int>(dims.size()), dims.data());
  H5::DataSet ds = file.createDataSet(name, H5::PredType::IEEE_F64LE, space);
  ds.write(values.data(), H5::PredType::NATIVE_DOUBLE);
}

/// A small valid file: 3 random rigid transforms and one flex column.
AcronymGrasps smallGrasps() {
  AcronymGrasps g;
  g.object.file = "meshes/Box/box.obj";
  g.object.scale = 0.01;
  g.object.mass = 0.15;
  g.object.volume = 0.001;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  QualityColumn success{{}, true};
  for (int i = 0; i < 3; ++i) {
    Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
    t.topLeftCorner<3, 3>() =
        Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    t.topRightCorner<3, 1>() = Eigen::Vector3d(u(rng), u(rng), u(rng));
    g.transforms.push_back(t);
    success.values.push_back(i % 2);
  }
  g.qualities["flex"][kObjectInGripper] = success;
  return g;
}

TEST(Acronym, ReadsSharedExample) {
  const AcronymGrasps g = readAcronym(kExample);
  EXPECT_EQ(g.gripper_type, "panda");
  ASSERT_EQ(g.gripper_configuration.size(), 1u);
  EXPECT_DOUBLE_EQ(g.gripper_configuration[0], 0.04);
  EXPECT_EQ(g.size(), 2000u);
  EXPECT_EQ(g.successes(), 1290u);
  EXPECT_EQ(g.successes("flex"), 1290u);
  const std::vector<bool> mask = g.successMask("flex");
  EXPECT_EQ(static_cast<std::size_t>(std::count(mask.begin(), mask.end(), true)), 1290u);

  EXPECT_EQ(g.object.file, "meshes/Mug/10f6e09036350e92b3f21f1137c3c347.obj");
  EXPECT_EQ(g.object.meshPath(kRoot),
            (fs::path(kRoot) / "meshes/Mug/10f6e09036350e92b3f21f1137c3c347.obj")
                .lexically_normal()
                .string());
  EXPECT_TRUE(fs::exists(g.object.meshPath(kRoot)));
  EXPECT_EQ(g.object.meshPath("/elsewhere/"),
            "/elsewhere/meshes/Mug/10f6e09036350e92b3f21f1137c3c347.obj");
  EXPECT_DOUBLE_EQ(g.object.density, 150.0);
  EXPECT_DOUBLE_EQ(g.object.friction, 1.0);
  EXPECT_NEAR(g.object.scale, 0.0002682457830986903, 1e-9);
  EXPECT_NEAR(g.object.mass, g.object.density * g.object.volume, 1e-6 * g.object.mass);
  EXPECT_TRUE(g.object.inertia.isApprox(g.object.inertia.transpose()));

  const QualityGroup& flex = g.qualities.at("flex");
  EXPECT_EQ(flex.size(), 5u);
  EXPECT_TRUE(flex.at("object_in_gripper").is_integer);
  for (const char* name :
       {"object_motion_during_closing_linear", "object_motion_during_closing_angular",
        "object_motion_during_shaking_linear", "object_motion_during_shaking_angular"}) {
    ASSERT_TRUE(g.hasQuality("flex", name)) << name;
    EXPECT_FALSE(g.quality("flex", name).is_integer) << name;
    EXPECT_EQ(g.quality("flex", name).values.size(), 2000u) << name;
  }
  // First transform (row-major in the file): row 0 = -0.2376301291 -0.4122818415 -0.8795200992
  // 0.1094199755
  EXPECT_DOUBLE_EQ(g.transforms[0](0, 0), -0.2376301291);
  EXPECT_DOUBLE_EQ(g.transforms[0](0, 3), 0.1094199755);
  EXPECT_DOUBLE_EQ(g.transforms[0](1, 0), -0.41228184150000002);
  EXPECT_EQ(g.transforms[0].row(3), Eigen::RowVector4d(0, 0, 0, 1));
  expectError([&] { g.successes("bullet"); }, {"grasps/qualities/bullet/object_in_gripper"});
}

TEST(Acronym, InertiaConversionFlipsOffDiagonals) {
  Eigen::Matrix3d standard;
  standard << 3, -1, -2,  //
      -1, 4, -0.5,        //
      -2, -0.5, 5;
  const Eigen::Matrix3d stored = inertiaToAcronym(standard);
  Eigen::Matrix3d expected;
  expected << 3, 1, 2,  //
      1, 4, 0.5,        //
      2, 0.5, 5;
  EXPECT_EQ(stored, expected);
  EXPECT_EQ(inertiaFromAcronym(stored), standard);
}

TEST(Acronym, RoundTripIsLossless) {
  AcronymGrasps original = readAcronym(kExample);
  const std::size_t n = original.size();
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  QualityColumn bullet_success{{}, true}, bullet_motion{{}, false};
  QualityColumn epsilon{{}, false}, force_closure{{}, true}, count{{}, true};
  for (std::size_t i = 0; i < n; ++i) {
    bullet_success.values.push_back(u(rng) < 0.5 ? 1.0 : 0.0);
    bullet_motion.values.push_back(u(rng) * 1e-3);
    epsilon.values.push_back(u(rng) / 3.0);
    force_closure.values.push_back(static_cast<double>(i % 2));
    count.values.push_back(static_cast<double>(static_cast<std::int64_t>(i) - 1000) * 1e9);
  }
  // Awkward doubles must survive bit for bit too.
  epsilon.values[0] = -0.0;
  epsilon.values[1] = std::numeric_limits<double>::denorm_min();
  epsilon.values[2] = std::numeric_limits<double>::quiet_NaN();
  epsilon.values[3] = std::numeric_limits<double>::infinity();
  epsilon.values[4] = 1.0 / 3.0;
  count.values[0] = 9007199254740992.0;  // 2^53
  original.qualities["bullet"][kObjectInGripper] = bullet_success;
  original.qualities["bullet"]["object_motion_during_shaking_linear"] = bullet_motion;
  original.qualities["analytic"]["epsilon"] = epsilon;
  original.qualities["analytic"]["force_closure"] = force_closure;
  original.qualities["analytic"]["count"] = count;
  original.object.file = "meshes/Tasse/Kaffeetasse_\xC3\xBC.obj";  // UTF-8 "ü"

  TempDir dir;
  const std::string path = dir.file("round_trip.h5");
  writeAcronym(path, original);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const AcronymGrasps copy = readAcronym(path);

  EXPECT_EQ(copy.gripper_type, original.gripper_type);
  ASSERT_EQ(copy.gripper_configuration.size(), original.gripper_configuration.size());
  EXPECT_TRUE(sameBits(copy.gripper_configuration[0], original.gripper_configuration[0]));
  EXPECT_EQ(copy.object.file, original.object.file);
  for (auto [a, b] : {std::pair{copy.object.scale, original.object.scale},
                      {copy.object.density, original.object.density},
                      {copy.object.friction, original.object.friction},
                      {copy.object.mass, original.object.mass},
                      {copy.object.volume, original.object.volume}}) {
    EXPECT_TRUE(sameBits(a, b)) << a << " vs " << b;
  }
  EXPECT_EQ(std::memcmp(copy.object.com.data(), original.object.com.data(), 3 * sizeof(double)), 0);
  EXPECT_EQ(
      std::memcmp(copy.object.inertia.data(), original.object.inertia.data(), 9 * sizeof(double)),
      0);
  ASSERT_EQ(copy.size(), n);
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(
        std::memcmp(copy.transforms[i].data(), original.transforms[i].data(), 16 * sizeof(double)),
        0)
        << "transform " << i;
  }
  ASSERT_EQ(copy.qualities.size(), 3u);
  for (const auto& [group, columns] : original.qualities) {
    ASSERT_EQ(copy.qualities.count(group), 1u) << group;
    ASSERT_EQ(copy.qualities.at(group).size(), columns.size()) << group;
    for (const auto& [name, column] : columns) {
      const QualityColumn& back = copy.quality(group, name);
      EXPECT_EQ(back.is_integer, column.is_integer) << group << "/" << name;
      ASSERT_EQ(back.values.size(), n);
      EXPECT_EQ(std::memcmp(back.values.data(), column.values.data(), n * sizeof(double)), 0)
          << group << "/" << name;
    }
  }
  EXPECT_EQ(copy.successes("flex"), 1290u);
  EXPECT_EQ(copy.successes("bullet"), original.successes("bullet"));
}

TEST(Acronym, WrittenLayoutMatchesOriginal) {
  TempDir dir;
  const std::string path = dir.file("layout.h5");
  writeAcronym(path, readAcronym(kExample));
  H5::H5File file(path, H5F_ACC_RDONLY);
  for (const char* name : {"gripper/type", "object/file"}) {
    const H5::DataSet ds = file.openDataSet(name);
    ASSERT_EQ(ds.getTypeClass(), H5T_STRING) << name;
    const H5::StrType type = ds.getStrType();
    EXPECT_TRUE(type.isVariableStr()) << name;
    EXPECT_EQ(type.getCset(), H5T_CSET_UTF8) << name;
    EXPECT_EQ(ds.getSpace().getSimpleExtentType(), H5S_SCALAR) << name;
  }
  for (const char* name :
       {"object/scale", "object/density", "object/friction", "object/mass", "object/volume"}) {
    const H5::DataSet ds = file.openDataSet(name);
    EXPECT_EQ(ds.getTypeClass(), H5T_FLOAT) << name;
    EXPECT_EQ(ds.getFloatType().getSize(), 8u) << name;
    EXPECT_EQ(ds.getSpace().getSimpleExtentType(), H5S_SCALAR) << name;
  }
  {
    const H5::DataSet ds = file.openDataSet("grasps/transforms");
    hsize_t dims[3];
    ASSERT_EQ(ds.getSpace().getSimpleExtentNdims(), 3);
    ds.getSpace().getSimpleExtentDims(dims);
    EXPECT_EQ(dims[0], 2000u);
    EXPECT_EQ(dims[1], 4u);
    EXPECT_EQ(dims[2], 4u);
    EXPECT_EQ(ds.getFloatType().getSize(), 8u);
    const H5::DSetCreatPropList plist = ds.getCreatePlist();
    EXPECT_EQ(plist.getLayout(), H5D_CHUNKED);
    ASSERT_EQ(plist.getNfilters(), 1);
    unsigned flags = 0, level = 0;
    size_t nelems = 1;
    char fname[32];
    unsigned config = 0;
    EXPECT_EQ(plist.getFilter(0, flags, nelems, &level, sizeof fname, fname, config),
              H5Z_FILTER_DEFLATE);
    EXPECT_EQ(level, 4u);
  }
  {
    const H5::DataSet ds = file.openDataSet("grasps/qualities/flex/object_in_gripper");
    EXPECT_EQ(ds.getTypeClass(), H5T_INTEGER);
    EXPECT_EQ(ds.getIntType().getSize(), 8u);
    EXPECT_EQ(ds.getIntType().getSign(), H5T_SGN_2);
    EXPECT_EQ(ds.getCreatePlist().getLayout(), H5D_CHUNKED);
  }
}

TEST(Acronym, EmptyGraspSetRoundTrips) {
  AcronymGrasps g = smallGrasps();
  g.transforms.clear();
  g.qualities["flex"][kObjectInGripper].values.clear();
  TempDir dir;
  writeAcronym(dir.file("empty.h5"), g);
  const AcronymGrasps back = readAcronym(dir.file("empty.h5"));
  EXPECT_EQ(back.size(), 0u);
  EXPECT_EQ(back.successes(), 0u);
}

TEST(Acronym, MissingFile) {
  TempDir dir;
  const std::string path = dir.file("missing.h5");
  expectError([&] { readAcronym(path); }, {path, "does not exist"});
}

TEST(Acronym, NotHdf5) {
  TempDir dir;
  const std::string path = dir.file("text.h5");
  std::ofstream(path) << "just some text, not HDF5\n";
  expectError([&] { readAcronym(path); }, {path, "not an HDF5 file"});
}

TEST(Acronym, MissingTransforms) {
  TempDir dir;
  const std::string path = dir.file("no_transforms.h5");
  writeAcronym(path, smallGrasps());
  {
    H5::H5File file(path, H5F_ACC_RDWR);
    file.unlink("grasps/transforms");
  }
  expectError([&] { readAcronym(path); }, {path, "missing required dataset", "grasps/transforms"});
  {
    H5::H5File file(path, H5F_ACC_RDWR);
    file.unlink("object");  // a missing group is reported by the dataset that needed it
  }
  expectError([&] { readAcronym(path); }, {"missing required dataset", "object/file"});
}

TEST(Acronym, WrongShapeOrType) {
  TempDir dir;
  const std::string path = dir.file("shape.h5");
  writeAcronym(path, smallGrasps());
  replaceDataset(path, "grasps/transforms", {3, 3, 4}, std::vector<double>(36, 0.0));
  expectError([&] { readAcronym(path); }, {"grasps/transforms", "shape (3,3,4)", "(N,4,4)"});

  writeAcronym(path, smallGrasps());
  replaceDataset(path, "object/com", {4}, {0, 0, 0, 0});
  expectError([&] { readAcronym(path); }, {"object/com", "(4,)"});

  writeAcronym(path, smallGrasps());
  {
    H5::H5File file(path, H5F_ACC_RDWR);
    file.unlink("object/scale");
    const std::int64_t one = 1;
    file.createDataSet("object/scale", H5::PredType::STD_I64LE, H5::DataSpace(H5S_SCALAR))
        .write(&one, H5::PredType::NATIVE_INT64);
  }
  expectError([&] { readAcronym(path); }, {"object/scale", "not floating point"});
}

TEST(Acronym, NonOrthonormalTransform) {
  TempDir dir;
  const std::string path = dir.file("skewed.h5");
  AcronymGrasps g = smallGrasps();
  g.transforms[1](0, 1) += 1e-3;
  expectError([&] { writeAcronym(path, g); }, {path, "grasps/transforms[1]", "orthonormal"});
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));

  // The same defect in a file written by someone else is caught on reading.
  writeAcronym(path, smallGrasps());
  std::vector<double> values;
  for (const Eigen::Matrix4d& t : g.transforms) {
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) values.push_back(t(r, c));
    }
  }
  replaceDataset(path, "grasps/transforms", {3, 4, 4}, values);
  expectError([&] { readAcronym(path); }, {path, "grasps/transforms[1]", "orthonormal"});

  // A reflection is orthonormal but not a rotation.
  g = smallGrasps();
  g.transforms[2].col(0) *= -1.0;
  expectError([&] { writeAcronym(path, g); }, {"grasps/transforms[2]", "reflection"});
}

TEST(Acronym, NotHomogeneousTransform) {
  TempDir dir;
  AcronymGrasps g = smallGrasps();
  g.transforms[0](3, 2) = 0.5;
  expectError([&] { writeAcronym(dir.file("h.h5"), g); },
              {"grasps/transforms[0]", "not homogeneous", "0 0 0.5 1"});
}

TEST(Acronym, MismatchedColumnLength) {
  TempDir dir;
  const std::string path = dir.file("columns.h5");
  AcronymGrasps g = smallGrasps();
  g.qualities["bullet"][kObjectInGripper] = QualityColumn{{1.0, 0.0}, true};
  expectError([&] { writeAcronym(path, g); },
              {"grasps/qualities/bullet/object_in_gripper", "2 values", "3 grasps"});

  writeAcronym(path, smallGrasps());
  replaceDataset(path, "grasps/qualities/flex/object_in_gripper", {4}, {1, 0, 1, 1});
  expectError([&] { readAcronym(path); },
              {path, "grasps/qualities/flex/object_in_gripper", "4 values", "3 grasps"});
}

TEST(Acronym, WriteFailuresLeaveNothingBehind) {
  TempDir dir;
  const std::string path = (dir.path() / "no_such_dir" / "x.h5").string();
  expectError([&] { writeAcronym(path, smallGrasps()); }, {path});
  EXPECT_FALSE(fs::exists(path + ".tmp"));

  AcronymGrasps g = smallGrasps();
  g.qualities["flex"][kObjectInGripper].values[0] = 0.5;  // not an integer
  const std::string ok_dir = dir.file("frac.h5");
  expectError([&] { writeAcronym(ok_dir, g); }, {"object_in_gripper", "non-integer"});
  EXPECT_FALSE(fs::exists(ok_dir));
  EXPECT_FALSE(fs::exists(ok_dir + ".tmp"));
}

TEST(Acronym, OverwriteReplacesFileAtomically) {
  TempDir dir;
  const std::string path = dir.file("over.h5");
  writeAcronym(path, readAcronym(kExample));
  writeAcronym(path, smallGrasps());
  EXPECT_EQ(readAcronym(path).size(), 3u);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

}  // namespace
}  // namespace graspldm_ros::data

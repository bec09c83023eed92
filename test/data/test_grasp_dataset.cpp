// Dataset files (grasp_dataset.h): lossless round trips of grasps, qualities and views, the
// atomic write, the manifest, and the errors a broken file must give.
#include "graspldm_ros/data/grasp_dataset.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include "../support/acronym_example.h"
#include "../support/temp_dir.h"

namespace graspldm_ros::data {
namespace {

namespace fs = std::filesystem;
using test_support::TempDir;

Eigen::Isometry3d randomPose(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = q.toRotationMatrix();
  t.translation() = Eigen::Vector3d(n(rng), n(rng), n(rng)) * 0.1;
  return t;
}

/// A small object with every quality column grasp_dataset.h names and `num_views` views of
/// different sizes (one of them empty: a view where segmentation lost the object).
DatasetObject makeObject(int num_grasps, int num_views, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  DatasetObject o;
  AcronymGrasps& g = o.grasps;
  g.object.file = "meshes/box_00001.obj";
  g.object.mass = 0.1;
  g.object.volume = 0.1 / 150.0;
  g.object.com = Eigen::Vector3d(0.0, 0.0, 0.03);
  g.object.inertia = Eigen::Vector3d(1e-4, 2e-4, 3e-4).asDiagonal();
  for (int i = 0; i < num_grasps; ++i) g.transforms.push_back(randomPose(rng).matrix());
  const auto column = [&](bool integer) {
    QualityColumn c;
    c.is_integer = integer;
    for (int i = 0; i < num_grasps; ++i) c.values.push_back(integer ? (u(rng) < 0.4) : u(rng));
    return c;
  };
  for (const char* name : {kObjectInGripper, "collision_free"})
    g.qualities[kBulletGroup][name] = column(true);
  for (const char* name :
       {"object_motion_during_closing_linear", "object_motion_during_closing_angular",
        "object_motion_during_shaking_linear", "object_motion_during_shaking_angular",
        "final_opening"}) {
    g.qualities[kBulletGroup][name] = column(false);
  }
  for (const char* name : {"force_closure", "antipodal"})
    g.qualities[kAnalyticGroup][name] = column(true);
  for (const char* name : {"epsilon", "volume", "distance_to_center", "contact_width"}) {
    g.qualities[kAnalyticGroup][name] = column(false);
  }
  if (num_grasps > 0) {
    g.qualities[kAnalyticGroup]["contact_width"].values[0] =
        std::numeric_limits<double>::quiet_NaN();
  }
  for (int k = 0; k < num_views; ++k) {
    PartialView v;
    v.world_from_camera = randomPose(rng);
    v.world_from_object = randomPose(rng);
    const int n = (k == 1) ? 0 : 50 + 37 * k;
    v.points.resize(3, n);
    for (int i = 0; i < 3 * n; ++i) v.points.data()[i] = static_cast<float>(u(rng) - 0.5);
    o.views.push_back(std::move(v));
  }
  return o;
}

void expectSame(const DatasetObject& a, const DatasetObject& b) {
  ASSERT_EQ(a.grasps.size(), b.grasps.size());
  for (std::size_t i = 0; i < a.grasps.size(); ++i) {
    EXPECT_EQ(a.grasps.transforms[i], b.grasps.transforms[i]) << i;
  }
  EXPECT_EQ(a.grasps.object.file, b.grasps.object.file);
  ASSERT_EQ(a.grasps.qualities.size(), b.grasps.qualities.size());
  for (const auto& [group, columns] : a.grasps.qualities) {
    ASSERT_EQ(b.grasps.qualities.count(group), 1u) << group;
    const QualityGroup& other = b.grasps.qualities.at(group);
    ASSERT_EQ(columns.size(), other.size()) << group;
    for (const auto& [name, column] : columns) {
      const QualityColumn& c = other.at(name);
      EXPECT_EQ(column.is_integer, c.is_integer) << name;
      ASSERT_EQ(column.values.size(), c.values.size()) << name;
      for (std::size_t i = 0; i < c.values.size(); ++i) {
        if (std::isnan(column.values[i])) {
          EXPECT_TRUE(std::isnan(c.values[i])) << name << ' ' << i;
        } else {
          EXPECT_EQ(column.values[i], c.values[i]) << name << ' ' << i;
        }
      }
    }
  }
  ASSERT_EQ(a.views.size(), b.views.size());
  for (std::size_t k = 0; k < a.views.size(); ++k) {
    EXPECT_EQ(a.views[k].world_from_camera.matrix(), b.views[k].world_from_camera.matrix()) << k;
    EXPECT_EQ(a.views[k].world_from_object.matrix(), b.views[k].world_from_object.matrix()) << k;
    ASSERT_EQ(a.views[k].points.cols(), b.views[k].points.cols()) << k;
    EXPECT_EQ(a.views[k].points, b.views[k].points) << k;
  }
}

TEST(GraspDataset, RoundTripKeepsGraspsQualitiesAndViews) {
  TempDir dir;
  const std::string path = dir.file("box_00001.h5");
  const DatasetObject written = makeObject(120, 4, 1);
  writeDatasetObject(path, written);
  const DatasetObject read = readDatasetObject(path);
  expectSame(written, read);
  EXPECT_EQ(read.grasps.successes(kBulletGroup), written.grasps.successes(kBulletGroup));
  // Without views: the grasps only.
  EXPECT_TRUE(readDatasetObject(path, /*read_views=*/false).views.empty());
}

TEST(GraspDataset, ViewsAreStoredAsPointsWithOffsets) {
  TempDir dir;
  const std::string path = dir.file("o.h5");
  const DatasetObject written = makeObject(3, 3, 2);
  writeDatasetObject(path, written);
  H5::H5File file(path, H5F_ACC_RDONLY);
  H5::DataSet offsets = file.openDataSet("views/point_offsets");
  std::vector<std::int64_t> o(4);
  offsets.read(o.data(), H5::PredType::NATIVE_INT64);
  EXPECT_EQ(o, (std::vector<std::int64_t>{0, 50, 50, 50 + 124}));
  H5::DataSet points = file.openDataSet("views/points");
  hsize_t dims[2];
  points.getSpace().getSimpleExtentDims(dims);
  EXPECT_EQ(dims[0], 174u);
  EXPECT_EQ(dims[1], 3u);
  EXPECT_EQ(points.getDataType().getSize(), 4u);  // f32
  // Row 50 is the first point of view 2.
  std::vector<float> all(174 * 3);
  points.read(all.data(), H5::PredType::NATIVE_FLOAT);
  EXPECT_EQ(all[150], written.views[2].points(0, 0));
  EXPECT_EQ(all[152], written.views[2].points(2, 0));
}

TEST(GraspDataset, EmptyObjectAndNoViewsRoundTrip) {
  TempDir dir;
  const std::string path = dir.file("empty.h5");
  const DatasetObject written = makeObject(0, 0, 3);
  writeDatasetObject(path, written);
  expectSame(written, readDatasetObject(path));
}

TEST(GraspDataset, PlainAcronymFileReadsWithoutViews) {
  const DatasetObject mug = readDatasetObject(test_support::kAcronymMugFile);
  EXPECT_EQ(mug.grasps.size(), 2000u);
  EXPECT_TRUE(mug.views.empty());
}

TEST(GraspDataset, WriteIsAtomicAndLeavesNoSideFiles) {
  TempDir dir;
  const std::string path = dir.file("o.h5");
  writeDatasetObject(path, makeObject(10, 2, 4));
  // A failed write (invalid view pose) leaves the old file untouched and no temporary behind.
  DatasetObject bad = makeObject(10, 2, 5);
  bad.views[1].world_from_camera.matrix()(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(writeDatasetObject(path, bad), AcronymError);
  expectSame(makeObject(10, 2, 4), readDatasetObject(path));
  // An invalid grasp transform also fails before anything is renamed over the file.
  DatasetObject bad_grasp = makeObject(10, 2, 6);
  bad_grasp.grasps.transforms[3](0, 0) = 2.0;
  EXPECT_THROW(writeDatasetObject(path, bad_grasp), AcronymError);
  expectSame(makeObject(10, 2, 4), readDatasetObject(path));
  // Overwriting with a valid object replaces it in one step.
  const DatasetObject next = makeObject(7, 1, 7);
  writeDatasetObject(path, next);
  expectSame(next, readDatasetObject(path));
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    ++entries;
    EXPECT_EQ(e.path().filename(), "o.h5");
  }
  EXPECT_EQ(entries, 1);
}

TEST(GraspDataset, TruncatedFileIsRejectedWithItsName) {
  TempDir dir;
  const std::string path = dir.file("o.h5");
  writeDatasetObject(path, makeObject(50, 2, 8));
  const auto size = fs::file_size(path);
  fs::resize_file(path, size / 2);  // what a kill during a non-atomic write would leave
  try {
    readDatasetObject(path);
    ADD_FAILURE() << "expected AcronymError";
  } catch (const AcronymError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(GraspDataset, InconsistentOffsetsAreRejected) {
  TempDir dir;
  const std::string path = dir.file("o.h5");
  writeDatasetObject(path, makeObject(5, 2, 9));
  {
    H5::H5File file(path, H5F_ACC_RDWR);
    H5::DataSet ds = file.openDataSet("views/point_offsets");
    const std::vector<std::int64_t> wrong{0, 10, 9999};
    ds.write(wrong.data(), H5::PredType::NATIVE_INT64);
  }
  EXPECT_THROW(readDatasetObject(path), AcronymError);
  EXPECT_NO_THROW(readDatasetObject(path, /*read_views=*/false));
}

TEST(GraspDataset, ManifestRoundTrip) {
  TempDir dir;
  DatasetManifest m;
  m.gripper = "widowx";
  m.config_yaml = "objects:\n  seed: 3\n# \"quoted\" text\n";
  m.trial_protocol_version = 2;
  for (int i = 0; i < 5; ++i) {
    ManifestEntry e;
    e.name = "mug_0000" + std::to_string(i);
    e.family = "mug";
    e.seed = 18446744073709551615ull - static_cast<unsigned>(i);  // full 64-bit range survives
    e.split = i == 3 ? "val" : (i == 4 ? "test" : "train");
    e.grasp_file = "grasps/" + e.name + ".h5";
    e.mesh_file = "meshes/" + e.name + ".obj";
    e.num_grasps = 1000 + i;
    e.num_successes = 300 + i;
    e.num_views = 8;
    m.objects.push_back(e);
  }
  m.write(dir.path().string());
  EXPECT_FALSE(fs::exists(dir.file("manifest.json.tmp")));
  const DatasetManifest r = DatasetManifest::read(dir.path().string());
  EXPECT_EQ(r.gripper, m.gripper);
  EXPECT_EQ(r.config_yaml, m.config_yaml);
  EXPECT_EQ(r.trial_protocol_version, 2);
  ASSERT_EQ(r.objects.size(), m.objects.size());
  for (std::size_t i = 0; i < r.objects.size(); ++i) {
    const ManifestEntry& a = m.objects[i];
    const ManifestEntry& b = r.objects[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.family, b.family);
    EXPECT_EQ(a.seed, b.seed);
    EXPECT_EQ(a.split, b.split);
    EXPECT_EQ(a.grasp_file, b.grasp_file);
    EXPECT_EQ(a.mesh_file, b.mesh_file);
    EXPECT_EQ(a.num_grasps, b.num_grasps);
    EXPECT_EQ(a.num_successes, b.num_successes);
    EXPECT_EQ(a.num_views, b.num_views);
  }
  EXPECT_EQ(r.split("train").size(), 3u);
  EXPECT_EQ(r.split("val").size(), 1u);
  EXPECT_EQ(r.split("test").front().name, "mug_00004");
}

TEST(GraspDataset, ManifestErrorsNameThePath) {
  TempDir dir;
  try {
    DatasetManifest::read(dir.path().string());
    ADD_FAILURE();
  } catch (const AcronymError& e) {
    EXPECT_NE(std::string(e.what()).find("manifest.json"), std::string::npos);
  }
  std::ofstream(dir.file("manifest.json"))
      << "{\"gripper\": \"panda\", \"objects\": [{\"name\": 1}]}";
  EXPECT_THROW(DatasetManifest::read(dir.path().string()), AcronymError);
}

}  // namespace
}  // namespace graspldm_ros::data

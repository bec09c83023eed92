// The planar dataset: file round trip, determinism, resume, and labels that a re-run trial
// reproduces, shards (config/tools/planar_tiny.yaml: 2 objects x 2 scenes).
#include <filesystem>
#include <fstream>
#include <map>
#include <unistd.h>

#include <opencv2/imgproc.hpp>
#include <sstream>

#include <gtest/gtest.h>

#include "graspldm_ros/core/shard.h"
#include "graspldm_ros/data/resumable_runner.h"
#include "graspldm_ros/planar/planar_dataset.h"
#include "graspldm_ros/planar/planar_dataset_generator.h"

namespace fs = std::filesystem;
namespace planar = graspldm_ros::planar;

namespace {

const std::string kPackage = GRASPLDM_PACKAGE_DIR;

std::string freshDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("graspldm_planar_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir.string();
}

planar::PlanarDatasetConfig tinyConfig() {
  return planar::PlanarDatasetConfig::fromYamlFile(kPackage + "/config/tools/planar_tiny.yaml",
                                                   kPackage);
}

planar::PlanarRunSummary generate(const std::string& dir, int jobs, int limit = -1) {
  planar::PlanarDatasetGenerator generator(tinyConfig(), dir, kPackage);
  planar::PlanarRunOptions options;
  options.jobs = jobs;
  options.limit = limit;
  std::ostringstream log;
  options.log = &log;
  return generator.run(generator.jobs(), options);
}

void expectSameLabels(const planar::PlanarObjectData& a, const planar::PlanarObjectData& b) {
  ASSERT_EQ(a.scenes.size(), b.scenes.size());
  for (std::size_t k = 0; k < a.scenes.size(); ++k) {
    const auto& sa = a.scenes[k];
    const auto& sb = b.scenes[k];
    EXPECT_EQ(cv::norm(sa.depth, sb.depth, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(sa.mask, sb.mask, cv::NORM_INF), 0.0);
    EXPECT_TRUE(sa.world_from_object.isApprox(sb.world_from_object, 0.0));
    ASSERT_EQ(sa.labels.size(), sb.labels.size());
    for (std::size_t i = 0; i < sa.labels.size(); ++i) {
      EXPECT_EQ(sa.labels[i].outcome, sb.labels[i].outcome) << "scene " << k << " label " << i;
      EXPECT_EQ(sa.labels[i].grasp.x, sb.labels[i].grasp.x);
      EXPECT_EQ(sa.labels[i].grasp.angle, sb.labels[i].grasp.angle);
      EXPECT_EQ(sa.labels[i].grasp.width, sb.labels[i].grasp.width);
    }
  }
}

}  // namespace

TEST(PlanarDataset, FileRoundTrip) {
  const std::string dir = freshDir("io");
  fs::create_directories(dir);
  planar::PlanarObjectData d;
  d.object = "thing";
  d.family = "box";
  d.split = "val";
  d.mesh_file = "meshes/thing.obj";
  d.density = 123.0;
  d.friction = 0.6;
  d.gripper = "panda";
  for (int k = 0; k < 2; ++k) {
    planar::PlanarObjectData::Scene s;
    s.depth = cv::Mat(8, 6, CV_32FC1, cv::Scalar(0.5f + k));
    s.depth.at<float>(1, 2) = std::nanf("");
    s.mask = cv::Mat::zeros(8, 6, CV_8UC1);
    s.mask.at<std::uint8_t>(3, 4) = 1;
    s.view.intrinsics.fx = 400 + k;
    s.view.intrinsics.cx = 2.5;
    s.view.camera_from_world.translation() = Eigen::Vector3d(0.1, 0.2, 0.5 + k);
    s.world_from_object.translation() = Eigen::Vector3d(0.01, 0.02, 0.0);
    s.noisy = k == 1;
    for (int i = 0; i < 3 - k; ++i) {
      planar::PlanarLabel l;
      l.grasp.x = 1.5 + i;
      l.grasp.y = 2.5;
      l.grasp.angle = 0.25 * i;
      l.grasp.width = 30 + i;
      l.grasp.jaw = 12;
      l.outcome = i == 0 ? planar::PlanarOutcome::kSuccess : planar::PlanarOutcome::kSlipped;
      l.tcp_z = 0.02;
      l.opening = 0.04;
      s.labels.push_back(l);
    }
    d.scenes.push_back(s);
  }
  planar::writePlanarObject(dir + "/thing.h5", d);
  const planar::PlanarObjectData r = planar::readPlanarObject(dir + "/thing.h5");
  EXPECT_EQ(r.object, "thing");
  EXPECT_EQ(r.split, "val");
  EXPECT_EQ(r.mesh_file, "meshes/thing.obj");
  EXPECT_DOUBLE_EQ(r.density, 123.0);
  ASSERT_EQ(r.scenes.size(), 2u);
  EXPECT_TRUE(std::isnan(r.scenes[0].depth.at<float>(1, 2)));
  EXPECT_FLOAT_EQ(r.scenes[1].depth.at<float>(0, 0), 1.5f);
  EXPECT_EQ(r.scenes[0].mask.at<std::uint8_t>(3, 4), 1);
  EXPECT_DOUBLE_EQ(r.scenes[1].view.intrinsics.fx, 401);
  EXPECT_EQ(r.scenes[1].view.intrinsics.width, 6);
  EXPECT_TRUE(r.scenes[1].view.camera_from_world.isApprox(d.scenes[1].view.camera_from_world));
  EXPECT_TRUE(r.scenes[1].noisy);
  ASSERT_EQ(r.scenes[1].labels.size(), 2u);
  EXPECT_EQ(r.scenes[1].labels[1].outcome, planar::PlanarOutcome::kSlipped);
  EXPECT_DOUBLE_EQ(r.scenes[1].labels[1].grasp.width, 31);
  EXPECT_THROW(planar::readPlanarObject(dir + "/missing.h5"), planar::PlanarDatasetError);
  fs::remove_all(dir);
}

// One generation for the tests below (the tiny config takes a few seconds).
class TinyDataset : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = freshDir("tiny");
    summary_ = generate(dir_, 1);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string dir_;
  static planar::PlanarRunSummary summary_;
};
std::string TinyDataset::dir_;
planar::PlanarRunSummary TinyDataset::summary_;

TEST_F(TinyDataset, ReaderSeesEveryObjectAndScene) {
  EXPECT_EQ(summary_.failed, 0u) << (summary_.errors.empty() ? "" : summary_.errors.front());
  EXPECT_EQ(summary_.generated, 2u);
  EXPECT_EQ(summary_.images, 4u);
  const planar::PlanarDatasetReader reader(dir_);
  ASSERT_EQ(reader.objects().size(), 2u);
  EXPECT_EQ(reader.manifest().image_width, 320);
  std::size_t successes = 0;
  for (const auto& o : reader.objects()) {
    std::size_t labels = 0;
    EXPECT_EQ(o.num_scenes, 2);
    EXPECT_TRUE(fs::exists(reader.meshPath(o.name)));
    for (int k = 0; k < o.num_scenes; ++k) {
      const planar::PlanarScene s = reader.loadScene(o.name, k);
      EXPECT_EQ(s.depth.type(), CV_32FC1);
      EXPECT_EQ(s.depth.rows, 320);
      EXPECT_EQ(s.mask.type(), CV_8UC1);
      EXPECT_GT(cv::countNonZero(s.mask), 100);
      EXPECT_EQ(s.view.intrinsics.width, 320);
      // The object is centred in the image.
      const cv::Moments m = cv::moments(s.mask, true);
      EXPECT_NEAR(m.m10 / m.m00, 160, 40);
      EXPECT_NEAR(m.m01 / m.m00, 160, 40);
      successes += s.successes.size();
      labels += s.successes.size() + s.failures.size();
    }
    EXPECT_EQ(labels, static_cast<std::size_t>(o.num_trials));
  }
  EXPECT_GT(successes, 0u);
  EXPECT_THROW(reader.loadScene("nothing", 0), planar::PlanarDatasetError);
  EXPECT_THROW(reader.loadScene(reader.objects()[0].name, 2), planar::PlanarDatasetError);
}

TEST_F(TinyDataset, SameSeedSameLabelsWhateverTheJobs) {
  const std::string other = freshDir("tiny2");
  const planar::PlanarRunSummary s = generate(other, 2);
  EXPECT_EQ(s.generated, 2u);
  const planar::PlanarDatasetReader a(dir_), b(other);
  for (const auto& o : a.objects()) {
    expectSameLabels(planar::readPlanarObject(dir_ + "/" + o.file),
                     planar::readPlanarObject(other + "/" + o.file));
  }
  fs::remove_all(other);
}

TEST_F(TinyDataset, ResumeKeepsFinishedObjectsAndRedoesBrokenOnes) {
  const std::string other = freshDir("resume");
  // A run killed after its first object: the first is complete, the second left a partial
  // file and a truncated one (as a kill during writing would).
  EXPECT_EQ(generate(other, 1, 1).generated, 1u);
  const planar::PlanarDatasetReader a(dir_);
  const std::string second = other + "/" + a.objects()[1].file;
  { std::ofstream(second + ".partial") << "half"; }
  { std::ofstream(second) << "not hdf5"; }
  const planar::PlanarRunSummary s = generate(other, 1);
  EXPECT_EQ(s.skipped, 1u);
  EXPECT_EQ(s.generated, 1u);
  const planar::PlanarDatasetReader b(other);
  ASSERT_EQ(b.objects().size(), 2u);
  for (const auto& o : a.objects()) {
    expectSameLabels(planar::readPlanarObject(dir_ + "/" + o.file),
                     planar::readPlanarObject(other + "/" + o.file));
  }
  fs::remove_all(other);
}

TEST_F(TinyDataset, StoredLabelsAreReproducedByTheTrial) {
  const planar::PlanarDatasetReader reader(dir_);
  const planar::PlanarDatasetConfig config = tinyConfig();
  const auto gripper = graspldm_ros::core::GripperModel::load("panda", kPackage + "/urdf");
  planar::PlanarTrialRunner runner(gripper, planar::PlanarTrialRunner::loadProtocol(kPackage),
                                   config.labels.trial);
  int checked = 0;
  for (const auto& o : reader.objects()) {
    for (int k = 0; k < o.num_scenes; ++k) {
      const planar::PlanarScene s = reader.loadScene(o.name, k);
      runner.setScene(graspldm_ros::core::Mesh::load(s.mesh_path), s.world_from_object, s.density,
                      s.friction, s.view.table_z);
      for (std::size_t i = 0; i < std::min<std::size_t>(2, s.successes.size()); ++i, ++checked) {
        EXPECT_EQ(runner.run(s.successes[i], s.depth, s.view).outcome,
                  planar::PlanarOutcome::kSuccess);
      }
      for (std::size_t i = 0; i < std::min<std::size_t>(2, s.failures.size()); ++i, ++checked) {
        const planar::PlanarTrialResult r = runner.run(s.failures[i].grasp, s.depth, s.view);
        EXPECT_EQ(r.outcome, s.failures[i].outcome) << r.reason;
      }
    }
  }
  EXPECT_GE(checked, 6);
}

TEST_F(TinyDataset, ShardsTogetherHoldTheOneRunsObjects) {
  // generate_planar_dataset --shard K/N: each object in exactly one shard (by name), with the
  // labels one run gives it, and shard.json listing the run's objects in order.
  planar::PlanarDatasetGenerator whole(tinyConfig(), freshDir("unused"), kPackage);
  std::vector<std::string> names;
  for (const auto& job : whole.jobs()) names.push_back(job.name);
  ASSERT_EQ(names.size(), 2u);
  std::map<std::string, int> owner;
  const int count = 3;
  for (int k = 0; k < count; ++k) {
    const std::string dir = freshDir("shard" + std::to_string(k));
    planar::PlanarDatasetGenerator generator(tinyConfig(), dir, kPackage);
    planar::PlanarRunOptions options;
    std::ostringstream log;
    options.log = &log;
    const graspldm_ros::core::Shard shard =
        graspldm_ros::core::Shard::parse(std::to_string(k) + "/" + std::to_string(count));
    const auto jobs =
        graspldm_ros::data::takeShard(generator.jobs(), options.limit, shard, dir, "test", log);
    const planar::PlanarRunSummary s = generator.run(jobs, options);
    EXPECT_EQ(s.failed, 0u);
    EXPECT_EQ(s.generated, jobs.size());
    const graspldm_ros::core::ShardRecord record = graspldm_ros::core::readShardRecord(dir);
    EXPECT_EQ(record.items, names);
    EXPECT_EQ(record.shard.index, k);
    const planar::PlanarDatasetReader reader(dir);
    ASSERT_EQ(reader.objects().size(), jobs.size());
    for (const auto& o : reader.objects()) {
      EXPECT_TRUE(shard.owns(o.name));
      EXPECT_EQ(owner.count(o.name), 0u) << o.name << " in two shards";
      owner[o.name] = k;
      expectSameLabels(planar::readPlanarObject(dir_ + "/" + o.file),
                       planar::readPlanarObject(dir + "/" + o.file));
    }
    fs::remove_all(dir);
  }
  EXPECT_EQ(owner.size(), names.size());
  fs::remove_all(freshDir("unused"));
}

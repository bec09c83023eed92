// Training of a planar network on the tiny planar dataset (config/tools/planar_tiny.yaml,
// generated into a temporary folder): the loss falls, the model folder loads through
// makePlanarPredictor, and a run interrupted after an epoch and resumed gives exactly the
// epochs of an uninterrupted one.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "graspldm_ros/planar/planar_dataset.h"
#include "graspldm_ros/planar/planar_dataset_generator.h"
#include "graspldm_ros/planar/planar_network.h"
#include "graspldm_ros/planar/planar_predictor.h"
#include "graspldm_ros/planar/planar_training.h"
#include "../support/temp_dir.h"
#include "../support/tiny_planar_dataset.h"

namespace {

namespace fs = std::filesystem;
using namespace graspldm_ros::planar;
using graspldm_ros::test_support::TempDir;

class PlanarTraining : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("planar_train");
    graspldm_ros::test_support::generateTinyPlanarDataset(data());
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string data() { return (dir_->path() / "data").string(); }
  static std::string out(const std::string& name) { return (dir_->path() / name).string(); }

  static PlanarModelConfig tinyConfig() {
    PlanarModelConfig c;
    c.network.architecture = PlanarArchitecture::kGgcnn2;
    c.network.bins = 3;
    c.network.width = 8;
    c.network.input_size = 64;
    c.maps.bins = 3;
    c.maps.map = QualityMap::kStrong;
    c.training.epochs = 4;
    c.training.batch_size = 2;
    c.training.lr = 3e-3;
    c.training.val_split = "train";  // the tiny config puts every object there
    c.training.patience = 10;
    c.training.seed = 5;
    return c;
  }

  static std::string readFile(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

  static TempDir* dir_;
};

TempDir* PlanarTraining::dir_ = nullptr;

TEST_F(PlanarTraining, LossFallsAndTheModelFolderPredicts) {
  PlanarModelConfig c = tinyConfig();
  c.training.epochs = 8;
  std::ostringstream log;
  PlanarTrainOptions options;
  options.log = &log;
  options.progress = false;
  const PlanarTrainSummary s = trainPlanar(c, data(), out("full"), options);
  ASSERT_EQ(s.epochs.size(), 8u) << log.str();
  EXPECT_LT(s.epochs.back().loss, 0.8 * s.epochs.front().loss) << log.str();
  EXPECT_GT(s.train_images, 0);
  EXPECT_GE(s.best_epoch, 1);
  for (const char* f : {"config.yaml", "weights.pt", "training.csv", "plots/loss.png",
                        "plots/validation.png", "checkpoint/checkpoint.pt"})
    EXPECT_TRUE(fs::exists(fs::path(out("full")) / f)) << f;
  // One header and one row per epoch.
  const std::string csv = readFile(out("full") + "/training.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 9);
  EXPECT_EQ(csv.rfind("epoch,images,seconds", 0), 0u);

  ASSERT_TRUE(isPlanarModelDir(out("full")));
  const auto predictor = makePlanarPredictor(out("full"));
  const PlanarDatasetReader reader(data());
  const PlanarScene scene = reader.loadScene(reader.objects().front().name, 0);
  const auto grasps = predictor->predict(scene);
  ASSERT_FALSE(grasps.empty());
  EXPECT_LE(static_cast<int>(grasps.size()), c.prediction.num_grasps);
  EXPECT_GE(grasps[0].x, -0.5);
  EXPECT_LT(grasps[0].x, scene.depth.cols);

  // The same folder again without --resume is refused.
  EXPECT_THROW(trainPlanar(c, data(), out("full"), options), PlanarNetworkError);
}

TEST_F(PlanarTraining, AnInterruptedRunResumesToTheSameEpochs) {
  const PlanarModelConfig c = tinyConfig();
  std::ostringstream log;
  PlanarTrainOptions options;
  options.log = &log;
  options.progress = false;
  options.plots = false;
  const PlanarTrainSummary whole = trainPlanar(c, data(), out("whole"), options);
  ASSERT_EQ(whole.epochs.size(), 4u) << log.str();

  options.stop_after_epochs = 2;
  const PlanarTrainSummary first = trainPlanar(c, data(), out("resumed"), options);
  EXPECT_TRUE(first.stopped);
  ASSERT_EQ(first.epochs.size(), 2u);
  // A resume may change the budget, not what decides the weights.
  PlanarModelConfig other = c;
  other.training.lr = 1e-2;
  options.resume = true;
  options.stop_after_epochs = -1;
  EXPECT_THROW(trainPlanar(other, data(), out("resumed"), options), PlanarNetworkError);
  const PlanarTrainSummary rest = trainPlanar(c, data(), out("resumed"), options);
  ASSERT_EQ(rest.epochs.size(), 4u) << log.str();
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(rest.epochs[i].epoch, whole.epochs[i].epoch);
    EXPECT_NEAR(rest.epochs[i].loss, whole.epochs[i].loss, 1e-6 * whole.epochs[i].loss) << i;
    EXPECT_NEAR(rest.epochs[i].val.mean_iou, whole.epochs[i].val.mean_iou, 1e-9) << i;
  }
  EXPECT_EQ(rest.best_epoch, whole.best_epoch);
  // The CSV of the resumed run has each epoch once.
  const std::string csv = readFile(out("resumed") + "/training.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  // Same weights: same prediction.
  const PlanarDatasetReader reader(data());
  const PlanarScene scene = reader.loadScene(reader.objects().front().name, 1);
  const auto a = NetworkPredictor::load(out("whole"))->predict(scene);
  const auto b = NetworkPredictor::load(out("resumed"))->predict(scene);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_NEAR(a[0].score, b[0].score, 1e-5);
  EXPECT_EQ(a[0].x, b[0].x);
  EXPECT_EQ(a[0].y, b[0].y);
}

}  // namespace

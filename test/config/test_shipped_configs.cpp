// Every YAML config shipped in config/tools/ and every model.yaml / critic.yaml in models/ loads
// with its own (strict) parser: a key a parser no longer knows, or a config without a parser, fails
// here rather than in a user's run.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "data/dataset_generator.h"
#include "graspldm_ros/data/object_library.h"
#include "graspldm_ros/clutter/declutter_runner.h"
#include "graspldm_ros/clutter/pick_planner.h"
#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/model/critic_trainer.h"
#include "graspldm_ros/model/grasp_critic.h"
#include "graspldm_ros/model/model_config.h"
#include "graspldm_ros/model/trainer.h"
#include "graspldm_ros/planar/planar_dataset_generator.h"
#include "graspldm_ros/planar/planar_network.h"
#include "graspldm_ros/sim/grasp_trial.h"
#include "graspldm_ros/sim/object_set.h"
#include "graspldm_ros/sim/pick_execution.h"

namespace {

namespace fs = std::filesystem;
namespace gs = graspldm_ros;

const std::string kRepo = GRASPLDM_REPO_DIR;

/// The parser of a shipped config file, by its name; nullptr for node parameter files (ROS
/// parameters, checked by the nodes), "" when the name is not known here.
std::function<void(const std::string&)> parserFor(const std::string& name) {
  const auto starts = [&](const char* prefix) { return name.rfind(prefix, 0) == 0; };
  if (name == "trial_protocol.yaml" || name == "trial_protocol_v1.yaml" ||
      name == "trial_protocol_v2.yaml" || name == "planar_trial_protocol.yaml")
    return [](const std::string& p) { gs::sim::TrialProtocol::fromYaml(p); };
  if (name == "planar_panda.yaml" || name == "planar_widowx.yaml" || name == "planar_tiny.yaml")
    return [](const std::string& p) { gs::planar::PlanarDatasetConfig::fromYamlFile(p, kRepo); };
  if (name == "planar_ggcnn2.yaml" || name == "planar_ggcnn2_widowx.yaml" ||
      name == "planar_grconvnet.yaml" || name == "planar_unet.yaml")
    return [](const std::string& p) { gs::planar::PlanarModelConfig::fromYaml(p); };
  if (name == "pick_execution.yaml")
    return [](const std::string& p) { gs::sim::PickExecutionParams::fromYaml(p); };
  if (name == "declutter.yaml")
    return [](const std::string& p) { gs::clutter::DeclutterConfig::fromYaml(p); };
  if (name == "pick_planner.yaml")
    return [](const std::string& p) { gs::clutter::PickPlannerParams::fromYaml(p); };
  if (starts("train_")) return [](const std::string& p) { gs::model::readTrainConfig(p); };
  if (starts("critic_")) return [](const std::string& p) { gs::model::readCriticTrainConfig(p); };
  if (starts("objects_"))
    return [](const std::string& p) { gs::data::ObjectLibraryConfig::fromYamlFile(p); };
  if (starts("dataset_"))
    return [](const std::string& p) { gs::data::DatasetConfig::fromYamlFile(p, kRepo); };
  if (name == "model.yaml") return [](const std::string& p) { gs::model::readModelConfig(p); };
  if (name == "critic.yaml") return [](const std::string& p) { gs::model::readCriticConfig(p); };
  return {};
}

/// ROS parameter files of the nodes in config/nodes/ (rosparam, not these parsers).
const std::set<std::string> kNodeParameterFiles = {"generator.yaml", "perception.yaml",
                                                   "pick_executor.yaml", "sim_world.yaml",
                                                   "planar_grasp_node.yaml"};

std::vector<fs::path> yamlFiles(const fs::path& dir, bool recursive) {
  std::vector<fs::path> out;
  const auto add = [&](const fs::directory_entry& e) {
    if (e.is_regular_file() && e.path().extension() == ".yaml") out.push_back(e.path());
  };
  if (recursive) {
    for (const auto& e : fs::recursive_directory_iterator(dir)) add(e);
  } else {
    for (const auto& e : fs::directory_iterator(dir)) add(e);
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(ShippedConfigs, EveryConfigAndModelFileLoadsWithItsParser) {
  std::map<std::string, int> loaded;
  // Configs live in the subfolder of their consumer; none is left at the top.
  for (const fs::path& file : yamlFiles(kRepo + "/config", false))
    ADD_FAILURE() << file << ": configs belong in config/nodes/ or config/tools/";
  for (const fs::path& file : yamlFiles(kRepo + "/config/nodes", false)) {
    const std::string name = file.filename().string();
    if (kNodeParameterFiles.count(name))
      ++loaded["nodes"];
    else
      ADD_FAILURE() << file << ": not a node parameter file (tool configs go in config/tools/)";
  }
  for (const fs::path& file : yamlFiles(kRepo + "/config/tools", false)) {
    const std::string name = file.filename().string();
    const auto parse = parserFor(name);
    if (!parse) {
      ADD_FAILURE() << file << ": no parser known for this config (add it to parserFor)";
      continue;
    }
    try {
      parse(file.string());
    } catch (const std::exception& e) {
      ADD_FAILURE() << file << " does not load: " << e.what();
    }
    ++loaded[name.substr(0, name.find_first_of("_."))];
  }
  // Object sets name shared meshes relative to the data root (declutter --object-root).
  for (const fs::path& file : yamlFiles(kRepo + "/config/tools/object_sets", false)) {
    try {
      gs::sim::loadObjectSetFile(file.string(), std::string(GRASPLDM_SHARED_DIR) + "/data");
    } catch (const std::exception& e) {
      ADD_FAILURE() << file << " does not load: " << e.what();
    }
    ++loaded["object_sets"];
  }
  for (const fs::path& file : yamlFiles(kRepo + "/models", true)) {
    const std::string name = file.filename().string();
    // A planar network's folder (models/planar/NAME, train_planar) holds its config.yaml.
    if (file.parent_path().parent_path().filename() == "planar" && name == "config.yaml") {
      try {
        gs::planar::PlanarModelConfig::fromYaml(file.string());
      } catch (const std::exception& e) {
        ADD_FAILURE() << file << " does not load: " << e.what();
      }
      ++loaded["planar_model"];
      continue;
    }
    const auto parse = parserFor(name);
    if (name != "model.yaml" && name != "critic.yaml") {
      ADD_FAILURE()
          << file
          << ": a model folder holds model.yaml and critic.yaml (a planar one config.yaml) only";
      continue;
    }
    try {
      parse(file.string());
    } catch (const std::exception& e) {
      ADD_FAILURE() << file << " does not load: " << e.what();
    }
    ++loaded[name];
  }
  // What is shipped today; fewer means the listing above found less than it should.
  EXPECT_EQ(loaded["nodes"], 5);
  EXPECT_EQ(loaded["trial"], 3);  // trial_protocol.yaml, trial_protocol_v1.yaml, _v2.yaml
  EXPECT_EQ(loaded["pick"], 2);   // pick_execution.yaml, pick_planner.yaml
  EXPECT_EQ(loaded["declutter"], 1);
  EXPECT_EQ(loaded["planar_model"],
            3);  // models/planar/ggcnn2_panda, grconvnet_panda, ggcnn2_widowx
  EXPECT_EQ(loaded["train"], 2);
  EXPECT_EQ(loaded["critic"], 2);
  EXPECT_EQ(loaded["objects"], 2);
  EXPECT_EQ(loaded["object_sets"],
            4);  // acronym_mug_mixed, ycb_dev, ycb_dev_mixed, widowx_primitives
  EXPECT_GE(loaded["dataset"], 5);
  EXPECT_EQ(loaded["model.yaml"], 2);
  EXPECT_EQ(loaded["critic.yaml"], 2);
  EXPECT_EQ(loaded["planar"], 8);  // 3 datasets, the trial protocol, 4 network configs
}

// The WidowX's widths all follow from its URDF (the pads' opening, 9 mm inside the finger
// joints): the model learns exactly that range, and the dataset's objects have a graspable width
// inside it with room to squeeze and to approach.
TEST(ShippedConfigs, WidowxWidthsFollowItsPadOpening) {
  const auto widowx = gs::core::GripperModel::load("widowx", kRepo + "/urdf");
  const auto train = gs::model::readTrainConfig(kRepo + "/config/tools/train_widowx.yaml");
  EXPECT_NEAR(train.model.min_width, widowx.minOpening(), 1e-9);
  EXPECT_NEAR(train.model.max_width, widowx.maxOpening(), 1e-9);
  const auto check = [&](const gs::data::ObjectLibraryConfig& objects, const std::string& file) {
    EXPECT_EQ(objects.gripper, "widowx") << file;
    EXPECT_GE(objects.min_graspable_width, widowx.minOpening() + 0.002) << file;
    EXPECT_LE(objects.max_graspable_width, widowx.maxOpening() - 0.005) << file;
    EXPECT_GE(objects.max_graspable_width, widowx.maxOpening() - 0.015) << file;
  };
  for (const char* name : {"dataset_widowx.yaml", "dataset_widowx_400.yaml"}) {
    const std::string file = kRepo + "/config/tools/" + name;
    const auto config = gs::data::DatasetConfig::fromYamlFile(file, kRepo);
    EXPECT_EQ(config.gripper, "widowx") << file;
    check(config.objects, file);
  }
  const std::string objects = kRepo + "/config/tools/objects_widowx.yaml";
  check(gs::data::ObjectLibraryConfig::fromYamlFile(objects), objects);
  const std::string planar = kRepo + "/config/tools/planar_widowx.yaml";
  const auto planar_config = gs::planar::PlanarDatasetConfig::fromYamlFile(planar, kRepo);
  EXPECT_EQ(planar_config.gripper, "widowx");
  check(planar_config.objects, planar);
  EXPECT_NEAR(planar_config.labels.min_opening, widowx.minOpening(), 1e-9);
}

}  // namespace

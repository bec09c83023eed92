// The `meshes` source of a dataset config (objects.meshes): mesh files in the object-set schema
// labelled beside the procedural library, split by name like it, with their own density and
// friction, bad entries named; and the four YCB dev meshes plus two library objects generated
// and read back by the trainer's loader.
#include "data/dataset_generator.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "graspldm_ros/model/grasp_ldm.h"
#include "graspldm_ros/model/training_data.h"
#include "../support/temp_dir.h"

namespace graspldm_ros::data {
namespace {

namespace fs = std::filesystem;
using test_support::TempDir;

const std::string kPackage = GRASPLDM_PACKAGE_DIR;

/// A dataset config: the tiny config's sections with `objects` replaced by `objects_yaml`.
std::string configText(const std::string& objects_yaml) {
  return "objects:\n" + objects_yaml +
         "gripper: panda\n"
         "sampling: {grasps_per_object: 32, negative_fraction: 0.1, friction: 0.5, seed: 7}\n"
         "labelling: {physics: true, protocol: config/tools/trial_protocol.yaml, "
         "with_table: true}\n"
         "views: {count: 2, radius: [0.45, 0.75], polar_deg: [25, 70], "
         "noise: {model: dex, fraction: 0.5}}\n";
}

/// Writes the library object `family`/`seed` as an OBJ file (a user's mesh of known shape).
void writeLibraryMesh(const std::string& family, std::uint64_t seed, const std::string& path) {
  ObjectDescriptor d;
  d.family = family;
  d.seed = seed;
  d.name = objectName(family, seed);
  buildObjectMesh(d, ObjectLibraryConfig()).save(path);
}

std::string errorOf(const std::string& config_path, const std::string& object_root = "") {
  try {
    DatasetConfig::fromYamlFile(config_path, kPackage, object_root);
  } catch (const DatasetError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(DatasetMeshes, EntriesBecomeJobsSplitByNameAfterTheLibrary) {
  TempDir dir;
  fs::create_directories(dir.path() / "more");
  writeLibraryMesh("box", 3, dir.file("crate.obj"));
  writeLibraryMesh("cylinder", 4, (dir.path() / "more" / "tin.obj").string());
  writeLibraryMesh("sphere", 5, (dir.path() / "more" / "ball.obj").string());
  std::ofstream(dir.file("d.yaml")) << configText(
      "  val_fraction: 0.3\n  test_fraction: 0.3\n  counts: {box: 2}\n"
      "  meshes:\n    list:\n"
      "      - {path: crate.obj, name: my_crate, density: 400, friction: 0.6}\n"
      "      - {folder: more, scale: 1.0}\n");
  const DatasetConfig config = DatasetConfig::fromYamlFile(dir.file("d.yaml"), kPackage);
  ASSERT_EQ(config.meshes.objects.size(), 3u);
  TempDir out;
  const DatasetGenerator generator(config, out.file("ds"), kPackage);
  const std::vector<ObjectJob> jobs = generator.datasetJobs();
  ASSERT_EQ(jobs.size(), 5u);
  EXPECT_EQ(jobs[0].name, "box_00000");
  EXPECT_EQ(jobs[1].name, "box_00001");
  // The set's order: the entry, then the folder's files sorted by name.
  const std::vector<std::string> names = {"my_crate", "ball", "tin"};
  for (std::size_t k = 0; k < names.size(); ++k) {
    const ObjectJob& job = jobs[2 + k];
    SCOPED_TRACE(names[k]);
    EXPECT_EQ(job.name, names[k]);
    EXPECT_EQ(job.family, "mesh");
    EXPECT_EQ(job.split, splitOf(names[k], 0.3, 0.3));
    EXPECT_FALSE(job.given.has_value());
  }
  // Density and friction: the entry's own, otherwise what library objects are labelled with.
  const evaluator::EvaluatorConfig labels;
  EXPECT_DOUBLE_EQ(*jobs[2].density, 400.0);
  EXPECT_DOUBLE_EQ(*jobs[2].friction, 0.6);
  EXPECT_DOUBLE_EQ(*jobs[3].density, labels.density);
  EXPECT_DOUBLE_EQ(*jobs[3].friction, labels.friction);
  EXPECT_DOUBLE_EQ(generator.makeEvaluator(jobs[2].density, jobs[2].friction).config().density,
                   400.0);
  // The mesh is the file's.
  const core::Mesh crate = jobs[2].build_mesh();
  EXPECT_NEAR(crate.volume(), core::Mesh::load(dir.file("crate.obj")).volume(), 1e-12);
  // The split only depends on the name: the same names split the same in another config.
  EXPECT_EQ(splitOf("my_crate", 0.3, 0.3), jobs[2].split);
}

TEST(DatasetMeshes, SetFileAndRootOverride) {
  TempDir dir;
  fs::create_directories(dir.path() / "data" / "kitchen");
  writeLibraryMesh("mug", 2, (dir.path() / "data" / "kitchen" / "cup.obj").string());
  std::ofstream(dir.file("set.yaml")) << "objects:\n  - folder: kitchen\n";
  // root: relative paths of the set resolve against it, not against the set file's folder.
  std::ofstream(dir.file("d.yaml"))
      << configText("  counts: {}\n  meshes: {set: " + dir.file("set.yaml") + ", root: data}\n");
  const DatasetConfig config = DatasetConfig::fromYamlFile(dir.file("d.yaml"), kPackage);
  ASSERT_EQ(config.meshes.objects.size(), 1u);
  EXPECT_EQ(config.meshes.objects[0].type, "cup");
  EXPECT_EQ(config.meshes.set_file, dir.file("set.yaml"));
  // --object-root replaces root: (here with one that lacks the folder).
  const std::string e = errorOf(dir.file("d.yaml"), dir.path().string());
  EXPECT_NE(e.find("kitchen"), std::string::npos) << e;
  EXPECT_NE(e.find("not a folder"), std::string::npos) << e;
}

TEST(DatasetMeshes, BadEntriesAreNamed) {
  TempDir dir;
  writeLibraryMesh("box", 1, dir.file("b.obj"));
  auto error = [&](const std::string& objects_yaml) {
    std::ofstream(dir.file("bad.yaml")) << configText(objects_yaml);
    return errorOf(dir.file("bad.yaml"));
  };
  auto expectHas = [](const std::string& message, const std::string& part) {
    EXPECT_NE(message.find(part), std::string::npos) << message;
  };
  expectHas(error("  meshes: {sett: x.yaml}\n"), "unknown key 'objects.meshes.sett'");
  expectHas(error("  meshes: {set: x.yaml, list: [b.obj]}\n"), "exactly one of 'set'");
  expectHas(error("  meshes: {root: .}\n"), "exactly one of 'set'");
  expectHas(error("  meshes: [b.obj]\n"), "'objects.meshes' must be a map");
  expectHas(error("  meshes: {list: [{path: b.obj, sclae: 2}]}\n"), "sclae");
  expectHas(error("  meshes: {list: [missing.obj]}\n"), "missing.obj");
  expectHas(error("  meshes: {set: /nonexistent/set.yaml}\n"), "/nonexistent/set.yaml");
  // Names are file names and unique, the library's included.
  expectHas(error("  counts: {box: 1}\n  meshes: {list: [{path: b.obj, name: box_00000}]}\n"),
            "'box_00000' is used twice");
  expectHas(error("  meshes: {list: [b.obj, b.obj]}\n"), "'b' is used twice");
  expectHas(error("  meshes: {list: [{path: b.obj, name: a/b}]}\n"), "not a plain file name");
  // Without meshes the config is the library alone.
  std::ofstream(dir.file("plain.yaml")) << configText("  counts: {box: 1}\n");
  EXPECT_TRUE(DatasetConfig::fromYamlFile(dir.file("plain.yaml"), kPackage).meshes.objects.empty());
}

// The four YCB dev meshes (shared data; skipped without it) and two library objects, tiny
// counts, generated end to end and read back by the trainer's loader. The trial uses one convex
// hull per object here: the shipped protocol's HACD takes ~50 s per 16k-triangle scan (cached
// in DIR/cache for a real run), the rest of the pipeline is the same.
TEST(DatasetMeshes, YcbDevMeshesAndLibraryObjectsReadBackForTraining) {
  const std::string data = std::string(GRASPLDM_SHARED_DIR) + "/data";
  if (!fs::exists(data + "/ycb_dev/YcbBanana.obj")) {
    GTEST_SKIP() << "no YCB dev meshes under " << data;
  }
  TempDir dir;
  {
    std::ifstream in(kPackage + "/config/tools/trial_protocol.yaml");
    std::ostringstream text;
    text << in.rdbuf();
    std::string protocol = text.str();
    const std::size_t at = protocol.find("method: auto");
    ASSERT_NE(at, std::string::npos);
    protocol.replace(at, 12, "method: convex_hull");
    std::ofstream(dir.file("protocol.yaml")) << protocol;
  }
  std::string text = configText(
      "  val_fraction: 0.25\n  test_fraction: 0.0\n  counts: {box: 1, cylinder: 1}\n"
      "  meshes: {set: config/tools/object_sets/ycb_dev.yaml, root: " +
      data + "}\n");
  text.replace(text.find("config/tools/trial_protocol.yaml"), 32, dir.file("protocol.yaml"));
  std::ofstream(dir.file("d.yaml")) << text;
  const DatasetConfig config = DatasetConfig::fromYamlFile(dir.file("d.yaml"), kPackage);
  DatasetGenerator generator(config, dir.file("ds"), kPackage);
  std::ostringstream log;
  RunOptions options;
  options.log = &log;
  options.write_stats = false;
  const RunSummary summary = generator.run(generator.datasetJobs(), options);
  ASSERT_EQ(summary.failed, 0u) << (summary.errors.empty() ? "" : summary.errors.front());
  EXPECT_EQ(summary.generated, 6u);

  const DatasetManifest manifest = DatasetManifest::read(dir.file("ds"));
  ASSERT_EQ(manifest.objects.size(), 6u);
  const std::vector<std::string> names = {"box_00000",        "cylinder_00000", "YcbBanana",
                                          "YcbMustardBottle", "YcbScissors",    "YcbTomatoSoupCan"};
  std::set<std::string> expected_training;
  std::map<std::string, int> grasps_of;
  for (std::size_t k = 0; k < names.size(); ++k) {
    const ManifestEntry& e = manifest.objects[k];
    SCOPED_TRACE(names[k]);
    EXPECT_EQ(e.name, names[k]);
    EXPECT_EQ(e.family, k < 2 ? (k == 0 ? "box" : "cylinder") : "mesh");
    EXPECT_EQ(e.split, splitOf(e.name, 0.25, 0.0));
    // The flat scissors (2 cm) come up short: most pairs put the pads into the table.
    EXPECT_GT(e.num_grasps, 0);
    EXPECT_LE(e.num_grasps, 32);
    if (k < 2) {
      EXPECT_EQ(e.num_grasps, 32);
    }
    EXPECT_EQ(e.num_views, 2);
    EXPECT_TRUE(fs::exists(fs::path(dir.file("ds")) / e.mesh_file));
    if (e.num_successes > 0) expected_training.insert(e.name);
    grasps_of[e.name] = e.num_grasps;
  }
  // The stored mesh rests on the table in metres (the banana's 19.6 cm length, shared data's
  // ATTRIBUTION.md).
  const core::Mesh banana = core::Mesh::load(dir.file("ds") + "/meshes/YcbBanana.obj");
  EXPECT_NEAR(banana.boundingBox().min().z(), 0.0, 1e-6);
  EXPECT_NEAR(banana.boundingBox().sizes().maxCoeff(), 0.196, 0.005);

  int skipped = 0;
  const model::TrainingSet set = model::loadTrainingSet(dir.file("ds"), &skipped);
  const auto& quality_names = model::qualityNames();
  const auto label = static_cast<std::size_t>(
      std::find(quality_names.begin(), quality_names.end(), "object_in_gripper") -
      quality_names.begin());
  ASSERT_LT(label, quality_names.size());
  std::set<std::string> loaded;
  for (const auto* split : {&set.train, &set.val}) {
    for (const model::TrainingObject& o : *split) {
      loaded.insert(o.name);
      EXPECT_EQ(static_cast<int>(o.grasps.size()), grasps_of[o.name]) << o.name;
      EXPECT_EQ(o.views.size(), 2u) << o.name;
      EXPECT_NO_THROW(o.validate()) << o.name;
      // The label the trainer learns is the trial's, as written.
      for (std::size_t i = 0; i < o.grasps.size(); ++i) {
        ASSERT_EQ(o.qualities[i][label], static_cast<float>(o.success[i])) << o.name << " " << i;
      }
    }
  }
  EXPECT_EQ(loaded, expected_training);
  EXPECT_EQ(skipped, static_cast<int>(names.size() - expected_training.size()));
  EXPECT_GE(expected_training.size(), 3u);  // the library objects and most meshes hold somewhere
}

}  // namespace
}  // namespace graspldm_ros::data

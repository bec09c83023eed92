// The per-object dataset pipeline behind `generate_dataset`, ROS-free:
//
//   mesh → meshes/<name>.obj → antipodal candidates (grasp_sampler.h) → labels from the
//   GraspEvaluator (FCL, analytic, Bullet trial; one thread per object) → K partial views of the
//   object resting on the table (DepthRenderer + noise → DepthToCloud → segmentObjects) →
//   grasps/<name>.h5 (grasp_dataset.h), written atomically.
//
// Objects are independent: a per-object seed from its name (seedFromName) drives sampling and
// views, so results do not depend on the order or the number of workers. A finished object is
// never redone: one whose .h5 reads back is skipped, so a killed run resumes where it stopped.
// manifest.json is rewritten (atomically) after every object and lists the finished ones in
// library order; after the run stats/ gets the per-object / per-family CSVs and histograms.
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/core/mesh.h"
#include "graspldm_ros/data/grasp_dataset.h"
#include "graspldm_ros/data/grasp_sampler.h"
#include "graspldm_ros/data/object_library.h"
#include "graspldm_ros/evaluator/grasp_evaluator.h"
#include "graspldm_ros/sim/pinhole_camera.h"
#include "graspldm_ros/sim/scene_builder.h"

namespace graspldm_ros::data {

/// Thrown for a bad dataset config (the message names the file and key) or a failed object.
class DatasetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ViewConfig {
  int count = 8;             ///< views per object
  double radius_min = 0.45;  ///< camera distance from the object's centre, m
  double radius_max = 0.75;
  double polar_min_deg = 25.0;  ///< from world +z (0 = straight down)
  double polar_max_deg = 70.0;
  double workspace_size = 0.30;  ///< the object is placed inside [0, s]² on the table (VGN / GIGA)
  sim::CameraIntrinsics intrinsics;  ///< 640 × 480, f = 540 (docs/simulation.md)
  std::string noise_model = "dex";   ///< sim/depth_noise.h name; "none" = perfect depth
  double noise_fraction = 0.5;       ///< share of views that get the noise
  /// A view whose segmented object has fewer points than this is redrawn (new camera),
  /// up to max_tries; after that the last one is kept (possibly empty).
  int min_points = 100;
  int max_tries = 4;
  /// Undo the depth gain ("dex" noise) from the table plane as the pick pipeline's perception
  /// does (SegmentationParams::correct_depth_scale, camera known): views then look like what
  /// the generator gets in sim_pick / declutter. Off keeps the gain in the stored clouds.
  bool correct_depth_scale = false;
  void validate() const;
};

struct LabellingConfig {
  bool physics = true;        ///< run the Bullet trial (false: collision + analytic only)
  std::string protocol_file;  ///< trial protocol YAML ("" = built-in defaults)
  bool with_table = true;     ///< the table in FCL and Bullet (object in its resting pose)
};

/// `objects.meshes`: mesh files labelled beside the procedural library, listed in the object-set
/// schema of sim/object_set.h ({path, scale, name, density, friction} or {folder, ...}), either
/// `{set: FILE}` (an object-set file) or `{list: [...]}` (the entries inline), with an optional
/// `root:` for their relative paths. Their family is "mesh"; their split is splitOf(name) with
/// the library's fractions, so a user's meshes split the same way on every run.
struct MeshSourceConfig {
  std::string set_file;  ///< the object-set file, resolved ("" for an inline list)
  std::string root;      ///< base of relative mesh paths ("" = the set file's / config's folder)
  /// Loaded at config time (a bad entry or an unreadable mesh fails early): names, meshes in
  /// metres, density and friction (entries without them get the evaluator's, as the library).
  std::vector<sim::ObjectSpec> objects;
};

struct DatasetConfig {
  ObjectLibraryConfig objects;
  MeshSourceConfig meshes;        ///< objects.meshes (empty: the procedural library only)
  std::string gripper = "panda";  ///< name (panda, widowx) or URDF path
  std::uint64_t seed = 0;         ///< base of every per-object seed
  SamplerConfig sampling;
  LabellingConfig labelling;
  ViewConfig views;
  std::string yaml_text;  ///< the file, verbatim (goes into the manifest)

  /// Reads a dataset config (sections objects, gripper, sampling, labelling, views; see
  /// config/tools/dataset_panda.yaml). Relative paths (gripper URDF, protocol, the meshes' set
  /// file and root) are resolved against `package_dir`, then the config's folder. A non-empty
  /// `object_root` replaces objects.meshes.root (generate_dataset --object-root). Throws
  /// DatasetError naming the file and the offending key, a mesh that does not load, or a mesh
  /// name that is not a plain file name or is used twice (library objects included).
  static DatasetConfig fromYamlFile(const std::string& path, const std::string& package_dir,
                                    const std::string& object_root = "");
};

/// Wall time per stage of one object, s.
struct StageTimes {
  double mesh = 0.0, sampling = 0.0, labelling = 0.0, views = 0.0, writing = 0.0;
};

/// What one object produced (or, when skipped, what its file holds).
struct ObjectResult {
  ManifestEntry entry;
  bool skipped = false;  ///< the file was already complete
  std::size_t physics_trials = 0;
  SamplerStats sampler;
  StageTimes times;
};

/// One object to process: a library object, or a re-labelled ACRONYM file.
struct ObjectJob {
  std::string name, family, split;
  std::uint64_t library_seed = 0;
  std::function<core::Mesh()> build_mesh;  ///< metres, any frame (rest pose derived)
  /// ACRONYM mode: the grasps to re-label (kept with their flex qualities), in the mesh frame;
  /// the table is left out of the labels (ACRONYM's grasps are free-floating) but not the views.
  std::optional<AcronymGrasps> given;
  /// A mesh-source object's own density (kg/m³) and friction for the labels; unset: the
  /// evaluator's defaults, as for library objects.
  std::optional<double> density, friction;
};

struct RunOptions {
  int jobs = 1;    ///< objects processed in parallel
  int limit = -1;  ///< process at most the first N objects (< 0: all)
  bool write_stats = true;
  std::ostream* log = nullptr;  ///< progress and summary (nullptr: std::cerr)
};

struct RunSummary {
  std::size_t objects = 0, generated = 0, skipped = 0, failed = 0;
  std::size_t grasps = 0, successes = 0;
  double seconds = 0.0;
  std::vector<std::string> errors;  ///< "name: message" of failed objects
};

/// Writes <dataset_dir>/stats/objects.csv, families.csv and *.png from the finished files its
/// manifest lists (a single run's folder or merged shards).
void writeDatasetStats(const std::string& dataset_dir);

class DatasetGenerator {
 public:
  /// Loads the gripper and the trial protocol; creates out_dir. Throws DatasetError.
  DatasetGenerator(DatasetConfig config, std::string out_dir, std::string package_dir);

  /// The library's objects, in order (first `limit` if ≥ 0).
  std::vector<ObjectJob> libraryJobs(int limit = -1) const;
  /// The objects of objects.meshes, in their set's order (family "mesh").
  std::vector<ObjectJob> meshJobs() const;
  /// What generate_dataset labels from a config: the library's objects, then the meshes.
  std::vector<ObjectJob> datasetJobs() const;
  /// ACRONYM files to re-label (family "acronym"; split from the name and the config's
  /// fractions). max_grasps ≥ 0 keeps only the first N grasps of each file.
  std::vector<ObjectJob> acronymJobs(const std::vector<std::string>& files,
                                     const std::string& mesh_root, int max_grasps = -1) const;

  /// Processes the jobs (skipping finished ones), rewriting the manifest after each and, with
  /// write_stats, the stats at the end. Failed objects are reported, not thrown.
  RunSummary run(const std::vector<ObjectJob>& jobs, const RunOptions& options = {});

  /// One object end to end (writes its mesh and .h5). Throws on failure.
  ObjectResult processObject(const ObjectJob& job) const;
  /// The object's file if it is complete (reads back), else nullopt.
  std::optional<ObjectResult> finishedObject(const ObjectJob& job) const;

  // ---- stages (also used by the benchmark) ----
  std::vector<GraspCandidate> sample(const core::Mesh& mesh, const quality::ContactFinder& finder,
                                     std::uint64_t seed, SamplerStats* stats = nullptr) const;
  /// Labels grasps (mesh frame) into the bullet / analytic quality groups of `out`.
  std::size_t label(evaluator::GraspEvaluator& evaluator, const evaluator::ObjectModel& model,
                    const std::vector<core::Grasp>& grasps, bool with_table,
                    AcronymGrasps& out) const;
  std::vector<PartialView> renderViews(const core::Mesh& mesh, std::uint64_t seed) const;
  /// A fresh single-threaded evaluator with this config's gripper and protocol (and the
  /// object's density and friction when given).
  evaluator::GraspEvaluator makeEvaluator(std::optional<double> density = std::nullopt,
                                          std::optional<double> friction = std::nullopt) const;

  /// Writes stats/objects.csv, stats/families.csv and stats/*.png from the finished files of
  /// the manifest.
  void writeStats() const;

  const DatasetConfig& config() const { return config_; }
  const core::GripperModel& gripper() const { return gripper_; }
  const std::string& outDir() const { return out_dir_; }
  std::string graspFile(const std::string& name) const;  ///< absolute path
  std::string meshFile(const std::string& name) const;

 private:
  DatasetConfig config_;
  std::string out_dir_, package_dir_;
  core::GripperModel gripper_;
  sim::TrialProtocol protocol_;
  GraspSampler sampler_;
};

/// The transform that puts a mesh in its resting pose: bounding-box bottom centre to the
/// origin (identity for library objects, whose frame already is that).
Eigen::Isometry3d restingPose(const core::Mesh& mesh);

}  // namespace graspldm_ros::data

// The pipeline behind `generate_planar_dataset`, ROS-free (docs/planar.md, "Dataset"):
//
//   object (procedural library or mesh file) → meshes/<name>.obj → K scenes: a resting pose
//   (sim/resting_poses.h) at a random place and yaw on the table → one top-down depth image
//   (sim::DepthRenderer, camera straight above the workspace centre) cropped around the object
//   and resized to image_size² (+ dex noise on a fraction) and the object's mask → candidate
//   rectangles over the mask (centres on a grid, angles over 180°, the opening from the
//   object's chord through the centre plus a clearance), pre-filtered on the image (the chord
//   fits the opening, its ends meet the silhouette square to the closing axis, both jaws land
//   beside the object) and ranked → tried in rank order by
//   PlanarTrialRunner (FCL approach check, then Bullet) until max_trials Bullet trials (FCL
//   rejections are kept as "collision" labels, up to max_collision_labels) →
//   scenes/<name>.h5, written atomically.
//
// Every stored label comes from a trial. Objects are independent and seeded from their name, so
// results depend neither on the order nor on the number of workers; a finished object (its .h5
// reads back) is skipped, so a killed run resumes where it stopped.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/core/mesh.h"
#include "graspldm_ros/data/object_library.h"
#include "graspldm_ros/planar/planar_dataset.h"
#include "graspldm_ros/planar/planar_trial.h"
#include "graspldm_ros/sim/pinhole_camera.h"
#include "graspldm_ros/sim/scene_builder.h"

namespace graspldm_ros::planar {

/// A bad config (the message names the file and key) or a failed object.
class PlanarGenerationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PlanarSceneConfig {
  int per_object = 6;            ///< scenes (images) per object
  double workspace_size = 0.30;  ///< the object is placed in [0, s]² on the table
  /// Camera straight above the workspace centre, looking down; image x along world +x.
  double camera_height = 0.50;   ///< m above the table
  sim::CameraIntrinsics camera;  ///< the full camera (640 × 480, f = 540)
  int crop = 384;                ///< px of the camera image around the object's centre
  int image_size = 320;          ///< stored image side, px (the crop is resized to it)
  std::string noise_model = "dex";
  double noise_fraction = 0.5;  ///< share of images with noise
};

struct PlanarLabelConfig {
  std::string protocol_file;  ///< trial protocol ("" = config/tools/planar_trial_protocol.yaml)
  int stride = 6;             ///< px between candidate centres on the mask (stored image)
  int angles = 12;            ///< angles over 180°
  double clearance = 0.01;    ///< m of opening beyond the chord, per side
  double min_opening = 0.01;  ///< m; smaller chords are opened to this
  /// Bullet trials per image: the best-ranked candidates whose approach is free (FCL).
  int max_trials = 100;
  /// Candidates rejected by the FCL approach check are stored too, as "collision" failures,
  /// up to this many per image (they cost no Bullet trial).
  int max_collision_labels = 30;
  /// Candidates examined per image at most, as a multiple of max_trials.
  int max_candidates_factor = 5;
  /// Fewer centres than this on the mask at `stride`: a finer grid (down to 2 px).
  int min_centres = 30;
  /// The silhouette's outward normal at each end of the chord within this angle (deg) of the
  /// closing axis (an antipodal pair in the image).
  double max_normal_angle_deg = 25.0;
  /// Extra openings per centre: the chord's opening plus this many wider ones up to the
  /// gripper's maximum (0: one opening per candidate).
  int extra_openings = 0;
  PlanarTrialOptions trial;  ///< height rule, approach check
};

/// Mesh files labelled beside the library (the object-set schema, sim/object_set.h).
struct PlanarMeshSource {
  std::string root;
  std::vector<sim::ObjectSpec> objects;
};

struct PlanarDatasetConfig {
  data::ObjectLibraryConfig objects;
  PlanarMeshSource meshes;
  std::string gripper = "panda";
  std::uint64_t seed = 1;
  PlanarSceneConfig scenes;
  PlanarLabelConfig labels;
  std::string yaml_text;  ///< verbatim (goes into the manifest)

  /// Reads a config (sections objects [with meshes], gripper, seed, scenes, labels; see
  /// config/tools/planar_panda.yaml). Relative paths resolve against `package_dir`, then the
  /// config's folder; a non-empty `object_root` replaces objects.meshes.root. Throws
  /// PlanarGenerationError naming the file and key.
  static PlanarDatasetConfig fromYamlFile(const std::string& path, const std::string& package_dir,
                                          const std::string& object_root = "");
};

/// One object to process.
struct PlanarObjectJob {
  std::string name, family, split;
  std::uint64_t library_seed = 0;
  std::function<core::Mesh()> build_mesh;
  double density = 150.0, friction = 0.75;
  sim::RestingMode resting = sim::RestingMode::kAny;
};

/// CPU seconds (of the worker thread) per stage, summed over objects.
struct PlanarStageTimes {
  double mesh = 0.0;        ///< build, save, resting poses, the trial's scene (Bullet shapes, FCL)
  double render = 0.0;      ///< depth + mask, crop, resize, noise
  double candidates = 0.0;  ///< rectangles on the mask, image pre-filter, ranking
  double prefilter = 0.0;   ///< FCL approach checks of the tried candidates
  double trials = 0.0;      ///< Bullet
  double writing = 0.0;
  PlanarStageTimes& operator+=(const PlanarStageTimes& o);
  double total() const { return mesh + render + candidates + prefilter + trials + writing; }
};

struct PlanarObjectResult {
  PlanarManifestEntry entry;
  bool skipped = false;
  std::size_t candidates = 0;             ///< rectangles generated before the image pre-filter
  std::size_t tried = 0;                  ///< labels (FCL rejections included)
  std::size_t simulated = 0;              ///< Bullet trials
  std::array<std::size_t, 5> outcomes{};  ///< labels per PlanarOutcome code
  PlanarStageTimes times;
};

struct PlanarRunOptions {
  int jobs = 1;
  int limit = -1;               ///< first N objects only (< 0: all)
  std::ostream* log = nullptr;  ///< nullptr: std::cerr
};

struct PlanarRunSummary {
  std::size_t objects = 0, generated = 0, skipped = 0, failed = 0;
  std::size_t images = 0, successes = 0, labels = 0, simulated = 0, candidates = 0;
  std::array<std::size_t, 5> outcomes{};  ///< labels per PlanarOutcome code
  PlanarStageTimes times;                 ///< generated objects only
  double seconds = 0.0;
  std::vector<std::string> errors;
  /// Per-stage times and totals, a few lines.
  std::string describe() const;
};

class PlanarDatasetGenerator {
 public:
  /// Loads the gripper and the protocol; creates out_dir. Throws PlanarGenerationError.
  PlanarDatasetGenerator(PlanarDatasetConfig config, std::string out_dir, std::string package_dir);

  /// The library's objects in order, then the meshes.
  std::vector<PlanarObjectJob> jobs() const;
  PlanarRunSummary run(const std::vector<PlanarObjectJob>& jobs,
                       const PlanarRunOptions& options = {});
  /// One object end to end (writes its mesh and .h5). Throws on failure.
  PlanarObjectResult processObject(const PlanarObjectJob& job) const;
  /// The object's file if it is complete, else nullopt.
  std::optional<PlanarObjectResult> finishedObject(const PlanarObjectJob& job) const;

  /// Candidate rectangles of one image, best first (the image pre-filter and ranking), at most
  /// `max` (< 0: all). Deterministic.
  std::vector<PlanarGrasp> candidates(const cv::Mat& depth, const cv::Mat& mask,
                                      const PlanarView& view, int max,
                                      std::size_t* generated = nullptr) const;

  const PlanarDatasetConfig& config() const { return config_; }
  const core::GripperModel& gripper() const { return gripper_; }
  const sim::TrialProtocol& protocol() const { return protocol_; }
  std::string sceneFile(const std::string& name) const;
  std::string meshFile(const std::string& name) const;

 private:
  PlanarDatasetConfig config_;
  std::string out_dir_, package_dir_;
  core::GripperModel gripper_;
  sim::TrialProtocol protocol_;
};

}  // namespace graspldm_ros::planar

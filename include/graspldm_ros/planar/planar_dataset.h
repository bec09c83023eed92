// The planar grasp dataset on disk: top-down depth images of one object resting on the table,
// labelled by simulated grasp trials (planar_trial.h). Layout (docs/planar.md, "Dataset"):
//
// <dataset>/manifest.json          gripper, image size, the config verbatim, objects with split
// <dataset>/meshes/<name>.obj      the object's mesh (metres, its own frame), to rebuild a scene
// <dataset>/scenes/<name>.h5       K scenes of the object, written atomically:
//   depth              f32 (K,H,W)  metres along the optical axis (NaN = no depth)
//   mask               u8  (K,H,W)  1 where the object is seen, 0 elsewhere
//   intrinsics         f64 (K,4)    fx, fy, cx, cy of the stored H × W image (pixels)
//   camera_from_world  f64 (K,4,4)  world → optical frame
//   world_from_object  f64 (K,4,4)  the mesh frame's pose on the table
//   noisy              i64 (K)      1 when depth noise was applied to the image
//   grasp_offsets      i64 (K+1)    scene k's grasps are rows [offsets[k], offsets[k+1])
//   grasps             f64 (N,5)    x, y, angle, width, jaw: stored-image px and rad
//                                   (planar_grasp.h conventions)
//   grasp_outcome      i64 (N)      PlanarOutcome code: 0 success, 1 collision,
//                                   2 closed_on_air, 3 slipped, 4 invalid
//   grasp_tcp_z        f64 (N)      world z of the TCP tried (m)
//   grasp_opening      f64 (N)      opening tried (m)
//   attributes: object, family, split, mesh_file, density, friction, table_z, gripper
// ROS-free.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspldm_ros/planar/planar_grasp.h"
#include "graspldm_ros/planar/planar_trial.h"
#include "graspldm_ros/planar/planar_view.h"

namespace graspldm_ros::planar {

/// A missing / malformed dataset file or manifest (the message names the file and dataset).
class PlanarDatasetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One tried rectangle with its outcome.
struct PlanarLabel {
  PlanarGrasp grasp;  ///< score 1 for a success, 0 for a failure
  PlanarOutcome outcome = PlanarOutcome::kInvalid;
  double tcp_z = 0.0;    ///< world z of the TCP tried, m
  double opening = 0.0;  ///< m
};

/// One labelled image and what it takes to rebuild its scene for a simulated trial.
struct PlanarScene {
  std::string object;  ///< the object's name
  int index = 0;       ///< k of the object's scenes
  cv::Mat depth;       ///< CV_32FC1 H × W, metres: what a network sees
  cv::Mat mask;        ///< CV_8UC1 H × W, 1 = object
  PlanarView view;
  Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();
  bool noisy = false;
  std::string mesh_path;   ///< absolute path of the object's mesh
  double density = 150.0;  ///< kg/m³
  double friction = 0.75;
  std::vector<PlanarGrasp> successes;  ///< successful rectangles
  std::vector<PlanarLabel> failures;   ///< tried rectangles that failed, with their outcome
};

/// Everything of one object's file, in memory (what the generator writes).
struct PlanarObjectData {
  std::string object, family, split, mesh_file;  ///< mesh_file relative to the dataset root
  double density = 150.0, friction = 0.75, table_z = 0.0;
  std::string gripper;
  struct Scene {
    cv::Mat depth, mask;
    PlanarView view;
    Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();
    bool noisy = false;
    std::vector<PlanarLabel> labels;  ///< successes and failures in trial order
  };
  std::vector<Scene> scenes;
};

/// Writes `path` atomically (`path`.partial, then rename). Throws PlanarDatasetError.
void writePlanarObject(const std::string& path, const PlanarObjectData& data);
/// Reads a whole object file. Throws PlanarDatasetError naming the file and dataset.
PlanarObjectData readPlanarObject(const std::string& path);

struct PlanarManifestEntry {
  std::string name, family, split;
  std::uint64_t seed = 0;  ///< library seed (0 for mesh files)
  std::string file;        ///< "scenes/<name>.h5", relative to the root
  std::string mesh_file;   ///< "meshes/<name>.obj"
  int num_scenes = 0;
  int num_successes = 0;  ///< over all scenes
  int num_trials = 0;     ///< labels stored (successes + failures)
};

struct PlanarManifest {
  std::string gripper = "panda";
  int image_width = 320, image_height = 320;
  std::string config_yaml;  ///< the generation config, verbatim
  std::vector<PlanarManifestEntry> objects;

  /// Reads <dir>/manifest.json; throws PlanarDatasetError with the path.
  static PlanarManifest read(const std::string& dir);
  /// Writes <dir>/manifest.json atomically.
  void write(const std::string& dir) const;
};

/// Read access for training and evaluation. Thread-safe (HDF5 access is serialised).
class PlanarDatasetReader {
 public:
  /// Reads the manifest; throws PlanarDatasetError.
  explicit PlanarDatasetReader(const std::string& dir);

  const std::string& root() const { return root_; }
  const PlanarManifest& manifest() const { return manifest_; }
  /// The objects (name, family, split, number of scenes, ...), manifest order.
  const std::vector<PlanarManifestEntry>& objects() const { return manifest_.objects; }
  /// The objects of one split ("train" | "val" | "test").
  std::vector<PlanarManifestEntry> split(const std::string& name) const;
  /// Index of an object by name; throws PlanarDatasetError when unknown.
  std::size_t indexOf(const std::string& object) const;

  /// Scene k of an object (by name or index). Throws PlanarDatasetError for an unknown object,
  /// k out of range or a damaged file.
  PlanarScene loadScene(const std::string& object, int k) const;
  PlanarScene loadScene(std::size_t object_index, int k) const;
  /// Absolute path of an object's mesh.
  std::string meshPath(const std::string& object) const;

 private:
  std::string root_;
  PlanarManifest manifest_;
};

}  // namespace graspldm_ros::planar

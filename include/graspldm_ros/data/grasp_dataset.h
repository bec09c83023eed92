// The project's grasp dataset on disk (read by training and evaluation).
//
// <dataset>/manifest.json                 what is there: gripper, config, objects with split
// <dataset>/meshes/<name>.obj             the object meshes (metres, see object_library.h)
// <dataset>/grasps/<name>.h5              one ACRONYM-schema file per object (docs/evaluation.md)
//
// The .h5 file is a valid ACRONYM file (object/file = "meshes/<name>.obj", scale 1, grasps in the
// mesh frame) with these quality groups, one value per grasp:
//   grasps/qualities/bullet/   object_in_gripper (int64 0/1; the label), object_motion_during_
//                              {closing,shaking}_{linear,angular}, collision_free (int64; FCL at
//                              the pre-grasp opening, table included), final_opening (m, pad
//                              distance after closing on the rigid object, from the evaluator's
//                              pad contact model; 0 when the pads close on air)
//   grasps/qualities/analytic/ epsilon, force_closure (int64), volume, distance_to_center,
//                              antipodal (int64), contact_width (m; NaN when no contacts)
// Grasp widths are not stored: every grasp starts from the gripper's maximum opening
// (gripper/configuration = half of it, as in ACRONYM). A re-labelled ACRONYM file keeps its
// original groups (e.g. flex) beside these.
// plus the rendered partial views of the object resting on the table:
//   views/world_from_camera   f64 (K,4,4)
//   views/world_from_object   f64 (K,4,4)  pose of the mesh frame on the table in that view
//   views/points              f32 (P,3)    the object's cloud in world frame, as the perception
//                                          node produces it (crop, voxel grid, table removal)
//   views/point_offsets       i64 (K+1)    view k is rows [offsets[k], offsets[k+1])
// A grasp in world frame for view k is world_from_object[k] · transforms[i].
// ROS-free.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "graspldm_ros/data/acronym_file.h"

namespace graspldm_ros::data {

/// Quality group holding the physics label and the one holding analytic metrics.
inline constexpr const char* kBulletGroup = "bullet";
inline constexpr const char* kAnalyticGroup = "analytic";

struct PartialView {
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();
  Eigen::Matrix3Xf points;  ///< world frame
};

struct DatasetObject {
  AcronymGrasps grasps;
  std::vector<PartialView> views;
};

/// The serial HDF5 library is not thread-safe (reads included): every HDF5 access in a
/// multi-threaded program must hold this mutex. writeDatasetObject / readDatasetObject take it
/// themselves; lock it around direct readAcronym / writeAcronym calls.
std::mutex& hdf5Mutex();

/// Writes grasps and views to `path` atomically (`path`.partial, then rename). Throws
/// AcronymError on invalid data or I/O failure.
void writeDatasetObject(const std::string& path, const DatasetObject& object);
/// Reads a dataset .h5 (views optional: a plain ACRONYM file gives no views).
/// Throws AcronymError naming the file and dataset on any problem.
DatasetObject readDatasetObject(const std::string& path, bool read_views = true);

/// Writes a text file atomically (`path`.tmp, then rename). Throws AcronymError on failure.
void writeTextAtomically(const std::string& path, const std::string& text);

struct ManifestEntry {
  std::string name;
  std::string family;  ///< "acronym" for re-labelled ACRONYM files
  std::uint64_t seed = 0;
  std::string split;       ///< "train" | "val" | "test"
  std::string grasp_file;  ///< relative to the dataset root, e.g. "grasps/mug_00017.h5"
  std::string mesh_file;   ///< relative to the dataset root
  int num_grasps = 0;
  int num_successes = 0;
  int num_views = 0;
};

struct DatasetManifest {
  std::string gripper = "panda";
  std::string config_yaml;  ///< the generation config, verbatim
  /// sim::TrialProtocol::version of the labels (1 when a manifest predates the field).
  int trial_protocol_version = 1;
  std::vector<ManifestEntry> objects;

  std::vector<ManifestEntry> split(const std::string& name) const;
  /// Reads <dir>/manifest.json; throws AcronymError with the path when missing or malformed.
  static DatasetManifest read(const std::string& dataset_dir);
  /// Writes <dir>/manifest.json atomically.
  void write(const std::string& dataset_dir) const;
};

}  // namespace graspldm_ros::data

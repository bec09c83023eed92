// In-memory training data for GraspLDM (torch-free): per object its grasps in the mesh frame with
// labels and qualities, and its partial views (world-frame clouds + world_from_object). For view
// k the targets are world_from_object[k] · grasp_i, in the gravity-aligned world frame that the
// perception node delivers clouds in.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace graspldm_ros::model {

struct TrainingView {
  Eigen::Matrix3Xf points;  ///< world frame, m
  Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();
  Eigen::Vector3d camera = Eigen::Vector3d::Zero();  ///< the camera's position, world frame
};

struct TrainingObject {
  std::string name;
  std::vector<Eigen::Isometry3d> grasps;  ///< gripper base poses in the mesh frame
  std::vector<std::uint8_t> success;      ///< physics label (bullet/object_in_gripper)
  std::vector<float> width;               ///< contact width, m (NaN: unknown, not trained)
  /// In qualityNames() order (object_in_gripper, epsilon, force_closure, volume,
  /// distance_to_center); NaN = unknown (masked in the loss).
  std::vector<std::array<float, 5>> qualities;
  std::vector<TrainingView> views;

  std::size_t numSuccesses() const;
  /// Throws ModelError naming the object when the columns disagree in length or a view is empty.
  void validate() const;
};

struct TrainingSet {
  std::string gripper = "panda";
  std::vector<TrainingObject> train, val;
  /// Where it came from (dataset, manifest, dataset_seed): copied into model.yaml.
  std::map<std::string, std::string> provenance;
};

/// Reads a dataset written by generate_dataset (manifest.json + grasps/*.h5 with views; layout
/// in data/grasp_dataset.h): train and val splits. Objects without views or without any
/// successful grasp are skipped (counted in `skipped`). Throws ModelError naming the file.
TrainingSet loadTrainingSet(const std::string& dataset_dir, int* skipped = nullptr);

/// A small synthetic set for tests and smoke runs: boxes on a table with analytic labels
/// (the fingers close across a box dimension narrower than the gripper, inside the box and from
/// a non-table side) and visible-surface clouds from a fixed camera. Deterministic in `seed`.
TrainingSet makeToyTrainingSet(int train_objects, int val_objects, int views_per_object,
                               int grasps_per_object, std::uint64_t seed, double max_width = 0.08,
                               double tcp_depth = 0.1034);

}  // namespace graspldm_ros::model

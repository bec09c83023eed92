// One planar grasp tried in Bullet on one scene (an object resting on the table): the simulated
// grasp trial (SGT) that labels the planar dataset and scores planar predictions
// (docs/planar.md, "Dataset").
//
//   rectangle + depth image + view --planar_view.h--> top-down grasp (world)
//     --> geometric pre-check: the gripper (FCL boxes at the grasp's opening) on the approach
//         path from `approach_distance` above the grasp down to it, against the object's mesh
//         and the table: any contact = "collision" without a physics run;
//     --> sim::GraspTrialRunner with the table, the planar protocol
//         (config/tools/planar_trial_protocol.yaml: gravity from the start, close, lift along
//         world +z, hold) and the real-mesh gap check of the 6-DoF labels.
// Outcomes: success, collision (approach path or initial contact), closed_on_air (fingers met
// nothing), slipped (closed on the object but lost it during the lift / hold, or a real-mesh
// check failed), invalid (no depth at the centre, opening outside the gripper's range, NaN).
// Deterministic: the same inputs give the same result (every trial rebuilds its world).
// Not thread-safe: one runner per thread (setScene() shares nothing between runners).
// ROS-free.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/core/mesh.h"
#include "graspldm_ros/planar/planar_grasp.h"
#include "graspldm_ros/planar/planar_view.h"
#include "graspldm_ros/sim/grasp_trial.h"

namespace graspldm_ros::planar {

enum class PlanarOutcome { kSuccess, kCollision, kClosedOnAir, kSlipped, kInvalid };

/// "success", "collision", "closed_on_air", "slipped", "invalid".
std::string toString(PlanarOutcome outcome);
/// Inverse of toString(); throws std::invalid_argument for another name.
PlanarOutcome parsePlanarOutcome(const std::string& name);
/// The outcome's code as stored in the dataset (enum order: success 0 ... invalid 4).
inline int outcomeCode(PlanarOutcome outcome) { return static_cast<int>(outcome); }

struct PlanarTrialOptions {
  GraspHeightRule height;
  /// Start of the approach check above the grasp (m, along world +z); 0 checks the grasp pose
  /// only; < 0 turns the geometric check off.
  double approach_distance = 0.10;
  double approach_step = 0.01;  ///< m between checked poses
  /// Run Bullet (false: the geometric check alone decides: free = success).
  bool physics = true;
};

struct PlanarTrialResult {
  PlanarOutcome outcome = PlanarOutcome::kInvalid;
  std::string reason;      ///< "" on success; else what failed (for logs and the dataset)
  TopDownGrasp top_down;   ///< the grasp tried (world)
  bool simulated = false;  ///< Bullet ran (false: decided by the conversion or pre-check)
  sim::TrialResult trial;  ///< Bullet's result when simulated
  bool success() const { return outcome == PlanarOutcome::kSuccess; }
};

class PlanarTrialRunner {
 public:
  /// Throws sim::TrialProtocolError for an invalid protocol.
  PlanarTrialRunner(const core::GripperModel& gripper, const sim::TrialProtocol& protocol,
                    const PlanarTrialOptions& options = {});
  ~PlanarTrialRunner();
  PlanarTrialRunner(const PlanarTrialRunner&) = delete;
  PlanarTrialRunner& operator=(const PlanarTrialRunner&) = delete;

  /// The planar protocol: config/tools/planar_trial_protocol.yaml under `package_dir`.
  static sim::TrialProtocol loadProtocol(const std::string& package_dir);

  /// The scene: `mesh` (its own frame, metres) at `world_from_object` resting on the table
  /// z = table_z, density kg/m³, friction. Builds the Bullet shapes (cached by
  /// protocol.shapes.cache_dir when set) and the FCL scene. Throws sim::CollisionShapeError
  /// for a bad mesh.
  void setScene(const core::Mesh& mesh, const Eigen::Isometry3d& world_from_object, double density,
                double friction, double table_z = 0.0);
  bool hasScene() const;

  /// One trial of a rectangle of the image `depth` (CV_32FC1, m) seen by `view`.
  /// Never throws for a bad grasp (outcome invalid).
  PlanarTrialResult run(const PlanarGrasp& grasp, const cv::Mat& depth,
                        const PlanarView& view) const;
  /// The same from an already converted top-down grasp.
  PlanarTrialResult run(const TopDownGrasp& grasp) const;
  /// The geometric pre-check alone: empty when the approach path is free, else the reason.
  std::string precheck(const core::Grasp& world_grasp) const;

  const core::GripperModel& gripper() const;
  const sim::TrialProtocol& protocol() const;
  const PlanarTrialOptions& options() const;
  /// Size of a finger pad across the closing axis (m): the jaw size of the rectangles.
  double padSize() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace graspldm_ros::planar

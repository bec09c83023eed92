// The project's ground truth for one grasp: FCL collision check at the pre-grasp opening,
// Bullet grasp trial and analytic quality, combined in one place so the dataset labels, the
// generator's evaluation, the evaluator node and the pick pipeline all judge grasps alike.
//
// Per grasp, in this order:
//   1. validity (finite, rigid pose; width inside the gripper's range) → else valid = false;
//   2. collision of the gripper at the pre-grasp opening with the object (and the table) →
//      a colliding grasp is a failure without a trial, as in ACRONYM;
//   3. analytic metrics from the two finger-pad contacts (docs/evaluation.md);
//   4. the physics trial (optional: run_physics = false gives the fast checks only).
// ROS-free. Objects are loaded once (mesh, BVH for contacts, Bullet decomposition) and shared.
#pragma once

#include <chrono>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/core/mesh.h"
#include "graspldm_ros/quality/contacts.h"
#include "graspldm_ros/quality/grasp_quality.h"
#include "graspldm_ros/quality/gripper_collision.h"
#include "graspldm_ros/sim/collision_shapes.h"
#include "graspldm_ros/sim/grasp_trial.h"

namespace graspldm_ros::evaluator {

struct EvaluatorConfig {
  sim::TrialProtocol protocol = sim::TrialProtocol::defaults();
  /// Analytic quality settings. The evaluator fills the pad geometry (TCP depth, pad size) from
  /// the gripper model and uses the central-ray contact model, which on the ACRONYM Mug tracks
  /// the FleX labels where first-touch contacts on curved parts run against them.
  quality::QualityParams quality;
  double density = 150.0;  ///< kg/m³, ACRONYM's
  double friction = 1.0;   ///< ACRONYM's
  /// true: collision check at the gripper's maximum opening (ACRONYM's pre-grasp check);
  /// false: at each grasp's own width.
  bool collision_at_max_opening = true;
  int threads = 1;  ///< worker threads for a batch (results do not depend on it)
  /// Objects loaded with loadObject are kept, least recently used first out, while their
  /// estimated size (ObjectModel::bytes) stays within this; 0 keeps none beyond the call.
  /// Objects registered with addObject are never evicted (they cannot be reloaded).
  std::size_t cache_bytes = std::size_t{256} << 20;
};

/// What the evaluator derives from one mesh, once.
struct ObjectModel {
  std::string key;
  core::Mesh mesh;
  core::MassProperties mass_properties;  ///< at density 1 (volume, COM)
  double torque_scale = 0.0;             ///< ρ = max vertex distance from the COM
  std::shared_ptr<const quality::ContactFinder> contacts;
  std::shared_ptr<const sim::ObjectGeometry> geometry;
  /// The mesh alone as an FCL scene ("object", mesh frame): pre-grasp collision and the trial's
  /// real-mesh checks (sim::realMeshScene).
  std::shared_ptr<const quality::CollisionScene> scene;
  /// Estimated memory: mesh, contact BVH and collision shapes (for the cache's budget).
  std::size_t bytes = 0;
};

struct EvaluationRequest {
  /// Pose of the mesh frame in the frame of the grasps.
  Eigen::Isometry3d object_pose = Eigen::Isometry3d::Identity();
  bool with_table = false;  ///< table plane z = 0 of the grasps' frame as an obstacle
  bool run_physics = true;
  double density = -1.0;   ///< ≤ 0: EvaluatorConfig::density
  double friction = -1.0;  ///< ≤ 0: EvaluatorConfig::friction
  /// Grasps not started by then are returned valid = false, "not evaluated: the time budget
  /// ran out" (the ones under way finish). Unset = no limit.
  std::optional<std::chrono::steady_clock::time_point> deadline;
};

struct GraspEvaluation {
  bool valid = true;    ///< false: the grasp was rejected before any check (see message)
  std::string message;  ///< why it was rejected or failed; empty for a success
  bool collision_free = false;
  bool physics_run = false;
  bool success = false;  ///< physics success (false when colliding or not run)
  double motion_closing_linear = 0.0, motion_closing_angular = 0.0;
  double motion_shaking_linear = 0.0, motion_shaking_angular = 0.0;
  bool contacts_found = false;
  bool antipodal = false;
  bool force_closure = false;
  double epsilon = 0.0;
  double volume = 0.0;
  double distance_to_center = 0.0;  ///< NaN when the pads find no contacts
};

class GraspEvaluator {
 public:
  GraspEvaluator(const core::GripperModel& gripper, EvaluatorConfig config = EvaluatorConfig());

  /// Loads a mesh file scaled to metres; later calls return the cached model while it is in the
  /// cache (EvaluatorConfig::cache_bytes). Throws core::MeshError / sim::CollisionShapeError
  /// with a message naming the file.
  std::shared_ptr<const ObjectModel> loadObject(const std::string& mesh_path, double scale = 1.0);
  /// Registers an in-memory mesh under `key` (e.g. a simulated world's object name).
  std::shared_ptr<const ObjectModel> addObject(const std::string& key, const core::Mesh& mesh);
  /// The model registered under `key`, or nullptr.
  std::shared_ptr<const ObjectModel> findObject(const std::string& key) const;

  /// Evaluates grasps given in the request's frame. Never throws for a bad grasp: it is
  /// reported in its GraspEvaluation. Results are in input order and independent of threads.
  std::vector<GraspEvaluation> evaluate(
      const ObjectModel& object, const std::vector<core::Grasp>& grasps,
      const EvaluationRequest& request = EvaluationRequest()) const;

  const core::GripperModel& gripper() const { return gripper_; }
  const EvaluatorConfig& config() const { return config_; }

  /// Objects held now and their estimated bytes (loaded + registered).
  std::size_t cachedObjects() const;
  std::size_t cachedBytes() const;

 private:
  struct Entry {
    std::shared_ptr<const ObjectModel> model;
    bool pinned = false;  ///< registered with addObject: never evicted
    std::list<std::string>::iterator recency;
  };
  std::shared_ptr<const ObjectModel> build(const std::string& key, core::Mesh mesh) const;
  /// Inserts (or replaces) under the lock and evicts down to the budget.
  std::shared_ptr<const ObjectModel> store(const std::string& key,
                                           std::shared_ptr<const ObjectModel> model, bool pinned);

  core::GripperModel gripper_;
  EvaluatorConfig config_;
  quality::GripperCollisionChecker collision_;
  mutable std::mutex mutex_;
  std::map<std::string, Entry> objects_;
  mutable std::list<std::string> recency_;  ///< most recently used first
  std::size_t bytes_ = 0;
};

}  // namespace graspldm_ros::evaluator

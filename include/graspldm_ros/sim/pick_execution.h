// Executes one grasp in the simulated world (sim::SimWorld) with a free-floating gripper, VGN /
// GIGA's clutter-removal protocol (docs/simulation.md), ROS-free:
//
//   1. spawn the gripper open at the pre-grasp pose, `pre_grasp_distance` back along the
//      approach; any contact there (table or object)       → failure "collision at pre-grasp";
//   2. approach the grasp pose at `approach_speed`; a contact of the hand or fingers with the
//      table or an object before reaching it                → failure "collision during approach"
//      (approach_contact: stop; with `ignore` the approach goes on, VGN's allow_contact);
//   3. close the fingers (velocity motor capped at the URDF effort) for `close_duration` or until
//      they stall;
//   4. lift `lift_distance` at `lift_speed` along world +z (`world_z`), back along the approach
//      (`retreat`), or VGN's rule (`vgn`: retreat for grasps within 60° of top-down, else lift),
//      then hold `hold_duration`;
//   5. success = an object touches both fingers (within contact_tolerance) and the opening is
//      above the closed opening + max(min_opening, min_opening_fraction × (max − closed opening))
//      (VGN: 10 % of the stroke; the Panda closes to 0, the WidowX to 12 mm). The object
//      is named in the result; with remove_grasped_object it is then taken out of the world.
// Finally the gripper's bodies and constraints leave the world (solver settings restored): the
// world has exactly the objects it had (minus a removed one), and whatever was dropped or pushed
// settles when the world is stepped further. The objects are stepped with the gripper all along
// (SimWorld::stepFixed, so simTime() counts the execution), so neighbours can be pushed and fall.
//
// Deterministic: the same world state and grasp give the same result (no randomness; Bullet
// is deterministic for the same sequence of calls). Not thread-safe (one world, one thread).
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <stdexcept>
#include <string>

#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/sim/gripper_bodies.h"

namespace YAML {
class Node;
}

namespace graspldm_ros::sim {

class SimWorld;

class PickExecutionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Every parameter of the protocol; defaults = config/tools/pick_execution.yaml (which explains
/// them).
struct PickExecutionParams {
  // ---- motion ----
  double pre_grasp_distance = 0.05;  ///< m back along the approach (VGN 5 cm)
  double approach_speed = 0.1;       ///< m/s (VGN: 2 mm steps at 0.1 m/s)
  enum class ApproachContact { kStop, kIgnore };
  ApproachContact approach_contact = ApproachContact::kStop;
  /// Signed distance (m) below which gripper and table / object count as in contact.
  double contact_distance = 0.0;
  enum class LiftMode { kWorldZ, kRetreat, kVgn };
  LiftMode lift_mode = LiftMode::kWorldZ;
  double lift_distance = 0.10;  ///< m
  double lift_speed = 0.1;      ///< m/s
  double hold_duration = 0.1;   ///< s after the lift before the check

  // ---- fingers ----
  /// Start opening: the gripper's maximum (VGN) or the grasp width + open_margin.
  bool open_fully = true;
  double open_margin = 0.01;    ///< m, with open_fully = false
  double finger_speed = 0.1;    ///< m/s per finger while closing
  double close_duration = 0.5;  ///< s, at most
  /// Closing stops early when the opening changed less than stall_tolerance over stall_window.
  double stall_window = 0.05;       ///< s
  double stall_tolerance = 0.0002;  ///< m
  /// Finger force: the URDF effort capped at 20 N (see config/tools/pick_execution.yaml), masses,
  /// friction.
  GripperBodyOptions gripper = defaultGripperOptions();
  static GripperBodyOptions defaultGripperOptions() {
    GripperBodyOptions o;
    o.max_finger_force = 20.0;
    return o;
  }

  // ---- world ----
  /// Solver iterations while the gripper is in the world (restored afterwards); 0 = the world's.
  int solver_iterations = 150;

  // ---- success ----
  double contact_tolerance = 0.002;   ///< m: a finger "touches" an object within this
  double min_opening = 0.0;           ///< m
  double min_opening_fraction = 0.1;  ///< of the gripper's stroke (VGN)

  /// Throws PickExecutionError naming the first bad value.
  void validate() const;
  /// Any subset of the keys of config/tools/pick_execution.yaml; throws PickExecutionError naming
  /// the file, key and line for a missing or malformed file, an unknown key or a value of the wrong
  /// type (core/yaml_util.h).
  static PickExecutionParams fromYaml(const std::string& path);
  static PickExecutionParams fromYamlString(const std::string& yaml);
  /// The same keys from a map inside another config (declutter's `pick:`): errors name `file`
  /// and the key path below `path` ("pick.motion.lift_mode").
  static PickExecutionParams fromYamlNode(const YAML::Node& node, const std::string& file,
                                          const std::string& path);
};

std::string toString(PickExecutionParams::LiftMode mode);  ///< "world_z" | "retreat" | "vgn"

struct PickResult {
  enum class Outcome {
    kSuccess,
    kInvalidGrasp,  ///< NaN pose, non-rigid rotation
    kCollisionAtPreGrasp,
    kCollisionDuringApproach,
    kClosedOnAir,  ///< fingers closed with nothing between them
    kObjectLost,   ///< something was between the fingers but is not after the lift
    kDiverged,
  };
  Outcome outcome = Outcome::kInvalidGrasp;
  bool success = false;
  std::string reason;       ///< e.g. "grasped object_3", "collision during approach with the table"
  std::string object_name;  ///< the grasped object ("" when none)
  std::string contact_name;  ///< collisions: "table", "object_<id>" (or "static" for walls)
  bool object_removed = false;
  /// The grasped object's pose (mesh frame in the world) at the success check, i.e. while
  /// still held after the lift; identity when nothing was grasped.
  Eigen::Isometry3d grasped_pose = Eigen::Isometry3d::Identity();
  double final_opening = 0.0;      ///< m, after the lift (the start opening when it never closed)
  double approach_distance = 0.0;  ///< m travelled from the pre-grasp pose
  /// m: the opening when the fingers stopped closing, before the lift (0 when they never
  /// closed); with final_opening it tells an empty close from an object that slipped out.
  double closed_opening = 0.0;
  /// The object touching both fingers when they stopped closing ("" when none).
  std::string closed_on;
  /// m: the largest move of any object's origin during the approach (pushed by the hand).
  double approach_shift = 0.0;
  double approach_time = 0.0, close_time = 0.0, lift_time = 0.0;  ///< s simulated per phase
  double sim_time = 0.0;                                          ///< s simulated in total
  double wall_time = 0.0;                                         ///< s
  int steps = 0;
};
std::string toString(PickResult::Outcome outcome);  ///< "success", "collision_at_pre_grasp", ...

class PickSimulator {
 public:
  /// Builds the gripper's Bullet shapes once. Throws PickExecutionError for invalid parameters.
  PickSimulator(const core::GripperModel& gripper, const PickExecutionParams& params = {});
  ~PickSimulator();
  PickSimulator(const PickSimulator&) = delete;
  PickSimulator& operator=(const PickSimulator&) = delete;

  /// Executes `grasp` (pose = gripper base frame in the world, project convention; width is
  /// used only with open_fully = false). Never throws for a bad grasp (outcome kInvalidGrasp);
  /// the gripper leaves the world even if Bullet or the world throws.
  PickResult execute(SimWorld& world, const core::Grasp& grasp,
                     bool remove_grasped_object = false) const;

  const PickExecutionParams& params() const { return params_; }
  const core::GripperModel& gripper() const { return shapes_->gripper(); }
  /// Opening above which a closed gripper holds something (see the top of the file).
  double successOpening() const;

 private:
  PickExecutionParams params_;
  std::unique_ptr<GripperShapes> shapes_;
};

}  // namespace graspldm_ros::sim

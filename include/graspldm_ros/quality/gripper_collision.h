// Collision checking of a parallel-jaw gripper against a scene (FCL), ROS-free.
//
// Used by the grasp evaluator (is the grasp collision-free at the pre-grasp opening?), by the
// dataset generator (reject sampled grasps that penetrate the object or the table) and by the
// generator node's scene filter (no grasp through the observed scene cloud).
//
// Geometry
//   - Gripper: every collision element of core::GripperModel::collisionBoxes(opening) as an
//     fcl::Boxd (URDF boxes exactly; cylinders / spheres as their bounding boxes, see
//     gripper_model.h), posed by the grasp pose (grasp frame: +z approach, +x closing).
//     The boxes are built once per opening and cached (thread-safe).
//   - Meshes: fcl::BVHModel<fcl::OBBRSSd>, built once in addMesh(), then only re-posed.
//     FCL tests the gripper boxes against the mesh *surface*. For a closed mesh (core::MeshCheck
//     ::closed) the scene also treats the mesh as a solid: a gripper box that lies entirely
//     inside it (no surface contact) is reported as colliding too (point-in-solid test of the
//     box centre by ray parity, winding-number fallback). Open meshes are surface-only.
//   - Table: the half-space z ≤ height of the scene frame (fcl::Halfspaced); its distance is
//     computed analytically from the box corners.
//   - Point clouds: a point of radius r stands for the ball of radius r around it.
//       PointCloudMode::kOcTree (the default when FCL was built with octomap, as Debian's
//         libfcl-dev 0.7 is): an fcl::OcTree whose occupied voxels (edge `resolution`, default
//         r) are every voxel that intersects one of the balls. Conservative: the occupied set
//         contains every ball and lies within r + √3·resolution of a point.
//       PointCloudMode::kPoints: exact — a gripper box collides iff some point is within r of
//         it (points bucketed in a uniform grid; no FCL involved).
//     A point cloud is a surface sample: a gripper box entirely behind the visible surface
//     (inside the object) does not touch it. Non-finite points (NaN depth) are skipped.
//
// Conventions
//   - Grasp poses, object poses and the table height are in one scene frame (e.g. `world`).
//   - The pre-grasp check uses the gripper's maxOpening() (preGraspOpening()): ACRONYM checks
//     its grasps for collision with the hand fully open (0.04 m per finger for the Panda), and
//     a grasp is executed by approaching open and then closing.
//   - Contacts are exact intersection tests (touching counts as collision, up to FCL's
//     tolerances); min_distance is the smallest separation between any gripper box and any
//     scene object, 0 when in collision.
//
// Errors: building a scene from bad data (empty / degenerate mesh, non-finite pose, bad radius,
// duplicate or unknown name) throws CollisionError with a message naming the object. Checking a
// grasp never throws: a NaN pose, a rotation that is not orthonormal or an opening outside the
// gripper's range gives a report with valid = false and a message.
//
// Threading: a CollisionScene must not be modified while it is being checked against; checks
// themselves only read it, so any number of threads may check against one scene. checkBatch
// with N threads returns exactly what N sequential check() calls return.
#pragma once

#include <cstddef>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/core/mesh.h"

namespace graspldm_ros::quality {

/// Thrown for bad scene input: an empty or degenerate mesh, a non-finite or non-rigid pose, a
/// point radius ≤ 0, an empty / duplicate / unknown object name.
class CollisionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// How addPointCloud() represents the points.
enum class PointCloudMode {
  kAuto,    ///< kOcTree when FCL was built with octomap, else kPoints
  kOcTree,  ///< fcl::OcTree of voxels dilated by the radius (throws if FCL lacks octomap)
  kPoints,  ///< exact balls, uniform-grid lookup
};

struct PointCloudOptions {
  PointCloudMode mode = PointCloudMode::kAuto;
  /// Octree voxel edge in metres; 0 → the point radius. Ignored by kPoints.
  double resolution = 0.0;
};

/// True when this build's FCL has octomap support (fcl::OcTree).
bool fclHasOctomap();

/// A set of collision objects in one frame.
class CollisionScene {
 public:
  enum class Kind { kMesh, kTable, kPointCloud };

  /// Read-only description of one object.
  struct ObjectInfo {
    std::string name;
    Kind kind = Kind::kMesh;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    /// Mesh: triangles kept in the BVH; point cloud: finite points; table: 0.
    std::size_t size = 0;
    /// Mesh: closed, so boxes entirely inside count as collisions; table: true; cloud: false.
    bool solid = false;
    /// Point cloud only: the representation used and its radius / voxel edge.
    PointCloudMode cloud_mode = PointCloudMode::kAuto;
    double radius = 0.0;
    double resolution = 0.0;
  };

  CollisionScene();
  ~CollisionScene();
  CollisionScene(const CollisionScene&);  ///< cheap: geometry is immutable and shared
  CollisionScene& operator=(const CollisionScene&);
  CollisionScene(CollisionScene&&) noexcept;
  CollisionScene& operator=(CollisionScene&&) noexcept;

  /// Adds a mesh (vertices in its own frame) at `pose`. Builds the BVH once. Degenerate
  /// (zero-area) triangles are dropped. Throws CollisionError for an empty mesh, a mesh with no
  /// non-degenerate triangle, non-finite vertices, a bad pose or a bad / duplicate name.
  void addMesh(const std::string& name, const core::Mesh& mesh,
               const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity());

  /// Adds the table half-space z ≤ height of the scene frame (the object is posed at
  /// (0, 0, height); setPose() can tilt or move it). Throws for a non-finite height or a bad /
  /// duplicate name.
  void addTable(double height = 0.0, const std::string& name = "table");

  /// Adds a point cloud given in the scene frame (the object's pose starts as identity; a later
  /// setPose(name, T) moves the points by T). Each point is a ball of `radius` (> 0).
  /// Non-finite points are skipped; a cloud with no finite point is kept but never collides.
  void addPointCloud(const std::string& name, const Eigen::Matrix3Xd& points, double radius,
                     const PointCloudOptions& options = PointCloudOptions());

  /// Moves an object (any kind). Throws for an unknown name or a bad pose.
  void setPose(const std::string& name, const Eigen::Isometry3d& pose);

  /// Removes an object; false if there was none of that name.
  bool remove(const std::string& name);
  void clear();

  bool contains(const std::string& name) const;
  std::size_t size() const;
  bool empty() const { return size() == 0; }
  /// Object names in insertion order (the order reports list them in).
  std::vector<std::string> names() const;
  /// Throws CollisionError for an unknown name.
  ObjectInfo info(const std::string& name) const;
  Eigen::Isometry3d pose(const std::string& name) const;

  struct Object;  ///< implementation detail (FCL types live in the .cpp)
  /// Implementation access for GripperCollisionChecker.
  const std::vector<std::shared_ptr<const Object>>& objects() const { return objects_; }

 private:
  std::size_t indexOf(const std::string& name) const;  ///< throws if unknown
  void insert(std::shared_ptr<const Object> object);

  std::vector<std::shared_ptr<const Object>> objects_;
};

/// One colliding pair.
struct CollisionContact {
  std::string object;   ///< scene object name
  std::string link;     ///< gripper link, e.g. "panda_leftfinger"
  std::string element;  ///< collision element name on that link, e.g. "pad" ("" if unnamed)
};

struct CollisionReport {
  bool valid = true;    ///< false: the grasp could not be checked (see message)
  std::string message;  ///< why it is invalid; empty otherwise
  bool in_collision = false;
  /// "object/link" for every colliding pair, without repeats, in scene order then gripper
  /// order (with CheckOptions::first_contact_only: just the first).
  std::vector<std::string> colliding;
  /// Every colliding (object, link, element) triple, same order.
  std::vector<CollisionContact> contacts;
  /// Only with CheckOptions::compute_distance: smallest distance between the gripper and the
  /// (non-ignored) scene, 0 when in collision, +inf for an empty scene; NaN when not computed.
  bool distance_computed = false;
  double min_distance = std::numeric_limits<double>::quiet_NaN();
  std::string closest_object;  ///< with compute_distance: the object realising min_distance
  std::string closest_link;    ///< and the gripper link

  bool collisionFree() const { return valid && !in_collision; }
  bool collidesWith(const std::string& object) const;
  bool linkInCollision(const std::string& link) const;
};

struct CheckOptions {
  bool compute_distance = false;
  /// Stop at the first colliding pair (fastest; for filters that only need the verdict).
  bool first_contact_only = false;
  /// Scene objects to leave out (e.g. the target object's own cloud).
  std::vector<std::string> ignore_objects;
};

/// Approach path: the gripper at the grasp pose moved back along its approach axis (−z of the
/// grasp frame) by `distance`, sampled every ≤ `step` from there to the grasp pose.
/// Every gripper box of both project grippers has an axis along the approach, so with step ≤
/// the smallest extent along z of any box (Panda: 16 mm, the mount; WidowX: 23 mm, the bar)
/// consecutive samples overlap and together are exactly the swept volume: a thin wall cannot be
/// skipped between samples.
struct ApproachOptions {
  double distance = 0.05;  ///< m, VGN spawns the hand 5 cm back
  double step = 0.005;     ///< m
  CheckOptions check;      ///< compute_distance is ignored along the path
};

struct ApproachReport {
  bool valid = true;
  std::string message;
  /// At the pre-grasp pose (`distance` back): a contact there fails the grasp (VGN).
  bool pregrasp_in_collision = false;
  /// At the grasp pose itself (offset 0): the ordinary check.
  bool grasp_in_collision = false;
  /// Some sample of the path (pre-grasp and grasp poses included) collides.
  bool path_in_collision = false;
  /// Moving from the pre-grasp pose towards the grasp, the back-off distance (m) of the first
  /// colliding sample: `distance` if the pre-grasp collides, 0 if only the grasp pose does;
  /// NaN when the whole path is free.
  double first_contact_offset = std::numeric_limits<double>::quiet_NaN();
  /// Back-off distances of the samples, from `distance` down to 0, and their verdicts.
  std::vector<double> offsets;
  std::vector<bool> sample_in_collision;
  /// Union of "object/link" over all samples.
  std::vector<std::string> colliding;

  bool pathFree() const { return valid && !path_in_collision; }
};

/// The grasp pose moved back along its approach axis by `distance`.
Eigen::Isometry3d preGraspPose(const Eigen::Isometry3d& grasp_pose, double distance);

class GripperCollisionChecker {
 public:
  explicit GripperCollisionChecker(core::GripperModel model);
  ~GripperCollisionChecker();
  GripperCollisionChecker(const GripperCollisionChecker&);
  GripperCollisionChecker& operator=(const GripperCollisionChecker&);
  GripperCollisionChecker(GripperCollisionChecker&&) noexcept;
  GripperCollisionChecker& operator=(GripperCollisionChecker&&) noexcept;

  const core::GripperModel& model() const { return model_; }
  /// The opening the pre-grasp check uses: model().maxOpening() (see the file comment).
  double preGraspOpening() const { return model_.maxOpening(); }

  /// Checks the gripper at `grasp.pose` with the fingers at `opening` (grasp.width is not
  /// used). Never throws.
  CollisionReport check(const core::Grasp& grasp, const CollisionScene& scene, double opening,
                        const CheckOptions& options = CheckOptions()) const;
  /// Same at preGraspOpening().
  CollisionReport check(const core::Grasp& grasp, const CollisionScene& scene) const;

  /// check() for every grasp, reports by index. num_threads ≤ 0: hardware concurrency.
  /// Deterministic: the result does not depend on num_threads. Never throws for bad grasps.
  std::vector<CollisionReport> checkBatch(const std::vector<core::Grasp>& grasps,
                                          const CollisionScene& scene, double opening,
                                          const CheckOptions& options = CheckOptions(),
                                          int num_threads = 1) const;

  /// The approach path check (see ApproachOptions). Never throws.
  ApproachReport checkApproach(const core::Grasp& grasp, const CollisionScene& scene,
                               double opening,
                               const ApproachOptions& options = ApproachOptions()) const;
  std::vector<ApproachReport> checkApproachBatch(const std::vector<core::Grasp>& grasps,
                                                 const CollisionScene& scene, double opening,
                                                 const ApproachOptions& options = ApproachOptions(),
                                                 int num_threads = 1) const;

  struct Geometry;  ///< the gripper boxes at one opening (implementation detail)

 private:
  /// Cached per opening; throws core::GripperModelError for an invalid opening.
  std::shared_ptr<const Geometry> geometry(double opening) const;
  /// Empty if the grasp / opening can be checked, else the reason.
  std::string problem(const core::Grasp& grasp, double opening) const;

  struct Cache;
  core::GripperModel model_;
  std::shared_ptr<Cache> cache_;
};

}  // namespace graspldm_ros::quality

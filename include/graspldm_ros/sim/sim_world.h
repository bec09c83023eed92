// The simulated world: a Bullet rigid-body world with a table and the scene's objects, stepped
// on demand, and rendered by the simulated depth camera. ROS-free (sim_world_node wraps it).
//
// Why one owner: the depth images, the tf poses and any later physical interaction (a pick
// executor closing a gripper on an object) must all see the same objects at the same instant;
// SimWorld is that single source of truth. It is not thread-safe (call it from one thread, as
// the node does with its single-threaded spinner).
//
// Frames and units: world z up, table surface at z = table_height (0), SI units. An object's
// pose is the pose of its mesh frame in the world (what tf publishes as world → object_<id> and
// what renders); the Bullet body sits at the object's principal frame (centre of mass, principal
// axes), i.e. body transform = pose · principal_in_mesh (sim/collision_shapes.h).
//
// Hooks for code that acts on the objects (e.g. a pick executor):
//   dynamicsWorld()      the btDiscreteDynamicsWorld; add your own bodies / constraints to it and
//                        step the world with step() (or dynamicsWorld().stepSimulation yourself);
//   body(name)           the object's btRigidBody (apply forces, read contacts, ...);
//   objectIdOf(obj)      maps a btCollisionObject from a contact manifold back to the object id
//                        (the table and walls give 0);
//   generation()         changes whenever clear() / reset() rebuild the Bullet world.
// clear() and reset() destroy the Bullet world and every object body: pointers from the hooks are
// invalid afterwards, and bodies or constraints you added must be removed from the world (and
// deleted by you) before calling them. removeObject() deletes that object's body only.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspldm_ros/sim/collision_shapes.h"
#include "graspldm_ros/sim/depth_renderer.h"
#include "graspldm_ros/sim/pinhole_camera.h"
#include "graspldm_ros/sim/scene_builder.h"

class btBroadphaseInterface;
class btCollisionDispatcher;
class btCollisionObject;
class btCollisionShape;
class btDefaultCollisionConfiguration;
class btDiscreteDynamicsWorld;
class btRigidBody;
class btSequentialImpulseConstraintSolver;

namespace graspldm_ros::sim {

/// Physics and rendering settings of a SimWorld. Defaults: VGN's 240 Hz step, Bullet contact
/// settings tuned for small (2–12 cm, 10–60 g) objects resting in clutter.
struct SimWorldOptions {
  double time_step = 1.0 / 240.0;  ///< s, one Bullet step (step() subdivides into these)
  int solver_iterations = 50;      ///< sequential-impulse iterations per step (stacking needs > 10)
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};
  double table_height = 0.0;    ///< z of the table plane
  double table_friction = 1.0;  ///< Bullet multiplies it with the object's friction
  /// Rolling / spinning friction of objects (Bullet's torque-like coefficients, m). Without
  /// them a sphere on a flat table never stops rolling and a pile never comes to rest.
  double rolling_friction = 0.001;
  double spinning_friction = 0.002;
  double restitution = 0.0;
  double linear_damping = 0.05;  ///< Bullet fraction per second; air-drag stand-in
  double angular_damping = 0.1;
  /// Bullet puts a body to sleep (velocity zeroed, no integration) after it has been slower
  /// than these for 2 s; contact with a moving body or removeObject() wakes it again.
  /// Bullet's defaults (0.8 m/s, 1 rad/s) would freeze sliding objects in mid-motion.
  double sleep_linear_velocity = 0.005;  ///< m/s
  double sleep_angular_velocity = 0.05;  ///< rad/s
  CollisionShapeOptions collision;       ///< mesh → convex pieces (sim/collision_shapes.h)
  BulletShapeOptions bullet_shape;       ///< margin, polyhedral contact features
  RenderOptions render;                  ///< z_near / z_far of the depth camera
  SceneOptions scene;                    ///< workspace and scene procedure (sim/scene_builder.h)
  /// Objects reset() draws from; empty = makeObjectSet() (the built-in primitives).
  std::vector<ObjectSpec> object_set;

  /// Throws std::invalid_argument naming the first bad value.
  void validate() const;
};

/// A pose of one object, as reported to ROS (tf) and the renderer.
struct ObjectPose {
  int id = 0;
  std::string name;                                        ///< "object_<id>"
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< mesh frame in the world
};

/// Read-only facts about an object in the world.
struct SimObject {
  int id = 0;        ///< ≥ 1; also its instance-mask value
  std::string name;  ///< "object_<id>"
  std::string type;  ///< ObjectSpec::type
  std::shared_ptr<const core::Mesh> mesh;
  std::shared_ptr<const ObjectGeometry> geometry;
  double mass = 0.0;  ///< kg
  double friction = 0.0;
  btRigidBody* body = nullptr;  ///< owned by the world; see the hooks above
};

class SimWorld {
 public:
  /// An empty world (table only). Computes the collision geometry of every object kind up front
  /// (see collision_shapes.h: HACD for a concave mesh takes up to ~1 s). Throws
  /// std::invalid_argument for invalid options and CollisionShapeError for an unusable mesh.
  explicit SimWorld(SimWorldOptions options = {});
  ~SimWorld();
  SimWorld(const SimWorld&) = delete;
  SimWorld& operator=(const SimWorld&) = delete;

  const SimWorldOptions& options() const { return options_; }
  const Workspace& workspace() const { return options_.scene.workspace; }
  /// The object kinds reset() draws from (options().object_set or the built-in set).
  const std::vector<ObjectSpec>& objectSet() const { return object_set_; }

  // ---- scenes ----

  /// Rebuilds the world with a new scene (buildScene() with this world's object set and scene
  /// options): objects have settled when it returns. Throws std::invalid_argument for an unknown
  /// scene type (the message lists the valid ones) or a count outside [1, kMaxSceneObjects];
  /// the world is then left as it was.
  SceneReport reset(SceneType type, std::uint32_t seed, int count);
  SceneReport reset(const std::string& scene_type, std::uint32_t seed, int count);

  /// Removes every object and rebuilds an empty Bullet world with the table (see the hooks note).
  void clear();

  // ---- objects ----

  /// Adds a dynamic object of kind `spec` with its mesh frame at `world_from_mesh`, at rest.
  /// Returns its name "object_<id>", ids counting up from 1 since the last clear().
  /// Collision geometry comes from objectGeometry() (cached) and the Bullet shape is shared by
  /// all objects of the same mesh and density. Throws CollisionShapeError for an unusable mesh
  /// and std::invalid_argument for a non-finite pose.
  std::string addObject(const ObjectSpec& spec, const Eigen::Isometry3d& world_from_mesh);

  /// Removes an object (e.g. after a successful pick) and wakes the others, so anything that was
  /// resting on it falls. Throws std::invalid_argument("unknown object '<name>'; the world has
  /// object_1, object_3") for a name that is not in the world.
  void removeObject(const std::string& name);

  bool hasObject(const std::string& name) const;
  std::size_t numObjects() const { return objects_.size(); }
  std::vector<std::string> objectNames() const;  ///< in placement (id) order
  /// Facts about one object; the reference is valid until that object is removed or the world
  /// cleared. Throws like removeObject().
  const SimObject& object(const std::string& name) const;
  /// Every object's current pose, in id order.
  std::vector<ObjectPose> objectPoses() const;
  Eigen::Isometry3d objectPose(const std::string& name) const;  ///< throws like removeObject()

  /// Would an object of kind `spec` at `world_from_mesh` come closer than `clearance` (m; 0 =
  /// touch, negative = allowed overlap) to any object already in the world? The candidate is not
  /// added. (The packed-scene rejection test; the table and walls are ignored.)
  bool wouldTouchObjects(const ObjectSpec& spec, const Eigen::Isometry3d& world_from_mesh,
                         double clearance = 0.0);

  /// Static box obstacle (e.g. the pile's walls): half extents and pose in the world. Returns a
  /// handle for removeStaticBox(). Removed by clear().
  int addStaticBox(const Eigen::Vector3d& half_extents, const Eigen::Isometry3d& pose,
                   double friction = 0.5);
  void removeStaticBox(int handle);  ///< unknown handles are ignored

  // ---- time ----

  /// Advances the simulation by `dt` seconds in fixed steps of options().time_step; the
  /// remainder is carried to the next call, so many small calls add up to the same steps as one
  /// big one. Returns the number of steps taken. Throws std::invalid_argument for dt < 0 or NaN.
  int step(double dt);
  /// Exactly `n` fixed steps (the remainder carried by step() is kept).
  void stepFixed(int n);
  /// Simulated seconds since the last clear() (steps × time_step).
  double simTime() const { return static_cast<double>(steps_) * options_.time_step; }
  /// True when every object is slower than the given speeds (or asleep).
  bool atRest(double linear_velocity, double angular_velocity) const;

  // ---- camera ----

  /// Renders the table and every object at its current pose. depth: CV_32FC1 metres (NaN = no
  /// surface); mask (optional): CV_32SC1 object id, 0 for the table / background. See
  /// DepthRenderer::render for the exact conventions. Reuses the renderer while the intrinsics
  /// stay the same. Throws std::invalid_argument for invalid intrinsics.
  void renderDepth(const Eigen::Isometry3d& camera_from_world, const CameraIntrinsics& intrinsics,
                   cv::Mat& depth, cv::Mat* mask = nullptr);

  // ---- hooks (see the top of this file) ----

  btDiscreteDynamicsWorld& dynamicsWorld() { return *world_; }
  /// The object's body, or nullptr for a name not in the world.
  btRigidBody* body(const std::string& name);
  /// The table's static body (a btStaticPlaneShape at z = table_height).
  btRigidBody* tableBody();
  /// Object id of a body of this world (an object: ≥ 1), 0 for the table, walls and anything else.
  static int objectIdOf(const btCollisionObject* object);
  std::uint64_t generation() const { return generation_; }

 private:
  struct Entry;
  struct SharedShape;

  std::shared_ptr<SharedShape> shapeFor(const ObjectSpec& spec);
  void destroyWorld();
  void createWorld();
  Entry& entry(const std::string& name);
  const Entry& entry(const std::string& name) const;
  std::string unknownObjectMessage(const std::string& name) const;

  SimWorldOptions options_;
  std::vector<ObjectSpec> object_set_;

  std::unique_ptr<btDefaultCollisionConfiguration> collision_config_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btBroadphaseInterface> broadphase_;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver_;
  std::unique_ptr<btDiscreteDynamicsWorld> world_;
  std::unique_ptr<btCollisionShape> table_shape_;
  std::unique_ptr<btRigidBody> table_body_;

  std::vector<std::unique_ptr<Entry>> objects_;  ///< in id order
  struct StaticBox;
  std::map<int, std::unique_ptr<StaticBox>> static_boxes_;
  int next_static_handle_ = 1;
  int next_id_ = 1;
  std::int64_t steps_ = 0;
  double step_remainder_ = 0.0;
  std::uint64_t generation_ = 0;

  /// Bullet shapes by (geometry, density): objects of one kind share a shape.
  std::map<std::pair<const ObjectGeometry*, double>, std::shared_ptr<SharedShape>> shape_cache_;

  std::unique_ptr<DepthRenderer> renderer_;
  std::vector<SceneMesh> render_scene_;  ///< table + objects, poses refreshed per render
};

}  // namespace graspldm_ros::sim

// Clutter scenes for the simulated world: the objects that can appear, the scene types of the
// VGN / GIGA clutter-removal benchmark (docs/simulation.md), and the seeded procedure that places
// and settles them in a SimWorld.
//
// Why a separate piece: the scene procedure is what makes results comparable with the published
// numbers (workspace, object count, drop height, rejection rule), so it is written once, seeded,
// and unit-tested without ROS; SimWorld only owns the physics and the rendering.
//
// Conventions (VGN / GIGA): the world frame is z up with the table surface at z = 0; the
// workspace is a cube of side `size` (0.30 m) standing on the table with its lower corner at
// `origin` (default the world origin), so it spans x, y ∈ [0, 0.3] and z ∈ [0, 0.3].
//   single  one object, set down (below) with random yaw, near the workspace centre (our
//           addition: VGN has no single-object scene; it is the simplest case for perception and
//           grasp tests);
//   packed  objects set down with random yaw at random xy in the inner workspace
//           [margin, size − margin]² (VGN: 0.08 … 0.22 m), 2 mm above the table; a candidate that
//           touches an already placed object is rejected; up to `max_placement_tries` candidates
//           per object (VGN stops after 12 candidates in total; per object is what the project
//           asked for and keeps the object count close to the request); each accepted object
//           settles before the next is tried;
//   pile    a box of four walls around the workspace; each object dropped with uniformly random
//           orientation from 0.2 m (its centre of mass) at xy ∈ [size/3, 2·size/3]², settling
//           for up to 1 s before the next; then the walls are removed and everything settles.
// "Set down" (single, packed): upright (the mesh's z up, as VGN) when that is one of the object's
// resting poses (sim/resting_poses.h), otherwise in a resting pose drawn by its probability with
// one more number from the scene's generator (ObjectSpec::resting overrides). Every built-in
// primitive is stable upright, so their scenes draw exactly what they drew before.
// After every settle, objects whose centre of mass left the workspace (x or y outside
// [0, size], or higher than size) are removed and reported, and the rest settle again (VGN's
// remove_and_wait).
//
// Determinism: a scene depends only on (type, seed, count, options, object set). Random numbers
// come from std::mt19937 seeded with `seed`, turned into doubles by our own exact arithmetic
// (not std::uniform_real_distribution, whose output is implementation-defined), and the Bullet
// world is rebuilt from scratch for every scene, so the same inputs give bit-identical poses on
// the same build.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "graspldm_ros/core/mesh.h"

namespace graspldm_ros::sim {

class SimWorld;

// ---- objects ----------------------------------------------------------------------------------

/// How a packed or single scene sets an object down (its resting pose, sim/resting_poses.h).
enum class RestingMode {
  kAuto,     ///< the mesh's own upright when that is a resting pose, else one drawn by probability
  kUpright,  ///< always the mesh's own upright (z up), stable or not
  kAny,      ///< always a resting pose drawn by probability (seeded)
};

/// "auto", "upright", "any" (in enum order).
const std::vector<std::string>& restingModeNames();
/// Exact name → mode; throws std::invalid_argument naming the valid names.
RestingMode parseRestingMode(const std::string& name);

/// One kind of object that a scene may contain. The mesh is shared (scenes place many copies).
struct ObjectSpec {
  std::string type;                        ///< e.g. "box_cube" or a mesh file's stem
  std::shared_ptr<const core::Mesh> mesh;  ///< metres, its own frame (z up = "upright")
  double density = 150.0;                  ///< kg/m³ (ACRONYM's value)
  double friction = 0.75;                  ///< Coulomb coefficient (Bullet multiplies pairs)
  RestingMode resting = RestingMode::kAuto;
  /// What loading did to the file's mesh and what remains, one line naming the file, e.g.
  /// "YcbX.obj: filled 1 hole (12 edges): closed now"; empty when the mesh needed nothing.
  std::string note;

  /// An object from a mesh file (OBJ / STL / PLY, anything core::Mesh::load reads) with
  /// `scale` mesh units → metres, repaired by core::repairMesh (welds, degenerate faces,
  /// debris, orientation, small holes; with `scale` 1 a mesh larger than 2 m is taken as
  /// millimetres). When anything was repaired or remains wrong, `note` says so and the same
  /// line goes to std::cerr ("warning: <note>"), once per load: the loaders are called by
  /// tools and nodes whose users own the file. `type` defaults to the file's stem.
  /// Throws core::MeshError for a missing or unreadable file, or one with no usable triangle
  /// (the message names the file).
  static ObjectSpec fromFile(const std::string& path, double scale = 1.0, std::string type = "",
                             double density = 150.0, double friction = 0.75);
};

/// A primitive solid for the built-in object set, sized by the full extents of its bounding box
/// in its own frame (cylinders stand along z, x extent = diameter; spheres use x).
struct PrimitiveObject {
  enum class Shape { kBox, kCylinder, kSphere };
  std::string type;
  Shape shape = Shape::kBox;
  Eigen::Vector3d size = Eigen::Vector3d::Constant(0.05);  ///< m

  /// Closed mesh centred at the origin (core::mesh_primitives). Throws std::invalid_argument for
  /// a non-positive or non-finite size.
  core::Mesh mesh() const;
};

/// The default primitive list: boxes, cylinders and spheres of graspable sizes for the Panda's
/// 8 cm opening (every object has a horizontal extent ≤ 7 cm, heights 3–12 cm). A later object
/// library replaces this list, it does not change the code that uses it.
const std::vector<PrimitiveObject>& builtinPrimitives();

/// ObjectSpecs for a primitive list (builtinPrimitives() by default).
std::vector<ObjectSpec> makeObjectSet(
    const std::vector<PrimitiveObject>& primitives = builtinPrimitives(), double density = 150.0,
    double friction = 0.75);

// ---- scene types and options ------------------------------------------------------------------

enum class SceneType { kSingle, kPacked, kPile };

/// {"single", "packed", "pile"}, in enum order.
const std::vector<std::string>& sceneTypeNames();
/// Exact, lower-case name → type. Throws std::invalid_argument naming the valid names.
SceneType parseSceneType(const std::string& name);
std::string toString(SceneType type);

/// Most objects a scene may ask for (VGN uses 5; more does not fit the 0.3 m workspace).
constexpr int kMaxSceneObjects = 20;

/// The workspace cube.
struct Workspace {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< lower corner, on the table
  double size = 0.30;                                ///< m
  Eigen::Vector3d centre() const { return origin + Eigen::Vector3d::Constant(0.5 * size); }
  /// True when `p` lies in the workspace's xy square and not above its top (VGN's test).
  bool contains(const Eigen::Vector3d& p) const;
};

/// Parameters of the scene procedure; the defaults are VGN / GIGA's.
struct SceneOptions {
  Workspace workspace;
  /// single: the object's centre is placed within ± this of the workspace centre (x and y).
  double single_offset = 0.02;
  /// packed: candidate xy drawn in [origin + margin, origin + size − margin] (VGN 0.08).
  double packed_margin = 0.08;
  /// packed: candidates per object before the object is given up.
  int max_placement_tries = 12;
  /// packed: the lowest vertex starts this high above the table (VGN 2 mm).
  double packed_lift = 0.002;
  /// packed: a candidate closer than this to a placed object (m; ≤ 0 = touching) is rejected.
  double packed_clearance = 0.0;
  /// pile: drop height of the centre of mass above the table (VGN 0.2 m).
  double pile_drop_height = 0.2;
  /// pile: wall height and thickness of the box around the workspace.
  double pile_wall_height = 0.30;
  double pile_wall_thickness = 0.02;
  /// pile: settling time allowed after each drop (VGN 1 s).
  double pile_drop_timeout = 1.0;
  /// Settling time allowed after the last placement / after removing the walls (VGN 2 s).
  double settle_timeout = 2.0;
  /// Everything counts as at rest when every object's speed is below these (VGN: 0.01 m/s on
  /// the linear velocity only; the angular limit also catches a rolling sphere or a rocking
  /// cylinder).
  double rest_linear_velocity = 0.01;  ///< m/s
  double rest_angular_velocity = 0.2;  ///< rad/s
  /// The rest test runs every `rest_check_interval` of simulated time (VGN: 60 steps = 0.25 s).
  double rest_check_interval = 0.25;

  /// Throws std::invalid_argument naming the first bad value.
  void validate() const;
};

/// An object that left the workspace while the scene was built.
struct RemovedObject {
  std::string name;  ///< "object_<id>"
  std::string type;  ///< ObjectSpec::type
  Eigen::Isometry3d pose =
      Eigen::Isometry3d::Identity();  ///< mesh frame in the world, when removed
  std::string reason;  ///< e.g. "centre of mass (0.31, 0.12, 0.02) outside the workspace"
};

/// What buildScene() did.
struct SceneReport {
  SceneType type = SceneType::kPacked;
  std::uint32_t seed = 0;
  int requested = 0;                      ///< objects asked for (1 for single)
  std::vector<std::string> object_names;  ///< objects in the world at the end, in placement order
  std::vector<RemovedObject> removed;     ///< fell out of the workspace
  int placement_failures = 0;   ///< packed: objects with no free spot in max_placement_tries
  int candidates_rejected = 0;  ///< packed: candidates that touched a placed object
  bool settled = true;          ///< false when a settle hit its time limit while moving
  double sim_time = 0.0;        ///< simulated seconds spent settling
  double wall_time = 0.0;       ///< seconds the whole build took

  /// One line, e.g. "packed seed 3: 5 objects (0 removed, 2 candidates rejected), settled in
  /// 3.25 s simulated / 0.21 s wall".
  std::string summary() const;
};

/// Builds a scene into `world`: world.clear() first (a fresh Bullet world), then places and
/// settles objects drawn uniformly from `object_set` as described at the top of this file.
/// `count` must be in [1, kMaxSceneObjects] for every type; "single" places one object whatever
/// the count. Throws std::invalid_argument (with the offending value in the message) for a bad
/// count, an empty object set, invalid options or a workspace origin off the table; all of that
/// is checked before the world is touched, so the world is then left as it was.
SceneReport buildScene(SimWorld& world, SceneType type, std::uint32_t seed, int count,
                       const std::vector<ObjectSpec>& object_set, const SceneOptions& options = {});

}  // namespace graspldm_ros::sim

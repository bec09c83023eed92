#include "graspldm_ros/sim/scene_builder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "graspldm_ros/core/mesh_primitives.h"
#include "graspldm_ros/core/mesh_repair.h"
#include "graspldm_ros/sim/resting_poses.h"
#include "graspldm_ros/sim/sim_world.h"

namespace graspldm_ros::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// Random numbers with a fully specified mapping from the std::mt19937 stream (whose output is
/// fixed by the standard) to doubles, so a seed means the same scene with any standard library.
class SceneRng {
 public:
  explicit SceneRng(std::uint32_t seed) : engine_(seed) {}

  /// Uniform in [0, 1) with 53 random bits (two 32-bit draws, as in genrand_res53).
  double uniform01() {
    const std::uint64_t a = engine_() >> 5;  // 27 bits
    const std::uint64_t b = engine_() >> 6;  // 26 bits
    return (static_cast<double>(a) * 67108864.0 + static_cast<double>(b)) / 9007199254740992.0;
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform01(); }
  std::size_t index(std::size_t n) {
    return std::min(n - 1, static_cast<std::size_t>(uniform01() * static_cast<double>(n)));
  }
  /// Uniformly distributed rotation (Shoemake's subgroup algorithm, three uniforms).
  Eigen::Quaterniond rotation() {
    const double u1 = uniform01();
    const double u2 = uniform01();
    const double u3 = uniform01();
    const double a = std::sqrt(1.0 - u1);
    const double b = std::sqrt(u1);
    return Eigen::Quaterniond(b * std::cos(2.0 * kPi * u3), a * std::sin(2.0 * kPi * u2),
                              a * std::cos(2.0 * kPi * u2), b * std::sin(2.0 * kPi * u3));
  }

 private:
  std::mt19937 engine_;
};

void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument("SceneOptions: " + message);
}

std::string formatVector(const Eigen::Vector3d& v) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(3) << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return os.str();
}

/// Centre of mass of a mesh in its frame: exact for a closed mesh, the vertex centroid otherwise.
Eigen::Vector3d meshCom(const core::Mesh& mesh) {
  if (mesh.check().closed) return mesh.centerOfMass();
  return mesh.vertices().rowwise().mean();
}

/// How one kind of object is set down: upright, or one of its resting poses (mesh → world
/// rotations) drawn by the cumulative probabilities.
struct Placement {
  bool upright = true;
  std::vector<Eigen::Matrix3d> rotations;
  std::vector<double> cumulative;
};

Placement placementFor(const ObjectSpec& spec) {
  Placement placement;
  if (spec.resting == RestingMode::kUpright) return placement;
  RestingAnalysis analysis;
  try {
    analysis = restingPoses(*spec.mesh);
  } catch (const std::exception&) {
    return placement;  // flat or degenerate hull: no resting poses to choose from
  }
  if (analysis.poses.empty() || (spec.resting == RestingMode::kAuto && analysis.upright >= 0)) {
    return placement;
  }
  placement.upright = false;
  double total = 0.0;
  for (const RestingPose& pose : analysis.poses) {
    placement.rotations.push_back(pose.pose.linear());
    total += pose.probability;
    placement.cumulative.push_back(total);
  }
  return placement;
}

/// The scene procedure, one object set and one world.
class Builder {
 public:
  Builder(SimWorld& world, const std::vector<ObjectSpec>& set, const SceneOptions& options,
          SceneReport& report, std::uint32_t seed)
      : world_(world),
        set_(set),
        opt_(options),
        ws_(options.workspace),
        report_(report),
        rng_(seed) {
    coms_.reserve(set.size());
    for (const ObjectSpec& spec : set) {
      coms_.push_back(meshCom(*spec.mesh));
      placements_.push_back(placementFor(spec));
    }
  }

  void single() {
    const std::size_t k = rng_.index(set_.size());
    const Eigen::Vector3d c = ws_.centre();
    const double x = rng_.uniform(c.x() - opt_.single_offset, c.x() + opt_.single_offset);
    const double y = rng_.uniform(c.y() - opt_.single_offset, c.y() + opt_.single_offset);
    const double yaw = rng_.uniform(0.0, 2.0 * kPi);
    world_.addObject(set_[k], setDown(k, x, y, yaw));
    report_.settled = removeAndWait();
  }

  void packed(int count) {
    const double lo_x = ws_.origin.x() + opt_.packed_margin;
    const double lo_y = ws_.origin.y() + opt_.packed_margin;
    const double hi_x = ws_.origin.x() + ws_.size - opt_.packed_margin;
    const double hi_y = ws_.origin.y() + ws_.size - opt_.packed_margin;
    bool settled = true;
    for (int n = 0; n < count; ++n) {
      bool placed = false;
      for (int attempt = 0; attempt < opt_.max_placement_tries && !placed; ++attempt) {
        const std::size_t k = rng_.index(set_.size());
        const double x = rng_.uniform(lo_x, hi_x);
        const double y = rng_.uniform(lo_y, hi_y);
        const double yaw = rng_.uniform(0.0, 2.0 * kPi);
        const Eigen::Isometry3d pose = setDown(k, x, y, yaw);
        if (world_.wouldTouchObjects(set_[k], pose, opt_.packed_clearance)) {
          ++report_.candidates_rejected;
          continue;
        }
        world_.addObject(set_[k], pose);
        placed = true;
        settled = removeAndWait();
      }
      if (!placed) ++report_.placement_failures;
    }
    report_.settled = settled;
  }

  void pile(int count) {
    const double t = opt_.pile_wall_thickness;
    const double h = opt_.pile_wall_height;
    const double s = ws_.size;
    const Eigen::Vector3d o = ws_.origin;
    std::vector<int> walls;
    // Inner faces on the workspace boundary; the walls overlap at the corners.
    const Eigen::Vector3d x_half(0.5 * t, 0.5 * s + t, 0.5 * h);
    const Eigen::Vector3d y_half(0.5 * s + t, 0.5 * t, 0.5 * h);
    const double zc = o.z() + 0.5 * h;
    walls.push_back(world_.addStaticBox(
        x_half, Eigen::Isometry3d(Eigen::Translation3d(o.x() - 0.5 * t, o.y() + 0.5 * s, zc))));
    walls.push_back(world_.addStaticBox(
        x_half, Eigen::Isometry3d(Eigen::Translation3d(o.x() + s + 0.5 * t, o.y() + 0.5 * s, zc))));
    walls.push_back(world_.addStaticBox(
        y_half, Eigen::Isometry3d(Eigen::Translation3d(o.x() + 0.5 * s, o.y() - 0.5 * t, zc))));
    walls.push_back(world_.addStaticBox(
        y_half, Eigen::Isometry3d(Eigen::Translation3d(o.x() + 0.5 * s, o.y() + s + 0.5 * t, zc))));

    for (int n = 0; n < count; ++n) {
      const std::size_t k = rng_.index(set_.size());
      const Eigen::Quaterniond q = rng_.rotation();
      const double x = rng_.uniform(o.x() + s / 3.0, o.x() + 2.0 * s / 3.0);
      const double y = rng_.uniform(o.y() + s / 3.0, o.y() + 2.0 * s / 3.0);
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear() = q.toRotationMatrix();
      pose.translation() =
          Eigen::Vector3d(x, y, o.z() + opt_.pile_drop_height) - pose.linear() * coms_[k];
      // A pile taller than the drop height would make the new object start inside another one
      // (and Bullet would fling them apart): start it higher instead.
      for (int lift = 0; lift < 10 && world_.wouldTouchObjects(set_[k], pose, 0.0); ++lift) {
        pose.translation().z() += 0.05;
      }
      world_.addObject(set_[k], pose);
      settle(opt_.pile_drop_timeout);
    }
    for (int wall : walls) world_.removeStaticBox(wall);
    report_.settled = removeAndWait();
  }

 private:
  /// Upright (mesh z up) or in a resting pose drawn now, with yaw about z, centre of mass above
  /// (x, y), lowest vertex packed_lift above the table. Upright draws nothing more, so sets
  /// whose objects all stand upright draw the numbers they always drew.
  Eigen::Isometry3d setDown(std::size_t k, double x, double y, double yaw) {
    const Placement& placement = placements_[k];
    Eigen::Matrix3d rest = Eigen::Matrix3d::Identity();
    if (!placement.upright) {
      const double u = rng_.uniform01() * placement.cumulative.back();
      std::size_t i = 0;
      while (i + 1 < placement.cumulative.size() && placement.cumulative[i] <= u) ++i;
      rest = placement.rotations[i];
    }
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * rest;
    const Eigen::Vector3d com = pose.linear() * coms_[k];
    const double min_z = placement.upright
                             ? set_[k].mesh->vertices().row(2).minCoeff()
                             : (pose.linear() * set_[k].mesh->vertices()).row(2).minCoeff();
    pose.translation() =
        Eigen::Vector3d(x - com.x(), y - com.y(), ws_.origin.z() - min_z + opt_.packed_lift);
    return pose;
  }

  /// Steps until everything is at rest (checked every rest_check_interval) or `timeout`
  /// simulated seconds have passed. True when at rest.
  bool settle(double timeout) {
    const double dt = world_.options().time_step;
    const int per_check = std::max(1, static_cast<int>(std::lround(opt_.rest_check_interval / dt)));
    const int max_steps = std::max(1, static_cast<int>(std::lround(timeout / dt)));
    for (int done = 0; done < max_steps;) {
      const int n = std::min(per_check, max_steps - done);
      world_.stepFixed(n);
      done += n;
      report_.sim_time += n * dt;
      if (world_.atRest(opt_.rest_linear_velocity, opt_.rest_angular_velocity)) return true;
    }
    return false;
  }

  /// VGN's remove_and_wait: settle, drop objects that left the workspace, repeat until none does.
  bool removeAndWait() {
    for (;;) {
      const bool rest = settle(opt_.settle_timeout);
      if (!removeOutside()) return rest;
    }
  }

  bool removeOutside() {
    bool removed = false;
    for (const ObjectPose& p : world_.objectPoses()) {
      const SimObject& info = world_.object(p.name);
      const Eigen::Vector3d com = p.pose * info.geometry->com;
      if (ws_.contains(com)) continue;
      RemovedObject r;
      r.name = p.name;
      r.type = info.type;
      r.pose = p.pose;
      r.reason = "centre of mass " + formatVector(com) + " outside the workspace";
      report_.removed.push_back(r);
      world_.removeObject(p.name);
      removed = true;
    }
    return removed;
  }

  SimWorld& world_;
  const std::vector<ObjectSpec>& set_;
  const SceneOptions& opt_;
  const Workspace& ws_;
  SceneReport& report_;
  SceneRng rng_;
  std::vector<Eigen::Vector3d> coms_;  ///< per object kind, mesh frame
  std::vector<Placement> placements_;  ///< per object kind
};

/// The enum value whose name (in `names`, in the enum's order) is `name`; otherwise an error
/// listing the valid names.
template <typename Enum>
Enum parseNamed(const std::vector<std::string>& names, const std::string& name, const char* what) {
  std::string valid;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<Enum>(i);
    valid += (i ? ", " : "") + names[i];
  }
  throw std::invalid_argument("unknown " + std::string(what) + " '" + name + "' (valid: " + valid +
                              ")");
}

}  // namespace

// ---- objects ----------------------------------------------------------------------------------

const std::vector<std::string>& restingModeNames() {
  static const std::vector<std::string> kNames = {"auto", "upright", "any"};
  return kNames;
}

RestingMode parseRestingMode(const std::string& name) {
  return parseNamed<RestingMode>(restingModeNames(), name, "resting mode");
}

ObjectSpec ObjectSpec::fromFile(const std::string& path, double scale, std::string type,
                                double density, double friction) {
  ObjectSpec spec;
  core::MeshRepairOptions repair;
  // A scale the caller gave is meant; only the default 1 may be a millimetre file.
  repair.unit_policy = scale == 1.0 ? core::UnitPolicy::kAuto : core::UnitPolicy::kKeep;
  core::MeshRepairResult repaired;
  try {
    repaired = core::repairMesh(core::Mesh::load(path, scale), repair);
  } catch (const core::MeshError& e) {
    const std::string what = e.what();
    if (what.rfind("unusable mesh", 0) != 0) throw;
    throw core::MeshError("mesh file '" + path +
                          "' is unusable: " + what.substr(std::string("unusable mesh: ").size()));
  }
  const std::string summary = repaired.summary();
  if (!summary.empty()) {
    spec.note = std::filesystem::path(path).filename().string() + ": " + summary;
    std::cerr << "warning: " << spec.note << "\n";
  }
  spec.mesh = std::make_shared<const core::Mesh>(std::move(repaired.mesh));
  spec.type = type.empty() ? std::filesystem::path(path).stem().string() : std::move(type);
  spec.density = density;
  spec.friction = friction;
  return spec;
}

core::Mesh PrimitiveObject::mesh() const {
  if (!size.allFinite() || !(size.array() > 0.0).all()) {
    throw std::invalid_argument("PrimitiveObject '" + type + "': size must be positive and finite");
  }
  switch (shape) {
    case Shape::kBox:
      return core::makeBox(0.5 * size, 1);
    case Shape::kCylinder:
      return core::makeCylinder(0.5 * size.x(), size.z(), 32, 1);
    case Shape::kSphere:
      return core::makeIcosphere(0.5 * size.x(), 2);
  }
  throw std::invalid_argument("PrimitiveObject '" + type + "': unknown shape");
}

const std::vector<PrimitiveObject>& builtinPrimitives() {
  using S = PrimitiveObject::Shape;
  // Sizes are full extents (m). Each fits the Panda's 8 cm opening across at least one
  // horizontal axis with a centimetre to spare, and stands stably enough to be "packed".
  static const std::vector<PrimitiveObject> kSet = {
      {"box_cube", S::kBox, {0.05, 0.05, 0.05}},
      {"box_tall", S::kBox, {0.04, 0.06, 0.10}},
      {"box_flat", S::kBox, {0.07, 0.05, 0.03}},
      {"box_bar", S::kBox, {0.03, 0.03, 0.12}},
      {"cylinder_can", S::kCylinder, {0.06, 0.06, 0.09}},
      {"cylinder_thin", S::kCylinder, {0.03, 0.03, 0.10}},
      {"cylinder_puck", S::kCylinder, {0.07, 0.07, 0.03}},
      {"sphere_ball", S::kSphere, {0.06, 0.06, 0.06}},
  };
  return kSet;
}

std::vector<ObjectSpec> makeObjectSet(const std::vector<PrimitiveObject>& primitives,
                                      double density, double friction) {
  std::vector<ObjectSpec> set;
  set.reserve(primitives.size());
  for (const PrimitiveObject& p : primitives) {
    ObjectSpec spec;
    spec.type = p.type;
    spec.mesh = std::make_shared<const core::Mesh>(p.mesh());
    spec.density = density;
    spec.friction = friction;
    set.push_back(std::move(spec));
  }
  return set;
}

// ---- scene types ------------------------------------------------------------------------------

const std::vector<std::string>& sceneTypeNames() {
  static const std::vector<std::string> kNames = {"single", "packed", "pile"};
  return kNames;
}

SceneType parseSceneType(const std::string& name) {
  return parseNamed<SceneType>(sceneTypeNames(), name, "scene type");
}

std::string toString(SceneType type) { return sceneTypeNames().at(static_cast<std::size_t>(type)); }

bool Workspace::contains(const Eigen::Vector3d& p) const {
  // z: not above the cube, and not (numerically) through the table.
  return p.x() >= origin.x() && p.x() <= origin.x() + size && p.y() >= origin.y() &&
         p.y() <= origin.y() + size && p.z() >= origin.z() - 0.01 && p.z() <= origin.z() + size;
}

void SceneOptions::validate() const {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  const auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  require(workspace.origin.allFinite(), "workspace.origin must be finite");
  require(positive(workspace.size), "workspace.size must be positive");
  require(non_negative(single_offset) && single_offset < 0.5 * workspace.size,
          "single_offset must be in [0, size / 2)");
  require(non_negative(packed_margin) && packed_margin < 0.5 * workspace.size,
          "packed_margin must be in [0, size / 2)");
  require(max_placement_tries >= 1, "max_placement_tries must be >= 1");
  require(non_negative(packed_lift), "packed_lift must be >= 0");
  require(std::isfinite(packed_clearance), "packed_clearance must be finite");
  require(positive(pile_drop_height), "pile_drop_height must be positive");
  require(positive(pile_wall_height), "pile_wall_height must be positive");
  require(positive(pile_wall_thickness), "pile_wall_thickness must be positive");
  require(positive(pile_drop_timeout), "pile_drop_timeout must be positive");
  require(positive(settle_timeout), "settle_timeout must be positive");
  require(positive(rest_linear_velocity), "rest_linear_velocity must be positive");
  require(positive(rest_angular_velocity), "rest_angular_velocity must be positive");
  require(positive(rest_check_interval), "rest_check_interval must be positive");
}

std::string SceneReport::summary() const {
  std::ostringstream os;
  os << toString(type) << " seed " << seed << ": " << object_names.size() << " of " << requested
     << " objects (" << removed.size() << " removed";
  if (type == SceneType::kPacked) {
    os << ", " << candidates_rejected << " candidates rejected, " << placement_failures
       << " not placed";
  }
  os << "), " << (settled ? "settled" : "still moving") << " after " << std::fixed
     << std::setprecision(2) << sim_time << " s simulated / " << wall_time << " s wall";
  return os.str();
}

SceneReport buildScene(SimWorld& world, SceneType type, std::uint32_t seed, int count,
                       const std::vector<ObjectSpec>& object_set, const SceneOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  // Validate everything before touching the world.
  if (count < 1 || count > kMaxSceneObjects) {
    throw std::invalid_argument("scene object count must be in [1, " +
                                std::to_string(kMaxSceneObjects) + "], got " +
                                std::to_string(count));
  }
  if (object_set.empty()) throw std::invalid_argument("buildScene: the object set is empty");
  for (const ObjectSpec& spec : object_set) {
    if (!spec.mesh || spec.mesh->empty()) {
      throw std::invalid_argument("buildScene: object '" + spec.type + "' has no mesh");
    }
  }
  options.validate();
  if (std::abs(options.workspace.origin.z() - world.options().table_height) > 1e-9) {
    throw std::invalid_argument(
        "buildScene: the workspace origin (z = " + std::to_string(options.workspace.origin.z()) +
        ") must lie on the table (z = " + std::to_string(world.options().table_height) + ")");
  }
  if (static_cast<int>(type) < 0 || static_cast<int>(type) > static_cast<int>(SceneType::kPile)) {
    throw std::invalid_argument("buildScene: unknown scene type");
  }

  world.clear();
  SceneReport report;
  report.type = type;
  report.seed = seed;
  report.requested = type == SceneType::kSingle ? 1 : count;
  Builder builder(world, object_set, options, report, seed);
  switch (type) {
    case SceneType::kSingle:
      builder.single();
      break;
    case SceneType::kPacked:
      builder.packed(count);
      break;
    case SceneType::kPile:
      builder.pile(count);
      break;
  }
  report.object_names = world.objectNames();
  report.wall_time =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace graspldm_ros::sim

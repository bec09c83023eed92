// inspect_assets: loads the gripper models and an ACRONYM grasp file through the core libraries
// and prints what they contain, checking the file's object properties against its mesh; or
// diagnoses one mesh file (core::diagnose: holes, pieces, flipped faces, units), says what the
// repair on load (core::repairMesh, as object sets load meshes) does to it, lists the
// repaired mesh's resting poses on a table (sim::restingPoses) and, with --collision, its
// collision geometry (from the shared shape cache, sim/shape_cache.h, or computed into it); or
// reports on / clears that cache.
//
//   inspect_assets --urdf-dir DIR --acronym FILE.h5 [--mesh-root DIR] [--grippers panda,widowx]
//   inspect_assets --mesh FILE [--scale S] [--collision [--shape-cache-dir DIR]]
//   inspect_assets --shape-cache [--clear] [--shape-cache-dir DIR]
//   (`inspect_assets --help` describes the options)
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/core/grasp.h"
#include "graspldm_ros/core/gripper_mapping.h"
#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/core/mesh.h"
#include "graspldm_ros/core/mesh_diagnosis.h"
#include "graspldm_ros/core/mesh_repair.h"
#include "graspldm_ros/data/acronym_file.h"
#include "graspldm_ros/sim/collision_shapes.h"
#include "graspldm_ros/sim/grasp_trial.h"
#include "graspldm_ros/sim/resting_poses.h"
#include "graspldm_ros/sim/shape_cache.h"

namespace cli = graspldm_ros::core::cli;

namespace gc = graspldm_ros::core;
namespace gd = graspldm_ros::data;
namespace gs = graspldm_ros::sim;

namespace {

struct Options {
  std::string urdf_dir;
  std::string acronym;
  std::string mesh_root;
  std::vector<std::string> grippers{"panda", "widowx"};
  std::string mesh;
  double scale = 1.0;
  bool shape_cache = false, clear = false, collision = false;
  std::string shape_cache_dir = "auto";
};

std::vector<std::string> splitComma(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream stream(text);
  for (std::string part; std::getline(stream, part, ',');) {
    if (!part.empty()) parts.push_back(part);
  }
  return parts;
}

double relativeError(double value, double reference) {
  return std::abs(value - reference) / std::max(std::abs(reference), 1e-300);
}

std::string vec(const Eigen::VectorXd& v, int precision = 4) {
  std::ostringstream out;
  out.precision(precision);
  out << std::fixed << "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) out << (i ? " " : "") << v[i];
  out << "]";
  return out.str();
}

void printGripper(const gc::GripperModel& g) {
  std::printf(
      "  %-7s base %-13s opening %.3f-%.3f m  TCP %.4f m  mass %.3f kg  %zu links,"
      " %zu collision boxes\n",
      g.name().c_str(), g.baseLink().c_str(), g.minOpening(), g.maxOpening(), g.tcpDepth(),
      g.totalMass(), g.linkNames().size(), g.collisionBoxes(g.maxOpening()).size());
  for (const auto& joint : g.fingerJoints()) {
    std::printf("          %-20s %.3f-%.3f m  effort %5.1f N  %s\n", joint.name.c_str(),
                joint.lower, joint.upper, joint.effort,
                joint.driving ? "driving" : ("mimics " + joint.mimic_joint).c_str());
  }
}

/// Resting poses printed, the likeliest first; the rest summed up in one line.
constexpr std::size_t kRestingPosesShown = 12;

void printMesh(const std::string& path, double scale, bool collision,
               const std::string& shape_cache_dir) {
  const gc::Mesh mesh = gc::Mesh::load(path, scale);
  std::printf("Mesh %s (scale %g)\n", path.c_str(), scale);
  for (const auto& line : gc::diagnose(mesh).findings()) std::printf("  %s\n", line.c_str());

  // The same repair as loading the file into an object set (ObjectSpec::fromFile).
  gc::MeshRepairOptions options;
  options.unit_policy = scale == 1.0 ? gc::UnitPolicy::kAuto : gc::UnitPolicy::kKeep;
  const gc::MeshRepairResult repaired = gc::repairMesh(mesh, options);
  std::printf("Repair on load\n");
  if (repaired.applied.empty()) std::printf("  nothing to repair\n");
  for (const auto& step : repaired.applied) std::printf("  %s\n", step.c_str());
  if (!repaired.applied.empty()) {
    std::printf("  after the repair:\n");
    for (const auto& line : repaired.after.findings()) std::printf("    %s\n", line.c_str());
  }

  const gs::RestingAnalysis resting = gs::restingPoses(repaired.mesh);
  char upright[64] = "is not one (it would topple or lean more than 10 deg)";
  if (resting.upright >= 0) {
    std::snprintf(upright, sizeof(upright), "settles %.1f deg off (pose %d)",
                  resting.upright_tilt * 180.0 / 3.14159265358979323846, resting.upright + 1);
  }
  std::printf("Resting poses: %zu of %zu hull faces, COM %s m; upright %s\n", resting.poses.size(),
              resting.faces, vec(resting.com).c_str(), upright);
  const std::vector<std::string> lines = resting.describe();
  double rest = 0.0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (i < kRestingPosesShown) {
      std::printf("  %s\n", lines[i].c_str());
    } else {
      rest += resting.poses[i].probability;
    }
  }
  if (lines.size() > kRestingPosesShown) {
    std::printf("  ... %zu more, p %.3f together\n", lines.size() - kRestingPosesShown, rest);
  }

  if (!collision) return;
  // With the shipped trial protocol's shape options: the pieces the trials and scenes use.
  gs::CollisionShapeOptions shapes = gs::TrialProtocol::defaults().shapes;
  shapes.cache_dir = shape_cache_dir;
  const std::string key = gs::geometryCacheKey(repaired.mesh, shapes);
  std::printf("Collision geometry (key %s)\n  %s\n", key.c_str(),
              gs::objectGeometry(repaired.mesh, shapes)->describe().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  cli::Parser cli(
      "inspect_assets",
      "Loads the gripper models and an ACRONYM grasp file through the core libraries and prints "
      "what they contain, checking the file's object properties against its mesh; with --mesh, "
      "diagnoses one mesh file instead (one line per finding and a verdict), then prints what "
      "the repair on load does to it, the repaired mesh's resting poses on a table and (with "
      "--collision) its collision geometry; with --shape-cache, reports on (or --clear: empties) "
      "the convex decompositions every tool and node shares.");
  cli.add("--urdf-dir", options.urdf_dir, "gripper URDF folder (required without --mesh)", "DIR");
  cli.add("--acronym", options.acronym, "ACRONYM grasp file (required without --mesh)", "FILE.h5");
  cli.add("--mesh-root", options.mesh_root, "mesh root of the file (checks mass, volume, COM)",
          "DIR");
  cli.add(
      "--grippers", [&](const std::string& v) { options.grippers = splitComma(v); },
      "grippers loaded, comma-separated", "LIST", "panda,widowx");
  cli.add("--mesh", options.mesh, "mesh file to diagnose (OBJ, STL, PLY, ...)", "FILE");
  cli.add("--scale", options.scale, "mesh units to metres for --mesh (0.001: millimetres)", 1e-9,
          1e9)
      .valueName("S");
  cli.flag("--collision", options.collision,
           "with --mesh: its collision geometry too (HACD through the shape cache: minutes for a "
           "scanned mesh the first time)");
  cli.flag("--shape-cache", options.shape_cache,
           "report on the shape cache: entries, hulls, invalid and other files, size");
  cli.flag("--clear", options.clear, "with --shape-cache: remove its files first");
  cli.add("--shape-cache-dir", options.shape_cache_dir,
          "the shape cache: auto (~/.cache/graspldm_ros/shapes or $GRASPLDM_CACHE_DIR/shapes), "
          "none, or a folder",
          "DIR");
  if (const auto exit = cli.parse(argc, argv)) return *exit;
  if (options.clear && !options.shape_cache) return cli.fail("--clear goes with --shape-cache");
  if (!options.shape_cache && options.mesh.empty() &&
      (options.urdf_dir.empty() || options.acronym.empty())) {
    return cli.fail(
        "--urdf-dir and --acronym are required unless --mesh or --shape-cache is given");
  }
  try {
    if (options.shape_cache) {
      const std::string dir = gs::resolveShapeCacheDir(options.shape_cache_dir);
      if (options.clear) std::printf("removed %zu files\n", gs::clearShapeCache(dir));
      std::printf("%s\n", gs::shapeCacheReport(dir).describe().c_str());
      return 0;
    }
    if (!options.mesh.empty()) {
      printMesh(options.mesh, options.scale, options.collision, options.shape_cache_dir);
      return 0;
    }
    std::printf("Grippers (URDF in %s)\n", options.urdf_dir.c_str());
    std::vector<gc::GripperModel> grippers;
    for (const auto& name : options.grippers) {
      grippers.push_back(gc::GripperModel::load(name, options.urdf_dir));
      printGripper(grippers.back());
    }

    const gd::AcronymGrasps file = gd::readAcronym(options.acronym);
    const std::size_t n = file.size();
    std::printf("\nACRONYM %s\n", options.acronym.c_str());
    std::printf("  gripper %s, per-finger opening %.3f m; %zu grasps\n", file.gripper_type.c_str(),
                file.gripper_configuration.empty() ? 0.0 : file.gripper_configuration[0], n);
    for (const auto& [group, columns] : file.qualities) {
      if (columns.count(gd::kObjectInGripper)) {
        const std::size_t ok = file.successes(group);
        std::printf("  %-8s %zu successful (%.1f %%), %zu quality columns\n", group.c_str(), ok,
                    n ? 100.0 * ok / n : 0.0, columns.size());
      } else {
        std::string names;
        for (const auto& column : columns) names += (names.empty() ? "" : ", ") + column.first;
        std::printf("  %-8s %s\n", group.c_str(), names.c_str());
      }
    }
    std::printf("  object %s, scale %.6g, density %.0f kg/m3, friction %.2f\n",
                file.object.file.c_str(), file.object.scale, file.object.density,
                file.object.friction);
    std::printf("  file:  mass %.4f kg, volume %.4g m3, COM %s m\n", file.object.mass,
                file.object.volume, vec(file.object.com).c_str());

    if (!options.mesh_root.empty()) {
      const std::string mesh_path = file.object.meshPath(options.mesh_root);
      const gc::Mesh mesh = gc::Mesh::load(mesh_path, file.object.scale);
      const gc::MeshCheck check = mesh.check();
      std::printf("  mesh:  %s\n", check.describe().c_str());
      if (check.closed) {
        const gc::MassProperties props = mesh.massProperties(file.object.density);
        std::printf("  mesh:  mass %.4f kg, volume %.4g m3, COM %s m\n", props.mass, props.volume,
                    vec(props.com).c_str());
        std::printf("         relative error vs file: mass %.2e, volume %.2e, COM %.2e\n",
                    relativeError(props.mass, file.object.mass),
                    relativeError(props.volume, file.object.volume),
                    (props.com - file.object.com).norm() / file.object.com.norm());
      }
    }

    // The first successful grasp, in each representation and mapped to every gripper.
    if (n > 0 && file.hasQuality("flex", gd::kObjectInGripper)) {
      const auto mask = file.successMask("flex");
      std::size_t index = 0;
      while (index < n && !mask[index]) ++index;
      if (index < n) {
        gc::Grasp grasp;
        grasp.pose = gc::isometryFromMatrix(file.transforms[index]);
        grasp.width = 2.0 * file.gripper_configuration.at(0);
        const gc::Vector6d t_mrp = gc::translationMrpFromPose(grasp.pose);
        std::printf("\nFirst successful grasp (#%zu) in the mesh frame\n", index);
        std::printf("  [t, MRP]   %s\n", vec(t_mrp).c_str());
        std::printf("  6D         %s\n",
                    vec(gc::rotation6dFromRotation(grasp.pose.linear())).c_str());
        const gc::GripperModel* panda = nullptr;
        for (const auto& g : grippers) {
          if (g.name() == file.gripper_type) panda = &g;
        }
        if (panda != nullptr) {
          for (const auto& g : grippers) {
            const gc::Grasp mapped = gc::mapGraspToGripper(grasp, *panda, g);
            std::printf("  %-7s base %s  TCP %s  width %.3f m\n", g.name().c_str(),
                        vec(mapped.pose.translation()).c_str(),
                        vec(gc::tcpPose(mapped.pose, g.tcpDepth()).translation()).c_str(),
                        mapped.width);
          }
        }
      }
    }
  } catch (const gc::MeshError& e) {
    // A local tool on the user's own file: the importer's words are shown too.
    std::cerr << "inspect_assets: " << e.what() << "\n";
    if (!e.detail().empty()) std::cerr << "  importer: " << e.detail() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "inspect_assets: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

// object_library_tool --config FILE --out DIR [--family F] [--limit N]  (--help lists them)
//
// Writes the procedural objects of a config (its `objects:` section) as OBJ meshes into DIR,
// plus DIR/objects.csv with one row per object, so that the library can be looked at in any
// mesh viewer. --family keeps one family; --limit keeps the first N objects of each family.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>

#include "graspldm_ros/core/cli.h"
#include "graspldm_ros/data/object_library.h"

namespace gd = graspldm_ros::data;
namespace cli = graspldm_ros::core::cli;

namespace {

constexpr double kDensity = 150.0;  // kg/m³, ACRONYM's object density

}  // namespace

int main(int argc, char** argv) {
  std::string config_path, out_dir, family;
  long limit = -1;
  cli::Parser cli(
      "object_library_tool",
      "Writes the procedural objects of a config (its `objects:` section) as OBJ meshes into "
      "--out, plus objects.csv with one row per object.");
  cli.config(config_path, "config with an `objects:` section (e.g. config/tools/dataset_tiny.yaml)")
      .required();
  cli.out(out_dir, "folder for <name>.obj and objects.csv").required();
  cli.add("--family", family, "keep only this family (all when empty)", "NAME");
  cli.add("--limit", limit, "keep the first N objects of each family (all when < 0)", -1L);
  if (const auto exit = cli.parse(argc, argv)) return *exit;

  try {
    const gd::ObjectLibraryConfig config = gd::ObjectLibraryConfig::fromYamlFile(config_path);
    bool known = family.empty();
    for (const auto& f : gd::objectFamilies()) known = known || f == family;
    if (!known) return cli.fail("--family: no family '" + family + "'");
    std::filesystem::create_directories(out_dir);
    const std::string csv_path = out_dir + "/objects.csv";
    std::ofstream csv(csv_path);
    if (!csv) throw std::runtime_error("cannot write " + csv_path);
    csv << "name,family,seed,split,volume_m3,mass_kg,extent_x,extent_y,extent_z,"
           "graspable_width,triangles\n";
    std::map<std::string, long> written;
    std::map<std::string, int> per_split;
    for (const auto& object : gd::listObjects(config)) {
      if (!family.empty() && object.family != family) continue;
      if (limit >= 0 && written[object.family] >= limit) continue;
      const auto mesh = gd::buildObjectMesh(object, config);
      mesh.save(out_dir + "/" + object.name + ".obj");
      const auto mass = mesh.massProperties(kDensity);
      const Eigen::Vector3d size = mesh.boundingBox().sizes();
      char row[512];
      std::snprintf(row, sizeof(row), "%s,%s,%llu,%s,%.9g,%.6g,%.6f,%.6f,%.6f,%.6f,%zu\n",
                    object.name.c_str(), object.family.c_str(),
                    static_cast<unsigned long long>(object.seed), object.split.c_str(), mass.volume,
                    mass.mass, size.x(), size.y(), size.z(), gd::graspableWidth(mesh),
                    mesh.numTriangles());
      csv << row;
      ++written[object.family];
      ++per_split[object.split];
    }
    long total = 0;
    for (const auto& [name, n] : written) total += n;
    std::cout << "wrote " << total << " objects to " << out_dir << " (train " << per_split["train"]
              << ", val " << per_split["val"] << ", test " << per_split["test"] << "); " << csv_path
              << "\n";
  } catch (const std::exception& e) {
    std::cerr << "object_library_tool: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

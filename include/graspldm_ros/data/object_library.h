// Procedural object library: seeded families of realistic shapes as watertight meshes (primitive
// ones sized to be graspable, household-like ones sized as the real objects, some of which the
// gripper cannot span), with a fixed train / val / test split by object name.
//
// Every object is a pure function of (family, seed, gripper limits): the same inputs give the
// same mesh bit for bit. Names carry family and seed ("mug_00017"), and the split is a hash of
// the name, so adding objects never moves an existing one to another split.
// Mesh frame: metres, z up with the object standing upright (its natural resting pose), origin
// at the centre of the bounding box's bottom face (so it rests on a table at z = 0).
// ROS-free.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "graspldm_ros/core/mesh.h"

namespace graspldm_ros::data {

class ObjectLibraryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Families: box, cylinder, sphere, capsule, cone, torus, mug, bowl, bottle, superquadric,
/// convex_blob, l_shape, t_shape, then the household-like ones: curved_tube (banana), flat_plate
/// (knife, spatula, scissors, lid, opener), handled (hammer, saucepan, drill), large_box,
/// wide_can, flat_bottle (mustard, detergent), bumpy_blob (fruit, potato). New families go at
/// the end: listObjects keeps this order, so older objects keep their place in a dataset.
const std::vector<std::string>& objectFamilies();

/// False for the families made to be wider than the opening in every direction but a part or
/// all (flat_plate's lids, handled, large_box, wide_can): their graspableWidth() is bounded by
/// max_extent only. True for the others, whose graspableWidth() is always in
/// [min_graspable_width, max_graspable_width]. Throws ObjectLibraryError for an unknown family.
bool familyFitsOpening(const std::string& family);

struct ObjectLibraryConfig {
  std::string gripper = "panda";
  /// Objects of the families that fit the opening have at least one graspable dimension (a
  /// width across which the gripper can close) in [min_graspable_width, max_graspable_width]:
  /// Panda 0.08 m opening → ≤ 0.07; the others are sized from it (familyFitsOpening).
  double min_graspable_width = 0.015;
  double max_graspable_width = 0.07;
  double max_extent = 0.20;           ///< largest dimension of any object, m
  std::uint64_t seed = 0;             ///< base seed; object k of a family gets seed + k
  std::map<std::string, int> counts;  ///< objects per family (families not listed: 0)
  double val_fraction = 0.1;
  double test_fraction = 0.1;
  /// Reads the `objects:` section of a dataset config (gripper, widths, seed, counts per family,
  /// fractions); throws ObjectLibraryError naming the file, the key that is wrong (unknown key
  /// or family, value of the wrong type, ...) and its line, or the missing file. Keys left out
  /// keep the defaults above; the other sections of a dataset config (gripper, sampling,
  /// labelling, views) and `objects.meshes` (mesh files labelled beside the library) are left
  /// to DatasetConfig, any other top-level key is an error.
  static ObjectLibraryConfig fromYamlFile(const std::string& path);
  /// Same, from YAML text (tests, embedded configs).
  static ObjectLibraryConfig fromYamlString(const std::string& yaml);
  /// Throws ObjectLibraryError naming the key unless min_graspable_width ≥ 0.005,
  /// max_graspable_width in [0.03, 0.2] and ≥ min + 0.01, max_extent ≥ max(2 · max width, 0.08),
  /// fractions in [0, 1] summing to at most 1, and counts ≥ 0 for known families only.
  void validate() const;
};

struct ObjectDescriptor {
  std::string name;  ///< "<family>_<5-digit seed>"
  std::string family;
  std::uint64_t seed = 0;
  std::string split;  ///< "train" | "val" | "test"
};

/// All objects of a config, family by family in objectFamilies() order (cheap: no meshes).
std::vector<ObjectDescriptor> listObjects(const ObjectLibraryConfig& config);

/// "train" | "val" | "test" from a hash of the name and the fractions.
std::string splitOf(const std::string& name, double val_fraction, double test_fraction);

/// "<family>_<seed, at least 5 digits>", e.g. objectName("mug", 17) == "mug_00017".
std::string objectName(const std::string& family, std::uint64_t seed);

/// The dimensions drawn for one object (metres; superquadric exponents and flags unitless),
/// e.g. {"radius": 0.031, "height": 0.094} for a cylinder. buildObjectMesh builds exactly these;
/// tools print them and tests compare volumes with their closed forms.
std::map<std::string, double> objectParameters(const ObjectDescriptor& object,
                                               const ObjectLibraryConfig& config);

/// Builds the watertight mesh of one object: Mesh::check().closed, outward (positive signed
/// volume), 200–4000 triangles, every extent ≤ max_extent, graspableWidth() within
/// [min_graspable_width, max_graspable_width] (≤ max_extent where !familyFitsOpening); each
/// mesh is checked against these before it is returned. Throws ObjectLibraryError for an unknown
/// family or a config that fails validate().
core::Mesh buildObjectMesh(const ObjectDescriptor& object, const ObjectLibraryConfig& config);

/// The width a top-down parallel-jaw grasp must span: the minimum over horizontal directions d
/// of max(v·d) − min(v·d) over the vertices, i.e. the narrowest horizontal width of the convex
/// hull (exact, from the 2-D hull of the vertices projected on the table plane).
double graspableWidth(const core::Mesh& mesh);

}  // namespace graspldm_ros::data

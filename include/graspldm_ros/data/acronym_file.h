// Reading and writing ACRONYM grasp files (NVlabs/acronym HDF5 layout, docs/evaluation.md).
//
// ACRONYM is the dataset format the generator is trained on and the format our own dataset
// generation writes, so files written here must be readable by the original Python tools and
// vice versa: same dataset names, types (vlen UTF-8 strings, f64, int64), shapes and
// compression. Reading validates everything downstream code relies on (shapes, column lengths,
// rigid transforms), so a bad file fails here with a message naming the file and the dataset.
// ROS-free on purpose. Not thread-safe (the serial HDF5 library is not).
#ifndef GRASPLDM_ROS_DATA_ACRONYM_FILE_H
#define GRASPLDM_ROS_DATA_ACRONYM_FILE_H

#include <cstddef>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace graspldm_ros::data {

/// Thrown for a missing, unreadable or malformed ACRONYM file, or an inconsistent AcronymGrasps.
class AcronymError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Name of the per-grasp success label inside a quality group ("flex", "bullet", ...).
inline constexpr const char* kObjectInGripper = "object_in_gripper";

/// ACRONYM stores the inertia about the COM with the products of inertia as +∫xy dm (verified
/// against the shared Mug: its mesh gives the standard tensor with −∫xy dm off-diagonals, and the
/// file has the opposite sign off the diagonal; the diagonals agree). These two functions flip the
/// off-diagonal signs between that convention and the standard tensor used everywhere else
/// (core::Mesh::inertia, Bullet, URDF).
Eigen::Matrix3d inertiaToAcronym(const Eigen::Matrix3d& standard);
Eigen::Matrix3d inertiaFromAcronym(const Eigen::Matrix3d& acronym);

/// The `object/*` group: which mesh, how it was scaled and its physical properties.
struct AcronymObject {
  std::string file;        ///< mesh path relative to the mesh root, e.g. "meshes/Mug/<id>.obj"
  double scale = 1.0;      ///< mesh units → metres
  double density = 150.0;  ///< kg/m³ (ACRONYM uses 150)
  double friction = 1.0;
  double mass = 0.0;                                  ///< kg, density * volume
  double volume = 0.0;                                ///< m³, of the scaled mesh
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      ///< in the scaled mesh frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< as stored (see inertiaFromAcronym)

  /// `file` resolved against a mesh root (returned unchanged if it is already absolute).
  std::string meshPath(const std::string& mesh_root) const;
};

/// One per-grasp quality dataset. Values are kept as doubles; integer datasets (int64 in the
/// file, e.g. object_in_gripper) are flagged so they are written back as int64 — lossless for
/// integers up to 2^53 in magnitude.
struct QualityColumn {
  std::vector<double> values;
  bool is_integer = false;
};

/// Quality columns of one source, by name (e.g. "object_in_gripper").
using QualityGroup = std::map<std::string, QualityColumn>;

/// Everything in one ACRONYM file.
struct AcronymGrasps {
  std::string gripper_type = "panda";
  std::vector<double> gripper_configuration{0.04};  ///< per-finger opening, metres
  AcronymObject object;
  /// Gripper base poses in the scaled mesh frame (homogeneous, rigid).
  std::vector<Eigen::Matrix4d> transforms;
  /// grasps/qualities/<group>/<name>, group e.g. "flex", "bullet", "analytic".
  std::map<std::string, QualityGroup> qualities;

  std::size_t size() const { return transforms.size(); }

  bool hasQuality(const std::string& group, const std::string& name) const;
  /// Throws AcronymError naming grasps/qualities/<group>/<name> if it is absent.
  const QualityColumn& quality(const std::string& group, const std::string& name) const;
  /// Number of grasps with object_in_gripper == 1 in `group`; throws if the column is absent.
  std::size_t successes(const std::string& group = "flex") const;
  /// Per-grasp object_in_gripper == 1 of `group`; throws if the column is absent.
  std::vector<bool> successMask(const std::string& group = "flex") const;

  /// Throws AcronymError unless every transform is homogeneous with an orthonormal,
  /// right-handed rotation (within 1e-6), every quality column has size() values, and group /
  /// column names are usable HDF5 link names. Called by readAcronym and writeAcronym.
  void validate() const;
};

/// Reads and validates an ACRONYM file. Throws AcronymError if the file is missing or not
/// HDF5, a required dataset is missing (the message names it), a dataset has the wrong type or
/// shape, or validate() fails. grasps/qualities is optional; every dataset under it must be a
/// 1-D numeric column.
AcronymGrasps readAcronym(const std::string& path);

/// Writes `grasps` in the original layout: vlen UTF-8 strings and f64 scalars as scalar
/// datasets, arrays (configuration, com, inertia, transforms (N,4,4), quality columns) chunked
/// with gzip level 4, int64 for integer quality columns. Validates first, writes to
/// `path + ".tmp"` and renames over `path`, so readers never see a half-written file.
void writeAcronym(const std::string& path, const AcronymGrasps& grasps);

}  // namespace graspldm_ros::data

#endif  // GRASPLDM_ROS_DATA_ACRONYM_FILE_H

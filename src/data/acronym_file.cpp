#include "graspldm_ros/data/acronym_file.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <sstream>
#include <system_error>

#include <Eigen/LU>
#include <H5Cpp.h>

#include "hdf5_util.h"

namespace graspldm_ros::data {
namespace {

constexpr double kRotationTolerance = 1e-6;     // max |RᵀR − I| entry
constexpr double kHomogeneousTolerance = 1e-9;  // last row vs (0 0 0 1)
constexpr hsize_t kColumnChunk = 1000;          // chunk rows of the original files (h5py)
constexpr hsize_t kTransformChunk = 500;

std::string shapeString(const std::vector<hsize_t>& dims) {
  std::ostringstream s;
  s << '(';
  for (std::size_t i = 0; i < dims.size(); ++i) s << (i ? "," : "") << dims[i];
  if (dims.size() == 1) s << ',';
  s << ')';
  return s.str();
}

std::string formatRow(const Eigen::Matrix4d& m) {
  std::ostringstream s;
  s << m(3, 0) << ' ' << m(3, 1) << ' ' << m(3, 2) << ' ' << m(3, 3);
  return s.str();
}

/// Validation-aware read access to one open file; every error names the file and dataset.
class Reader {
 public:
  Reader(const std::string& path, H5::H5File& file) : path_(path), file_(file) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw AcronymError("ACRONYM file '" + path_ + "': " + what);
  }

  /// True if every component of `name` exists (H5Lexists fails on a missing intermediate).
  bool exists(const std::string& name) const {
    std::size_t pos = 0;
    while (true) {
      pos = name.find('/', pos + 1);
      const std::string prefix = name.substr(0, pos);
      if (H5Lexists(file_.getId(), prefix.c_str(), H5P_DEFAULT) <= 0) return false;
      if (pos == std::string::npos) return true;
    }
  }

  H5::DataSet dataset(const std::string& name) const {
    if (!exists(name)) fail("missing required dataset '" + name + "'");
    if (file_.childObjType(name) != H5O_TYPE_DATASET) fail("'" + name + "' is not a dataset");
    return file_.openDataSet(name);
  }

  /// Reads a floating-point dataset whose shape must equal `expected` (-1 = any extent).
  /// A scalar is expected as {} and also accepted with shape (1,).
  std::vector<double> floats(const std::string& name, const std::vector<long long>& expected,
                             std::vector<hsize_t>* dims_out = nullptr) const {
    const H5::DataSet ds = dataset(name);
    if (ds.getTypeClass() != H5T_FLOAT) fail("dataset '" + name + "' is not floating point");
    const std::vector<hsize_t> dims = hdf5::shapeOf(ds);
    bool ok =
        dims.size() == expected.size() || (expected.empty() && dims == std::vector<hsize_t>{1});
    for (std::size_t i = 0; ok && i < expected.size(); ++i) {
      ok = expected[i] < 0 || dims[i] == static_cast<hsize_t>(expected[i]);
    }
    if (!ok) {
      std::ostringstream want;
      want << '(';
      for (std::size_t i = 0; i < expected.size(); ++i) {
        want << (i ? "," : "");
        if (expected[i] < 0)
          want << 'N';
        else
          want << expected[i];
      }
      want << (expected.size() == 1 ? ",)" : ")");
      fail("dataset '" + name + "' has shape " + shapeString(dims) + ", expected " +
           (expected.empty() ? std::string("a scalar") : want.str()));
    }
    std::size_t count = 1;
    for (hsize_t d : dims) count *= static_cast<std::size_t>(d);
    std::vector<double> values(count);
    if (count > 0) ds.read(values.data(), H5::PredType::NATIVE_DOUBLE);
    if (dims_out) *dims_out = dims;
    return values;
  }

  double scalar(const std::string& name) const { return floats(name, {}).front(); }

  std::string string(const std::string& name) const {
    const H5::DataSet ds = dataset(name);
    if (ds.getTypeClass() != H5T_STRING) fail("dataset '" + name + "' is not a string");
    if (!hdf5::shapeOf(ds).empty()) fail("dataset '" + name + "' is not a scalar string");
    std::string value;
    ds.read(value, ds.getStrType());
    return value;
  }

  /// A 1-D integer or floating-point quality column.
  QualityColumn column(const std::string& name) const {
    const H5::DataSet ds = dataset(name);
    const H5T_class_t type = ds.getTypeClass();
    if (type != H5T_INTEGER && type != H5T_FLOAT) {
      fail("quality dataset '" + name + "' is not numeric");
    }
    const std::vector<hsize_t> dims = hdf5::shapeOf(ds);
    if (dims.size() != 1) {
      fail("quality dataset '" + name + "' has shape " + shapeString(dims) + ", expected (N,)");
    }
    QualityColumn column;
    column.is_integer = type == H5T_INTEGER;
    const auto n = static_cast<std::size_t>(dims[0]);
    if (column.is_integer) {
      std::vector<std::int64_t> ints(n);
      if (n > 0) ds.read(ints.data(), H5::PredType::NATIVE_INT64);
      column.values.assign(ints.begin(), ints.end());
    } else {
      column.values.resize(n);
      if (n > 0) ds.read(column.values.data(), H5::PredType::NATIVE_DOUBLE);
    }
    return column;
  }

 private:
  std::string path_;
  H5::H5File& file_;
};

/// Row-major copy of a fixed-size Eigen matrix (Eigen is column-major, HDF5 row-major).
template <typename Matrix>
void appendRowMajor(const Matrix& m, std::vector<double>& out) {
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) out.push_back(m(r, c));
  }
}

void writeFile(const std::string& path, const AcronymGrasps& g) {
  H5::H5File file(path, H5F_ACC_TRUNC);
  for (const char* group : {"gripper", "object", "grasps", "grasps/qualities"}) {
    file.createGroup(group);
  }
  hdf5::writeString(file, "gripper/type", g.gripper_type);
  hdf5::writeArray(file, "gripper/configuration", {g.gripper_configuration.size()}, {kColumnChunk},
                   H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE,
                   g.gripper_configuration.data(), /*track_times=*/true);

  const AcronymObject& o = g.object;
  hdf5::writeString(file, "object/file", o.file);
  hdf5::writeScalar(file, "object/scale", o.scale);
  hdf5::writeScalar(file, "object/density", o.density);
  hdf5::writeScalar(file, "object/friction", o.friction);
  hdf5::writeScalar(file, "object/mass", o.mass);
  hdf5::writeScalar(file, "object/volume", o.volume);
  hdf5::writeArray(file, "object/com", {3}, {3}, H5::PredType::IEEE_F64LE,
                   H5::PredType::NATIVE_DOUBLE, o.com.data(), /*track_times=*/true);
  std::vector<double> inertia;
  appendRowMajor(o.inertia, inertia);
  hdf5::writeArray(file, "object/inertia", {3, 3}, {3, 3}, H5::PredType::IEEE_F64LE,
                   H5::PredType::NATIVE_DOUBLE, inertia.data(), /*track_times=*/true);

  std::vector<double> transforms;
  transforms.reserve(16 * g.transforms.size());
  for (const Eigen::Matrix4d& t : g.transforms) appendRowMajor(t, transforms);
  hdf5::writeArray(file, "grasps/transforms", {g.transforms.size(), 4, 4}, {kTransformChunk, 4, 4},
                   H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE, transforms.data(),
                   /*track_times=*/true);

  for (const auto& [group, columns] : g.qualities) {
    const std::string prefix = "grasps/qualities/" + group;
    file.createGroup(prefix);
    for (const auto& [name, column] : columns) {
      const std::string dataset = prefix + "/" + name;
      if (column.is_integer) {
        std::vector<std::int64_t> ints(column.values.size());
        for (std::size_t i = 0; i < ints.size(); ++i) {
          const double v = column.values[i];
          // 2^63 is exactly representable; anything >= it (or non-integral) does not fit.
          if (!(v == std::trunc(v)) || v < -9223372036854775808.0 || v >= 9223372036854775808.0) {
            throw AcronymError("integer quality '" + dataset + "' has non-integer value " +
                               std::to_string(v) + " at index " + std::to_string(i));
          }
          ints[i] = static_cast<std::int64_t>(v);
        }
        hdf5::writeArray(file, dataset, {ints.size()}, {kColumnChunk}, H5::PredType::STD_I64LE,
                         H5::PredType::NATIVE_INT64, ints.data(), /*track_times=*/true);
      } else {
        hdf5::writeArray(file, dataset, {column.values.size()}, {kColumnChunk},
                         H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE,
                         column.values.data(), /*track_times=*/true);
      }
    }
  }
  file.close();
}

bool validLinkName(const std::string& name) {
  return !name.empty() && name != "." && name.find('/') == std::string::npos;
}

}  // namespace

Eigen::Matrix3d inertiaToAcronym(const Eigen::Matrix3d& standard) {
  Eigen::Matrix3d flipped = -standard;
  flipped.diagonal() = standard.diagonal();
  return flipped;
}

Eigen::Matrix3d inertiaFromAcronym(const Eigen::Matrix3d& acronym) {
  return inertiaToAcronym(acronym);  // the conversion is its own inverse
}

std::string AcronymObject::meshPath(const std::string& mesh_root) const {
  const std::filesystem::path relative(file);
  if (relative.is_absolute()) return file;
  return (std::filesystem::path(mesh_root) / relative).lexically_normal().string();
}

bool AcronymGrasps::hasQuality(const std::string& group, const std::string& name) const {
  const auto g = qualities.find(group);
  return g != qualities.end() && g->second.count(name) > 0;
}

const QualityColumn& AcronymGrasps::quality(const std::string& group,
                                            const std::string& name) const {
  const auto g = qualities.find(group);
  if (g != qualities.end()) {
    const auto c = g->second.find(name);
    if (c != g->second.end()) return c->second;
  }
  throw AcronymError("no quality column 'grasps/qualities/" + group + "/" + name + "'");
}

std::size_t AcronymGrasps::successes(const std::string& group) const {
  const std::vector<double>& v = quality(group, kObjectInGripper).values;
  return static_cast<std::size_t>(std::count(v.begin(), v.end(), 1.0));
}

std::vector<bool> AcronymGrasps::successMask(const std::string& group) const {
  const std::vector<double>& v = quality(group, kObjectInGripper).values;
  std::vector<bool> mask(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) mask[i] = v[i] == 1.0;
  return mask;
}

void AcronymGrasps::validate() const {
  for (std::size_t i = 0; i < transforms.size(); ++i) {
    const Eigen::Matrix4d& t = transforms[i];
    const std::string which = "grasps/transforms[" + std::to_string(i) + "]";
    if (!t.allFinite()) throw AcronymError(which + " contains NaN or infinite values");
    if ((t.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > kHomogeneousTolerance) {
      throw AcronymError(which + " is not homogeneous: last row is (" + formatRow(t) +
                         "), expected (0 0 0 1)");
    }
    const Eigen::Matrix3d r = t.topLeftCorner<3, 3>();
    const double error = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (error > kRotationTolerance) {
      throw AcronymError(which + " rotation is not orthonormal (max |R^T R - I| = " +
                         std::to_string(error) + ", tolerance 1e-6)");
    }
    if (r.determinant() < 0.0) {
      throw AcronymError(which + " rotation is a reflection (determinant -1)");
    }
  }
  for (const auto& [group, columns] : qualities) {
    if (!validLinkName(group)) throw AcronymError("invalid quality group name '" + group + "'");
    for (const auto& [name, column] : columns) {
      const std::string dataset = "grasps/qualities/" + group + "/" + name;
      if (!validLinkName(name)) throw AcronymError("invalid quality column name '" + dataset + "'");
      if (column.values.size() != transforms.size()) {
        throw AcronymError("column length mismatch: '" + dataset + "' has " +
                           std::to_string(column.values.size()) + " values but there are " +
                           std::to_string(transforms.size()) + " grasps/transforms");
      }
    }
  }
}

AcronymGrasps readAcronym(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw AcronymError("ACRONYM file '" + path + "' does not exist");
  }
  const hdf5::QuietHdf5 quiet;
  H5::H5File file;
  try {
    file.openFile(path, H5F_ACC_RDONLY);
  } catch (const H5::Exception&) {
    throw AcronymError("ACRONYM file '" + path + "' is not an HDF5 file (or cannot be opened)");
  }
  const Reader in(path, file);
  AcronymGrasps g;
  try {
    g.gripper_type = in.string("gripper/type");
    g.gripper_configuration = in.floats("gripper/configuration", {-1});
    AcronymObject& o = g.object;
    o.file = in.string("object/file");
    o.scale = in.scalar("object/scale");
    o.density = in.scalar("object/density");
    o.friction = in.scalar("object/friction");
    o.mass = in.scalar("object/mass");
    o.volume = in.scalar("object/volume");
    const std::vector<double> com = in.floats("object/com", {3});
    o.com = Eigen::Vector3d(com[0], com[1], com[2]);
    const std::vector<double> inertia = in.floats("object/inertia", {3, 3});
    o.inertia = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(inertia.data());

    std::vector<hsize_t> dims;
    const std::vector<double> t = in.floats("grasps/transforms", {-1, 4, 4}, &dims);
    g.transforms.resize(static_cast<std::size_t>(dims[0]));
    for (std::size_t i = 0; i < g.transforms.size(); ++i) {
      g.transforms[i] = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(&t[16 * i]);
    }

    if (in.exists("grasps/qualities")) {
      if (file.childObjType("grasps/qualities") != H5O_TYPE_GROUP) {
        in.fail("'grasps/qualities' is not a group");
      }
      const H5::Group qualities = file.openGroup("grasps/qualities");
      for (hsize_t i = 0; i < qualities.getNumObjs(); ++i) {
        const std::string group = qualities.getObjnameByIdx(i);
        const std::string prefix = "grasps/qualities/" + group;
        if (qualities.childObjType(group) != H5O_TYPE_GROUP)
          in.fail("'" + prefix + "' is not a group");
        const H5::Group columns = qualities.openGroup(group);
        QualityGroup& out = g.qualities[group];
        for (hsize_t j = 0; j < columns.getNumObjs(); ++j) {
          const std::string name = columns.getObjnameByIdx(j);
          out[name] = in.column(prefix + "/" + name);
        }
      }
    }
  } catch (const H5::Exception& e) {
    in.fail("HDF5 error: " + e.getDetailMsg());
  }
  try {
    g.validate();
  } catch (const AcronymError& e) {
    in.fail(e.what());
  }
  return g;
}

void writeAcronym(const std::string& path, const AcronymGrasps& grasps) {
  try {
    grasps.validate();
  } catch (const AcronymError& e) {
    throw AcronymError("not writing ACRONYM file '" + path + "': " + e.what());
  }
  const std::string tmp = path + ".tmp";
  const hdf5::QuietHdf5 quiet;
  try {
    writeFile(tmp, grasps);
  } catch (const H5::Exception& e) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw AcronymError("cannot write ACRONYM file '" + path + "': HDF5 error: " + e.getDetailMsg());
  } catch (const AcronymError& e) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw AcronymError("cannot write ACRONYM file '" + path + "': " + e.what());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw AcronymError("cannot rename '" + tmp + "' to '" + path + "': " + ec.message());
  }
}

}  // namespace graspldm_ros::data

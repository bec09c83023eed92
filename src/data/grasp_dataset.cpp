#include "graspldm_ros/data/grasp_dataset.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <system_error>

#include <H5Cpp.h>
#include <nlohmann/json.hpp>

#include "hdf5_util.h"

namespace graspldm_ros::data {
namespace {

namespace fs = std::filesystem;

constexpr hsize_t kPointChunk = 4096;  // rows of views/points per chunk
constexpr hsize_t kPoseChunk = 64;

void appendPose(const Eigen::Isometry3d& pose, std::vector<double>& out) {
  const Eigen::Matrix4d m = pose.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out.push_back(m(r, c));
  }
}

void checkPose(const Eigen::Isometry3d& pose, const std::string& what) {
  const Eigen::Matrix4d m = pose.matrix();
  if (!m.allFinite()) throw AcronymError(what + " is not finite");
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      r.determinant() < 0.0) {
    throw AcronymError(what + " is not a rigid transform");
  }
}

void writeViews(const std::string& path, const std::vector<PartialView>& views) {
  H5::H5File file(path, H5F_ACC_RDWR);
  H5::Group group = file.createGroup("views");
  std::vector<double> cameras, objects;
  std::vector<std::int64_t> offsets{0};
  std::size_t total = 0;
  for (const PartialView& v : views) total += static_cast<std::size_t>(v.points.cols());
  std::vector<float> points;
  points.reserve(3 * total);
  for (const PartialView& v : views) {
    appendPose(v.world_from_camera, cameras);
    appendPose(v.world_from_object, objects);
    // Matrix3Xf is column-major: each column is one (x, y, z) row of the (P,3) dataset.
    points.insert(points.end(), v.points.data(), v.points.data() + v.points.size());
    offsets.push_back(offsets.back() + v.points.cols());
  }
  const hsize_t k = views.size();
  hdf5::writeArray(group, "world_from_camera", {k, 4, 4}, {kPoseChunk, 4, 4},
                   H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE, cameras.data(),
                   /*track_times=*/false);
  hdf5::writeArray(group, "world_from_object", {k, 4, 4}, {kPoseChunk, 4, 4},
                   H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE, objects.data(),
                   /*track_times=*/false);
  hdf5::writeArray(group, "points", {total, 3}, {kPointChunk, 3}, H5::PredType::IEEE_F32LE,
                   H5::PredType::NATIVE_FLOAT, points.data(), /*track_times=*/false);
  hdf5::writeArray(group, "point_offsets", {k + 1}, {kPoseChunk}, H5::PredType::STD_I64LE,
                   H5::PredType::NATIVE_INT64, offsets.data(), /*track_times=*/false);
  file.close();
}

std::vector<PartialView> readViews(const std::string& path) {
  const auto fail = [&](const std::string& what) -> AcronymError {
    return AcronymError("dataset file '" + path + "': " + what);
  };
  H5::H5File file(path, H5F_ACC_RDONLY);
  if (H5Lexists(file.getId(), "views", H5P_DEFAULT) <= 0) return {};
  const H5::Group group = file.openGroup("views");
  const auto open = [&](const char* name, H5T_class_t type) {
    if (H5Lexists(group.getId(), name, H5P_DEFAULT) <= 0) {
      throw fail(std::string("missing dataset 'views/") + name + "'");
    }
    H5::DataSet ds = group.openDataSet(name);
    if (ds.getTypeClass() != type)
      throw fail(std::string("'views/") + name + "' has the wrong type");
    return ds;
  };
  const H5::DataSet offsets_ds = open("point_offsets", H5T_INTEGER);
  const std::vector<hsize_t> od = hdf5::shapeOf(offsets_ds);
  if (od.size() != 1 || od[0] < 1) throw fail("'views/point_offsets' must have shape (K+1,)");
  const std::size_t k = static_cast<std::size_t>(od[0]) - 1;
  std::vector<std::int64_t> offsets(k + 1);
  offsets_ds.read(offsets.data(), H5::PredType::NATIVE_INT64);

  std::vector<std::vector<double>> poses;
  for (const char* name : {"world_from_camera", "world_from_object"}) {
    const H5::DataSet ds = open(name, H5T_FLOAT);
    if (hdf5::shapeOf(ds) != std::vector<hsize_t>{k, 4, 4}) {
      throw fail(std::string("'views/") + name +
                 "' must have shape (K,4,4) with K = " + std::to_string(k));
    }
    poses.emplace_back(16 * k);
    if (k > 0) ds.read(poses.back().data(), H5::PredType::NATIVE_DOUBLE);
  }
  const H5::DataSet points_ds = open("points", H5T_FLOAT);
  const std::vector<hsize_t> pd = hdf5::shapeOf(points_ds);
  if (pd.size() != 2 || pd[1] != 3) throw fail("'views/points' must have shape (P,3)");
  const auto total = static_cast<std::int64_t>(pd[0]);
  if (offsets.front() != 0 || offsets.back() != total) {
    throw fail("'views/point_offsets' must run from 0 to the number of points (" +
               std::to_string(total) + ")");
  }
  std::vector<float> points(3 * static_cast<std::size_t>(total));
  if (total > 0) points_ds.read(points.data(), H5::PredType::NATIVE_FLOAT);

  std::vector<PartialView> views(k);
  for (std::size_t i = 0; i < k; ++i) {
    if (offsets[i + 1] < offsets[i]) throw fail("'views/point_offsets' is not non-decreasing");
    views[i].world_from_camera.matrix() =
        Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(&poses[0][16 * i]);
    views[i].world_from_object.matrix() =
        Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(&poses[1][16 * i]);
    const auto n = static_cast<Eigen::Index>(offsets[i + 1] - offsets[i]);
    views[i].points = Eigen::Map<const Eigen::Matrix3Xf>(points.data() + 3 * offsets[i], 3, n);
  }
  return views;
}

}  // namespace

void writeTextAtomically(const std::string& path_text, const std::string& text) {
  const fs::path path(path_text);
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw AcronymError("cannot write '" + tmp.string() + "'");
    out << text;
    out.flush();
    if (!out) throw AcronymError("cannot write '" + tmp.string() + "'");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw AcronymError("cannot rename '" + tmp.string() + "' to '" + path.string() + "'");
  }
}

std::mutex& hdf5Mutex() {
  static std::mutex mutex;
  return mutex;
}

void writeDatasetObject(const std::string& path, const DatasetObject& object) {
  for (std::size_t i = 0; i < object.views.size(); ++i) {
    const std::string which = "not writing '" + path + "': view " + std::to_string(i);
    checkPose(object.views[i].world_from_camera, which + " world_from_camera");
    checkPose(object.views[i].world_from_object, which + " world_from_object");
    if (!object.views[i].points.allFinite()) throw AcronymError(which + " has non-finite points");
  }
  // The ACRONYM part goes to a side file first, views are appended there, and only the complete
  // file is renamed over `path`: a reader (or a resumed generator) never sees a partial one.
  const std::string partial = path + ".partial";
  std::lock_guard<std::mutex> lock(hdf5Mutex());
  writeAcronym(partial, object.grasps);
  const hdf5::QuietHdf5 quiet;
  std::error_code ec;
  try {
    writeViews(partial, object.views);
  } catch (const H5::Exception& e) {
    fs::remove(partial, ec);
    throw AcronymError("cannot write views to '" + path + "': HDF5 error: " + e.getDetailMsg());
  }
  fs::rename(partial, path, ec);
  if (ec) {
    fs::remove(partial, ec);
    throw AcronymError("cannot rename '" + partial + "' to '" + path + "': " + ec.message());
  }
}

DatasetObject readDatasetObject(const std::string& path, bool read_views) {
  std::lock_guard<std::mutex> lock(hdf5Mutex());
  DatasetObject object;
  object.grasps = readAcronym(path);
  if (read_views) {
    const hdf5::QuietHdf5 quiet;
    try {
      object.views = readViews(path);
    } catch (const H5::Exception& e) {
      throw AcronymError("dataset file '" + path + "': HDF5 error in views: " + e.getDetailMsg());
    }
  }
  return object;
}

std::vector<ManifestEntry> DatasetManifest::split(const std::string& name) const {
  std::vector<ManifestEntry> out;
  for (const ManifestEntry& e : objects) {
    if (e.split == name) out.push_back(e);
  }
  return out;
}

DatasetManifest DatasetManifest::read(const std::string& dataset_dir) {
  const fs::path path = fs::path(dataset_dir) / "manifest.json";
  std::ifstream in(path);
  if (!in) throw AcronymError("dataset manifest '" + path.string() + "' does not exist");
  DatasetManifest m;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    m.gripper = j.at("gripper").get<std::string>();
    m.config_yaml = j.value("config_yaml", std::string());
    m.trial_protocol_version = j.value("trial_protocol_version", 1);
    for (const nlohmann::json& o : j.at("objects")) {
      ManifestEntry e;
      e.name = o.at("name").get<std::string>();
      e.family = o.at("family").get<std::string>();
      e.seed = o.at("seed").get<std::uint64_t>();
      e.split = o.at("split").get<std::string>();
      e.grasp_file = o.at("grasp_file").get<std::string>();
      e.mesh_file = o.at("mesh_file").get<std::string>();
      e.num_grasps = o.at("num_grasps").get<int>();
      e.num_successes = o.at("num_successes").get<int>();
      e.num_views = o.at("num_views").get<int>();
      m.objects.push_back(std::move(e));
    }
  } catch (const nlohmann::json::exception& e) {
    throw AcronymError("dataset manifest '" + path.string() + "' is malformed: " + e.what());
  }
  return m;
}

void DatasetManifest::write(const std::string& dataset_dir) const {
  nlohmann::ordered_json j;
  j["format"] = "graspldm_dataset/1";
  j["gripper"] = gripper;
  j["num_objects"] = objects.size();
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const ManifestEntry& e : objects) {
    nlohmann::ordered_json o;
    o["name"] = e.name;
    o["family"] = e.family;
    o["seed"] = e.seed;
    o["split"] = e.split;
    o["grasp_file"] = e.grasp_file;
    o["mesh_file"] = e.mesh_file;
    o["num_grasps"] = e.num_grasps;
    o["num_successes"] = e.num_successes;
    o["num_views"] = e.num_views;
    list.push_back(std::move(o));
  }
  j["objects"] = std::move(list);
  j["config_yaml"] = config_yaml;
  j["trial_protocol_version"] = trial_protocol_version;
  std::error_code ec;
  fs::create_directories(dataset_dir, ec);
  writeTextAtomically((fs::path(dataset_dir) / "manifest.json").string(), j.dump(2) + "\n");
}

}  // namespace graspldm_ros::data

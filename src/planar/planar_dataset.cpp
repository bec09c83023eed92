#include "graspldm_ros/planar/planar_dataset.h"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <system_error>

#include <H5Cpp.h>
#include <nlohmann/json.hpp>

#include "data/hdf5_util.h"
#include "graspldm_ros/data/grasp_dataset.h"

namespace graspldm_ros::planar {
namespace {

namespace fs = std::filesystem;
namespace hdf5 = data::hdf5;

void appendPose(const Eigen::Isometry3d& pose, std::vector<double>& out) {
  const Eigen::Matrix4d m = pose.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out.push_back(m(r, c));
  }
}

Eigen::Isometry3d poseAt(const std::vector<double>& v, std::size_t k) {
  Eigen::Isometry3d pose;
  pose.matrix() = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(&v[16 * k]);
  return pose;
}

}  // namespace

void writePlanarObject(const std::string& path, const PlanarObjectData& d) {
  const hsize_t k = d.scenes.size();
  const int h = k ? d.scenes[0].depth.rows : 0, w = k ? d.scenes[0].depth.cols : 0;
  std::vector<float> depth;
  std::vector<std::uint8_t> mask;
  std::vector<double> intrinsics, cameras, objects, grasps, tcp_z, opening;
  std::vector<std::int64_t> noisy, offsets{0}, outcome;
  for (std::size_t i = 0; i < d.scenes.size(); ++i) {
    const PlanarObjectData::Scene& s = d.scenes[i];
    const std::string which = "not writing '" + path + "': scene " + std::to_string(i);
    if (s.depth.type() != CV_32FC1 || s.depth.rows != h || s.depth.cols != w) {
      throw PlanarDatasetError(which + ": depth must be CV_32FC1 of the first scene's size");
    }
    if (s.mask.type() != CV_8UC1 || s.mask.rows != h || s.mask.cols != w) {
      throw PlanarDatasetError(which + ": mask must be CV_8UC1 of the depth's size");
    }
    if (!s.view.camera_from_world.matrix().allFinite() ||
        !s.world_from_object.matrix().allFinite()) {
      throw PlanarDatasetError(which + ": pose is not finite");
    }
    for (int r = 0; r < h; ++r) {
      const float* dr = s.depth.ptr<float>(r);
      depth.insert(depth.end(), dr, dr + w);
      const std::uint8_t* mr = s.mask.ptr<std::uint8_t>(r);
      mask.insert(mask.end(), mr, mr + w);
    }
    const sim::CameraIntrinsics& in = s.view.intrinsics;
    intrinsics.insert(intrinsics.end(), {in.fx, in.fy, in.cx, in.cy});
    appendPose(s.view.camera_from_world, cameras);
    appendPose(s.world_from_object, objects);
    noisy.push_back(s.noisy ? 1 : 0);
    for (const PlanarLabel& l : s.labels) {
      grasps.insert(grasps.end(),
                    {l.grasp.x, l.grasp.y, l.grasp.angle, l.grasp.width, l.grasp.jaw});
      outcome.push_back(outcomeCode(l.outcome));
      tcp_z.push_back(l.tcp_z);
      opening.push_back(l.opening);
    }
    offsets.push_back(static_cast<std::int64_t>(outcome.size()));
  }
  const hsize_t n = outcome.size(), hh = static_cast<hsize_t>(h), ww = static_cast<hsize_t>(w);
  const std::string partial = path + ".partial";
  std::lock_guard<std::mutex> lock(data::hdf5Mutex());
  const hdf5::QuietHdf5 quiet;
  try {
    H5::FileCreatPropList create;
    H5::FileAccPropList access;
    access.setLibverBounds(H5F_LIBVER_EARLIEST, H5F_LIBVER_LATEST);
    H5::H5File file(partial, H5F_ACC_TRUNC, create, access);
    H5::Group root = file.openGroup("/");
    const auto f64 = [&](const char* name, const std::vector<hsize_t>& dims,
                         const std::vector<hsize_t>& chunk, const std::vector<double>& v) {
      hdf5::writeArray(root, name, dims, chunk, H5::PredType::IEEE_F64LE,
                       H5::PredType::NATIVE_DOUBLE, v.data(), false);
    };
    const auto i64 = [&](const char* name, hsize_t len, const std::vector<std::int64_t>& v) {
      hdf5::writeArray(root, name, {len}, {1024}, H5::PredType::STD_I64LE,
                       H5::PredType::NATIVE_INT64, v.data(), false);
    };
    hdf5::writeArray(root, "depth", {k, hh, ww}, {1, hh, ww}, H5::PredType::IEEE_F32LE,
                     H5::PredType::NATIVE_FLOAT, depth.data(), false);
    hdf5::writeArray(root, "mask", {k, hh, ww}, {1, hh, ww}, H5::PredType::STD_U8LE,
                     H5::PredType::NATIVE_UINT8, mask.data(), false);
    f64("intrinsics", {k, 4}, {64, 4}, intrinsics);
    f64("camera_from_world", {k, 4, 4}, {64, 4, 4}, cameras);
    f64("world_from_object", {k, 4, 4}, {64, 4, 4}, objects);
    i64("noisy", k, noisy);
    i64("grasp_offsets", k + 1, offsets);
    f64("grasps", {n, 5}, {1024, 5}, grasps);
    i64("grasp_outcome", n, outcome);
    f64("grasp_tcp_z", {n}, {1024}, tcp_z);
    f64("grasp_opening", {n}, {1024}, opening);
    hdf5::writeStringAttribute(root, "object", d.object);
    hdf5::writeStringAttribute(root, "family", d.family);
    hdf5::writeStringAttribute(root, "split", d.split);
    hdf5::writeStringAttribute(root, "mesh_file", d.mesh_file);
    hdf5::writeStringAttribute(root, "gripper", d.gripper);
    hdf5::writeDoubleAttribute(root, "density", d.density);
    hdf5::writeDoubleAttribute(root, "friction", d.friction);
    hdf5::writeDoubleAttribute(root, "table_z", d.table_z);
    root.close();
    file.close();
  } catch (const H5::Exception& e) {
    std::error_code ec;
    fs::remove(partial, ec);
    throw PlanarDatasetError("cannot write '" + path + "': " + e.getDetailMsg());
  }
  std::error_code ec;
  fs::rename(partial, path, ec);
  if (ec) throw PlanarDatasetError("cannot rename '" + partial + "' to '" + path + "'");
}

PlanarObjectData readPlanarObject(const std::string& path) {
  const auto fail = [&](const std::string& what) {
    return PlanarDatasetError("planar dataset file '" + path + "': " + what);
  };
  std::error_code ec;
  if (!fs::exists(path, ec)) throw fail("does not exist");
  std::lock_guard<std::mutex> lock(data::hdf5Mutex());
  const hdf5::QuietHdf5 quiet;
  PlanarObjectData d;
  try {
    H5::H5File file(path, H5F_ACC_RDONLY);
    const H5::Group root = file.openGroup("/");
    const auto open = [&](const char* name, H5T_class_t type,
                          const std::vector<hsize_t>* shape) -> H5::DataSet {
      if (H5Lexists(root.getId(), name, H5P_DEFAULT) <= 0)
        throw fail(std::string("missing dataset '") + name + "'");
      H5::DataSet ds = root.openDataSet(name);
      if (ds.getTypeClass() != type) throw fail(std::string("'") + name + "' has the wrong type");
      if (shape && hdf5::shapeOf(ds) != *shape)
        throw fail(std::string("'") + name + "' has the wrong shape");
      return ds;
    };
    const H5::DataSet depth_ds = open("depth", H5T_FLOAT, nullptr);
    const std::vector<hsize_t> ds = hdf5::shapeOf(depth_ds);
    if (ds.size() != 3) throw fail("'depth' must have shape (K,H,W)");
    const hsize_t k = ds[0], h = ds[1], w = ds[2];
    const std::vector<hsize_t> shape_khw{k, h, w}, shape_k4{k, 4}, shape_k44{k, 4, 4}, shape_k{k},
        shape_k1{k + 1};
    std::vector<float> depth(k * h * w);
    std::vector<std::uint8_t> mask(k * h * w);
    std::vector<double> intrinsics(4 * k), cameras(16 * k), objects(16 * k);
    std::vector<std::int64_t> noisy(k), offsets(k + 1);
    if (k > 0) {
      depth_ds.read(depth.data(), H5::PredType::NATIVE_FLOAT);
      open("mask", H5T_INTEGER, &shape_khw).read(mask.data(), H5::PredType::NATIVE_UINT8);
      open("intrinsics", H5T_FLOAT, &shape_k4).read(intrinsics.data(), H5::PredType::NATIVE_DOUBLE);
      open("camera_from_world", H5T_FLOAT, &shape_k44)
          .read(cameras.data(), H5::PredType::NATIVE_DOUBLE);
      open("world_from_object", H5T_FLOAT, &shape_k44)
          .read(objects.data(), H5::PredType::NATIVE_DOUBLE);
      open("noisy", H5T_INTEGER, &shape_k).read(noisy.data(), H5::PredType::NATIVE_INT64);
    }
    open("grasp_offsets", H5T_INTEGER, &shape_k1).read(offsets.data(), H5::PredType::NATIVE_INT64);
    const H5::DataSet outcome_ds = open("grasp_outcome", H5T_INTEGER, nullptr);
    const std::vector<hsize_t> os = hdf5::shapeOf(outcome_ds);
    if (os.size() != 1) throw fail("'grasp_outcome' must have shape (N,)");
    const hsize_t n = os[0];
    const std::vector<hsize_t> shape_n5{n, 5}, shape_n{n};
    std::vector<std::int64_t> outcome(n);
    std::vector<double> grasps(5 * n), tcp_z(n), opening(n);
    if (n > 0) {
      outcome_ds.read(outcome.data(), H5::PredType::NATIVE_INT64);
      open("grasps", H5T_FLOAT, &shape_n5).read(grasps.data(), H5::PredType::NATIVE_DOUBLE);
      open("grasp_tcp_z", H5T_FLOAT, &shape_n).read(tcp_z.data(), H5::PredType::NATIVE_DOUBLE);
      open("grasp_opening", H5T_FLOAT, &shape_n).read(opening.data(), H5::PredType::NATIVE_DOUBLE);
    }
    if (offsets.front() != 0 || offsets.back() != static_cast<std::int64_t>(n)) {
      throw fail("'grasp_offsets' must run from 0 to the number of grasps");
    }
    d.object = hdf5::readStringAttribute(root, "object");
    d.family = hdf5::readStringAttribute(root, "family");
    d.split = hdf5::readStringAttribute(root, "split");
    d.mesh_file = hdf5::readStringAttribute(root, "mesh_file");
    d.gripper = hdf5::readStringAttribute(root, "gripper");
    d.density = hdf5::readDoubleAttribute(root, "density", d.density);
    d.friction = hdf5::readDoubleAttribute(root, "friction", d.friction);
    d.table_z = hdf5::readDoubleAttribute(root, "table_z", d.table_z);
    const std::size_t plane = h * w;
    for (std::size_t i = 0; i < k; ++i) {
      PlanarObjectData::Scene s;
      s.depth =
          cv::Mat(static_cast<int>(h), static_cast<int>(w), CV_32FC1, depth.data() + i * plane)
              .clone();
      s.mask = cv::Mat(static_cast<int>(h), static_cast<int>(w), CV_8UC1, mask.data() + i * plane)
                   .clone();
      s.view.intrinsics.width = static_cast<int>(w);
      s.view.intrinsics.height = static_cast<int>(h);
      s.view.intrinsics.fx = intrinsics[4 * i];
      s.view.intrinsics.fy = intrinsics[4 * i + 1];
      s.view.intrinsics.cx = intrinsics[4 * i + 2];
      s.view.intrinsics.cy = intrinsics[4 * i + 3];
      s.view.camera_from_world = poseAt(cameras, i);
      s.view.table_z = d.table_z;
      s.world_from_object = poseAt(objects, i);
      s.noisy = noisy[i] != 0;
      if (offsets[i + 1] < offsets[i]) throw fail("'grasp_offsets' is not non-decreasing");
      for (std::int64_t j = offsets[i]; j < offsets[i + 1]; ++j) {
        const std::size_t g = static_cast<std::size_t>(j);
        PlanarLabel l;
        l.grasp.x = grasps[5 * g];
        l.grasp.y = grasps[5 * g + 1];
        l.grasp.angle = grasps[5 * g + 2];
        l.grasp.width = grasps[5 * g + 3];
        l.grasp.jaw = grasps[5 * g + 4];
        if (outcome[g] < 0 || outcome[g] > outcomeCode(PlanarOutcome::kInvalid)) {
          throw fail("'grasp_outcome' has an unknown code " + std::to_string(outcome[g]));
        }
        l.outcome = static_cast<PlanarOutcome>(outcome[g]);
        l.grasp.score = l.outcome == PlanarOutcome::kSuccess ? 1.0 : 0.0;
        l.tcp_z = tcp_z[g];
        l.opening = opening[g];
        s.labels.push_back(l);
      }
      d.scenes.push_back(std::move(s));
    }
  } catch (const H5::Exception& e) {
    throw fail(e.getDetailMsg());
  }
  return d;
}

PlanarManifest PlanarManifest::read(const std::string& dir) {
  const fs::path path = fs::path(dir) / "manifest.json";
  std::ifstream in(path);
  if (!in)
    throw PlanarDatasetError("planar dataset manifest '" + path.string() + "' does not exist");
  PlanarManifest m;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    m.gripper = j.at("gripper").get<std::string>();
    m.image_width = j.at("image_width").get<int>();
    m.image_height = j.at("image_height").get<int>();
    m.config_yaml = j.value("config_yaml", std::string());
    for (const nlohmann::json& o : j.at("objects")) {
      PlanarManifestEntry e;
      e.name = o.at("name").get<std::string>();
      e.family = o.at("family").get<std::string>();
      e.split = o.at("split").get<std::string>();
      e.seed = o.at("seed").get<std::uint64_t>();
      e.file = o.at("file").get<std::string>();
      e.mesh_file = o.at("mesh_file").get<std::string>();
      e.num_scenes = o.at("num_scenes").get<int>();
      e.num_successes = o.at("num_successes").get<int>();
      e.num_trials = o.at("num_trials").get<int>();
      m.objects.push_back(std::move(e));
    }
  } catch (const nlohmann::json::exception& e) {
    throw PlanarDatasetError("planar dataset manifest '" + path.string() +
                             "' is malformed: " + e.what());
  }
  return m;
}

void PlanarManifest::write(const std::string& dir) const {
  nlohmann::ordered_json j;
  j["format"] = "graspldm_planar_dataset/1";
  j["gripper"] = gripper;
  j["image_width"] = image_width;
  j["image_height"] = image_height;
  j["num_objects"] = objects.size();
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const PlanarManifestEntry& e : objects) {
    nlohmann::ordered_json o;
    o["name"] = e.name;
    o["family"] = e.family;
    o["split"] = e.split;
    o["seed"] = e.seed;
    o["file"] = e.file;
    o["mesh_file"] = e.mesh_file;
    o["num_scenes"] = e.num_scenes;
    o["num_successes"] = e.num_successes;
    o["num_trials"] = e.num_trials;
    list.push_back(std::move(o));
  }
  j["objects"] = std::move(list);
  j["config_yaml"] = config_yaml;
  std::error_code ec;
  fs::create_directories(dir, ec);
  try {
    data::writeTextAtomically((fs::path(dir) / "manifest.json").string(), j.dump(2) + "\n");
  } catch (const data::AcronymError& e) {
    throw PlanarDatasetError(e.what());
  }
}

PlanarDatasetReader::PlanarDatasetReader(const std::string& dir)
    : root_(fs::absolute(dir).lexically_normal().string()), manifest_(PlanarManifest::read(dir)) {}

std::vector<PlanarManifestEntry> PlanarDatasetReader::split(const std::string& name) const {
  std::vector<PlanarManifestEntry> out;
  for (const PlanarManifestEntry& e : manifest_.objects) {
    if (e.split == name) out.push_back(e);
  }
  return out;
}

std::size_t PlanarDatasetReader::indexOf(const std::string& object) const {
  for (std::size_t i = 0; i < manifest_.objects.size(); ++i) {
    if (manifest_.objects[i].name == object) return i;
  }
  throw PlanarDatasetError("planar dataset '" + root_ + "' has no object '" + object + "'");
}

std::string PlanarDatasetReader::meshPath(const std::string& object) const {
  return (fs::path(root_) / manifest_.objects[indexOf(object)].mesh_file).string();
}

PlanarScene PlanarDatasetReader::loadScene(const std::string& object, int k) const {
  return loadScene(indexOf(object), k);
}

PlanarScene PlanarDatasetReader::loadScene(std::size_t object_index, int k) const {
  if (object_index >= manifest_.objects.size()) {
    throw PlanarDatasetError("planar dataset '" + root_ + "': object index " +
                             std::to_string(object_index) + " out of range");
  }
  const PlanarManifestEntry& e = manifest_.objects[object_index];
  PlanarObjectData d = readPlanarObject((fs::path(root_) / e.file).string());
  if (k < 0 || k >= static_cast<int>(d.scenes.size())) {
    throw PlanarDatasetError("planar dataset '" + root_ + "': " + e.name + " has " +
                             std::to_string(d.scenes.size()) + " scenes, no scene " +
                             std::to_string(k));
  }
  PlanarObjectData::Scene& s = d.scenes[static_cast<std::size_t>(k)];
  PlanarScene out;
  out.object = e.name;
  out.index = k;
  out.depth = s.depth;
  out.mask = s.mask;
  out.view = s.view;
  out.world_from_object = s.world_from_object;
  out.noisy = s.noisy;
  out.mesh_path = (fs::path(root_) / e.mesh_file).string();
  out.density = d.density;
  out.friction = d.friction;
  for (const PlanarLabel& l : s.labels) {
    if (l.outcome == PlanarOutcome::kSuccess)
      out.successes.push_back(l.grasp);
    else
      out.failures.push_back(l);
  }
  return out;
}

}  // namespace graspldm_ros::planar

#include "graspldm_ros/model/training_data.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <yaml-cpp/yaml.h>

#include "graspldm_ros/data/grasp_dataset.h"
#include "graspldm_ros/model/grasp_ldm.h"

namespace graspldm_ros::model {

namespace {
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
}

std::size_t TrainingObject::numSuccesses() const {
  return static_cast<std::size_t>(std::count(success.begin(), success.end(), 1));
}

void TrainingObject::validate() const {
  const std::size_t n = grasps.size();
  if (success.size() != n || width.size() != n || qualities.size() != n) {
    throw ModelError("training object " + name + ": grasp columns differ in length");
  }
  for (const auto& v : views) {
    if (v.points.cols() == 0) throw ModelError("training object " + name + ": empty view");
  }
}

TrainingSet loadTrainingSet(const std::string& dir, int* skipped) {
  TrainingSet set;
  data::DatasetManifest manifest;
  try {
    manifest = data::DatasetManifest::read(dir);
  } catch (const std::exception& e) {
    throw ModelError(std::string("dataset: ") + e.what());
  }
  set.gripper = manifest.gripper;
  set.provenance["dataset"] = dir;
  set.provenance["manifest"] = dir + "/manifest.json";
  // The generation seeds (object library, grasp sampling) from the config kept in the manifest.
  try {
    const YAML::Node config = YAML::Load(manifest.config_yaml);
    std::string seeds;
    for (const char* section : {"objects", "sampling"}) {
      if (config[section] && config[section]["seed"]) {
        seeds += (seeds.empty() ? "" : ", ") + std::string(section) + " " +
                 config[section]["seed"].as<std::string>();
      }
    }
    if (!seeds.empty()) set.provenance["dataset_seed"] = seeds;
  } catch (const YAML::Exception&) {
    // Provenance only: a manifest without a parsable config still trains.
  }
  int skip = 0;
  for (const auto& entry : manifest.objects) {
    if (entry.split != "train" && entry.split != "val") continue;
    const std::string path = dir + "/" + entry.grasp_file;
    data::DatasetObject object;
    try {
      object = data::readDatasetObject(path, true);
    } catch (const std::exception& e) {
      throw ModelError(std::string("dataset: ") + e.what());
    }
    const auto& g = object.grasps;
    TrainingObject t;
    t.name = entry.name;
    const std::size_t n = g.size();
    auto column = [&](const char* group, const char* name) -> const std::vector<double>* {
      return g.hasQuality(group, name) ? &g.quality(group, name).values : nullptr;
    };
    const auto* label = column(data::kBulletGroup, data::kObjectInGripper);
    if (!label) throw ModelError(path + ": no grasps/qualities/bullet/object_in_gripper label");
    const auto* eps = column(data::kAnalyticGroup, "epsilon");
    const auto* fc = column(data::kAnalyticGroup, "force_closure");
    const auto* vol = column(data::kAnalyticGroup, "volume");
    const auto* dist = column(data::kAnalyticGroup, "distance_to_center");
    const auto* width = column(data::kAnalyticGroup, "contact_width");
    auto at = [](const std::vector<double>* c, std::size_t i) {
      return c ? static_cast<float>((*c)[i]) : kNaN;
    };
    for (std::size_t i = 0; i < n; ++i) {
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.matrix() = g.transforms[i];
      t.grasps.push_back(pose);
      t.success.push_back((*label)[i] > 0.5 ? 1 : 0);
      t.width.push_back(at(width, i));
      t.qualities.push_back(
          {static_cast<float>(t.success.back()), at(eps, i), at(fc, i), at(vol, i), at(dist, i)});
    }
    for (const auto& v : object.views) {
      if (v.points.cols() == 0) continue;
      t.views.push_back({v.points, v.world_from_object, v.world_from_camera.translation()});
    }
    if (t.views.empty() || t.numSuccesses() == 0) {
      ++skip;
      continue;
    }
    t.validate();
    (entry.split == "train" ? set.train : set.val).push_back(std::move(t));
  }
  if (skipped) *skipped = skip;
  if (set.train.empty()) throw ModelError("dataset " + dir + ": no usable training objects");
  return set;
}

namespace {

struct Box {
  Eigen::Vector3d half;  // half extents; the mesh frame origin is the bottom-face centre
};

// Visible-surface samples of a box resting on the table, seen from `camera` (world frame).
Eigen::Matrix3Xf sampleBoxView(const Box& box, const Eigen::Isometry3d& world_from_object,
                               const Eigen::Vector3d& camera, int count, std::mt19937_64& rng) {
  struct Face {
    Eigen::Vector3d centre, u, v;  // centre ± u ± v spans the face (object frame)
    double area;
  };
  std::vector<Face> faces;
  const Eigen::Vector3d h = box.half;
  const Eigen::Vector3d c(0, 0, h.z());
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {-1, 1}) {
      if (axis == 2 && sign < 0) continue;  // on the table
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[axis] = sign;
      const Eigen::Vector3d centre = c + n.cwiseProduct(h);
      const Eigen::Vector3d nw = world_from_object.linear() * n;
      if (nw.dot(camera - world_from_object * centre) <= 0) continue;
      Eigen::Vector3d u = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
      u[(axis + 1) % 3] = h[(axis + 1) % 3];
      v[(axis + 2) % 3] = h[(axis + 2) % 3];
      faces.push_back({centre, u, v, 4 * u.norm() * v.norm()});
    }
  }
  std::vector<double> areas;
  for (const auto& f : faces) areas.push_back(f.area);
  std::discrete_distribution<int> pick(areas.begin(), areas.end());
  std::uniform_real_distribution<double> uni(-1, 1);
  std::normal_distribution<double> noise(0, 0.001);
  Eigen::Matrix3Xf points(3, count);
  for (int i = 0; i < count; ++i) {
    const Face& f = faces[pick(rng)];
    Eigen::Vector3d p = f.centre + uni(rng) * f.u + uni(rng) * f.v;
    p = world_from_object * p + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    points.col(i) = p.cast<float>();
  }
  return points;
}

Eigen::Vector3d axisVector(int axis, int sign) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  v[axis] = sign;
  return v;
}

}  // namespace

TrainingSet makeToyTrainingSet(int train_objects, int val_objects, int views_per_object,
                               int grasps_per_object, std::uint64_t seed, double max_width,
                               double tcp_depth) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  TrainingSet set;
  set.provenance["dataset"] = "toy boxes (seed " + std::to_string(seed) + ")";
  const Eigen::Vector3d camera(0.6, 0.0, 0.5);
  const double finger_reach = 0.04;  // TCP at most this deep behind the first surface
  for (int o = 0; o < train_objects + val_objects; ++o) {
    Box box;
    box.half =
        Eigen::Vector3d(0.012 + 0.02 * uni(rng), 0.02 + 0.035 * uni(rng), 0.03 + 0.05 * uni(rng));
    TrainingObject t;
    t.name = "box_" + std::to_string(o);
    const Eigen::Vector3d centre(0, 0, box.half.z());
    for (int i = 0; i < grasps_per_object; ++i) {
      // Approach along a box axis from a side or from above (never from below), closing along
      // another axis, with jitter; TCP anywhere in the box grown by 2 cm.
      int approach_axis = static_cast<int>(uni(rng) * 3);
      int approach_sign = uni(rng) < 0.5 ? -1 : 1;
      if (approach_axis == 2) approach_sign = -1;  // from above: approach points down
      int close_axis = (approach_axis + 1 + static_cast<int>(uni(rng) * 2)) % 3;
      Eigen::Vector3d z = axisVector(approach_axis, approach_sign);
      Eigen::Vector3d x = axisVector(close_axis, uni(rng) < 0.5 ? -1 : 1);
      const double jitter = 0.35 * (uni(rng) - 0.5);  // ±10° about the closing axis
      z = Eigen::AngleAxisd(jitter, x) * z;
      const Eigen::Vector3d y = z.cross(x);
      Eigen::Matrix3d r;
      r << x, y, z;
      Eigen::Vector3d tcp;
      for (int k = 0; k < 3; ++k) tcp[k] = centre[k] + (2 * uni(rng) - 1) * (box.half[k] + 0.02);
      if (uni(rng) < 0.6) {
        // Most candidates near a reachable surface, as an antipodal sampler would propose.
        for (int k = 0; k < 3; ++k) tcp[k] = centre[k] + (2 * uni(rng) - 1) * (box.half[k] - 0.004);
        const double depth = 0.004 + (finger_reach - 0.002) * uni(rng);
        tcp[approach_axis] =
            centre[approach_axis] - approach_sign * (box.half[approach_axis] - depth);
      }
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear() = r;
      pose.translation() = tcp - r.col(2) * tcp_depth;
      // Label: TCP inside the box, not deeper than the finger reach behind the surface it
      // comes from, and the box narrower than the opening across the closing axis.
      const Eigen::Vector3d rel = tcp - centre;
      bool inside = true;
      for (int k = 0; k < 3; ++k) inside = inside && std::abs(rel[k]) < box.half[k] - 0.003;
      const double depth = box.half[approach_axis] + approach_sign * rel[approach_axis];
      const double width = 2 * box.half[close_axis];
      const bool ok = inside && depth < finger_reach && width < max_width - 0.005;
      t.grasps.push_back(pose);
      t.success.push_back(ok ? 1 : 0);
      t.width.push_back(inside ? static_cast<float>(width) : kNaN);
      // Synthetic qualities: centred grasps score higher; failures have none.
      const double offset = std::abs(rel[(close_axis + 1) % 3]) / box.half[(close_axis + 1) % 3];
      const Eigen::Vector3d axis_dir = r.col(0);
      const double dist = (rel - rel.dot(axis_dir) * axis_dir).norm();
      const float eps = ok ? static_cast<float>(0.2 * (1 - std::min(1.0, offset))) : 0.0f;
      t.qualities.push_back(
          {ok ? 1.0f : 0.0f, eps, ok ? 1.0f : 0.0f, eps * eps, static_cast<float>(dist)});
    }
    for (int k = 0; k < views_per_object; ++k) {
      Eigen::Isometry3d w = Eigen::Isometry3d::Identity();
      w.linear() = Eigen::AngleAxisd(2 * M_PI * uni(rng), Eigen::Vector3d::UnitZ()).matrix();
      w.translation() = Eigen::Vector3d(0.2 * uni(rng) - 0.1, 0.2 * uni(rng) - 0.1, 0.0);
      t.views.push_back(
          {sampleBoxView(box, w, camera, 600 + static_cast<int>(400 * uni(rng)), rng), w, camera});
    }
    t.validate();
    (o < train_objects ? set.train : set.val).push_back(std::move(t));
  }
  return set;
}

}  // namespace graspldm_ros::model

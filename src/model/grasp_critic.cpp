#include "graspldm_ros/model/grasp_critic.h"

#include <algorithm>
#include <cmath>

#include <yaml-cpp/yaml.h>

#include "config_yaml.h"
#include "graspldm_ros/model/grasp_ldm.h"

namespace graspldm_ros::model {

void CriticConfig::validate() const {
  auto fail = [](const std::string& what) { throw ModelError("critic config: " + what); };
  if (points < 1) fail("points must be ≥ 1");
  if (!(margin_x >= 0) || !(half_y > 0) || !(behind_tcp > 0) || !(beyond_tcp > 0))
    fail("the crop box needs positive extents");
  if (!(height_scale > 0)) fail("height_scale must be positive");
  if (point_mlp.empty() || head_mlp.empty()) fail("point_mlp and head_mlp need at least one layer");
  for (int w : point_mlp)
    if (w < 1) fail("layer widths must be ≥ 1");
  for (int w : head_mlp)
    if (w < 1) fail("layer widths must be ≥ 1");
  if (!(tcp_depth > 0) || !(max_width > 0)) fail("tcp_depth and max_width must be positive");
}

void criticBox(const CriticConfig& c, Eigen::Vector3f* half, Eigen::Vector3f* centre) {
  // x over the open fingers + margin, z from behind the palm to past the fingertips.
  const double z_lo = c.tcp_depth - c.behind_tcp, z_hi = c.tcp_depth + c.beyond_tcp;
  *half = Eigen::Vector3d(c.max_width / 2 + c.margin_x, c.half_y, (z_hi - z_lo) / 2).cast<float>();
  *centre = Eigen::Vector3d(0.0, 0.0, (z_lo + z_hi) / 2).cast<float>();
}

std::array<Eigen::Vector3d, 4> criticHeightPoints(const CriticConfig& c) {
  const double half_open = c.max_width / 2, tip = c.tcp_depth + 0.01, palm = c.tcp_depth - 0.04;
  return {Eigen::Vector3d(half_open, 0.0, tip), Eigen::Vector3d(-half_open, 0.0, tip),
          Eigen::Vector3d(0.0, 0.0, c.tcp_depth), Eigen::Vector3d(0.0, 0.0, palm)};
}

int criticPointDims(const CriticConfig& c) { return c.view_features ? 6 : 3; }
int criticFeatureCount(const CriticConfig& c) { return kCriticFeatures + (c.view_features ? 3 : 0); }

int cropForCritic(const Eigen::Matrix3Xf& cloud, float min_z, const Eigen::Isometry3d& grasp,
                  const CriticConfig& c, std::mt19937_64& rng, float* points_out,
                  float* features_out, int* index_out, const Eigen::Vector3d* camera) {
  Eigen::Vector3f half, centre;
  criticBox(c, &half, &centre);
  const float hx = half.x(), hy = half.y(), hz = half.z(), zc = centre.z();
  const float z_lo = zc - hz, z_hi = zc + hz;
  const Eigen::Matrix3f r_t = grasp.linear().transpose().cast<float>();
  const Eigen::Vector3f t = grasp.translation().cast<float>();

  // Reservoir sampling keeps a uniform subset of the inside points in one pass.
  const int k = c.points, dims = criticPointDims(c);
  int inside = 0;
  for (Eigen::Index i = 0; i < cloud.cols(); ++i) {
    const Eigen::Vector3f p = r_t * (cloud.col(i) - t);
    if (std::abs(p.x()) > hx || std::abs(p.y()) > hy || p.z() < z_lo || p.z() > z_hi) continue;
    int slot = inside;
    if (inside >= k) {
      slot = static_cast<int>(std::uniform_int_distribution<long>(0, inside)(rng));
      if (slot >= k) slot = -1;
    }
    if (slot >= 0) {
      if (index_out) index_out[slot] = static_cast<int>(i);
      points_out[dims * slot + 0] = p.x() / hx;
      points_out[dims * slot + 1] = p.y() / hy;
      points_out[dims * slot + 2] = (p.z() - zc) / hz;
    }
    ++inside;
  }
  const int kept = std::min(inside, k);
  // Repeating points does not change a max pool, so fewer points are padded by cycling.
  for (int slot = kept; slot < k; ++slot) {
    for (int d = 0; d < 3; ++d)
      points_out[dims * slot + d] = kept > 0 ? points_out[dims * (slot % kept) + d] : 0.0f;
    if (index_out) index_out[slot] = kept > 0 ? index_out[slot % kept] : -1;
  }

  const auto height = [&](const Eigen::Vector3d& in_gripper) {
    const double z = (grasp * in_gripper).z() - min_z;
    return static_cast<float>(std::clamp(z / c.height_scale, -4.0, 4.0));
  };
  const auto q = criticHeightPoints(c);
  features_out[0] = static_cast<float>(std::log1p(inside) / std::log1p(1024.0));
  for (int j = 0; j < 4; ++j) features_out[1 + j] = height(q[j]);
  features_out[5] = static_cast<float>(grasp.linear()(2, 2));  // approach · world z
  if (c.view_features) {
    Eigen::Vector3f view = Eigen::Vector3f::Zero();
    if (camera) {
      const Eigen::Vector3d to_camera = *camera - grasp * Eigen::Vector3d(0.0, 0.0, c.tcp_depth);
      if (to_camera.norm() > 1e-6) view = (grasp.linear().transpose() * to_camera.normalized()).cast<float>();
    }
    for (int slot = 0; slot < k; ++slot)
      for (int d = 0; d < 3; ++d) points_out[dims * slot + 3 + d] = view[d];
    for (int d = 0; d < 3; ++d) features_out[kCriticFeatures + d] = view[d];
  }
  return inside;
}

void readCriticKeys(const YAML::Node& node, CriticConfig& c, const std::string& where) {
  detail::readKey(node, "points", c.points, where);
  detail::readKey(node, "margin_x", c.margin_x, where);
  detail::readKey(node, "half_y", c.half_y, where);
  detail::readKey(node, "behind_tcp", c.behind_tcp, where);
  detail::readKey(node, "beyond_tcp", c.beyond_tcp, where);
  detail::readKey(node, "height_scale", c.height_scale, where);
  detail::readKey(node, "point_mlp", c.point_mlp, where);
  detail::readKey(node, "head_mlp", c.head_mlp, where);
  detail::readKey(node, "gripper", c.gripper, where);
  detail::readKey(node, "tcp_depth", c.tcp_depth, where);
  detail::readKey(node, "max_width", c.max_width, where);
  detail::readKey(node, "view_features", c.view_features, where);
}

CriticConfig readCriticConfig(const std::string& path) {
  const YAML::Node node = detail::loadYamlMap(path);
  CriticConfig c;
  const std::string where = path + ": critic config: ";
  readCriticKeys(node, c, where);
  if (const YAML::Node t = node["training"]) {
    if (!t.IsMap()) throw ModelError(where + "training must be a map");
    for (const auto& kv : t) c.training[kv.first.as<std::string>()] = kv.second.as<std::string>();
  }
  try {
    c.validate();
  } catch (const ModelError& e) {
    throw ModelError(path + ": " + e.what());
  }
  return c;
}

void writeCriticConfig(const std::string& path, const CriticConfig& c) {
  YAML::Emitter out;
  out.SetDoublePrecision(9);
  out << YAML::BeginMap;
  out << YAML::Key << "points" << YAML::Value << c.points;
  out << YAML::Key << "margin_x" << YAML::Value << c.margin_x;
  out << YAML::Key << "half_y" << YAML::Value << c.half_y;
  out << YAML::Key << "behind_tcp" << YAML::Value << c.behind_tcp;
  out << YAML::Key << "beyond_tcp" << YAML::Value << c.beyond_tcp;
  out << YAML::Key << "height_scale" << YAML::Value << c.height_scale;
  out << YAML::Key << "point_mlp" << YAML::Value;
  detail::emitFlow(out, c.point_mlp);
  out << YAML::Key << "head_mlp" << YAML::Value;
  detail::emitFlow(out, c.head_mlp);
  out << YAML::Key << "gripper" << YAML::Value << c.gripper;
  out << YAML::Key << "tcp_depth" << YAML::Value << c.tcp_depth;
  out << YAML::Key << "max_width" << YAML::Value << c.max_width;
  if (c.view_features) out << YAML::Key << "view_features" << YAML::Value << true;
  if (!c.training.empty()) {
    out << YAML::Key << "training" << YAML::Value << YAML::BeginMap;
    for (const auto& [key, value] : c.training) out << YAML::Key << key << YAML::Value << value;
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  detail::writeTextAtomically(
      path, "# Local grasp critic of a GraspLDM model (graspldm_ros, grasp_critic.h).\n" +
                std::string(out.c_str()) + "\n");
}

}  // namespace graspldm_ros::model

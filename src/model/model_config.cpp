#include "graspldm_ros/model/model_config.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "config_yaml.h"
#include "graspldm_ros/model/grasp_ldm.h"

namespace graspldm_ros::model {

bool qualityIsProbability(int index) { return index == 0 || index == 2; }

void ModelConfig::validate() const {
  auto fail = [](const std::string& what) { throw ModelError("model config: " + what); };
  const EncoderConfig& e = encoder;
  if (gripper.empty()) fail("gripper is empty");
  if (rotation != "6d" && rotation != "mrp") fail("rotation must be 6d or mrp, got " + rotation);
  if (!(position_scale > 0) || !(mrp_scale > 0)) fail("scales must be positive");
  if (!(max_width > min_width)) fail("max_width must exceed min_width");
  if (e.num_points < 1 || e.min_points < 1) fail("num_points and min_points must be ≥ 1");
  if (e.sa1_centroids < 1 || e.sa1_centroids > e.num_points)
    fail("sa1_centroids must be in [1, num_points]");
  if (e.sa2_centroids < 1 || e.sa2_centroids > e.sa1_centroids)
    fail("sa2_centroids must be in [1, sa1_centroids]");
  if (e.sa1_neighbours < 1 || e.sa2_neighbours < 1) fail("neighbour counts must be ≥ 1");
  if (e.sa1_mlp.empty() || e.sa2_mlp.empty() || e.global_mlp.empty())
    fail("encoder MLPs must have at least one layer");
  if (e.shape_latent < 1 || vae.hidden < 1 || vae.latent < 1 || vae.encoder_blocks < 0 ||
      vae.decoder_blocks < 0)
    fail("VAE sizes must be positive");
  if (diffusion.steps < 2) fail("diffusion steps must be ≥ 2");
  if (diffusion.schedule != "cosine" && diffusion.schedule != "linear")
    fail("diffusion schedule must be cosine or linear, got " + diffusion.schedule);
  if (diffusion.schedule == "linear" &&
      !(diffusion.beta_start > 0 && diffusion.beta_end >= diffusion.beta_start &&
        diffusion.beta_end < 1))
    fail("linear schedule needs 0 < beta_start ≤ beta_end < 1");
  if (diffusion.hidden < 1 || diffusion.blocks < 0 || diffusion.time_features < 2 ||
      diffusion.time_features % 2 != 0)
    fail("denoiser sizes must be positive (time_features even)");
  if (!(diffusion.clip > 0)) fail("diffusion clip must be positive");
  if (quality_mean.size() != 5 || quality_std.size() != 5) fail("quality_mean/std need 5 values");
  for (double s : quality_std)
    if (!(s > 0) || !std::isfinite(s)) fail("quality_std must be positive");
}

namespace detail {

void readModelKeys(ConfigMap& node, ModelConfig& c) {
  node.read("gripper", c.gripper);
  node.read("tcp_depth", c.tcp_depth);
  node.read("min_width", c.min_width);
  node.read("max_width", c.max_width);
  node.read("position_scale", c.position_scale);
  node.read("rotation", c.rotation);
  node.read("mrp_scale", c.mrp_scale);
  if (node.has("encoder")) {
    ConfigMap e = node.section("encoder");
    e.read("num_points", c.encoder.num_points);
    e.read("min_points", c.encoder.min_points);
    e.read("sa1_centroids", c.encoder.sa1_centroids);
    e.read("sa1_neighbours", c.encoder.sa1_neighbours);
    e.read("sa1_mlp", c.encoder.sa1_mlp);
    e.read("sa2_centroids", c.encoder.sa2_centroids);
    e.read("sa2_neighbours", c.encoder.sa2_neighbours);
    e.read("sa2_mlp", c.encoder.sa2_mlp);
    e.read("global_mlp", c.encoder.global_mlp);
    e.read("shape_latent", c.encoder.shape_latent);
  }
  if (node.has("vae")) {
    ConfigMap v = node.section("vae");
    v.read("hidden", c.vae.hidden);
    v.read("encoder_blocks", c.vae.encoder_blocks);
    v.read("decoder_blocks", c.vae.decoder_blocks);
    v.read("latent", c.vae.latent);
  }
  if (node.has("diffusion")) {
    ConfigMap d = node.section("diffusion");
    d.read("steps", c.diffusion.steps);
    d.read("schedule", c.diffusion.schedule);
    d.read("beta_start", c.diffusion.beta_start);
    d.read("beta_end", c.diffusion.beta_end);
    d.read("hidden", c.diffusion.hidden);
    d.read("blocks", c.diffusion.blocks);
    d.read("time_features", c.diffusion.time_features);
    d.read("clip", c.diffusion.clip);
  }
  if (node.has("normalisation")) {
    ConfigMap q = node.section("normalisation");
    // Written for the reader's benefit; when present it must be the order the values are in.
    std::vector<std::string> names;
    if (q.read("quality_names", names) && names != qualityNames()) {
      std::string expected;
      for (const auto& n : qualityNames()) expected += (expected.empty() ? "" : ", ") + n;
      q.fail("quality_names", "must be [" + expected + "]");
    }
    q.read("quality_mean", c.quality_mean);
    q.read("quality_std", c.quality_std);
  }
  // Provenance: free keys, any values (a nested value is kept as its YAML text).
  if (const YAML::Node t = node.value("training")) {
    if (!t.IsMap()) node.fail("training", "must be a map, got " + core::yaml::describe(t));
    for (const auto& kv : t) {
      c.training[kv.first.as<std::string>()] =
          kv.second.IsScalar() ? kv.second.as<std::string>() : YAML::Dump(kv.second);
    }
  }
}

}  // namespace detail

namespace {

ModelConfig finishModelConfig(detail::ConfigMap& node, ModelConfig c) {
  detail::readModelKeys(node, c);
  node.finish();
  try {
    c.validate();
  } catch (const ModelError& e) {
    core::yaml::raise<ModelError>({"", node.source().file}, 0, e.what());  // "model config: …"
  }
  return c;
}

}  // namespace

ModelConfig modelConfigFromYaml(const YAML::Node& node, ModelConfig c) {
  if (!node) return c;
  detail::ConfigMap map(node, {"model config", "(YAML node)"});
  return finishModelConfig(map, std::move(c));
}

ModelConfig readModelConfig(const std::string& path) {
  detail::ConfigMap map = detail::loadConfigMap(path, "model config");
  return finishModelConfig(map, ModelConfig{});
}

std::string modelConfigToYaml(const ModelConfig& c) {
  YAML::Emitter out;
  out.SetDoublePrecision(9);
  auto flow = [&out](const auto& values) { detail::emitFlow(out, values); };
  out << YAML::BeginMap;
  out << YAML::Key << "gripper" << YAML::Value << c.gripper;
  out << YAML::Key << "tcp_depth" << YAML::Value << c.tcp_depth;
  out << YAML::Key << "min_width" << YAML::Value << c.min_width;
  out << YAML::Key << "max_width" << YAML::Value << c.max_width;
  out << YAML::Key << "position_scale" << YAML::Value << c.position_scale;
  out << YAML::Key << "rotation" << YAML::Value << c.rotation;
  out << YAML::Key << "mrp_scale" << YAML::Value << c.mrp_scale;
  out << YAML::Key << "encoder" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "num_points" << YAML::Value << c.encoder.num_points;
  out << YAML::Key << "min_points" << YAML::Value << c.encoder.min_points;
  out << YAML::Key << "sa1_centroids" << YAML::Value << c.encoder.sa1_centroids;
  out << YAML::Key << "sa1_neighbours" << YAML::Value << c.encoder.sa1_neighbours;
  out << YAML::Key << "sa1_mlp" << YAML::Value;
  flow(c.encoder.sa1_mlp);
  out << YAML::Key << "sa2_centroids" << YAML::Value << c.encoder.sa2_centroids;
  out << YAML::Key << "sa2_neighbours" << YAML::Value << c.encoder.sa2_neighbours;
  out << YAML::Key << "sa2_mlp" << YAML::Value;
  flow(c.encoder.sa2_mlp);
  out << YAML::Key << "global_mlp" << YAML::Value;
  flow(c.encoder.global_mlp);
  out << YAML::Key << "shape_latent" << YAML::Value << c.encoder.shape_latent;
  out << YAML::EndMap;
  out << YAML::Key << "vae" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "hidden" << YAML::Value << c.vae.hidden;
  out << YAML::Key << "encoder_blocks" << YAML::Value << c.vae.encoder_blocks;
  out << YAML::Key << "decoder_blocks" << YAML::Value << c.vae.decoder_blocks;
  out << YAML::Key << "latent" << YAML::Value << c.vae.latent;
  out << YAML::EndMap;
  out << YAML::Key << "diffusion" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "steps" << YAML::Value << c.diffusion.steps;
  out << YAML::Key << "schedule" << YAML::Value << c.diffusion.schedule;
  out << YAML::Key << "beta_start" << YAML::Value << c.diffusion.beta_start;
  out << YAML::Key << "beta_end" << YAML::Value << c.diffusion.beta_end;
  out << YAML::Key << "hidden" << YAML::Value << c.diffusion.hidden;
  out << YAML::Key << "blocks" << YAML::Value << c.diffusion.blocks;
  out << YAML::Key << "time_features" << YAML::Value << c.diffusion.time_features;
  out << YAML::Key << "clip" << YAML::Value << c.diffusion.clip;
  out << YAML::EndMap;
  out << YAML::Key << "normalisation" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "quality_names" << YAML::Value;
  flow(qualityNames());
  out << YAML::Key << "quality_mean" << YAML::Value;
  flow(c.quality_mean);
  out << YAML::Key << "quality_std" << YAML::Value;
  flow(c.quality_std);
  out << YAML::EndMap;
  if (!c.training.empty()) {
    out << YAML::Key << "training" << YAML::Value << YAML::BeginMap;
    for (const auto& [key, value] : c.training) out << YAML::Key << key << YAML::Value << value;
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

void writeModelConfig(const std::string& path, const ModelConfig& config) {
  detail::writeTextAtomically(
      path, "# GraspLDM model (graspldm_ros): architecture, normalisation and provenance.\n" +
                modelConfigToYaml(config));
}

namespace detail {

ConfigMap loadConfigMap(const std::string& path, const std::string& prefix) {
  ConfigMap map = ConfigMap::loadFile(path, prefix);
  if (map.empty()) map.failHere("empty file (expected a YAML map)");
  return map;
}

void writeTextAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream file(tmp);
    file << text;
    if (!file) throw ModelError("cannot write " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw ModelError("cannot rename to " + path);
}

}  // namespace detail

}  // namespace graspldm_ros::model

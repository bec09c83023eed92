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

namespace {

template <typename T>
void get(const YAML::Node& node, const std::string& key, T& value, const std::string& where) {
  detail::readKey(node, key, value, "model config: " + where);
}

}  // namespace

ModelConfig modelConfigFromYaml(const YAML::Node& node, ModelConfig c) {
  if (!node) return c;
  if (!node.IsMap()) throw ModelError("model config: expected a map");
  get(node, "gripper", c.gripper, "");
  get(node, "tcp_depth", c.tcp_depth, "");
  get(node, "min_width", c.min_width, "");
  get(node, "max_width", c.max_width, "");
  get(node, "position_scale", c.position_scale, "");
  get(node, "rotation", c.rotation, "");
  get(node, "mrp_scale", c.mrp_scale, "");
  if (const YAML::Node e = node["encoder"]) {
    const std::string w = "encoder.";
    get(e, "num_points", c.encoder.num_points, w);
    get(e, "min_points", c.encoder.min_points, w);
    get(e, "sa1_centroids", c.encoder.sa1_centroids, w);
    get(e, "sa1_neighbours", c.encoder.sa1_neighbours, w);
    get(e, "sa1_mlp", c.encoder.sa1_mlp, w);
    get(e, "sa2_centroids", c.encoder.sa2_centroids, w);
    get(e, "sa2_neighbours", c.encoder.sa2_neighbours, w);
    get(e, "sa2_mlp", c.encoder.sa2_mlp, w);
    get(e, "global_mlp", c.encoder.global_mlp, w);
    get(e, "shape_latent", c.encoder.shape_latent, w);
  }
  if (const YAML::Node v = node["vae"]) {
    const std::string w = "vae.";
    get(v, "hidden", c.vae.hidden, w);
    get(v, "encoder_blocks", c.vae.encoder_blocks, w);
    get(v, "decoder_blocks", c.vae.decoder_blocks, w);
    get(v, "latent", c.vae.latent, w);
  }
  if (const YAML::Node d = node["diffusion"]) {
    const std::string w = "diffusion.";
    get(d, "steps", c.diffusion.steps, w);
    get(d, "schedule", c.diffusion.schedule, w);
    get(d, "beta_start", c.diffusion.beta_start, w);
    get(d, "beta_end", c.diffusion.beta_end, w);
    get(d, "hidden", c.diffusion.hidden, w);
    get(d, "blocks", c.diffusion.blocks, w);
    get(d, "time_features", c.diffusion.time_features, w);
    get(d, "clip", c.diffusion.clip, w);
  }
  if (const YAML::Node q = node["normalisation"]) {
    get(q, "quality_mean", c.quality_mean, "normalisation.");
    get(q, "quality_std", c.quality_std, "normalisation.");
  }
  if (const YAML::Node t = node["training"]) {
    if (!t.IsMap()) throw ModelError("model config: training must be a map");
    for (const auto& kv : t) {
      c.training[kv.first.as<std::string>()] = kv.second.IsScalar() ? kv.second.as<std::string>()
                                                                   : YAML::Dump(kv.second);
    }
  }
  c.validate();
  return c;
}

ModelConfig readModelConfig(const std::string& path) {
  const YAML::Node node = detail::loadYamlMap(path);
  try {
    return modelConfigFromYaml(node);
  } catch (const ModelError& e) {
    throw ModelError(path + ": " + e.what());
  }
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

YAML::Node loadYamlMap(const std::string& path) {
  YAML::Node node;
  try {
    node = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ModelError("cannot read " + path + " (missing or unreadable)");
  } catch (const YAML::Exception& e) {
    throw ModelError(path + ": not valid YAML: " + e.what());
  }
  if (!node || !node.IsMap()) throw ModelError(path + ": expected a YAML map");
  return node;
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

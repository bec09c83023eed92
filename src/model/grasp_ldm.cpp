#include "graspldm_ros/model/grasp_ldm.h"

#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "graspldm_ros/model/grasp_ldm_impl.h"
#include "graspldm_ros/model/preprocess.h"

namespace graspldm_ros::model {

namespace {

double msSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

bool isReadableFile(const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return false;
  std::ifstream f(path, std::ios::binary);
  return static_cast<bool>(f);
}

/// name → shape of every parameter and buffer (to check a loaded file against the architecture:
/// torch::load replaces tensors without comparing shapes).
std::map<std::string, std::vector<std::int64_t>> tensorShapes(torch::nn::Module& module) {
  std::map<std::string, std::vector<std::int64_t>> shapes;
  for (const auto& p : module.named_parameters()) shapes[p.key()] = p.value().sizes().vec();
  for (const auto& b : module.named_buffers()) shapes[b.key()] = b.value().sizes().vec();
  return shapes;
}

}  // namespace

const std::vector<std::string>& qualityNames() {
  static const std::vector<std::string> names{"object_in_gripper", "epsilon", "force_closure",
                                              "volume", "distance_to_center"};
  return names;
}

Sampler parseSampler(const std::string& name) {
  if (name == "ddim") return Sampler::kDdim;
  if (name == "ddpm") return Sampler::kDdpm;
  if (name == "vae") return Sampler::kVae;
  throw ModelError("unknown sampler '" + name + "' (expected ddim, ddpm or vae)");
}

std::string toString(Sampler sampler) {
  switch (sampler) {
    case Sampler::kDdim: return "ddim";
    case Sampler::kDdpm: return "ddpm";
    case Sampler::kVae: return "vae";
  }
  return "?";
}

void setNumThreads(int threads) { applyThreads(threads); }

GraspLdm::Impl::Impl(const ModelConfig& c) : config(c), schedule(c.diffusion) {
  config.validate();
  net = GraspLdmNet(config);
  net->eval();
  updateInfo();
}

void GraspLdm::Impl::updateInfo() {
  info.gripper = config.gripper;
  info.num_points = config.encoder.num_points;
  info.min_points = config.encoder.min_points;
  info.grasp_latent_dim = config.vae.latent;
  info.shape_latent_dim = config.encoder.shape_latent;
  info.diffusion_steps = config.diffusion.steps;
  info.rotation = config.rotation;
  info.num_parameters = countParameters(*net);
  std::ostringstream d;
  for (const char* key : {"dataset", "dataset_seed", "command"}) {
    auto it = config.training.find(key);
    if (it != config.training.end()) d << (d.tellp() > 0 ? "; " : "") << key << ": " << it->second;
  }
  info.description = d.str().empty() ? "untrained" : d.str();
}

GraspLdm::GraspLdm(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GraspLdm::~GraspLdm() = default;

const ModelInfo& GraspLdm::info() const { return impl_->info; }
const ModelConfig& GraspLdm::config() const { return impl_->config; }

std::unique_ptr<GraspLdm> GraspLdm::createUntrained(const ModelConfig& config, std::uint64_t seed) {
  torch::manual_seed(seed);
  return std::unique_ptr<GraspLdm>(new GraspLdm(std::make_unique<Impl>(config)));
}

void GraspLdm::save(const std::string& model_dir) const {
  if (mkdir(model_dir.c_str(), 0755) != 0 && errno != EEXIST) {
    throw ModelError("cannot create model folder " + model_dir);
  }
  const std::string weights = model_dir + "/weights.pt";
  const std::string tmp = weights + ".tmp";
  try {
    torch::save(impl_->net, tmp);
  } catch (const std::exception& e) {
    throw ModelError("cannot write " + tmp + ": " + e.what());
  }
  if (std::rename(tmp.c_str(), weights.c_str()) != 0) throw ModelError("cannot rename to " + weights);
  writeModelConfig(model_dir + "/model.yaml", impl_->config);
}

std::unique_ptr<GraspLdm> GraspLdm::load(const std::string& model_dir) {
  const std::string yaml = model_dir + "/model.yaml";
  const std::string weights = model_dir + "/weights.pt";
  if (!isReadableFile(yaml)) throw ModelError("model file missing or unreadable: " + yaml);
  if (!isReadableFile(weights)) throw ModelError("model file missing or unreadable: " + weights);
  auto impl = std::make_unique<Impl>(readModelConfig(yaml));
  const auto expected = tensorShapes(*impl->net);
  try {
    torch::load(impl->net, weights);
  } catch (const std::exception& e) {
    std::string what = e.what();
    what = what.substr(0, what.find('\n'));  // c10 messages carry a long backtrace
    throw ModelError(weights + ": corrupt or does not match the architecture in model.yaml (" +
                     what + ")");
  }
  const auto loaded = tensorShapes(*impl->net);
  for (const auto& [name, shape] : expected) {
    auto it = loaded.find(name);
    if (it == loaded.end() || it->second != shape) {
      throw ModelError(weights + ": tensor '" + name +
                       "' does not match the architecture in model.yaml");
    }
  }
  impl->net->eval();
  impl->updateInfo();
  return std::unique_ptr<GraspLdm>(new GraspLdm(std::move(impl)));
}

std::vector<core::Grasp> decodedToGrasps(const DecodedGrasps& d, const Eigen::Vector3d& centre,
                                         const ModelConfig& config) {
  const auto pose = torch::cat({d.translation, d.rotation}, -1).squeeze(0).contiguous();
  const auto width = d.width.squeeze(0).contiguous();
  const auto confidence = torch::sigmoid(d.class_logit).squeeze(0).contiguous();
  const auto qualities = d.qualities.squeeze(0).contiguous();
  const std::int64_t n = pose.size(0), dim = pose.size(1);
  const float* p = pose.data_ptr<float>();
  const float* w = width.data_ptr<float>();
  const float* c = confidence.data_ptr<float>();
  const float* q = qualities.data_ptr<float>();
  const auto& names = qualityNames();
  std::vector<core::Grasp> grasps(n);
  for (std::int64_t i = 0; i < n; ++i) {
    core::Grasp& g = grasps[i];
    g.pose = vectorToGrasp(p + i * dim, centre, config);
    g.width = std::clamp(static_cast<double>(w[i]) * config.max_width, config.min_width,
                         config.max_width);
    g.confidence = c[i];
    for (int k = 0; k < 5; ++k) {
      const double v = q[i * 5 + k];
      g.qualities[names[k]] = qualityIsProbability(k)
                                  ? 1.0 / (1.0 + std::exp(-v))
                                  : v * config.quality_std[k] + config.quality_mean[k];
    }
  }
  return grasps;
}

GenerationResult GraspLdm::generate(const Eigen::Matrix3Xf& cloud,
                                    const SampleOptions& options) const {
  if (options.num_grasps < 1) throw ModelError("num_grasps must be ≥ 1");
  if (options.steps < 1) throw ModelError("steps must be ≥ 1");
  if (!(options.temperature > 0.0 && options.temperature <= 2.0))
    throw ModelError("temperature must be in (0, 2]");
  Impl& m = *impl_;
  GenerationResult result;
  c10::InferenceMode inference;  // no autograd bookkeeping at all: the small ops run faster
  auto start = std::chrono::steady_clock::now();
  const PreparedCloud prepared = prepareCloud(cloud, m.config);
  result.finite_points = prepared.finite_points;
  result.preprocess_ms = msSince(start);

  start = std::chrono::steady_clock::now();
  const auto shape = m.net->encoder->forward(makeCloudBatch({&prepared}, m.config.encoder));
  result.encode_ms = msSince(start);

  start = std::chrono::steady_clock::now();
  // One generator per call: the same seed and cloud give the same grasps on any thread.
  at::Generator generator = at::detail::createCPUGenerator(options.seed);
  torch::Tensor z;
  if (options.sampler == Sampler::kVae) {
    z = torch::randn({1, options.num_grasps, m.config.vae.latent}, generator, torch::kFloat);
  } else {
    SamplerSettings settings;
    settings.steps = options.steps;
    settings.temperature = options.temperature;
    settings.ddpm = options.sampler == Sampler::kDdpm || options.steps >= m.schedule.steps;
    const auto x = sampleLatents(m.net->denoiser, m.schedule, shape, options.num_grasps, settings,
                                 m.config.diffusion.clip, generator);
    z = x * m.net->latent_std + m.net->latent_mean;
  }
  result.sample_ms = msSince(start);

  start = std::chrono::steady_clock::now();
  const DecodedGrasps decoded = m.net->vae->decode(z, shape);
  result.grasps = decodedToGrasps(decoded, prepared.centre, m.config);
  result.decode_ms = msSince(start);
  return result;
}

}  // namespace graspldm_ros::model

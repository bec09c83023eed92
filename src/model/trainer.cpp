#include "graspldm_ros/model/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "config_yaml.h"
#include "resume_state.h"
#include "training_csv.h"
#include "grasp_ldm_impl.h"
#include "networks.h"
#include "graspldm_ros/model/preprocess.h"
#include "graspldm_ros/report/csv.h"
#include "graspldm_ros/report/plot.h"
#include "graspldm_ros/report/progress.h"

namespace graspldm_ros::model {

namespace fs = std::filesystem;

// ---- configuration -------------------------------------------------------------------------

void TrainConfig::validate() const {
  auto fail = [](const std::string& what) { throw ModelError("train config: " + what); };
  model.validate();
  if (threads < 1) fail("threads must be ≥ 1");
  if (objects_per_batch < 1 || grasps_per_object < 1) fail("batch sizes must be ≥ 1");
  if (!(success_fraction > 0 && success_fraction <= 1)) fail("success_fraction must be in (0, 1]");
  for (const StageConfig* s : {&vae, &ldm}) {
    if (s->steps < 0) fail("steps must be ≥ 0");
    if (!(s->lr > 0) || !(s->lr_gamma > 0) || !(s->grad_clip > 0)) fail("lr, lr_gamma, grad_clip > 0");
    if (!(s->ema >= 0 && s->ema < 1)) fail("ema must be in [0, 1)");
  }
  if (!(kl_start > 0) || !(kl_end >= 0)) fail("kl_start > 0 and kl_end ≥ 0");
  if (!(kl_anneal_fraction >= 0 && kl_anneal_fraction <= 1)) fail("kl_anneal_fraction in [0, 1]");
  if (classification_loss != "focal" && classification_loss != "bce")
    fail("classification_loss must be focal or bce");
  if (!(focal_alpha > 0 && focal_alpha < 1) || focal_gamma < 0) fail("focal_alpha in (0,1), gamma ≥ 0");
  if (log_every < 1 || checkpoint_every < 1 || validation_every < 0) fail("intervals must be ≥ 1");
  if (val_views_per_object < 1 || val_grasps_per_view < 1) fail("validation sizes must be ≥ 1");
}

namespace {

void readStage(detail::ConfigMap& root, const char* key, StageConfig& s) {
  if (!root.has(key)) return;
  detail::ConfigMap node = root.section(key);
  node.read("steps", s.steps);
  node.read("lr", s.lr);
  node.read("lr_milestones", s.lr_milestones);
  node.read("lr_gamma", s.lr_gamma);
  node.read("grad_clip", s.grad_clip);
  node.read("ema", s.ema);
}

TrainConfig trainConfigFromMap(detail::ConfigMap node) {
  TrainConfig c;
  if (node.has("model")) {
    detail::ConfigMap m = node.section("model");
    detail::readModelKeys(m, c.model);
  }
  node.read("threads", c.threads);
  node.read("seed", c.seed);
  if (node.has("batch")) {
    detail::ConfigMap b = node.section("batch");
    b.read("objects", c.objects_per_batch);
    b.read("grasps_per_object", c.grasps_per_object);
    b.read("success_fraction", c.success_fraction);
    b.read("rotate_z", c.rotate_z);
  }
  readStage(node, "vae", c.vae);
  readStage(node, "ldm", c.ldm);
  if (node.has("loss")) {
    detail::ConfigMap l = node.section("loss");
    l.read("translation_weight", c.translation_weight);
    l.read("rotation_weight", c.rotation_weight);
    l.read("width_weight", c.width_weight);
    l.read("kl_start", c.kl_start);
    l.read("kl_end", c.kl_end);
    l.read("kl_anneal_fraction", c.kl_anneal_fraction);
    l.read("classification_weight", c.classification_weight);
    l.read("classification_loss", c.classification_loss);
    l.read("focal_alpha", c.focal_alpha);
    l.read("focal_gamma", c.focal_gamma);
    l.read("quality_weight", c.quality_weight);
  }
  detail::readLoggingKeys(node, c);
  node.finish();
  try {
    c.validate();
  } catch (const ModelError& e) {
    core::yaml::raise<ModelError>({"", node.source().file}, 0, e.what());  // "train config: …"
  }
  return c;
}

}  // namespace

TrainConfig trainConfigFromYamlString(const std::string& yaml) {
  detail::ConfigMap map = detail::ConfigMap::loadString(yaml, "train config");
  if (map.empty()) map.failHere("expected a YAML map");
  return trainConfigFromMap(map);
}

TrainConfig readTrainConfig(const std::string& path) {
  return trainConfigFromMap(detail::loadConfigMap(path, "train config"));
}

// ---- data ------------------------------------------------------------------------------------

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct PreparedObject {
  const TrainingObject* object = nullptr;
  std::vector<PreparedCloud> views;
  std::vector<int> successes, failures;
};

std::vector<PreparedObject> prepareObjects(const std::vector<TrainingObject>& objects,
                                           const ModelConfig& config, int max_views) {
  std::vector<PreparedObject> out;
  for (const auto& o : objects) {
    PreparedObject p;
    p.object = &o;
    for (std::size_t i = 0; i < o.grasps.size(); ++i) (o.success[i] ? p.successes : p.failures).push_back(static_cast<int>(i));
    for (const auto& v : o.views) {
      if (static_cast<int>(p.views.size()) >= max_views) break;
      try {
        p.views.push_back(prepareCloud(v.points, config));
      } catch (const ModelError&) {
        // A view with too few points is skipped, not fatal.
      }
    }
    if (!p.views.empty() && !p.successes.empty()) out.push_back(std::move(p));
  }
  return out;
}

struct Batch {
  CloudBatch clouds;
  torch::Tensor grasp, flipped;  // [B, G, D]
  torch::Tensor success;         // [B, G] 0/1
  torch::Tensor width, width_mask;
  torch::Tensor quality, quality_mask;  // [B, G, 5]
};

struct Pick {
  const PreparedObject* object;
  int view;
  double angle;
  std::vector<int> grasps;
};

Batch makeBatch(const std::vector<Pick>& picks, const ModelConfig& config) {
  const auto b = static_cast<std::int64_t>(picks.size());
  const auto g = static_cast<std::int64_t>(picks.front().grasps.size());
  const int d = config.graspDim();
  Batch batch;
  std::vector<PreparedCloud> clouds;
  clouds.reserve(picks.size());
  batch.grasp = torch::empty({b, g, d});
  batch.flipped = torch::empty({b, g, d});
  batch.success = torch::empty({b, g});
  batch.width = torch::zeros({b, g});
  batch.width_mask = torch::zeros({b, g});
  batch.quality = torch::zeros({b, g, 5});
  batch.quality_mask = torch::zeros({b, g, 5});
  float* pg = batch.grasp.data_ptr<float>();
  float* pf = batch.flipped.data_ptr<float>();
  float* ps = batch.success.data_ptr<float>();
  float* pw = batch.width.data_ptr<float>();
  float* pwm = batch.width_mask.data_ptr<float>();
  float* pq = batch.quality.data_ptr<float>();
  float* pqm = batch.quality_mask.data_ptr<float>();
  for (std::int64_t i = 0; i < b; ++i) {
    const Pick& pick = picks[i];
    const TrainingObject& o = *pick.object->object;
    clouds.push_back(pick.object->views[pick.view]);
    PreparedCloud& cloud = clouds.back();
    if (pick.angle != 0.0) rotatePreparedCloudZ(cloud, pick.angle);
    // Grasps into the centred cloud frame, then the same rotation about z.
    Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();
    frame.linear() = Eigen::AngleAxisd(pick.angle, Eigen::Vector3d::UnitZ()).matrix();
    frame = frame * Eigen::Translation3d(-cloud.centre) * o.views[pick.view].world_from_object;
    for (std::int64_t j = 0; j < g; ++j) {
      const int k = pick.grasps[j];
      const std::int64_t row = i * g + j;
      const Eigen::Isometry3d pose = frame * o.grasps[k];
      graspToVector(pose, Eigen::Vector3d::Zero(), config, pg + row * d);
      flippedGraspToVector(pose, Eigen::Vector3d::Zero(), config, pf + row * d);
      ps[row] = o.success[k] ? 1.0f : 0.0f;
      if (std::isfinite(o.width[k])) {
        pw[row] = static_cast<float>(o.width[k] / config.max_width);
        pwm[row] = 1.0f;
      }
      for (int q = 0; q < 5; ++q) {
        const float v = o.qualities[k][q];
        if (!std::isfinite(v)) continue;
        pq[row * 5 + q] = qualityIsProbability(q)
                              ? (v > 0.5f ? 1.0f : 0.0f)
                              : static_cast<float>((v - config.quality_mean[q]) / config.quality_std[q]);
        pqm[row * 5 + q] = 1.0f;
      }
    }
  }
  std::vector<const PreparedCloud*> ptrs;
  for (const auto& c : clouds) ptrs.push_back(&c);
  batch.clouds = makeCloudBatch(ptrs, config.encoder);
  return batch;
}

/// Random objects (a shuffled pass, refilled), a random view and rotation each, and G grasps:
/// `success_fraction` of them successful (all when `successes_only`), the rest failures.
class BatchSampler {
 public:
  BatchSampler(const std::vector<PreparedObject>& objects, const TrainConfig& config)
      : objects_(objects), config_(config) {}

  std::vector<Pick> sample(std::mt19937_64& rng, bool successes_only) {
    std::vector<Pick> picks;
    const int g = config_.grasps_per_object;
    for (int i = 0; i < config_.objects_per_batch; ++i) {
      if (order_.empty()) {
        order_.resize(objects_.size());
        for (std::size_t k = 0; k < order_.size(); ++k) order_[k] = static_cast<int>(k);
        std::shuffle(order_.begin(), order_.end(), rng);
      }
      const PreparedObject& o = objects_[order_.back()];
      order_.pop_back();
      Pick p;
      p.object = &o;
      p.view = std::uniform_int_distribution<int>(0, static_cast<int>(o.views.size()) - 1)(rng);
      p.angle = config_.rotate_z ? std::uniform_real_distribution<double>(-M_PI, M_PI)(rng) : 0.0;
      int num_success = successes_only || o.failures.empty()
                            ? g
                            : static_cast<int>(std::lround(g * config_.success_fraction));
      num_success = std::clamp(num_success, 1, g);
      auto draw = [&rng](const std::vector<int>& from) {
        return from[std::uniform_int_distribution<std::size_t>(0, from.size() - 1)(rng)];
      };
      for (int k = 0; k < g; ++k) p.grasps.push_back(draw(k < num_success ? o.successes : o.failures));
      picks.push_back(std::move(p));
    }
    return picks;
  }

  /// The rest of the current shuffled pass (drawn from the back), for checkpoints.
  const std::vector<int>& order() const { return order_; }
  void setOrder(std::vector<int> order) {
    for (int k : order)
      if (k < 0 || k >= static_cast<int>(objects_.size()))
        throw ModelError("sampler order out of range (another dataset?)");
    order_ = std::move(order);
  }

 private:
  const std::vector<PreparedObject>& objects_;
  const TrainConfig& config_;
  std::vector<int> order_;
};

// ---- losses ----------------------------------------------------------------------------------

struct VaeLosses {
  torch::Tensor reconstruction, kld, classification, quality;
};

torch::Tensor classificationLoss(const torch::Tensor& logit, const torch::Tensor& target,
                                 const TrainConfig& c) {
  namespace F = torch::nn::functional;
  const auto ce = F::binary_cross_entropy_with_logits(
      logit, target, F::BinaryCrossEntropyWithLogitsFuncOptions().reduction(torch::kNone));
  if (c.classification_loss == "bce") return ce.mean();
  // Focal loss (Lin et al. 2017): easy examples down-weighted by (1 − p_t)^γ, class weight α.
  const auto p = torch::sigmoid(logit);
  const auto p_t = p * target + (1 - p) * (1 - target);
  const auto alpha_t = c.focal_alpha * target + (1 - c.focal_alpha) * (1 - target);
  // ×2 keeps the α = 0.5, γ = 0 case equal to plain BCE.
  return (2.0 * alpha_t * (1 - p_t).pow(c.focal_gamma) * ce).mean();
}

/// Per-grasp reconstruction error [B, G] (TCP + nearer rotation + width where known).
torch::Tensor reconstructionError(const DecodedGrasps& d, const Batch& batch, const TrainConfig& c) {
  const int rd = c.model.rotation == "mrp" ? 3 : 6;
  const auto t_err = (d.translation - batch.grasp.narrow(-1, 0, 3)).pow(2).sum(-1);
  const auto r_err = torch::min((d.rotation - batch.grasp.narrow(-1, 3, rd)).pow(2).sum(-1),
                                (d.rotation - batch.flipped.narrow(-1, 3, rd)).pow(2).sum(-1));
  const auto w_err = (d.width.squeeze(-1) - batch.width).pow(2) * batch.width_mask;
  return c.translation_weight * t_err + c.rotation_weight * r_err + c.width_weight * w_err;
}

torch::Tensor qualityLoss(const torch::Tensor& pred, const Batch& batch) {
  namespace F = torch::nn::functional;
  const auto prob_cols = torch::tensor({1.0f, 0.0f, 1.0f, 0.0f, 0.0f});
  const auto bce = F::binary_cross_entropy_with_logits(
      pred, batch.quality, F::BinaryCrossEntropyWithLogitsFuncOptions().reduction(torch::kNone));
  const auto mse = (pred - batch.quality).pow(2);
  const auto per = prob_cols * bce + (1 - prob_cols) * mse;
  return (per * batch.quality_mask).sum() / batch.quality_mask.sum().clamp_min(1.0);
}

VaeLosses vaeLosses(GraspLdmNet& net, const Batch& batch, const TrainConfig& c, bool sample_z) {
  const auto shape = net->encoder->forward(batch.clouds);
  auto [mu, logvar] = net->vae->encode(batch.grasp, shape);
  const auto z = sample_z ? mu + torch::randn_like(mu) * torch::exp(0.5 * logvar) : mu;
  const DecodedGrasps d = net->vae->decode(z, shape);
  VaeLosses l;
  const auto per = reconstructionError(d, batch, c);
  l.reconstruction = (per * batch.success).sum() / batch.success.sum().clamp_min(1.0);
  l.kld = (0.5 * (mu.pow(2) + torch::exp(logvar) - 1 - logvar)).sum(-1).mean();
  l.classification = classificationLoss(d.class_logit.squeeze(-1), batch.success, c);
  l.quality = qualityLoss(d.qualities, batch);
  return l;
}

torch::Tensor denoisingLoss(GraspLdmNet& net, const Batch& batch, const torch::Tensor& alphas_cumprod,
                            int steps, at::Generator* generator) {
  torch::Tensor shape, x0;
  {
    torch::NoGradGuard no_grad;  // stage-1 networks are frozen
    shape = net->encoder->forward(batch.clouds);
    const auto mu = net->vae->encode(batch.grasp, shape).first;
    x0 = (mu - net->latent_mean) / net->latent_std;
  }
  const auto sizes = x0.sizes();
  torch::Tensor t, noise;
  if (generator) {
    t = torch::randint(0, steps, {sizes[0], sizes[1]}, *generator, torch::kLong);
    noise = torch::randn(sizes, *generator, torch::kFloat);
  } else {
    t = torch::randint(0, steps, {sizes[0], sizes[1]}, torch::kLong);
    noise = torch::randn_like(x0);
  }
  const auto ac = alphas_cumprod.index_select(0, t.view({-1})).view({sizes[0], sizes[1], 1});
  const auto xt = torch::sqrt(ac) * x0 + torch::sqrt(1 - ac) * noise;
  const auto pred = net->denoiser->predict(xt, t.to(torch::kFloat), shape);
  return (pred - noise).pow(2).mean();
}

// ---- EMA, LR, checkpoints --------------------------------------------------------------------

class Ema {
 public:
  /// Pairs the parameters of `from` whose names start with one of `prefixes` with `to`'s.
  Ema(GraspLdmNet& from, GraspLdmNet& to, const std::vector<std::string>& prefixes, double decay)
      : decay_(decay) {
    auto dst = to->named_parameters();
    for (const auto& p : from->named_parameters()) {
      bool match = false;
      for (const auto& prefix : prefixes) match = match || p.key().rfind(prefix, 0) == 0;
      if (!match) continue;
      src_.push_back(p.value());
      dst_.push_back(dst[p.key()]);
    }
  }
  void update(int step) {
    torch::NoGradGuard no_grad;
    // Warm-up so that early EMA weights are not dominated by the initialisation.
    const double d = std::min(decay_, (1.0 + step) / (10.0 + step));
    for (std::size_t i = 0; i < src_.size(); ++i) dst_[i].mul_(d).add_(src_[i], 1.0 - d);
  }
  /// Source ← EMA (stage 2 trains on the frozen networks that are shipped).
  void copyToSource() {
    torch::NoGradGuard no_grad;
    for (std::size_t i = 0; i < src_.size(); ++i) src_[i].copy_(dst_[i]);
  }

 private:
  double decay_;
  std::vector<torch::Tensor> src_, dst_;
};

double stageLr(const StageConfig& s, int step) {
  double lr = s.lr;
  for (double m : s.lr_milestones)
    if (step >= m * s.steps) lr *= s.lr_gamma;
  return lr;
}

void setLr(torch::optim::Adam& opt, double lr) {
  for (auto& group : opt.param_groups())
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
}

double klWeight(const TrainConfig& c, int step) {
  const double span = c.kl_anneal_fraction * c.vae.steps;
  if (c.kl_end <= 0) return 0.0;
  if (span <= 0 || step >= span) return c.kl_end;
  // Log-linear: the weight spends as long between 1e-7 and 1e-6 as between 1e-3 and 1e-2.
  const double f = step / span;
  return std::exp(std::log(c.kl_start) + f * (std::log(c.kl_end) - std::log(c.kl_start)));
}

std::vector<torch::Tensor> stageParameters(GraspLdmNet& net, int stage) {
  std::vector<torch::Tensor> params;
  for (const auto& p : net->named_parameters()) {
    const bool denoiser = p.key().rfind("denoiser.", 0) == 0;
    if ((stage == 2) == denoiser) params.push_back(p.value());
  }
  return params;
}

const std::vector<std::string>& lossColumns() {
  static const std::vector<std::string> c{"classification", "reconstruction", "kld", "latent",
                                          "quality", "denoising", "vae_total", "ldm_total"};
  return c;
}

/// Loss terms of the steps since the last training.csv row.
struct Accumulator {
  std::map<std::string, double> sum;
  int count = 0;
  void add(const std::map<std::string, double>& values) {
    for (const auto& [k, v] : values) sum[k] += v;
    ++count;
  }
  double mean(const std::string& k) const {
    auto it = sum.find(k);
    return it == sum.end() || count == 0 ? kNaN : it->second / count;
  }
  void clear() {
    sum.clear();
    count = 0;
  }
};

/// Besides weights and optimiser: everything else that decides the rest of a run, so that a
/// resumed run is bit-identical to an uninterrupted one.
struct RunState {
  torch::Tensor rng;        ///< the batch sampler's std::mt19937_64
  torch::Tensor torch_rng;  ///< torch's default CPU generator (latent and diffusion noise)
  std::vector<int> order;   ///< the sampler's remaining shuffled pass
  Accumulator acc;          ///< loss rows not yet logged
};

void saveCheckpoint(const std::string& path, GraspLdmNet& net, GraspLdmNet& ema,
                    torch::optim::Adam& opt, int stage, int step, const std::mt19937_64& rng,
                    const std::vector<int>& order, const Accumulator& acc) {
  torch::serialize::OutputArchive archive, a_net, a_ema, a_opt, a_log;
  net->save(a_net);
  ema->save(a_ema);
  opt.save(a_opt);
  archive.write("net", a_net);
  archive.write("ema", a_ema);
  archive.write("optimizer", a_opt);
  archive.write("stage", torch::tensor(static_cast<std::int64_t>(stage)));
  archive.write("step", torch::tensor(static_cast<std::int64_t>(step)));
  archive.write("rng", detail::engineState(rng));
  archive.write("torch_rng", detail::torchRngState());
  auto order_tensor = torch::empty({static_cast<std::int64_t>(order.size())}, torch::kLong);
  std::copy(order.begin(), order.end(), order_tensor.data_ptr<std::int64_t>());
  archive.write("sampler_order", order_tensor);
  a_log.write("count", torch::tensor(static_cast<std::int64_t>(acc.count)));
  for (const auto& [name, sum] : acc.sum)
    a_log.write("sum_" + name, torch::tensor(sum, torch::kFloat64));
  archive.write("log", a_log);
  const std::string tmp = path + ".tmp";
  archive.save_to(tmp);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw ModelError("cannot rename to " + path);
}

struct CheckpointState {
  int stage = 1, step = 0;  // stage's completed steps
};

CheckpointState peekCheckpoint(const std::string& path) {
  torch::serialize::InputArchive archive;
  archive.load_from(path);
  torch::Tensor stage, step;
  archive.read("stage", stage);
  archive.read("step", step);
  return {static_cast<int>(stage.item<std::int64_t>()), static_cast<int>(step.item<std::int64_t>())};
}

/// Restores weights and optimiser; fills `run` and returns true when the checkpoint holds the
/// run state (checkpoints written before it was recorded do not).
bool loadCheckpoint(const std::string& path, GraspLdmNet& net, GraspLdmNet& ema,
                    torch::optim::Adam& opt, RunState& run) {
  torch::serialize::InputArchive archive, a_net, a_ema, a_opt, a_log;
  archive.load_from(path);
  archive.read("net", a_net);
  archive.read("ema", a_ema);
  archive.read("optimizer", a_opt);
  net->load(a_net);
  ema->load(a_ema);
  opt.load(a_opt);
  torch::Tensor order;
  if (!archive.try_read("rng", run.rng) || !archive.try_read("torch_rng", run.torch_rng) ||
      !archive.try_read("sampler_order", order) || !archive.try_read("log", a_log)) {
    return false;
  }
  run.order.clear();
  const auto o = order.to(torch::kLong).contiguous();
  const std::int64_t* po = o.data_ptr<std::int64_t>();
  for (std::int64_t i = 0; i < o.numel(); ++i) run.order.push_back(static_cast<int>(po[i]));
  torch::Tensor count;
  a_log.read("count", count);
  run.acc.clear();
  run.acc.count = static_cast<int>(count.item<std::int64_t>());
  for (const auto& name : lossColumns()) {
    torch::Tensor sum;
    if (a_log.try_read("sum_" + name, sum)) run.acc.sum[name] = sum.item<double>();
  }
  return true;
}

// ---- validation ------------------------------------------------------------------------------

struct ValidationSet {
  std::vector<std::vector<Pick>> batches;
};

ValidationSet makeValidationSet(const std::vector<PreparedObject>& objects, const TrainConfig& c) {
  ValidationSet v;
  std::mt19937_64 rng(c.seed + 12345);
  std::vector<Pick> current;
  for (const auto& o : objects) {
    for (std::size_t view = 0; view < o.views.size(); ++view) {
      Pick p;
      p.object = &o;
      p.view = static_cast<int>(view);
      p.angle = 0.0;
      const int g = c.val_grasps_per_view;
      const int ns = o.failures.empty() ? g : std::clamp(static_cast<int>(std::lround(g * 0.5)), 1, g);
      for (int k = 0; k < g; ++k) {
        const auto& from = k < ns ? o.successes : o.failures;
        p.grasps.push_back(from[std::uniform_int_distribution<std::size_t>(0, from.size() - 1)(rng)]);
      }
      current.push_back(std::move(p));
      if (static_cast<int>(current.size()) == c.objects_per_batch) {
        v.batches.push_back(std::move(current));
        current.clear();
      }
    }
  }
  if (!current.empty()) v.batches.push_back(std::move(current));
  return v;
}

double rotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(((a.transpose() * b).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

ValidationMetrics validate(GraspLdm& model, const ValidationSet& set, const TrainConfig& c,
                           bool with_diffusion) {
  GraspLdm::Impl& m = model.impl();
  GraspLdmNet& net = m.net;
  torch::NoGradGuard no_grad;
  ValidationMetrics out;
  out.denoising = out.generation_precision = out.vae_precision = kNaN;
  double correct = 0, total = 0, recon = 0, recon_n = 0, t_err = 0, r_err = 0, n_s = 0;
  double denoise = 0, denoise_n = 0, gen_ok = 0, gen_n = 0, vae_ok = 0, vae_n = 0;
  const auto ac = torch::tensor(std::vector<float>(m.schedule.alphas_cumprod.begin(),
                                                   m.schedule.alphas_cumprod.end()));
  at::Generator gen = at::detail::createCPUGenerator(c.seed + 999);
  const int d = c.model.graspDim();
  int generation_views = 0;
  for (const auto& picks : set.batches) {
    const Batch batch = makeBatch(picks, c.model);
    const auto shape = net->encoder->forward(batch.clouds);
    const auto mu = net->vae->encode(batch.grasp, shape).first;
    const DecodedGrasps dec = net->vae->decode(mu, shape);
    const auto pred = (dec.class_logit.squeeze(-1) > 0).to(torch::kFloat);
    correct += (pred == batch.success).sum().item<double>();
    total += static_cast<double>(batch.success.numel());
    const auto per = reconstructionError(dec, batch, c);
    recon += (per * batch.success).sum().item<double>();
    recon_n += batch.success.sum().item<double>();
    // Pose errors of the reconstructed successful grasps.
    const auto out_vec = torch::cat({dec.translation, dec.rotation}, -1).contiguous();
    const auto gt = batch.grasp.contiguous();
    const float* po = out_vec.data_ptr<float>();
    const float* pg = gt.data_ptr<float>();
    const float* ps = batch.success.data_ptr<float>();
    for (std::int64_t i = 0; i < batch.success.numel(); ++i) {
      if (ps[i] < 0.5f) continue;
      const Eigen::Isometry3d a = vectorToGrasp(po + i * d, Eigen::Vector3d::Zero(), c.model);
      const Eigen::Isometry3d b = vectorToGrasp(pg + i * d, Eigen::Vector3d::Zero(), c.model);
      const Eigen::Vector3d ta = a * Eigen::Vector3d(0, 0, c.model.tcp_depth);
      const Eigen::Vector3d tb = b * Eigen::Vector3d(0, 0, c.model.tcp_depth);
      t_err += (ta - tb).norm() * 1000.0;
      Eigen::Matrix3d flipped = b.linear();
      flipped.col(0) = -flipped.col(0);
      flipped.col(1) = -flipped.col(1);
      r_err += std::min(rotationAngleDeg(a.linear(), b.linear()), rotationAngleDeg(a.linear(), flipped));
      n_s += 1;
    }
    if (!with_diffusion) continue;
    denoise += denoisingLoss(net, batch, ac, m.schedule.steps, &gen).item<double>();
    denoise_n += 1;
    // Generation check on a few views: DDIM-10 samples near some successful grasp?
    for (std::size_t b = 0; b < picks.size() && generation_views < 16; ++b, ++generation_views) {
      const Pick& p = picks[b];
      const TrainingObject& o = *p.object->object;
      const PreparedCloud& cloud = p.object->views[p.view];
      const Eigen::Isometry3d frame = Eigen::Translation3d(-cloud.centre) * o.views[p.view].world_from_object;
      std::vector<Eigen::Isometry3d> goods;
      for (int k : p.object->successes) goods.push_back(frame * o.grasps[k]);
      const auto s = shape.narrow(0, static_cast<std::int64_t>(b), 1);
      SamplerSettings settings;
      settings.steps = 10;
      const auto x = sampleLatents(net->denoiser, m.schedule, s, 32, settings, c.model.diffusion.clip, gen);
      // The same check for latents from the VAE prior N(0, I): what diffusion adds.
      const auto z_prior = torch::randn({1, 32, c.model.vae.latent}, gen, torch::kFloat);
      for (int source = 0; source < 2; ++source) {
        const auto z = source == 0 ? x * net->latent_std + net->latent_mean : z_prior;
        const auto grasps = decodedToGrasps(net->vae->decode(z, s), Eigen::Vector3d::Zero(), c.model);
        for (const auto& g : grasps) {
          const Eigen::Vector3d tcp = g.pose * Eigen::Vector3d(0, 0, c.model.tcp_depth);
          bool ok = false;
          for (const auto& good : goods) {
            if ((good * Eigen::Vector3d(0, 0, c.model.tcp_depth) - tcp).norm() > 0.02) continue;
            Eigen::Matrix3d flipped = good.linear();
            flipped.col(0) = -flipped.col(0);
            flipped.col(1) = -flipped.col(1);
            if (std::min(rotationAngleDeg(g.pose.linear(), good.linear()),
                         rotationAngleDeg(g.pose.linear(), flipped)) <= 30.0) {
              ok = true;
              break;
            }
          }
          (source == 0 ? gen_ok : vae_ok) += ok ? 1 : 0;
          (source == 0 ? gen_n : vae_n) += 1;
        }
      }
    }
  }
  out.accuracy = total > 0 ? correct / total : kNaN;
  out.reconstruction = recon_n > 0 ? recon / recon_n : kNaN;
  out.translation_error_mm = n_s > 0 ? t_err / n_s : kNaN;
  out.rotation_error_deg = n_s > 0 ? r_err / n_s : kNaN;
  if (denoise_n > 0) out.denoising = denoise / denoise_n;
  if (gen_n > 0) out.generation_precision = gen_ok / gen_n;
  if (vae_n > 0) out.vae_precision = vae_ok / vae_n;
  return out;
}

// ---- helpers ---------------------------------------------------------------------------------

std::vector<std::string> trainingHeader() {
  std::vector<std::string> h{"step", "stage", "lr", "kl_weight"};
  for (const auto& c : lossColumns()) h.push_back(c);
  h.push_back("steps_per_s");
  return h;
}

std::vector<std::string> validationHeader() {
  return {"step", "stage", "val_accuracy", "val_reconstruction", "val_translation_mm",
          "val_rotation_deg", "val_denoising", "val_generation_precision", "val_vae_precision"};
}

void computeQualityNormalisation(const std::vector<TrainingObject>& objects, ModelConfig& config) {
  for (int q = 0; q < 5; ++q) {
    config.quality_mean[q] = 0.0;
    config.quality_std[q] = 1.0;
    if (qualityIsProbability(q)) continue;
    double s = 0, s2 = 0, n = 0;
    for (const auto& o : objects) {
      for (const auto& v : o.qualities) {
        if (!std::isfinite(v[q])) continue;
        s += v[q];
        s2 += static_cast<double>(v[q]) * v[q];
        n += 1;
      }
    }
    if (n < 2) continue;
    const double mean = s / n;
    const double var = std::max(0.0, s2 / n - mean * mean);
    config.quality_mean[q] = mean;
    config.quality_std[q] = var > 1e-12 ? std::sqrt(var) : 1.0;
  }
}

void writePlots(const std::string& out_dir, std::ostream& log) {
  try {
    const auto table = report::readCsv(out_dir + "/training.csv");
    const auto steps = table.numbers("step");
    for (const auto& name : lossColumns()) {
      report::PlotOptions o;
      o.title = name;
      o.x_label = "step";
      o.y_label = name;
      o.smooth = 5;
      const auto y = table.numbers(name);
      bool any = false;
      for (double v : y) any = any || std::isfinite(v);
      if (!any) continue;
      o.log_y = name != "classification" && name != "quality";
      report::saveLinePlot(out_dir + "/plots/" + name + ".png", {{name, steps, y}}, o);
    }
    const std::string vpath = out_dir + "/validation.csv";
    if (fs::exists(vpath)) {
      const auto v = report::readCsv(vpath);
      const auto vs = v.numbers("step");
      for (const auto& name : validationHeader()) {
        if (name == "step" || name == "stage") continue;
        report::PlotOptions o;
        o.title = name;
        o.x_label = "step";
        o.y_label = name;
        const auto y = v.numbers(name);
        bool any = false;
        for (double val : y) any = any || std::isfinite(val);
        if (any) report::saveLinePlot(out_dir + "/plots/" + name + ".png", {{name, vs, y}}, o);
      }
    }
  } catch (const std::exception& e) {
    log << "[train] plots not written: " << e.what() << "\n";
  }
}

std::string fmt(double v, int precision = 4) {
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}

}  // namespace

// ---- the loop --------------------------------------------------------------------------------

TrainSummary train(const TrainConfig& config_in, const TrainingSet& data, const std::string& out_dir,
                   const TrainOptions& options) {
  std::ostream& log = options.log ? *options.log : std::cerr;
  TrainConfig c = config_in;
  c.validate();
  if (data.gripper != c.model.gripper) {
    throw ModelError("dataset gripper '" + data.gripper + "' differs from the config's '" +
                     c.model.gripper + "'");
  }
  for (const auto& o : data.train) o.validate();
  applyThreads(c.threads);
  fs::create_directories(out_dir + "/checkpoint");
  const std::string ckpt_path = out_dir + "/checkpoint/checkpoint.pt";
  const auto wall_start = std::chrono::steady_clock::now();

  computeQualityNormalisation(data.train, c.model);
  for (const auto& [k, v] : data.provenance) c.model.training[k] = v;
  c.model.training["seed"] = std::to_string(c.seed);
  if (!options.command_line.empty()) c.model.training["command"] = options.command_line;

  // The shipped model holds the EMA weights; `net` is the one the optimiser updates.
  auto model = GraspLdm::createUntrained(c.model, c.seed);
  GraspLdm::Impl& m = model->impl();
  torch::manual_seed(c.seed);
  GraspLdmNet net(c.model);
  {
    torch::NoGradGuard no_grad;
    auto dst = m.net->named_parameters();
    for (const auto& p : net->named_parameters()) dst[p.key()].copy_(p.value());
  }
  net->train();

  const auto train_objects = prepareObjects(data.train, c.model, 1 << 30);
  const auto val_objects = prepareObjects(data.val, c.model, c.val_views_per_object);
  if (train_objects.empty()) throw ModelError("no usable training objects (views with enough points and successes)");
  std::size_t train_views = 0;
  for (const auto& o : train_objects) train_views += o.views.size();
  const int epoch_steps = std::max<int>(1, static_cast<int>(train_views / c.objects_per_batch));
  // Tiny datasets have epochs of a few steps: validate at most every 100 steps then.
  const int val_every = c.validation_every > 0 ? c.validation_every : std::max(epoch_steps, 100);
  const ValidationSet val_set = makeValidationSet(val_objects, c);
  log << "[train] " << train_objects.size() << " train objects (" << train_views << " views), "
      << val_objects.size() << " val objects; " << countParameters(*net) << " parameters; epoch = "
      << epoch_steps << " steps\n";

  // Resume: which stage / step the checkpoint holds.
  CheckpointState state;
  const bool resume = options.resume && fs::exists(ckpt_path);
  if (options.resume && !resume) log << "[train] --resume: no checkpoint in " << out_dir << ", starting fresh\n";
  if (resume) {
    try {
      state = peekCheckpoint(ckpt_path);
    } catch (const std::exception& e) {
      throw ModelError(ckpt_path + ": corrupt checkpoint (" +
                       std::string(e.what()).substr(0, std::string(e.what()).find('\n')) + ")");
    }
    log << "[train] resuming from " << ckpt_path << " (stage " << state.stage << ", step " << state.step << ")\n";
  }
  const int resume_global = resume ? (state.stage == 1 ? state.step : c.vae.steps + state.step) : 0;
  if (resume) {
    detail::truncateCsv(out_dir + "/training.csv", resume_global);
    detail::truncateCsv(out_dir + "/validation.csv", resume_global);
  }
  report::CsvWriter csv(out_dir + "/training.csv", trainingHeader(), resume);
  report::CsvWriter val_csv(out_dir + "/validation.csv", validationHeader(), resume);

  TrainSummary summary;
  summary.num_parameters = countParameters(*net);
  Accumulator acc;
  int steps_this_run = 0;
  const auto ac_tensor = torch::tensor(std::vector<float>(m.schedule.alphas_cumprod.begin(),
                                                          m.schedule.alphas_cumprod.end()));
  BatchSampler sampler(train_objects, c);

  auto logRow = [&](int global_step, int stage, double lr, double kl, double rate) {
    std::vector<double> row{static_cast<double>(global_step), static_cast<double>(stage), lr, kl};
    for (const auto& name : lossColumns()) row.push_back(acc.mean(name));
    row.push_back(rate);
    csv.row(row);
    for (const auto& name : lossColumns()) {
      const double v = acc.mean(name);
      if (!std::isfinite(v)) continue;
      if (!summary.first_loss.count(name)) summary.first_loss[name] = v;
      summary.last_loss[name] = v;
    }
    acc.clear();
  };
  auto runValidation = [&](int global_step, int stage, bool write_row = true) {
    if (val_set.batches.empty()) return;
    const ValidationMetrics v = validate(*model, val_set, c, stage == 2);
    summary.validation = v;
    if (!write_row) return;
    val_csv.row(std::vector<double>{static_cast<double>(global_step), static_cast<double>(stage),
                                    v.accuracy, v.reconstruction, v.translation_error_mm,
                                    v.rotation_error_deg, v.denoising, v.generation_precision,
                                    v.vae_precision});
  };

  for (int stage = 1; stage <= 2; ++stage) {
    const StageConfig& sc = stage == 1 ? c.vae : c.ldm;
    if (resume && state.stage > stage) continue;  // stage 1 finished before the kill
    const bool restore = resume && state.stage == stage;
    const std::vector<std::string> prefixes =
        stage == 1 ? std::vector<std::string>{"encoder.", "vae."} : std::vector<std::string>{"denoiser."};
    if (stage == 2 && !restore) {
      // Freeze the shipped (EMA) stage-1 networks and standardise their latents.
      Ema(net, m.net, {"encoder.", "vae."}, 0.0).copyToSource();
      torch::NoGradGuard no_grad;
      net->eval();
      std::mt19937_64 rng(c.seed + 77);
      std::vector<torch::Tensor> mus;
      const int batches = std::max(4, 4096 / (c.objects_per_batch * c.grasps_per_object));
      for (int i = 0; i < batches; ++i) {
        const Batch batch = makeBatch(sampler.sample(rng, true), c.model);
        const auto shape = net->encoder->forward(batch.clouds);
        mus.push_back(net->vae->encode(batch.grasp, shape).first.reshape({-1, c.model.vae.latent}));
      }
      const auto all = torch::cat(mus, 0);
      const auto mean = all.mean(0), std = all.std(0).clamp_min(1e-3);
      net->latent_mean.copy_(mean);
      net->latent_std.copy_(std);
      m.net->latent_mean.copy_(mean);
      m.net->latent_std.copy_(std);
    }
    const auto params = stageParameters(net, stage);
    torch::optim::Adam opt(params, torch::optim::AdamOptions(sc.lr));
    int start_step = 0;
    RunState run;
    bool run_restored = false;
    if (restore) {
      try {
        run_restored = loadCheckpoint(ckpt_path, net, m.net, opt, run);
      } catch (const std::exception& e) {
        throw ModelError(ckpt_path + ": cannot restore (" +
                         std::string(e.what()).substr(0, std::string(e.what()).find('\n')) + ")");
      }
      start_step = state.step;
    }
    if (stage == 2) {
      net->eval();  // frozen encoder / VAE; only the denoiser trains
      net->denoiser->train();
    }
    Ema ema(net, m.net, prefixes, sc.ema);
    const int offset = stage == 1 ? 0 : c.vae.steps;
    std::mt19937_64 rng(c.seed * 1000003ULL + static_cast<std::uint64_t>(offset + start_step));
    torch::manual_seed(c.seed + offset + start_step);
    if (restore && run_restored) {
      // Continue the random streams, the data order and the open log interval exactly where
      // the checkpoint left them: the rest of the run is the uninterrupted run's.
      try {
        detail::setEngineState(rng, run.rng);
        detail::setTorchRngState(run.torch_rng);
        sampler.setOrder(std::move(run.order));
      } catch (const std::exception& e) {
        throw ModelError(ckpt_path + ": cannot restore the random state (" +
                         std::string(e.what()).substr(0, std::string(e.what()).find('\n')) + ")");
      }
      acc = run.acc;
    } else if (restore) {
      log << "[train] warning: " << ckpt_path << " has no random/data-order state (written by an "
          << "older version): training continues from its weights with fresh random streams, "
          << "not bit-identical to an uninterrupted run\n";
    }
    if (sc.steps == 0) continue;
    report::ProgressBar bar(stage == 1 ? "vae" : "ldm", sc.steps, "steps", false, &log, 10.0,
                            start_step);
    const auto stage_start = std::chrono::steady_clock::now();
    auto interval_start = stage_start;
    for (int step = start_step; step < sc.steps; ++step) {
      const double lr = stageLr(sc, step);
      setLr(opt, lr);
      const Batch batch = makeBatch(sampler.sample(rng, stage == 2), c.model);
      std::map<std::string, double> values;
      torch::Tensor total;
      double kl = kNaN;
      if (stage == 1) {
        kl = klWeight(c, step);
        const VaeLosses l = vaeLosses(net, batch, c, true);
        total = l.reconstruction + kl * l.kld + c.classification_weight * l.classification +
                c.quality_weight * l.quality;
        values = {{"classification", l.classification.item<double>()},
                  {"reconstruction", l.reconstruction.item<double>()},
                  {"kld", l.kld.item<double>()},
                  {"latent", kl * l.kld.item<double>()},
                  {"quality", l.quality.item<double>()},
                  {"vae_total", total.item<double>()}};
      } else {
        total = denoisingLoss(net, batch, ac_tensor, m.schedule.steps, nullptr);
        values = {{"denoising", total.item<double>()}, {"ldm_total", total.item<double>()}};
      }
      if (!std::isfinite(total.item<double>())) {
        throw ModelError("training diverged at stage " + std::to_string(stage) + " step " +
                         std::to_string(step) + " (non-finite loss); lower the learning rate");
      }
      opt.zero_grad();
      total.backward();
      torch::nn::utils::clip_grad_norm_(params, sc.grad_clip);
      opt.step();
      ema.update(step);
      acc.add(values);
      const int done = step + 1;
      const int global = offset + done;
      bar.add();
      if (done % c.log_every == 0 || done == sc.steps) {
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - interval_start).count();
        const double rate = acc.count / std::max(1e-9, secs);
        interval_start = std::chrono::steady_clock::now();
        bar.setSuffix((stage == 1 ? "loss " + fmt(acc.mean("vae_total"), 3) : "loss " + fmt(acc.mean("denoising"), 3)));
        logRow(global, stage, lr, kl, rate);
      }
      if (done % val_every == 0 || done == sc.steps) {
        m.net->eval();
        runValidation(global, stage);
      }
      ++steps_this_run;
      const bool stop = options.stop_after_steps >= 0 && steps_this_run >= options.stop_after_steps;
      if (done % c.checkpoint_every == 0 || done == sc.steps || stop) {
        saveCheckpoint(ckpt_path, net, m.net, opt, stage, done, rng, sampler.order(), acc);
      }
      if (stop) {
        summary.stopped = true;
        break;
      }
    }
    if (summary.stopped) {
      log << "[train] stopped after " << steps_this_run << " steps (checkpoint at stage " << stage
          << ")\n";
      return summary;
    }
    bar.finish();
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - stage_start).count();
    const int ran = sc.steps - start_step;
    (stage == 1 ? summary.vae_steps_per_s : summary.ldm_steps_per_s) = ran / std::max(1e-9, secs);
    log << "[train] stage " << stage << ": " << ran << " steps in " << fmt(secs, 4) << " s ("
        << fmt(ran / std::max(1e-9, secs), 3) << " steps/s)\n";
  }
  // A resumed run with nothing left to train still reports (and records) the validation.
  if (std::isnan(summary.validation.accuracy)) {
    m.net->eval();
    runValidation(c.vae.steps + c.ldm.steps, 2, false);
  }
  summary.vae_steps = c.vae.steps;
  summary.ldm_steps = c.ldm.steps;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  // The model folder: EMA weights + model.yaml with provenance.
  m.config.training["vae_steps"] = std::to_string(c.vae.steps);
  m.config.training["ldm_steps"] = std::to_string(c.ldm.steps);
  // Speeds of the stages that ran in this process (a resumed run keeps what it can measure).
  if (summary.vae_steps_per_s > 0) m.config.training["vae_steps_per_s"] = fmt(summary.vae_steps_per_s);
  if (summary.ldm_steps_per_s > 0) m.config.training["ldm_steps_per_s"] = fmt(summary.ldm_steps_per_s);
  m.config.training["threads"] = std::to_string(c.threads);
  m.config.training["batch"] = std::to_string(c.objects_per_batch) + " objects x " +
                               std::to_string(c.grasps_per_object) + " grasps";
  m.config.training["val_accuracy"] = fmt(summary.validation.accuracy);
  m.config.training["val_generation_precision"] = fmt(summary.validation.generation_precision);
  m.config.training["val_vae_precision"] = fmt(summary.validation.vae_precision);
  m.updateInfo();
  m.net->eval();
  model->save(out_dir);
  if (options.plots) writePlots(out_dir, log);
  return summary;
}

namespace detail {

void truncateCsv(const std::string& path, int last_step) {
  std::ifstream in(path);
  if (!in) return;
  std::string header, line, kept;
  if (!std::getline(in, header)) return;
  const auto fields = std::count(header.begin(), header.end(), ',');
  kept = header + "\n";
  while (std::getline(in, line)) {
    if (std::count(line.begin(), line.end(), ',') != fields) continue;
    try {
      if (std::stod(line.substr(0, line.find(','))) <= last_step) kept += line + "\n";
    } catch (const std::exception&) {
    }
  }
  in.close();
  std::ofstream out(path + ".tmp");
  out << kept;
  out.close();
  std::rename((path + ".tmp").c_str(), path.c_str());
}

}  // namespace detail

}  // namespace graspldm_ros::model

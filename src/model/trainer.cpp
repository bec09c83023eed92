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
#include "trainer_checkpoint.h"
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
    if (!(s->lr > 0) || !(s->lr_gamma > 0) || !(s->grad_clip > 0))
      fail("lr, lr_gamma, grad_clip > 0");
    if (!(s->ema >= 0 && s->ema < 1)) fail("ema must be in [0, 1)");
  }
  if (!(kl_start > 0) || !(kl_end >= 0)) fail("kl_start > 0 and kl_end ≥ 0");
  if (!(kl_anneal_fraction >= 0 && kl_anneal_fraction <= 1)) fail("kl_anneal_fraction in [0, 1]");
  if (classification_loss != "focal" && classification_loss != "bce")
    fail("classification_loss must be focal or bce");
  if (!(focal_alpha > 0 && focal_alpha < 1) || focal_gamma < 0)
    fail("focal_alpha in (0,1), gamma ≥ 0");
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
    for (std::size_t i = 0; i < o.grasps.size(); ++i)
      (o.success[i] ? p.successes : p.failures).push_back(static_cast<int>(i));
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
        pq[row * 5 + q] =
            qualityIsProbability(q)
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
      for (int k = 0; k < g; ++k)
        p.grasps.push_back(draw(k < num_success ? o.successes : o.failures));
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
torch::Tensor reconstructionError(const DecodedGrasps& d, const Batch& batch,
                                  const TrainConfig& c) {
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

torch::Tensor denoisingLoss(GraspLdmNet& net, const Batch& batch,
                            const torch::Tensor& alphas_cumprod, int steps,
                            at::Generator* generator) {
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

using detail::Accumulator;
using detail::CheckpointState;
using detail::loadCheckpoint;
using detail::lossColumns;
using detail::peekCheckpoint;
using detail::RunState;
using detail::saveCheckpoint;

// ---- EMA, LR ---------------------------------------------------------------------------------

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
      const int ns =
          o.failures.empty() ? g : std::clamp(static_cast<int>(std::lround(g * 0.5)), 1, g);
      for (int k = 0; k < g; ++k) {
        const auto& from = k < ns ? o.successes : o.failures;
        p.grasps.push_back(
            from[std::uniform_int_distribution<std::size_t>(0, from.size() - 1)(rng)]);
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

/// Rotation error to `target` or its 180° turn about the approach, whichever is nearer (both
/// are the same parallel-jaw grasp).
double symmetricRotationErrorDeg(const Eigen::Matrix3d& r, const Eigen::Matrix3d& target) {
  Eigen::Matrix3d flipped = target;
  flipped.col(0) = -flipped.col(0);
  flipped.col(1) = -flipped.col(1);
  return std::min(rotationAngleDeg(r, target), rotationAngleDeg(r, flipped));
}

/// Running sums over the validation batches, summed in batch order.
struct ValidationSums {
  double correct = 0, total = 0, recon = 0, recon_n = 0, t_err = 0, r_err = 0, n_s = 0;
  double denoise = 0, denoise_n = 0, gen_ok = 0, gen_n = 0, vae_ok = 0, vae_n = 0;
  int generation_views = 0;

  ValidationMetrics metrics() const {
    ValidationMetrics out;
    out.denoising = out.generation_precision = out.vae_precision = kNaN;
    out.accuracy = total > 0 ? correct / total : kNaN;
    out.reconstruction = recon_n > 0 ? recon / recon_n : kNaN;
    out.translation_error_mm = n_s > 0 ? t_err / n_s : kNaN;
    out.rotation_error_deg = n_s > 0 ? r_err / n_s : kNaN;
    if (denoise_n > 0) out.denoising = denoise / denoise_n;
    if (gen_n > 0) out.generation_precision = gen_ok / gen_n;
    if (vae_n > 0) out.vae_precision = vae_ok / vae_n;
    return out;
  }
};

/// Classification accuracy, reconstruction error and the pose errors of the reconstructed
/// successful grasps of one batch (posterior means, no sampling).
void addReconstruction(GraspLdmNet& net, const Batch& batch, const torch::Tensor& shape,
                       const TrainConfig& c, ValidationSums& s) {
  const int d = c.model.graspDim();
  const auto mu = net->vae->encode(batch.grasp, shape).first;
  const DecodedGrasps dec = net->vae->decode(mu, shape);
  const auto pred = (dec.class_logit.squeeze(-1) > 0).to(torch::kFloat);
  s.correct += (pred == batch.success).sum().item<double>();
  s.total += static_cast<double>(batch.success.numel());
  const auto per = reconstructionError(dec, batch, c);
  s.recon += (per * batch.success).sum().item<double>();
  s.recon_n += batch.success.sum().item<double>();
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
    s.t_err += (ta - tb).norm() * 1000.0;
    s.r_err += symmetricRotationErrorDeg(a.linear(), b.linear());
    s.n_s += 1;
  }
}

/// True when `pose` lies within 2 cm (TCP) and 30° of one of `goods`.
bool nearSuccess(const Eigen::Isometry3d& pose, const std::vector<Eigen::Isometry3d>& goods,
                 double tcp_depth) {
  const Eigen::Vector3d tcp = pose * Eigen::Vector3d(0, 0, tcp_depth);
  for (const auto& good : goods) {
    if ((good * Eigen::Vector3d(0, 0, tcp_depth) - tcp).norm() > 0.02) continue;
    if (symmetricRotationErrorDeg(pose.linear(), good.linear()) <= 30.0) return true;
  }
  return false;
}

/// Generation check on the first 16 views of all batches: share of DDIM-10 samples near some
/// successful grasp of the view's object, and the same for latents from the VAE prior N(0, I)
/// (what diffusion adds).
void addGenerationCheck(GraspLdm::Impl& m, const std::vector<Pick>& picks,
                        const torch::Tensor& shape, const TrainConfig& c, at::Generator& gen,
                        ValidationSums& s) {
  GraspLdmNet& net = m.net;
  for (std::size_t b = 0; b < picks.size() && s.generation_views < 16; ++b, ++s.generation_views) {
    const Pick& p = picks[b];
    const TrainingObject& o = *p.object->object;
    const PreparedCloud& cloud = p.object->views[p.view];
    const Eigen::Isometry3d frame =
        Eigen::Translation3d(-cloud.centre) * o.views[p.view].world_from_object;
    std::vector<Eigen::Isometry3d> goods;
    for (int k : p.object->successes) goods.push_back(frame * o.grasps[k]);
    const auto view_shape = shape.narrow(0, static_cast<std::int64_t>(b), 1);
    SamplerSettings settings;
    settings.steps = 10;
    const auto x = sampleLatents(net->denoiser, m.schedule, view_shape, 32, settings,
                                 c.model.diffusion.clip, gen);
    const auto z_prior = torch::randn({1, 32, c.model.vae.latent}, gen, torch::kFloat);
    for (int source = 0; source < 2; ++source) {
      const auto z = source == 0 ? x * net->latent_std + net->latent_mean : z_prior;
      const auto grasps =
          decodedToGrasps(net->vae->decode(z, view_shape), Eigen::Vector3d::Zero(), c.model);
      for (const auto& g : grasps) {
        const bool ok = nearSuccess(g.pose, goods, c.model.tcp_depth);
        (source == 0 ? s.gen_ok : s.vae_ok) += ok ? 1 : 0;
        (source == 0 ? s.gen_n : s.vae_n) += 1;
      }
    }
  }
}

ValidationMetrics validate(GraspLdm& model, const ValidationSet& set, const TrainConfig& c,
                           bool with_diffusion) {
  GraspLdm::Impl& m = model.impl();
  GraspLdmNet& net = m.net;
  torch::NoGradGuard no_grad;
  ValidationSums sums;
  const auto ac = torch::tensor(
      std::vector<float>(m.schedule.alphas_cumprod.begin(), m.schedule.alphas_cumprod.end()));
  // One generator for the denoising loss and the samples, seeded: validation never moves the
  // training's random streams and gives the same numbers for the same weights.
  at::Generator gen = at::detail::createCPUGenerator(c.seed + 999);
  for (const auto& picks : set.batches) {
    const Batch batch = makeBatch(picks, c.model);
    const auto shape = net->encoder->forward(batch.clouds);
    addReconstruction(net, batch, shape, c, sums);
    if (!with_diffusion) continue;
    sums.denoise += denoisingLoss(net, batch, ac, m.schedule.steps, &gen).item<double>();
    sums.denoise_n += 1;
    addGenerationCheck(m, picks, shape, c, gen, sums);
  }
  return sums.metrics();
}

// ---- logs and plots --------------------------------------------------------------------------

std::vector<std::string> trainingHeader() {
  std::vector<std::string> h{"step", "stage", "lr", "kl_weight"};
  for (const auto& c : lossColumns()) h.push_back(c);
  h.push_back("steps_per_s");
  return h;
}

std::vector<std::string> validationHeader() {
  return {"step",
          "stage",
          "val_accuracy",
          "val_reconstruction",
          "val_translation_mm",
          "val_rotation_deg",
          "val_denoising",
          "val_generation_precision",
          "val_vae_precision"};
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

/// First line of an exception's message (torch's carry a C++ backtrace after it).
std::string firstLine(const std::exception& e) {
  const std::string what = e.what();
  return what.substr(0, what.find('\n'));
}

// ---- the loop --------------------------------------------------------------------------------

/// One call of train(): the state both stages share, and one method per job (setup, resume,
/// a stage, a step, logging, validation, the model folder). The order of every random draw is
/// the one of an uninterrupted run, resumed or not.
class TrainingRun {
 public:
  TrainingRun(const TrainConfig& config, const TrainingSet& data, const std::string& out_dir,
              const TrainOptions& options);
  TrainSummary run();

 private:
  void createNetworks();
  void prepareData();
  void findCheckpoint();
  void openLogs();
  bool runStage(int stage);
  void standardiseLatents();
  void restoreRunState(const RunState& run, bool run_restored, std::mt19937_64& rng);
  bool trainSteps(int stage, const StageConfig& sc, const std::vector<torch::Tensor>& params,
                  torch::optim::Adam& opt, Ema& ema, std::mt19937_64& rng, int start_step);
  std::map<std::string, double> optimise(int stage, int step, const StageConfig& sc,
                                         const std::vector<torch::Tensor>& params,
                                         torch::optim::Adam& opt, std::mt19937_64& rng, double& kl);
  void logRow(int global_step, int stage, double lr, double kl, double rate);
  void runValidation(int global_step, int stage, bool write_row = true);
  void saveModel();

  GraspLdm::Impl& m() { return model_->impl(); }

  TrainConfig c_;
  const TrainingSet& data_;
  const std::string out_dir_;
  const TrainOptions& options_;
  std::ostream& log_;
  const std::string ckpt_path_;
  const std::chrono::steady_clock::time_point wall_start_;

  std::unique_ptr<GraspLdm> model_;  ///< holds the EMA weights: what is shipped
  GraspLdmNet net_{nullptr};         ///< the weights the optimiser updates
  std::vector<PreparedObject> train_objects_, val_objects_;
  int val_every_ = 100;
  ValidationSet val_set_;

  CheckpointState state_;
  bool resume_ = false;
  std::unique_ptr<report::CsvWriter> csv_, val_csv_;

  TrainSummary summary_;
  Accumulator acc_;
  int steps_this_run_ = 0;
  torch::Tensor ac_tensor_;
  std::unique_ptr<BatchSampler> sampler_;
};

TrainingRun::TrainingRun(const TrainConfig& config, const TrainingSet& data,
                         const std::string& out_dir, const TrainOptions& options)
    : c_(config),
      data_(data),
      out_dir_(out_dir),
      options_(options),
      log_(options.log ? *options.log : std::cerr),
      ckpt_path_(out_dir + "/checkpoint/checkpoint.pt"),
      wall_start_(std::chrono::steady_clock::now()) {
  c_.validate();
  if (data_.gripper != c_.model.gripper) {
    throw ModelError("dataset gripper '" + data_.gripper + "' differs from the config's '" +
                     c_.model.gripper + "'");
  }
  for (const auto& o : data_.train) o.validate();
  applyThreads(c_.threads);
  fs::create_directories(out_dir_ + "/checkpoint");

  computeQualityNormalisation(data_.train, c_.model);
  for (const auto& [k, v] : data_.provenance) c_.model.training[k] = v;
  c_.model.training["seed"] = std::to_string(c_.seed);
  if (!options_.command_line.empty()) c_.model.training["command"] = options_.command_line;

  createNetworks();
  prepareData();
  findCheckpoint();
  openLogs();
  summary_.num_parameters = countParameters(*net_);
  ac_tensor_ = torch::tensor(
      std::vector<float>(m().schedule.alphas_cumprod.begin(), m().schedule.alphas_cumprod.end()));
  sampler_ = std::make_unique<BatchSampler>(train_objects_, c_);
}

/// The shipped model (EMA weights) and the trained copy, both with the seeded initialisation.
void TrainingRun::createNetworks() {
  model_ = GraspLdm::createUntrained(c_.model, c_.seed);
  torch::manual_seed(c_.seed);
  net_ = GraspLdmNet(c_.model);
  {
    torch::NoGradGuard no_grad;
    auto dst = m().net->named_parameters();
    for (const auto& p : net_->named_parameters()) dst[p.key()].copy_(p.value());
  }
  net_->train();
}

void TrainingRun::prepareData() {
  train_objects_ = prepareObjects(data_.train, c_.model, 1 << 30);
  val_objects_ = prepareObjects(data_.val, c_.model, c_.val_views_per_object);
  if (train_objects_.empty())
    throw ModelError("no usable training objects (views with enough points and successes)");
  std::size_t train_views = 0;
  for (const auto& o : train_objects_) train_views += o.views.size();
  const int epoch_steps = std::max<int>(1, static_cast<int>(train_views / c_.objects_per_batch));
  // Tiny datasets have epochs of a few steps: validate at most every 100 steps then.
  val_every_ = c_.validation_every > 0 ? c_.validation_every : std::max(epoch_steps, 100);
  val_set_ = makeValidationSet(val_objects_, c_);
  log_ << "[train] " << train_objects_.size() << " train objects (" << train_views << " views), "
       << val_objects_.size() << " val objects; " << countParameters(*net_)
       << " parameters; epoch = " << epoch_steps << " steps\n";
}

/// Resume: which stage / step the checkpoint holds.
void TrainingRun::findCheckpoint() {
  resume_ = options_.resume && fs::exists(ckpt_path_);
  if (options_.resume && !resume_)
    log_ << "[train] --resume: no checkpoint in " << out_dir_ << ", starting fresh\n";
  if (!resume_) return;
  try {
    state_ = peekCheckpoint(ckpt_path_);
  } catch (const std::exception& e) {
    throw ModelError(ckpt_path_ + ": corrupt checkpoint (" + firstLine(e) + ")");
  }
  log_ << "[train] resuming from " << ckpt_path_ << " (stage " << state_.stage << ", step "
       << state_.step << ")\n";
}

/// training.csv and validation.csv; a resumed run drops the rows after its checkpoint.
void TrainingRun::openLogs() {
  if (resume_) {
    const int resume_global = state_.stage == 1 ? state_.step : c_.vae.steps + state_.step;
    detail::truncateCsv(out_dir_ + "/training.csv", resume_global);
    detail::truncateCsv(out_dir_ + "/validation.csv", resume_global);
  }
  csv_ = std::make_unique<report::CsvWriter>(out_dir_ + "/training.csv", trainingHeader(), resume_);
  val_csv_ = std::make_unique<report::CsvWriter>(out_dir_ + "/validation.csv", validationHeader(),
                                                 resume_);
}

TrainSummary TrainingRun::run() {
  for (int stage = 1; stage <= 2; ++stage) {
    if (!runStage(stage)) return summary_;  // stopped (stop_after_steps)
  }
  // A resumed run with nothing left to train still reports (and records) the validation.
  if (std::isnan(summary_.validation.accuracy)) {
    m().net->eval();
    runValidation(c_.vae.steps + c_.ldm.steps, 2, false);
  }
  summary_.vae_steps = c_.vae.steps;
  summary_.ldm_steps = c_.ldm.steps;
  summary_.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
  saveModel();
  if (options_.plots) writePlots(out_dir_, log_);
  return summary_;
}

/// Stage 1 trains encoder + VAE, stage 2 the denoiser on the frozen EMA VAE. False when the run
/// stopped inside the stage.
bool TrainingRun::runStage(int stage) {
  const StageConfig& sc = stage == 1 ? c_.vae : c_.ldm;
  if (resume_ && state_.stage > stage) return true;  // stage 1 finished before the kill
  const bool restore = resume_ && state_.stage == stage;
  const std::vector<std::string> prefixes = stage == 1
                                                ? std::vector<std::string>{"encoder.", "vae."}
                                                : std::vector<std::string>{"denoiser."};
  if (stage == 2 && !restore) standardiseLatents();
  const auto params = stageParameters(net_, stage);
  torch::optim::Adam opt(params, torch::optim::AdamOptions(sc.lr));
  int start_step = 0;
  RunState run;
  bool run_restored = false;
  if (restore) {
    try {
      run_restored = loadCheckpoint(ckpt_path_, net_, m().net, opt, run);
    } catch (const std::exception& e) {
      throw ModelError(ckpt_path_ + ": cannot restore (" + firstLine(e) + ")");
    }
    start_step = state_.step;
  }
  if (stage == 2) {
    net_->eval();  // frozen encoder / VAE; only the denoiser trains
    net_->denoiser->train();
  }
  Ema ema(net_, m().net, prefixes, sc.ema);
  const int offset = stage == 1 ? 0 : c_.vae.steps;
  std::mt19937_64 rng(c_.seed * 1000003ULL + static_cast<std::uint64_t>(offset + start_step));
  torch::manual_seed(c_.seed + offset + start_step);
  if (restore) restoreRunState(run, run_restored, rng);
  if (sc.steps == 0) return true;
  return trainSteps(stage, sc, params, opt, ema, rng, start_step);
}

/// Before stage 2: freezes the shipped (EMA) stage-1 networks and standardises their latents
/// (mean and std of the posterior means of successful training grasps).
void TrainingRun::standardiseLatents() {
  Ema(net_, m().net, {"encoder.", "vae."}, 0.0).copyToSource();
  torch::NoGradGuard no_grad;
  net_->eval();
  std::mt19937_64 rng(c_.seed + 77);
  std::vector<torch::Tensor> mus;
  const int batches = std::max(4, 4096 / (c_.objects_per_batch * c_.grasps_per_object));
  for (int i = 0; i < batches; ++i) {
    const Batch batch = makeBatch(sampler_->sample(rng, true), c_.model);
    const auto shape = net_->encoder->forward(batch.clouds);
    mus.push_back(net_->vae->encode(batch.grasp, shape).first.reshape({-1, c_.model.vae.latent}));
  }
  const auto all = torch::cat(mus, 0);
  const auto mean = all.mean(0), std = all.std(0).clamp_min(1e-3);
  net_->latent_mean.copy_(mean);
  net_->latent_std.copy_(std);
  m().net->latent_mean.copy_(mean);
  m().net->latent_std.copy_(std);
}

/// Continues the random streams, the data order and the open log interval exactly where the
/// checkpoint left them: the rest of the run is the uninterrupted run's.
void TrainingRun::restoreRunState(const RunState& run, bool run_restored, std::mt19937_64& rng) {
  if (!run_restored) {
    log_ << "[train] warning: " << ckpt_path_ << " has no random/data-order state (written by an "
         << "older version): training continues from its weights with fresh random streams, "
         << "not bit-identical to an uninterrupted run\n";
    return;
  }
  try {
    detail::setEngineState(rng, run.rng);
    detail::setTorchRngState(run.torch_rng);
    sampler_->setOrder(run.order);
  } catch (const std::exception& e) {
    throw ModelError(ckpt_path_ + ": cannot restore the random state (" + firstLine(e) + ")");
  }
  acc_ = run.acc;
}

/// The steps of one stage from `start_step`, with logging, validation and checkpoints. False
/// when the run stopped (stop_after_steps).
bool TrainingRun::trainSteps(int stage, const StageConfig& sc,
                             const std::vector<torch::Tensor>& params, torch::optim::Adam& opt,
                             Ema& ema, std::mt19937_64& rng, int start_step) {
  report::ProgressBar bar(stage == 1 ? "vae" : "ldm", sc.steps, "steps", false, &log_, 10.0,
                          start_step);
  const int offset = stage == 1 ? 0 : c_.vae.steps;
  const auto stage_start = std::chrono::steady_clock::now();
  auto interval_start = stage_start;
  for (int step = start_step; step < sc.steps; ++step) {
    const double lr = stageLr(sc, step);
    setLr(opt, lr);
    double kl = kNaN;
    const auto values = optimise(stage, step, sc, params, opt, rng, kl);
    ema.update(step);
    acc_.add(values);
    const int done = step + 1;
    const int global = offset + done;
    bar.add();
    if (done % c_.log_every == 0 || done == sc.steps) {
      const double secs =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - interval_start).count();
      const double rate = acc_.count / std::max(1e-9, secs);
      interval_start = std::chrono::steady_clock::now();
      bar.setSuffix((stage == 1 ? "loss " + fmt(acc_.mean("vae_total"), 3)
                                : "loss " + fmt(acc_.mean("denoising"), 3)));
      logRow(global, stage, lr, kl, rate);
    }
    if (done % val_every_ == 0 || done == sc.steps) {
      m().net->eval();
      runValidation(global, stage);
    }
    ++steps_this_run_;
    const bool stop =
        options_.stop_after_steps >= 0 && steps_this_run_ >= options_.stop_after_steps;
    if (done % c_.checkpoint_every == 0 || done == sc.steps || stop) {
      saveCheckpoint(ckpt_path_, net_, m().net, opt, stage, done, rng, sampler_->order(), acc_);
    }
    if (stop) {
      summary_.stopped = true;
      log_ << "[train] stopped after " << steps_this_run_ << " steps (checkpoint at stage " << stage
           << ")\n";
      return false;
    }
  }
  bar.finish();
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - stage_start).count();
  const int ran = sc.steps - start_step;
  (stage == 1 ? summary_.vae_steps_per_s : summary_.ldm_steps_per_s) = ran / std::max(1e-9, secs);
  log_ << "[train] stage " << stage << ": " << ran << " steps in " << fmt(secs, 4) << " s ("
       << fmt(ran / std::max(1e-9, secs), 3) << " steps/s)\n";
  return true;
}

/// One optimiser step on a fresh batch; returns the loss terms for the log (`kl`: the KL weight
/// of stage 1, NaN in stage 2).
std::map<std::string, double> TrainingRun::optimise(int stage, int step, const StageConfig& sc,
                                                    const std::vector<torch::Tensor>& params,
                                                    torch::optim::Adam& opt, std::mt19937_64& rng,
                                                    double& kl) {
  const Batch batch = makeBatch(sampler_->sample(rng, stage == 2), c_.model);
  std::map<std::string, double> values;
  torch::Tensor total;
  if (stage == 1) {
    kl = klWeight(c_, step);
    const VaeLosses l = vaeLosses(net_, batch, c_, true);
    total = l.reconstruction + kl * l.kld + c_.classification_weight * l.classification +
            c_.quality_weight * l.quality;
    values = {{"classification", l.classification.item<double>()},
              {"reconstruction", l.reconstruction.item<double>()},
              {"kld", l.kld.item<double>()},
              {"latent", kl * l.kld.item<double>()},
              {"quality", l.quality.item<double>()},
              {"vae_total", total.item<double>()}};
  } else {
    total = denoisingLoss(net_, batch, ac_tensor_, m().schedule.steps, nullptr);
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
  return values;
}

/// One training.csv row: the means of the steps since the last row.
void TrainingRun::logRow(int global_step, int stage, double lr, double kl, double rate) {
  std::vector<double> row{static_cast<double>(global_step), static_cast<double>(stage), lr, kl};
  for (const auto& name : lossColumns()) row.push_back(acc_.mean(name));
  row.push_back(rate);
  csv_->row(row);
  for (const auto& name : lossColumns()) {
    const double v = acc_.mean(name);
    if (!std::isfinite(v)) continue;
    if (!summary_.first_loss.count(name)) summary_.first_loss[name] = v;
    summary_.last_loss[name] = v;
  }
  acc_.clear();
}

void TrainingRun::runValidation(int global_step, int stage, bool write_row) {
  if (val_set_.batches.empty()) return;
  const ValidationMetrics v = validate(*model_, val_set_, c_, stage == 2);
  summary_.validation = v;
  if (!write_row) return;
  val_csv_->row(std::vector<double>{static_cast<double>(global_step), static_cast<double>(stage),
                                    v.accuracy, v.reconstruction, v.translation_error_mm,
                                    v.rotation_error_deg, v.denoising, v.generation_precision,
                                    v.vae_precision});
}

/// The model folder: EMA weights + model.yaml with provenance.
void TrainingRun::saveModel() {
  GraspLdm::Impl& m = model_->impl();
  m.config.training["vae_steps"] = std::to_string(c_.vae.steps);
  m.config.training["ldm_steps"] = std::to_string(c_.ldm.steps);
  // Speeds of the stages that ran in this process (a resumed run keeps what it can measure).
  if (summary_.vae_steps_per_s > 0)
    m.config.training["vae_steps_per_s"] = fmt(summary_.vae_steps_per_s);
  if (summary_.ldm_steps_per_s > 0)
    m.config.training["ldm_steps_per_s"] = fmt(summary_.ldm_steps_per_s);
  m.config.training["threads"] = std::to_string(c_.threads);
  m.config.training["batch"] = std::to_string(c_.objects_per_batch) + " objects x " +
                               std::to_string(c_.grasps_per_object) + " grasps";
  m.config.training["val_accuracy"] = fmt(summary_.validation.accuracy);
  m.config.training["val_generation_precision"] = fmt(summary_.validation.generation_precision);
  m.config.training["val_vae_precision"] = fmt(summary_.validation.vae_precision);
  m.updateInfo();
  m.net->eval();
  model_->save(out_dir_);
}

}  // namespace

TrainSummary train(const TrainConfig& config, const TrainingSet& data, const std::string& out_dir,
                   const TrainOptions& options) {
  return TrainingRun(config, data, out_dir, options).run();
}

}  // namespace graspldm_ros::model

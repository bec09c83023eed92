#include "graspldm_ros/model/critic_trainer.h"

#include <algorithm>
#include <array>
#include <map>
#include <chrono>
#include <cmath>
#include <limits>
#include <filesystem>
#include <numeric>
#include <random>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "config_yaml.h"
#include "resume_state.h"
#include "training_csv.h"
#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/model/grasp_ldm.h"
#include "grasp_ldm_impl.h"
#include "networks.h"
#include "graspldm_ros/report/csv.h"
#include "graspldm_ros/report/plot.h"
#include "graspldm_ros/report/progress.h"

namespace graspldm_ros::model {

namespace fs = std::filesystem;

void CriticTrainConfig::validate() const {
  auto fail = [](const std::string& what) { throw ModelError("critic train config: " + what); };
  critic.validate(/*boxes_required=*/false);  // trainCritic takes them from the URDF
  if (urdf_dir.empty()) fail("urdf_dir must not be empty");
  if (threads < 1) fail("threads must be ≥ 1");
  if (steps < 0 || batch < 2) fail("steps must be ≥ 0 and batch ≥ 2");
  if (!(success_fraction > 0 && success_fraction < 1)) fail("success_fraction must be in (0, 1)");
  if (!(lr > 0) || !(lr_gamma > 0) || !(grad_clip > 0))
    fail("lr, lr_gamma and grad_clip must be positive");
  if (log_every < 1 || checkpoint_every < 1 || validation_every < 1)
    fail("log_every, checkpoint_every and validation_every must be ≥ 1");
  if (val_views_per_object < 1 || val_grasps_per_view < 10)
    fail("val_views_per_object must be ≥ 1 and val_grasps_per_view ≥ 10");
  if (!(generated_fraction >= 0 && generated_fraction < 1))
    fail("generated_fraction must be in [0, 1)");
  if (!(view_dropout >= 0 && view_dropout < 1)) fail("view_dropout must be in [0, 1)");
}

CriticTrainConfig readCriticTrainConfig(const std::string& path) {
  detail::ConfigMap node = detail::loadConfigMap(path, "critic train config");
  CriticTrainConfig c;
  // The gripper geometry is the model's (trainCritic copies it), whatever the file says.
  if (node.has("critic")) {
    detail::ConfigMap k = node.section("critic");
    detail::readCriticKeys(k, c.critic);
  }
  node.read("threads", c.threads);
  node.read("seed", c.seed);
  node.read("steps", c.steps);
  node.read("batch", c.batch);
  node.read("success_fraction", c.success_fraction);
  node.read("lr", c.lr);
  node.read("lr_milestones", c.lr_milestones);
  node.read("lr_gamma", c.lr_gamma);
  node.read("grad_clip", c.grad_clip);
  node.read("view_dropout", c.view_dropout);
  node.read("urdf_dir", c.urdf_dir);
  detail::readLoggingKeys(node, c);
  node.read("generated", c.generated);
  node.read("generated_fraction", c.generated_fraction);
  node.finish();
  try {
    c.validate();
  } catch (const ModelError& e) {
    core::yaml::raise<ModelError>({"", path}, 0, e.what());  // "critic train config: …"
  }
  return c;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct CriticView {
  Eigen::Matrix3Xf points;  // finite points, world frame
  float min_z = 0.0f;
  Eigen::Isometry3d world_from_object;
  Eigen::Vector3d camera;  // world frame
  bool usable = false;     // enough points
};

/// A grasp to judge: gripper base pose in the world frame of `view`, and its physics label.
struct Sample {
  const CriticView* view;
  Eigen::Isometry3d pose;
  float label;
  bool hide_camera = false;  // view dropout: trained as if the camera were unknown
};

/// A generated grasp re-labelled in physics: its view index and pose in the mesh frame.
struct GeneratedGrasp {
  int view;
  Eigen::Isometry3d pose;
};

struct CriticObject {
  const TrainingObject* object = nullptr;
  std::vector<CriticView> views;  // indexed as the dataset's views
  std::vector<int> usable_views;
  std::vector<int> successes, failures;
  std::vector<GeneratedGrasp> generated[2];  // [0] failures, [1] successes

  Sample labelled(int view, int grasp) const {
    return {&views[view], views[view].world_from_object * object->grasps[grasp],
            object->success[grasp] ? 1.0f : 0.0f};
  }
  Sample fromGenerated(const GeneratedGrasp& g, int label) const {
    return {&views[g.view], views[g.view].world_from_object * g.pose, static_cast<float>(label)};
  }
};

std::vector<CriticObject> prepare(const std::vector<TrainingObject>& objects, int min_points) {
  std::vector<CriticObject> out;
  for (const auto& o : objects) {
    CriticObject c;
    c.object = &o;
    for (std::size_t i = 0; i < o.grasps.size(); ++i)
      (o.success[i] ? c.successes : c.failures).push_back(static_cast<int>(i));
    for (const auto& v : o.views) {
      CriticView cv;
      cv.points.resize(3, v.points.cols());
      Eigen::Index n = 0;
      cv.min_z = std::numeric_limits<float>::infinity();
      for (Eigen::Index i = 0; i < v.points.cols(); ++i) {
        if (!v.points.col(i).allFinite()) continue;
        cv.points.col(n++) = v.points.col(i);
        cv.min_z = std::min(cv.min_z, v.points(2, i));
      }
      cv.points.conservativeResize(3, n);
      cv.world_from_object = v.world_from_object;
      cv.camera = v.camera;
      cv.usable = n >= min_points;
      if (cv.usable) c.usable_views.push_back(static_cast<int>(c.views.size()));
      c.views.push_back(std::move(cv));
    }
    if (!c.usable_views.empty() && !c.successes.empty() && !c.failures.empty())
      out.push_back(std::move(c));
  }
  return out;
}

/// Adds the rows of evaluate_generator grasps.csv files to the objects they name (views that
/// exist and are usable, valid grasps only). Returns the rows added.
std::size_t addGenerated(const std::vector<std::string>& files,
                         std::vector<CriticObject>& objects) {
  std::map<std::string, CriticObject*> by_name;
  for (auto& o : objects) by_name[o.object->name] = &o;
  std::size_t added = 0;
  for (const auto& file : files) {
    report::CsvTable t;
    try {
      t = report::readCsv(file);
    } catch (const std::exception& e) {
      throw ModelError("generated grasps " + file + ": " + e.what());
    }
    std::size_t c_object, c_view, c_valid, c_success, c_pose[7];
    try {
      c_object = t.column("object");
      c_view = t.column("view");
      c_valid = t.column("valid");
      c_success = t.column("success");
      const char* names[7] = {"x", "y", "z", "qx", "qy", "qz", "qw"};
      for (int k = 0; k < 7; ++k) c_pose[k] = t.column(names[k]);
    } catch (const std::exception& e) {
      throw ModelError("generated grasps " + file + ": " + e.what() +
                       " (expected evaluate_generator's grasps.csv)");
    }
    for (const auto& row : t.rows) {
      auto it = by_name.find(row[c_object]);
      if (it == by_name.end() || row[c_valid] != "1") continue;
      CriticObject& o = *it->second;
      const int view = std::stoi(row[c_view]);
      if (view < 0 || view >= static_cast<int>(o.views.size()) || !o.views[view].usable) continue;
      double v[7];
      for (int k = 0; k < 7; ++k) v[k] = std::stod(row[c_pose[k]]);
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
      pose.linear() = Eigen::Quaterniond(v[6], v[3], v[4], v[5]).normalized().toRotationMatrix();
      o.generated[row[c_success] == "1" ? 1 : 0].push_back({view, pose});
      ++added;
    }
  }
  return added;
}

struct Batch {
  CriticBatch input;
  torch::Tensor label;  // [N]
};

Batch makeBatch(const std::vector<Sample>& samples, const CriticConfig& config,
                std::mt19937_64& rng) {
  std::vector<const Eigen::Matrix3Xf*> clouds;
  std::vector<float> min_z, labels;
  std::vector<Eigen::Isometry3d> poses;
  std::vector<const Eigen::Vector3d*> cameras;
  for (const Sample& s : samples) {
    clouds.push_back(&s.view->points);
    cameras.push_back(s.hide_camera ? nullptr : &s.view->camera);
    min_z.push_back(s.view->min_z);
    poses.push_back(s.pose);
    labels.push_back(s.label);
  }
  Batch b;
  b.input = makeCriticBatch(clouds, min_z, poses, config, rng, false, cameras);
  b.label = torch::tensor(labels);
  return b;
}

template <typename T, typename Rng>
const T& pick(const std::vector<T>& from, Rng& rng) {
  return from[std::uniform_int_distribution<std::size_t>(0, from.size() - 1)(rng)];
}

/// Draws batches: labelled grasps of random objects and views, and (when there are any) a share
/// of generated grasps, each source balanced by success_fraction.
class BatchSampler {
 public:
  BatchSampler(const std::vector<CriticObject>& objects, const CriticTrainConfig& c)
      : objects_(objects), c_(c) {
    for (std::size_t i = 0; i < objects.size(); ++i)
      for (int label = 0; label < 2; ++label)
        if (!objects[i].generated[label].empty()) generated_[label].push_back(static_cast<int>(i));
  }
  bool hasGenerated() const { return !generated_[0].empty() && !generated_[1].empty(); }

  std::vector<Sample> batch(std::mt19937_64& rng) const {
    std::vector<Sample> out;
    std::uniform_int_distribution<std::size_t> object(0, objects_.size() - 1);
    std::bernoulli_distribution success(c_.success_fraction), generated(c_.generated_fraction);
    for (int i = 0; i < c_.batch; ++i) {
      const int label = success(rng) ? 1 : 0;
      if (hasGenerated() && generated(rng)) {
        const CriticObject& o = objects_[pick(generated_[label], rng)];
        out.push_back(o.fromGenerated(pick(o.generated[label], rng), label));
      } else {
        const CriticObject& o = objects_[object(rng)];
        out.push_back(
            o.labelled(pick(o.usable_views, rng), pick(label ? o.successes : o.failures, rng)));
      }
      // Drawn only for critics that see the camera, so other runs keep their streams.
      if (c_.critic.view_features && c_.view_dropout > 0)
        out.back().hide_camera = std::bernoulli_distribution(c_.view_dropout)(rng);
    }
    return out;
  }

 private:
  const std::vector<CriticObject>& objects_;
  const CriticTrainConfig& c_;
  std::vector<int> generated_[2];  // objects with generated failures / successes
};

/// Per val view: val_grasps_per_view labelled grasps, half successes and half failures.
std::vector<std::vector<Sample>> validationSet(const std::vector<CriticObject>& objects,
                                               const CriticTrainConfig& c) {
  std::mt19937_64 rng(c.seed + 4242);
  std::vector<std::vector<Sample>> views;
  for (const auto& o : objects) {
    for (int k = 0; k < std::min<int>(c.val_views_per_object, o.usable_views.size()); ++k) {
      const int v = o.usable_views[k];
      std::vector<Sample> s;
      for (int g = 0; g < c.val_grasps_per_view; ++g)
        s.push_back(o.labelled(v, pick(g % 2 == 0 ? o.successes : o.failures, rng)));
      views.push_back(std::move(s));
    }
  }
  return views;
}

/// Per (val object, view): all its generated grasps, as they were generated (natural base rate).
std::vector<std::vector<Sample>> generatedValidationSet(const std::vector<CriticObject>& objects) {
  std::vector<std::vector<Sample>> views;
  for (const auto& o : objects) {
    std::map<int, std::vector<Sample>> per_view;
    for (int label = 0; label < 2; ++label)
      for (const auto& g : o.generated[label])
        per_view[g.view].push_back(o.fromGenerated(g, label));
    for (auto& [view, samples] : per_view)
      if (samples.size() >= 10) views.push_back(std::move(samples));
  }
  return views;
}

/// loss, accuracy, top-10 share and base rate of `views` (NaN when empty), in that order.
std::array<double, 4> score(GraspCritic& critic, const std::vector<std::vector<Sample>>& views,
                            const CriticConfig& config, std::uint64_t seed) {
  torch::NoGradGuard no_grad;
  critic->eval();
  std::mt19937_64 rng(seed);
  double loss = 0, correct = 0, n = 0, top = 0, top_n = 0, positives = 0;
  for (const auto& samples : views) {
    const Batch b = makeBatch(samples, config, rng);
    const auto logit = critic->forward(b.input.points, b.input.features);
    loss += torch::binary_cross_entropy_with_logits(logit, b.label).item<double>() * samples.size();
    const std::size_t top_k = std::min<std::size_t>(10, samples.size());
    const auto l = logit.contiguous();
    const float* pl = l.data_ptr<float>();
    const float* y = b.label.data_ptr<float>();
    std::vector<int> order(samples.size());
    std::iota(order.begin(), order.end(), 0);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      correct += (pl[i] > 0) == (y[i] > 0.5f);
      positives += y[i];
    }
    std::partial_sort(order.begin(), order.begin() + top_k, order.end(),
                      [&](int a, int b2) { return pl[a] > pl[b2]; });
    for (std::size_t i = 0; i < top_k; ++i) top += y[order[i]];
    top_n += top_k;
    n += samples.size();
  }
  critic->train();
  if (n == 0) return {kNaN, kNaN, kNaN, kNaN};
  return {loss / n, correct / n, top / top_n, positives / n};
}

CriticValidation validate(GraspCritic& critic, const std::vector<std::vector<Sample>>& labelled,
                          const std::vector<std::vector<Sample>>& generated,
                          const CriticConfig& config, std::uint64_t seed) {
  CriticValidation v;
  const auto a = score(critic, labelled, config, seed);
  const auto b = score(critic, generated, config, seed);
  v.loss = a[0], v.accuracy = a[1], v.top10 = a[2], v.base_rate = a[3];
  v.generated_loss = b[0], v.generated_accuracy = b[1], v.generated_top10 = b[2],
  v.generated_base_rate = b[3];
  return v;
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

/// Besides weights and optimiser: everything else that decides the rest of a run (a resumed run
/// is bit-identical to an uninterrupted one).
struct RunState {
  torch::Tensor rng;                 ///< the batch and crop std::mt19937_64
  torch::Tensor torch_rng;           ///< torch's default CPU generator
  double loss_sum = 0, acc_sum = 0;  ///< the open log interval
  int interval = 0;
};

void saveCheckpoint(const std::string& path, GraspCritic& critic, torch::optim::Adam& opt, int step,
                    const std::mt19937_64& rng, double loss_sum, double acc_sum, int interval) {
  torch::serialize::OutputArchive archive, a_net, a_opt;
  critic->save(a_net);
  opt.save(a_opt);
  archive.write("critic", a_net);
  archive.write("optimizer", a_opt);
  archive.write("step", torch::tensor(static_cast<std::int64_t>(step)));
  archive.write("rng", detail::engineState(rng));
  archive.write("torch_rng", detail::torchRngState());
  archive.write("log_sums", torch::tensor(std::vector<double>{loss_sum, acc_sum}, torch::kFloat64));
  archive.write("log_count", torch::tensor(static_cast<std::int64_t>(interval)));
  const std::string tmp = path + ".tmp";
  archive.save_to(tmp);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw ModelError("cannot rename to " + path);
}

/// Restores weights and optimiser and returns the step; `has_run` tells whether `run` was filled
/// (checkpoints written before the run state was recorded lack it).
int loadCheckpoint(const std::string& path, GraspCritic& critic, torch::optim::Adam& opt,
                   RunState& run, bool& has_run) {
  try {
    torch::serialize::InputArchive archive, a_net, a_opt;
    archive.load_from(path);
    archive.read("critic", a_net);
    archive.read("optimizer", a_opt);
    torch::Tensor step;
    archive.read("step", step);
    critic->load(a_net);
    opt.load(a_opt);
    torch::Tensor sums, count;
    has_run = archive.try_read("rng", run.rng) && archive.try_read("torch_rng", run.torch_rng) &&
              archive.try_read("log_sums", sums) && archive.try_read("log_count", count);
    if (has_run) {
      const auto s = sums.to(torch::kFloat64).contiguous();
      if (s.numel() != 2) throw ModelError("log_sums must hold 2 values");
      run.loss_sum = s.data_ptr<double>()[0];
      run.acc_sum = s.data_ptr<double>()[1];
      run.interval = static_cast<int>(count.item<std::int64_t>());
    }
    return static_cast<int>(step.item<std::int64_t>());
  } catch (const std::exception& e) {
    throw ModelError(path + ": corrupt critic checkpoint (" +
                     std::string(e.what()).substr(0, std::string(e.what()).find('\n')) + ")");
  }
}

void writePlots(const std::string& model_dir, std::ostream& log) {
  try {
    const auto t = report::readCsv(model_dir + "/critic_training.csv");
    report::PlotOptions o;
    o.title = "critic loss (BCE)";
    o.x_label = "step";
    o.y_label = "loss";
    o.smooth = 5;
    report::saveLinePlot(model_dir + "/plots/critic_loss.png",
                         {{"train", t.numbers("step"), t.numbers("loss")}}, o);
    const auto v = report::readCsv(model_dir + "/critic_validation.csv");
    report::PlotOptions ov;
    ov.title = "critic validation";
    ov.x_label = "step";
    ov.y_label = "share";
    const auto s = v.numbers("step");
    std::vector<report::Series> series{{"accuracy", s, v.numbers("val_accuracy")},
                                       {"top-10 success", s, v.numbers("val_top10")}};
    const auto gen_acc = v.numbers("val_generated_accuracy");
    if (std::any_of(gen_acc.begin(), gen_acc.end(), [](double x) { return std::isfinite(x); })) {
      series.push_back({"accuracy (generated)", s, gen_acc});
      series.push_back({"top-10 success (generated)", s, v.numbers("val_generated_top10")});
    }
    report::saveLinePlot(model_dir + "/plots/critic_validation.png", series, ov);
  } catch (const std::exception& e) {
    log << "[train_critic] plots not written: " << e.what() << "\n";
  }
}

/// The critic's gripper and normalisation come from the GraspLDM model it ranks for.
void adoptModel(CriticTrainConfig& c, const ModelConfig& model) {
  c.critic.gripper = model.gripper;
  c.critic.tcp_depth = model.tcp_depth;
  c.critic.max_width = model.max_width;
  if (c.critic.collision_features) {
    try {
      c.critic.gripper_boxes =
          criticGripperBoxes(core::GripperModel::load(model.gripper, c.urdf_dir));
    } catch (const core::GripperModelError& e) {
      throw ModelError("collision_features need the gripper's URDF (urdf_dir '" + c.urdf_dir +
                       "'): " + e.what());
    }
  }
  c.validate();
  c.critic.validate();  // now with the gripper's boxes
}

double criticLr(const CriticTrainConfig& c, int step) {
  double lr = c.lr;
  for (double m : c.lr_milestones)
    if (step >= m * c.steps) lr *= c.lr_gamma;
  return lr;
}

void setLr(torch::optim::Adam& opt, double lr) {
  for (auto& group : opt.param_groups())
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
}

/// One optimiser step; returns the batch's loss and sets `accuracy` (share classified right).
double optimiseStep(GraspCritic& critic, torch::optim::Adam& opt, const Batch& b,
                    const CriticTrainConfig& c, int step, double& accuracy) {
  const auto logit = critic->forward(b.input.points, b.input.features);
  const auto loss = torch::binary_cross_entropy_with_logits(logit, b.label);
  const double loss_value = loss.item<double>();
  if (!std::isfinite(loss_value))
    throw ModelError("critic training diverged at step " + std::to_string(step) + "; lower lr");
  opt.zero_grad();
  loss.backward();
  torch::nn::utils::clip_grad_norm_(critic->parameters(), c.grad_clip);
  opt.step();
  accuracy = ((logit > 0).to(torch::kFloat) == b.label).to(torch::kFloat).mean().item<double>();
  return loss_value;
}

/// critic.yaml's provenance: data, settings, speed, validation, generated grasps, command.
void recordProvenance(CriticTrainConfig& c, const CriticTrainSummary& summary,
                      const TrainingSet& data, std::size_t gen_train, std::size_t gen_val, int ran,
                      const TrainOptions& options) {
  for (const auto& [k, v] : data.provenance) c.critic.training[k] = v;
  c.critic.training["seed"] = std::to_string(c.seed);
  c.critic.training["steps"] = std::to_string(c.steps);
  c.critic.training["batch"] = std::to_string(c.batch);
  c.critic.training["threads"] = std::to_string(c.threads);
  if (c.critic.view_features) c.critic.training["view_dropout"] = fmt(c.view_dropout);
  if (ran > 0) c.critic.training["steps_per_s"] = fmt(summary.steps_per_s);
  c.critic.training["val_accuracy"] = fmt(summary.validation.accuracy);
  c.critic.training["val_top10"] = fmt(summary.validation.top10);
  if (gen_train > 0) {
    c.critic.training["generated_grasps"] =
        std::to_string(gen_train) + " train, " + std::to_string(gen_val) + " val";
    std::string files;
    for (const auto& f : c.generated) files += (files.empty() ? "" : ", ") + f;
    c.critic.training["generated_files"] = files;
    c.critic.training["generated_fraction"] = fmt(c.generated_fraction);
  }
  if (!std::isnan(summary.validation.generated_accuracy)) {
    c.critic.training["val_generated_accuracy"] = fmt(summary.validation.generated_accuracy);
    c.critic.training["val_generated_top10"] = fmt(summary.validation.generated_top10);
  }
  if (!options.command_line.empty()) c.critic.training["command"] = options.command_line;
}

}  // namespace

CriticTrainSummary trainCritic(const CriticTrainConfig& config_in, const TrainingSet& data,
                               const std::string& model_dir, const TrainOptions& options) {
  std::ostream& log = options.log ? *options.log : std::cerr;
  CriticTrainConfig c = config_in;
  const ModelConfig model = readModelConfig(model_dir + "/model.yaml");
  if (data.gripper != model.gripper) {
    throw ModelError("dataset gripper '" + data.gripper + "' differs from the model's '" +
                     model.gripper + "'");
  }
  adoptModel(c, model);
  applyThreads(c.threads);
  const auto wall_start = std::chrono::steady_clock::now();

  auto train_objects = prepare(data.train, model.encoder.min_points);
  auto val_objects = prepare(data.val, model.encoder.min_points);
  if (train_objects.empty())
    throw ModelError("no usable training objects for the critic (views, successes and failures)");
  const std::size_t gen_train = addGenerated(c.generated, train_objects);
  const std::size_t gen_val = addGenerated(c.generated, val_objects);
  const auto val_views = validationSet(val_objects, c);
  const auto val_generated = generatedValidationSet(val_objects);
  const BatchSampler sampler(train_objects, c);
  log << "[train_critic] " << train_objects.size() << " train objects, " << val_objects.size()
      << " val objects (" << val_views.size() << " val views); generated grasps: " << gen_train
      << " train, " << gen_val << " val"
      << (sampler.hasGenerated() || gen_train == 0 ? "" : " (unused: need successes and failures)")
      << "\n";

  fs::create_directories(model_dir + "/checkpoint");
  fs::create_directories(model_dir + "/plots");
  const std::string ckpt = model_dir + "/checkpoint/critic_checkpoint.pt";
  torch::manual_seed(c.seed);
  GraspCritic critic(c.critic);
  critic->train();
  torch::optim::Adam opt(critic->parameters(), torch::optim::AdamOptions(c.lr));
  int start = 0;
  RunState run;
  bool run_restored = false;
  const bool resume = options.resume && fs::exists(ckpt);
  if (options.resume && !resume) log << "[train_critic] --resume: no checkpoint, starting fresh\n";
  if (resume) {
    start = loadCheckpoint(ckpt, critic, opt, run, run_restored);
    log << "[train_critic] resuming from " << ckpt << " (step " << start << ")\n";
    detail::truncateCsv(model_dir + "/critic_training.csv", start);
    detail::truncateCsv(model_dir + "/critic_validation.csv", start);
  }
  report::CsvWriter csv(model_dir + "/critic_training.csv",
                        {"step", "lr", "loss", "accuracy", "steps_per_s"}, resume);
  report::CsvWriter val_csv(
      model_dir + "/critic_validation.csv",
      {"step", "val_loss", "val_accuracy", "val_top10", "val_base_rate", "val_generated_loss",
       "val_generated_accuracy", "val_generated_top10", "val_generated_base_rate"},
      resume);

  CriticTrainSummary summary;
  summary.num_parameters = countParameters(*critic);
  std::mt19937_64 rng(c.seed * 1000003ULL + static_cast<std::uint64_t>(start));
  torch::manual_seed(c.seed + start);
  report::ProgressBar bar("critic", c.steps, "steps", false, &log, 10.0, start);
  double loss_sum = 0, acc_sum = 0;
  int interval = 0, ran = 0;
  if (resume && run_restored) {
    // The random streams and the open log interval continue where the checkpoint left them.
    try {
      detail::setEngineState(rng, run.rng);
      detail::setTorchRngState(run.torch_rng);
    } catch (const std::exception& e) {
      throw ModelError(ckpt + ": cannot restore the random state (" +
                       std::string(e.what()).substr(0, std::string(e.what()).find('\n')) + ")");
    }
    loss_sum = run.loss_sum;
    acc_sum = run.acc_sum;
    interval = run.interval;
  } else if (resume) {
    log << "[train_critic] warning: " << ckpt << " has no random state (written by an older "
        << "version): training continues from its weights with fresh random streams, not "
        << "bit-identical to an uninterrupted run\n";
  }
  auto interval_start = std::chrono::steady_clock::now();
  const auto run_start = interval_start;
  auto runValidation = [&](int step) {
    if (val_views.empty()) return;
    summary.validation = validate(critic, val_views, val_generated, c.critic, c.seed + 99);
    const CriticValidation& v = summary.validation;
    val_csv.row(std::vector<double>{static_cast<double>(step), v.loss, v.accuracy, v.top10,
                                    v.base_rate, v.generated_loss, v.generated_accuracy,
                                    v.generated_top10, v.generated_base_rate});
  };
  for (int step = start; step < c.steps; ++step) {
    const double lr = criticLr(c, step);
    setLr(opt, lr);
    const Batch b = makeBatch(sampler.batch(rng), c.critic, rng);
    double accuracy = 0;
    loss_sum += optimiseStep(critic, opt, b, c, step, accuracy);
    acc_sum += accuracy;
    ++interval;
    ++ran;
    const int done = step + 1;
    bar.add();
    if (done % c.log_every == 0 || done == c.steps) {
      const double secs =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - interval_start).count();
      interval_start = std::chrono::steady_clock::now();
      const double mean = loss_sum / interval;
      if (std::isnan(summary.first_loss)) summary.first_loss = mean;
      summary.last_loss = mean;
      csv.row(std::vector<double>{static_cast<double>(done), lr, mean, acc_sum / interval,
                                  interval / std::max(1e-9, secs)});
      bar.setSuffix("loss " + fmt(mean));
      loss_sum = acc_sum = 0;
      interval = 0;
    }
    if (done % c.validation_every == 0 || done == c.steps) runValidation(done);
    const bool stop = options.stop_after_steps >= 0 && ran >= options.stop_after_steps;
    if (done % c.checkpoint_every == 0 || done == c.steps || stop)
      saveCheckpoint(ckpt, critic, opt, done, rng, loss_sum, acc_sum, interval);
    if (stop && done < c.steps) {
      summary.stopped = true;
      log << "[train_critic] stopped after " << ran << " steps (checkpoint at step " << done
          << ")\n";
      return summary;
    }
  }
  bar.finish();
  if (std::isnan(summary.validation.accuracy))
    summary.validation = validate(critic, val_views, val_generated, c.critic, c.seed + 99);
  const double run_secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start).count();
  summary.steps = c.steps;
  summary.steps_per_s = ran / std::max(1e-9, run_secs);
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  recordProvenance(c, summary, data, gen_train, gen_val, ran, options);
  critic->eval();
  saveCritic(model_dir, critic, c.critic);
  if (options.plots) writePlots(model_dir, log);
  return summary;
}

}  // namespace graspldm_ros::model

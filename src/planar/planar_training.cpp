#include "graspldm_ros/planar/planar_training.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
#include <random>
#include <sstream>

#include <opencv2/core.hpp>

#include "graspldm_ros/planar/grasp_maps.h"
#include "graspldm_ros/planar/planar_dataset.h"
#include "graspldm_ros/report/plot.h"
#include "graspldm_ros/report/progress.h"
#include "planar_network_impl.h"

namespace graspldm_ros::planar {

namespace fs = std::filesystem;
namespace F = torch::nn::functional;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// One training or validation image, at the network's resolution.
struct Sample {
  cv::Mat input;                    ///< side × side normalised depth
  std::vector<PlanarGrasp> grasps;  ///< successes in the network's pixels
  std::vector<PlanarGrasp> labels;  ///< successes in the stored image's pixels (metric)
  int rows = 0, cols = 0;           ///< stored image size
};

std::vector<Sample> loadSplit(const PlanarDatasetReader& reader, const std::string& split,
                              const PlanarNetworkConfig& net, int limit) {
  std::vector<Sample> out;
  for (const auto& entry : reader.split(split)) {
    // The whole object file once (loadScene would read it again for each of its scenes).
    const PlanarObjectData object =
        readPlanarObject((fs::path(reader.root()) / entry.file).string());
    for (const auto& scene : object.scenes) {
      if (limit > 0 && static_cast<int>(out.size()) >= limit) return out;
      std::vector<PlanarGrasp> successes;
      for (const PlanarLabel& l : scene.labels)
        if (l.outcome == PlanarOutcome::kSuccess) successes.push_back(l.grasp);
      // As in the rectangle datasets, only images with an annotated success.
      if (successes.empty()) continue;
      if (scene.depth.rows != scene.depth.cols && net.input_size == 0)
        throw PlanarNetworkError("planar training: non-square images need network.input_size");
      Sample s;
      const int side = networkInputSize(net, scene.depth.cols);
      s.input = normaliseDepth(scene.depth, side);
      s.rows = scene.depth.rows;
      s.cols = scene.depth.cols;
      s.labels = successes;
      s.grasps = scaleGrasps(successes, double(side) / s.cols, double(side) / s.rows);
      out.push_back(std::move(s));
    }
  }
  return out;
}

/// Flips and quarter turns of a square image and its rectangles: flip_x mirrors columns, then
/// `turns` clockwise quarter turns on screen ((x, y) → (S − 1 − y, x), θ → θ + π/2).
void augment(cv::Mat& image, std::vector<PlanarGrasp>& grasps, bool flip_x, int turns) {
  const double s1 = image.cols - 1;
  if (flip_x) {
    cv::flip(image, image, 1);
    for (auto& g : grasps) {
      g.x = s1 - g.x;
      g.angle = canonicalAngle(-g.angle);
    }
  }
  for (int t = 0; t < turns; ++t) {
    cv::rotate(image, image, cv::ROTATE_90_CLOCKWISE);
    for (auto& g : grasps) {
      const double x = g.x;
      g.x = s1 - g.y;
      g.y = x;
      g.angle = canonicalAngle(g.angle + kPi / 2.0);
    }
  }
}

struct Batch {
  torch::Tensor input, target;
};

Batch makeBatch(const std::vector<Sample>& samples, const std::vector<int>& idx,
                const GraspMapConfig& maps_config, bool do_augment, std::mt19937_64* rng) {
  const int side = samples[idx.front()].input.cols;
  const int ch = 4 * maps_config.bins;
  const auto b = static_cast<std::int64_t>(idx.size());
  Batch batch{torch::empty({b, 1, side, side}), torch::empty({b, ch, side, side})};
  GraspMapConfig mc = maps_config;
  for (std::size_t i = 0; i < idx.size(); ++i) {
    const Sample& s = samples[idx[i]];
    cv::Mat image = s.input.clone();
    std::vector<PlanarGrasp> grasps = s.grasps;
    if (do_augment && rng) {
      const bool flip = ((*rng)() & 1u) != 0;
      const int turns = static_cast<int>((*rng)() % 4u);
      augment(image, grasps, flip, turns);
    }
    // W = 1 is max_width_px of the stored image: scaled to the network's pixels.
    mc.max_width_px = maps_config.max_width_px * side / s.cols;
    const GraspMaps maps = computeGraspMaps(side, side, grasps, mc);
    std::copy(image.ptr<float>(0), image.ptr<float>(0) + side * side,
              batch.input[i].data_ptr<float>());
    std::copy(maps.data().begin(), maps.data().end(), batch.target[i].data_ptr<float>());
  }
  return batch;
}

struct Losses {
  torch::Tensor total, q, cos, sin, w;
};

Losses computeLoss(const torch::Tensor& pred, const torch::Tensor& target, int bins, bool mse,
                   bool positional) {
  auto elem = [&](int k) {
    const torch::Tensor p = pred.narrow(1, k * bins, bins), t = target.narrow(1, k * bins, bins);
    if (mse) return (p - t).pow(2);
    return F::smooth_l1_loss(p, t, F::SmoothL1LossFuncOptions().reduction(torch::kNone));
  };
  const torch::Tensor tq = target.narrow(1, 0, bins);
  auto term = [&](int k) { return positional ? (elem(k) * tq).mean() : elem(k).mean(); };
  Losses l;
  l.q = elem(0).mean();
  l.cos = term(1);
  l.sin = term(2);
  l.w = term(3);
  l.total = static_cast<double>(bins) * (l.q + l.cos + l.sin + l.w);
  return l;
}

const std::vector<std::string>& csvColumns() {
  static const std::vector<std::string> c = {
      "epoch",     "images",    "seconds",     "train_s_per_image", "loss",      "loss_q",
      "loss_cos",  "loss_sin",  "loss_w",      "val_loss",          "val_iou25", "val_iou30",
      "val_iou50", "val_iou75", "val_iou_avg", "val_images",        "best"};
  return c;
}

std::string csvRow(const PlanarEpochRecord& r) {
  std::ostringstream s;
  s << std::setprecision(9) << r.epoch << ',' << r.images << ',' << r.seconds << ','
    << r.train_s_per_image << ',' << r.loss << ',' << r.loss_q << ',' << r.loss_cos << ','
    << r.loss_sin << ',' << r.loss_w << ',' << r.val_loss;
  for (std::size_t i = 0; i < 4; ++i)
    s << ',' << (i < r.val.accuracy.size() ? r.val.accuracy[i] : 0.0);
  s << ',' << r.val.mean_iou << ',' << r.val.images << ',' << (r.best ? 1 : 0);
  return s.str();
}

/// Rows of training.csv with epoch ≤ last (a row cut by a kill is dropped).
std::vector<PlanarEpochRecord> readCsv(const std::string& path, int last) {
  std::vector<PlanarEpochRecord> rows;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      try {
        v.push_back(std::stod(cell));
      } catch (const std::exception&) {
        v.clear();
        break;
      }
    }
    if (v.size() != csvColumns().size()) continue;
    PlanarEpochRecord r;
    r.epoch = static_cast<int>(v[0]);
    if (r.epoch > last) continue;
    r.images = static_cast<int>(v[1]);
    r.seconds = v[2];
    r.train_s_per_image = v[3];
    r.loss = v[4], r.loss_q = v[5], r.loss_cos = v[6], r.loss_sin = v[7], r.loss_w = v[8];
    r.val_loss = v[9];
    r.val.thresholds = {0.25, 0.30, 0.50, 0.75};
    r.val.accuracy = {v[10], v[11], v[12], v[13]};
    r.val.mean_iou = v[14];
    r.val.images = static_cast<int>(v[15]);
    r.best = v[16] != 0.0;
    rows.push_back(r);
  }
  return rows;
}

void writeCsv(const std::string& path, const std::vector<PlanarEpochRecord>& rows) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    for (std::size_t i = 0; i < csvColumns().size(); ++i) out << (i ? "," : "") << csvColumns()[i];
    out << '\n';
    for (const auto& r : rows) out << csvRow(r) << '\n';
    if (!out) throw PlanarNetworkError("cannot write " + path);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw PlanarNetworkError("cannot rename to " + path);
}

void writePlots(const std::string& dir, const std::vector<PlanarEpochRecord>& rows) {
  if (rows.empty()) return;
  auto series = [&](const std::string& label, auto get) {
    report::Series s;
    s.label = label;
    for (const auto& r : rows) {
      s.x.push_back(r.epoch);
      s.y.push_back(get(r));
    }
    return s;
  };
  report::PlotOptions loss;
  loss.title = "planar network losses";
  loss.x_label = "epoch";
  loss.y_label = "loss";
  loss.log_y = true;
  report::saveLinePlot(dir + "/loss.png",
                       {series("train", [](const auto& r) { return r.loss; }),
                        series("Q", [](const auto& r) { return r.loss_q; }),
                        series("cos", [](const auto& r) { return r.loss_cos; }),
                        series("sin", [](const auto& r) { return r.loss_sin; }),
                        series("W", [](const auto& r) { return r.loss_w; }),
                        series("val", [](const auto& r) { return r.val_loss; })},
                       loss);
  report::PlotOptions val;
  val.title = "validation, top-1 rectangle";
  val.x_label = "epoch";
  val.y_label = "fraction";
  val.y_min = 0.0;
  val.y_max = 1.0;
  std::vector<report::Series> v;
  const char* names[] = {"IoU@25", "IoU@30", "IoU@50", "IoU@75"};
  for (int i = 0; i < 4; ++i)
    v.push_back(series(names[i], [i](const auto& r) { return r.val.accuracy[i]; }));
  v.push_back(series("IoU-Avg", [](const auto& r) { return r.val.mean_iou; }));
  report::saveLinePlot(dir + "/validation.png", v, val);
}

struct RunCounters {
  int epoch = 0, best_epoch = 0, bad_epochs = 0;
  double best_iou = -1.0, seconds = 0.0;
};

void saveCheckpoint(const std::string& path, detail::PlanarNet& net, torch::optim::Adam& opt,
                    const RunCounters& c) {
  const std::string tmp = path + ".tmp";
  try {
    torch::serialize::OutputArchive root, n, o;
    net.save(n);
    opt.save(o);
    root.write("net", n);
    root.write("optim", o);
    root.write("counters", torch::tensor({static_cast<std::int64_t>(c.epoch),
                                          static_cast<std::int64_t>(c.best_epoch),
                                          static_cast<std::int64_t>(c.bad_epochs)}));
    root.write("values", torch::tensor({c.best_iou, c.seconds}, torch::kDouble));
    root.save_to(tmp);
  } catch (const c10::Error& e) {
    throw PlanarNetworkError("cannot write " + path + ": " + e.what_without_backtrace());
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw PlanarNetworkError("cannot rename to " + path);
}

RunCounters loadCheckpoint(const std::string& path, detail::PlanarNet& net,
                           torch::optim::Adam& opt) {
  RunCounters c;
  try {
    torch::serialize::InputArchive root, n, o;
    root.load_from(path);
    root.read("net", n);
    root.read("optim", o);
    net.load(n);
    opt.load(o);
    torch::Tensor counters, values;
    root.read("counters", counters);
    root.read("values", values);
    c.epoch = static_cast<int>(counters[0].item<std::int64_t>());
    c.best_epoch = static_cast<int>(counters[1].item<std::int64_t>());
    c.bad_epochs = static_cast<int>(counters[2].item<std::int64_t>());
    c.best_iou = values[0].item<double>();
    c.seconds = values[1].item<double>();
  } catch (const c10::Error& e) {
    throw PlanarNetworkError("cannot read checkpoint " + path + ": " + e.what_without_backtrace());
  }
  return c;
}

/// The config as it decides the weights (what a resume must not change): the budget keys
/// (epochs, patience, max_minutes) and the prediction section may change.
std::string identity(PlanarModelConfig c) {
  c.training.epochs = 1;
  c.training.patience = 1;
  c.training.max_minutes = 0.0;
  c.prediction = {};
  return c.toYaml();
}

}  // namespace

PlanarTrainSummary trainPlanar(const PlanarModelConfig& config, const std::string& data_dir,
                               const std::string& out_dir, const PlanarTrainOptions& options) {
  config.validate();
  std::ostream& log = options.log ? *options.log : std::cerr;
  const auto t_start = std::chrono::steady_clock::now();
  const PlanarTrainingConfig& tc = config.training;
  detail::applyThreads(tc.threads);

  const fs::path out(out_dir);
  const std::string ckpt = (out / "checkpoint" / "checkpoint.pt").string();
  const std::string csv = (out / "training.csv").string();
  const std::string config_file = (out / "config.yaml").string();
  const bool have_ckpt = fs::exists(ckpt);
  if (!options.resume && (have_ckpt || fs::exists(csv)))
    throw PlanarNetworkError("planar training: " + out_dir +
                             " holds a run already (--resume continues it)");
  if (options.resume && have_ckpt && fs::exists(config_file)) {
    const PlanarModelConfig stored = PlanarModelConfig::fromYaml(config_file);
    if (identity(stored) != identity(config))
      throw PlanarNetworkError("planar training: the config differs from the one of the run in " +
                               out_dir +
                               " (only epochs, patience, max_minutes and prediction may change)");
  }
  fs::create_directories(out / "checkpoint");
  {
    const std::string tmp = config_file + ".tmp";
    std::ofstream(tmp) << config.toYaml();
    fs::rename(tmp, config_file);
  }

  const PlanarDatasetReader reader(data_dir);
  const auto t_load = std::chrono::steady_clock::now();
  const std::vector<Sample> train = loadSplit(reader, "train", config.network, 0);
  const std::vector<Sample> val = loadSplit(reader, tc.val_split, config.network, tc.val_images);
  if (train.empty())
    throw PlanarNetworkError("planar training: no training image with a success in " + data_dir);
  if (val.empty())
    throw PlanarNetworkError("planar training: no validation image (split '" + tc.val_split + "')");
  const double load_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_load).count();

  torch::manual_seed(tc.seed);
  auto net = detail::buildNetwork(config.network);
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(tc.lr));
  PlanarTrainSummary summary;
  for (const auto& p : net->parameters()) summary.parameters += p.numel();
  summary.train_images = static_cast<int>(train.size());
  summary.val_images = static_cast<int>(val.size());

  RunCounters counters;
  if (options.resume && have_ckpt) {
    counters = loadCheckpoint(ckpt, *net, opt);
    summary.epochs = readCsv(csv, counters.epoch);
    log << "resuming after epoch " << counters.epoch << " (best IoU-Avg " << counters.best_iou
        << " at epoch " << counters.best_epoch << ")\n";
  } else if (options.resume) {
    log << "no checkpoint in " << out_dir << ": starting from epoch 1\n";
  }
  writeCsv(csv, summary.epochs);

  const int side = train.front().input.cols;
  const int bins = config.network.bins;
  const bool mse = tc.effectiveLoss(config.network.architecture) == "mse";
  log << "train_planar: " << architectureName(config.network.architecture) << ", "
      << summary.parameters << " parameters, " << bins << " bins, input " << side << " x " << side
      << ", " << qualityMapName(config.maps.map) << " maps (sigma " << config.maps.effectiveSigma()
      << "), " << tc.effectiveLoss(config.network.architecture)
      << (tc.positional_loss ? " + positional" : "") << "; " << train.size() << " train / "
      << val.size() << " val images (" << tc.val_split << "), loaded in " << std::fixed
      << std::setprecision(1) << load_s << " s" << std::defaultfloat << "\n";
  if (!options.command_line.empty()) log << "command: " << options.command_line << "\n";

  int run_epochs = 0;
  summary.stop_reason = "epochs";
  if (counters.bad_epochs >= tc.patience) summary.stop_reason = "early stop";
  for (int epoch = counters.epoch + 1; epoch <= tc.epochs && counters.bad_epochs < tc.patience;
       ++epoch) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t cpu0 = std::clock();  // the process's CPU time: the machine is shared
    // Order and augmentation from (seed, epoch) only: a resumed run repeats them exactly.
    std::mt19937_64 rng(tc.seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(epoch));
    std::vector<int> order(train.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::shuffle(order.begin(), order.end(), rng);
    if (tc.images_per_epoch > 0 && tc.images_per_epoch < static_cast<int>(order.size()))
      order.resize(tc.images_per_epoch);

    net->train();
    PlanarEpochRecord rec;
    rec.epoch = epoch;
    rec.images = static_cast<int>(order.size());
    double sums[5] = {0, 0, 0, 0, 0};
    std::optional<report::ProgressBar> bar;
    if (options.progress)
      bar.emplace("epoch " + std::to_string(epoch) + "/" + std::to_string(tc.epochs), order.size(),
                  "img", false, &log, 30.0);
    for (std::size_t start = 0; start < order.size(); start += tc.batch_size) {
      const std::vector<int> idx(order.begin() + start,
                                 order.begin() + std::min(order.size(), start + tc.batch_size));
      Batch batch = makeBatch(train, idx, config.maps, tc.augment, &rng);
      opt.zero_grad();
      const Losses l =
          computeLoss(net->forward(batch.input), batch.target, bins, mse, tc.positional_loss);
      l.total.backward();
      opt.step();
      const double n = static_cast<double>(idx.size());
      sums[0] += l.total.item<double>() * n;
      sums[1] += l.q.item<double>() * n;
      sums[2] += l.cos.item<double>() * n;
      sums[3] += l.sin.item<double>() * n;
      sums[4] += l.w.item<double>() * n;
      if (options.progress) {
        std::ostringstream suffix;
        suffix << "loss " << std::setprecision(4) << sums[0] / (start + n);
        bar->setSuffix(suffix.str());
        bar->add(idx.size());
      }
    }
    if (bar) bar->finish();
    const double train_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double n = static_cast<double>(order.size());
    rec.loss = sums[0] / n, rec.loss_q = sums[1] / n, rec.loss_cos = sums[2] / n;
    rec.loss_sin = sums[3] / n, rec.loss_w = sums[4] / n;
    rec.train_s_per_image = train_s / n;

    // Validation: loss and the top-1 rectangle metric, no augmentation, eval-mode batch norm.
    net->eval();
    std::vector<double> ious;
    double val_loss = 0.0;
    {
      torch::NoGradGuard no_grad;
      for (std::size_t start = 0; start < val.size(); start += tc.batch_size) {
        std::vector<int> idx;
        for (std::size_t i = start; i < std::min(val.size(), start + tc.batch_size); ++i)
          idx.push_back(static_cast<int>(i));
        Batch batch = makeBatch(val, idx, config.maps, false, nullptr);
        const torch::Tensor pred = net->forward(batch.input);
        val_loss +=
            computeLoss(pred, batch.target, bins, mse, tc.positional_loss).total.item<double>() *
            idx.size();
        for (std::size_t i = 0; i < idx.size(); ++i) {
          const Sample& s = val[idx[i]];
          const auto grasps = detail::outputToGrasps(pred[i], config, s.rows, s.cols);
          ious.push_back(grasps.empty() ? 0.0 : bestIou(grasps.front(), s.labels));
        }
      }
    }
    rec.val_loss = val_loss / val.size();
    rec.val = summariseAccuracy(ious);
    rec.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    counters.epoch = epoch;
    counters.seconds += rec.seconds;
    if (rec.val.mean_iou > counters.best_iou) {
      counters.best_iou = rec.val.mean_iou;
      counters.best_epoch = epoch;
      counters.bad_epochs = 0;
      rec.best = true;
      detail::saveModule(*net, (out / "weights.pt").string());
    } else {
      ++counters.bad_epochs;
    }
    summary.epochs.push_back(rec);
    // Weights first, then the CSV, then the checkpoint: a kill between them repeats this epoch.
    writeCsv(csv, summary.epochs);
    saveCheckpoint(ckpt, *net, opt, counters);
    if (options.plots) writePlots((out / "plots").string(), summary.epochs);
    ++run_epochs;

    log << "epoch " << epoch << "/" << tc.epochs << "  loss " << std::setprecision(4) << rec.loss
        << " (Q " << rec.loss_q << ", cos " << rec.loss_cos << ", sin " << rec.loss_sin << ", W "
        << rec.loss_w << ")  val loss " << rec.val_loss << "  val IoU@25 " << std::fixed
        << std::setprecision(1) << 100.0 * rec.val.accuracy[0] << " %, IoU-Avg "
        << 100.0 * rec.val.mean_iou << " %" << (rec.best ? " (best)" : "") << "  "
        << std::setprecision(3) << rec.train_s_per_image << " s/img, " << std::setprecision(1)
        << rec.seconds << " s (CPU " << static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC
        << " s)" << std::defaultfloat << "\n";

    if (counters.bad_epochs >= tc.patience) {
      summary.stop_reason = "early stop";
      break;
    }
    if (tc.max_minutes > 0.0 && counters.seconds > tc.max_minutes * 60.0) {
      summary.stop_reason = "time budget";
      break;
    }
    if (options.stop_after_epochs >= 0 && run_epochs >= options.stop_after_epochs &&
        epoch < tc.epochs) {
      summary.stopped = true;
      summary.stop_reason = "interrupted";
      break;
    }
  }
  summary.best_epoch = counters.best_epoch;
  summary.best_iou_avg = std::max(0.0, counters.best_iou);
  summary.seconds = counters.seconds;
  if (!summary.stopped)
    log << "train_planar: done (" << summary.stop_reason << ") after " << counters.epoch
        << " epochs, " << report::formatDuration(counters.seconds) << "; best val IoU-Avg "
        << std::fixed << std::setprecision(1) << 100.0 * summary.best_iou_avg << " % at epoch "
        << summary.best_epoch << std::defaultfloat << "; model: " << out_dir << " ("
        << report::formatDuration(
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count())
        << " this run)\n";
  return summary;
}

}  // namespace graspldm_ros::planar

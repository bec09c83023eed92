#include "graspldm_ros/planar/planar_evaluation.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <yaml-cpp/yaml.h>
#include <opencv2/imgproc.hpp>

#include "graspldm_ros/core/gripper_model.h"
#include "graspldm_ros/core/mesh.h"
#include "graspldm_ros/core/worker_pool.h"
#include "graspldm_ros/planar/planar_dataset.h"
#include "graspldm_ros/planar/planar_dataset_generator.h"
#include "graspldm_ros/planar/planar_predictor.h"
#include "graspldm_ros/report/csv.h"
#include "graspldm_ros/report/progress.h"

namespace graspldm_ros::planar {

namespace fs = std::filesystem;

void PlanarEvaluationConfig::validate() const {
  if (data_dir.empty()) throw std::invalid_argument("planar evaluation: data_dir is empty");
  if (scenes.empty() && split.empty())
    throw std::invalid_argument("planar evaluation: no split and no scene list");
  if (jobs < 1) throw std::invalid_argument("planar evaluation: jobs must be at least 1");
  if (png_images < 0) throw std::invalid_argument("planar evaluation: png_images must be >= 0");
  if (!(opening_margin >= 0.0 && opening_margin < 1.0))
    throw std::invalid_argument("planar evaluation: opening_margin must be in [0, 1) m");
  if (run_trials && (urdf_dir.empty() || package_dir.empty()))
    throw std::invalid_argument("planar evaluation: trials need urdf_dir and package_dir");
  metric.validate();
}

std::pair<sim::TrialProtocol, PlanarTrialOptions> datasetTrialSetup(
    const PlanarDatasetReader& reader, const std::string& package_dir) {
  // The config without its object sources (mesh roots of the machine that generated it), read
  // by the generator's own parser from a temporary file.
  YAML::Node node;
  try {
    node = YAML::Load(reader.manifest().config_yaml);
  } catch (const YAML::Exception& e) {
    throw PlanarGenerationError("the config in " + reader.root() + "/manifest.json: " + e.what());
  }
  if (node.IsMap()) node.remove("objects");
  YAML::Emitter text;
  text << node;
  static std::atomic<int> counter{0};  // one file per call, also from several threads
  const fs::path file =
      fs::temp_directory_path() / ("evaluate_planar_" + std::to_string(::getpid()) + "_" +
                                   std::to_string(counter.fetch_add(1)) + ".yaml");
  {
    std::ofstream out(file);
    out << (node.IsMap() ? text.c_str() : "{}") << "\n";
    if (!out) throw PlanarGenerationError("cannot write " + file.string());
  }
  PlanarDatasetConfig dataset;
  try {
    dataset = PlanarDatasetConfig::fromYamlFile(file.string(), package_dir);
  } catch (...) {
    std::error_code ec;
    fs::remove(file, ec);
    throw;
  }
  std::error_code ec;
  fs::remove(file, ec);
  sim::TrialProtocol protocol = dataset.labels.protocol_file.empty()
                                    ? PlanarTrialRunner::loadProtocol(package_dir)
                                    : sim::TrialProtocol::fromYaml(dataset.labels.protocol_file);
  return {protocol, dataset.labels.trial};
}

std::vector<std::pair<std::string, int>> selectScenes(const PlanarDatasetReader& reader,
                                                      const PlanarEvaluationConfig& config) {
  std::vector<std::pair<std::string, int>> out;
  auto addObject = [&](const PlanarManifestEntry& entry) {
    for (int k = 0; k < entry.num_scenes; ++k) out.emplace_back(entry.name, k);
  };
  if (config.scenes.empty()) {
    // "all": a predictor that learns nothing may be scored on every object.
    for (const auto& entry : config.split == "all" ? reader.objects() : reader.split(config.split))
      addObject(entry);
  } else {
    for (const std::string& item : config.scenes) {
      const auto colon = item.rfind(':');
      if (colon == std::string::npos) {
        addObject(reader.objects().at(reader.indexOf(item)));
        continue;
      }
      const std::string object = item.substr(0, colon), number = item.substr(colon + 1);
      const auto& entry = reader.objects().at(reader.indexOf(object));
      std::size_t used = 0;
      int k = -1;
      try {
        k = std::stoi(number, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != number.size() || number.empty() || k < 0 || k >= entry.num_scenes)
        throw PlanarDatasetError("scene '" + item + "': " + object + " has scenes 0.." +
                                 std::to_string(entry.num_scenes - 1) + " in " + reader.root());
      out.emplace_back(object, k);
    }
  }
  if (config.limit >= 0 && static_cast<int>(out.size()) > config.limit) out.resize(config.limit);
  return out;
}

PlanarEvaluationSummary summarise(const std::string& predictor,
                                  const std::vector<PlanarImageResult>& results,
                                  const RectangleMetricConfig& metric) {
  PlanarEvaluationSummary s;
  s.predictor = predictor;
  s.images = static_cast<int>(results.size());
  std::vector<double> ious;
  ious.reserve(results.size());
  for (const auto& r : results) {
    ious.push_back(r.best_iou);
    if (!r.trial_run) continue;
    ++s.trials;
    if (r.trial_success) ++s.trial_successes;
    ++s.outcomes[r.trial_outcome];
  }
  s.accuracy = summariseAccuracy(ious, metric.thresholds);
  return s;
}

std::map<std::string, PlanarEvaluationSummary> summariseByObject(
    const std::string& predictor, const std::vector<PlanarImageResult>& results,
    const RectangleMetricConfig& metric) {
  std::map<std::string, std::vector<PlanarImageResult>> by_object;
  for (const auto& r : results) by_object[r.object].push_back(r);
  std::map<std::string, PlanarEvaluationSummary> out;
  for (const auto& [object, rs] : by_object) out[object] = summarise(predictor, rs, metric);
  return out;
}

namespace {

std::string percent(double fraction) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << 100.0 * fraction;
  return s.str();
}

std::string thresholdName(double t) {
  std::ostringstream s;
  s << static_cast<int>(std::lround(100.0 * t));
  return s.str();
}

}  // namespace

std::string summaryTable(const PlanarEvaluationSummary& summary) {
  std::ostringstream head, rule, row;
  head << "| predictor | images |";
  rule << "|---|---:|";
  row << "| " << summary.predictor << " | " << summary.images << " |";
  for (std::size_t i = 0; i < summary.accuracy.thresholds.size(); ++i) {
    head << " IoU@" << thresholdName(summary.accuracy.thresholds[i]) << " |";
    rule << "---:|";
    row << " " << percent(summary.accuracy.accuracy[i]) << " |";
  }
  head << " IoU-Avg | SGT | SGT failures |";
  rule << "---:|---:|---|";
  row << " " << percent(summary.accuracy.mean_iou) << " | ";
  if (summary.trials > 0)
    row << percent(summary.sgt_rate()) << " (" << summary.trial_successes << "/" << summary.trials
        << ")";
  else
    row << "-";
  row << " | ";
  bool first = true;
  for (const auto& [outcome, count] : summary.outcomes) {
    if (outcome == "success") continue;
    row << (first ? "" : ", ") << outcome << " " << count;
    first = false;
  }
  if (first) row << "-";
  row << " |";
  return head.str() + "\n" + rule.str() + "\n" + row.str() + "\n";
}

cv::Mat drawPredictions(const cv::Mat& depth, const std::vector<PlanarGrasp>& successes,
                        const std::vector<PlanarGrasp>& failures,
                        const std::vector<PlanarGrasp>& predictions, int scale, int max_failures) {
  if (depth.empty() || depth.type() != CV_32F)
    throw std::invalid_argument("drawPredictions: expected a CV_32F depth image");
  scale = std::max(scale, 1);
  // Grey levels over the valid depth range, near = bright; no reading = black.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      const float d = depth.at<float>(v, u);
      if (std::isfinite(d) && d > 0.0f) lo = std::min<double>(lo, d), hi = std::max<double>(hi, d);
    }
  cv::Mat grey(depth.size(), CV_8U, cv::Scalar(0));
  if (hi >= lo) {
    const double span = std::max(hi - lo, 1e-6);
    for (int v = 0; v < depth.rows; ++v)
      for (int u = 0; u < depth.cols; ++u) {
        const float d = depth.at<float>(v, u);
        if (std::isfinite(d) && d > 0.0f)
          grey.at<unsigned char>(v, u) =
              static_cast<unsigned char>(std::lround(40.0 + 200.0 * (hi - d) / span));
      }
  }
  cv::Mat image;
  cv::resize(grey, image, cv::Size(), scale, scale, cv::INTER_NEAREST);
  cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
  // Pixel centres sit at integers: pixel (u, v) covers [u − 0.5, u + 0.5) before scaling.
  auto toImage = [&](const Eigen::Vector2d& p) {
    return cv::Point2d((p.x() + 0.5) * scale - 0.5, (p.y() + 0.5) * scale - 0.5);
  };
  constexpr int kShift = 4;  // sub-pixel drawing
  auto fixed = [&](const cv::Point2d& p) {
    return cv::Point(static_cast<int>(std::lround(p.x * (1 << kShift))),
                     static_cast<int>(std::lround(p.y * (1 << kShift))));
  };
  auto drawRect = [&](const PlanarGrasp& g, const cv::Scalar& colour, int thickness,
                      int jaw_thickness) {
    const auto c = corners(g);
    // corners: c0→c1 and c2→c3 run along the closing axis; c1→c2 and c3→c0 are the jaws.
    for (int i = 0; i < 4; ++i) {
      const bool jaw_side = i % 2 == 1;
      cv::line(image, fixed(toImage(c[i])), fixed(toImage(c[(i + 1) % 4])), colour,
               jaw_side ? jaw_thickness : thickness, cv::LINE_AA, kShift);
    }
  };
  int drawn = 0;
  for (const auto& g : failures) {
    if (drawn++ >= max_failures) break;
    drawRect(g, cv::Scalar(60, 60, 200), 1, 1);
  }
  for (const auto& g : successes) drawRect(g, cv::Scalar(60, 200, 60), 1, 1);
  if (!predictions.empty()) {
    drawRect(predictions.front(), cv::Scalar(255, 160, 0), 2, 4);
    cv::circle(image, fixed(toImage({predictions.front().x, predictions.front().y})), 3 << kShift,
               cv::Scalar(255, 160, 0), cv::FILLED, cv::LINE_AA, kShift);
  }
  return image;
}

namespace {

/// One worker's simulator: a trial runner and the meshes it has loaded.
struct TrialWorker {
  std::unique_ptr<PlanarTrialRunner> runner;
  std::map<std::string, core::Mesh> meshes;
};

std::vector<std::string> metricHeader(const RectangleMetricConfig& metric) {
  std::vector<std::string> h;
  for (double t : metric.thresholds) h.push_back("iou_" + thresholdName(t));
  h.push_back("iou_avg");
  return h;
}

void writeReport(const PlanarEvaluationConfig& config, const PlanarEvaluationSummary& summary,
                 const std::vector<PlanarImageResult>& results) {
  const fs::path out(config.out_dir);
  std::vector<std::string> header = {"object", "scene", "noisy", "successes", "predicted", "x", "y",
                                     "angle",  "width", "jaw",   "score",     "best_iou"};
  for (double t : config.metric.thresholds) header.push_back("correct_" + thresholdName(t));
  header.insert(header.end(), {"sgt_outcome", "sgt_reason", "sgt_opening_mm"});
  report::CsvWriter images((out / "images.csv").string(), header);
  for (const auto& r : results) {
    std::vector<std::string> row = {r.object, r.scene, r.noisy ? "1" : "0",
                                    std::to_string(r.successes), r.predicted ? "1" : "0"};
    for (double v : {r.top.x, r.top.y, r.top.angle, r.top.width, r.top.jaw, r.top.score})
      row.push_back(r.predicted ? report::formatNumber(v) : "nan");
    row.push_back(report::formatNumber(r.best_iou));
    for (bool c : r.correct) row.push_back(c ? "1" : "0");
    row.push_back(r.trial_run ? r.trial_outcome : "");
    row.push_back(r.trial_reason);
    row.push_back(r.trial_opening > 0.0 ? report::formatNumber(r.trial_opening * 1000.0) : "nan");
    images.row(row);
  }

  static const std::vector<std::string> kOutcomes = {"collision", "closed_on_air", "slipped",
                                                     "invalid", "no_prediction"};
  std::vector<std::string> sh = {"predictor", "images", "skipped"};
  for (const auto& h : metricHeader(config.metric)) sh.push_back(h);
  sh.insert(sh.end(), {"sgt", "trials", "trial_successes"});
  for (const auto& o : kOutcomes) sh.push_back(o);
  report::CsvWriter summary_csv((out / "summary.csv").string(), sh);
  auto metricFields = [](const PlanarEvaluationSummary& s) {
    std::vector<std::string> f;
    for (double a : s.accuracy.accuracy) f.push_back(report::formatNumber(a));
    f.push_back(report::formatNumber(s.accuracy.mean_iou));
    f.push_back(s.trials > 0 ? report::formatNumber(s.sgt_rate()) : "nan");
    f.push_back(std::to_string(s.trials));
    f.push_back(std::to_string(s.trial_successes));
    return f;
  };
  std::vector<std::string> row = {summary.predictor, std::to_string(summary.images),
                                  std::to_string(summary.skipped)};
  for (const auto& f : metricFields(summary)) row.push_back(f);
  for (const auto& o : kOutcomes) {
    const auto it = summary.outcomes.find(o);
    row.push_back(std::to_string(it == summary.outcomes.end() ? 0 : it->second));
  }
  summary_csv.row(row);

  std::vector<std::string> oh = {"object", "images"};
  for (const auto& h : metricHeader(config.metric)) oh.push_back(h);
  oh.insert(oh.end(), {"sgt", "trials", "trial_successes"});
  report::CsvWriter per_object((out / "per_object.csv").string(), oh);
  for (const auto& [object, s] : summariseByObject(summary.predictor, results, config.metric)) {
    std::vector<std::string> r = {object, std::to_string(s.images)};
    for (const auto& f : metricFields(s)) r.push_back(f);
    per_object.row(r);
  }

  std::ofstream md(out / "summary.md");
  md << "# evaluate_planar: " << summary.predictor << "\n\n"
     << "Dataset " << config.data_dir << ", "
     << (config.scenes.empty() ? "split " + config.split : "listed scenes") << ", "
     << summary.images << " images (" << summary.skipped
     << " without an annotated success skipped); top-1 prediction, jaw at test time = "
     << config.metric.jaw_fraction << " × opening.\n\n"
     << summaryTable(summary);
  if (!md) throw std::runtime_error("cannot write " + (out / "summary.md").string());
}

}  // namespace

PlanarEvaluationSummary evaluatePlanar(const PlanarPredictor& predictor,
                                       const PlanarEvaluationConfig& config,
                                       std::vector<PlanarImageResult>* results_out) {
  config.validate();
  const PlanarDatasetReader reader(config.data_dir);
  const auto scenes = selectScenes(reader, config);
  std::optional<core::GripperModel> gripper;
  sim::TrialProtocol protocol;
  PlanarTrialOptions trial_options;
  if (config.run_trials) {
    gripper = core::GripperModel::load(reader.manifest().gripper, config.urdf_dir);
    std::tie(protocol, trial_options) = datasetTrialSetup(reader, config.package_dir);
    if (config.trial) trial_options = *config.trial;
    // Capped once here: the runners cap it too, the top-down conversion below reads it.
    trial_options.height = forGripper(trial_options.height, *gripper);
    // The dataset's own copy of the decompositions its labels were made with, when it has one.
    const fs::path cache = fs::path(reader.root()) / "cache" / "shapes";
    if (protocol.shapes.dataset_cache_dir.empty() && fs::is_directory(cache))
      protocol.shapes.dataset_cache_dir = cache.string();
  }
  if (!config.out_dir.empty()) fs::create_directories(fs::path(config.out_dir) / "predictions");

  std::vector<PlanarImageResult> results(scenes.size());
  std::vector<char> labelled(scenes.size(), 0);
  std::vector<TrialWorker> workers(static_cast<std::size_t>(config.jobs));
  std::optional<report::ProgressBar> progress;
  if (!config.quiet) progress.emplace("evaluate_planar " + predictor.name(), scenes.size(), "img");
  core::parallelFor(scenes.size(), config.jobs, [&](std::size_t i, std::size_t w) {
    const PlanarScene scene = reader.loadScene(scenes[i].first, scenes[i].second);
    if (scene.successes.empty()) {
      if (progress) progress->add();
      return;
    }
    labelled[i] = 1;
    PlanarImageResult& r = results[i];
    r.object = scene.object;
    r.scene = scene.object + ":" + std::to_string(scene.index);
    r.noisy = scene.noisy;
    r.successes = static_cast<int>(scene.successes.size());
    const std::vector<PlanarGrasp> predictions = predictor.predict(scene);
    r.predicted = !predictions.empty();
    r.correct.assign(config.metric.thresholds.size(), false);
    if (r.predicted) {
      // The top-1 is the highest score (the first on ties), whatever order the predictor used.
      r.top = *std::max_element(
          predictions.begin(), predictions.end(),
          [](const PlanarGrasp& a, const PlanarGrasp& b) { return a.score < b.score; });
      r.best_iou = bestIou(r.top, scene.successes, config.metric);
      for (std::size_t t = 0; t < config.metric.thresholds.size(); ++t)
        r.correct[t] = r.best_iou > config.metric.thresholds[t];
    }
    if (config.run_trials) {
      r.trial_run = true;
      if (!r.predicted) {
        r.trial_outcome = "no_prediction";
      } else {
        TrialWorker& worker = workers[w];
        if (!worker.runner)
          worker.runner = std::make_unique<PlanarTrialRunner>(*gripper, protocol, trial_options);
        auto mesh = worker.meshes.find(scene.mesh_path);
        if (mesh == worker.meshes.end())
          mesh = worker.meshes.emplace(scene.mesh_path, core::Mesh::load(scene.mesh_path)).first;
        worker.runner->setScene(mesh->second, scene.world_from_object, scene.density,
                                scene.friction, scene.view.table_z);
        TopDownGrasp grasp =
            toTopDown(r.top, scene.depth, scene.view, gripper->tcpDepth(), trial_options.height);
        if (grasp.valid && config.opening_margin > 0.0 &&
            grasp.grasp.width <= gripper->maxOpening())
          grasp.grasp.width =
              std::min(grasp.grasp.width + config.opening_margin, gripper->maxOpening());
        const PlanarTrialResult trial = worker.runner->run(grasp);
        r.trial_success = trial.success();
        r.trial_outcome = toString(trial.outcome);
        r.trial_reason = trial.reason;
        if (grasp.valid) r.trial_opening = grasp.grasp.width;
      }
    }
    if (!config.out_dir.empty() && static_cast<int>(i) < config.png_images) {
      std::vector<PlanarGrasp> failures;
      for (const auto& f : scene.failures) failures.push_back(f.grasp);
      std::vector<PlanarGrasp> shown;
      if (r.predicted) shown.push_back(withTestJaw(r.top, config.metric));
      const fs::path png = fs::path(config.out_dir) / "predictions" /
                           (scene.object + "_" + std::to_string(scene.index) + ".png");
      if (!cv::imwrite(png.string(),
                       drawPredictions(scene.depth, scene.successes, failures, shown)))
        throw std::runtime_error("cannot write " + png.string());
    }
    if (progress) progress->add();
  });
  if (progress) progress->finish();

  std::vector<PlanarImageResult> kept;
  for (std::size_t i = 0; i < results.size(); ++i)
    if (labelled[i]) kept.push_back(std::move(results[i]));
  results = std::move(kept);
  PlanarEvaluationSummary summary = summarise(predictor.name(), results, config.metric);
  summary.skipped = static_cast<int>(scenes.size() - results.size());
  if (!config.out_dir.empty()) writeReport(config, summary, results);
  if (results_out) *results_out = std::move(results);
  return summary;
}

}  // namespace graspldm_ros::planar

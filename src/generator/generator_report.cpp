// writeReport(): CSV tables, PNG plots, metrics.json and summary.md of a generator evaluation.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "graspldm_ros/generator/generator_evaluation.h"
#include "graspldm_ros/report/csv.h"
#include "graspldm_ros/report/plot.h"

namespace graspldm_ros::generator {

namespace fs = std::filesystem;
using report::formatNumber;

namespace {

// JSON has no NaN: undefined metrics (empty bins, no positives) become null.
nlohmann::ordered_json number(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

std::string pct(double v) {
  if (!std::isfinite(v)) return "–";
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << 100.0 * v << " %";
  return s.str();
}

std::string fixed(double v, int digits = 3) {
  if (!std::isfinite(v)) return "–";
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

void writeCsvs(const fs::path& dir, const std::vector<EvaluatedGrasp>& records,
               const std::vector<SamplerMetrics>& metrics,
               const std::vector<std::string>& quality_names) {
  std::vector<std::string> header{
      "sampler", "object", "view", "rank", "confidence", "valid", "collision_free",
      "success", "width",  "x",    "y",    "z",          "qx",    "qy",
      "qz",      "qw"};
  for (const auto& q : quality_names) header.push_back("pred_" + q);
  for (const auto& q : quality_names) header.push_back("true_" + q);
  report::CsvWriter grasps((dir / "grasps.csv").string(), header);
  for (const auto& r : records) {
    const Eigen::Quaterniond q(r.grasp.pose.linear());
    const Eigen::Vector3d t = r.grasp.pose.translation();
    std::vector<std::string> row{r.sampler,
                                 r.object,
                                 std::to_string(r.view),
                                 std::to_string(r.rank),
                                 formatNumber(r.grasp.confidence),
                                 r.valid ? "1" : "0",
                                 r.collision_free ? "1" : "0",
                                 r.success ? "1" : "0",
                                 formatNumber(r.grasp.width),
                                 formatNumber(t.x()),
                                 formatNumber(t.y()),
                                 formatNumber(t.z()),
                                 formatNumber(q.x()),
                                 formatNumber(q.y()),
                                 formatNumber(q.z()),
                                 formatNumber(q.w())};
    for (const auto& name : quality_names) {
      const auto it = r.grasp.qualities.find(name);
      row.push_back(formatNumber(it == r.grasp.qualities.end() ? NAN : it->second));
    }
    for (const auto& name : quality_names) {
      const auto it = r.truth.find(name);
      row.push_back(formatNumber(it == r.truth.end() ? NAN : it->second));
    }
    grasps.row(row);
  }

  report::CsvWriter per_object((dir / "per_object.csv").string(),
                               {"sampler", "object", "accuracy_at_0.5", "coverage"});
  report::CsvWriter sweep(
      (dir / "threshold_sweep.csv").string(),
      {"sampler", "threshold", "mean_accuracy", "accuracy", "precision", "recall"});
  report::CsvWriter reliability(
      (dir / "reliability.csv").string(),
      {"sampler", "lower", "upper", "count", "mean_confidence", "success_rate"});
  report::CsvWriter errors((dir / "quality_errors.csv").string(),
                           {"sampler", "quality", "count", "mae", "pearson"});
  for (const auto& m : metrics) {
    for (const auto& [name, acc] : m.object_accuracy) {
      const auto c = m.object_coverage.find(name);
      per_object.row({m.sampler, name, formatNumber(acc),
                      formatNumber(c == m.object_coverage.end() ? NAN : c->second)});
    }
    for (const auto& p : m.sweep) {
      sweep.row({m.sampler, formatNumber(p.threshold), formatNumber(p.mean_accuracy),
                 formatNumber(p.accuracy), formatNumber(p.precision), formatNumber(p.recall)});
    }
    for (const auto& b : m.reliability) {
      reliability.row({m.sampler, formatNumber(b.lower), formatNumber(b.upper),
                       std::to_string(b.count), formatNumber(b.mean_confidence),
                       formatNumber(b.success_rate)});
    }
    for (const auto& [name, e] : m.quality_errors) {
      errors.row(
          {m.sampler, name, std::to_string(e.count), formatNumber(e.mae), formatNumber(e.pearson)});
    }
  }
}

void writePlots(const fs::path& dir, const std::vector<SamplerMetrics>& metrics) {
  if (metrics.empty()) return;
  // Per-object accuracy at 0.5, samplers side by side (objects of the first sampler).
  std::vector<std::string> labels;
  for (const auto& entry : metrics.front().object_accuracy) labels.push_back(entry.first);
  std::vector<std::vector<double>> groups;
  std::vector<std::string> names;
  for (const auto& m : metrics) {
    std::vector<double> values;
    for (const auto& label : labels) {
      const auto it = m.object_accuracy.find(label);
      values.push_back(it == m.object_accuracy.end() ? NAN : it->second);
    }
    groups.push_back(values);
    names.push_back(m.sampler);
  }
  report::PlotOptions bars;
  bars.title = "Classification accuracy per object (threshold 0.5)";
  bars.y_label = "accuracy";
  bars.y_min = 0.0;
  bars.y_max = 1.0;
  bars.width =
      std::max(900, 40 * static_cast<int>(labels.size()) * static_cast<int>(metrics.size()));
  report::saveBarChart((dir / "per_object_accuracy.png").string(), labels, groups, names, bars);

  std::vector<report::Series> accuracy, precision, reliability;
  for (const auto& m : metrics) {
    report::Series a{m.sampler, {}, {}}, p{m.sampler + " precision", {}, {}},
        r{m.sampler + " recall", {}, {}}, rel{m.sampler, {}, {}};
    for (const auto& point : m.sweep) {
      a.x.push_back(point.threshold);
      a.y.push_back(point.mean_accuracy);
      p.x.push_back(point.threshold);
      p.y.push_back(point.precision);
      r.x.push_back(point.threshold);
      r.y.push_back(point.recall);
    }
    for (const auto& b : m.reliability) {
      rel.x.push_back(b.mean_confidence);
      rel.y.push_back(b.success_rate);
    }
    accuracy.push_back(a);
    precision.push_back(p);
    precision.push_back(r);
    reliability.push_back(rel);
  }
  report::PlotOptions lines;
  lines.x_label = "confidence threshold";
  lines.x_min = 0.0;
  lines.x_max = 1.0;
  lines.y_min = 0.0;
  lines.y_max = 1.0;
  lines.title = "Mean per-object accuracy vs threshold";
  lines.y_label = "mean accuracy";
  report::saveLinePlot((dir / "accuracy_vs_threshold.png").string(), accuracy, lines);
  lines.title = "Precision and recall vs threshold";
  lines.y_label = "precision / recall";
  report::saveLinePlot((dir / "precision_recall.png").string(), precision, lines);

  reliability.push_back({"perfect calibration", {0.0, 1.0}, {0.0, 1.0}});
  lines.title = "Reliability diagram (10 confidence bins)";
  lines.x_label = "mean predicted confidence";
  lines.y_label = "observed success rate";
  report::saveLinePlot((dir / "reliability.png").string(), reliability, lines);
}

nlohmann::ordered_json toJson(const SamplerMetrics& m) {
  nlohmann::ordered_json j;
  j["grasps"] = m.grasps;
  j["objects"] = m.objects;
  j["success_rate"] = number(m.success_rate);
  for (const auto& [k, v] : m.top_k) j["top_" + std::to_string(k) + "_success_rate"] = number(v);
  j["accuracy_at_0.5"] = number(m.at_half.accuracy());
  j["precision_at_0.5"] = number(m.at_half.precision());
  j["recall_at_0.5"] = number(m.at_half.recall());
  j["confusion_at_0.5"] = {
      {"tp", m.at_half.tp}, {"fp", m.at_half.fp}, {"tn", m.at_half.tn}, {"fn", m.at_half.fn}};
  j["mean_coverage"] = number(m.mean_coverage);
  j["ece"] = number(m.ece);
  nlohmann::ordered_json sweep = nlohmann::ordered_json::array();
  for (const auto& p : m.sweep) {
    sweep.push_back({{"threshold", p.threshold},
                     {"mean_accuracy", number(p.mean_accuracy)},
                     {"accuracy", number(p.accuracy)},
                     {"precision", number(p.precision)},
                     {"recall", number(p.recall)}});
  }
  j["threshold_sweep"] = sweep;
  nlohmann::ordered_json bins = nlohmann::ordered_json::array();
  for (const auto& b : m.reliability) {
    bins.push_back({{"lower", b.lower},
                    {"upper", b.upper},
                    {"count", b.count},
                    {"mean_confidence", number(b.mean_confidence)},
                    {"success_rate", number(b.success_rate)}});
  }
  j["reliability"] = bins;
  nlohmann::ordered_json errors;
  for (const auto& [name, e] : m.quality_errors) {
    errors[name] = {{"count", e.count}, {"mae", number(e.mae)}, {"pearson", number(e.pearson)}};
  }
  j["quality_errors"] = errors;
  nlohmann::ordered_json objects;
  for (const auto& [name, acc] : m.object_accuracy) {
    const auto c = m.object_coverage.find(name);
    objects[name] = {{"accuracy_at_0.5", number(acc)},
                     {"coverage", number(c == m.object_coverage.end() ? NAN : c->second)}};
  }
  j["per_object"] = objects;
  return j;
}

void writeText(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

std::string summaryMarkdown(const std::vector<SamplerMetrics>& metrics,
                            const std::vector<std::string>& quality_names,
                            const std::vector<std::pair<std::string, std::string>>& provenance) {
  std::ostringstream s;
  s << "# Generator evaluation\n\n";
  for (const auto& [key, value] : provenance) s << "- " << key << ": `" << value << "`\n";
  s << "\nGround truth: Bullet grasp trial of every generated grasp (table included). "
       "Prediction: confidence ≥ threshold.\n\n";
  s << "| metric |";
  for (const auto& m : metrics) s << " " << m.sampler << " |";
  s << "\n|---|";
  for (std::size_t i = 0; i < metrics.size(); ++i) s << "---|";
  s << "\n";
  auto row = [&](const std::string& name, auto value) {
    s << "| " << name << " |";
    for (const auto& m : metrics) s << " " << value(m) << " |";
    s << "\n";
  };
  row("grasps / objects", [](const SamplerMetrics& m) {
    return std::to_string(m.grasps) + " / " + std::to_string(m.objects);
  });
  row("success rate", [](const SamplerMetrics& m) { return pct(m.success_rate); });
  for (int k : {1, 5, 10}) {
    row("top-" + std::to_string(k) + " success",
        [k](const SamplerMetrics& m) { return pct(m.top_k.at(k)); });
  }
  row("accuracy @ 0.5", [](const SamplerMetrics& m) { return pct(m.at_half.accuracy()); });
  row("mean per-object accuracy @ 0.5", [](const SamplerMetrics& m) {
    double sum = 0;
    for (const auto& e : m.object_accuracy) sum += e.second;
    return pct(m.object_accuracy.empty() ? NAN : sum / m.object_accuracy.size());
  });
  row("precision @ 0.5", [](const SamplerMetrics& m) { return pct(m.at_half.precision()); });
  row("recall @ 0.5", [](const SamplerMetrics& m) { return pct(m.at_half.recall()); });
  row("ECE (10 bins)", [](const SamplerMetrics& m) { return fixed(m.ece); });
  row("coverage (2 cm, 20°)", [](const SamplerMetrics& m) { return pct(m.mean_coverage); });
  for (const auto& q : quality_names) {
    row(q + " MAE / r", [&q](const SamplerMetrics& m) {
      const auto it = m.quality_errors.find(q);
      if (it == m.quality_errors.end()) return std::string("–");
      return fixed(it->second.mae, 4) + " / " + fixed(it->second.pearson, 2);
    });
  }
  s << "\n## Mean per-object accuracy vs threshold\n\n| threshold |";
  for (const auto& m : metrics) s << " " << m.sampler << " |";
  s << "\n|---|";
  for (std::size_t i = 0; i < metrics.size(); ++i) s << "---|";
  s << "\n";
  for (std::size_t i = 0; !metrics.empty() && i < metrics.front().sweep.size(); ++i) {
    s << "| " << fixed(metrics.front().sweep[i].threshold, 1) << " |";
    for (const auto& m : metrics)
      s << " " << pct(i < m.sweep.size() ? m.sweep[i].mean_accuracy : NAN) << " |";
    s << "\n";
  }
  s << "\nPlots: `per_object_accuracy.png`, `accuracy_vs_threshold.png`, `precision_recall.png`, "
       "`reliability.png`. Tables: `grasps.csv`, `per_object.csv`, `threshold_sweep.csv`, "
       "`reliability.csv`, `quality_errors.csv`.\n";
  return s.str();
}

}  // namespace

void writeReport(const std::string& out_dir, const std::vector<EvaluatedGrasp>& records,
                 const std::vector<SamplerMetrics>& metrics,
                 const std::vector<std::string>& quality_names,
                 const std::vector<std::pair<std::string, std::string>>& provenance) {
  const fs::path dir(out_dir);
  fs::create_directories(dir);
  writeCsvs(dir, records, metrics, quality_names);
  writePlots(dir, metrics);

  nlohmann::ordered_json j;
  nlohmann::ordered_json prov;
  for (const auto& [key, value] : provenance) prov[key] = value;
  j["provenance"] = prov;
  j["definitions"] = {
      {"label", "Bullet grasp trial, table included"},
      {"prediction", "confidence >= threshold"},
      {"coverage",
       "share of dataset successes with a generated grasp within 2 cm (TCP) and 20 deg"},
      {"top_k", "successes among the k most confident grasps of each object view, pooled"}};
  nlohmann::ordered_json samplers;
  for (const auto& m : metrics) samplers[m.sampler] = toJson(m);
  j["samplers"] = samplers;
  writeText(dir / "metrics.json", j.dump(2) + "\n");
  writeText(dir / "summary.md", summaryMarkdown(metrics, quality_names, provenance));
}

}  // namespace graspldm_ros::generator

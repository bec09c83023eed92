// Metrics of the generator evaluation (definitions in generator_evaluation.h).
#include "graspldm_ros/generator/generator_evaluation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

namespace graspldm_ros::generator {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool predicted(const EvaluatedGrasp& r, double threshold) {
  return r.grasp.confidence >= threshold;  // NaN confidence predicts failure
}
bool label(const EvaluatedGrasp& r) { return r.valid && r.success; }

double ratio(int num, int den) { return den > 0 ? static_cast<double>(num) / den : kNaN; }
}  // namespace

double Confusion::accuracy() const { return ratio(tp + tn, total()); }
double Confusion::precision() const { return ratio(tp, tp + fp); }
double Confusion::recall() const { return ratio(tp, tp + fn); }

Confusion confusion(const std::vector<EvaluatedGrasp>& records, double threshold) {
  Confusion c;
  for (const auto& r : records) {
    const bool p = predicted(r, threshold), y = label(r);
    if (p && y)
      ++c.tp;
    else if (p)
      ++c.fp;
    else if (y)
      ++c.fn;
    else
      ++c.tn;
  }
  return c;
}

double successRate(const std::vector<EvaluatedGrasp>& records) {
  int n = 0;
  for (const auto& r : records) n += label(r);
  return ratio(n, static_cast<int>(records.size()));
}

double topKSuccessRate(const std::vector<EvaluatedGrasp>& records, int k) {
  int n = 0, s = 0;
  for (const auto& r : records) {
    if (r.rank < k) {
      ++n;
      s += label(r);
    }
  }
  return ratio(s, n);
}

std::map<std::string, double> perObjectAccuracy(const std::vector<EvaluatedGrasp>& records,
                                                double threshold) {
  std::map<std::string, std::pair<int, int>> counts;  // correct, total
  for (const auto& r : records) {
    auto& c = counts[r.object];
    c.first += predicted(r, threshold) == label(r);
    ++c.second;
  }
  std::map<std::string, double> out;
  for (const auto& [name, c] : counts) out[name] = ratio(c.first, c.second);
  return out;
}

double meanObjectAccuracy(const std::vector<EvaluatedGrasp>& records, double threshold) {
  const auto per_object = perObjectAccuracy(records, threshold);
  if (per_object.empty()) return kNaN;
  double sum = 0.0;
  for (const auto& entry : per_object) sum += entry.second;
  return sum / static_cast<double>(per_object.size());
}

std::vector<double> defaultThresholds() {
  std::vector<double> t;
  for (int i = 1; i <= 9; ++i) t.push_back(i / 10.0);
  return t;
}

std::vector<ThresholdPoint> thresholdSweep(const std::vector<EvaluatedGrasp>& records,
                                           const std::vector<double>& thresholds) {
  std::vector<ThresholdPoint> out;
  for (double t : thresholds) {
    const Confusion c = confusion(records, t);
    out.push_back({t, meanObjectAccuracy(records, t), c.accuracy(), c.precision(), c.recall()});
  }
  return out;
}

std::vector<ReliabilityBin> reliabilityBins(const std::vector<EvaluatedGrasp>& records, int bins) {
  bins = std::max(bins, 1);
  std::vector<ReliabilityBin> out(bins);
  std::vector<double> conf_sum(bins, 0.0);
  std::vector<int> successes(bins, 0);
  for (int b = 0; b < bins; ++b) {
    out[b].lower = static_cast<double>(b) / bins;
    out[b].upper = static_cast<double>(b + 1) / bins;
  }
  for (const auto& r : records) {
    const double c = r.grasp.confidence;
    if (!std::isfinite(c)) continue;
    const int b = std::clamp(static_cast<int>(std::floor(c * bins)), 0, bins - 1);
    ++out[b].count;
    conf_sum[b] += c;
    successes[b] += label(r);
  }
  for (int b = 0; b < bins; ++b) {
    out[b].mean_confidence = out[b].count > 0 ? conf_sum[b] / out[b].count : kNaN;
    out[b].success_rate = ratio(successes[b], out[b].count);
  }
  return out;
}

double expectedCalibrationError(const std::vector<ReliabilityBin>& bins) {
  int total = 0;
  double sum = 0.0;
  for (const auto& b : bins) {
    if (b.count == 0) continue;
    total += b.count;
    sum += b.count * std::abs(b.success_rate - b.mean_confidence);
  }
  return total > 0 ? sum / total : 0.0;
}

ErrorStats errorStats(const std::vector<double>& predicted_values,
                      const std::vector<double>& truth) {
  ErrorStats s;
  const std::size_t n = std::min(predicted_values.size(), truth.size());
  double abs_sum = 0, sp = 0, st = 0;
  std::vector<std::pair<double, double>> pairs;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(predicted_values[i]) || !std::isfinite(truth[i])) continue;
    pairs.emplace_back(predicted_values[i], truth[i]);
    abs_sum += std::abs(predicted_values[i] - truth[i]);
    sp += predicted_values[i];
    st += truth[i];
  }
  s.count = static_cast<int>(pairs.size());
  if (s.count == 0) {
    s.mae = s.pearson = kNaN;
    return s;
  }
  s.mae = abs_sum / s.count;
  const double mp = sp / s.count, mt = st / s.count;
  double cov = 0, vp = 0, vt = 0;
  for (const auto& [p, t] : pairs) {
    cov += (p - mp) * (t - mt);
    vp += (p - mp) * (p - mp);
    vt += (t - mt) * (t - mt);
  }
  s.pearson = (s.count >= 2 && vp > 0 && vt > 0) ? cov / std::sqrt(vp * vt) : kNaN;
  return s;
}

std::map<std::string, ErrorStats> qualityErrors(const std::vector<EvaluatedGrasp>& records,
                                                const std::vector<std::string>& names) {
  std::map<std::string, ErrorStats> out;
  for (const auto& name : names) {
    std::vector<double> p, t;
    for (const auto& r : records) {
      const auto pi = r.grasp.qualities.find(name);
      const auto ti = r.truth.find(name);
      if (pi == r.grasp.qualities.end() || ti == r.truth.end() || !r.valid) continue;
      p.push_back(pi->second);
      t.push_back(ti->second);
    }
    out[name] = errorStats(p, t);
  }
  return out;
}

double graspAngle(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const Eigen::Matrix3d relative = a.linear().transpose() * b.linear();
  const Eigen::Matrix3d flipped =
      relative * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  auto angle = [](const Eigen::Matrix3d& r) {
    return std::acos(std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0));
  };
  return std::min(angle(relative), angle(flipped));
}

double coverage(const std::vector<Eigen::Isometry3d>& reference,
                const std::vector<Eigen::Isometry3d>& generated, double tcp_depth,
                double max_distance, double max_angle) {
  if (reference.empty()) return kNaN;
  std::vector<Eigen::Vector3d> tcp_generated;
  tcp_generated.reserve(generated.size());
  for (const auto& g : generated) tcp_generated.push_back(g * Eigen::Vector3d(0, 0, tcp_depth));
  int covered = 0;
  for (const auto& ref : reference) {
    const Eigen::Vector3d tcp = ref * Eigen::Vector3d(0, 0, tcp_depth);
    for (std::size_t j = 0; j < generated.size(); ++j) {
      // Distance first: it is cheap and rejects almost every pair.
      if ((tcp_generated[j] - tcp).norm() <= max_distance &&
          graspAngle(ref, generated[j]) <= max_angle) {
        ++covered;
        break;
      }
    }
  }
  return static_cast<double>(covered) / static_cast<double>(reference.size());
}

SamplerMetrics computeMetrics(const std::vector<EvaluatedGrasp>& all, const std::string& sampler,
                              const std::vector<std::string>& quality_names,
                              const std::map<std::string, double>& object_coverage) {
  std::vector<EvaluatedGrasp> records;
  for (const auto& r : all) {
    if (r.sampler == sampler) records.push_back(r);
  }
  SamplerMetrics m;
  m.sampler = sampler;
  m.grasps = static_cast<int>(records.size());
  m.success_rate = successRate(records);
  for (int k : {1, 5, 10}) m.top_k[k] = topKSuccessRate(records, k);
  m.at_half = confusion(records, 0.5);
  m.object_accuracy = perObjectAccuracy(records, 0.5);
  m.objects = static_cast<int>(m.object_accuracy.size());
  m.sweep = thresholdSweep(records, defaultThresholds());
  m.reliability = reliabilityBins(records, 10);
  m.ece = expectedCalibrationError(m.reliability);
  m.quality_errors = qualityErrors(records, quality_names);
  m.object_coverage = object_coverage;
  double sum = 0.0;
  int n = 0;
  for (const auto& entry : object_coverage) {
    if (std::isfinite(entry.second)) {
      sum += entry.second;
      ++n;
    }
  }
  m.mean_coverage = n > 0 ? sum / n : kNaN;
  return m;
}

}  // namespace graspldm_ros::generator

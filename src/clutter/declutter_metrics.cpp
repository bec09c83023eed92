#include "graspldm_ros/clutter/declutter_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace graspldm_ros::clutter {
namespace {

const std::vector<std::pair<RoundEnd, std::string>>& endNames() {
  static const std::vector<std::pair<RoundEnd, std::string>> kNames = {
      {RoundEnd::kRunning, "running"},
      {RoundEnd::kCleared, "cleared"},
      {RoundEnd::kConsecutiveFailures, "consecutive_failures"},
      {RoundEnd::kNoGraspFound, "no_grasp_found"},
      {RoundEnd::kAttemptLimit, "attempt_limit"},
  };
  return kNames;
}

std::string fixed1(double v) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(1);
  os << v;
  return os.str();
}

std::string number(double v) {
  if (!std::isfinite(v)) return "nan";
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

}  // namespace

std::string toString(RoundEnd end) {
  for (const auto& [e, name] : endNames()) {
    if (e == end) return name;
  }
  return "?";
}

RoundEnd parseRoundEnd(const std::string& name) {
  std::string valid;
  for (const auto& [e, n] : endNames()) {
    if (n == name) return e;
    valid += (valid.empty() ? "" : ", ") + n;
  }
  throw std::invalid_argument("unknown round end '" + name + "' (valid: " + valid + ")");
}

// ---- keys and records ---------------------------------------------------------------------------

bool RoundKey::operator<(const RoundKey& o) const {
  return std::tie(method, scene, noise, seed, round) <
         std::tie(o.method, o.scene, o.noise, o.seed, o.round);
}

bool RoundKey::operator==(const RoundKey& o) const {
  return std::tie(method, scene, noise, seed, round) ==
         std::tie(o.method, o.scene, o.noise, o.seed, o.round);
}

std::string RoundKey::str() const {
  return method + "/" + scene + "/" + noise + "/seed " + std::to_string(seed) + "/round " +
         std::to_string(round);
}

int RoundRecord::successes() const {
  return static_cast<int>(std::count_if(attempts.begin(), attempts.end(),
                                        [](const AttemptRecord& a) { return a.success; }));
}

void RoundRules::validate() const {
  if (max_consecutive_failures < 1) {
    throw std::invalid_argument("max_consecutive_failures must be >= 1, got " +
                                std::to_string(max_consecutive_failures));
  }
}

// ---- round state machine ----------------------------------------------------------------------

RoundState::RoundState(RoundKey key, int objects_placed, RoundRules rules) : rules_(rules) {
  rules_.validate();
  if (objects_placed < 0) throw std::invalid_argument("objects_placed must be >= 0");
  record_.key = std::move(key);
  record_.objects_placed = objects_placed;
  record_.objects_left = objects_placed;
  if (objects_placed == 0) record_.end = RoundEnd::kCleared;
}

int RoundState::maxAttempts() const {
  return rules_.max_attempts > 0 ? rules_.max_attempts : std::max(1, 3 * record_.objects_placed);
}

void RoundState::requireRunning(const char* what) const {
  if (done()) {
    throw std::logic_error(std::string("RoundState::") + what + " after the round ended (" +
                           toString(record_.end) + ")");
  }
}

void RoundState::observeObjects(int remaining) {
  requireRunning("observeObjects");
  record_.objects_left = std::max(0, remaining);
  if (remaining <= 0) record_.end = RoundEnd::kCleared;
}

void RoundState::recordAttempt(AttemptRecord attempt, int remaining_after) {
  requireRunning("recordAttempt");
  attempt.index = record_.numAttempts();
  consecutive_failures_ = attempt.success ? 0 : consecutive_failures_ + 1;
  record_.attempts.push_back(std::move(attempt));
  if (remaining_after >= 0) record_.objects_left = remaining_after;
  // Order: an emptied scene is "cleared" even if it was the last allowed attempt.
  if (remaining_after == 0) {
    record_.end = RoundEnd::kCleared;
  } else if (consecutive_failures_ >= rules_.max_consecutive_failures) {
    record_.end = RoundEnd::kConsecutiveFailures;
  } else if (record_.numAttempts() >= maxAttempts()) {
    record_.end = RoundEnd::kAttemptLimit;
  }
}

void RoundState::recordNoGrasp() {
  requireRunning("recordNoGrasp");
  record_.end = RoundEnd::kNoGraspFound;
}

// ---- metrics ------------------------------------------------------------------------------------

void meanStd(const std::vector<double>& values, double& mean, double& stddev) {
  mean = 0.0;
  stddev = 0.0;
  if (values.empty()) return;
  for (double v : values) mean += v;
  mean /= static_cast<double>(values.size());
  if (values.size() < 2) return;
  double ss = 0.0;
  for (double v : values) ss += (v - mean) * (v - mean);
  stddev = std::sqrt(ss / static_cast<double>(values.size() - 1));
}

SeedMetrics seedMetrics(const std::vector<RoundRecord>& rounds, std::uint32_t seed) {
  SeedMetrics m;
  m.seed = seed;
  for (const RoundRecord& r : rounds) {
    if (r.key.seed != seed) continue;
    ++m.rounds;
    m.attempts += r.numAttempts();
    m.successes += r.successes();
    m.objects_placed += r.objects_placed;
  }
  m.gsr = m.attempts > 0 ? 100.0 * m.successes / m.attempts : 0.0;
  m.dr = m.objects_placed > 0 ? 100.0 * m.successes / m.objects_placed : 0.0;
  return m;
}

std::vector<ConfigMetrics> computeMetrics(const std::vector<RoundRecord>& rounds) {
  using Config = std::tuple<std::string, std::string, std::string>;
  std::map<Config, std::vector<RoundRecord>> groups;
  for (const RoundRecord& r : rounds) groups[{r.key.method, r.key.scene, r.key.noise}].push_back(r);
  std::vector<ConfigMetrics> out;
  for (const auto& [config, records] : groups) {
    ConfigMetrics c;
    std::tie(c.method, c.scene, c.noise) = config;
    std::vector<std::uint32_t> seeds;
    int attempts = 0;
    for (const RoundRecord& r : records) {
      seeds.push_back(r.key.seed);
      attempts += r.numAttempts();
    }
    std::sort(seeds.begin(), seeds.end());
    seeds.erase(std::unique(seeds.begin(), seeds.end()), seeds.end());
    std::vector<double> gsr, dr;
    for (std::uint32_t s : seeds) {
      c.seeds.push_back(seedMetrics(records, s));
      gsr.push_back(c.seeds.back().gsr);
      dr.push_back(c.seeds.back().dr);
    }
    meanStd(gsr, c.gsr_mean, c.gsr_std);
    meanStd(dr, c.dr_mean, c.dr_std);
    c.rounds = static_cast<int>(records.size());
    c.mean_attempts_per_round = c.rounds > 0 ? static_cast<double>(attempts) / c.rounds : 0.0;
    out.push_back(std::move(c));
  }
  return out;
}

// ---- results table ------------------------------------------------------------------------------

std::string formatCell(double mean, double stddev, int seeds, double delta) {
  if (seeds <= 0 || !std::isfinite(mean)) return "–";
  std::string cell = fixed1(mean);
  if (seeds >= 2 && std::isfinite(stddev)) cell += " ± " + fixed1(stddev);
  if (std::isfinite(delta)) {
    // Round first so that a tiny negative difference does not print as "−0.0".
    const double d = std::round(delta * 10.0) / 10.0;
    cell += " (" + std::string(d < 0 ? "−" : "+") + fixed1(std::abs(d)) + ")";
  }
  return cell;
}

ResultsTable makeResultsTable(const std::vector<ConfigMetrics>& metrics,
                              const std::string& reference_noise) {
  ResultsTable table;
  table.reference_noise = reference_noise;
  const std::vector<std::string> scenes = {"packed", "pile"};
  for (const auto& s : scenes) {
    table.columns.push_back(s + " GSR");
    table.columns.push_back(s + " DR");
  }
  std::vector<std::string> methods;
  std::map<std::string, std::vector<std::string>> noises;
  for (const ConfigMetrics& c : metrics) {
    if (std::find(methods.begin(), methods.end(), c.method) == methods.end())
      methods.push_back(c.method);
    auto& list = noises[c.method];
    if (std::find(list.begin(), list.end(), c.noise) == list.end()) list.push_back(c.noise);
  }
  auto find = [&](const std::string& method, const std::string& scene,
                  const std::string& noise) -> const ConfigMetrics* {
    for (const ConfigMetrics& c : metrics) {
      if (c.method == method && c.scene == scene && c.noise == noise) return &c;
    }
    return nullptr;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const std::string& method : methods) {
    std::vector<std::string> list = noises[method];
    std::sort(list.begin(), list.end(), [&](const std::string& a, const std::string& b) {
      if ((a == reference_noise) != (b == reference_noise)) return a == reference_noise;
      return a < b;
    });
    for (const std::string& noise : list) {
      ResultsTable::Row row;
      row.method = method;
      row.noise = noise;
      row.label = method + " (" + noise + ")";
      for (const std::string& scene : scenes) {
        const ConfigMetrics* c = find(method, scene, noise);
        const ConfigMetrics* ref =
            noise == reference_noise ? nullptr : find(method, scene, reference_noise);
        for (int k = 0; k < 2; ++k) {
          const bool gsr = k == 0;
          row.mean.push_back(c ? (gsr ? c->gsr_mean : c->dr_mean) : nan);
          row.stddev.push_back(c ? (gsr ? c->gsr_std : c->dr_std) : nan);
          row.seeds.push_back(c ? static_cast<int>(c->seeds.size()) : 0);
          row.delta.push_back(
              c && ref ? (gsr ? c->gsr_mean - ref->gsr_mean : c->dr_mean - ref->dr_mean) : nan);
        }
      }
      table.rows.push_back(std::move(row));
    }
  }
  return table;
}

std::string ResultsTable::markdown() const {
  std::ostringstream os;
  os << "| method (noise) |";
  for (const auto& c : columns) os << " " << c << " |";
  os << "\n|---|";
  for (std::size_t i = 0; i < columns.size(); ++i) os << "---:|";
  os << "\n";
  for (const Row& r : rows) {
    os << "| " << r.label << " |";
    for (std::size_t i = 0; i < columns.size(); ++i) {
      os << " " << formatCell(r.mean[i], r.stddev[i], r.seeds[i], r.delta[i]) << " |";
    }
    os << "\n";
  }
  return os.str();
}

std::vector<std::string> ResultsTable::csvHeader() const {
  std::vector<std::string> h = {"label", "method", "noise"};
  for (const auto& c : columns) {
    std::string k = c;
    std::replace(k.begin(), k.end(), ' ', '_');
    for (const char* suffix : {"", "_std", "_seeds", "_delta"}) h.push_back(k + suffix);
  }
  return h;
}

std::vector<std::vector<std::string>> ResultsTable::csvRows() const {
  std::vector<std::vector<std::string>> out;
  for (const Row& r : rows) {
    std::vector<std::string> f = {r.label, r.method, r.noise};
    for (std::size_t i = 0; i < columns.size(); ++i) {
      f.push_back(number(r.mean[i]));
      f.push_back(number(r.stddev[i]));
      f.push_back(std::to_string(r.seeds[i]));
      f.push_back(number(r.delta[i]));
    }
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace graspldm_ros::clutter

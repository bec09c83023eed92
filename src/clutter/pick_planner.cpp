#include "graspldm_ros/clutter/pick_planner.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <limits>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>

#include "graspldm_ros/core/yaml_util.h"
#include "graspldm_ros/report/csv.h"

namespace graspldm_ros::clutter {
namespace {

constexpr const char* kYamlPrefix = "pick planner config";
using YamlMap = core::yaml::Map<std::runtime_error>;

PickPlannerParams parse(YamlMap map) {
  PickPlannerParams p;
  p.forEachField([&](const char* key, auto& field) { map.read(key, field); });
  map.finish();
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    core::yaml::raise<std::runtime_error>(map.source(), 0, e.what());
  }
  return p;
}

}  // namespace

std::array<PickTarget, 2> splitTarget(const PickTarget& target) {
  // The main horizontal axis of the finite points (PCA of x, y).
  std::vector<Eigen::Index> valid;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (Eigen::Index i = 0; i < target.points.cols(); ++i) {
    if (!target.points.col(i).allFinite()) continue;
    valid.push_back(i);
    mean += target.points.col(i).head<2>().cast<double>();
  }
  std::array<PickTarget, 2> parts;
  for (PickTarget& p : parts) {
    p.id = target.id;
    p.label = target.label;
  }
  if (valid.size() < 2) {
    parts[0].points = target.points;
    parts[0].top = target.top;
    return parts;
  }
  mean /= static_cast<double>(valid.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (Eigen::Index i : valid) {
    const Eigen::Vector2d d = target.points.col(i).head<2>().cast<double>() - mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Eigen::Vector2d axis = eig.eigenvectors().col(1);  // largest eigenvalue last
  std::vector<std::pair<double, Eigen::Index>> along;
  along.reserve(valid.size());
  for (Eigen::Index i : valid)
    along.emplace_back(axis.dot(target.points.col(i).head<2>().cast<double>() - mean), i);
  std::sort(along.begin(), along.end());
  // The widest gap between consecutive points in the middle 60 %: where two objects meet the
  // points thin out; a single object is cut near its middle.
  const std::size_t n = along.size();
  std::size_t cut = n / 2;
  double widest = -1.0;
  for (std::size_t k = n / 5; k + 1 < n - n / 5; ++k) {
    const double gap = along[k + 1].first - along[k].first;
    if (gap > widest) widest = gap, cut = k + 1;
  }
  for (int h = 0; h < 2; ++h) {
    const std::size_t from = h == 0 ? 0 : cut, to = h == 0 ? cut : n;
    PickTarget& p = parts[static_cast<std::size_t>(h)];
    p.points.resize(3, static_cast<Eigen::Index>(to - from));
    p.top = -std::numeric_limits<double>::infinity();
    for (std::size_t k = from; k < to; ++k) {
      p.points.col(static_cast<Eigen::Index>(k - from)) = target.points.col(along[k].second);
      p.top = std::max(p.top, static_cast<double>(target.points(2, along[k].second)));
    }
  }
  return parts;
}

std::vector<std::string> PickPlannerParams::keys() {
  std::vector<std::string> out;
  PickPlannerParams p;
  p.forEachField([&](const char* key, auto&) { out.push_back(key); });
  return out;
}

PickPlannerParams PickPlannerParams::fromYaml(const std::string& path) {
  return parse(YamlMap::loadFile(path, kYamlPrefix));
}

PickPlannerParams PickPlannerParams::fromYamlNode(const YAML::Node& node, const std::string& file,
                                                  const std::string& path) {
  return parse(YamlMap(node, {kYamlPrefix, file}, path));
}

void PickPlannerParams::validate() const {
  if (target_selection != "height" && target_selection != "confidence") {
    throw std::invalid_argument(
        "pick planner: target_selection must be 'height' or 'confidence', got '" +
        target_selection + "'");
  }
  if (top_down_first_scope != "scene" && top_down_first_scope != "target") {
    throw std::invalid_argument(
        "pick planner: top_down_first_scope must be 'scene' or 'target', got '" +
        top_down_first_scope + "'");
  }
  if (!(top_down_first_deg >= 0.0 && top_down_first_deg <= 180.0)) {
    throw std::invalid_argument("pick planner: top_down_first_deg must be in [0, 180]");
  }
  if (split_min_points < 0)
    throw std::invalid_argument("pick planner: split_min_points must be >= 0");
  if (!(failed_grasp_angle_deg >= 0.0 && failed_grasp_angle_deg <= 180.0)) {
    throw std::invalid_argument("pick planner: failed_grasp_angle_deg must be in [0, 180]");
  }
  screening(0.05, true, 0.01).validate();
}

GraspScreeningParams PickPlannerParams::screening(double pre_grasp_distance, bool open_fully,
                                                  double open_margin) const {
  GraspScreeningParams sp;
  sp.point_radius = collision_point_radius;
  sp.pre_grasp_distance = pre_grasp_distance;
  sp.open_fully = open_fully;
  sp.open_margin = open_margin;
  sp.shadow_depth = shadow_depth;
  sp.approach_push = approach_push;
  sp.approach_push_step = approach_push_step;
  sp.min_pad_depth = min_pad_depth;
  sp.failed_grasp_radius = failed_grasp_radius;
  sp.failed_grasp_angle = failed_grasp_angle_deg * M_PI / 180.0;
  sp.failed_target_distance = failed_target_distance;
  sp.pass_without_shadow = pass_without_shadow;
  sp.top_down_first = top_down_first_deg * M_PI / 180.0;
  sp.top_down_first_per_target = top_down_first_scope == "target";
  sp.fill_below_target = fill_below_target;
  sp.target_shadow_depth = target_shadow_depth;
  sp.min_closing_points = min_closing_points;
  sp.min_contact_depth = min_contact_depth;
  return sp;
}

// ---- planner ----------------------------------------------------------------------------------

PickPlanner::PickPlanner(const core::GripperModel& gripper, const PickPlannerParams& params,
                         double pre_grasp_distance, bool open_fully, double open_margin)
    : gripper_(gripper), params_(params) {
  params_.validate();
  const GraspScreeningParams sp = params_.screening(pre_grasp_distance, open_fully, open_margin);
  screen_ = std::make_unique<GraspScreen>(gripper_, sp);
  GraspScreeningParams no_shadow = sp;
  no_shadow.shadow_depth = 0.0;
  no_shadow.target_shadow_depth = 0.0;  // both need the camera's position
  screen_no_camera_ = std::make_unique<GraspScreen>(gripper_, no_shadow);
}

PickPlanner::~PickPlanner() = default;

void PickPlanner::startRound() {
  screen_->clearFailures();
  screen_no_camera_->clearFailures();
}

std::size_t PickPlanner::numFailures() const { return screen_->numFailures(); }

void PickPlanner::recordOutcome(const core::Grasp& executed, bool success) {
  if (success || !params_.screen) return;
  // The same grasp on an object that did not move fails the same way: not again this round.
  screen_->rememberFailure(executed);
  screen_no_camera_->rememberFailure(executed);
}

std::vector<std::size_t> PickPlanner::targetOrder(const PickScene& scene) const {
  std::vector<std::size_t> order(scene.targets.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return scene.targets[a].top > scene.targets[b].top;
  });
  if (params_.screen && screen_->numFailures() > 0) {
    const std::vector<std::size_t> retry = screen_->retryOrder(
        order.size(),
        [&](std::size_t t) -> const Eigen::Matrix3Xf& { return scene.targets[order[t]].points; });
    std::vector<std::size_t> reordered;
    for (std::size_t t : retry) reordered.push_back(order[t]);
    order.swap(reordered);
  }
  return order;
}

PlannedPick PickPlanner::plan(const PickScene& scene, GraspSource& source, std::uint64_t seed) {
  PlannedPick out;
  const std::vector<std::size_t> order = targetOrder(scene);
  std::uint64_t calls = 0;
  // The source's grasps for the k-th target in order; a source that throws has none.
  const auto propose = [&](std::size_t k) {
    const GraspQuery query{scene.targets[order[k]], scene, gripper_, seed + calls++};
    try {
      return source.propose(query);
    } catch (const std::exception&) {
      return std::vector<core::Grasp>{};
    }
  };
  if (!params_.screen) {
    for (std::size_t k = 0; k < order.size() && !out.found; ++k) {
      const std::vector<core::Grasp> grasps = propose(k);
      out.candidates += static_cast<int>(grasps.size());
      if (grasps.empty()) continue;
      out.found = true;
      out.target = order[k];
      out.grasp = grasps.front();
    }
    out.proposal_calls = static_cast<int>(calls);
  } else {
    GraspScreen& screen = scene.camera ? *screen_ : *screen_no_camera_;
    screen.setScene(scene.obstacles, scene.table_height,
                    scene.camera.value_or(Eigen::Vector3d::Zero()));
    ScreenedGrasp s = screen.select(
        order.size(), propose,
        [&](std::size_t k) -> const Eigen::Matrix3Xf& { return scene.targets[order[k]].points; },
        params_.target_selection == "confidence");
    out.candidates = static_cast<int>(screen.lastCandidates());
    out.proposal_calls = static_cast<int>(screen.lastProposalCalls());
    if (s.found) {
      out.found = true;
      out.target = order[s.target];
      out.grasp = s.grasp;
      out.pass = s.pass;
    } else if (params_.split_min_points > 0) {
      // Nothing passed on any whole cluster: in a pile, touching objects come as one cluster
      // and the source aims between them. Each large cluster in two at the widest gap along its
      // main horizontal axis, as targets of their own (the other half is then a neighbour).
      std::vector<PickTarget> parts;
      std::vector<std::size_t> parent;
      for (std::size_t k : order) {
        const PickTarget& t = scene.targets[k];
        if (t.points.cols() < params_.split_min_points) continue;
        for (PickTarget& part : splitTarget(t)) {
          parts.push_back(std::move(part));
          parent.push_back(k);
        }
      }
      std::vector<std::size_t> part_order(parts.size());
      for (std::size_t i = 0; i < parts.size(); ++i) part_order[i] = i;
      std::stable_sort(part_order.begin(), part_order.end(),
                       [&](std::size_t a, std::size_t b) { return parts[a].top > parts[b].top; });
      const auto propose_part = [&](std::size_t k) {
        const GraspQuery query{parts[part_order[k]], scene, gripper_, seed + calls++};
        try {
          return source.propose(query);
        } catch (const std::exception&) {
          return std::vector<core::Grasp>{};
        }
      };
      // The pads' contact counts the whole cluster: a grasp at the cut may hold the other half.
      s = screen.select(
          parts.size(), propose_part,
          [&](std::size_t k) -> const Eigen::Matrix3Xf& { return parts[part_order[k]].points; },
          params_.target_selection == "confidence",
          [&](std::size_t k) -> const Eigen::Matrix3Xf& {
            return scene.targets[parent[part_order[k]]].points;
          });
      out.candidates += static_cast<int>(screen.lastCandidates());
      out.proposal_calls += static_cast<int>(screen.lastProposalCalls());
      if (s.found) {
        out.found = true;
        out.split = true;
        out.target = parent[part_order[s.target]];
        out.grasp = s.grasp;
        out.pass = s.pass;
      }
    }
  }
  if (out.found) {
    const PickTarget& t = scene.targets[out.target];
    if (params_.screen)
      out.contact = (scene.camera ? *screen_ : *screen_no_camera_).contact(out.grasp, t.points);
    out.label = "cluster_" + std::to_string(t.id) +
                (out.pass == ScreenPass::kRelaxed         ? " relaxed"
                 : out.pass == ScreenPass::kWithoutShadow ? " unshadowed"
                                                          : "") +
                (out.split ? " split" : "");
    if (!t.label.empty()) out.label += " (" + t.label + ")";
  }
  return out;
}

// ---- attempt records --------------------------------------------------------------------------

const std::vector<std::string>& attemptCsvHeader() {
  static const std::vector<std::string> header = {
      "method",         "scene",      "noise",           "seed",           "round",
      "attempt",        "success",    "reason",          "object_name",    "target",
      "final_opening",  "confidence", "num_candidates",  "planning_ms",    "execution_s",
      "approach_z",     "width",      "approach_travel", "closed_opening", "closed_on",
      "approach_shift", "pad_points", "pad_depth"};
  return header;
}

std::vector<std::string> attemptCsvRow(const RoundKey& k, const AttemptRecord& a) {
  const auto num = [](double v) { return report::formatNumber(v); };
  return {k.method,
          k.scene,
          k.noise,
          std::to_string(k.seed),
          std::to_string(k.round),
          std::to_string(a.index),
          a.success ? "1" : "0",
          a.reason,
          a.object_name,
          a.target,
          num(a.final_opening),
          num(a.confidence),
          std::to_string(a.num_candidates),
          num(a.planning_ms),
          num(a.execution_s),
          num(a.approach_z),
          num(a.width),
          num(a.approach_travel),
          num(a.closed_opening),
          a.closed_on,
          num(a.approach_shift),
          std::to_string(a.pad_points),
          num(a.pad_depth)};
}

AttemptCsv::AttemptCsv(const std::string& path, bool append)
    : csv_(std::make_unique<report::CsvWriter>(path, attemptCsvHeader(), append)) {}

AttemptCsv::~AttemptCsv() = default;

void AttemptCsv::write(const RoundKey& key, const AttemptRecord& attempt) {
  csv_->row(attemptCsvRow(key, attempt));
}

}  // namespace graspldm_ros::clutter

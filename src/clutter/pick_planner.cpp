#include "graspldm_ros/clutter/pick_planner.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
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
    const ScreenedGrasp s = screen.select(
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
    }
  }
  if (out.found) {
    const PickTarget& t = scene.targets[out.target];
    out.label = "cluster_" + std::to_string(t.id) +
                (out.pass == ScreenPass::kRelaxed         ? " relaxed"
                 : out.pass == ScreenPass::kWithoutShadow ? " unshadowed"
                                                          : "");
    if (!t.label.empty()) out.label += " (" + t.label + ")";
  }
  return out;
}

// ---- attempt records --------------------------------------------------------------------------

const std::vector<std::string>& attemptCsvHeader() {
  static const std::vector<std::string> header = {
      "method",        "scene",      "noise",          "seed",        "round",
      "attempt",       "success",    "reason",         "object_name", "target",
      "final_opening", "confidence", "num_candidates", "planning_ms", "execution_s",
      "approach_z",    "width",      "approach_travel"};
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
          num(a.approach_travel)};
}

AttemptCsv::AttemptCsv(const std::string& path, bool append)
    : csv_(std::make_unique<report::CsvWriter>(path, attemptCsvHeader(), append)) {}

AttemptCsv::~AttemptCsv() = default;

void AttemptCsv::write(const RoundKey& key, const AttemptRecord& attempt) {
  csv_->row(attemptCsvRow(key, attempt));
}

}  // namespace graspldm_ros::clutter

#include "graspldm_ros/clutter/grasp_screening.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace graspldm_ros::clutter {

void GraspScreeningParams::validate() const {
  const auto check = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("GraspScreeningParams: ") + what);
  };
  check(std::isfinite(point_radius) && point_radius > 0.0, "point_radius must be finite and > 0");
  check(std::isfinite(pre_grasp_distance) && pre_grasp_distance >= 0.0,
        "pre_grasp_distance must be >= 0");
  check(std::isfinite(open_margin) && open_margin >= 0.0, "open_margin must be >= 0");
  check(shadow_depth >= 0.0 && shadow_depth < 1.0, "shadow_depth must be in [0, 1) m");
  check(approach_push >= 0.0 && approach_push < 0.1, "approach_push must be in [0, 0.1) m");
  check(std::isfinite(approach_push_step) && approach_push_step > 0.0,
        "approach_push_step must be > 0");
  check(min_pad_depth >= 0.0 && min_pad_depth < 0.1, "min_pad_depth must be in [0, 0.1) m");
  check(failed_grasp_radius >= 0.0 && failed_grasp_radius < 1.0,
        "failed_grasp_radius must be in [0, 1) m");
  check(failed_grasp_angle >= 0.0 && failed_grasp_angle <= M_PI,
        "failed_grasp_angle must be in [0, pi] rad");
  check(failed_target_distance >= 0.0 && failed_target_distance < 1.0,
        "failed_target_distance must be in [0, 1) m");
  check(top_down_first >= 0.0 && top_down_first <= M_PI, "top_down_first must be in [0, pi] rad");
  check(min_closing_points >= 0, "min_closing_points must be >= 0");
  check(min_contact_depth >= 0.0 && min_contact_depth < 0.1,
        "min_contact_depth must be in [0, 0.1) m");
  check(target_shadow_depth >= 0.0 && target_shadow_depth < 0.1,
        "target_shadow_depth must be in [0, 0.1) m");
}

bool padsReachBelow(const core::GripperModel& gripper, const core::Grasp& grasp, double opening,
                    double z) {
  // Every collision box of both finger links (pad and finger body) must dip below z.
  const auto& pads = gripper.padLinks();
  int boxes = 0;
  for (const core::CollisionBox& box : gripper.collisionBoxes(opening)) {
    if (box.link != pads[0] && box.link != pads[1]) continue;
    double lowest = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& c : box.corners()) lowest = std::min(lowest, (grasp.pose * c).z());
    if (lowest > z) return false;
    ++boxes;
  }
  return boxes > 0;
}

PadContact padContact(const core::GripperModel& gripper, const core::Grasp& grasp, double opening,
                      const Eigen::Matrix3Xf& points) {
  // The pads in the grasp frame (+z along the approach): x between their inner faces, y and z
  // over both pads; the fingertips at the largest z.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const core::CollisionBox& box : gripper.fingerPadBoxes(opening)) {
    for (const Eigen::Vector3d& c : box.corners()) {
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
  }
  lo.x() = -0.5 * opening;
  hi.x() = 0.5 * opening;
  const Eigen::Isometry3d grasp_from_world = grasp.pose.inverse();
  PadContact c;
  double nearest = hi.z();
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    const Eigen::Vector3d p = grasp_from_world * points.col(i).cast<double>();
    if (!((p.array() >= lo.array()).all() && (p.array() <= hi.array()).all())) continue;  // NaN
    ++c.points;
    nearest = std::min(nearest, p.z());
  }
  c.depth = hi.z() - nearest;
  return c;
}

GraspScreen::GraspScreen(const core::GripperModel& gripper, const GraspScreeningParams& params)
    : gripper_(gripper), params_(params) {
  params_.validate();
  checker_ = std::make_unique<quality::GripperCollisionChecker>(gripper_);
  setScene(Eigen::Matrix3Xd(3, 0), 0.0, Eigen::Vector3d::Zero());
}

GraspScreen::~GraspScreen() = default;

void GraspScreen::setScene(const Eigen::Matrix3Xd& obstacles, double table_height,
                           const Eigen::Vector3d& camera) {
  if (!std::isfinite(table_height) || !camera.allFinite()) {
    throw std::invalid_argument(
        "GraspScreen::setScene: table height and camera centre must be finite");
  }
  scene_ = quality::CollisionScene();
  scene_.addTable(table_height);
  quality::PointCloudOptions po;
  po.mode = quality::PointCloudMode::kPoints;
  if (obstacles.cols() > 0) scene_.addPointCloud("objects", obstacles, params_.point_radius, po);
  obstacles_ = obstacles;
  table_height_ = table_height;
  camera_ = camera;
}

void GraspScreen::rememberFailure(const core::Grasp& grasp) {
  if (!grasp.pose.matrix().allFinite())
    throw std::invalid_argument("GraspScreen::rememberFailure: pose must be finite");
  failures_.push_back(grasp);
}

bool GraspScreen::nearFailure(const core::Grasp& grasp) const {
  if (params_.failed_grasp_radius <= 0.0) return false;
  const double min_cos = std::cos(params_.failed_grasp_angle);
  const double d = gripper_.tcpDepth();
  const auto tcp_of = [d](const core::Grasp& g) -> Eigen::Vector3d {
    return g.pose * Eigen::Vector3d(0.0, 0.0, d);
  };
  const Eigen::Vector3d tcp = tcp_of(grasp);
  const Eigen::Vector3d approach = grasp.pose.linear().col(2);
  for (const core::Grasp& f : failures_) {
    if ((tcp_of(f) - tcp).norm() <= params_.failed_grasp_radius &&
        f.pose.linear().col(2).dot(approach) >= min_cos) {
      return true;
    }
  }
  return false;
}

bool GraspScreen::failedOn(const Eigen::Matrix3Xf& target) const {
  if (params_.failed_target_distance <= 0.0 || failures_.empty()) return false;
  const double d = gripper_.tcpDepth();
  const float r2 =
      static_cast<float>(params_.failed_target_distance * params_.failed_target_distance);
  for (const core::Grasp& f : failures_) {
    const Eigen::Vector3f tcp = (f.pose * Eigen::Vector3d(0.0, 0.0, d)).cast<float>();
    for (Eigen::Index i = 0; i < target.cols(); ++i) {
      if ((target.col(i) - tcp).squaredNorm() <= r2) return true;  // NaN compares false
    }
  }
  return false;
}

std::vector<std::size_t> GraspScreen::retryOrder(
    std::size_t n, const std::function<const Eigen::Matrix3Xf&(std::size_t)>& points) const {
  std::vector<std::size_t> fresh, tried;
  for (std::size_t t = 0; t < n; ++t) (failedOn(points(t)) ? tried : fresh).push_back(t);
  fresh.insert(fresh.end(), tried.begin(), tried.end());
  return fresh;
}

double GraspScreen::openingFor(const core::Grasp& grasp) const {
  return params_.open_fully ? gripper_.maxOpening()
                            : gripper_.clampOpening(grasp.width + params_.open_margin);
}

ScreenedGrasp GraspScreen::first(const std::vector<core::Grasp>& grasps,
                                 const Eigen::Matrix3Xf& target, bool strict,
                                 double stop_below) const {
  return first(grasps, target, strict ? ScreenPass::kStrict : ScreenPass::kRelaxed, stop_below);
}

const quality::CollisionScene& GraspScreen::sceneFor(const Eigen::Matrix3Xf& target,
                                                     ScreenPass pass, TargetScenes& cache) const {
  // The target's own hidden body is no neighbour's shadow: every pass keeps it out; the shadow
  // of the neighbours only the strict one.
  const bool use_shadow = pass == ScreenPass::kStrict && params_.shadow_depth > 0.0;
  const bool use_columns = params_.fill_below_target;
  const bool use_own_shadow = params_.target_shadow_depth > 0.0;
  if (!use_shadow && !use_columns && !use_own_shadow) return scene_;
  std::optional<quality::CollisionScene>& scene = cache.scenes[use_shadow ? 0 : 1];
  if (scene) return *scene;
  scene = scene_;
  quality::PointCloudOptions po;
  po.mode = quality::PointCloudMode::kPoints;
  if (use_shadow) {
    perception::OcclusionShadowParams sp;
    sp.depth = params_.shadow_depth;
    sp.step = sp.voxel = 2.0 * params_.point_radius;
    sp.min_z = table_height_ + params_.point_radius;
    const Eigen::Matrix3Xd hidden = perception::occlusionShadow(obstacles_, target, camera_, sp);
    if (hidden.cols() > 0) scene->addPointCloud("hidden", hidden, params_.point_radius, po);
  }
  // The target's hidden back: its own points a little further along their rays.
  Eigen::Matrix3Xf body = target;
  if (use_own_shadow) {
    perception::OcclusionShadowParams sp;
    sp.depth = params_.target_shadow_depth;
    sp.step = sp.voxel = 2.0 * params_.point_radius;
    sp.target_clearance = 0.0;
    sp.min_z = table_height_ + params_.point_radius;
    const Eigen::Matrix3Xd back =
        perception::occlusionShadow(target.cast<double>(), Eigen::Matrix3Xf(3, 0), camera_, sp);
    if (back.cols() > 0) {
      scene->addPointCloud("target_back", back, params_.point_radius, po);
      body.conservativeResize(3, target.cols() + back.cols());
      body.rightCols(back.cols()) = back.cast<float>();
    }
  }
  if (use_columns) {
    const double step = 2.0 * params_.point_radius;
    const Eigen::Matrix3Xd below =
        perception::columnsBelow(body, table_height_ + params_.point_radius, step, step);
    if (below.cols() > 0) scene->addPointCloud("below_target", below, params_.point_radius, po);
  }
  return *scene;
}

ScreenedGrasp GraspScreen::first(const std::vector<core::Grasp>& grasps,
                                 const Eigen::Matrix3Xf& target, ScreenPass pass, double stop_below,
                                 double max_tilt) const {
  TargetScenes scenes;
  return first(grasps, target, pass, stop_below, max_tilt, scenes);
}

ScreenedGrasp GraspScreen::first(const std::vector<core::Grasp>& grasps,
                                 const Eigen::Matrix3Xf& target, ScreenPass pass, double stop_below,
                                 double max_tilt, TargetScenes& scenes,
                                 const Eigen::Matrix3Xf* contact_target) const {
  ScreenedGrasp out;
  if (grasps.empty()) return out;
  const bool strict = pass != ScreenPass::kRelaxed;
  const quality::CollisionScene& scene = sceneFor(target, pass, scenes);
  double top = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < target.cols(); ++i) {
    if (std::isfinite(target(2, i))) top = std::max(top, static_cast<double>(target(2, i)));
  }
  const bool pad_test = strict && params_.min_pad_depth > 0.0 && std::isfinite(top);
  const int pushes =
      static_cast<int>(std::floor(params_.approach_push / params_.approach_push_step + 1e-9));
  quality::ApproachOptions ao;
  ao.distance = params_.pre_grasp_distance;
  ao.check.first_contact_only = true;
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    const core::Grasp& g = grasps[i];
    if (!(g.confidence > stop_below)) break;  // best first: nothing better follows
    if (max_tilt >= 0.0 && -g.pose.linear()(2, 2) < std::cos(max_tilt)) continue;
    if (nearFailure(g)) continue;
    const double w = openingFor(g);
    core::Grasp moved = g;
    bool free = false;
    for (int k = pushes; k >= 0 && !free; --k) {
      moved.pose =
          Eigen::Translation3d(k * params_.approach_push_step * g.pose.linear().col(2)) * g.pose;
      free = checker_->checkApproach(moved, scene, w, ao).pathFree();
    }
    if (!free) continue;
    if (pad_test && !padsReachBelow(gripper_, moved, w, top - params_.min_pad_depth)) continue;
    if (params_.min_closing_points > 0 || params_.min_contact_depth > 0.0) {
      const PadContact c =
          padContact(gripper_, moved, w, contact_target ? *contact_target : target);
      if (c.points < params_.min_closing_points || c.depth < params_.min_contact_depth) continue;
    }
    out.found = true;
    out.index = i;
    out.grasp = moved;
    out.relaxed = !strict;
    out.pass = pass;
    out.top_down = max_tilt >= 0.0;
    return out;
  }
  return out;
}

ScreenedGrasp GraspScreen::select(
    std::size_t num_targets, const std::function<std::vector<core::Grasp>(std::size_t)>& proposals,
    const std::function<const Eigen::Matrix3Xf&(std::size_t)>& points, bool best_over_targets,
    const std::function<const Eigen::Matrix3Xf&(std::size_t)>& contact_points) const {
  std::vector<std::vector<core::Grasp>> cache(num_targets);
  std::vector<bool> asked(num_targets, false);
  // Each target's collision scenes are built once, for all the steps below.
  std::vector<TargetScenes> scenes(num_targets);
  last_calls_ = last_candidates_ = 0;
  ScreenedGrasp best;
  std::vector<ScreenPass> passes = {ScreenPass::kStrict};
  if (params_.pass_without_shadow && params_.shadow_depth > 0.0 && params_.min_pad_depth > 0.0) {
    passes.push_back(ScreenPass::kWithoutShadow);
  }
  if (params_.hasStrictChecks()) passes.push_back(ScreenPass::kRelaxed);
  // Each pass once with the top-down grasps only (when asked for), then with all of them; per
  // target, both happen in first() below.
  const bool per_target = params_.top_down_first > 0.0 && params_.top_down_first_per_target;
  std::vector<std::pair<ScreenPass, double>> steps;
  for (ScreenPass p : passes) {
    if (params_.top_down_first > 0.0 && !per_target) steps.emplace_back(p, params_.top_down_first);
    steps.emplace_back(p, -1.0);
  }
  for (std::size_t p = 0; p < steps.size() && !best.found; ++p) {
    const auto [strict, max_tilt] = steps[p];
    for (std::size_t t = 0; t < num_targets; ++t) {
      if (!asked[t]) {
        asked[t] = true;
        cache[t] = proposals(t);
        ++last_calls_;
        last_candidates_ += cache[t].size();
      }
      const double stop = best_over_targets && best.found ? best.grasp.confidence : -1.0;
      const Eigen::Matrix3Xf* contact = contact_points ? &contact_points(t) : nullptr;
      ScreenedGrasp s;
      if (per_target)
        s = first(cache[t], points(t), strict, stop, params_.top_down_first, scenes[t], contact);
      if (!s.found) s = first(cache[t], points(t), strict, stop, max_tilt, scenes[t], contact);
      if (!s.found) continue;
      s.target = t;
      best = s;
      if (!best_over_targets) break;
    }
  }
  return best;
}

}  // namespace graspldm_ros::clutter

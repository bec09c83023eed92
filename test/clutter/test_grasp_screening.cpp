// clutter::GraspScreen on synthetic scenes with the Panda: the push, the pad test, the occlusion
// shadow of a neighbour and the relaxed pass each change which grasp is executed.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <stdexcept>
#include <vector>

#include "graspldm_ros/clutter/grasp_screening.h"
#include "graspldm_ros/clutter/pick_planner.h"
#include "graspldm_ros/core/mesh.h"
#include "graspldm_ros/perception/depth_to_cloud.h"
#include "graspldm_ros/sim/depth_renderer.h"
#include "graspldm_ros/sim/pinhole_camera.h"

namespace graspldm_ros::clutter {
namespace {

const core::GripperModel& panda() {
  static const core::GripperModel g = core::GripperModel::load("panda", GRASPLDM_URDF_DIR);
  return g;
}

/// Top-down grasp with its TCP at `tcp`, closing along the horizontal `closing` axis.
core::Grasp topDown(const Eigen::Vector3d& tcp, const Eigen::Vector3d& closing, double confidence) {
  core::Grasp g;
  Eigen::Matrix3d r;
  r.col(2) = -Eigen::Vector3d::UnitZ();
  r.col(0) = closing.normalized();
  r.col(1) = r.col(2).cross(r.col(0));
  g.pose.linear() = r;
  g.pose.translation() = tcp - panda().tcpDepth() * r.col(2);
  g.width = 0.05;
  g.confidence = confidence;
  return g;
}

/// A 5 cm square puck top at z = 0.03 around (0.1, 0.1), 2.5 mm grid.
Eigen::Matrix3Xf puckTop() {
  std::vector<Eigen::Vector3f> p;
  for (float x = 0.075f; x <= 0.125f; x += 0.0025f)
    for (float y = 0.075f; y <= 0.125f; y += 0.0025f) p.emplace_back(x, y, 0.03f);
  Eigen::Matrix3Xf m(3, static_cast<Eigen::Index>(p.size()));
  for (std::size_t i = 0; i < p.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = p[i];
  return m;
}

/// A wall of points facing the camera at y = 0.025, x 0.05 .. 0.15, z 0 .. 0.04 (below the palm):
/// a neighbour in front of the puck whose hidden back lies where the near finger comes down.
Eigen::Matrix3Xd wall() {
  std::vector<Eigen::Vector3d> p;
  for (double x = 0.05; x <= 0.15; x += 0.003)
    for (double z = 0.0; z <= 0.04; z += 0.002) p.emplace_back(x, 0.025, z);
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(p.size()));
  for (std::size_t i = 0; i < p.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = p[i];
  return m;
}

const Eigen::Vector3d kCamera(0.1, -0.4, 0.5);

TEST(GraspScreen, PushesAHighGraspDownAndThePadTestRejectsItWhenItStillRidesHigh) {
  const Eigen::Matrix3Xf target = puckTop();
  const std::vector<core::Grasp> grasps = {
      topDown({0.1, 0.1, 0.045}, Eigen::Vector3d::UnitX(), 0.9),
      topDown({0.1, 0.1, 0.012}, Eigen::Vector3d::UnitX(), 0.8)};
  GraspScreeningParams plain;
  GraspScreen screen(panda(), plain);
  screen.setScene(target.cast<double>(), 0.0, kCamera);
  ScreenedGrasp s = screen.first(grasps, target, true);
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.index, 0u);  // nothing but collisions checked: the most confident one
  EXPECT_NEAR((s.grasp.pose * Eigen::Vector3d(0, 0, panda().tcpDepth())).z(), 0.045, 1e-9);

  GraspScreeningParams p;
  p.approach_push = 0.01;
  p.min_pad_depth = 0.008;
  GraspScreen strict(panda(), p);
  strict.setScene(target.cast<double>(), 0.0, kCamera);
  s = strict.first(grasps, target, true);
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.index, 1u);  // pushed 1 cm the first still has its pads above 0.022
  // The low one is not pushed: 5 mm deeper its fingertips would be in the table.
  EXPECT_NEAR((s.grasp.pose * Eigen::Vector3d(0, 0, panda().tcpDepth())).z(), 0.012, 1e-9);
  // Relaxed (no pad test): the first, 1 cm deeper than proposed.
  s = strict.first(grasps, target, false);
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.index, 0u);
  EXPECT_TRUE(s.relaxed);
  EXPECT_NEAR((s.grasp.pose * Eigen::Vector3d(0, 0, panda().tcpDepth())).z(), 0.035, 1e-9);
  // select(): with only the high grasp the strict pass finds nothing, the relaxed one does.
  const std::vector<core::Grasp> high_only = {grasps[0]};
  int calls = 0;
  s = strict.select(
      1,
      [&](std::size_t) {
        ++calls;
        return high_only;
      },
      [&](std::size_t) -> const Eigen::Matrix3Xf& { return target; }, false);
  ASSERT_TRUE(s.found);
  EXPECT_TRUE(s.relaxed);
  EXPECT_EQ(calls, 1);  // proposals are asked for once, not per pass
  EXPECT_EQ(strict.lastCandidates(), 1u);
}

TEST(GraspScreen, TheShadowOfANeighbourBlocksTheFingerBehindItUntilTheRelaxedPass) {
  const Eigen::Matrix3Xf target = puckTop();
  Eigen::Matrix3Xd obstacles(3, target.cols() + wall().cols());
  obstacles << target.cast<double>(), wall();
  // Closing along y: the near finger comes down at y ≈ 0.04 .. 0.06, 1.3 cm behind the wall.
  const std::vector<core::Grasp> grasps = {
      topDown({0.1, 0.1, 0.012}, Eigen::Vector3d::UnitY(), 0.8)};
  GraspScreeningParams p;
  GraspScreen visible_only(panda(), p);
  visible_only.setScene(obstacles, 0.0, kCamera);
  EXPECT_TRUE(visible_only.first(grasps, target, true).found);
  p.shadow_depth = 0.04;
  GraspScreen shadowed(panda(), p);
  shadowed.setScene(obstacles, 0.0, kCamera);
  EXPECT_FALSE(shadowed.first(grasps, target, true).found);
  EXPECT_TRUE(shadowed.first(grasps, target, false).found);
  // Seen from above the puck the wall hides nothing the finger needs.
  shadowed.setScene(obstacles, 0.0, Eigen::Vector3d(0.1, 0.1, 0.6));
  EXPECT_TRUE(shadowed.first(grasps, target, true).found);
}

TEST(GraspScreen, APassWithoutTheShadowKeepsThePadTestBeforeTheRelaxedOne) {
  const Eigen::Matrix3Xf target = puckTop();
  Eigen::Matrix3Xd obstacles(3, target.cols() + wall().cols());
  obstacles << target.cast<double>(), wall();
  // Both close along y behind the wall's shadow; the first rides 2.5 cm high (pads above the
  // pad-test height even pushed 1 cm), the second is low enough.
  const std::vector<core::Grasp> grasps = {
      topDown({0.1, 0.1, 0.045}, Eigen::Vector3d::UnitY(), 0.9),
      topDown({0.1, 0.1, 0.012}, Eigen::Vector3d::UnitY(), 0.8)};
  GraspScreeningParams p;
  p.shadow_depth = 0.04;
  p.approach_push = 0.01;
  p.min_pad_depth = 0.008;
  const auto select = [&](const GraspScreen& screen) {
    return screen.select(
        1, [&](std::size_t) { return grasps; },
        [&](std::size_t) -> const Eigen::Matrix3Xf& { return target; }, false);
  };
  GraspScreen two_passes(panda(), p);
  two_passes.setScene(obstacles, 0.0, kCamera);
  ScreenedGrasp s = select(two_passes);
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.pass, ScreenPass::kRelaxed);
  EXPECT_EQ(s.index, 0u);  // the relaxed pass takes the high one
  p.pass_without_shadow = true;
  GraspScreen three_passes(panda(), p);
  three_passes.setScene(obstacles, 0.0, kCamera);
  s = select(three_passes);
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.pass, ScreenPass::kWithoutShadow);
  EXPECT_FALSE(s.relaxed);
  EXPECT_EQ(s.index, 1u);
  // Nothing changes where the strict pass already finds one.
  three_passes.setScene(obstacles, 0.0, Eigen::Vector3d(0.1, 0.1, 0.6));
  s = select(three_passes);
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.pass, ScreenPass::kStrict);
  EXPECT_EQ(s.index, 1u);
}

TEST(GraspScreen, BestOverTargetsTakesTheMostConfidentPassingGrasp) {
  const Eigen::Matrix3Xf a = puckTop();
  const Eigen::Matrix3Xf b = (puckTop().colwise() + Eigen::Vector3f(0.0f, 0.15f, 0.0f)).eval();
  Eigen::Matrix3Xd obstacles(3, a.cols() + b.cols());
  obstacles << a.cast<double>(), b.cast<double>();
  const std::vector<std::vector<core::Grasp>> proposals = {
      {topDown({0.1, 0.1, 0.012}, Eigen::Vector3d::UnitX(), 0.6)},
      {topDown({0.1, 0.25, 0.012}, Eigen::Vector3d::UnitX(), 0.9)}};
  const std::vector<const Eigen::Matrix3Xf*> points = {&a, &b};
  GraspScreen screen(panda(), GraspScreeningParams{});
  screen.setScene(obstacles, 0.0, kCamera);
  const auto propose = [&](std::size_t t) { return proposals[t]; };
  const auto cloud = [&](std::size_t t) -> const Eigen::Matrix3Xf& { return *points[t]; };
  const ScreenedGrasp first = screen.select(2, propose, cloud, false);
  ASSERT_TRUE(first.found);
  EXPECT_EQ(first.target, 0u);
  EXPECT_EQ(screen.lastProposalCalls(), 1u);  // the second target was never asked
  const ScreenedGrasp best = screen.select(2, propose, cloud, true);
  ASSERT_TRUE(best.found);
  EXPECT_EQ(best.target, 1u);
  EXPECT_DOUBLE_EQ(best.grasp.confidence, 0.9);
}

TEST(GraspScreen, SkipsGraspsNearOneThatFailedUntilTheFailuresAreCleared) {
  const Eigen::Matrix3Xf target = puckTop();
  // The best grasp, the same one 1 cm over and rolled 90° about the approach (still within the
  // memory), and one 3 cm away.
  const std::vector<core::Grasp> grasps = {
      topDown({0.1, 0.1, 0.012}, Eigen::Vector3d::UnitX(), 0.9),
      topDown({0.11, 0.1, 0.012}, Eigen::Vector3d::UnitY(), 0.85),
      topDown({0.1, 0.07, 0.012}, Eigen::Vector3d::UnitX(), 0.8)};
  GraspScreeningParams p;
  p.failed_grasp_radius = 0.02;
  GraspScreen screen(panda(), p);
  screen.setScene(target.cast<double>(), 0.0, kCamera);
  ASSERT_EQ(screen.first(grasps, target, true).index, 0u);
  screen.rememberFailure(grasps[0]);
  EXPECT_EQ(screen.numFailures(), 1u);
  EXPECT_TRUE(screen.nearFailure(grasps[1]));
  ScreenedGrasp s = screen.first(grasps, target, true);
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.index, 2u);
  EXPECT_EQ(screen.first(grasps, target, false).index, 2u);  // the relaxed pass remembers too
  // A grasp from the side at the same TCP is another grasp.
  core::Grasp side = grasps[0];
  side.pose = Eigen::Translation3d(side.pose * Eigen::Vector3d(0, 0, panda().tcpDepth())) *
              Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()) *
              Eigen::Translation3d(0, 0, -panda().tcpDepth());
  EXPECT_FALSE(screen.nearFailure(side));
  // setScene() keeps the memory (a new image of the same round); clearFailures() drops it.
  screen.setScene(target.cast<double>(), 0.0, kCamera);
  EXPECT_EQ(screen.first(grasps, target, true).index, 2u);
  screen.clearFailures();
  EXPECT_EQ(screen.first(grasps, target, true).index, 0u);
  // Off by default.
  GraspScreen forgetful(panda(), GraspScreeningParams{});
  forgetful.setScene(target.cast<double>(), 0.0, kCamera);
  forgetful.rememberFailure(grasps[0]);
  EXPECT_EQ(forgetful.first(grasps, target, true).index, 0u);
  core::Grasp broken = grasps[0];
  broken.pose.translation().x() = std::nan("");
  EXPECT_THROW(screen.rememberFailure(broken), std::invalid_argument);
}

TEST(GraspScreen, TriesObjectsWithAFailedGraspLast) {
  const Eigen::Matrix3Xf a = puckTop();
  const Eigen::Matrix3Xf b = (puckTop().colwise() + Eigen::Vector3f(0.0f, 0.15f, 0.0f)).eval();
  const std::vector<const Eigen::Matrix3Xf*> clouds = {&a, &b};
  const auto cloud = [&](std::size_t t) -> const Eigen::Matrix3Xf& { return *clouds[t]; };
  GraspScreeningParams p;
  p.failed_target_distance = 0.02;
  GraspScreen screen(panda(), p);
  EXPECT_EQ(screen.retryOrder(2, cloud), (std::vector<std::size_t>{0, 1}));
  // A failed grasp on a (TCP 1.8 cm under its top): a goes last, b is untouched.
  screen.rememberFailure(topDown({0.1, 0.1, 0.012}, Eigen::Vector3d::UnitX(), 0.9));
  EXPECT_TRUE(screen.failedOn(a));
  EXPECT_FALSE(screen.failedOn(b));
  EXPECT_EQ(screen.retryOrder(2, cloud), (std::vector<std::size_t>{1, 0}));
  screen.clearFailures();
  EXPECT_EQ(screen.retryOrder(2, cloud), (std::vector<std::size_t>{0, 1}));
  // Off (distance 0): the order is kept whatever failed.
  GraspScreen keep(panda(), GraspScreeningParams{});
  keep.rememberFailure(topDown({0.1, 0.1, 0.012}, Eigen::Vector3d::UnitX(), 0.9));
  EXPECT_FALSE(keep.failedOn(a));
  EXPECT_EQ(keep.retryOrder(2, cloud), (std::vector<std::size_t>{0, 1}));
}

TEST(PadsReachBelow, RejectsAGraspThatIsHighOrRolledOverALowObject) {
  // A top-down Panda grasp over a 3 cm puck (top at z = 0.03, test height 0.022): with the TCP
  // 1 cm up, both pads (18.5 mm long, tips 9.5 mm past the TCP; the finger body starts 9 mm
  // above the TCP) lie below 0.022; 2.5 cm up they do not; rolled 15 degrees in the closing
  // plane, one finger rises above it.
  const core::GripperModel& gripper = panda();
  const double opening = gripper.maxOpening();
  const auto topDown = [&](double tcp_z, double roll) {
    core::Grasp g;
    Eigen::Matrix3d r;
    r.col(2) = -Eigen::Vector3d::UnitZ();
    r.col(0) = Eigen::Vector3d::UnitX();
    r.col(1) = r.col(2).cross(r.col(0));
    g.pose.linear() = Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitY()) * r;
    g.pose.translation() =
        Eigen::Vector3d(0.1, 0.1, tcp_z) - gripper.tcpDepth() * g.pose.linear().col(2);
    g.width = opening;
    return g;
  };
  EXPECT_TRUE(padsReachBelow(gripper, topDown(0.010, 0.0), opening, 0.022));
  EXPECT_FALSE(padsReachBelow(gripper, topDown(0.025, 0.0), opening, 0.022));
  EXPECT_FALSE(padsReachBelow(gripper, topDown(0.010, 15.0 * M_PI / 180.0), opening, 0.022));
  EXPECT_FALSE(padsReachBelow(gripper, topDown(0.010, -15.0 * M_PI / 180.0), opening, 0.022));
  EXPECT_TRUE(padsReachBelow(gripper, topDown(0.010, 15.0 * M_PI / 180.0), opening, 0.035));
}

TEST(GraspScreen, RejectsBadParamsAndScenes) {
  GraspScreeningParams p;
  p.approach_push_step = 0.0;
  EXPECT_THROW(GraspScreen(panda(), p), std::invalid_argument);
  p = {};
  p.min_pad_depth = -0.01;
  EXPECT_THROW(GraspScreen(panda(), p), std::invalid_argument);
  p = {};
  p.shadow_depth = 2.0;
  EXPECT_THROW(GraspScreen(panda(), p), std::invalid_argument);
  p = {};
  p.failed_grasp_radius = -0.01;
  EXPECT_THROW(GraspScreen(panda(), p), std::invalid_argument);
  p = {};
  p.failed_grasp_angle = 4.0;
  EXPECT_THROW(GraspScreen(panda(), p), std::invalid_argument);
  GraspScreen screen(panda(), GraspScreeningParams{});
  EXPECT_THROW(screen.setScene(Eigen::Matrix3Xd(3, 0), std::nan(""), kCamera),
               std::invalid_argument);
  EXPECT_FALSE(screen.first({}, puckTop(), true).found);
}

/// A grasp approaching horizontally along +y with its TCP at `tcp`, closing along x.
core::Grasp fromFront(const Eigen::Vector3d& tcp, double width, double confidence) {
  core::Grasp g;
  Eigen::Matrix3d r;
  r.col(2) = Eigen::Vector3d::UnitY();
  r.col(0) = Eigen::Vector3d::UnitX();
  r.col(1) = r.col(2).cross(r.col(0));
  g.pose.linear() = r;
  g.pose.translation() = tcp - panda().tcpDepth() * r.col(2);
  g.width = width;
  g.confidence = confidence;
  return g;
}

TEST(GraspScreen, TopDownGraspsFirstWinsOverAMoreConfidentSideGrasp) {
  const Eigen::Matrix3Xf target = puckTop();
  // Nothing to collide with (the table far below): only the order decides.
  const std::vector<core::Grasp> grasps = {
      fromFront({0.1, 0.1, 0.03}, 0.05, 0.9),
      topDown({0.1, 0.1, 0.03}, Eigen::Vector3d::UnitX(), 0.6)};
  const auto pick = [&](const GraspScreeningParams& p) {
    GraspScreen screen(panda(), p);
    screen.setScene(Eigen::Matrix3Xd(3, 0), -1.0, kCamera);
    return screen.select(
        1, [&](std::size_t) { return grasps; },
        [&](std::size_t) -> const Eigen::Matrix3Xf& { return target; }, false);
  };
  GraspScreeningParams p;
  ScreenedGrasp s = pick(p);
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.index, 0u);
  EXPECT_FALSE(s.top_down);
  p.top_down_first = 45.0 * M_PI / 180.0;
  s = pick(p);
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.index, 1u);
  EXPECT_TRUE(s.top_down);
  // Without a top-down grasp the side one is still taken, after the top-down step.
  const std::vector<core::Grasp> side_only = {grasps[0]};
  GraspScreen screen(panda(), p);
  screen.setScene(Eigen::Matrix3Xd(3, 0), -1.0, kCamera);
  s = screen.select(
      1, [&](std::size_t) { return side_only; },
      [&](std::size_t) -> const Eigen::Matrix3Xf& { return target; }, false);
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.index, 0u);
  EXPECT_FALSE(s.top_down);
}

TEST(GraspScreen, TopDownFirstPerTargetKeepsTheTargetOrder) {
  // Target 0 (first in order) has only a side grasp, target 1 a top-down one.
  const Eigen::Matrix3Xf target = puckTop();
  const std::vector<std::vector<core::Grasp>> proposals = {
      {fromFront({0.1, 0.1, 0.03}, 0.05, 0.9)},
      {topDown({0.1, 0.1, 0.03}, Eigen::Vector3d::UnitX(), 0.6)}};
  const auto pick = [&](bool per_target) {
    GraspScreeningParams p;
    p.top_down_first = 45.0 * M_PI / 180.0;
    p.top_down_first_per_target = per_target;
    GraspScreen screen(panda(), p);
    screen.setScene(Eigen::Matrix3Xd(3, 0), -1.0, kCamera);
    return screen.select(
        2, [&](std::size_t t) { return proposals[t]; },
        [&](std::size_t) -> const Eigen::Matrix3Xf& { return target; }, false);
  };
  ScreenedGrasp s = pick(false);
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.target, 1u);  // over the scene: any top-down grasp before a side one
  EXPECT_TRUE(s.top_down);
  s = pick(true);
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.target, 0u);  // per target: the first target's side grasp, its best
  EXPECT_FALSE(s.top_down);
}

TEST(GraspScreen, FillingBelowTheTargetStopsFingersSentThroughItsHiddenBody) {
  // Only the top of a tall box is seen: 5 cm square at z = 0.07. A side grasp 3 cm below that
  // top, 3 cm open, would slide its fingers into the box's unseen body.
  std::vector<Eigen::Vector3f> top;
  for (float x = 0.075f; x <= 0.125f; x += 0.0025f)
    for (float y = 0.075f; y <= 0.125f; y += 0.0025f) top.emplace_back(x, y, 0.07f);
  Eigen::Matrix3Xf target(3, static_cast<Eigen::Index>(top.size()));
  for (std::size_t i = 0; i < top.size(); ++i) target.col(static_cast<Eigen::Index>(i)) = top[i];
  const std::vector<core::Grasp> grasps = {fromFront({0.1, 0.09, 0.04}, 0.02, 0.8)};
  GraspScreeningParams p;
  p.open_fully = false;
  p.open_margin = 0.01;
  GraspScreen visible_only(panda(), p);
  visible_only.setScene(target.cast<double>(), 0.0, kCamera);
  EXPECT_TRUE(visible_only.first(grasps, target, true).found);
  p.fill_below_target = true;
  GraspScreen filled(panda(), p);
  filled.setScene(target.cast<double>(), 0.0, kCamera);
  EXPECT_FALSE(filled.first(grasps, target, true).found);
  EXPECT_FALSE(filled.first(grasps, target, false).found);  // the relaxed pass fills too
  // A top-down grasp across the whole box does not enter the column.
  const std::vector<core::Grasp> across = {
      topDown({0.1, 0.1, 0.055}, Eigen::Vector3d::UnitX(), 0.8)};
  p.open_fully = true;
  GraspScreen open(panda(), p);
  open.setScene(target.cast<double>(), 0.0, kCamera);
  EXPECT_TRUE(open.first(across, target, true).found);
}

/// A real mesh lying on the table as the benchmark's side camera sees it: the mesh placed with
/// `world_from_mesh` (then moved so that it rests on z = 0 around (0.15, 0.15)), rendered from
/// the GIGA side view of the 30 cm workspace and back-projected (its visible points only).
/// The finite columns of a back-projected image (the perception's clusters hold no NaN).
Eigen::Matrix3Xf finitePoints(const Eigen::Matrix3Xf& cloud) {
  Eigen::Matrix3Xf out(3, cloud.cols());
  Eigen::Index n = 0;
  for (Eigen::Index i = 0; i < cloud.cols(); ++i)
    if (cloud.col(i).allFinite()) out.col(n++) = cloud.col(i);
  out.conservativeResize(3, n);
  return out;
}

struct ObservedMesh {
  core::Mesh placed;        ///< world frame
  Eigen::Matrix3Xf points;  ///< what the camera sees of it
  Eigen::Vector3d camera;
};

ObservedMesh observeMesh(const std::string& file, const Eigen::Isometry3d& world_from_mesh) {
  ObservedMesh o;
  const core::Mesh mesh = core::Mesh::load(file).transformed(world_from_mesh);
  const Eigen::Vector3d lo = mesh.vertices().rowwise().minCoeff();
  const Eigen::Vector3d hi = mesh.vertices().rowwise().maxCoeff();
  Eigen::Isometry3d move = Eigen::Isometry3d::Identity();
  move.translation() =
      Eigen::Vector3d(0.15 - 0.5 * (lo.x() + hi.x()), 0.15 - 0.5 * (lo.y() + hi.y()), -lo.z());
  o.placed = mesh.transformed(move);
  const Eigen::Isometry3d camera_from_world =
      sim::SphereViewpoint::gigaSideView(Eigen::Vector3d::Zero(), 0.3).cameraFromWorld();
  const Eigen::Isometry3f world_from_camera = camera_from_world.inverse().cast<float>();
  o.camera = world_from_camera.translation().cast<double>();
  const sim::CameraIntrinsics intrinsics;
  sim::DepthRenderer renderer(intrinsics);
  cv::Mat depth, mask;
  renderer.render(
      {sim::SceneMesh{1, Eigen::Isometry3d::Identity(), o.placed.vertices(), o.placed.triangles()},
       sim::makePlane(0)},
      camera_from_world, depth, &mask);
  depth.setTo(std::numeric_limits<float>::quiet_NaN(), mask != 1);
  Eigen::Matrix3Xf cloud;
  perception::DepthToCloud(intrinsics).convert(depth, cloud, &world_from_camera);
  o.points = finitePoints(cloud);
  return o;
}

TEST(GraspScreen, TooFewTargetPointsBetweenThePadsIsAnAirClose) {
  // The YCB scissors lying flat (2 cm high at the handles, their blades a few millimetres).
  const ObservedMesh scissors =
      observeMesh(std::string(GRASPLDM_SHARED_DIR) + "/data/ycb_dev/YcbScissors.obj",
                  Eigen::Isometry3d::Identity());
  ASSERT_GT(scissors.points.cols(), 300);
  const Eigen::Vector3d lo = scissors.placed.vertices().rowwise().minCoeff();
  const Eigen::Vector3d hi = scissors.placed.vertices().rowwise().maxCoeff();
  const Eigen::Matrix3Xf mesh_points = scissors.placed.vertices().cast<float>();
  const double open = panda().maxOpening();
  // Top-down, closing across the scissors (y), TCP 12 mm above the table: over their middle,
  // and 2 cm past the end of the blades, where the pads close on nothing.
  const double mid_x = 0.5 * (lo.x() + hi.x());
  const core::Grasp on = topDown({mid_x, 0.15, 0.012}, Eigen::Vector3d::UnitY(), 0.7);
  const core::Grasp past = topDown({hi.x() + 0.02, 0.15, 0.012}, Eigen::Vector3d::UnitY(), 0.9);
  // The truth from the mesh's vertices, and what the camera saw.
  EXPECT_GT(padContact(panda(), on, open, mesh_points).points, 0);
  EXPECT_EQ(padContact(panda(), past, open, mesh_points).points, 0);
  const int seen_on = padContact(panda(), on, open, scissors.points).points;
  EXPECT_GE(seen_on, 20);
  EXPECT_EQ(padContact(panda(), past, open, scissors.points).points, 0);
  // The more confident grasp past the tip passes every other check (nothing is in its way);
  // with the closing test the one over the scissors is taken, in every pass.
  GraspScreeningParams p;
  p.fill_below_target = true;
  const std::vector<core::Grasp> grasps = {past, on};
  GraspScreen plain(panda(), p);
  plain.setScene(scissors.points.cast<double>(), 0.0, scissors.camera);
  ScreenedGrasp s = plain.first(grasps, scissors.points, false);
  ASSERT_TRUE(s.found);
  EXPECT_EQ(s.index, 0u);
  p.min_closing_points = 10;
  GraspScreen closing(panda(), p);
  closing.setScene(scissors.points.cast<double>(), 0.0, scissors.camera);
  for (bool strict : {true, false}) {
    s = closing.first(grasps, scissors.points, strict);
    ASSERT_TRUE(s.found);
    EXPECT_EQ(s.index, 1u);
  }
  p.min_closing_points = seen_on + 1;
  GraspScreen too_many(panda(), p);
  too_many.setScene(scissors.points.cast<double>(), 0.0, scissors.camera);
  EXPECT_FALSE(too_many.first(grasps, scissors.points, false).found);
}

TEST(GraspScreen, TheContactTestOfASplitHalfCountsItsWholeCluster) {
  // The scissors' left half as the target (a split half), the grasp over the middle of the whole
  // scissors: its pads hold points of the right half only. Counted on the half, the contact
  // test (5 points, 15 mm) refuses it; counted on the whole cluster, as the planner does for
  // split halves, it passes.
  const ObservedMesh scissors =
      observeMesh(std::string(GRASPLDM_SHARED_DIR) + "/data/ycb_dev/YcbScissors.obj",
                  Eigen::Isometry3d::Identity());
  const Eigen::Vector3d lo = scissors.placed.vertices().rowwise().minCoeff();
  const Eigen::Vector3d hi = scissors.placed.vertices().rowwise().maxCoeff();
  const double mid_x = 0.5 * (lo.x() + hi.x());
  std::vector<Eigen::Index> left;
  for (Eigen::Index i = 0; i < scissors.points.cols(); ++i) {
    if (scissors.points(0, i) < mid_x - 0.015) left.push_back(i);
  }
  ASSERT_GT(left.size(), 100u);
  Eigen::Matrix3Xf half(3, static_cast<Eigen::Index>(left.size()));
  for (std::size_t k = 0; k < left.size(); ++k)
    half.col(static_cast<Eigen::Index>(k)) = scissors.points.col(left[k]);
  const core::Grasp over_middle = topDown({mid_x, 0.15, 0.012}, Eigen::Vector3d::UnitY(), 0.8);
  const double open = panda().maxOpening();
  EXPECT_EQ(padContact(panda(), over_middle, open, half).points, 0);
  EXPECT_GE(padContact(panda(), over_middle, open, scissors.points).points, 5);

  GraspScreeningParams p;
  p.min_closing_points = 5;
  p.min_contact_depth = 0.015;
  GraspScreen screen(panda(), p);
  screen.setScene(scissors.points.cast<double>(), 0.0, scissors.camera);
  const auto proposals = [&](std::size_t) { return std::vector<core::Grasp>{over_middle}; };
  const auto on_half = [&](std::size_t) -> const Eigen::Matrix3Xf& { return half; };
  const auto on_whole = [&](std::size_t) -> const Eigen::Matrix3Xf& { return scissors.points; };
  EXPECT_FALSE(screen.select(1, proposals, on_half, false).found);
  const ScreenedGrasp s = screen.select(1, proposals, on_half, false, on_whole);
  ASSERT_TRUE(s.found);
  // The grasp itself, at most pushed along its approach.
  EXPECT_LE((s.grasp.pose.translation() - over_middle.pose.translation()).norm(),
            p.approach_push + 1e-9);
}

TEST(SplitTarget, TwoTouchingYcbObjectsSegmentedAsOneComeApart) {
  // The soup can and the mustard bottle standing side by side across the view, 2 mm apart: a
  // pile's segmentation gives them as one cluster. Each half of the split is one object.
  const std::string dir = std::string(GRASPLDM_SHARED_DIR) + "/data/ycb_dev/";
  const auto standing = [](const std::string& file, double x) {
    const core::Mesh m = core::Mesh::load(file);
    const Eigen::Vector3d lo = m.vertices().rowwise().minCoeff();
    const Eigen::Vector3d hi = m.vertices().rowwise().maxCoeff();
    Eigen::Isometry3d move = Eigen::Isometry3d::Identity();
    move.translation() = Eigen::Vector3d(x - lo.x(), 0.15 - 0.5 * (lo.y() + hi.y()), -lo.z());
    return m.transformed(move);
  };
  const core::Mesh can = standing(dir + "YcbTomatoSoupCan.obj", 0.08);
  const double can_right = can.vertices().row(0).maxCoeff();
  const core::Mesh bottle = standing(dir + "YcbMustardBottle.obj", can_right + 0.002);
  const Eigen::Isometry3d camera_from_world =
      sim::SphereViewpoint::gigaSideView(Eigen::Vector3d::Zero(), 0.3).cameraFromWorld();
  const Eigen::Isometry3f world_from_camera = camera_from_world.inverse().cast<float>();
  const sim::CameraIntrinsics intrinsics;
  sim::DepthRenderer renderer(intrinsics);
  cv::Mat depth, mask;
  renderer.render(
      {sim::SceneMesh{1, Eigen::Isometry3d::Identity(), can.vertices(), can.triangles()},
       sim::SceneMesh{2, Eigen::Isometry3d::Identity(), bottle.vertices(), bottle.triangles()},
       sim::makePlane(0)},
      camera_from_world, depth, &mask);
  Eigen::Matrix3Xf seen[2];
  for (int id = 1; id <= 2; ++id) {
    cv::Mat only = depth.clone();
    only.setTo(std::numeric_limits<float>::quiet_NaN(), mask != id);
    Eigen::Matrix3Xf cloud;
    perception::DepthToCloud(intrinsics).convert(only, cloud, &world_from_camera);
    seen[id - 1] = finitePoints(cloud);
    ASSERT_GT(seen[id - 1].cols(), 300) << id;
  }
  PickTarget merged;
  merged.id = 7;
  merged.label = "two objects";
  merged.points.resize(3, seen[0].cols() + seen[1].cols());
  merged.points << seen[0], seen[1];
  merged.top = merged.points.row(2).maxCoeff();
  const std::array<PickTarget, 2> parts = splitTarget(merged);
  ASSERT_EQ(parts[0].points.cols() + parts[1].points.cols(), merged.points.cols());
  // A point is the can's when it lies left of the gap between the two meshes.
  const float gap_x = static_cast<float>(can_right + 0.001);
  int can_side = -1;
  for (int h = 0; h < 2; ++h) {
    const Eigen::Matrix3Xf& p = parts[static_cast<std::size_t>(h)].points;
    const int left = static_cast<int>((p.row(0).array() < gap_x).count());
    const double majority =
        std::max(left, static_cast<int>(p.cols()) - left) / static_cast<double>(p.cols());
    EXPECT_GE(majority, 0.98) << "half " << h;
    if (left * 2 > p.cols()) can_side = h;
    EXPECT_EQ(parts[static_cast<std::size_t>(h)].id, 7);
    EXPECT_FLOAT_EQ(static_cast<float>(parts[static_cast<std::size_t>(h)].top),
                    p.row(2).maxCoeff());
  }
  ASSERT_GE(can_side, 0);
  // The bottle (19 cm) is the taller half; the can's half tops out at the can (10 cm).
  EXPECT_LT(parts[static_cast<std::size_t>(can_side)].top, 0.11);
  EXPECT_GT(parts[static_cast<std::size_t>(1 - can_side)].top, 0.18);
}

}  // namespace
}  // namespace graspldm_ros::clutter

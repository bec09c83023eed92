// Known-answer tests for the analytic grasp quality library: contacts on a box and a sphere,
// the wrench space of hand-made wrench sets, and the invariances the metrics must have.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "graspldm_ros/quality/contacts.h"
#include "graspldm_ros/quality/grasp_quality.h"
#include "graspldm_ros/core/mesh.h"
#include "graspldm_ros/quality/grasp_wrench_space.h"
#include "quality_test_meshes.h"

// The Mug example path; without the build's definition, shared/ beside the repository this
// file really lives in (the workspace links to it).
#ifndef GRASPLDM_SHARED_DIR
#define GRASPLDM_SHARED_DIR                                                                       \
  (std::filesystem::weakly_canonical(__FILE__).parent_path().parent_path().parent_path() / ".." / \
   "shared")                                                                                      \
      .lexically_normal()                                                                         \
      .string()
#endif
#include "../support/acronym_example.h"

namespace graspldm_ros::quality {
namespace {

using test::makeBox;
using test::makeIcosphere;
using test::scrambleOrientation;
using test::TestMesh;

constexpr double kTcp = 0.1034;
const double kPi = std::acos(-1.0);

/// Grasp pose whose TCP (the point between the pads) is at `tcp`, with rotation `rot`.
Eigen::Isometry3d graspAt(const Eigen::Vector3d& tcp,
                          const Eigen::Matrix3d& rot = Eigen::Matrix3d::Identity()) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rot;
  pose.translation() = tcp - rot.col(2) * kTcp;
  return pose;
}

Eigen::Matrix3d randomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

double rhoOf(const TestMesh& m) { return torqueScale(m.vertices, Eigen::Vector3d::Zero()); }

// ---------------------------------------------------------------------------------------------
// Box 40 × 60 × 80 mm at the origin, grasped through its centre along x.

class BoxGrasp : public ::testing::Test {
 protected:
  TestMesh box = makeBox(Eigen::Vector3d(0.02, 0.03, 0.04));
  ContactFinder finder{box.vertices, box.triangles};
  double rho = rhoOf(box);
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
};

TEST_F(BoxGrasp, CentredGraspFindsBothFacesAndIsInForceClosure) {
  const GraspQuality q = evaluateGraspQuality(finder, graspAt(com), 0.08, com, rho);
  ASSERT_TRUE(q.contacts_found);
  const FingerContact& f0 = q.contacts.fingers[0];
  const FingerContact& f1 = q.contacts.fingers[1];
  EXPECT_NEAR(f0.position.x(), 0.02, 1e-12);
  EXPECT_NEAR(f1.position.x(), -0.02, 1e-12);
  EXPECT_NEAR(f0.position.y(), 0.0, 1e-12);  // patch centroid, not a corner ray
  EXPECT_NEAR(f0.position.z(), 0.0, 1e-12);
  EXPECT_EQ(f0.patch_rays, 25);  // the whole pad touches the flat face
  EXPECT_TRUE(f0.normal.isApprox(Eigen::Vector3d(-1, 0, 0), 1e-12));  // inward
  EXPECT_TRUE(f1.normal.isApprox(Eigen::Vector3d(1, 0, 0), 1e-12));
  EXPECT_NEAR(f0.travel, 0.02, 1e-12);
  EXPECT_NEAR(f1.travel, 0.02, 1e-12);
  EXPECT_NEAR(q.contacts.closed_width, 0.04, 1e-12);
  EXPECT_TRUE(q.antipodal);
  EXPECT_NEAR(q.antipodal_angles[0], 0.0, 1e-12);
  EXPECT_NEAR(q.antipodal_angles[1], 0.0, 1e-12);
  EXPECT_TRUE(q.force_closure);
  EXPECT_GT(q.epsilon, 0.0);
  EXPECT_GT(q.volume, 0.0);
  EXPECT_FALSE(q.wrench_space.degenerate);
  EXPECT_NEAR(q.distance_to_center, 0.0, 1e-12);
}

TEST_F(BoxGrasp, InconsistentWindingGivesTheSameContacts) {
  const TestMesh scrambled = scrambleOrientation(box);
  const ContactFinder other(scrambled.vertices, scrambled.triangles);
  const GraspQuality a = evaluateGraspQuality(finder, graspAt(com), 0.08, com, rho);
  const GraspQuality b = evaluateGraspQuality(other, graspAt(com), 0.08, com, rho);
  ASSERT_TRUE(b.contacts_found);
  for (int f = 0; f < 2; ++f) {
    EXPECT_TRUE(b.contacts.fingers[f].normal.isApprox(a.contacts.fingers[f].normal, 1e-12));
    EXPECT_TRUE(b.contacts.fingers[f].position.isApprox(a.contacts.fingers[f].position, 1e-12));
  }
  EXPECT_NEAR(b.epsilon, a.epsilon, 1e-12);
}

TEST_F(BoxGrasp, OffCentreGraspHasThatDistanceAndSmallerEpsilon) {
  const GraspQuality centred = evaluateGraspQuality(finder, graspAt(com), 0.08, com, rho);
  for (const Eigen::Vector3d& offset : {Eigen::Vector3d(0, 0.012, 0), Eigen::Vector3d(0, 0, 0.015),
                                        Eigen::Vector3d(0, 0.01, -0.01)}) {
    SCOPED_TRACE("offset " + std::to_string(offset.y()) + ", " + std::to_string(offset.z()));
    const GraspQuality q = evaluateGraspQuality(finder, graspAt(offset), 0.08, com, rho);
    ASSERT_TRUE(q.contacts_found);
    EXPECT_NEAR(q.distance_to_center, offset.norm(), 1e-12);
    EXPECT_TRUE(q.antipodal);
    EXPECT_TRUE(q.force_closure);
    EXPECT_LT(q.epsilon, centred.epsilon);
  }
  // Sliding along the closing axis changes nothing: the contacts stay on the faces.
  const GraspQuality slid = evaluateGraspQuality(finder, graspAt({0.01, 0, 0}), 0.08, com, rho);
  EXPECT_NEAR(slid.epsilon, centred.epsilon, 1e-12);
  EXPECT_NEAR(slid.contacts.fingers[0].travel, 0.03, 1e-12);  // from x = +0.05
  EXPECT_NEAR(slid.contacts.fingers[1].travel, 0.01, 1e-12);  // from x = −0.03
}

TEST_F(BoxGrasp, ZeroFrictionIsNeverForceClosureAndPrintsNothing) {
  QualityParams params;
  params.friction = 0.0;
  testing::internal::CaptureStderr();
  testing::internal::CaptureStdout();
  const GraspQuality q = evaluateGraspQuality(finder, graspAt(com), 0.08, com, rho, params);
  params.soft_contact_radius = 0.0;  // hard contacts as well
  const GraspQuality hard = evaluateGraspQuality(finder, graspAt(com), 0.08, com, rho, params);
  const std::string err = testing::internal::GetCapturedStderr();
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(err, "");
  EXPECT_EQ(out, "");
  for (const GraspQuality* g : {&q, &hard}) {
    EXPECT_TRUE(g->contacts_found);
    EXPECT_TRUE(g->antipodal);  // exactly antipodal: passes even at μ = 0
    EXPECT_FALSE(g->force_closure);
    EXPECT_EQ(g->epsilon, 0.0);
    EXPECT_EQ(g->volume, 0.0);
    EXPECT_TRUE(g->wrench_space.degenerate);
    EXPECT_LT(g->wrench_space.rank, 6);
    EXPECT_FALSE(g->wrench_space.note.empty());
  }
}

TEST_F(BoxGrasp, HardPointContactsAreNotForceClosureInSixD) {
  // Two point contacts cannot resist a twist about the line through them.
  QualityParams params;
  params.soft_contact_radius = 0.0;
  const GraspQuality q = evaluateGraspQuality(finder, graspAt(com), 0.08, com, rho, params);
  EXPECT_TRUE(q.contacts_found);
  EXPECT_FALSE(q.force_closure);
  EXPECT_EQ(q.wrench_space.rank, 5);
}

TEST_F(BoxGrasp, MoreFrictionGivesLargerEpsilon) {
  double previous = 0.0;
  for (double mu : {0.2, 0.5, 1.0}) {
    QualityParams params;
    params.friction = mu;
    const GraspQuality q = evaluateGraspQuality(finder, graspAt(com), 0.08, com, rho, params);
    EXPECT_TRUE(q.force_closure);
    EXPECT_GT(q.epsilon, previous) << "mu " << mu;
    previous = q.epsilon;
  }
}

TEST_F(BoxGrasp, MissingTheObjectFindsNoContacts) {
  const GraspQuality q = evaluateGraspQuality(finder, graspAt({0, 0.2, 0}), 0.08, com, rho);
  EXPECT_FALSE(q.contacts_found);
  EXPECT_EQ(q.contacts.fingers[0].status, FingerStatus::kNoHit);
  EXPECT_EQ(q.contacts.fingers[1].status, FingerStatus::kNoHit);
  EXPECT_FALSE(q.antipodal);
  EXPECT_FALSE(q.force_closure);
  EXPECT_EQ(q.epsilon, 0.0);
  EXPECT_TRUE(std::isnan(q.distance_to_center));
  EXPECT_EQ(q.contacts.closed_width, 0.0);
  // Just past the edge of the pad: the pad (±8.75 mm) misses the face (|y| ≤ 30 mm).
  EXPECT_FALSE(
      evaluateGraspQuality(finder, graspAt({0, 0.0388, 0}), 0.08, com, rho).contacts_found);
  EXPECT_TRUE(evaluateGraspQuality(finder, graspAt({0, 0.0386, 0}), 0.08, com, rho).contacts_found);
}

TEST_F(BoxGrasp, AsymmetricPlacementGivesUnequalTravel) {
  // Each pad sweeps the whole opening, so an object anywhere between the pads is found.
  const TestMesh cube = makeBox(Eigen::Vector3d(0.01, 0.01, 0.01));
  const ContactFinder small(cube.vertices, cube.triangles);
  // TCP 20 mm beside the cube along x, opening 80 mm: pads start at x = +0.06 and −0.02.
  const GraspQuality q = evaluateGraspQuality(small, graspAt({0.02, 0, 0}), 0.08, com, rho);
  ASSERT_TRUE(q.contacts_found);
  EXPECT_NEAR(q.contacts.fingers[0].travel, 0.05, 1e-12);
  EXPECT_NEAR(q.contacts.fingers[1].travel, 0.01, 1e-12);
  EXPECT_NEAR(q.contacts.closed_width, 0.02, 1e-12);
  // A cube outside the swept interval [−w/2, w/2] (both pads on one side of it) is not found.
  const GraspQuality beside = evaluateGraspQuality(small, graspAt({0.045, 0, 0}), 0.06, com, rho);
  EXPECT_FALSE(beside.contacts_found);
  EXPECT_EQ(beside.contacts.fingers[0].status, FingerStatus::kNoHit);
  EXPECT_EQ(beside.contacts.fingers[1].status, FingerStatus::kNoHit);
}

TEST_F(BoxGrasp, TooNarrowOpeningIsReportedAsStartingInside) {
  // The box is 40 mm along x: an opening of 30 mm puts both pads inside it.
  const GraspQuality q = evaluateGraspQuality(finder, graspAt(com), 0.03, com, rho);
  EXPECT_FALSE(q.contacts_found);
  EXPECT_TRUE(q.contacts.startsInside());
  EXPECT_EQ(q.contacts.fingers[0].status, FingerStatus::kStartsInside);
  EXPECT_EQ(q.contacts.fingers[1].status, FingerStatus::kStartsInside);
  EXPECT_FALSE(q.force_closure);
  EXPECT_EQ(q.contacts.closed_width, 0.0);

  // Off-centre: finger 0 starts inside the box, finger 1 outside (and would touch the far
  // face at x = −0.02). Without the parity test finger 0 would report the far face too.
  const GraspQuality off = evaluateGraspQuality(finder, graspAt({0.0, 0, 0}), 0.039, com, rho);
  EXPECT_FALSE(off.contacts_found);
  const GraspQuality side = evaluateGraspQuality(finder, graspAt({-0.005, 0, 0}), 0.04, com, rho);
  EXPECT_EQ(side.contacts.fingers[0].status, FingerStatus::kStartsInside);  // at x = +0.015
  EXPECT_EQ(side.contacts.fingers[1].status, FingerStatus::kContact);       // at x = −0.025
  EXPECT_FALSE(side.contacts_found);

  ContactParams no_parity;
  no_parity.reject_start_inside = false;
  const GraspContacts raw = finder.findContacts(graspAt({-0.005, 0, 0}), 0.04, no_parity);
  EXPECT_EQ(raw.fingers[0].status, FingerStatus::kContact);  // the wrong (far) face
  EXPECT_NEAR(raw.fingers[0].position.x(), -0.02, 1e-12);
}

TEST_F(BoxGrasp, TiltedGraspKeepsFaceNormals) {
  // Rotated 20° about the approach axis the pads meet the x faces at an angle: the inward
  // normals are still the face normals, and the angles follow from the contact positions.
  const Eigen::Matrix3d rot =
      Eigen::AngleAxisd(20.0 * kPi / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const GraspQuality q = evaluateGraspQuality(finder, graspAt(com, rot), 0.08, com, rho);
  ASSERT_TRUE(q.contacts_found);
  const FingerContact& f0 = q.contacts.fingers[0];
  const FingerContact& f1 = q.contacts.fingers[1];
  EXPECT_TRUE(f0.normal.isApprox(Eigen::Vector3d(-1, 0, 0), 1e-12));
  EXPECT_TRUE(f1.normal.isApprox(Eigen::Vector3d(1, 0, 0), 1e-12));
  EXPECT_NEAR(f0.position.x(), 0.02, 1e-12);
  EXPECT_NEAR(f1.position.x(), -0.02, 1e-12);
  const Eigen::Vector3d u = (f1.position - f0.position).normalized();
  EXPECT_NEAR(q.antipodal_angles[0], std::acos(f0.normal.dot(u)), 1e-9);
  EXPECT_NEAR(q.antipodal_angles[1], std::acos(-f1.normal.dot(u)), 1e-9);
  EXPECT_LT(f0.patch_rays, 25);  // the tilted face touches one edge of the pad first
}

TEST_F(BoxGrasp, GraspAxisModelTakesTheCentralRay) {
  // Same 20° yaw: the central ray through the TCP meets the x = ±0.02 faces at
  // y = ±0.02·tan 20°, so the contact line is the closing axis and the angles are exactly 20°.
  const double yaw = 20.0 * kPi / 180.0;
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  QualityParams params;
  params.contact.point_model = ContactPointModel::kGraspAxis;
  const GraspQuality q = evaluateGraspQuality(finder, graspAt(com, rot), 0.08, com, rho, params);
  ASSERT_TRUE(q.contacts_found);
  EXPECT_TRUE(q.contacts.fingers[0].on_axis);
  EXPECT_TRUE(q.contacts.fingers[0].position.isApprox(
      Eigen::Vector3d(0.02, 0.02 * std::tan(yaw), 0), 1e-12));
  EXPECT_TRUE(q.contacts.fingers[1].position.isApprox(
      Eigen::Vector3d(-0.02, -0.02 * std::tan(yaw), 0), 1e-12));
  EXPECT_NEAR(q.antipodal_angles[0], yaw, 1e-12);
  EXPECT_NEAR(q.antipodal_angles[1], yaw, 1e-12);
  EXPECT_TRUE(q.antipodal);  // atan 0.5 = 26.6°
  params.friction = 0.3;     // atan 0.3 = 16.7°
  EXPECT_FALSE(evaluateGraspQuality(finder, graspAt(com, rot), 0.08, com, rho, params).antipodal);
  // Travel is still the first touch of the pad (its corner), shorter than the central ray's.
  const double axis_travel = 0.04 - 0.02 / std::cos(yaw);
  EXPECT_LT(q.contacts.fingers[0].travel, axis_travel);

  // Even ray counts have no central ray in the grid: it is cast separately.
  params.contact.rays_y = params.contact.rays_z = 4;
  params.friction = 0.5;
  const GraspQuality even = evaluateGraspQuality(finder, graspAt(com, rot), 0.08, com, rho, params);
  EXPECT_TRUE(even.contacts.fingers[0].position.isApprox(q.contacts.fingers[0].position, 1e-12));

  // Central ray off the box (pad centre 5 mm beyond the y face, the pad edge still on it):
  // falls back to the first-touch patch.
  const GraspQuality edge =
      evaluateGraspQuality(finder, graspAt({0, 0.035, 0}), 0.08, com, rho, params);
  ASSERT_TRUE(edge.contacts_found);
  EXPECT_FALSE(edge.contacts.fingers[0].on_axis);
}

TEST_F(BoxGrasp, OpeningEqualToTheObjectTouchesWithZeroTravel) {
  const GraspContacts c = finder.findContacts(graspAt(com), 0.04);
  ASSERT_TRUE(c.found());
  EXPECT_EQ(c.fingers[0].travel, 0.0);
  EXPECT_NEAR(c.closed_width, 0.04, 1e-15);
  EXPECT_TRUE(finder.findContacts(graspAt(com), 0.04 - 1e-9).startsInside());
}

// ---------------------------------------------------------------------------------------------
// Icosphere, radius 30 mm, 5120 triangles.

class SphereGrasp : public ::testing::Test {
 protected:
  static constexpr double kRadius = 0.03;
  TestMesh sphere = makeIcosphere(4, kRadius);
  ContactFinder finder{sphere.vertices, sphere.triangles};
  double rho = rhoOf(sphere);
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
};

TEST_F(SphereGrasp, ContactsAtTheRadiusWithRadialNormals) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix3d rot = randomRotation(rng);
    const GraspQuality q = evaluateGraspQuality(finder, graspAt(com, rot), 0.08, com, rho);
    ASSERT_TRUE(q.contacts_found) << "trial " << trial;
    for (const FingerContact& f : q.contacts.fingers) {
      // The patch centroid sits slightly below the surface of the cap it covers.
      EXPECT_NEAR(f.position.norm(), kRadius, 4e-4);
      const double angle = std::acos(std::clamp(f.normal.dot(-f.position.normalized()), -1.0, 1.0));
      EXPECT_LT(angle, 3.0 * kPi / 180.0);  // inward = towards the centre (facet tolerance)
    }
    EXPECT_TRUE(q.antipodal);
    EXPECT_TRUE(q.force_closure);
    EXPECT_LT(q.distance_to_center, 1e-3);
  }
  // The BVH and a brute-force test agree on a plain ray.
  double t = 0.0;
  ASSERT_TRUE(
      finder.raycast(Eigen::Vector3d(0.1, 0.001, 0.002), Eigen::Vector3d(-1, 0, 0), 1.0, &t));
  EXPECT_NEAR(0.1 - t, std::sqrt(kRadius * kRadius - 0.001 * 0.001 - 0.002 * 0.002), 5e-5);
  EXPECT_FALSE(
      finder.raycast(Eigen::Vector3d(0.1, 0.001, 0.002), Eigen::Vector3d(1, 0, 0), 1.0, &t));
}

TEST_F(SphereGrasp, OpeningSmallerThanTheSphereStartsInside) {
  const GraspQuality q = evaluateGraspQuality(finder, graspAt(com), 0.05, com, rho);
  EXPECT_FALSE(q.contacts_found);
  EXPECT_TRUE(q.contacts.startsInside());
}

TEST_F(SphereGrasp, GraspNetScoreOfAPerfectGraspIsTheSmallestMu) {
  const GraspContacts c = finder.findContacts(graspAt(com), 0.08);
  const auto score = graspNetScore(c, graspAt(com), com, rho);
  ASSERT_TRUE(score.has_value());
  EXPECT_NEAR(*score, 0.2, 1e-12);
  const auto gws = graspNetScore(c, graspAt(com), com, rho, GraspNetTest::kWrenchSpace);
  ASSERT_TRUE(gws.has_value());
  EXPECT_NEAR(*gws, 0.2, 1e-12);
}

TEST(FastPath, SkippingTheHullForNonAntipodalGraspsKeepsForceClosureAndEpsilon) {
  const TestMesh box = makeBox(Eigen::Vector3d(0.01, 0.035, 0.02));
  const ContactFinder finder(box.vertices, box.triangles);
  const Eigen::Vector3d com = Eigen::Vector3d::Zero();
  const double rho = torqueScale(box.vertices, com);
  QualityParams fast;
  fast.hull_only_if_antipodal = true;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> jitter(-0.01, 0.01);
  int compared = 0, skipped = 0;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Isometry3d pose =
        graspAt({jitter(rng), jitter(rng), jitter(rng)}, randomRotation(rng));
    const GraspQuality full = evaluateGraspQuality(finder, pose, 0.08, com, rho);
    const GraspQuality quick = evaluateGraspQuality(finder, pose, 0.08, com, rho, fast);
    if (!full.contacts_found) continue;
    ++compared;
    EXPECT_EQ(quick.force_closure, full.force_closure);
    EXPECT_EQ(quick.epsilon, full.epsilon);
    if (full.force_closure) {
      EXPECT_TRUE(full.antipodal);  // the theorem the fast path relies on
    }
    if (!full.antipodal) ++skipped;
  }
  EXPECT_GT(compared, 100);
  EXPECT_GT(skipped, 50);
}

TEST(Threads, OneFinderServesSeveralThreads) {
  const TestMesh sphere = makeIcosphere(3, 0.03);
  const ContactFinder finder(sphere.vertices, sphere.triangles);
  const Eigen::Vector3d com = Eigen::Vector3d::Zero();
  const double rho = torqueScale(sphere.vertices, com);
  std::mt19937 rng(5);
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 64; ++i)
    poses.push_back(graspAt(Eigen::Vector3d::Zero(), randomRotation(rng)));
  std::vector<double> serial, parallel(poses.size());
  for (const auto& p : poses)
    serial.push_back(evaluateGraspQuality(finder, p, 0.08, com, rho).epsilon);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (std::size_t i = static_cast<std::size_t>(t); i < poses.size(); i += 4) {
        parallel[i] = evaluateGraspQuality(finder, poses[i], 0.08, com, rho).epsilon;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(parallel, serial);
}

// ---------------------------------------------------------------------------------------------
// Invariance: rotating and translating mesh, grasp and centre of mass together changes nothing.

TEST(Invariance, EpsilonIsInvariantToMovingTheWholeSetup) {
  const TestMesh box = makeBox(Eigen::Vector3d(0.02, 0.03, 0.04));
  const Eigen::Vector3d com(0.001, -0.002, 0.003);  // deliberately not the box centre
  // Rolled about the closing axis (the pads stay parallel to the faces) and tilted slightly,
  // off-centre: a generic grasp that is still in force closure.
  const Eigen::Matrix3d rot = (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitY()))
                                  .toRotationMatrix();
  const Eigen::Isometry3d grasp = graspAt({0.0, 0.008, -0.01}, rot);
  const ContactFinder finder(box.vertices, box.triangles);
  const double rho = torqueScale(box.vertices, com);
  const GraspQuality ref = evaluateGraspQuality(finder, grasp, 0.08, com, rho);
  ASSERT_TRUE(ref.force_closure) << ref.wrench_space.note << " p0 "
                                 << ref.contacts.fingers[0].position.transpose() << " n0 "
                                 << ref.contacts.fingers[0].normal.transpose() << " p1 "
                                 << ref.contacts.fingers[1].position.transpose() << " n1 "
                                 << ref.contacts.fingers[1].normal.transpose() << " angles "
                                 << ref.antipodal_angles[0] << " " << ref.antipodal_angles[1]
                                 << " facets " << ref.wrench_space.num_facets;

  std::mt19937 rng(3);
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    motion.linear() = randomRotation(rng);
    motion.translation() = Eigen::Vector3d(0.3, -0.1, 0.7) * trial;
    const Eigen::Matrix3Xd moved = motion * box.vertices;
    const ContactFinder moved_finder(moved, box.triangles);
    const GraspQuality q =
        evaluateGraspQuality(moved_finder, motion * grasp, 0.08, motion * com, rho);
    ASSERT_TRUE(q.force_closure);
    EXPECT_NEAR(q.epsilon, ref.epsilon, 1e-9 * ref.epsilon);
    EXPECT_NEAR(q.volume, ref.volume, 1e-6 * ref.volume);
    EXPECT_NEAR(q.distance_to_center, ref.distance_to_center, 1e-9);
    EXPECT_NEAR(torqueScale(moved, motion * com), rho, 1e-12);
  }
}

// ---------------------------------------------------------------------------------------------
// Wrench hulls with analytic answers.

Matrix6Xd crossPolytope(double scale) {
  Matrix6Xd w(6, 12);
  for (int k = 0; k < 6; ++k) {
    w.col(2 * k) = scale * Eigen::Matrix<double, 6, 1>::Unit(k);
    w.col(2 * k + 1) = -scale * Eigen::Matrix<double, 6, 1>::Unit(k);
  }
  return w;
}

TEST(WrenchHull, CrossPolytopeHasEpsilonOneOverRootSix) {
  const WrenchSpaceQuality q = wrenchHullQuality(crossPolytope(1.0));
  EXPECT_TRUE(q.force_closure);
  EXPECT_FALSE(q.degenerate);
  EXPECT_EQ(q.rank, 6);
  EXPECT_EQ(q.num_facets, 64);  // 2^6 simplices
  EXPECT_NEAR(q.epsilon, 1.0 / std::sqrt(6.0), 1e-12);
  EXPECT_NEAR(q.volume, 64.0 / 720.0, 1e-12);  // 2^d / d!
  const WrenchSpaceQuality s = wrenchHullQuality(crossPolytope(2.5));
  EXPECT_NEAR(s.epsilon, 2.5 / std::sqrt(6.0), 1e-12);
  EXPECT_NEAR(s.volume, std::pow(2.5, 6) * 64.0 / 720.0, 1e-9);
}

TEST(WrenchHull, HypercubeHasEpsilonOne) {
  Matrix6Xd w(6, 64);
  for (int i = 0; i < 64; ++i) {
    for (int k = 0; k < 6; ++k) w(k, i) = (i >> k) & 1 ? 1.0 : -1.0;
  }
  const WrenchSpaceQuality q = wrenchHullQuality(w);
  EXPECT_TRUE(q.force_closure);
  EXPECT_NEAR(q.epsilon, 1.0, 1e-12);
  EXPECT_NEAR(q.volume, 64.0, 1e-9);
}

TEST(WrenchHull, OriginOutsideOrOnTheBoundaryIsNotForceClosure) {
  Matrix6Xd shifted = crossPolytope(1.0);
  shifted.colwise() += Eigen::Matrix<double, 6, 1>::Constant(0.5);  // origin outside
  WrenchSpaceQuality q = wrenchHullQuality(shifted);
  EXPECT_FALSE(q.force_closure);
  EXPECT_EQ(q.epsilon, 0.0);
  EXPECT_NEAR(q.volume, 64.0 / 720.0, 1e-12);  // the hull itself is fine

  Matrix6Xd touching = crossPolytope(1.0);
  touching.row(0).array() += 1.0;  // vertex −e_0 moves onto the origin
  q = wrenchHullQuality(touching);
  EXPECT_FALSE(q.force_closure);
  EXPECT_EQ(q.epsilon, 0.0);
}

TEST(WrenchHull, DegenerateSetsAreFlaggedQuietly) {
  testing::internal::CaptureStderr();
  testing::internal::CaptureStdout();
  Matrix6Xd flat = crossPolytope(1.0);
  flat.row(5).setZero();  // 5-D
  const WrenchSpaceQuality a = wrenchHullQuality(flat);
  const WrenchSpaceQuality b = wrenchHullQuality(crossPolytope(1.0).leftCols(6));  // too few
  Matrix6Xd nearly = crossPolytope(1.0);
  nearly.row(5) *= 1e-8;  // passes the rank test, leaves the rest to qhull
  const WrenchSpaceQuality c = wrenchHullQuality(nearly);
  const std::string err = testing::internal::GetCapturedStderr();
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(err, "");
  EXPECT_EQ(out, "");
  EXPECT_TRUE(a.degenerate);
  EXPECT_EQ(a.rank, 5);
  EXPECT_FALSE(a.force_closure);
  EXPECT_EQ(a.volume, 0.0);
  EXPECT_TRUE(b.degenerate);
  EXPECT_FALSE(b.force_closure);
  EXPECT_LE(c.epsilon, 1e-7);
  EXPECT_THROW(wrenchHullQuality(Matrix6Xd::Constant(6, 8, std::nan(""))), QualityError);
}

TEST(WrenchHull, ConeEdgesFollowTheConvention) {
  WrenchSpaceParams params;
  params.friction = 0.5;
  params.num_cone_edges = 4;
  const std::vector<WrenchContact> contacts = {
      {Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d(-2, 0, 0), Eigen::Vector3d(0, 0, 1)}};
  Matrix6Xd w = contactWrenches(contacts, Eigen::Vector3d::Zero(), 0.1, params);
  ASSERT_EQ(w.cols(), 4);
  const double s = 1.0 / std::sqrt(1.25);
  // θ = 0: n + μ t1 with t1 = the hint projected ⟂ n = +z.
  EXPECT_TRUE(w.col(0).head<3>().isApprox(s * Eigen::Vector3d(-1, 0, 0.5), 1e-12));
  EXPECT_NEAR(w.col(0).head<3>().norm(), 1.0, 1e-12);
  // torque (p − c) × f / ρ = (0.1, 0, 0) × f / 0.1
  EXPECT_TRUE(
      w.col(0).tail<3>().isApprox(Eigen::Vector3d(1, 0, 0).cross(w.col(0).head<3>()), 1e-12));
  params.normalization = ForceNormalization::kUnitNormalForce;
  params.torsional_friction = 0.01;
  w = contactWrenches(contacts, Eigen::Vector3d::Zero(), 0.1, params);
  ASSERT_EQ(w.cols(), 6);
  EXPECT_NEAR(w.col(1).head<3>().dot(Eigen::Vector3d(-1, 0, 0)), 1.0, 1e-12);
  EXPECT_TRUE(
      w.col(4).isApprox((Eigen::Matrix<double, 6, 1>() << -1, 0, 0, -0.1, 0, 0).finished(), 1e-12));
}

TEST(Antipodal, AnglesAndGraspNetScoreOfATiltedContact) {
  GraspContacts c;
  c.fingers[0].status = c.fingers[1].status = FingerStatus::kContact;
  c.fingers[0].position = Eigen::Vector3d(0.02, 0, 0);
  c.fingers[1].position = Eigen::Vector3d(-0.02, 0, 0);
  const double tilt = 20.0 * kPi / 180.0;
  c.fingers[0].normal = Eigen::Vector3d(-std::cos(tilt), std::sin(tilt), 0);
  c.fingers[1].normal = Eigen::Vector3d(1, 0, 0);
  const auto a = antipodalAngles(c);
  EXPECT_NEAR(a[0], tilt, 1e-12);
  EXPECT_NEAR(a[1], 0.0, 1e-12);
  EXPECT_TRUE(isAntipodal(c, 0.5));
  EXPECT_FALSE(isAntipodal(c, 0.3));
  const auto score = graspNetScore(c, Eigen::Isometry3d::Identity(), Eigen::Vector3d::Zero(), 0.05);
  ASSERT_TRUE(score.has_value());
  EXPECT_NEAR(*score, 0.4, 1e-12);  // tan 20° = 0.364
  // Outward normals (the sign error this convention guards against) are never antipodal.
  GraspContacts wrong = c;
  wrong.fingers[0].normal = -c.fingers[0].normal;
  wrong.fingers[1].normal = -c.fingers[1].normal;
  EXPECT_FALSE(isAntipodal(wrong, 1.2));
  EXPECT_FALSE(graspNetScore(wrong, Eigen::Isometry3d::Identity(), Eigen::Vector3d::Zero(), 0.05));
  EXPECT_NEAR(distanceToGraspAxis(c, Eigen::Vector3d(0.3, 0.004, -0.003)), 0.005, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Errors.

TEST(Errors, InvalidInputThrowsQualityError) {
  const TestMesh box = makeBox(Eigen::Vector3d(0.02, 0.03, 0.04));
  EXPECT_THROW(ContactFinder(Eigen::Matrix3Xd(3, 0), Eigen::Matrix3Xi(3, 0)), QualityError);
  EXPECT_THROW(ContactFinder(box.vertices, Eigen::Matrix3Xi(3, 0)), QualityError);
  Eigen::Matrix3Xi bad = box.triangles;
  bad(0, 0) = 8;
  EXPECT_THROW(ContactFinder(box.vertices, bad), QualityError);
  Eigen::Matrix3Xd nan_vertices = box.vertices;
  nan_vertices(1, 2) = std::nan("");
  EXPECT_THROW(ContactFinder(nan_vertices, box.triangles), QualityError);
  Eigen::Matrix3Xi all_degenerate(3, 1);
  all_degenerate << 0, 0, 1;
  EXPECT_THROW(ContactFinder(box.vertices, all_degenerate), QualityError);

  const ContactFinder finder(box.vertices, box.triangles);
  const Eigen::Vector3d com = Eigen::Vector3d::Zero();
  const Eigen::Isometry3d ok = graspAt(com);
  EXPECT_THROW(finder.findContacts(ok, 0.0), QualityError);
  EXPECT_THROW(finder.findContacts(ok, -0.01), QualityError);
  EXPECT_THROW(finder.findContacts(ok, std::nan("")), QualityError);
  Eigen::Isometry3d nan_pose = ok;
  nan_pose.translation().x() = std::nan("");
  EXPECT_THROW(finder.findContacts(nan_pose, 0.08), QualityError);
  Eigen::Isometry3d sheared = ok;
  sheared.linear()(0, 1) = 0.3;
  EXPECT_THROW(finder.findContacts(sheared, 0.08), QualityError);
  ContactParams no_rays;
  no_rays.rays_y = 0;
  EXPECT_THROW(finder.findContacts(ok, 0.08, no_rays), QualityError);

  QualityParams params;
  EXPECT_THROW(evaluateGraspQuality(finder, ok, 0.08, com, 0.0, params), QualityError);
  params.friction = -0.1;
  EXPECT_THROW(evaluateGraspQuality(finder, ok, 0.08, com, 0.05, params), QualityError);
  params.friction = 0.5;
  params.num_cone_edges = 2;
  EXPECT_THROW(evaluateGraspQuality(finder, ok, 0.08, com, 0.05, params), QualityError);
  EXPECT_THROW(
      evaluateGraspQuality(finder, ok, 0.08, Eigen::Vector3d::Constant(std::nan("")), 0.05),
      QualityError);
  EXPECT_THROW(torqueScale(Eigen::Matrix3Xd(3, 0), com), QualityError);
  EXPECT_THROW(antipodalAngles(GraspContacts()), QualityError);
  try {
    finder.findContacts(ok, -1.0);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("width"), std::string::npos) << e.what();
  }
}

// ---- BVH ray casts vs testing every triangle ---------------------------------------------

// First hit of a segment by testing every triangle, with the finder's test (Möller–Trumbore,
// the same barycentric slack and edge-on cut-off). Unit `dir`; NaN for no hit.
double bruteForceHit(const TestMesh& m, const Eigen::Vector3d& o, const Eigen::Vector3d& dir,
                     double max_t) {
  double best = std::numeric_limits<double>::quiet_NaN();
  for (Eigen::Index j = 0; j < m.triangles.cols(); ++j) {
    const Eigen::Vector3d v0 = m.vertices.col(m.triangles(0, j));
    const Eigen::Vector3d e1 = m.vertices.col(m.triangles(1, j)) - v0;
    const Eigen::Vector3d e2 = m.vertices.col(m.triangles(2, j)) - v0;
    const Eigen::Vector3d nrm = e1.cross(e2);
    if (!(nrm.norm() > 0.0) || std::abs(dir.dot(nrm.normalized())) < 1e-12) continue;
    const Eigen::Vector3d p = dir.cross(e2);
    const double inv_det = 1.0 / e1.dot(p);
    const Eigen::Vector3d s = o - v0;
    const double u = s.dot(p) * inv_det;
    if (u < -1e-9 || u > 1.0 + 1e-9) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = dir.dot(q) * inv_det;
    if (v < -1e-9 || u + v > 1.0 + 1e-9) continue;
    const double t = e2.dot(q) * inv_det;
    if (t >= 0.0 && t <= max_t && !(t >= best)) best = t;
  }
  return best;
}

TEST(Bvh, RaycastMatchesTestingEveryTriangle) {
  std::mt19937 rng(21);
  std::normal_distribution<double> n(0.0, 1.0);
  const std::vector<TestMesh> meshes = {makeBox(Eigen::Vector3d(0.02, 0.03, 0.04)),
                                        makeIcosphere(3, 0.03), test::makeUvSphere(20, 40, 0.03)};
  int hits = 0;
  for (const TestMesh& mesh : meshes) {
    const ContactFinder finder(mesh.vertices, mesh.triangles);
    for (int trial = 0; trial < 400; ++trial) {
      // From outside towards a point near the object (hits and misses), or from inside.
      const double spread = trial % 4 == 0 ? 0.01 : 0.1;
      const Eigen::Vector3d o = spread * Eigen::Vector3d(n(rng), n(rng), n(rng));
      const Eigen::Vector3d dir = (0.03 * Eigen::Vector3d(n(rng), n(rng), n(rng)) - o).normalized();
      const double max_t = trial % 3 == 0 ? 0.05 : 1.0;
      double t = 0.0;
      const bool hit = finder.raycast(o, dir, max_t, &t);
      const double ref = bruteForceHit(mesh, o, dir, max_t);
      ASSERT_EQ(hit, !std::isnan(ref)) << "trial " << trial;
      if (hit) {
        EXPECT_NEAR(t, ref, 1e-12) << "trial " << trial;
        ++hits;
      }
    }
  }
  EXPECT_GT(hits, 400);
}

// ---- fast hull vs qhull ----------------------------------------------------------------------
// The fast path must give qhull's answer on the wrench sets the project actually produces:
// random two-contact grasps on a box (flat faces, many exactly coplanar wrenches), a sphere
// and the ACRONYM mug, over a range of friction coefficients.

struct HullAgreement {
  int compared = 0;
  int fast = 0;  // answered by the fast path (the rest fell back to qhull)
  int closure = 0;
};

void expectSameHull(const Matrix6Xd& w, HullAgreement* stats, const std::string& what) {
  const WrenchSpaceQuality f = wrenchHullQuality(w, HullMethod::kFast);
  const WrenchSpaceQuality r = wrenchHullQuality(w, HullMethod::kQhull);
  EXPECT_FALSE(r.fast_path);
  ++stats->compared;
  stats->fast += f.fast_path;
  stats->closure += r.force_closure;
  const double scale = w.colwise().norm().maxCoeff();
  ASSERT_EQ(f.degenerate, r.degenerate) << what << " " << f.note << " / " << r.note;
  ASSERT_EQ(f.force_closure, r.force_closure) << what;
  EXPECT_EQ(f.rank, r.rank) << what;
  EXPECT_NEAR(f.epsilon, r.epsilon, 1e-9 * std::max(r.epsilon, 1e-3 * scale)) << what;
  EXPECT_NEAR(f.volume, r.volume, 1e-9 * r.volume + 1e-300) << what;
}

// Random grasps through (near) `com` until `count` have both contacts; μ from 0.1 to 1.2.
HullAgreement compareOnMesh(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles,
                            const Eigen::Vector3d& com, double jitter, int count, unsigned seed) {
  const ContactFinder finder(vertices, triangles);
  const double rho = torqueScale(vertices, com);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> offset(-jitter, jitter);
  std::uniform_real_distribution<double> mu(0.1, 1.2);
  HullAgreement stats;
  for (int tries = 0; stats.compared < count && tries < 50 * count; ++tries) {
    const Eigen::Vector3d tcp = com + Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
    const Eigen::Isometry3d pose = graspAt(tcp, randomRotation(rng));
    const GraspContacts c = finder.findContacts(pose, 0.08);
    if (!c.found()) continue;
    QualityParams qp;
    qp.friction = mu(rng);
    WrenchSpaceParams wp;
    wp.friction = qp.friction;
    wp.torsional_friction = 2.0 / 3.0 * qp.friction * qp.soft_contact_radius;
    const Matrix6Xd w = contactWrenches(wrenchContacts(c, pose), com, rho, wp);
    expectSameHull(w, &stats, "grasp " + std::to_string(stats.compared));
    if (::testing::Test::HasFatalFailure()) break;
  }
  ::testing::Test::RecordProperty("fast_path_fraction",
                                  std::to_string(static_cast<double>(stats.fast) / count));
  return stats;
}

TEST(FastHull, AgreesWithQhullOnRandomBoxGrasps) {
  const TestMesh box = makeBox(Eigen::Vector3d(0.02, 0.03, 0.035));
  const HullAgreement s =
      compareOnMesh(box.vertices, box.triangles, Eigen::Vector3d::Zero(), 0.01, 2500, 11);
  EXPECT_EQ(s.compared, 2500);
  EXPECT_GT(s.closure, 50);             // both verdicts are exercised
  EXPECT_GT(s.fast, 0.9 * s.compared);  // and the fast path rarely needs qhull
}

TEST(FastHull, AgreesWithQhullOnRandomSphereGrasps) {
  const TestMesh sphere = makeIcosphere(3, 0.03);
  const HullAgreement s =
      compareOnMesh(sphere.vertices, sphere.triangles, Eigen::Vector3d::Zero(), 0.02, 2500, 12);
  EXPECT_EQ(s.compared, 2500);
  EXPECT_GT(s.closure, 50);
  EXPECT_LT(s.closure, s.compared);
  EXPECT_GT(s.fast, 0.9 * s.compared);
}

TEST(FastHull, AgreesWithQhullOnRandomMugGrasps) {
  const std::string file = test_support::kAcronymMugFile;
  const std::string mesh_path =
      test_support::kAcronymDir + "/meshes/Mug/10f6e09036350e92b3f21f1137c3c347.obj";
  if (!std::filesystem::exists(mesh_path)) GTEST_SKIP() << "no " << mesh_path;
  // The ACRONYM file name ends in the mesh scale: ..._<scale>.h5.
  const std::string stem = std::filesystem::path(file).stem().string();
  const double scale = std::stod(stem.substr(stem.rfind('_') + 1));
  const core::Mesh mug = core::Mesh::load(mesh_path, scale);
  const Eigen::AlignedBox3d bounds = mug.boundingBox();
  const HullAgreement s = compareOnMesh(mug.vertices(), mug.triangles(), bounds.center(),
                                        0.3 * bounds.sizes().minCoeff(), 2500, 13);
  EXPECT_EQ(s.compared, 2500);
  EXPECT_GT(s.closure, 20);
  EXPECT_GT(s.fast, 0.9 * s.compared);
}

// The benchmark's mesh: on a sphere every contact normal passes through the centre, so each
// contact's torsion wrenches have no moment part and the hull is highly structured.
TEST(FastHull, AgreesWithQhullOnRandomUvSphereGrasps) {
  const TestMesh sphere = test::makeUvSphere(50, 100, 0.03);
  const HullAgreement s =
      compareOnMesh(sphere.vertices, sphere.triangles, Eigen::Vector3d::Zero(), 0.005, 1500, 14);
  EXPECT_EQ(s.compared, 1500);
  EXPECT_GT(s.closure, 50);
  EXPECT_GT(s.fast, 0.9 * s.compared);
}

// Two or three contacts anywhere, with any normals, cone sizes and both normalisations: hull
// structures that no mesh above produces.
TEST(FastHull, AgreesWithQhullOnRandomContactSets) {
  std::mt19937 rng(15);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> mu(0.05, 1.5);
  HullAgreement s;
  for (int trial = 0; trial < 1500; ++trial) {
    std::vector<WrenchContact> contacts(2 + trial % 2);
    for (WrenchContact& c : contacts) {
      c.position = 0.03 * Eigen::Vector3d(n(rng), n(rng), n(rng));
      c.normal = -c.position + 0.02 * Eigen::Vector3d(n(rng), n(rng), n(rng));
      c.tangent = Eigen::Vector3d(n(rng), n(rng), n(rng));
    }
    WrenchSpaceParams wp;
    wp.friction = mu(rng);
    wp.num_cone_edges = 4 + trial % 9;
    wp.torsional_friction = trial % 5 == 0 ? 0.0 : 2.0 / 3.0 * wp.friction * 0.005;
    wp.normalization =
        trial % 4 == 0 ? ForceNormalization::kUnitNormalForce : ForceNormalization::kUnitForce;
    expectSameHull(contactWrenches(contacts, Eigen::Vector3d::Zero(), 0.05, wp), &s,
                   "contact set " + std::to_string(trial));
    if (::testing::Test::HasFatalFailure()) break;
  }
  EXPECT_GT(s.closure, 100);
  EXPECT_LT(s.closure, s.compared);
  // A tenth are two hard contacts, flat sets that only the rank test answers.
  EXPECT_GT(s.fast, 0.85 * s.compared);
}

TEST(FastHull, AgreesWithQhullOnRandomAndSymmetricWrenchSets) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  HullAgreement s;
  for (int trial = 0; trial < 500; ++trial) {
    const int cols = 7 + trial % 40;
    Matrix6Xd w(6, cols);
    for (int i = 0; i < cols; ++i)
      for (int k = 0; k < 6; ++k) w(k, i) = n(rng) + (trial % 3 == 0 ? 0.7 : 0.0);
    expectSameHull(w, &s, "random set " + std::to_string(trial));
  }
  EXPECT_GT(s.fast, 0.99 * s.compared);
  expectSameHull(crossPolytope(1.0), &s, "cross polytope");
  Matrix6Xd cube(6, 64);
  for (int i = 0; i < 64; ++i)
    for (int k = 0; k < 6; ++k) cube(k, i) = (i >> k) & 1 ? 1.0 : -1.0;
  expectSameHull(cube, &s, "hypercube");
  // The perfectly symmetric box grasp (opposite normals through the centre).
  WrenchSpaceParams wp;
  wp.torsional_friction = 2.0 / 3.0 * 0.5 * 0.005;
  const std::vector<WrenchContact> contacts = {
      {Eigen::Vector3d(0.02, 0, 0), Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d::UnitZ()},
      {Eigen::Vector3d(-0.02, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d::UnitZ()}};
  expectSameHull(contactWrenches(contacts, Eigen::Vector3d::Zero(), 0.05, wp), &s, "box centre");
}

TEST(FastHull, GraspQualityUsesTheFastPathByDefault) {
  const TestMesh box = makeBox(Eigen::Vector3d(0.02, 0.03, 0.04));
  const ContactFinder finder(box.vertices, box.triangles);
  const Eigen::Vector3d com = Eigen::Vector3d::Zero();
  const Eigen::Isometry3d pose = graspAt(Eigen::Vector3d(0.001, 0.004, -0.003));
  const GraspQuality fast = evaluateGraspQuality(finder, pose, 0.08, com, rhoOf(box));
  QualityParams qp;
  qp.hull_method = HullMethod::kQhull;
  const GraspQuality ref = evaluateGraspQuality(finder, pose, 0.08, com, rhoOf(box), qp);
  EXPECT_TRUE(fast.wrench_space.fast_path);
  EXPECT_FALSE(ref.wrench_space.fast_path);
  ASSERT_TRUE(ref.force_closure);
  EXPECT_EQ(fast.force_closure, ref.force_closure);
  EXPECT_NEAR(fast.epsilon, ref.epsilon, 1e-9 * ref.epsilon);
  EXPECT_NEAR(fast.volume, ref.volume, 1e-9 * ref.volume);
}

}  // namespace
}  // namespace graspldm_ros::quality

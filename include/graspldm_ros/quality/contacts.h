// Where the two finger pads of a parallel-jaw gripper touch a triangle mesh when it closes.
//
// Every analytic quality (force closure, epsilon, antipodality, distance to the centre) starts
// from these two contacts, and the evaluator asks for them for ~2000 grasps per object, so the
// mesh is put into a bounding volume hierarchy once (ContactFinder) and each grasp costs only
// a few dozen ray casts.
//
// Closing model (project convention, docs/conventions.md: +z approach, +x closing axis, the TCP
// between the pads at `tcp_depth` along +z):
//   - each pad is a rectangle in the y–z plane of the grasp frame, centred on the TCP's y–z
//     position, of extent pad_size_y × pad_size_z;
//   - the pads start at x = +width/2 (finger 0) and x = −width/2 (finger 1) and move towards each
//     other independently (the object is not pushed); each pad casts a rays_y × rays_z grid of
//     rays along its closing direction (−x for finger 0, +x for finger 1) for up to `width`;
//   - a finger's contact is its first hit (minimum travel). All hits within
//     `contact_tolerance` of that travel form the contact patch (a flat face touches the whole
//     pad at once); the contact point is the patch centroid and the normal the mean of the
//     patch's triangle normals. This keeps a centred grasp on a box face exactly centred
//     instead of snapping to a corner ray. ContactPointModel::kGraspAxis instead takes the
//     point and normal where the pad's central ray meets the surface (Dex-Net / GraspNet line
//     contacts); rays_y = rays_z = 1 gives that model for detection as well.
//   - a pad that starts inside the solid (the object is wider than the opening there) is not a
//     contact but a collision: FingerStatus::kStartsInside. It is detected by ray parity
//     (crossings between the pad and the outside of the mesh's bounding box), which needs a
//     watertight mesh; disable it with `reject_start_inside = false` for open meshes.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "graspldm_ros/quality/quality_error.h"

namespace graspldm_ros::quality {

/// Which point and normal of a touching finger feed the quality metrics. Either way the pad
/// grid decides whether, and after how much travel, the finger touches (status, travel,
/// closed_width, patch_rays).
enum class ContactPointModel : std::uint8_t {
  /// Centroid and mean normal of the first-touch patch: where a rigid pad really touches first.
  /// On curved or tilted features this is often a pad edge or corner, with the two fingers at
  /// opposite corners, which makes grasps that succeed once the object settles in the grip look
  /// non-antipodal (on the shared ACRONYM mug: 22 % of FleX successes antipodal vs 68 % of
  /// failures; with kGraspAxis 71 % vs 61 %).
  kFirstTouch,
  /// Where the pad's central ray (the line through the TCP along the closing axis) meets the
  /// surface, as in Dex-Net and GraspNet-1Billion (line contacts along the grasp axis): the
  /// contacts after the object has rotated into the grip. Falls back to kFirstTouch for a
  /// finger whose central ray misses.
  kGraspAxis,
};

/// Pad geometry and ray sampling. Defaults: Franka Panda hand (rubber pad box 17.5 × 15.2 ×
/// 18.5 mm; in the grasp frame 17.5 mm across (y), 18.5 mm along the approach (z), 15.2 mm
/// thick along the closing axis, which does not matter here because the inner face is what
/// touches).
struct ContactParams {
  double tcp_depth = 0.1034;   ///< pad centre along +z of the grasp frame, m (Panda TCP)
  double pad_size_y = 0.0175;  ///< pad extent across the closing plane, m (≥ 0)
  double pad_size_z = 0.0185;  ///< pad extent along the approach axis, m (≥ 0)
  int rays_y = 5;              ///< rays across the pad (≥ 1; 1 = a single central ray)
  int rays_z = 5;              ///< rays along the approach (≥ 1)
  /// Hits within this extra travel of the first hit belong to the contact patch, m (≥ 0).
  /// Models the compliance of the rubber pad. With 0.5 mm a flat face fills the whole patch
  /// and a 3 cm sphere's patch is the central ray and its four neighbours.
  double contact_tolerance = 5e-4;
  /// Report kStartsInside when a pad ray starts inside the solid (needs a watertight mesh).
  bool reject_start_inside = true;
  ContactPointModel point_model = ContactPointModel::kFirstTouch;
};

/// Outcome for one finger.
enum class FingerStatus : std::uint8_t {
  kContact,       ///< the pad touched the surface within the opening
  kNoHit,         ///< the pad closed the whole opening without touching anything
  kStartsInside,  ///< the pad's open position is inside the object: collision, not a contact
};

/// Contact of one finger pad.
struct FingerContact {
  FingerStatus status = FingerStatus::kNoHit;
  /// Contact point in the mesh frame (valid for kContact): centroid of the contact patch, or
  /// the central ray's hit (ContactPointModel::kGraspAxis).
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  /// Unit surface normal pointing INTO the object (valid for kContact). It is oriented by the
  /// ray, not by the triangle winding (meshes may be inconsistently oriented): the outward
  /// normal faces the approaching pad, so the inward one points along the closing direction,
  /// normal · closing_direction > 0.
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  /// Unit closing direction of this finger in the mesh frame (−x of the grasp for finger 0,
  /// +x for finger 1); set for every status.
  Eigen::Vector3d closing_direction = Eigen::Vector3d::Zero();
  /// Distance the pad moved from its open position to the contact, m (valid for kContact).
  double travel = 0.0;
  int patch_rays = 0;    ///< rays in the contact patch (≥ 1 for kContact)
  int triangle = -1;     ///< index (into the input triangles) of the triangle at `position`'s ray
  bool on_axis = false;  ///< position/normal come from the central ray (kGraspAxis)
};

/// Both contacts of one grasp.
struct GraspContacts {
  /// [0]: the finger at +x (closes along −x), [1]: the finger at −x (closes along +x).
  std::array<FingerContact, 2> fingers;
  double width = 0.0;  ///< the opening the grasp started from, m
  /// Distance between the pads once both touch: width − travel₀ − travel₁ (≥ 0). When the
  /// contacts are not both found the fingers are taken to close fully (0): a gripper that
  /// closes on nothing, the usual "failed grasp" signal of a simulated trial.
  double closed_width = 0.0;

  /// Both fingers touched the object within the opening.
  bool found() const {
    return fingers[0].status == FingerStatus::kContact &&
           fingers[1].status == FingerStatus::kContact;
  }
  /// A pad starts inside the object (the opening is too narrow there).
  bool startsInside() const {
    return fingers[0].status == FingerStatus::kStartsInside ||
           fingers[1].status == FingerStatus::kStartsInside;
  }
};

/// A triangle mesh put into a BVH for repeated closing queries. Immutable after construction,
/// so one instance may be queried from several threads at once. Copies what it needs: the
/// input arrays need not outlive it.
class ContactFinder {
 public:
  /// `vertices` 3×N positions (m), `triangles` 3×M vertex indices (any winding, any mix).
  /// Throws QualityError when there are no triangles, an index is out of range, a vertex is not
  /// finite, or every triangle is degenerate. Degenerate (zero-area) triangles are skipped.
  ContactFinder(const Eigen::Matrix3Xd& vertices, const Eigen::Matrix3Xi& triangles);

  /// Closes the gripper at `grasp_pose` (grasp frame in the mesh frame) from the opening
  /// `width`. Throws QualityError for a non-finite or non-rigid pose, width ≤ 0 or not finite,
  /// or invalid `params`.
  GraspContacts findContacts(const Eigen::Isometry3d& grasp_pose, double width,
                             const ContactParams& params = ContactParams()) const;

  /// First hit of the segment origin + t·direction, t ∈ [0, max_distance] (direction need not
  /// be unit; t is in units of |direction|). Returns false if nothing is hit. Exposed for
  /// tests and for callers that need plain ray casts (e.g. visibility).
  bool raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_distance,
               double* t_hit, int* triangle = nullptr) const;

  std::size_t numTriangles() const { return tris_.size(); }  ///< non-degenerate ones
  const Eigen::AlignedBox3d& bounds() const { return bounds_; }
  /// Heap bytes held (triangle data and BVH nodes), for caches that budget memory.
  std::size_t bytes() const {
    return tris_.capacity() * sizeof(Triangle) + nodes_.capacity() * sizeof(Node);
  }

 private:
  struct Triangle {  // Möller–Trumbore data, in BVH order
    Eigen::Vector3d v0, e1, e2;
    Eigen::Vector3d unit_normal;  // (e1 × e2) normalised, as wound in the input
    int index;                    // into the input triangles
  };
  struct Node {
    // Inner node: the boxes of both children, bounds[axis][0: lo, 1: hi][0: left, 1: right],
    // so that the traversal tests both in one pass of two-lane arithmetic (its main cost).
    double bounds[3][2][2];
    std::uint32_t first;  // leaf: first triangle; inner: index of the right child (left = +1)
    std::uint32_t count;  // leaf: number of triangles; inner: 0
  };
  struct RayQuery;  // defined in contacts.cpp

  void build();
  // Builds the subtree of tris_[begin, end) and returns its index and (padded) box.
  std::uint32_t buildNode(std::uint32_t begin, std::uint32_t end, int depth, double lo[3],
                          double hi[3]);
  void traverse(RayQuery& query) const;
  struct PadRay;  // defined in contacts.cpp
  PadRay castPadRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                    const Eigen::Vector3d& inv_dir, double width, bool parity,
                    std::vector<double>* scratch) const;

  std::vector<Triangle> tris_;
  std::vector<Node> nodes_;
  double root_lo_[3] = {0, 0, 0}, root_hi_[3] = {0, 0, 0};  // the root's box
  Eigen::AlignedBox3d bounds_;
  double scale_ = 1.0;  // bounding-box diagonal, for relative tolerances
};

}  // namespace graspldm_ros::quality

// CPU z-buffer rasteriser that turns a scene of triangle meshes into the simulated depth image
// (and instance mask) of a pinhole camera.
//
// Why our own rasteriser instead of an OpenGL context: the simulated world must run headless in
// CI and on machines without a GPU, deterministically, and its depth must be exact enough that
// perception tests can compare clouds against the known geometry. A scene of a table and five
// objects renders in a few milliseconds on one core (see bench/bench_depth_renderer.cpp).
//
// What it guarantees:
//  * depth = z of the visible surface in the optical frame (not the ray length), exact for the
//    triangles up to float rounding: 1/z is interpolated linearly in screen space, which is the
//    perspective-correct interpolation of depth;
//  * triangles crossing the near plane are clipped in camera space before projection, so a
//    surface partly behind the camera renders its visible part without artefacts;
//  * watertight coverage: vertices are snapped to 1/256 px, edge functions are evaluated in exact
//    integer arithmetic with the top-left fill rule, so a pixel centre on an edge shared by two
//    triangles is drawn exactly once — no cracks, no double coverage;
//  * no back-face culling (meshes may be inconsistently oriented or open);
//  * each pixel is sampled at its integer (u, v) (see pinhole_camera.h), matching
//    depth_image_proc's back-projection.
// ROS-free on purpose (unit-tested without a master).
#ifndef GRASPLDM_ROS_SIM_DEPTH_RENDERER_H
#define GRASPLDM_ROS_SIM_DEPTH_RENDERER_H

#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "graspldm_ros/sim/pinhole_camera.h"

namespace graspldm_ros::sim {

/// One rigid triangle mesh placed in the world. The renderer only reads it, so a simulation keeps
/// a std::vector<SceneMesh> and updates `world_from_mesh` every step instead of copying geometry.
/// (Deliberately not core::Mesh: the renderer only needs the two arrays, e.g.
///  SceneMesh{id, pose, mesh.vertices(), mesh.triangles()}.)
struct SceneMesh {
  /// Instance id written into the mask. 0 means "background": the mesh still occludes and
  /// appears in the depth image but not in the mask (useful for the table). Must be >= 0.
  std::int32_t id = 0;
  /// Pose of the mesh frame in the world: p_world = world_from_mesh · p_mesh.
  Eigen::Isometry3d world_from_mesh = Eigen::Isometry3d::Identity();
  Eigen::Matrix3Xd vertices;   ///< 3×N vertex positions in the mesh frame, metres
  Eigen::Matrix3Xi triangles;  ///< 3×M vertex indices; orientation does not matter
};

/// A square of side 2·half_extent in the xy plane of `world_from_plane` (normal = its +z), as two
/// triangles: the table is makePlane(0, Identity) (z = 0, the world convention of
/// docs/conventions.md). Make it larger than the far plane reaches so that it looks infinite.
/// Throws std::invalid_argument unless half_extent > 0 and id >= 0.
SceneMesh makePlane(std::int32_t id,
                    const Eigen::Isometry3d& world_from_plane = Eigen::Isometry3d::Identity(),
                    double half_extent = 10.0);

/// Clip distances and the depth value written where nothing is hit.
struct RenderOptions {
  /// Geometry closer than this (metres along the optical axis) is clipped away. VGN's camera
  /// uses 0.1 m; a real RealSense D435 sees nothing closer than ~0.1–0.3 m either.
  double z_near = 0.1;
  /// Surfaces farther than this are not drawn (invalid depth), like a sensor's range limit.
  /// VGN's camera uses 2.0 m. Use std::numeric_limits<double>::infinity() for no limit.
  double z_far = 2.0;

  /// Throws std::invalid_argument unless 0 < z_near < z_far (z_far may be +infinity).
  void validate() const;
};

/// Renders depth images and instance masks of a SceneMesh list.
/// Not thread-safe (it keeps scratch buffers so that rendering a frame allocates nothing once the
/// buffers have grown); use one renderer per thread.
class DepthRenderer {
 public:
  /// Throws std::invalid_argument if the intrinsics or options are invalid.
  explicit DepthRenderer(const CameraIntrinsics& intrinsics, const RenderOptions& options = {});

  const CameraIntrinsics& intrinsics() const { return intrinsics_; }
  const RenderOptions& options() const { return options_; }

  /// Renders `scene` seen by a camera at `camera_from_world` (world → optical frame, e.g. from
  /// lookAt() or SphereViewpoint::cameraFromWorld()).
  ///  depth: CV_32FC1, height×width, metres along the optical axis; NaN where no surface lies
  ///         between z_near and z_far (docs/conventions.md allows NaN or 0 for 32FC1; NaN is chosen
  ///         because 0 is a plausible-looking number that silently biases averages, and
  ///         NaN is what depth_image_proc produces for invalid points anyway).
  ///  mask:  if not null, CV_32SC1 (ROS encoding "32SC1"), the id of the visible mesh per pixel,
  ///         0 where the background or an id-0 mesh is visible.
  /// Output matrices are (re)allocated only if their size or type differs, so passing the same
  /// cv::Mat every frame costs no allocation.
  /// Throws std::invalid_argument if a mesh has a negative id, an index out of range, or a
  /// non-finite vertex, or if the pose is not finite (the message names the mesh).
  void render(const std::vector<SceneMesh>& scene, const Eigen::Isometry3d& camera_from_world,
              cv::Mat& depth, cv::Mat* mask = nullptr);

  /// Convenience: render() into a new depth image.
  cv::Mat renderDepth(const std::vector<SceneMesh>& scene,
                      const Eigen::Isometry3d& camera_from_world);

 private:
  /// A vertex transformed into the camera frame, with its clip outcode and, when it lies inside
  /// the guard band (outcode 0), its snapped screen position and 1/z.
  struct CameraVertex {
    Eigen::Vector3d p;
    std::int64_t sx = 0;  ///< screen x in 1/256 px
    std::int64_t sy = 0;  ///< screen y in 1/256 px
    double w = 0.0;       ///< 1/z
    unsigned outcode = 0;
  };
  /// A screen-space vertex ready for rasterisation.
  struct ScreenVertex {
    std::int64_t x = 0;
    std::int64_t y = 0;
    double w = 0.0;
  };

  template <bool kWriteMask>
  void renderScene(const std::vector<SceneMesh>& scene, const Eigen::Isometry3d& camera_from_world,
                   float* wbuffer, std::int32_t* mask);
  template <bool kWriteMask>
  void clipAndRasterise(const CameraVertex& a, const CameraVertex& b, const CameraVertex& c,
                        std::int32_t id, float* wbuffer, std::int32_t* mask);
  template <bool kWriteMask>
  void rasterise(ScreenVertex v0, ScreenVertex v1, ScreenVertex v2, std::int32_t id, float* wbuffer,
                 std::int32_t* mask) const;
  ScreenVertex projectClipped(const Eigen::Vector3d& p) const;
  unsigned outcode(const Eigen::Vector3d& p) const;
  double planeDistance(int plane, const Eigen::Vector3d& p) const;

  CameraIntrinsics intrinsics_;
  RenderOptions options_;
  /// Half-spaces a·p ≥ 0 (p homogeneous, camera frame): near plane, the four sides of the guard
  /// band, and the far plane (used only to reject triangles wholly beyond it).
  double planes_[6][4] = {};
  std::vector<CameraVertex> vertices_;  ///< scratch, reused across meshes and frames
};

}  // namespace graspldm_ros::sim

#endif  // GRASPLDM_ROS_SIM_DEPTH_RENDERER_H

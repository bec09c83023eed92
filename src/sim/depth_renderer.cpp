#include "graspldm_ros/sim/depth_renderer.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace graspldm_ros::sim {
namespace {

// Screen coordinates are snapped to 1/256 px. Images are at most 2^20 px wide and the guard band
// below adds 2^13 px, so every coordinate that reaches the edge functions is below ~2^28 in
// magnitude (in 1/256 px), differences below 2^29, and edge-function values and the triangle area
// (sums of two products of differences) below 2^59: exact in int64.
constexpr int kSubpixelBits = 8;
constexpr std::int64_t kSubpixelScale = std::int64_t{1} << kSubpixelBits;
// Triangles reaching farther than this many pixels outside the image are clipped to the guard
// band in camera space (a GPU does the same); closer ones are simply bounded by the image.
constexpr double kGuardBandPx = 8192.0;

enum ClipPlane : int {
  kNear = 0,
  kLeft,
  kRight,
  kTop,
  kBottom,
  kNumClipPlanes,
  kFar = kNumClipPlanes
};
constexpr unsigned kClipMask = (1u << kNumClipPlanes) - 1u;  // planes that triangles are clipped by
// At most one new vertex per clip plane: 3 + 5 vertices.
constexpr int kMaxPolygon = 3 + kNumClipPlanes;
// Rows at least this wide compute their covered span exactly with integer divisions instead of
// testing every pixel; both give the same pixels (same exact predicate), the span is faster on
// large triangles such as the table, the test faster on small object triangles.
constexpr std::int64_t kSpanMinWidth = 16;

// floor(a / b) and ceil(a / b) for b > 0.
inline std::int64_t floorDiv(std::int64_t a, std::int64_t b) {
  std::int64_t q = a / b;
  if ((a % b != 0) && (a < 0)) --q;
  return q;
}
inline std::int64_t ceilDiv(std::int64_t a, std::int64_t b) { return -floorDiv(-a, b); }

// Edge function of the directed edge a → b: E(P) = (xb − xa)(Py − ya) − (yb − ya)(Px − xa), whose
// sign says on which side of the edge P lies. rasterise() orders each triangle so that its area
// (E of the third vertex) is positive; then the interior is where all three edge functions are
// positive, and the bias decides the points exactly on an edge.
struct Edge {
  std::int64_t a;     // ∂E/∂x per 1/256 px
  std::int64_t b;     // ∂E/∂y per 1/256 px
  std::int64_t bias;  // 0 for top-left edges, −1 otherwise (top-left fill rule)
};

inline Edge makeEdge(std::int64_t xa, std::int64_t ya, std::int64_t xb, std::int64_t yb) {
  Edge e{ya - yb, xb - xa, 0};
  // Interior to the right of the edge (left edge) or below a horizontal edge (top edge).
  const bool top_left = e.a > 0 || (e.a == 0 && e.b > 0);
  e.bias = top_left ? 0 : -1;
  return e;
}

std::string meshName(std::size_t index, std::int32_t id) {
  std::ostringstream out;
  out << "scene mesh #" << index << " (id " << id << ")";
  return out.str();
}

}  // namespace

SceneMesh makePlane(std::int32_t id, const Eigen::Isometry3d& world_from_plane,
                    double half_extent) {
  if (!(std::isfinite(half_extent) && half_extent > 0.0)) {
    throw std::invalid_argument("makePlane: half_extent must be a positive number, got " +
                                std::to_string(half_extent));
  }
  if (id < 0) throw std::invalid_argument("makePlane: id must be >= 0, got " + std::to_string(id));
  SceneMesh plane;
  plane.id = id;
  plane.world_from_mesh = world_from_plane;
  plane.vertices.resize(3, 4);
  plane.vertices << -half_extent, half_extent, half_extent, -half_extent,  //
      -half_extent, -half_extent, half_extent, half_extent,                //
      0.0, 0.0, 0.0, 0.0;
  plane.triangles.resize(3, 2);
  plane.triangles << 0, 0, 1, 2, 2, 3;  // (0, 1, 2) and (0, 2, 3), normal +z
  return plane;
}

void RenderOptions::validate() const {
  if (!(std::isfinite(z_near) && z_near > 0.0 && z_far > z_near && !std::isnan(z_far))) {
    std::ostringstream msg;
    msg << "invalid render options: need 0 < z_near < z_far (z_far may be infinite), got z_near = "
        << z_near << ", z_far = " << z_far;
    throw std::invalid_argument(msg.str());
  }
}

DepthRenderer::DepthRenderer(const CameraIntrinsics& intrinsics, const RenderOptions& options)
    : intrinsics_(intrinsics), options_(options) {
  intrinsics_.validate();
  options_.validate();
  if (intrinsics_.width > (1 << 20) || intrinsics_.height > (1 << 20)) {
    throw std::invalid_argument("DepthRenderer: image size " + std::to_string(intrinsics_.width) +
                                "x" + std::to_string(intrinsics_.height) + " exceeds 2^20 pixels");
  }
  const double g = kGuardBandPx;
  const double w1 = intrinsics_.width - 1.0;
  const double h1 = intrinsics_.height - 1.0;
  const double fx = intrinsics_.fx, fy = intrinsics_.fy, cx = intrinsics_.cx, cy = intrinsics_.cy;
  // d(p) = a·x + b·y + c·z + d ≥ 0 inside. The side planes say −g ≤ cx + fx·x/z ≤ w − 1 + g (and
  // the same for y), multiplied by z > 0, so after clipping every projected coordinate lies within
  // g pixels of the image and the integer edge functions cannot overflow.
  const double planes[6][4] = {
      {0.0, 0.0, 1.0, -options_.z_near},  // near
      {fx, 0.0, cx + g, 0.0},             // left
      {-fx, 0.0, w1 + g - cx, 0.0},       // right
      {0.0, fy, cy + g, 0.0},             // top
      {0.0, -fy, h1 + g - cy, 0.0},       // bottom
      {0.0, 0.0, -1.0, options_.z_far}};  // far: only for rejecting triangles wholly beyond it
  for (int i = 0; i < 6; ++i) std::copy(planes[i], planes[i] + 4, planes_[i]);
}

double DepthRenderer::planeDistance(int plane, const Eigen::Vector3d& p) const {
  const double* a = planes_[plane];
  return a[0] * p.x() + a[1] * p.y() + a[2] * p.z() + a[3];
}

unsigned DepthRenderer::outcode(const Eigen::Vector3d& p) const {
  unsigned code = 0;
  for (int plane = 0; plane < kNumClipPlanes; ++plane) {
    if (!(planeDistance(plane, p) >= 0.0)) code |= 1u << plane;
  }
  if (p.z() > options_.z_far) code |= 1u << kFar;
  return code;
}

DepthRenderer::ScreenVertex DepthRenderer::projectClipped(const Eigen::Vector3d& p) const {
  const double w = 1.0 / p.z();
  const double sx = intrinsics_.cx + intrinsics_.fx * p.x() * w;
  const double sy = intrinsics_.cy + intrinsics_.fy * p.y() * w;
  return {std::llrint(sx * double(kSubpixelScale)), std::llrint(sy * double(kSubpixelScale)), w};
}

void DepthRenderer::render(const std::vector<SceneMesh>& scene,
                           const Eigen::Isometry3d& camera_from_world, cv::Mat& depth,
                           cv::Mat* mask) {
  if (!camera_from_world.matrix().allFinite()) {
    throw std::invalid_argument("DepthRenderer::render: camera_from_world is not finite");
  }
  for (std::size_t i = 0; i < scene.size(); ++i) {
    const SceneMesh& m = scene[i];
    if (m.id < 0) throw std::invalid_argument(meshName(i, m.id) + ": id must be >= 0");
    if (m.triangles.cols() == 0) continue;
    const int min_index = m.triangles.minCoeff();
    const int max_index = m.triangles.maxCoeff();
    if (min_index < 0 || max_index >= m.vertices.cols()) {
      std::ostringstream msg;
      msg << meshName(i, m.id) << ": triangle indices span [" << min_index << ", " << max_index
          << "] but the mesh has " << m.vertices.cols() << " vertices";
      throw std::invalid_argument(msg.str());
    }
    if (!m.world_from_mesh.matrix().allFinite()) {
      throw std::invalid_argument(meshName(i, m.id) + ": world_from_mesh is not finite");
    }
    if (!m.vertices.allFinite()) {
      throw std::invalid_argument(meshName(i, m.id) + ": has a vertex that is not finite");
    }
  }

  const int rows = intrinsics_.height;
  const int cols = intrinsics_.width;
  if (!depth.isContinuous()) depth.release();  // a ROI view cannot be written as one buffer
  depth.create(rows, cols, CV_32FC1);
  // The buffer holds w = 1/z (larger = nearer) and starts at 1/z_far, so the depth test also
  // rejects everything beyond the far plane.
  const float w_far = static_cast<float>(1.0 / options_.z_far);
  depth.setTo(cv::Scalar(w_far));
  float* wbuffer = depth.ptr<float>();

  if (mask != nullptr) {
    if (!mask->isContinuous()) mask->release();
    mask->create(rows, cols, CV_32SC1);
    mask->setTo(cv::Scalar(0));
    renderScene<true>(scene, camera_from_world, wbuffer, mask->ptr<std::int32_t>());
  } else {
    renderScene<false>(scene, camera_from_world, wbuffer, nullptr);
  }

  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::size_t n = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  for (std::size_t i = 0; i < n; ++i) {
    const float w = wbuffer[i];
    wbuffer[i] = w > w_far ? 1.0f / w : nan;
  }
}

cv::Mat DepthRenderer::renderDepth(const std::vector<SceneMesh>& scene,
                                   const Eigen::Isometry3d& camera_from_world) {
  cv::Mat depth;
  render(scene, camera_from_world, depth);
  return depth;
}

template <bool kWriteMask>
void DepthRenderer::renderScene(const std::vector<SceneMesh>& scene,
                                const Eigen::Isometry3d& camera_from_world, float* wbuffer,
                                std::int32_t* mask) {
  const double scale = double(kSubpixelScale);
  for (std::size_t mesh_index = 0; mesh_index < scene.size(); ++mesh_index) {
    const SceneMesh& mesh = scene[mesh_index];
    const Eigen::Index num_triangles = mesh.triangles.cols();
    if (num_triangles == 0) continue;
    const Eigen::Index num_vertices = mesh.vertices.cols();
    const Eigen::Isometry3d camera_from_mesh = camera_from_world * mesh.world_from_mesh;
    const Eigen::Matrix3d r = camera_from_mesh.linear();
    const Eigen::Vector3d t = camera_from_mesh.translation();

    if (vertices_.size() < static_cast<std::size_t>(num_vertices)) vertices_.resize(num_vertices);
    for (Eigen::Index i = 0; i < num_vertices; ++i) {
      CameraVertex& v = vertices_[i];
      v.p = r * mesh.vertices.col(i) + t;
      if (!v.p.allFinite()) {  // only reachable through overflow of absurd coordinates
        throw std::invalid_argument(meshName(mesh_index, mesh.id) + ": vertex " +
                                    std::to_string(i) + " overflows in the camera frame");
      }
      v.outcode = outcode(v.p);
      if ((v.outcode & kClipMask) == 0) {
        // The only place where an original vertex is projected: every triangle that uses it sees
        // bit-identical snapped coordinates, which is what makes shared edges watertight.
        v.w = 1.0 / v.p.z();
        v.sx = std::llrint((intrinsics_.cx + intrinsics_.fx * v.p.x() * v.w) * scale);
        v.sy = std::llrint((intrinsics_.cy + intrinsics_.fy * v.p.y() * v.w) * scale);
      }
    }

    const int* tri = mesh.triangles.data();
    for (Eigen::Index k = 0; k < num_triangles; ++k, tri += 3) {
      const CameraVertex& a = vertices_[tri[0]];
      const CameraVertex& b = vertices_[tri[1]];
      const CameraVertex& c = vertices_[tri[2]];
      if ((a.outcode & b.outcode & c.outcode) != 0) continue;  // wholly outside one plane
      if (((a.outcode | b.outcode | c.outcode) & kClipMask) == 0) {
        rasterise<kWriteMask>({a.sx, a.sy, a.w}, {b.sx, b.sy, b.w}, {c.sx, c.sy, c.w}, mesh.id,
                              wbuffer, mask);
      } else {
        clipAndRasterise<kWriteMask>(a, b, c, mesh.id, wbuffer, mask);
      }
    }
  }
}

template <bool kWriteMask>
void DepthRenderer::clipAndRasterise(const CameraVertex& a, const CameraVertex& b,
                                     const CameraVertex& c, std::int32_t id, float* wbuffer,
                                     std::int32_t* mask) {
  // Sutherland–Hodgman against the planes that some vertex is outside of, in a fixed order.
  struct ClipVertex {
    Eigen::Vector3d p;
    const CameraVertex* original;  // null for a vertex created by clipping
    double distance;
  };
  ClipVertex buffers[2][kMaxPolygon + 1];
  ClipVertex* in = buffers[0];
  ClipVertex* out = buffers[1];
  in[0] = {a.p, &a, 0.0};
  in[1] = {b.p, &b, 0.0};
  in[2] = {c.p, &c, 0.0};
  int n = 3;
  const unsigned planes = (a.outcode | b.outcode | c.outcode) & kClipMask;
  for (int plane = 0; plane < kNumClipPlanes; ++plane) {
    if ((planes & (1u << plane)) == 0) continue;
    for (int i = 0; i < n; ++i) in[i].distance = planeDistance(plane, in[i].p);
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const ClipVertex& cur = in[i];
      const ClipVertex& next = in[(i + 1) % n];
      const bool cur_inside = cur.distance >= 0.0;
      const bool next_inside = next.distance >= 0.0;
      if (cur_inside) out[m++] = cur;
      if (cur_inside != next_inside) {
        // Always interpolate from the inside to the outside end, so that the two triangles sharing
        // this edge (which traverse it in opposite directions) compute the same point bit for bit.
        const ClipVertex& inside = cur_inside ? cur : next;
        const ClipVertex& outside = cur_inside ? next : cur;
        const double s = inside.distance / (inside.distance - outside.distance);
        out[m++] = {inside.p + s * (outside.p - inside.p), nullptr, 0.0};
      }
    }
    std::swap(in, out);
    n = m;
    if (n < 3) return;
  }

  ScreenVertex screen[kMaxPolygon];
  for (int i = 0; i < n; ++i) {
    if (in[i].original != nullptr) {
      const CameraVertex& o = *in[i].original;
      screen[i] = {o.sx, o.sy, o.w};  // unclipped vertex: reuse its cached projection
    } else {
      screen[i] = projectClipped(in[i].p);
    }
  }
  // The clipped polygon is convex: fan from vertex 0. Interior fan edges are exact in integer
  // arithmetic, so they leave no cracks either.
  for (int i = 1; i + 1 < n; ++i) {
    rasterise<kWriteMask>(screen[0], screen[i], screen[i + 1], id, wbuffer, mask);
  }
}

template <bool kWriteMask>
void DepthRenderer::rasterise(ScreenVertex v0, ScreenVertex v1, ScreenVertex v2, std::int32_t id,
                              float* wbuffer, std::int32_t* mask) const {
  std::int64_t area = (v1.x - v0.x) * (v2.y - v0.y) - (v1.y - v0.y) * (v2.x - v0.x);
  if (area == 0) return;  // degenerate (or edge-on): covers no pixel centre consistently
  if (area < 0) {         // no back-face culling: just make the winding positive
    std::swap(v1, v2);
    area = -area;
  }

  const int cols = intrinsics_.width;
  const int rows = intrinsics_.height;
  const std::int64_t min_x =
      std::max<std::int64_t>(ceilDiv(std::min({v0.x, v1.x, v2.x}), kSubpixelScale), 0);
  const std::int64_t max_x =
      std::min<std::int64_t>(floorDiv(std::max({v0.x, v1.x, v2.x}), kSubpixelScale), cols - 1);
  const std::int64_t min_y =
      std::max<std::int64_t>(ceilDiv(std::min({v0.y, v1.y, v2.y}), kSubpixelScale), 0);
  const std::int64_t max_y =
      std::min<std::int64_t>(floorDiv(std::max({v0.y, v1.y, v2.y}), kSubpixelScale), rows - 1);
  if (min_x > max_x || min_y > max_y) return;

  // Edge i is opposite vertex i, so its (unbiased) value / area is vertex i's barycentric weight.
  const Edge e0 = makeEdge(v1.x, v1.y, v2.x, v2.y);
  const Edge e1 = makeEdge(v2.x, v2.y, v0.x, v0.y);
  const Edge e2 = makeEdge(v0.x, v0.y, v1.x, v1.y);
  const std::int64_t px = min_x * kSubpixelScale;
  const std::int64_t py = min_y * kSubpixelScale;
  // Unbiased edge values at the first pixel centre of the bounding box.
  std::int64_t row0 = e0.a * (px - v1.x) + e0.b * (py - v1.y);
  std::int64_t row1 = e1.a * (px - v2.x) + e1.b * (py - v2.y);
  std::int64_t row2 = e2.a * (px - v0.x) + e2.b * (py - v0.y);
  const std::int64_t step_x0 = e0.a * kSubpixelScale, step_y0 = e0.b * kSubpixelScale;
  const std::int64_t step_x1 = e1.a * kSubpixelScale, step_y1 = e1.b * kSubpixelScale;
  const std::int64_t step_x2 = e2.a * kSubpixelScale, step_y2 = e2.b * kSubpixelScale;

  // 1/z is affine in screen space: w = (E0·w0 + E1·w1 + E2·w2) / area.
  const double inv_area = 1.0 / static_cast<double>(area);
  const double w_dx =
      (double(step_x0) * v0.w + double(step_x1) * v1.w + double(step_x2) * v2.w) * inv_area;
  const bool use_span = (max_x - min_x + 1) >= kSpanMinWidth;

  for (std::int64_t y = min_y; y <= max_y; ++y, row0 += step_y0, row1 += step_y1, row2 += step_y2) {
    const std::int64_t b0 = row0 + e0.bias;
    const std::int64_t b1 = row1 + e1.bias;
    const std::int64_t b2 = row2 + e2.bias;
    const double w_row =
        (double(row0) * v0.w + double(row1) * v1.w + double(row2) * v2.w) * inv_area;
    float* wrow = wbuffer + y * cols;
    std::int32_t* mrow = kWriteMask ? mask + y * cols : nullptr;

    if (use_span) {
      // Pixels k = x − min_x with b + step·k ≥ 0 for all three edges, solved exactly.
      std::int64_t k_lo = 0;
      std::int64_t k_hi = max_x - min_x;
      bool empty = false;
      const std::int64_t bs[3] = {b0, b1, b2};
      const std::int64_t ss[3] = {step_x0, step_x1, step_x2};
      for (int i = 0; i < 3; ++i) {
        if (ss[i] > 0) {
          k_lo = std::max(k_lo, ceilDiv(-bs[i], ss[i]));
        } else if (ss[i] < 0) {
          k_hi = std::min(k_hi, floorDiv(bs[i], -ss[i]));
        } else if (bs[i] < 0) {
          empty = true;
        }
      }
      if (empty || k_lo > k_hi) continue;
      double w = w_row + w_dx * double(k_lo);
      for (std::int64_t x = min_x + k_lo; x <= min_x + k_hi; ++x, w += w_dx) {
        const float wf = static_cast<float>(w);
        if (wf > wrow[x]) {
          wrow[x] = wf;
          if constexpr (kWriteMask) mrow[x] = id;
        }
      }
    } else {
      std::int64_t c0 = b0, c1 = b1, c2 = b2;
      double w = w_row;
      for (std::int64_t x = min_x; x <= max_x;
           ++x, c0 += step_x0, c1 += step_x1, c2 += step_x2, w += w_dx) {
        if ((c0 | c1 | c2) < 0) continue;  // some edge function negative: outside
        const float wf = static_cast<float>(w);
        if (wf > wrow[x]) {
          wrow[x] = wf;
          if constexpr (kWriteMask) mrow[x] = id;
        }
      }
    }
  }
}

}  // namespace graspldm_ros::sim

#include "graspldm_ros/core/yaml_util.h"
#include "graspldm_ros/data/object_library.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "graspldm_ros/core/hashing.h"
#include "graspldm_ros/core/mesh_primitives.h"
#include "object_library_geometry.h"

namespace graspldm_ros::data {
namespace {

using core::Mesh;
using Eigen::Vector2d;
using Eigen::Vector3d;
using geometry::MeshBuilder;
using geometry::Profile;
using Params = std::map<std::string, double>;

constexpr double kPi = 3.14159265358979323846;
constexpr int kMinTriangles = 200;
constexpr int kMaxTriangles = 4000;
/// Longest straight step along a profile or lattice (m): keeps side walls free of needles.
constexpr double kStep = 0.015;

// ---- hashing and random numbers ---------------------------------------------------------------

using core::fnv1a64;
using core::splitmix64;

/// std::mt19937_64's output sequence is fixed by the standard; the distributions are not, so
/// uniforms are made here from the top 53 bits.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  bool chance(double p) { return uniform() < p; }
  std::uint64_t bits53() { return engine_() >> 11; }  // exact as a double

 private:
  std::mt19937_64 engine_;
};

Rng rngFor(const ObjectDescriptor& object) {
  return Rng(splitmix64(object.seed) ^ fnv1a64(object.family));
}

/// What the config allows, with a little room so that polygon approximations of round shapes
/// (which measure up to 0.5 % narrower than the circle they sample) still land inside.
struct Limits {
  double min_width, max_width;
  double cap;  ///< largest dimension any part may take
};

Limits limitsOf(const ObjectLibraryConfig& c) {
  return {c.min_graspable_width * 1.03, c.max_graspable_width * 0.995, c.max_extent * 0.999};
}

/// The graspable width of a family: its realistic range where that meets the gripper's,
/// otherwise the end of the gripper's range nearest to it (a family too big or too small for
/// this gripper is resized to the closest it can hold, not dropped).
double sampleWidth(Rng& rng, const Limits& limits, double family_lo, double family_hi) {
  double lo = std::max(limits.min_width, family_lo), hi = std::min(limits.max_width, family_hi);
  if (lo > hi && family_lo > limits.max_width) {
    lo = std::max(limits.min_width, 0.8 * limits.max_width);
    hi = limits.max_width;
  } else if (lo > hi) {
    lo = limits.min_width;
    hi = std::min(limits.max_width, 1.25 * limits.min_width);
  }
  return rng.uniform(lo, hi);
}

double clampTo(double v, double lo, double hi) { return std::max(lo, std::min(v, hi)); }

// cos and sin of 2πk/n, exact at the quarter turns (so symmetric shapes stay exactly symmetric).
Vector2d unitCircle(int k, int n) {
  const int m = ((k % n) + n) % n;
  if (n % 4 == 0 && m % (n / 4) == 0) {
    static const double c[4] = {1.0, 0.0, -1.0, 0.0}, s[4] = {0.0, 1.0, 0.0, -1.0};
    return {c[m / (n / 4)], s[m / (n / 4)]};
  }
  const double a = 2.0 * kPi * m / n;
  return {std::cos(a), std::sin(a)};
}

double signedPow(double x, double e) { return x < 0.0 ? -std::pow(-x, e) : std::pow(x, e); }

// ---- families ---------------------------------------------------------------------------------
// Each family draws its dimensions from the object's Rng (sample) and turns them into a mesh
// (build); buildObjectMesh puts the result on the table and checks it.

Params sampleBox(Rng& rng, const Limits& lim) {
  const double w = sampleWidth(rng, lim, 0.02, 0.10);
  return {{"size_x", w},
          {"size_y", std::min(w * rng.uniform(1.0, 3.0), lim.cap)},
          {"size_z", clampTo(w * rng.uniform(0.4, 3.0), 0.015, lim.cap)}};
}
Mesh buildBox(const Params& p) {
  return core::makeBox(0.5 * Vector3d(p.at("size_x"), p.at("size_y"), p.at("size_z")), 5);
}

Params sampleCylinder(Rng& rng, const Limits& lim) {
  const double w = sampleWidth(rng, lim, 0.02, 0.09);
  return {{"radius", 0.5 * w}, {"height", clampTo(w * rng.uniform(0.6, 3.5), 0.02, lim.cap)}};
}
Mesh buildCylinder(const Params& p) {
  const double h = p.at("height");
  const int rings = static_cast<int>(clampTo(std::round(h / kStep), 2, 12));
  return core::makeCylinder(p.at("radius"), h, 48, rings);
}

// Round objects stop at 6 cm: a ball wider than that leaves under 1 cm either side in the
// Panda's 8 cm opening, and in the trial (table below, one vertical shake) such grasps mostly
// fail (panda400: spheres of 6-7 cm 44 % of their collision-free grasps, 80 % below).
constexpr double kMaxRoundWidth = 0.06;

Params sampleSphere(Rng& rng, const Limits& lim) {
  return {{"radius", 0.5 * sampleWidth(rng, lim, 0.03, kMaxRoundWidth)}};
}
Mesh buildSphere(const Params& p) { return core::makeIcosphere(p.at("radius"), 3); }

// Lying on its side (its resting pose): axis along x. At least 2.5 cm thick: a top-down grasp
// meets a lying capsule at its axis height, and the Panda's pads reach about 1 cm below the TCP,
// so a thinner one (pills of 1.7 cm: 0.4 % of samples collision-free, 22 % successes) can only be
// held on its upper half, where the normals leave the friction cone.
Params sampleCapsule(Rng& rng, const Limits& lim) {
  const double w = sampleWidth(rng, lim, 0.025, 0.06);
  return {{"radius", 0.5 * w}, {"length", clampTo(w * rng.uniform(0.5, 3.0), 0.005, lim.cap - w)}};
}
Mesh buildCapsule(const Params& p) {
  const double r = p.at("radius"), half = 0.5 * p.at("length");
  constexpr int kArc = 10;  // steps per quarter circle
  Profile profile{{0.0, -half - r}};
  for (int k = 1; k <= kArc; ++k) {
    const double b = -0.5 * kPi + 0.5 * kPi * k / kArc;
    profile.push_back({r * std::cos(b), -half + r * std::sin(b)});
  }
  profile.back() = {r, -half};
  geometry::appendLine(profile, {r, half}, kStep);
  for (int k = 1; k <= kArc; ++k) {
    const double b = 0.5 * kPi * k / kArc;
    profile.push_back({r * std::cos(b), half + r * std::sin(b)});
  }
  profile.back() = {0.0, half + r};
  MeshBuilder builder;
  geometry::revolve(builder, profile, 40, false);
  Eigen::Isometry3d lie = Eigen::Isometry3d::Identity();
  lie.linear() << 0, 0, 1, 0, 1, 0, -1, 0, 0;  // quarter turn about y: exact, det +1
  return builder.build().transformed(lie);
}

// Frustum (tapered cups, flower pots, lamp shades); a quarter stand on the narrow end, the rest
// on the wide end. The taper is drawn as the side's slope (radius lost per height, at most 0.2:
// 11°), as on such real objects: a parallel-jaw pair across the axis is antipodal only while the
// slope angle stays inside the friction cone (atan 0.5 = 26.6°) with room for the sampler's
// tilt, and the earlier draw (narrow end 10-70 % of the wide one, height from 0.6 × width) gave
// squat cones of 20-40° whose sides never were: 0 % successes on 3 of 17 objects.
// Standing on the narrow end, a frustum is top-heavy on a small base and tips over at the first
// touch of a pad (side grasps held 20-30 % against 80 % on upright ones), so those are a quarter,
// 1.1-1.4 widths tall and at least 0.75 as wide at the foot as at the top.
Params sampleCone(Rng& rng, const Limits& lim) {
  const double w = sampleWidth(rng, lim, 0.03, 0.09);
  const double wide = 0.5 * w;
  const bool inverted = rng.chance(0.25);
  // At least 5 cm tall (4.5 cm standing on the narrow end): on 3.5-4 cm cones the pads reach the
  // sloped side only a centimetre or two above the table (25-30 % successes against 35-40 %).
  const double height = inverted ? clampTo(w * rng.uniform(1.1, 1.4), 0.045, lim.cap)
                                 : clampTo(w * rng.uniform(1.3, 2.5), 0.05, lim.cap);
  const double slope = rng.uniform(0.03, 0.2);
  const double narrow = std::max(wide - slope * height, (inverted ? 0.75 : 0.35) * wide);
  return {{"bottom_radius", inverted ? narrow : wide},
          {"top_radius", inverted ? wide : narrow},
          {"height", height}};
}
Mesh buildCone(const Params& p) {
  const double rb = p.at("bottom_radius"), rt = p.at("top_radius"), h = p.at("height");
  Profile profile{{0.0, 0.0}};
  geometry::appendLine(profile, {rb, 0.0}, 2.0 * kStep);
  geometry::appendLine(profile, {rt, h}, kStep);
  geometry::appendLine(profile, {0.0, h}, 2.0 * kStep);
  // 32 columns: the hull has 64 vertices, what the Bullet trial keeps of a convex piece
  // (trial_protocol.yaml shapes.max_hull_vertices), so the labels are simulated on this mesh,
  // not on a 64-vertex subset of a 96-vertex one with uneven facets.
  MeshBuilder builder;
  geometry::revolve(builder, profile, 32, false);
  return builder.build();
}

// A thick ring lying flat (a donut, a bagel, a pipe fitting, a teething ring). The tube is at
// least 2.2 cm thick (where the outer size allows): lying flat, a ring is only as tall as its
// tube, and a top-down grasp needs the tube's equator about 1 cm above the table for the pads
// to reach it without touching the table. The earlier tubes of 0.8-1.6 cm (bangles) left under
// 1 % of the samples collision-free and 11 % successes. The hole stays open (tube ≤ 0.46 of the
// outer radius) but is too small for a finger, so the grasps span the whole ring: 5-5.5 cm
// across (at 6-6.4 cm, as with balls, a quarter of them held; rings of 5.6-6 cm kept 29-32 %
// successes, of 5-5.5 cm 35-40 %).
Params sampleTorus(Rng& rng, const Limits& lim) {
  const double outer = 0.5 * sampleWidth(rng, lim, 0.05, 0.055);
  const double tube = std::max(outer * rng.uniform(0.38, 0.46), std::min(0.011, 0.46 * outer));
  return {{"major_radius", outer - tube}, {"minor_radius", tube}};
}
Mesh buildTorus(const Params& p) {
  const double big = p.at("major_radius"), r = p.at("minor_radius");
  constexpr int kLoop = 32;
  Profile profile;
  for (int k = 0; k < kLoop; ++k) {
    const Vector2d u = unitCircle(k, kLoop);
    profile.push_back({big + r * u.x(), r * u.y()});  // counter-clockwise: solid on the left
  }
  MeshBuilder builder;
  geometry::revolve(builder, profile, 48, true);
  return builder.build();
}

// Mug: one manifold. The cup is a surface of revolution (outer wall, rim, inner wall, inner
// bottom); the handle is a tube swept along a half ellipse in the x-z plane whose two end rings
// ARE the boundaries of two rectangular openings (4 columns × 2 rows of wall quads) left in the
// outer wall, so there are no overlapping solids and the volume is exact.
Params sampleMug(Rng& rng, const Limits& lim) {
  const double w = sampleWidth(rng, lim, 0.045, 0.09);
  const double radius = 0.5 * w;
  const double height = clampTo(w * rng.uniform(0.8, 1.4), 0.05, lim.cap);
  const double wall = std::min(rng.uniform(0.0025, 0.005), 0.15 * radius);
  const double bottom = std::min(rng.uniform(0.004, 0.008), 0.15 * height);
  const double hz = clampTo(rng.uniform(0.0035, 0.0055), 0.0015, 0.15 * radius);
  const double handle_width = clampTo(rng.uniform(0.010, 0.016), 0.3 * radius, 0.8 * radius);
  // Columns chosen so that 4 of them span the handle's width at the wall.
  const double dtheta = 0.5 * std::asin(0.5 * handle_width / radius);
  const int segments = static_cast<int>(clampTo(std::round(2.0 * kPi / dtheta), 40, 64));
  const double hn = 0.85 * hz;  // tube half thickness in the bending plane
  const double z_top = height - std::min(rng.uniform(0.008, 0.014), 0.2 * height) - hz;
  const double z_bot_min = 0.002 + hz + 0.004;
  // The tube's inner side must not fold: curvature radii of the half ellipse ≥ 1.5 hn.
  const double b_min = std::max(1.5 * hn, hn + 0.005);
  const double b_max = std::max(b_min, 0.5 * (z_top - z_bot_min));
  const double b = clampTo(height * rng.uniform(0.22, 0.33), b_min, b_max);
  const double offset = std::max(0.002, 0.08 * radius);
  const double reach_room = lim.cap - 2.0 * radius - offset - hn;
  const double a = std::min(
      clampTo(rng.uniform(0.016, 0.026), std::sqrt(1.5 * hn * b), b * b / (1.5 * hn)), reach_room);
  return {{"radius", radius},
          {"height", height},
          {"wall", wall},
          {"bottom", bottom},
          {"segments", static_cast<double>(segments)},
          {"handle_top", z_top},
          {"handle_bottom", z_top - 2.0 * b},
          {"handle_half_height", hz},
          {"handle_reach", a},
          {"handle_offset", offset}};
}
Mesh buildMug(const Params& p) {
  const double R = p.at("radius"), H = p.at("height"), t = p.at("wall"), tb = p.at("bottom");
  const int n = static_cast<int>(p.at("segments"));
  const double zt = p.at("handle_top"), zb = p.at("handle_bottom"), hz = p.at("handle_half_height");
  const double a = p.at("handle_reach"), offset = p.at("handle_offset");
  const double chamfer = std::min(0.002, 0.5 * tb);
  const double fillet = std::min(0.003, 0.3 * (R - t));

  Profile profile{{0.0, 0.0}};
  geometry::appendLine(profile, {R - chamfer, 0.0}, kStep);
  profile.push_back({R, chamfer});
  std::vector<double> zs;
  geometry::appendSteps(zs, chamfer, zb - hz, kStep);
  const int first = static_cast<int>(profile.size());              // profile index of zs[0]
  const int bottom_row = first + static_cast<int>(zs.size()) - 1;  // z = zb − hz
  zs.push_back(zb);
  geometry::appendSteps(zs, zb, zb + hz, kStep);
  geometry::appendSteps(zs, zb + hz, zt - hz, kStep);
  const int top_row = first + static_cast<int>(zs.size()) - 1;  // z = zt − hz
  zs.push_back(zt);
  zs.push_back(zt + hz);
  geometry::appendSteps(zs, zt + hz, H, kStep);
  for (double z : zs) profile.push_back({R, z});
  profile.push_back({R - t, H});
  geometry::appendLine(profile, {R - t, tb + fillet}, 1.5 * kStep);
  profile.push_back({R - t - fillet, tb});
  geometry::appendLine(profile, {0.0, tb}, kStep);
  if (profile[static_cast<std::size_t>(bottom_row)].y() != zb - hz ||
      profile[static_cast<std::size_t>(top_row) + 2].y() != zt + hz) {
    throw std::logic_error("mug: handle rows misplaced");
  }

  // Openings: profile spans row, row + 1 and columns −2 … 1 (θ from −2Δθ to 2Δθ) at each end.
  auto in_opening = [&](int i, int j) {
    const bool column = j >= n - 2 || j <= 1;
    return column &&
           ((i >= bottom_row && i <= bottom_row + 1) || (i >= top_row && i <= top_row + 1));
  };
  MeshBuilder builder;
  const auto rows = geometry::revolve(builder, profile, n, false, in_opening);

  // Opening boundary as (row offset, column offset) in counter-clockwise order in the tube's
  // cross-section frame (ŷ, N); at the top end N = +z, at the bottom end N = −z.
  struct Corner {
    int dr, dc;
    double u, v;
  };
  std::vector<Corner> loop;
  const double s2 = unitCircle(2, n).y();
  for (int dr = -1; dr <= 1; ++dr) {
    for (int dc = -2; dc <= 2; ++dc) {
      if (std::abs(dr) == 1 || std::abs(dc) == 2) {
        loop.push_back({dr, dc, unitCircle(dc, n).y() / s2, static_cast<double>(dr)});
      }
    }
  }
  std::sort(loop.begin(), loop.end(), [](const Corner& x, const Corner& y) {
    return std::atan2(x.v, x.u) < std::atan2(y.v, y.u);
  });
  auto opening = [&](int centre_row, int sign) {
    std::vector<int> ring;
    for (const Corner& c : loop) {
      ring.push_back(rows[static_cast<std::size_t>(centre_row + sign * c.dr)]
                         [static_cast<std::size_t>((c.dc + n) % n)]);
    }
    return ring;
  };

  // The tube: elliptic cross-section slightly inside the opening, swept from the top opening
  // out along the half ellipse and back into the bottom opening.
  const double hy = 0.85 * R * s2, hn = 0.85 * hz;
  const double zc = 0.5 * (zt + zb), b = 0.5 * (zt - zb);
  std::vector<std::vector<int>> tube{opening(top_row + 1, +1)};
  constexpr int kSweep = 16;
  for (int m = 0; m <= kSweep; ++m) {
    const double phi = 0.5 * kPi - kPi * m / kSweep;
    const Vector3d centre(R + offset + a * std::cos(phi), 0.0, zc + b * std::sin(phi));
    const Vector3d tangent = Vector3d(a * std::sin(phi), 0.0, -b * std::cos(phi)).normalized();
    const Vector3d normal(-tangent.z(), 0.0, tangent.x());  // tangent × ŷ
    std::vector<int> ring;
    for (const Corner& c : loop) {
      const double len = std::hypot(c.u, c.v);
      ring.push_back(builder.addVertex(centre + hy * (c.u / len) * Vector3d::UnitY() +
                                       hn * (c.v / len) * normal));
    }
    tube.push_back(ring);
  }
  tube.push_back(opening(bottom_row + 1, -1));
  geometry::connectRings(builder, tube);
  return builder.build();
}

// Small bowl / dish: flaring wall (r grows fast near the foot, vertical at the rim), flat rim.
Params sampleBowl(Rng& rng, const Limits& lim) {
  const double w = sampleWidth(rng, lim, 0.05, 0.16);
  const double radius = 0.5 * w;
  const double height = clampTo(w * rng.uniform(0.35, 0.6), 0.02, lim.cap);
  return {{"radius", radius},
          {"height", height},
          {"foot_radius", radius * rng.uniform(0.4, 0.6)},
          {"wall", std::min(rng.uniform(0.003, 0.005), 0.1 * radius)},
          {"bottom", std::min(rng.uniform(0.004, 0.007), 0.25 * height)}};
}
Mesh buildBowl(const Params& p) {
  const double R = p.at("radius"), H = p.at("height"), rf = p.at("foot_radius");
  const double t = p.at("wall"), tb = p.at("bottom");
  const double ri = rf - t;  // inner bottom radius: offsets the wall by ≥ t everywhere
  auto flare = [](double s) { return 1.0 - (1.0 - s) * (1.0 - s); };
  constexpr int kRows = 10;
  Profile profile{{0.0, 0.0}};
  geometry::appendLine(profile, {rf, 0.0}, kStep);
  for (int k = 1; k <= kRows; ++k) {
    const double s = static_cast<double>(k) / kRows;
    profile.push_back({rf + (R - rf) * flare(s), H * s});
  }
  profile.back() = {R, H};
  profile.push_back({R - t, H});
  for (int k = kRows - 1; k >= 0; --k) {
    const double s = static_cast<double>(k) / kRows;
    profile.push_back({ri + (R - t - ri) * flare(s), tb + (H - tb) * s});
  }
  profile.back() = {ri, tb};
  geometry::appendLine(profile, {0.0, tb}, kStep);
  MeshBuilder builder;
  geometry::revolve(builder, profile, 56, false);
  return builder.build();
}

// Bottle: body, cosine shoulder, neck and a screw cap slightly wider than the neck, closed.
Params sampleBottle(Rng& rng, const Limits& lim) {
  const double w = sampleWidth(rng, lim, 0.03, 0.09);
  const double radius = 0.5 * w;
  const double height = clampTo(w * rng.uniform(2.2, 4.5), 0.08, lim.cap);
  const double neck =
      clampTo(radius * rng.uniform(0.3, 0.5), std::min(0.008, 0.4 * radius), 0.6 * radius);
  return {{"radius", radius},
          {"height", height},
          {"neck_radius", neck},
          {"cap_radius", neck + std::min(rng.uniform(0.0008, 0.002), 0.15 * radius)},
          {"cap_height", height * rng.uniform(0.06, 0.1)},
          {"neck_height", height * rng.uniform(0.08, 0.15)},
          {"shoulder_height", height * rng.uniform(0.12, 0.25)}};
}
Mesh buildBottle(const Params& p) {
  const double R = p.at("radius"), H = p.at("height"), rn = p.at("neck_radius");
  const double rc = p.at("cap_radius"), hc = p.at("cap_height");
  const double hn = p.at("neck_height"), hs = p.at("shoulder_height");
  const double body = H - hc - hn - hs, chamfer = std::min(0.003, 0.1 * R);
  Profile profile{{0.0, 0.0}};
  geometry::appendLine(profile, {R - chamfer, 0.0}, kStep);
  profile.push_back({R, chamfer});
  geometry::appendLine(profile, {R, body}, kStep);
  constexpr int kShoulder = 8;
  for (int k = 1; k <= kShoulder; ++k) {
    const double s = static_cast<double>(k) / kShoulder;
    profile.push_back({rn + (R - rn) * 0.5 * (1.0 + std::cos(kPi * s)), body + hs * s});
  }
  profile.back() = {rn, body + hs};
  geometry::appendLine(profile, {rn, H - hc}, kStep);
  profile.push_back({rc, H - hc});
  geometry::appendLine(profile, {rc, H}, kStep);
  geometry::appendLine(profile, {0.0, H}, kStep);
  MeshBuilder builder;
  geometry::revolve(builder, profile, 48, false);
  return builder.build();
}

// Superellipsoid, upright: |x/a|^(2/e2) + |y/b|^(2/e2) raised to e2/e1, plus |z/c|^(2/e1) = 1.
// e2 ≤ 1 keeps every horizontal section between an ellipse and a rectangle, so the narrowest
// width is 2a; e1 ≤ 1.4 would keep the solid convex, 1.1 is drawn (see below).
Params sampleSuperquadric(Rng& rng, const Limits& lim) {
  // Rounded like the balls and blobs: at most 6 cm wide (a 6.2 cm one held 33 % of its
  // collision-free grasps), at most 1.4 times as long as wide (the long rounded ones, 1.5-1.6,
  // were the weakest left: 25-31 %).
  const double a = 0.5 * sampleWidth(rng, lim, 0.02, kMaxRoundWidth);
  // At least 3.2 cm tall: flat ones (1.6-2.4 cm) gave 3-28 % successes, the pads touching the
  // table before they reach the equator.
  return {{"semi_x", a},
          {"semi_y", std::min(a * rng.uniform(1.0, 1.4), 0.5 * lim.cap)},
          {"semi_z", clampTo(a * rng.uniform(0.5, 2.5), 0.016, 0.5 * lim.cap)},
          // ≤ 1.1: pointed (diamond-like) profiles, up to the convexity limit 1.4, slope the
          // sides away from the pads (27-35 % successes against 40-55 % for the rest).
          {"exponent_vertical", rng.uniform(0.25, 1.1)},
          {"exponent_horizontal", rng.uniform(0.25, 1.0)}};
}
Mesh buildSuperquadric(const Params& p) {
  const double a = p.at("semi_x"), b = p.at("semi_y"), c = p.at("semi_z");
  const double e1 = p.at("exponent_vertical"), e2 = p.at("exponent_horizontal");
  constexpr int kRows = 25, kColumns = 48;  // rows include the equator; columns the axes
  MeshBuilder builder;
  geometry::latLongSurface(builder, kRows, kColumns, [&](int i, int j) {
    // η = −π/2 + π i/(rows−1), as a point of the unit circle with exact quarter turns.
    const Vector2d eta = unitCircle(i - (kRows - 1) / 2, 4 * (kRows - 1) / 2);
    const Vector2d omega = unitCircle(j, kColumns);
    const double ce = signedPow(eta.x(), e1);
    return Vector3d(a * ce * signedPow(omega.x(), e2), b * ce * signedPow(omega.y(), e2),
                    c * signedPow(eta.y(), e1));
  });
  return builder.build();
}

// Convex blob (a pebble, a cut stone): the qhull hull of 13-24 random points near the surface
// of a random ellipsoid and their mirror images through its centre, stretched in x-y to the
// drawn graspable width (measured, so exact) and in z to its height, each triangle then split in
// four (same surface, ≥ 200 triangles). Why this shape:
//   - centrally symmetric: every facet has a parallel facet opposite it, so an antipodal pair
//     across the blob meets two parallel faces, as on a box, where the earlier hull of 220-320
//     unpaired points met two facets at random relative tilts: the pads then touch a point each,
//     and the object squirts out while they close (10-30 % of collision-free grasps held on
//     wide or tall blobs; 12 of 26 objects under 25 % successes);
//   - at most 48 hull vertices: the Bullet trial reduces each convex piece to 64 vertices
//     (trial_protocol.yaml shapes.max_hull_vertices), so a finer hull is not the shape the
//     labels are simulated on; this one is, vertex for vertex.
// Widths stop at 6 cm like the other round objects.
Params sampleConvexBlob(Rng& rng, const Limits& lim) {
  const double w = sampleWidth(rng, lim, 0.02, kMaxRoundWidth);
  // The long side is at most elongation / 0.85 times the width (radial jitter ≥ 0.85).
  const double elong = std::min(rng.uniform(1.0, 1.8), 0.85 * lim.cap / w);
  return {{"width", w},
          {"elongation", elong},
          // At least 3 cm tall: a 2.5 cm one needed 220 surface samples per kept grasp (the pads
          // meet the table), ten times the others.
          {"height", clampTo(w * rng.uniform(0.6, 1.8), 0.03, lim.cap)},
          {"points", 2.0 * std::floor(rng.uniform(13.0, 25.0))},  // mirrored pairs × 2
          {"shape_seed", static_cast<double>(rng.bits53())}};
}
Mesh buildConvexBlob(const Params& p) {
  Rng rng(static_cast<std::uint64_t>(p.at("shape_seed")));
  const double elong = p.at("elongation");
  const int pairs = static_cast<int>(p.at("points")) / 2;
  Mesh hull;
  for (int attempt = 0; attempt < 8 && !hull.check().closed; ++attempt) {
    std::vector<Vector3d> points;
    for (int k = 0; k < pairs; ++k) {
      const double z = rng.uniform(-1.0, 1.0), phi = rng.uniform(0.0, 2.0 * kPi);
      const double s = std::sqrt(std::max(0.0, 1.0 - z * z)), radial = rng.uniform(0.85, 1.0);
      const Vector3d v(radial * s * std::cos(phi), radial * elong * s * std::sin(phi), radial * z);
      points.push_back(v);
      points.push_back(-v);
    }
    hull = geometry::convexHull(points);
  }
  if (!hull.check().closed) throw ObjectLibraryError("convex_blob: qhull gave no closed hull");
  const double scale_xy = p.at("width") / geometry::minHorizontalWidth(hull.vertices());
  const Eigen::AlignedBox3d box = hull.boundingBox();
  const double scale_z = p.at("height") / (box.max().z() - box.min().z());
  Eigen::Isometry3d stretch = Eigen::Isometry3d::Identity();
  stretch.linear() = Vector3d(scale_xy, scale_xy, scale_z).asDiagonal();  // positive: keeps winding
  Mesh out = hull.transformed(stretch);
  while (out.numTriangles() < static_cast<std::size_t>(kMinTriangles))
    out = geometry::subdivide(out);
  return out;
}

// L and ⊥ profiles in the x-z plane, standing on the long foot / bar, extruded along y by the
// graspable depth: a single prism built cell by cell, not overlapping boxes.
double extrusionStep(double length, double height) { return std::max(length, height) / 16.0; }

// Brackets and profiles 1.5-2.8 cm deep, 6-13 cm long, with arms, feet, bars and stems 1.5-3 cm
// thick. Deeper (3.4-6 cm) and longer (up to 16 cm) ones with 1.2 cm arms (panda400: 7 of 14
// L-shapes under 25 %) are heavy for their thin parts: held by a pad far from the centre of
// mass they swing out of the grip, and the thin arms are where the trial's convex decomposition
// stands proud of the mesh (starts counted as colliding though FCL finds the pose free). Thin
// profiles (1.5-2 cm deep) hold 70-97 % of their collision-free grasps, 2.4-3.5 cm ones 36-45 %.
constexpr double kProfileDepthMax = 0.028, kProfileLengthMax = 0.13;
constexpr double kProfileThicknessMin = 0.015, kProfileThicknessMax = 0.03;

Params sampleLShape(Rng& rng, const Limits& lim) {
  const double depth = sampleWidth(rng, lim, 0.015, kProfileDepthMax);
  const double length = clampTo(rng.uniform(0.06, kProfileLengthMax), 1.3 * depth, lim.cap);
  const double foot =
      std::min(rng.uniform(kProfileThicknessMin, kProfileThicknessMax), 0.4 * length);
  const double height = clampTo(rng.uniform(0.05, 0.16), foot + 0.02, lim.cap);
  return {{"depth", depth},
          {"length", length},
          {"height", height},
          {"foot_thickness", foot},
          {"arm_thickness",
           std::min(rng.uniform(kProfileThicknessMin, kProfileThicknessMax), 0.4 * length)}};
}
Mesh buildLShape(const Params& p) {
  const double length = p.at("length"), height = p.at("height"), depth = p.at("depth");
  const double tf = p.at("foot_thickness"), ta = p.at("arm_thickness");
  const double step = extrusionStep(length, height);
  std::vector<double> xs{0.0}, zs{0.0};
  geometry::appendSteps(xs, 0.0, ta, step);
  geometry::appendSteps(xs, ta, length, step);
  geometry::appendSteps(zs, 0.0, tf, step);
  geometry::appendSteps(zs, tf, height, step);
  const int ny = std::max(1, static_cast<int>(std::ceil(depth / step)));
  return geometry::extrudeCells(
      xs, zs, [&](double x, double z) { return x < ta || z < tf; }, depth, ny);
}

Params sampleTShape(Rng& rng, const Limits& lim) {
  const double depth = sampleWidth(rng, lim, 0.015, kProfileDepthMax);
  const double length = clampTo(rng.uniform(0.06, kProfileLengthMax), 1.3 * depth, lim.cap);
  const double bar = rng.uniform(kProfileThicknessMin, kProfileThicknessMax);
  const double stem =
      std::min(rng.uniform(kProfileThicknessMin, kProfileThicknessMax), 0.5 * length);
  const double height = clampTo(rng.uniform(0.05, 0.15), bar + 0.02, lim.cap);
  // Stem off centre by up to 20 % of the room either side.
  const double x0 = 0.5 * (length - stem) * (1.0 + rng.uniform(-0.2, 0.2));
  return {{"depth", depth},       {"length", length},       {"height", height},
          {"bar_thickness", bar}, {"stem_thickness", stem}, {"stem_offset", x0}};
}
Mesh buildTShape(const Params& p) {
  const double length = p.at("length"), height = p.at("height"), depth = p.at("depth");
  const double tb = p.at("bar_thickness"), ts = p.at("stem_thickness"), x0 = p.at("stem_offset");
  const double step = extrusionStep(length, height);
  std::vector<double> xs{0.0}, zs{0.0};
  geometry::appendSteps(xs, 0.0, x0, step);
  geometry::appendSteps(xs, x0, x0 + ts, step);
  geometry::appendSteps(xs, x0 + ts, length, step);
  geometry::appendSteps(zs, 0.0, tb, step);
  geometry::appendSteps(zs, tb, height, step);
  const int ny = std::max(1, static_cast<int>(std::ceil(depth / step)));
  return geometry::extrudeCells(
      xs, zs, [&](double x, double z) { return z < tb || (x > x0 && x < x0 + ts); }, depth, ny);
}

// ---- household-like families --------------------------------------------------------------------
// Shapes the primitives above miss and scanned household objects have (YCB: banana, mustard
// bottle, scissors, soup can, hammer, drill): bent, flat, handled, too big for the opening,
// squeezed bottles and bumpy fruit. Sizes are the real objects' where the config allows them,
// scaled down as a whole where max_extent does not. Some are deliberately wider than the
// opening in every direction but one, or all: large_box, wide_can, lids among the plates, pans
// and hammers (held by the handle only); the model has to learn where nothing holds.

/// Uniform scale that brings a realistic size down to what the config allows (never up).
double fitScale(double size, const Limits& lim) { return std::min(1.0, lim.cap * 0.97 / size); }

// Banana, cucumber, bent pipe: a round tube swept along a circular arc lying on the table,
// thickest in the middle and closing at both ends, optionally with five shallow ridges (a
// banana's cross-section). The hull's narrowest width is at most the arc's sagitta plus the
// thickness, kept inside the opening by flattening the bend.
Params sampleCurvedTube(Rng& rng, const Limits& lim) {
  const double d = sampleWidth(rng, lim, 0.025, 0.045);
  const double length = std::min(std::max(rng.uniform(0.10, 0.20), 3.0 * d), 0.97 * lim.cap);
  double bend = rng.uniform(0.4, 1.4);
  const double ridges = rng.chance(0.5) ? rng.uniform(0.03, 0.08) : 0.0;
  const double ridge = clampTo(ridges, 0.0, 0.95 * lim.max_width / d - 1.0);
  auto sagitta = [&](double t) { return length / t * (1.0 - std::cos(0.5 * t)); };
  while (bend > 0.02 && sagitta(bend) + d * (1.0 + ridge) > 0.97 * lim.max_width) bend *= 0.9;
  return {{"thickness", d},
          {"length", length},
          {"bend", bend},
          {"ridge", ridge},
          {"taper", rng.uniform(0.3, 0.55)}};
}
Mesh buildCurvedTube(const Params& p) {
  const double length = p.at("length"), theta = p.at("bend"), r = 0.5 * p.at("thickness");
  const double ridge = p.at("ridge"), taper = p.at("taper");
  const double rho = length / theta;
  constexpr int kRings = 28, kColumns = 24;
  // Rings crowd towards the ends, where the radius changes fastest.
  auto at = [&](int i) { return 0.5 * (1.0 - std::cos(kPi * i / (kRings + 1))); };
  auto centre = [&](double u) {
    const double phi = theta * (u - 0.5);
    return Vector3d(rho * std::sin(phi), -rho * std::cos(phi), 0.0);
  };
  MeshBuilder builder;
  geometry::ringStack(builder, kRings, kColumns, centre(0.0), centre(1.0), [&](int i, int j) {
    const double u = at(i + 1), phi = theta * (u - 0.5);
    // (n, b, t) right-handed with t along the arc: columns run counter-clockwise about t.
    const Vector3d n(-std::sin(phi), std::cos(phi), 0.0), b = Vector3d::UnitZ();
    const Vector2d c = unitCircle(j, kColumns);
    const double ridged = 1.0 + ridge * 0.5 * (1.0 + unitCircle(5 * j, kColumns).x());
    const double radius = r * std::pow(4.0 * u * (1.0 - u), taper) * ridged;
    return Vector3d(centre(u) + radius * (c.x() * n + c.y() * b));
  });
  return builder.build();
}

// Flat things lying on the table, 5-20 mm thick: knives and spatulas (handle + blade), scissors
// (two rings and a blade: two holes), lids (a disc with a tab, wider than the opening) and
// openers or tags (a rounded plate with one or two holes). The outline is a union of discs,
// capsules and rounded rectangles less round holes, traced by marching squares and extruded.
struct PlateShape {
  struct Round {
    double x, y, r;
  };
  struct Capsule {
    double ax, ay, bx, by, r;
  };
  struct RoundBox {
    double x, y, hx, hy, r;
  };
  std::vector<Round> discs, holes;
  std::vector<Capsule> capsules;
  std::vector<RoundBox> boxes;
  double feature = 1.0;  ///< thinnest part (wall round a hole, blade, handle), m

  double operator()(double x, double y) const {
    double f = 1e9;
    for (const Round& c : discs) f = std::min(f, std::hypot(x - c.x, y - c.y) - c.r);
    for (const Capsule& c : capsules) {
      const Vector2d a(c.ax, c.ay), ab = Vector2d(c.bx, c.by) - a, q = Vector2d(x, y) - a;
      const double t = clampTo(q.dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      f = std::min(f, (q - t * ab).norm() - c.r);
    }
    for (const RoundBox& b : boxes) {
      const double qx = std::abs(x - b.x) - (b.hx - b.r), qy = std::abs(y - b.y) - (b.hy - b.r);
      f = std::min(f, std::hypot(std::max(qx, 0.0), std::max(qy, 0.0)) +
                          std::min(std::max(qx, qy), 0.0) - b.r);
    }
    for (const Round& h : holes) f = std::max(f, h.r - std::hypot(x - h.x, y - h.y));
    return f;
  }
  /// Points on every solid's outline: their hull is the plate's (holes do not change it).
  std::vector<Vector3d> outlinePoints() const {
    std::vector<Vector3d> out;
    auto circle = [&](double x, double y, double r) {
      for (int k = 0; k < 64; ++k) {
        const Vector2d u = unitCircle(k, 64);
        out.emplace_back(x + r * u.x(), y + r * u.y(), 0.0);
      }
    };
    for (const Round& c : discs) circle(c.x, c.y, c.r);
    for (const Capsule& c : capsules) {
      circle(c.ax, c.ay, c.r);
      circle(c.bx, c.by, c.r);
    }
    for (const RoundBox& b : boxes) {
      for (int sx = -1; sx <= 1; sx += 2) {
        for (int sy = -1; sy <= 1; sy += 2)
          circle(b.x + sx * (b.hx - b.r), b.y + sy * (b.hy - b.r), b.r);
      }
    }
    return out;
  }
};

PlateShape plateShape(const Params& p) {
  const int kind = static_cast<int>(p.at("kind"));
  const double s = p.at("scale");
  PlateShape shape;
  if (kind == 0) {  // knife / spatula
    const double hl = p.at("handle_length"), hw = p.at("handle_width");
    const double bl = p.at("blade_length"), bw = p.at("blade_width");
    shape.capsules.push_back({0.0, 0.0, s * hl, 0.0, 0.5 * s * hw});
    shape.boxes.push_back({s * (hl + 0.5 * bl), 0.0, 0.5 * s * bl, 0.5 * s * bw,
                           p.at("corner") * 0.5 * s * std::min(bl, bw)});
    shape.feature = s * std::min(hw, bw);
  } else if (kind == 1) {  // scissors
    const double ro = p.at("ring_radius"), ri = p.at("hole_radius");
    const double bl = p.at("blade_length"), bw = p.at("blade_width");
    for (int side = -1; side <= 1; side += 2) {
      shape.discs.push_back({0.0, side * 0.95 * s * ro, s * ro});
      shape.holes.push_back({0.0, side * 0.95 * s * ro, s * ri});
    }
    shape.discs.push_back({s * 1.2 * ro, 0.0, 0.7 * s * bw});  // the pivot
    shape.capsules.push_back({s * 0.6 * ro, 0.0, s * (1.2 * ro + bl), 0.0, 0.5 * s * bw});
    shape.feature = s * std::min(ro - ri, bw);
  } else if (kind == 2) {  // lid with a tab
    const double rl = p.at("lid_radius"), tl = p.at("tab_length"), tw = p.at("tab_width");
    shape.discs.push_back({0.0, 0.0, s * rl});
    shape.capsules.push_back({0.0, 0.0, s * (rl + tl), 0.0, 0.5 * s * tw});
    shape.feature = s * tw;
  } else {  // opener / tag: rounded plate, holes along its axis near one end
    const double l = p.at("plate_length"), w = p.at("plate_width"), rh = p.at("hole_radius");
    shape.boxes.push_back({0.0, 0.0, 0.5 * s * l, 0.5 * s * w, p.at("corner") * 0.5 * s * w});
    const int holes = static_cast<int>(p.at("holes"));
    for (int k = 0; k < holes; ++k)
      shape.holes.push_back({s * (0.5 * l - 0.5 * w - 2.6 * rh * k), 0.0, s * rh});
    shape.feature = s * std::min(0.5 * w - rh, 0.6 * rh);
  }
  return shape;
}

Params samplePlate(Rng& rng, const Limits& lim) {
  const int kind = static_cast<int>(std::floor(rng.uniform(0.0, 4.0)));
  Params p{{"kind", kind}, {"thickness", rng.uniform(0.005, 0.02)}, {"scale", 1.0}};
  if (kind == 0) {
    const bool spatula = rng.chance(0.5);
    p["handle_length"] = rng.uniform(0.08, 0.11);
    p["handle_width"] = rng.uniform(0.015, 0.025);
    p["blade_length"] = spatula ? rng.uniform(0.05, 0.08) : rng.uniform(0.07, 0.10);
    p["blade_width"] = spatula ? rng.uniform(0.045, 0.075) : rng.uniform(0.015, 0.03);
    p["corner"] = rng.uniform(0.2, 0.9);
    p["holes"] = 0;
  } else if (kind == 1) {
    p["ring_radius"] = rng.uniform(0.013, 0.018);
    p["hole_radius"] = p["ring_radius"] * rng.uniform(0.5, 0.62);
    p["blade_length"] = rng.uniform(0.06, 0.10);
    p["blade_width"] = rng.uniform(0.012, 0.02);
    p["holes"] = 2;
  } else if (kind == 2) {
    // Wider than the opening: held, if at all, across its thickness at the rim.
    p["lid_radius"] = 0.5 * rng.uniform(1.2, 1.7) * lim.max_width;
    p["tab_length"] = rng.uniform(0.01, 0.02);
    p["tab_width"] = rng.uniform(0.012, 0.02);
    p["holes"] = 0;
  } else {
    p["plate_length"] = rng.uniform(0.08, 0.14);
    p["plate_width"] = rng.uniform(0.03, 0.06);
    p["hole_radius"] = p["plate_width"] * rng.uniform(0.12, 0.22);
    p["corner"] = rng.uniform(0.3, 1.0);
    p["holes"] = rng.chance(0.5) ? 2 : 1;
  }
  p["thickness"] = std::min(p["thickness"], 0.25 * lim.cap);
  // Scale: into the opening where the kind is meant to fit (all but lids), then into max_extent.
  const PlateShape shape = plateShape(p);
  const std::vector<Vector3d> outline = shape.outlinePoints();
  Eigen::Matrix3Xd points(3, static_cast<Eigen::Index>(outline.size()));
  for (std::size_t k = 0; k < outline.size(); ++k)
    points.col(static_cast<Eigen::Index>(k)) = outline[k];
  const double width = geometry::minHorizontalWidth(points);
  const Eigen::Vector3d size = points.rowwise().maxCoeff() - points.rowwise().minCoeff();
  double s = 1.0;
  if (kind != 2 && width > 0.98 * lim.max_width) s = 0.98 * lim.max_width / width;
  if (kind != 2 && width < 1.05 * lim.min_width) s = 1.05 * lim.min_width / width;
  p["scale"] = std::min(s, 0.97 * lim.cap / size.maxCoeff());
  return p;
}
Mesh buildPlate(const Params& p) {
  const PlateShape shape = plateShape(p);
  const std::vector<Vector3d> outline = shape.outlinePoints();
  Eigen::AlignedBox3d box;
  for (const Vector3d& v : outline) box.extend(v);
  // Cells: about 700 over the bounding box (the triangle budget), at least 2.2 across the
  // thinnest part (so walls round holes and blades stay one connected piece).
  const Vector3d size = box.sizes();
  double cell = std::min(std::sqrt(size.x() * size.y() / 700.0), shape.feature / 2.2);
  for (int attempt = 0;; ++attempt) {
    const double m = 2.0 * cell;
    Mesh mesh =
        geometry::extrudeRegion(shape, box.min().x() - m, box.min().y() - m, box.max().x() + m,
                                box.max().y() + m, cell, p.at("thickness"));
    if (mesh.numTriangles() <= static_cast<std::size_t>(kMaxTriangles) || attempt == 4) return mesh;
    cell *= 1.2;
  }
}

// Handled objects, each one closed surface: a body of revolution with a tube stitched into an
// opening left in its side (the mug's construction with one end), so the union is exact with
// no overlapping parts. Hammer and mallet (head + handle, lying, tilted onto the handle's end),
// saucepan or cup with a side handle (wider than the opening: held by the handle or the rim),
// drill or glue gun (barrel + grip standing on a foot).
struct HandlePlan {
  Profile profile;
  int opening_row = 0;  ///< first profile row of the opening
};
constexpr int kHandleRows = 6, kHandleSegments = 32;

// Profile rows kHandleRows + 1 evenly over z in [zc − hv, zc + hv] at radius r.
void appendOpening(HandlePlan& plan, double r, double zc, double hv) {
  geometry::appendLine(plan.profile, {r, zc - hv}, kStep);
  plan.opening_row = static_cast<int>(plan.profile.size()) - 1;
  for (int k = 1; k <= kHandleRows; ++k)
    plan.profile.push_back({r, zc - hv + 2.0 * hv * k / kHandleRows});
}

/// Columns of the opening (even) and the tube radius it can take on a body of radius R.
std::pair<int, double> handleOpening(double R, double r) {
  const double half_angle = std::asin(std::min(0.95, 1.12 * r / R));
  const int cols = 2 * static_cast<int>(clampTo(
                           std::round(half_angle / (2.0 * kPi / kHandleSegments)), 1.0, 6.0));
  return {cols, std::min(r, 0.88 * R * std::sin(cols * kPi / kHandleSegments))};
}

Params sampleHandled(Rng& rng, const Limits& lim) {
  const int kind = static_cast<int>(std::floor(rng.uniform(0.0, 3.0)));
  Params p{{"kind", kind}};
  double s = 1.0;
  if (kind == 0) {  // hammer
    p["body_radius"] = rng.uniform(0.012, 0.018);
    p["body_length"] = rng.uniform(0.08, 0.12);
    p["handle_radius"] = std::min(rng.uniform(0.009, 0.013), 0.8 * p["body_radius"]);
    p["handle_length"] = rng.uniform(0.13, 0.18);
    p["handle_taper"] = rng.uniform(0.85, 1.0);
    s = fitScale(std::max(p["handle_length"] + 2.0 * p["body_radius"] + 0.003, p["body_length"]),
                 lim);
  } else if (kind == 1) {  // saucepan / cup with a side handle
    p["body_radius"] = 0.5 * rng.uniform(1.0, 1.5) * lim.max_width;
    p["handle_radius"] = rng.uniform(0.007, 0.011);
    p["handle_length"] = rng.uniform(0.07, 0.11);
    const double hv = 1.12 * p["handle_radius"];
    p["body_height"] =
        std::max(2.0 * p["body_radius"] * rng.uniform(0.5, 0.9), (2.0 * hv + 0.014) / 0.85);
    p["wall"] = rng.uniform(0.003, 0.004);
    p["handle_taper"] = rng.uniform(0.8, 1.0);
    s = fitScale(std::max(2.0 * p["body_radius"] + p["handle_length"] + 0.003, p["body_height"]),
                 lim);
  } else {  // drill
    p["body_radius"] = rng.uniform(0.02, 0.028);
    p["body_length"] = rng.uniform(0.12, 0.18);
    p["handle_radius"] = std::min(rng.uniform(0.014, 0.018), 0.8 * p["body_radius"]);
    p["handle_length"] = rng.uniform(0.08, 0.12);
    p["grip_position"] = rng.uniform(0.35, 0.45);
    p["foot_radius"] = rng.uniform(0.025, 0.035);
    s = fitScale(std::max(p["body_length"], 2.0 * p["body_radius"] + p["handle_length"] + 0.003),
                 lim);
  }
  for (auto& [key, value] : p) {
    if (key != "kind" && key != "handle_taper" && key != "grip_position") value *= s;
  }
  return p;
}

Mesh buildHandled(const Params& p) {
  const int kind = static_cast<int>(p.at("kind"));
  const double R = p.at("body_radius"), L = p.at("handle_length");
  const auto [cols, r] = handleOpening(R, p.at("handle_radius"));
  const double hv = 1.12 * r, c = 0.15 * std::min(R, 0.02);
  HandlePlan plan;
  plan.profile = {{0.0, 0.0}};
  if (kind == 0) {
    const double h = p.at("body_length");
    geometry::appendLine(plan.profile, {R - c, 0.0}, kStep);
    plan.profile.push_back({R, c});
    appendOpening(plan, R, 0.5 * h, hv);
    geometry::appendLine(plan.profile, {R, h - c}, kStep);
    plan.profile.push_back({R - c, h});
    geometry::appendLine(plan.profile, {0.0, h}, kStep);
  } else if (kind == 1) {
    const double h = p.at("body_height"), t = p.at("wall");
    geometry::appendLine(plan.profile, {R - c, 0.0}, kStep);
    plan.profile.push_back({R, c});
    appendOpening(plan, R, h - hv - std::max(0.006, 0.15 * h), hv);
    geometry::appendLine(plan.profile, {R, h}, kStep);
    plan.profile.push_back({R - t, h});
    geometry::appendLine(plan.profile, {R - t, t}, kStep);
    geometry::appendLine(plan.profile, {0.0, t}, kStep);
  } else {
    const double h = p.at("body_length"), nose = 0.25 * h;
    geometry::appendLine(plan.profile, {R - c, 0.0}, kStep);
    plan.profile.push_back({R, c});
    appendOpening(plan, R, p.at("grip_position") * h, hv);
    geometry::appendLine(plan.profile, {R, h - nose}, kStep);
    for (int k = 1; k <= 6; ++k) {  // tapering to the chuck
      const double u = k / 6.0;
      plan.profile.push_back(
          {R * (1.0 - 0.55 * (1.0 - std::cos(0.5 * kPi * u))), h - nose * (1.0 - u)});
    }
    geometry::appendLine(plan.profile, {0.0, h}, kStep);
  }
  // The opening faces +y (column kHandleSegments / 4 sits at a quarter turn).
  const int j0 = kHandleSegments / 4 - cols / 2, j1 = j0 + cols, i0 = plan.opening_row;
  const double zc = plan.profile[static_cast<std::size_t>(i0)].y() + hv;
  MeshBuilder builder;
  const auto grid = geometry::revolve(
      builder, plan.profile, kHandleSegments, false,
      [&](int i, int j) { return i >= i0 && i < i0 + kHandleRows && j >= j0 && j < j1; });
  std::vector<geometry::TubeRing> rings;
  const double start = R + 0.003;
  Vector3d end;
  if (kind == 2) {  // straight grip flaring into a flat foot
    const double foot = p.at("foot_radius"), flare = std::min(0.025, 0.3 * L);
    const int n = std::max(1, static_cast<int>(std::ceil((L - flare) / kStep)));
    for (int k = 0; k <= n; ++k) rings.push_back({{0.0, start + (L - flare) * k / n, zc}, r});
    for (int k = 1; k <= 3; ++k) {
      const double u = k / 3.0;
      rings.push_back(
          {{0.0, start + L - flare * (1.0 - u), zc}, r + (foot - r) * std::sin(0.5 * kPi * u)});
    }
    end = rings.back().centre;
  } else {  // tapering handle with a rounded end
    const double r_end = r * p.at("handle_taper"), straight = L - r_end;
    const int n = std::max(1, static_cast<int>(std::ceil(straight / kStep)));
    for (int k = 0; k <= n; ++k) {
      const double u = static_cast<double>(k) / n;
      rings.push_back({{0.0, start + straight * u, zc}, r + (r_end - r) * u});
    }
    for (int k = 1; k <= 3; ++k) {
      const double b = 0.5 * kPi * k / 4.0;
      rings.push_back({{0.0, start + straight + r_end * std::sin(b), zc}, r_end * std::cos(b)});
    }
    end = Vector3d(0.0, start + L, zc);
  }
  geometry::stitchTube(builder, geometry::gridOpening(grid, i0, i0 + kHandleRows, j0, j1),
                       Vector3d::UnitX(), Vector3d::UnitZ(), rings, end);
  Mesh mesh = builder.build();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  if (kind == 0) {
    // Head along y, handle along x, lying; then turned about the head's axis until the
    // handle's end touches the table too (it rests on both, as a real hammer does).
    pose.linear() << 0, 1, 0, 0, 0, 1, 1, 0, 0;
    const double reach = start + L, r_end = r * p.at("handle_taper");
    const double tilt =
        std::asin(std::min(1.0, R / std::hypot(reach, r_end))) - std::atan2(r_end, reach);
    Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
    turn.linear() = Eigen::AngleAxisd(tilt, Vector3d::UnitY()).toRotationMatrix();
    Eigen::Isometry3d centre = Eigen::Isometry3d::Identity();
    centre.translation() = Vector3d(0.0, 0.0, -zc);  // head axis through the origin
    pose = turn * pose * centre;
  } else if (kind == 2) {
    pose.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // barrel along x, grip down onto its foot
  }
  return mesh.transformed(pose);
}

// Boxes bigger than the opening in two dimensions: 70 % have their third side inside it
// (cereal and tea boxes: upright they are taken across it from above, lying flat only from the
// side just above the table), the rest none (shoe and tissue boxes). 70 % stand upright: in a
// first draw with 40 % lying and 60 % with a small side, 1 box in 10 stood upright on one, and
// only that kind held at all in the trial (300 grasps on 4 others: 0 successes).
Params sampleLargeBox(Rng& rng, const Limits& lim) {
  const double m = lim.max_width;
  const bool graspable = rng.chance(0.7);
  const double d = graspable ? sampleWidth(rng, lim, 0.03, 0.07)
                             : std::min(m * rng.uniform(1.15, 1.6), 0.6 * lim.cap);
  const double w = std::min(std::max(d, m * 1.25) * rng.uniform(1.0, 1.8), lim.cap);
  const double h = rng.uniform(std::min(w, lim.cap), lim.cap);
  const bool lying = rng.chance(0.3);
  return {{"size_x", lying ? w : d},
          {"size_y", lying ? h : w},
          {"size_z", lying ? d : h},
          {"lying", lying ? 1.0 : 0.0},
          {"graspable", graspable ? 1.0 : 0.0}};
}
Mesh buildLargeBox(const Params& p) {
  const Vector3d size(p.at("size_x"), p.at("size_y"), p.at("size_z"));
  const int n = static_cast<int>(clampTo(std::ceil(size.maxCoeff() / 0.025), 5, 8));
  return core::makeBox(0.5 * size, n);
}

// Cans, tins, pots and buckets wider than the opening (9-12 cm across for the Panda): closed
// ones with the lid's raised rim, open ones with a 2-4 mm wall, held only across that wall.
Params sampleWideCan(Rng& rng, const Limits& lim) {
  const double w = std::min(rng.uniform(1.25, 1.75) * lim.max_width, 0.95 * lim.cap);
  const bool open = rng.chance(0.35);
  return {{"radius", 0.5 * w},
          {"height", clampTo(w * rng.uniform(0.35, 1.3), 0.03, lim.cap)},
          {"open", open ? 1.0 : 0.0},
          {"wall", rng.uniform(0.002, 0.004)},
          {"rim_width", rng.uniform(0.002, 0.003)},
          {"rim_depth", rng.uniform(0.002, 0.004)}};
}
Mesh buildWideCan(const Params& p) {
  const double R = p.at("radius"), H = p.at("height"), c = 0.003;
  // Coarser than kStep on big ones: at most ~7 rows per wall keeps them under 4000 triangles.
  const double step = std::max(kStep, std::max(R, H) / 7.0);
  Profile profile{{0.0, 0.0}};
  geometry::appendLine(profile, {R - c, 0.0}, step);
  profile.push_back({R, c});
  geometry::appendLine(profile, {R, H}, step);
  if (p.at("open") > 0.5) {
    const double t = p.at("wall");
    profile.push_back({R - t, H});
    geometry::appendLine(profile, {R - t, t}, step);
    geometry::appendLine(profile, {0.0, t}, step);
  } else {
    const double rw = p.at("rim_width"), rd = p.at("rim_depth");
    profile.push_back({R - rw, H});
    profile.push_back({R - rw, H - rd});
    geometry::appendLine(profile, {0.0, H - rd}, step);
  }
  MeshBuilder builder;
  geometry::revolve(builder, profile, 64, false);
  return builder.build();
}

// Squeeze bottles (mustard, ketchup, detergent, shampoo): a rounded-rectangle body, narrow
// across y (the graspable width) and 1.3-2.1 times as long across x, maybe waisted, a shoulder
// blending it into a round neck, and a screw cap or a nozzle.
Params sampleFlatBottle(Rng& rng, const Limits& lim) {
  const double b = 0.5 * sampleWidth(rng, lim, 0.04, 0.07);
  const double height = clampTo(2.0 * b * rng.uniform(2.2, 3.8), 0.06, lim.cap);
  const double neck = b * rng.uniform(0.25, 0.4);
  return {{"half_width", b},
          {"half_length", std::min(b * rng.uniform(1.3, 2.1), 0.48 * lim.cap)},
          {"squareness", rng.uniform(2.5, 5.0)},
          {"waist", rng.chance(0.5) ? rng.uniform(0.02, 0.06) : 0.0},
          {"height", height},
          {"shoulder_height", height * rng.uniform(0.12, 0.2)},
          {"neck_radius", neck},
          {"neck_height", height * rng.uniform(0.04, 0.07)},
          {"cap_radius", std::min(neck + rng.uniform(0.001, 0.004), 0.8 * b)},
          {"cap_height", height * rng.uniform(0.06, 0.1)},
          {"nozzle", rng.chance(0.5) ? 1.0 : 0.0}};
}
Mesh buildFlatBottle(const Params& p) {
  const double b = p.at("half_width"), a = p.at("half_length"), n = p.at("squareness");
  const double H = p.at("height"), hs = p.at("shoulder_height"), hn = p.at("neck_height");
  const double rn = p.at("neck_radius"), rc = p.at("cap_radius"), hc = p.at("cap_height");
  const double waist = p.at("waist"), chamfer = std::min(0.003, 0.1 * b);
  const double body = H - hc - hn - hs;
  struct Row {
    double z, a, b, n;
  };
  std::vector<Row> rows{{0.0, a - chamfer, b - chamfer, n}, {chamfer, a, b, n}};
  const int body_rows = std::max(2, static_cast<int>(std::ceil((body - chamfer) / kStep)));
  for (int k = 1; k <= body_rows; ++k) {
    const double u = static_cast<double>(k) / body_rows;
    const double squeeze = 1.0 - waist * std::sin(kPi * u);
    rows.push_back({chamfer + (body - chamfer) * u, a * squeeze, b * squeeze, n});
  }
  for (int k = 1; k <= 8; ++k) {
    const double u = 0.5 * (1.0 - std::cos(kPi * k / 8.0));
    rows.push_back({body + hs * k / 8.0, a + (rn - a) * u, b + (rn - b) * u, n + (2.0 - n) * u});
  }
  rows.push_back({H - hc, rn, rn, 2.0});
  rows.push_back({H - hc, rc, rc, 2.0});
  const bool nozzle = p.at("nozzle") > 0.5;
  for (int k = 1; k <= 3; ++k) {
    const double u = k / 3.0;
    const double r = nozzle && u > 0.34 ? rc * (1.0 - 0.55 * (u - 0.34) / 0.66) : rc;
    rows.push_back({H - hc + hc * u, r, r, 2.0});
  }
  constexpr int kColumns = 40;
  MeshBuilder builder;
  geometry::ringStack(builder, static_cast<int>(rows.size()), kColumns, Vector3d::Zero(),
                      Vector3d(0.0, 0.0, H), [&](int i, int j) {
                        const Row& row = rows[static_cast<std::size_t>(i)];
                        const Vector2d u = unitCircle(j, kColumns);
                        return Vector3d(row.a * signedPow(u.x(), 2.0 / row.n),
                                        row.b * signedPow(u.y(), 2.0 / row.n), row.z);
                      });
  return builder.build();
}

// Fruit, potatoes, stones: a sphere whose radius varies by up to 12-30 % with five waves over
// the direction, 0.8-1.6 periods across (non-convex bumps and dents, still star-shaped about its
// centre, so one closed surface), stretched to an ellipsoid and to the drawn width and height.
// Waves of 0.5-1 period (a first draw) and 5 % left most of them looking like smooth eggs.
Params sampleBumpyBlob(Rng& rng, const Limits& lim) {
  const double w = sampleWidth(rng, lim, 0.035, 0.075);
  return {{"width", w},
          {"elongation", std::min(rng.uniform(1.0, 1.5), 0.6 * lim.cap / w)},
          {"height", clampTo(w * rng.uniform(0.6, 1.1), 0.03, lim.cap)},
          {"bumpiness", rng.uniform(0.12, 0.3)},
          {"shape_seed", static_cast<double>(rng.bits53())}};
}
Mesh buildBumpyBlob(const Params& p) {
  Rng rng(static_cast<std::uint64_t>(p.at("shape_seed")));
  struct Wave {
    Vector3d dir;
    double frequency, phase, amplitude;
  };
  std::vector<Wave> waves(5);
  double total = 0.0;
  for (Wave& w : waves) {
    const double z = rng.uniform(-1.0, 1.0), phi = rng.uniform(0.0, 2.0 * kPi);
    const double s = std::sqrt(1.0 - z * z);
    w = {Vector3d(s * std::cos(phi), s * std::sin(phi), z), rng.uniform(2.5, 5.0),
         rng.uniform(0.0, 2.0 * kPi), rng.uniform(0.2, 1.0)};
    total += w.amplitude;
  }
  const double bump = p.at("bumpiness") / total, elong = p.at("elongation");
  constexpr int kRows = 25, kColumns = 40;  // odd rows: exact poles and an equator row
  MeshBuilder builder;
  geometry::latLongSurface(builder, kRows, kColumns, [&](int i, int j) {
    const Vector2d eta = unitCircle(i - (kRows - 1) / 2, 4 * (kRows - 1) / 2);
    const Vector2d omega = unitCircle(j, kColumns);
    const Vector3d d(eta.x() * omega.x(), eta.x() * omega.y(), eta.y());
    double r = 1.0;
    for (const Wave& w : waves)
      r += bump * w.amplitude * std::sin(w.frequency * w.dir.dot(d) + w.phase);
    return Vector3d(r * d.x(), r * elong * d.y(), r * d.z());
  });
  const Mesh unit = builder.build();
  const double scale_xy = p.at("width") / geometry::minHorizontalWidth(unit.vertices());
  const Eigen::AlignedBox3d box = unit.boundingBox();
  const double scale_z = p.at("height") / (box.max().z() - box.min().z());
  Eigen::Isometry3d stretch = Eigen::Isometry3d::Identity();
  stretch.linear() = Vector3d(scale_xy, scale_xy, scale_z).asDiagonal();
  return unit.transformed(stretch);
}

struct Family {
  const char* name;
  Params (*sample)(Rng&, const Limits&);
  Mesh (*build)(const Params&);
  /// The hull's narrowest width may exceed max_graspable_width (up to max_extent): objects held
  /// only by a part (a handle, a rim, an edge) or not at all.
  bool may_exceed_opening = false;
};

const std::vector<Family>& familyTable() {
  static const std::vector<Family> table = {
      {"box", sampleBox, buildBox},
      {"cylinder", sampleCylinder, buildCylinder},
      {"sphere", sampleSphere, buildSphere},
      {"capsule", sampleCapsule, buildCapsule},
      {"cone", sampleCone, buildCone},
      {"torus", sampleTorus, buildTorus},
      {"mug", sampleMug, buildMug},
      {"bowl", sampleBowl, buildBowl},
      {"bottle", sampleBottle, buildBottle},
      {"superquadric", sampleSuperquadric, buildSuperquadric},
      {"convex_blob", sampleConvexBlob, buildConvexBlob},
      {"l_shape", sampleLShape, buildLShape},
      {"t_shape", sampleTShape, buildTShape},
      {"curved_tube", sampleCurvedTube, buildCurvedTube},
      {"flat_plate", samplePlate, buildPlate, true},
      {"handled", sampleHandled, buildHandled, true},
      {"large_box", sampleLargeBox, buildLargeBox, true},
      {"wide_can", sampleWideCan, buildWideCan, true},
      {"flat_bottle", sampleFlatBottle, buildFlatBottle},
      {"bumpy_blob", sampleBumpyBlob, buildBumpyBlob},
  };
  return table;
}

std::string familyList() {
  std::string out;
  for (const auto& f : familyTable()) out += (out.empty() ? "" : ", ") + std::string(f.name);
  return out;
}

const Family& familyOf(const std::string& name) {
  for (const auto& f : familyTable()) {
    if (name == f.name) return f;
  }
  throw ObjectLibraryError("object library: unknown family '" + name + "' (" + familyList() + ")");
}

std::string str(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

[[noreturn]] void configFail(const std::string& where, const std::string& key,
                             const std::string& what) {
  throw ObjectLibraryError("object library config" + (where.empty() ? "" : " " + where) + ": " +
                           key + ": " + what);
}

void validateConfig(const ObjectLibraryConfig& c, const std::string& where) {
  auto finite = [](double v) { return std::isfinite(v); };
  if (c.gripper.empty()) configFail(where, "objects.gripper", "must not be empty");
  if (!finite(c.min_graspable_width) || c.min_graspable_width < 0.005) {
    configFail(where, "objects.min_graspable_width",
               "must be at least 0.005 m, got " + str(c.min_graspable_width));
  }
  if (!finite(c.max_graspable_width) || c.max_graspable_width < 0.03 ||
      c.max_graspable_width > 0.2 || c.max_graspable_width < c.min_graspable_width + 0.01) {
    configFail(where, "objects.max_graspable_width",
               "must be in [0.03, 0.2] m and at least min_graspable_width + 0.01 m, got " +
                   str(c.max_graspable_width));
  }
  const double need = std::max(2.0 * c.max_graspable_width, 0.08);
  if (!finite(c.max_extent) || c.max_extent < need) {
    configFail(where, "objects.max_extent",
               "must be at least max(2 × max_graspable_width, 0.08) = " + str(need) + " m, got " +
                   str(c.max_extent));
  }
  if (!finite(c.val_fraction) || c.val_fraction < 0.0 || c.val_fraction > 1.0) {
    configFail(where, "objects.val_fraction", "must be in [0, 1], got " + str(c.val_fraction));
  }
  if (!finite(c.test_fraction) || c.test_fraction < 0.0 || c.val_fraction + c.test_fraction > 1.0) {
    configFail(where, "objects.test_fraction",
               "must be in [0, 1 − val_fraction], got " + str(c.test_fraction));
  }
  for (const auto& [family, count] : c.counts) {
    bool known = false;
    for (const auto& f : familyTable()) known = known || family == f.name;
    if (!known) {
      configFail(where, "objects.counts." + family, "unknown family (" + familyList() + ")");
    }
    if (count < 0) {
      configFail(where, "objects.counts." + family, "must be >= 0, got " + std::to_string(count));
    }
  }
}

// ---- YAML ---------------------------------------------------------------------------------------

using YamlMap = core::yaml::Map<ObjectLibraryError>;

/// A count read from `node` (digits only), at most `max`.
std::uint64_t readCount(const YamlMap& map, const YAML::Node& node, const std::string& key,
                        std::uint64_t max) {
  std::uint64_t v = 0;
  map.convertValue(node, key, v);
  if (v > max) {
    map.failNode(node,
                 "'" + key + "' must be at most " + std::to_string(max) + ", got " + node.Scalar());
  }
  return v;
}

ObjectLibraryConfig parseConfig(YamlMap root) {
  const std::string where = root.source().file;
  if (!root.has("objects")) root.failHere("missing section 'objects'");
  // The other sections of a dataset config, which embeds an object library (dataset_generator.cpp
  // reads and checks them).
  for (const char* section : {"gripper", "sampling", "labelling", "views"}) root.value(section);
  YamlMap objects = root.section("objects");
  objects.value("meshes");  // mesh files beside the library: DatasetConfig reads them
  ObjectLibraryConfig c;
  objects.read("gripper", c.gripper);
  objects.read("min_graspable_width", c.min_graspable_width);
  objects.read("max_graspable_width", c.max_graspable_width);
  objects.read("max_extent", c.max_extent);
  objects.read("val_fraction", c.val_fraction);
  objects.read("test_fraction", c.test_fraction);
  if (const YAML::Node seed = objects.value("seed")) {
    c.seed = readCount(objects, seed, objects.path("seed"), 1ULL << 53);
  }
  // Counts per family: the family names are checked by validateConfig.
  if (const YAML::Node counts = objects.value("counts")) {
    if (!counts.IsMap())
      objects.fail("counts", "must be a map {family: count}, got " + core::yaml::describe(counts));
    for (const auto& item : counts) {
      const std::string family = item.first.as<std::string>();
      c.counts[family] = static_cast<int>(
          readCount(objects, item.second, objects.path("counts." + family), 1000000));
    }
  }
  root.finish();
  validateConfig(c, where);
  return c;
}

void verifyMesh(const Mesh& mesh, const ObjectDescriptor& object, const ObjectLibraryConfig& c,
                bool may_exceed_opening) {
  auto fail = [&](const std::string& what) {
    throw ObjectLibraryError("object library: " + object.name + " fails its own check: " + what);
  };
  const core::MeshCheck check = mesh.check();
  if (!check.closed) fail(check.describe());
  if (mesh.massProperties(1.0).flipped) fail("inward oriented");
  const auto n = static_cast<int>(mesh.numTriangles());
  if (n < kMinTriangles || n > kMaxTriangles) fail(std::to_string(n) + " triangles");
  const Vector3d size = mesh.boundingBox().sizes();
  if (size.maxCoeff() > c.max_extent) fail("extent " + str(size.maxCoeff()) + " m");
  const double w = graspableWidth(mesh);
  if (may_exceed_opening ? w > c.max_extent
                         : (w < c.min_graspable_width || w > c.max_graspable_width)) {
    fail("graspable width " + str(w) + " m");
  }
}

}  // namespace

const std::vector<std::string>& objectFamilies() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& f : familyTable()) out.emplace_back(f.name);
    return out;
  }();
  return names;
}

bool familyFitsOpening(const std::string& family) { return !familyOf(family).may_exceed_opening; }

ObjectLibraryConfig ObjectLibraryConfig::fromYamlFile(const std::string& path) {
  return parseConfig(YamlMap::loadFile(path, "object library config"));
}

ObjectLibraryConfig ObjectLibraryConfig::fromYamlString(const std::string& yaml) {
  return parseConfig(YamlMap::loadString(yaml, "object library config"));
}

void ObjectLibraryConfig::validate() const { validateConfig(*this, ""); }

std::string objectName(const std::string& family, std::uint64_t seed) {
  char digits[32];
  std::snprintf(digits, sizeof(digits), "%05" PRIu64, seed);
  return family + "_" + digits;
}

std::string splitOf(const std::string& name, double val_fraction, double test_fraction) {
  const double u = static_cast<double>(splitmix64(fnv1a64(name)) >> 11) * 0x1.0p-53;
  if (u < test_fraction) return "test";
  if (u < test_fraction + val_fraction) return "val";
  return "train";
}

std::vector<ObjectDescriptor> listObjects(const ObjectLibraryConfig& config) {
  config.validate();
  std::vector<ObjectDescriptor> out;
  for (const auto& family : objectFamilies()) {
    const auto it = config.counts.find(family);
    const int count = it == config.counts.end() ? 0 : it->second;
    for (int k = 0; k < count; ++k) {
      ObjectDescriptor d;
      d.family = family;
      d.seed = config.seed + static_cast<std::uint64_t>(k);
      d.name = objectName(family, d.seed);
      d.split = splitOf(d.name, config.val_fraction, config.test_fraction);
      out.push_back(d);
    }
  }
  return out;
}

std::map<std::string, double> objectParameters(const ObjectDescriptor& object,
                                               const ObjectLibraryConfig& config) {
  config.validate();
  const Family& family = familyOf(object.family);
  Rng rng = rngFor(object);
  return family.sample(rng, limitsOf(config));
}

core::Mesh buildObjectMesh(const ObjectDescriptor& object, const ObjectLibraryConfig& config) {
  const Family& family = familyOf(object.family);
  const Mesh mesh = geometry::placeOnTable(family.build(objectParameters(object, config)));
  verifyMesh(mesh, object, config, family.may_exceed_opening);
  return mesh;
}

double graspableWidth(const core::Mesh& mesh) {
  return geometry::minHorizontalWidth(mesh.vertices());
}

}  // namespace graspldm_ros::data

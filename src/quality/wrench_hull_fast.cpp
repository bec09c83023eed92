// Fast path for the 6-D wrench hull: a Quickhull (beneath–beyond with outside sets) specialised
// for the ≤ 64 wrenches of a grasp, with preallocated per-thread storage and vertex sets as
// 64-bit masks.
//
// Why it exists: labelling needs ~20k grasps/s per core and a general qhull run on the 20
// wrenches of two soft contacts costs ~0.3 ms, mostly set-up, memory management and merging
// machinery that such a tiny hull does not need. qhull stays the reference and the fallback:
// whenever a decision here is not clear-cut (a distance between "coplanar" and "clearly
// outside", an ill-conditioned facet, a topology mismatch) this path gives up and the caller
// runs qhull, so the fast path only answers where both agree up to rounding.
#include "wrench_hull_fast.h"

#include <cmath>
#include <algorithm>
#include <cstdint>
#include <vector>

namespace graspldm_ros::quality::detail {
namespace {

constexpr int kDim = 6;
constexpr int kMaxPoints = 64;

struct Facet {
  int v[kDim];   // vertices
  int nb[kDim];  // nb[k]: the facet across the ridge opposite v[k]
  std::uint64_t mask;
  double n[kDim];  // outward unit normal
  double off;      // n·x = off on the plane; the origin's distance inside
  double area;     // 5-volume of the parallelotope on the facet's edges (5! × facet area)
  double err;      // bound on the plane's error, in units of 2⁻⁵² × scale
  double area_err; // bound on the area's relative error, in units of 2⁻⁵²
  int out_head;    // first outside point (-1: none)
  int far_point;
  double far_dist;
  int visit;       // iteration stamp of the last distance evaluation
  int visible;     // iteration stamp when found visible
  double dist;     // distance of the current apex (valid when visit == iteration)
  bool alive;
};

// 16 bytes, so that the whole table stays in the L1 cache.
struct HashSlot {
  std::uint64_t key;
  int stamp;
  std::int16_t facet;
  std::int16_t slot;
};

// Per-thread scratch, reused between calls so that a call allocates nothing once warm.
struct Workspace {
  std::vector<Facet> facets;
  std::vector<int> free_ids, visible, new_facets, queue, pending;
  std::vector<HashSlot> table;
  int table_stamp = 0;
  int next_out[kMaxPoints];
  double pts[kMaxPoints][kDim];
};

// Not inlined on purpose: inlined into fastWrenchHull, GCC rematerialises the thread-local
// address at every use (in a shared library a __tls_get_addr call each time, ~7000 per hull)
// instead of keeping the pointer: 25 % of the instructions of a hull.
__attribute__((noinline)) Workspace& workspace() {
  thread_local Workspace ws;
  return ws;
}

inline double dot6(const double* a, const double* b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5];
}

// Hyperplane through the facet's 6 vertices by Gaussian elimination with full pivoting on
// the 5 edge vectors (rows and columns swapped in place; the pivot search is written without
// branches because it dominates the run time); oriented so that `interior` is strictly
// inside. False when the vertices are (nearly) affinely dependent.
bool setPlane(Facet* f, const double (*pts)[kDim], const double* interior) {
  double a[5][kDim];
  const double* p0 = pts[f->v[0]];
  for (int r = 0; r < 5; ++r) {
    const double* p = pts[f->v[r + 1]];
    for (int c = 0; c < kDim; ++c) a[r][c] = p[c] - p0[c];
  }
  int col[kDim] = {0, 1, 2, 3, 4, 5};
  double piv_prod = 1.0, first_piv = 0.0, last_piv = 0.0;
  for (int k = 0; k < 5; ++k) {
    int br = k, bc = k;
    double best = -1.0;
    for (int r = k; r < 5; ++r) {
      for (int c = k; c < kDim; ++c) {
        const double v = std::fabs(a[r][c]);
        const bool gt = v > best;
        best = gt ? v : best;
        br = gt ? r : br;
        bc = gt ? c : bc;
      }
    }
    if (k == 0) first_piv = best;
    if (!(best > 1e-10 * first_piv) || !(first_piv > 0.0)) return false;
    last_piv = best;
    for (int c = 0; c < kDim; ++c) std::swap(a[k][c], a[br][c]);
    for (int r = 0; r < 5; ++r) std::swap(a[r][k], a[r][bc]);
    std::swap(col[k], col[bc]);
    // Each swap of two different rows or columns flips the determinant's sign.
    piv_prod *= ((br != k) != (bc != k)) ? -a[k][k] : a[k][k];
    const double inv = 1.0 / a[k][k];
    for (int r = k + 1; r < 5; ++r) {
      const double fct = a[r][k] * inv;
      for (int c = k + 1; c < kDim; ++c) a[r][c] -= fct * a[k][c];
    }
  }
  // Null vector in pivoted order: the free (last) coordinate 1, back substitution for the rest.
  double y[kDim];
  y[5] = 1.0;
  for (int k = 4; k >= 0; --k) {
    double s = a[k][5];
    for (int c = k + 1; c < 5; ++c) s += a[k][c] * y[c];
    y[k] = -s / a[k][k];
  }
  double z[kDim];
  for (int c = 0; c < kDim; ++c) z[col[c]] = y[c];
  const double zn = std::sqrt(dot6(z, z));
  const double off = dot6(z, p0);
  const double sign = dot6(z, interior) - off > 0.0 ? -1.0 : 1.0;
  const double scale = sign / zn;
  for (int c = 0; c < kDim; ++c) f->n[c] = z[c] * scale;
  f->off = off * scale;
  f->area = std::fabs(piv_prod) * zn;
  f->err = 2.0 * first_piv / last_piv;
  f->area_err = f->err;
  return true;
}

}  // namespace

bool fastWrenchHull(const Matrix6Xd& wrenches, double scale, WrenchSpaceQuality* quality) {
  const int np = static_cast<int>(wrenches.cols());
  if (np < kDim + 1 || np > kMaxPoints) return false;
  Workspace& ws = workspace();
  double (*pts)[kDim] = ws.pts;
  for (int i = 0; i < np; ++i)
    for (int c = 0; c < kDim; ++c) pts[i][c] = wrenches(c, i);

  // Distances up to `zero_tol` are rounding (exactly coplanar points, common in symmetric
  // grasps) and count as "on the plane"; those above `clear_tol` are clearly outside; in
  // between we cannot be sure that qhull decides the same way, so we let it decide.
  const double zero_tol = 1e-13 * scale;
  const double clear_tol = 1e-9 * scale;

  // ---- initial simplex: greedy, each point farthest from the affine span of the previous.
  int simplex[kDim + 1] = {0, 0, 0, 0, 0, 0, 0};
  double mean[kDim] = {0, 0, 0, 0, 0, 0};
  for (int i = 0; i < np; ++i)
    for (int c = 0; c < kDim; ++c) mean[c] += pts[i][c] / np;
  {
    double best = -1.0;
    for (int i = 0; i < np; ++i) {
      double d = 0.0;
      for (int c = 0; c < kDim; ++c) d += (pts[i][c] - mean[c]) * (pts[i][c] - mean[c]);
      if (d > best) { best = d; simplex[0] = i; }
    }
  }
  double basis[kDim][kDim];  // orthonormal directions of the span so far
  double rmat[kDim][kDim] = {};  // upper triangular: D = Q R with D's columns a_k − a_0
  std::uint64_t used = 1ULL << simplex[0];
  for (int k = 0; k < kDim; ++k) {
    double best = -1.0;
    int bi = -1;
    double bres[kDim] = {0, 0, 0, 0, 0, 0};
    for (int i = 0; i < np; ++i) {
      if (used >> i & 1ULL) continue;
      double r[kDim];
      for (int c = 0; c < kDim; ++c) r[c] = pts[i][c] - pts[simplex[0]][c];
      for (int j = 0; j < k; ++j) {
        const double d = dot6(r, basis[j]);
        for (int c = 0; c < kDim; ++c) r[c] -= d * basis[j][c];
      }
      const double d2 = dot6(r, r);
      if (d2 > best) {
        best = d2;
        bi = i;
        for (int c = 0; c < kDim; ++c) bres[c] = r[c];
      }
    }
    const double h = std::sqrt(best);
    if (bi < 0 || !(h > 1e-7 * scale)) return false;  // nearly flat: let the SVD/qhull decide
    simplex[k + 1] = bi;
    used |= 1ULL << bi;
    for (int c = 0; c < kDim; ++c) basis[k][c] = bres[c] / h;
    double r[kDim];
    for (int c = 0; c < kDim; ++c) r[c] = pts[bi][c] - pts[simplex[0]][c];
    for (int j = 0; j < k; ++j) rmat[j][k] = dot6(r, basis[j]);
    rmat[k][k] = h;
  }
  // Rank certificate, so that the fast path never answers where the SVD test of
  // wrenchHullQuality() (threshold 1e-9) might call the set degenerate: the centred points C
  // satisfy σ₆(C) ≥ σ₆(D)/√7 ≥ 1/(√7 ‖R⁻¹‖_F), as D = C M with ‖M‖ = √7.
  {
    double inv[kDim][kDim] = {};
    for (int j = kDim - 1; j >= 0; --j) {
      inv[j][j] = 1.0 / rmat[j][j];
      for (int i = j - 1; i >= 0; --i) {
        double s = 0.0;
        for (int k = i + 1; k <= j; ++k) s += rmat[i][k] * inv[k][j];
        inv[i][j] = -s / rmat[i][i];
      }
    }
    double fro = 0.0;
    for (int i = 0; i < kDim; ++i)
      for (int j = i; j < kDim; ++j) fro += inv[i][j] * inv[i][j];
    const double sigma_lower = 1.0 / std::sqrt(7.0 * fro);
    if (!(sigma_lower > 1e-6 * scale * std::sqrt(static_cast<double>(np)))) return false;
    // Much thinner hulls lose relative accuracy in the volume (~ rounding / thickness; the
    // last greedy height is about the thickness); qhull, the reference, answers for those.
    if (!(rmat[kDim - 1][kDim - 1] > 1e-4 * scale)) return false;
  }

  double interior[kDim] = {0, 0, 0, 0, 0, 0};
  for (int k = 0; k <= kDim; ++k)
    for (int c = 0; c < kDim; ++c) interior[c] += pts[simplex[k]][c] / (kDim + 1);

  std::vector<Facet>& facets = ws.facets;
  facets.clear();
  facets.reserve(1024);
  ws.free_ids.clear();
  auto newFacet = [&]() -> int {
    if (!ws.free_ids.empty()) {
      const int id = ws.free_ids.back();
      ws.free_ids.pop_back();
      return id;
    }
    facets.emplace_back();
    return static_cast<int>(facets.size()) - 1;
  };
  auto initFacet = [&](Facet& f) {
    f.mask = 0;
    for (int k = 0; k < kDim; ++k) f.mask |= 1ULL << f.v[k];
    f.out_head = -1;
    f.far_point = -1;
    f.far_dist = 0.0;
    f.visit = -1;
    f.visible = -1;
    f.alive = true;
  };

  // The 7 facets of the simplex: facet i is opposite simplex vertex i.
  for (int i = 0; i <= kDim; ++i) {
    const int id = newFacet();
    Facet& f = facets[id];
    int k = 0;
    for (int j = 0; j <= kDim; ++j) {
      if (j == i) continue;
      f.v[k] = simplex[j];
      f.nb[k] = j;  // across the ridge without simplex[j]: the facet opposite simplex[j]
      ++k;
    }
    initFacet(f);
    if (!setPlane(&f, pts, interior)) return false;
  }

  // Assigns point p to the facet (among `cands`) it is farthest outside of; false when
  // ambiguous. *inside is set when it is outside none.
  std::vector<int>& pending = ws.pending;  // facets with outside points
  pending.clear();
  int discarded[kMaxPoints];
  int num_discarded = 0;
  auto assign = [&](int p, const std::vector<int>& cands) -> bool {
    int bf = -1;
    double bd = -HUGE_VAL;
    for (int id : cands) {
      const Facet& f = facets[id];
      const double d = dot6(f.n, pts[p]) - f.off;
      if (d > bd) { bd = d; bf = id; }
      if (d > 0.1 * scale) break;  // far enough outside: good for choosing apexes, and cheap
    }
    if (bd > clear_tol) {
      Facet& f = facets[bf];
      ws.next_out[p] = f.out_head;
      if (f.out_head < 0) pending.push_back(bf);
      f.out_head = p;
      if (bd > f.far_dist) { f.far_dist = bd; f.far_point = p; }
      return true;
    }
    if (bd > zero_tol) return false;
    discarded[num_discarded++] = p;
    return true;
  };
  {
    std::vector<int>& cands = ws.new_facets;
    cands.clear();
    for (int i = 0; i <= kDim; ++i) cands.push_back(i);
    for (int p = 0; p < np; ++p) {
      if (used >> p & 1ULL) continue;
      if (!assign(p, cands)) return false;
    }
  }

  if (ws.table.size() < 1024) ws.table.assign(1024, HashSlot{0, -1, -1, -1});

  int iteration = 0;
  while (!pending.empty()) {
    const int start = pending.back();
    pending.pop_back();
    if (!facets[start].alive || facets[start].out_head < 0) continue;
    ++iteration;
    const int apex = facets[start].far_point;
    const double* ap = pts[apex];

    // Visible region by search from `start` (it is connected).
    std::vector<int>& visible = ws.visible;
    visible.clear();
    std::vector<int>& queue = ws.queue;
    queue.clear();
    std::size_t horizon = 0;  // horizon ridges (visible facet, hidden neighbour), counted here
    facets[start].visit = iteration;
    facets[start].visible = iteration;
    facets[start].dist = facets[start].far_dist;
    queue.push_back(start);
    for (std::size_t qi = 0; qi < queue.size(); ++qi) {
      const int fid = queue[qi];
      visible.push_back(fid);
      for (int k = 0; k < kDim; ++k) {
        const int g = facets[fid].nb[k];
        Facet& fg = facets[g];
        if (fg.visit == iteration) {
          horizon += fg.visible != iteration;
          continue;
        }
        fg.visit = iteration;
        fg.dist = dot6(fg.n, ap) - fg.off;
        if (fg.dist > clear_tol) {
          fg.visible = iteration;
          queue.push_back(g);
        } else if (fg.dist > zero_tol) {
          return false;  // barely outside: qhull's call
        } else {
          ++horizon;
        }
      }
    }

    // New facets on the horizon ridges; neighbours among them matched by their shared
    // 4-faces (mask of the new facet without the vertex opposite).
    std::vector<int>& created = ws.new_facets;
    created.clear();
    if (++ws.table_stamp == 0x7fffffff) {
      for (auto& s : ws.table) s.stamp = -1;
      ws.table_stamp = 0;
    }
    const int stamp = ws.table_stamp;
    // At most a quarter full: 5 keys per horizon ridge.
    const std::size_t ridges = horizon;
    if (ws.table.size() < 20 * ridges) {
      std::size_t size = ws.table.size();
      while (size < 20 * ridges) size *= 2;
      ws.table.assign(size, HashSlot{0, -1, -1, -1});
    }
    const std::size_t table_mask = ws.table.size() - 1;
    int unmatched = 0;
    for (int fid : visible) {
      for (int k = 0; k < kDim; ++k) {
        const int g = facets[fid].nb[k];
        if (facets[g].visible == iteration) continue;
        const int id = newFacet();
        if (id > 32000) return false;  // beyond the hash table's facet ids: qhull's job
        Facet& f = facets[id];
        const Facet& old = facets[fid];  // (no reallocation after newFacet above)
        for (int j = 0; j < kDim; ++j) f.v[j] = old.v[j];
        f.v[k] = apex;
        f.nb[k] = g;
        initFacet(f);
        Facet& fg = facets[g];
        for (int j = 0; j < kDim; ++j) {
          if (fg.nb[j] == fid) { fg.nb[j] = id; break; }
        }
        // The planes through the ridge R = old ∩ fg form a pencil; the one through the apex is
        // ℓ = d_old ℓ_g − d_g ℓ_old (outward, since d_old > 0 ≥ d_g). Its area follows from
        // old's: both are cones over R, with heights in the ratio |raw| / |ℓ_g(old's vertex
        // off R)|. Far cheaper than solving for the plane; used while the error bounds stay
        // small, otherwise the plane is solved afresh.
        const double da = old.dist, dg = fg.dist;
        double raw[kDim];
        for (int c = 0; c < kDim; ++c) raw[c] = da * fg.n[c] - dg * old.n[c];
        const double rn = std::sqrt(dot6(raw, raw));
        const double e = std::fabs(dot6(fg.n, pts[old.v[k]]) - fg.off);
        const double kappa = (da + std::fabs(dg)) / rn;
        const double err = kappa * std::max(old.err, fg.err) + 1.0;
        const double area_err = old.area_err + fg.err * scale / e + kappa + 2.0;
        if (rn > 0.0 && e > 0.0 && err < 1e5 && area_err < 1e6) {
          const double inv = 1.0 / rn;
          for (int c = 0; c < kDim; ++c) f.n[c] = raw[c] * inv;
          f.off = (da * fg.off - dg * old.off) * inv;
          f.area = old.area * rn / e;
          f.err = err;
          f.area_err = area_err;
        } else if (!setPlane(&f, pts, interior)) {
          return false;
        }
        created.push_back(id);
        for (int j = 0; j < kDim; ++j) {
          if (j == k) continue;
          const std::uint64_t key = f.mask & ~(1ULL << f.v[j]);
          std::size_t h =
              static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ULL) >> 40) & table_mask;
          for (;;) {
            HashSlot& s = ws.table[h];
            if (s.stamp != stamp) {
              s = HashSlot{key, stamp, static_cast<std::int16_t>(id), static_cast<std::int16_t>(j)};
              ++unmatched;
              break;
            }
            if (s.key == key && s.facet >= 0) {
              f.nb[j] = s.facet;
              facets[s.facet].nb[s.slot] = id;
              s.facet = -1;  // a 4-face is shared by exactly two new facets
              --unmatched;
              break;
            }
            if (s.key == key) return false;  // a third facet on one 4-face: broken topology
            h = (h + 1) & table_mask;
          }
        }
      }
    }
    if (unmatched != 0) return false;

    // Retire the visible facets; their outside points go to the new facets or are inside.
    for (int fid : visible) {
      Facet& f = facets[fid];
      f.alive = false;
      f.visible = -1;
      int p = f.out_head;
      f.out_head = -1;
      while (p >= 0) {
        const int next = ws.next_out[p];
        if (p != apex && !assign(p, created)) return false;
        p = next;
      }
    }
    for (int fid : visible) ws.free_ids.push_back(fid);
  }

  // Points dropped as inside were tested against the hull of their time; check them against
  // the final one (cheap: usually none or a few).
  for (int i = 0; i < num_discarded; ++i) {
    const double* p = pts[discarded[i]];
    for (const Facet& f : facets) {
      if (!f.alive) continue;
      if (dot6(f.n, p) - f.off > zero_tol) return false;
    }
  }

  // Every plane must pass through its own vertices (the pencil's error bounds are estimates).
  for (const Facet& f : facets) {
    if (!f.alive) continue;
    for (int k = 0; k < kDim; ++k) {
      if (std::fabs(dot6(f.n, pts[f.v[k]]) - f.off) > zero_tol) return false;
    }
  }

  // Metrics: V = (1/6) Σ h_f A_f with signed heights h_f = off (any origin works) and the
  // facet areas A_f = area/5!.
  double min_off = HUGE_VAL, vol = 0.0;
  int count = 0;
  for (const Facet& f : facets) {
    if (!f.alive) continue;
    ++count;
    if (f.off < min_off) min_off = f.off;
    vol += f.off * f.area;
  }
  quality->degenerate = false;
  quality->rank = kDim;
  quality->num_facets = count;
  quality->volume = vol / 720.0;
  quality->force_closure = min_off > 1e-9 * scale;
  quality->epsilon = quality->force_closure ? min_off : 0.0;
  return true;
}

}  // namespace graspldm_ros::quality::detail

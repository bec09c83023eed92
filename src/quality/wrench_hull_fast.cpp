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
#include <cstring>
#include <vector>

namespace graspldm_ros::quality::detail {
namespace {

constexpr int kDim = 6;
constexpr int kMaxPoints = 64;

// Hot fields first: the visibility search reads n, off and nb of many facets.
struct Facet {
  double n[kDim];        // outward unit normal
  double off;            // n·x = off on the plane; the origin's distance inside
  double dist;           // distance of the current apex (valid when visit == iteration)
  int nb[kDim];          // nb[k]: the facet across the ridge opposite v[k]
  int visit;             // iteration stamp of the last distance evaluation
  int visible;           // iteration stamp when found visible
  std::uint8_t v[kDim];  // vertices
  bool alive;
  std::uint64_t mask;
  double area;      // 5-volume of the parallelotope on the facet's edges (5! × facet area)
  double err;       // bound on the plane's error, in units of 2⁻⁵² × scale
  double area_err;  // bound on the area's relative error, in units of 2⁻⁵²
  double far_dist;
  int out_head;  // first outside point (-1: none)
  int far_point;
};

// 16 bytes, so that the whole table stays in the L1 cache.
struct HashSlot {
  std::uint64_t key;
  int stamp;
  int ref;  // 8 × facet + its slot; -1 once matched
};

// Per-thread scratch, reused between calls so that a call allocates nothing once warm. The
// hot loops work on raw pointers into these (a std::vector's data pointer is reloaded after
// every store through a double* or int*, which cost ~10 % of the instructions).
struct Workspace {
  std::vector<Facet> facets;                    // by id; ids of retired facets are reused
  std::vector<int> free_ids, visible, created;  // each sized like `facets`
  std::vector<unsigned> hidden_slots;           // sized like `facets`
  std::vector<int> pending;
  std::vector<HashSlot> table;  // a power of two in size
  int table_stamp = 0;
  int next_out[kMaxPoints];
  double pts[kMaxPoints][kDim];

  // Room for facet ids below `n` (grows only, by doubling).
  void reserve(std::size_t n) {
    if (facets.size() >= n) return;
    std::size_t size = std::max<std::size_t>(facets.size(), 512);
    while (size < n) size *= 2;
    facets.resize(size);
    free_ids.resize(size);
    visible.resize(size);
    created.resize(size);
    hidden_slots.resize(size);
  }
};

// Not inlined on purpose: inlined into fastWrenchHull, GCC rematerialises the thread-local
// address at every use (in a shared library a __tls_get_addr call each time, ~7000 per hull)
// instead of keeping the pointer: 25 % of the instructions of a hull.
__attribute__((noinline)) Workspace& workspace() {
  thread_local Workspace ws;
  return ws;
}

// Two doubles per operation (SSE2 on x86-64, NEON on AArch64; GCC/Clang vector extension):
// the 6-D dot products, most of the arithmetic here, take three. Loads go through memcpy,
// which compiles to one unaligned vector load and keeps aliasing rules intact.
typedef double Vec2 __attribute__((vector_size(16)));

inline Vec2 load2(const double* p) {
  Vec2 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

inline void store2(double* p, Vec2 v) { std::memcpy(p, &v, sizeof v); }

inline double dot6(const double* a, const double* b) {
  const Vec2 s = load2(a) * load2(b) + load2(a + 2) * load2(b + 2) + load2(a + 4) * load2(b + 4);
  return s[0] + s[1];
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
  double(*pts)[kDim] = ws.pts;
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
    for (int c = 0; c < kDim; ++c) mean[c] += pts[i][c];
  for (int c = 0; c < kDim; ++c) mean[c] /= np;
  {
    double best = -1.0;
    for (int i = 0; i < np; ++i) {
      double d = 0.0;
      for (int c = 0; c < kDim; ++c) d += (pts[i][c] - mean[c]) * (pts[i][c] - mean[c]);
      if (d > best) {
        best = d;
        simplex[0] = i;
      }
    }
  }
  double basis[kDim][kDim];      // orthonormal directions of the span so far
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
    for (int c = 0; c < kDim; ++c) interior[c] += pts[simplex[k]][c];
  for (int c = 0; c < kDim; ++c) interior[c] /= kDim + 1;

  ws.reserve(1024);
  Facet* facets = ws.facets.data();
  int* free_ids = ws.free_ids.data();
  int num_free = 0;
  int high = 0;  // ids below are in use or free
  auto initFacet = [](Facet& f) {
    f.out_head = -1;
    f.far_point = -1;
    f.far_dist = 0.0;
    f.visit = -1;
    f.visible = -1;
    f.alive = true;
  };

  // The 7 facets of the simplex: facet i is opposite simplex vertex i.
  for (int i = 0; i <= kDim; ++i) {
    Facet& f = facets[high++];
    int k = 0;
    f.mask = 0;
    for (int j = 0; j <= kDim; ++j) {
      if (j == i) continue;
      f.v[k] = static_cast<std::uint8_t>(simplex[j]);
      f.mask |= 1ULL << simplex[j];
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
  auto assign = [&](int p, const int* cands, int num_cands) -> bool {
    int bf = -1;
    double bd = -HUGE_VAL;
    const double* pp = pts[p];
    for (int c = 0; c < num_cands; ++c) {
      const Facet& f = facets[cands[c]];
      const double d = dot6(f.n, pp) - f.off;
      if (d > bd) {
        bd = d;
        bf = cands[c];
      }
      if (d > 0.1 * scale) break;  // far enough outside: good for choosing apexes, and cheap
    }
    if (bd > clear_tol) {
      Facet& f = facets[bf];
      ws.next_out[p] = f.out_head;
      if (f.out_head < 0) pending.push_back(bf);
      f.out_head = p;
      if (bd > f.far_dist) {
        f.far_dist = bd;
        f.far_point = p;
      }
      return true;
    }
    if (bd > zero_tol) return false;
    discarded[num_discarded++] = p;
    return true;
  };
  {
    const int first[kDim + 1] = {0, 1, 2, 3, 4, 5, 6};
    for (int p = 0; p < np; ++p) {
      if (used >> p & 1ULL) continue;
      if (!assign(p, first, kDim + 1)) return false;
    }
  }

  int iteration = 0;
  while (!pending.empty()) {
    const int start = pending.back();
    pending.pop_back();
    if (!facets[start].alive || facets[start].out_head < 0) continue;
    ++iteration;
    const int apex = facets[start].far_point;
    const double* ap = pts[apex];

    // Visible region by search from `start` (it is connected); the search queue is the list.
    int* visible = ws.visible.data();
    int num_visible = 0;
    int horizon = 0;  // horizon ridges (visible facet, hidden neighbour), counted here
    facets[start].visit = iteration;
    facets[start].visible = iteration;
    facets[start].dist = facets[start].far_dist;
    visible[num_visible++] = start;
    unsigned* hidden_slots = ws.hidden_slots.data();  // per visible facet: the horizon ridges
    for (int qi = 0; qi < num_visible; ++qi) {
      const Facet& fv = facets[visible[qi]];
      unsigned hidden = 0;
      for (int k = 0; k < kDim; ++k) {
        const int g = fv.nb[k];
        Facet& fg = facets[g];
        if (fg.visit != iteration) {
          fg.visit = iteration;
          const double d = dot6(fg.n, ap) - fg.off;
          fg.dist = d;
          if (d > clear_tol) {
            fg.visible = iteration;
            visible[num_visible++] = g;
          } else if (d > zero_tol) {
            return false;  // barely outside: qhull's call
          }
        }
        if (fg.visible != iteration) {
          hidden |= 1u << k;
          ++horizon;
        }
      }
      hidden_slots[qi] = hidden;
    }

    // One new facet per horizon ridge; make room first so that no pointer moves below.
    if (static_cast<std::size_t>(high + horizon) > ws.facets.size()) {
      ws.reserve(static_cast<std::size_t>(high + horizon));
      facets = ws.facets.data();
      free_ids = ws.free_ids.data();
      visible = ws.visible.data();
      hidden_slots = ws.hidden_slots.data();
    }
    int* created = ws.created.data();
    int num_created = 0;

    // New facets find some of their neighbours among each other through a hash table.
    if (++ws.table_stamp == 0x7fffffff) {
      for (HashSlot& s : ws.table) s.stamp = -1;
      ws.table_stamp = 0;
    }
    const int stamp = ws.table_stamp;
    // At most a quarter full: 5 keys per horizon ridge.
    int hash_bits = 10;
    while ((std::size_t{1} << hash_bits) < 20 * static_cast<std::size_t>(horizon)) ++hash_bits;
    if (ws.table.size() < (std::size_t{1} << hash_bits)) {
      ws.table.assign(std::size_t{1} << hash_bits, HashSlot{0, -1, -1});
    }
    const int hash_shift = 64 - hash_bits;
    const std::size_t table_mask = (std::size_t{1} << hash_bits) - 1;
    HashSlot* table = ws.table.data();
    int unmatched = 0;
    const std::uint64_t apex_bit = 1ULL << apex;
    for (int qi = 0; qi < num_visible; ++qi) {
      const int fid = visible[qi];
      const Facet& old = facets[fid];
      int made[kDim], made_k[kDim];  // the new facets on old's horizon ridges, and their slots
      int num_made = 0;
      const unsigned visible_slots = ~hidden_slots[qi] & ((1u << kDim) - 1);
      for (unsigned rest = hidden_slots[qi]; rest != 0; rest &= rest - 1) {
        const int k = __builtin_ctz(rest);
        const int g = old.nb[k];
        Facet& fg = facets[g];
        const int id = num_free > 0 ? free_ids[--num_free] : high++;
        Facet& f = facets[id];
        std::memcpy(f.v, old.v, sizeof f.v);
        f.v[k] = static_cast<std::uint8_t>(apex);
        const std::uint64_t ridge = old.mask & ~(1ULL << old.v[k]);
        f.mask = ridge | apex_bit;
        f.nb[k] = g;
        initFacet(f);
        for (int j = 0; j < kDim; ++j) {
          if (fg.nb[j] == fid) {
            fg.nb[j] = id;
            break;
          }
        }
        // The planes through the ridge R = old ∩ fg form a pencil; the one through the apex is
        // ℓ = d_old ℓ_g − d_g ℓ_old (outward, since d_old > 0 ≥ d_g). Its area follows from
        // old's: both are cones over R, with heights in the ratio |raw| / |ℓ_g(old's vertex
        // off R)|. Far cheaper than solving for the plane; used while the error bounds stay
        // small, otherwise the plane is solved afresh.
        const double da = old.dist, dg = fg.dist;
        Vec2 raw[3];
        for (int c = 0; c < 3; ++c) raw[c] = da * load2(fg.n + 2 * c) - dg * load2(old.n + 2 * c);
        const Vec2 rr = raw[0] * raw[0] + raw[1] * raw[1] + raw[2] * raw[2];
        const double rn = std::sqrt(rr[0] + rr[1]);
        const double e = std::fabs(dot6(fg.n, pts[old.v[k]]) - fg.off);
        // (Two divisions instead of four: they are slow, and this runs ~500 times a hull.)
        const double inv = 1.0 / rn, inv_e = 1.0 / e;
        const double kappa = (da + std::fabs(dg)) * inv;
        const double err = kappa * std::max(old.err, fg.err) + 1.0;
        const double area_err = old.area_err + fg.err * scale * inv_e + kappa + 2.0;
        if (rn > 0.0 && e > 0.0 && err < 1e5 && area_err < 1e6) {
          for (int c = 0; c < 3; ++c) store2(f.n + 2 * c, raw[c] * inv);
          f.off = (da * fg.off - dg * old.off) * inv;
          f.area = old.area * rn * inv_e;
          f.err = err;
          f.area_err = area_err;
        } else if (!setPlane(&f, pts, interior)) {
          return false;
        }
        created[num_created++] = id;
        made[num_made] = id;
        made_k[num_made++] = k;
      }
      // The new facets on two horizon ridges of one visible facet share a ridge: the facet
      // without both vertices, plus the apex (a third of the pairs, linked without hashing).
      for (int a = 0; a < num_made; ++a) {
        for (int b = a + 1; b < num_made; ++b) {
          facets[made[a]].nb[made_k[b]] = made[b];
          facets[made[b]].nb[made_k[a]] = made[a];
        }
      }
      // Across a visible neighbour the partner comes from another visible facet: found by the
      // 3-face of the horizon that both ridges contain.
      for (int a = 0; a < num_made && visible_slots != 0; ++a) {
        const int id = made[a];
        const std::uint64_t ridge = old.mask & ~(1ULL << old.v[made_k[a]]);
        for (unsigned rest = visible_slots; rest != 0; rest &= rest - 1) {
          const int j = __builtin_ctz(rest);
          const std::uint64_t key = ridge & ~(1ULL << old.v[j]);
          std::size_t h = static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ULL) >> hash_shift);
          for (;;) {
            HashSlot& s = table[h];
            if (s.stamp != stamp) {
              s = HashSlot{key, stamp, 8 * id + j};
              ++unmatched;
              break;
            }
            if (s.key == key) {
              if (s.ref < 0) return false;  // a third facet on one ridge: broken topology
              facets[id].nb[j] = s.ref >> 3;
              facets[s.ref >> 3].nb[s.ref & 7] = id;
              s.ref = -1;
              --unmatched;
              break;
            }
            h = (h + 1) & table_mask;
          }
        }
      }
    }

    if (unmatched != 0) return false;

    // Retire the visible facets; their outside points go to the new facets or are inside.
    for (int qi = 0; qi < num_visible; ++qi) {
      Facet& f = facets[visible[qi]];
      f.alive = false;
      f.visible = -1;
      int p = f.out_head;
      f.out_head = -1;
      while (p >= 0) {
        const int next = ws.next_out[p];
        if (p != apex && !assign(p, created, num_created)) return false;
        p = next;
      }
    }
    for (int qi = 0; qi < num_visible; ++qi) free_ids[num_free++] = visible[qi];
  }

  // Points dropped as inside were tested against the hull of their time; check them against
  // the final one (cheap: usually none or a few).
  for (int i = 0; i < num_discarded; ++i) {
    const double* p = pts[discarded[i]];
    for (int id = 0; id < high; ++id) {
      const Facet& f = facets[id];
      if (!f.alive) continue;
      if (dot6(f.n, p) - f.off > zero_tol) return false;
    }
  }

  // Every plane must pass through its own vertices (the pencil's error bounds are estimates).
  // Metrics: V = (1/6) Σ h_f A_f with signed heights h_f = off (any origin works) and the
  // facet areas A_f = area/5!.
  double min_off = HUGE_VAL, vol = 0.0;
  int count = 0;
  for (int id = 0; id < high; ++id) {
    const Facet& f = facets[id];
    if (!f.alive) continue;
    for (int k = 0; k < kDim; ++k) {
      if (std::fabs(dot6(f.n, pts[f.v[k]]) - f.off) > zero_tol) return false;
    }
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

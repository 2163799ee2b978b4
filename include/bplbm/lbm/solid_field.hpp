// The covered cells of many moving solids as a dense field (docs/model.md §5.9): per cell a code (no solid,
// one solid's partially saturated cell, one solid's deep interior, or "listed") and the weight B, read by the
// bulk stream-collide kernel itself, so that a packing's covered cells cost one pass over the populations
// instead of a second pass over a list of SolidCells. The solid velocity at a cell is made in the kernel from
// the solid's rigid motion (U + omega x (x - x_c)), and the momentum each solid receives is summed there too.
// Cells shared by several solids are "listed": they go through the general SolidCell path of solid_cells.hpp
// after the bulk (the bulk's result for them is overwritten).
//
// For a cell of one solid the rule is that of partially_saturated_collide() and interior_collide(), with
// the equilibria made by opposite pairs (and, for TRT, the fluid collision fused in): the field path and
// the list path agree to round-off (tests/mpi/test_coupling.cpp). Kernel header: no MPI, no I/O, no
// allocation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "bplbm/lbm/collision.hpp"
#include "bplbm/lbm/d2q9.hpp"
#include "bplbm/lbm/lanes.hpp"
#include "bplbm/lbm/momentum_rounding.hpp"

namespace bplbm::lbm {

struct SolidField {
  static constexpr std::int32_t kNone = -1;    // no solid
  static constexpr std::int32_t kListed = -2;  // in the SolidCell list (several solids)
  /// Code of a deep interior cell of solid `id` (SolidCell::interior): -3 - id.
  static constexpr std::int32_t interior_code(std::int32_t id) { return -3 - id; }
  static constexpr std::int32_t interior_id(std::int32_t code) { return -3 - code; }

  // Per plane offset (LocalGrid::plane entries): code (>= 0: the solid's partially saturated cell) and B
  // (0 where the code is kNone or kListed, 1 in deep interiors).
  std::vector<std::int32_t> code;
  std::vector<double> weight;
  std::int64_t xs = 0, ys = 0;  // global index of owned cell (0, 0): cell centres are xs + i + 1/2
  // Per solid, lattice units: centre, velocity, angular velocity.
  std::vector<double> x, y, ux, uy, omega;
  // Per solid, out: (fx, fy, torque about the centre) added up by every stream_collide() over its cells.
  std::vector<double> momentum;
  // Per run of eight owned cells of a row (run r of row j, cells 8r..8r+7; index j * runs_per_row + r; a
  // row's last run of fewer than eight is not classed): kFluidRun (no solid), interior_code(id) (all eight
  // deep interior of one solid), one_solid_run(id, inner) (cells of one solid and fluid or listed
  // cells; bit l of `inner` set where cell 8r + l is a deep interior cell), kTwoSolidRun (cells of two
  // solids, which pairs[j * runs_per_row + r] names) or kMixedRun (cells of more). Lets the kernel take fluid
  // and interior runs without reading the per-cell arrays, and runs of one or two solids without reading the
  // codes.
  static constexpr std::int32_t kFluidRun = -1;
  static constexpr std::int32_t kMixedRun = -2;
  static constexpr std::int32_t kTwoSolidRun = INT32_MIN;  // below every interior_code()
  static constexpr std::int32_t kMaxSolids = 1 << 23;      // one_solid_run() fits an int32
  static constexpr std::int32_t one_solid_run(std::int32_t id, unsigned inner) {
    return (id << 8) | static_cast<std::int32_t>(inner & 0xffu);
  }
  static constexpr std::int32_t run_solid(std::int32_t run) { return run >> 8; }
  static constexpr unsigned run_inner(std::int32_t run) { return static_cast<unsigned>(run) & 0xffu; }
  std::vector<std::int32_t> runs;
  std::int64_t runs_per_row = 0;
  /// The two solids of a run classed kTwoSolidRun: bit l of `first_lanes` (`second_lanes`) set where cell
  /// 8r + l is a cell of solid `first` (`second`), of `inner` where it is a deep interior cell.
  struct TwoSolids {
    std::int32_t first = -1, second = -1;
    std::uint8_t first_lanes = 0, second_lanes = 0, inner = 0;
  };
  std::vector<TwoSolids> pairs;  // per run; read only where runs[] is kTwoSolidRun
};

namespace detail {

/// All nine shifted equilibria at once, by opposite pairs (f_k^eq and f_-k^eq share their symmetric part):
/// about half the operations of nine equilibrium_shifted() calls, equal to them to round-off.
template <class T>
[[gnu::always_inline]] inline void equilibria_t(T drho, T rho, T ux, T uy, T* eq) {
  using namespace d2q9;
  const T usq = 1.5 * (ux * ux + uy * uy);
  const T base = drho;  // rho - 1, not made from rho: in float, 1 + drho keeps only drho's first digits
  const T rho3 = 3.0 * rho, rho45 = 4.5 * rho;
  eq[0] = kW0 * (base - rho * usq);
  auto pair = [&](int k, int o, double w, T eu) {
    const T sym = base + (rho45 * eu * eu - rho * usq);
    const T anti = rho3 * eu;
    eq[k] = w * (sym + anti);
    eq[o] = w * (sym - anti);
  };
  pair(1, 3, kW1, ux);
  pair(2, 4, kW1, uy);
  pair(5, 7, kW2, ux + uy);
  pair(6, 8, kW2, uy - ux);
}

/// rho - 1 and the momentum (jx, jy) of the (shifted) populations `f`, summed as the collision operators do.
template <class V>
[[gnu::always_inline]] inline void density_momentum(const V* f, V& drho, V& jx, V& jy) {
  drho = f[0] + f[1] + f[2] + f[3] + f[4] + f[5] + f[6] + f[7] + f[8];
  jx = f[1] - f[3] + f[5] - f[6] - f[7] + f[8];
  jy = f[2] - f[4] + f[5] + f[6] - f[7] - f[8];
}

/// The rigid-body velocity U + omega x (x - x_c) of solid `s` at cell centres (x lanes, row centre y).
template <class V>
[[gnu::always_inline]] inline void rigid_velocity(const SolidField& field, std::size_t s, const V& x,
                                                  double y, V& usx, V& usy) {
  usx = V{} + (field.ux[s] - field.omega[s] * (y - field.y[s]));
  usy = field.uy[s] + field.omega[s] * (x - field.x[s]);
}

/// {0, 1, 2, ...}: each lane's index.
template <class V>
[[gnu::always_inline]] inline V lane_index() {
  V v{};
  for (int l = 0; l < kLanesOf<V>; ++l) v[l] = l;
  return v;
}

/// The x of the centres of the cells from local column i0, one per lane.
template <class V>
[[gnu::always_inline]] inline V lane_centres(const SolidField& field, std::int64_t i0) {
  return (static_cast<double>(field.xs + i0) + 0.5) + lane_index<V>();
}

/// What the kernels of a run of one solid need of its eight cells (from local column i0 of local row j):
/// the cell centres, the solid velocity at each, and the streamed-in density and momentum.
template <class V>
struct OneSolidLanes {
  std::size_t s;
  double y;
  V x, usx, usy, drho, jx, jy, rho;
  [[gnu::always_inline]] OneSolidLanes(const SolidField& field, std::int32_t id, std::int64_t i0,
                                       std::int64_t j, const V* f)
      : s(static_cast<std::size_t>(id)),
        y(static_cast<double>(field.ys + j) + 0.5),
        x(lane_centres<V>(field, i0)) {
    rigid_velocity(field, s, x, y, usx, usy);
    density_momentum(f, drho, jx, jy);
    rho = 1.0 + drho;
  }
  /// The torque about the solid's centre of the lanes' momentum (gx, gy).
  [[gnu::always_inline]] V torque(const SolidField& field, const V& gx, const V& gy) const {
    return (x - field.x[s]) * gy - (y - field.y[s]) * gx;
  }
};

}  // namespace detail

/// The momentum of consecutive vectors of one solid, summed lane-wise before it is added to the solid's
/// (one horizontal sum per run of a solid instead of one per vector); each cell's value rounded first
/// (rounded_momentum), so that every sum is exact. Summed in double in either precision.
struct MomentumRun {
  std::int32_t solid = -1;
  Vec8 fx{}, fy{}, torque{};
  template <class V>
  [[gnu::always_inline]] void add(SolidField& field, std::int32_t id, const V& gx, const V& gy, const V& gt) {
    if (solid != id) {
      flush(field);
      solid = id;
    }
    fx += rounded_momentum(as_doubles(gx));
    fy += rounded_momentum(as_doubles(gy));
    torque += rounded_momentum(as_doubles(gt));
  }
  void flush(SolidField& field) {
    if (solid < 0) return;
    double sx = 0.0, sy = 0.0, st = 0.0;
    for (int l = 0; l < kLanes; ++l) {
      sx += fx[l];
      sy += fy[l];
      st += torque[l];
    }
    double* out = &field.momentum[3 * static_cast<std::size_t>(solid)];
    out[0] += sx;
    out[1] += sy;
    out[2] += st;
    solid = -1;
    fx = fy = torque = Vec8{};
  }
};

/// Eight deep interior cells of solid `id` (cells i0..i0+7 of local row j): equilibrium at the solid's
/// velocity and each cell's own density, the solid taking j - rho U_s per cell (interior_collide()), as
/// field_collide8() does for them.
template <class V>
[[gnu::always_inline]] inline void interior_collide8(V* f, SolidField& field, MomentumRun& run,
                                                     std::int32_t id, std::int64_t i0, std::int64_t j) {
  const detail::OneSolidLanes<V> c(field, id, i0, j, f);
  detail::equilibria_t(c.drho, c.rho, c.usx, c.usy, f);
  const V gx = c.jx - c.rho * c.usx, gy = c.jy - c.rho * c.usy;
  run.add(field, id, gx, gy, c.torque(field, gx, gy));
}

/// The collision of eight cells of which the solid lanes belong to one solid or several: lanes with w = 0
/// get the fluid collision, partially saturated lanes (0 < w <= 1, not inner) the rule of
/// partially_saturated_collide() for one slot, inner lanes that of interior_collide(). (usx, usy) is each
/// lane's solid velocity; (gx, gy) returns each lane's momentum to its solid (zero in fluid lanes).
///
/// The rule, Omega^S_k = f_-k - f_k + f_k^eq(rho, U_s) - f_-k^eq(rho, u) blended as (1 - B) Omega^F + B
/// Omega^S, is made by opposite pairs (k, o = -k) on their symmetric and antisymmetric parts. For TRT the
/// fluid collision is fused in and the blend is folded into per-lane coefficients (a = (1 - B) omega+,
/// b = (1 - B) omega-):
///   p = (a - B) f^eq+(u) + B f^eq+(U_s) - a f+,  m = (b + B) f^eq-(u) + B f^eq-(U_s) - (b/2 + B) (f_k -
///   f_o), f_k += p + m,  f_o += p - m,
/// about half the operations of making the fluid and the solid updates apart and blending them. Inner
/// lanes take a = B = 1, b = -1, which gives f^eq(rho, U_s). For Rr the blend is made on the nine raw
/// moments that rr relaxes, before its one map back to populations (about half the operations of a
/// collision and a blend apart). Other models collide apart and are blended after. Either way a lane equals
/// the list path (and a fluid lane Trt::collide()) to round-off only. The momentum to the solids, -B sum_k
/// Omega^S_k e_k, is summed in closed form: the antisymmetric parts of the equilibria sum to rho (U_s + u) /
/// 2 and those of the populations to j, so it is B (2 j - rho (U_s + u)); inner lanes take j - rho U_s.
template <class V, class M, class Op, bool kForced>
[[gnu::always_inline]] inline void psm_collide8(V* f, const Op& op, double fx, double fy, const V& drho,
                                                const V& rho, const V& jx, const V& jy, const V& usx,
                                                const V& usy, const V& w, const M& is_inner, V& gx, V& gy) {
  using namespace d2q9;
  const V inv_rho = 1.0 / rho;
  V ux = jx * inv_rho;
  V uy = jy * inv_rho;
  if constexpr (kForced) {
    ux += 0.5 * fx * inv_rho;
    uy += 0.5 * fy * inv_rho;
  }
  const V usq_s = 1.5 * (usx * usx + usy * usy), usq_f = 1.5 * (ux * ux + uy * uy);
  const V uf = ux * fx + uy * fy;
  if constexpr (std::is_same_v<Op, Trt>) {
    const V one = V{} + 1.0;
    const V ws = select(is_inner, one, w);  // B, and 1 in inner lanes
    const V a = select(is_inner, one, (1.0 - w) * op.omega_plus);
    const V b = select(is_inner, -one, (1.0 - w) * op.omega_minus);
    // Per pair, with P and M the pair's equilibrium parts (P = w_k (base + 4.5 ram eu_f^2 + 4.5 rw eu_s^2),
    // M = 3 w_k rho ((b + B) eu_f + B eu_s)): f_k += p + m and f_o += p - m become
    // f_k = alpha f_k + beta f_o + (P + M) and f_o = alpha f_o + beta f_k + (P - M), alpha = 1 - a/2 - md,
    // beta = md - a/2 (inner lanes: alpha = beta = 0, f^eq exactly). The coefficients are scaled by the
    // two weights once, not per pair.
    const V ram = rho * (a - ws), rw = rho * ws, rbw = rho * (b + ws);
    const V base = a * drho - (ram * usq_f + rw * usq_s);
    const V ha = 0.5 * a, md = 0.5 * b + ws;
    const V alpha = (1.0 - ha) - md, beta = md - ha;
    V fluid_share{};  // (1 - B): the share of the fluid collision's forcing
    if constexpr (kForced) fluid_share = one - ws;
    f[0] = kW0 * base + (1.0 - a) * f[0];
    if constexpr (kForced) f[0] += fluid_share * ((1.0 - 0.5 * op.omega_plus) * kW0 * (-3.0 * uf));
    struct Scaled {
      V d, cf, cs, mf, ms;
    };
    auto scaled = [&](double wk) {
      return Scaled{wk * base, (4.5 * wk) * ram, (4.5 * wk) * rw, (3.0 * wk) * rbw, (3.0 * wk) * rw};
    };
    const Scaled s1 = scaled(kW1), s2 = scaled(kW2);
    auto pair = [&](int k, int o, const Scaled& c, double wk, const V& eu_s, const V& eu_f, double ef) {
      V p = c.d + c.cf * (eu_f * eu_f) + c.cs * (eu_s * eu_s);
      V m = c.mf * eu_f + c.ms * eu_s;
      if constexpr (kForced) {
        p += fluid_share * ((1.0 - 0.5 * op.omega_plus) * wk * (9.0 * eu_f * ef - 3.0 * uf));
        m += fluid_share * ((1.0 - 0.5 * op.omega_minus) * wk * 3.0 * ef);
      }
      const V fk = f[k], fo = f[o];
      f[k] = alpha * fk + (beta * fo + (p + m));
      f[o] = alpha * fo + (beta * fk + (p - m));
    };
    pair(1, 3, s1, kW1, usx, ux, fx);
    pair(2, 4, s1, kW1, usy, uy, fy);
    pair(5, 7, s2, kW2, usx + usy, ux + uy, fx + fy);
    pair(6, 8, s2, kW2, usy - usx, uy - ux, fy - fx);
  } else if constexpr (std::is_same_v<Op, Rr>) {
    // In moment space (rr collides there anyway): rr's post-collision raw moments, the solid rule's, the
    // blend of the two, and one map back to populations. With second-order equilibria the solid rule's
    // moments are, by parity, the even raw moments of f plus those of f^eq(U_s) - f^eq(u), the odd ones
    // those of f^eq(U_s) + f^eq(u) less f's: rho U u, rho U u + rho/3 delta, rho U_y / 3, rho U_x / 3
    // and rho/9 + rho |U|^2 / 3 for U = U_s, u. Inner lanes take the moments of f^eq(U_s) itself.
    using Moments = Rr::RawMoments<V>;
    const Moments mf = op.template post_collision<kForced>(f, drho, rho, inv_rho, jx, jy, ux, uy, fx, fy);
    const V diag = f[5] + f[6] + f[7] + f[8];
    const V mxx = f[1] + f[3] + diag, myy = f[2] + f[4] + diag, mxy = f[5] - f[6] + f[7] - f[8];
    const V mxxy = f[5] + f[6] - f[7] - f[8], mxyy = f[5] - f[6] - f[7] + f[8];
    const V rsx = rho * usx, rsy = rho * usy, rux = rho * ux, ruy = rho * uy;
    const V sxx = rsx * usx, syy = rsy * usy, fxx = rux * ux, fyy = ruy * uy;
    const V third = drho * (1.0 / 3.0);
    auto blend = [&](const V& fluid, const V& solid, const V& inner) {
      return select(is_inner, inner, fluid + w * (solid - fluid));
    };
    const Moments m{drho,
                    blend(mf.px, (rsx + rux) - jx, rsx),
                    blend(mf.py, (rsy + ruy) - jy, rsy),
                    blend(mf.rxx, mxx + (sxx - fxx), third + sxx),
                    blend(mf.ryy, myy + (syy - fyy), third + syy),
                    blend(mf.pxy, mxy + (rsx * usy - rux * uy), rsx * usy),
                    blend(mf.rxxy, (rsy + ruy) * (1.0 / 3.0) - mxxy, rsy * (1.0 / 3.0)),
                    blend(mf.rxyy, (rsx + rux) * (1.0 / 3.0) - mxyy, rsx * (1.0 / 3.0)),
                    blend(mf.rxxyy, diag + ((sxx + syy) - (fxx + fyy)) * (1.0 / 3.0),
                          drho * (1.0 / 9.0) + (sxx + syy) * (1.0 / 3.0))};
    Rr::populations(f, m);
  } else {
    const V pre[kQ] = {f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8]};
    bool all_solid = true;
    for (int l = 0; l < kLanesOf<V>; ++l) all_solid = all_solid && w[l] == 1.0;
    if (!all_solid) op.template collide<kForced>(f, fx, fy);  // f: the fluid collision
    {
      const V eq_s0 = kW0 * (drho - rho * usq_s), eq_f0 = kW0 * (drho - rho * usq_f);
      const V fluid_delta = f[0] - pre[0];
      const V out = pre[0] + (fluid_delta + w * ((eq_s0 - eq_f0) - fluid_delta));
      f[0] = select(is_inner, eq_s0, out);
    }
    // On a pair its symmetric part is S = eq_s^+ - eq_f^+, its antisymmetric part A = eq_s^- + eq_f^- -
    // (f_k - f_o); the blend is made on the parts.
    auto pair = [&](int k, int o, double wk, const V& eu_s, const V& eu_f) {
      const V eq_plus = wk * (drho + rho * (4.5 * eu_f * eu_f - usq_f));
      const V eq_minus = wk * rho * 3.0 * eu_f;
      const V eqs_plus = wk * (drho + rho * (4.5 * eu_s * eu_s - usq_s));
      const V eqs_minus = wk * rho * 3.0 * eu_s;
      const V sym = eqs_plus - eq_plus, anti = (eqs_minus + eq_minus) - (pre[k] - pre[o]);
      const V d_plus = 0.5 * ((f[k] - pre[k]) + (f[o] - pre[o]));
      const V d_minus = 0.5 * ((f[k] - pre[k]) - (f[o] - pre[o]));
      const V p = d_plus + w * (sym - d_plus), m = d_minus + w * (anti - d_minus);
      f[k] = select(is_inner, eqs_plus + eqs_minus, pre[k] + (p + m));
      f[o] = select(is_inner, eqs_plus - eqs_minus, pre[o] + (p - m));
    };
    pair(1, 3, kW1, usx, ux);
    pair(2, 4, kW1, usy, uy);
    pair(5, 7, kW2, usx + usy, ux + uy);
    pair(6, 8, kW2, usy - usx, uy - ux);
  }
  gx = select(is_inner, jx - rho * usx, w * (2.0 * jx - rho * (usx + ux)));
  gy = select(is_inner, jy - rho * usy, w * (2.0 * jy - rho * (usy + uy)));
}

/// Lane l's bit, one per lane: {1, 2, 4, ...}.
template <class M>
[[gnu::always_inline]] inline M lane_bits() {
  M m{};
  for (int l = 0; l < static_cast<int>(sizeof(M) / sizeof(m[0])); ++l) m[l] = std::int64_t{1} << l;
  return m;
}

/// The mask of the lanes whose bit is set in `bits` (bit l: lane l).
template <class M>
[[gnu::always_inline]] inline M lanes_of_bits(unsigned bits) {
  using Lane = std::remove_cv_t<std::remove_reference_t<decltype(M{}[0])>>;
  return (lane_bits<M>() & static_cast<Lane>(bits)) != 0;
}

/// Whether a run of one solid's edge is collided as two halves of four lanes: where the vectors hold four
/// doubles (AVX2), a GCC vector of eight is two registers per value, and the edge's collisions, with about
/// thirty values live, spill most of them to the stack; half as many values fit (docs/kernel-notes.md).
#if defined(__AVX512F__)
inline constexpr bool kHalvedEdges = false;
#else
inline constexpr bool kHalvedEdges = true;
#endif

/// The lanes of a run of one solid's edge (cells i0.. of local row j, plane offset c; bit l of `inner`
/// set where lane l is a deep interior cell): psm_collide8() with every solid lane's velocity from solid
/// `id`, and no codes read; (gx, gy, gt) return the lanes' momentum and torque to the solid.
template <class V, class M, class Op, bool kForced>
[[gnu::always_inline]] inline void one_solid_lanes(V* f, const Op& op, double fx, double fy,
                                                   const SolidField& field, std::int32_t id, unsigned inner,
                                                   std::ptrdiff_t c, std::int64_t i0, std::int64_t j, V& gx,
                                                   V& gy, V& gt) {
  const M is_inner = lanes_of_bits<M>(inner);
  const detail::OneSolidLanes<V> l(field, id, i0, j, f);
  V w;
  load_lanes(&field.weight[static_cast<std::size_t>(c)], w);
  psm_collide8<V, M, Op, kForced>(f, op, fx, fy, l.drho, l.rho, l.jx, l.jy, l.usx, l.usy, w, is_inner, gx,
                                  gy);
  gt = l.torque(field, gx, gy);
}

/// Eight cells of one run_class one_solid_run(id, inner) (cells i0..i0+7 of local row j, plane offset c):
/// one_solid_lanes(), in two halves where kHalvedEdges; the solid takes the momentum of the eight.
template <class V, class M, class Op, bool kForced>
[[gnu::always_inline]] inline void one_solid_collide8(V* f, const Op& op, double fx, double fy,
                                                      SolidField& field, MomentumRun& run, std::ptrdiff_t c,
                                                      std::int64_t i0, std::int64_t j,
                                                      std::int32_t run_class) {
  const std::int32_t id = SolidField::run_solid(run_class);
  const unsigned inner = SolidField::run_inner(run_class);
  V gx, gy, gt;
  if constexpr (kHalvedEdges && std::is_same_v<V, Vec8>) {
    using H = double __attribute__((vector_size(32)));
    using HM = std::int64_t __attribute__((vector_size(32)));
    H lo[d2q9::kQ], hi[d2q9::kQ];
    for (int k = 0; k < d2q9::kQ; ++k) {
      lo[k] = __builtin_shufflevector(f[k], f[k], 0, 1, 2, 3);
      hi[k] = __builtin_shufflevector(f[k], f[k], 4, 5, 6, 7);
    }
    H gx_lo, gy_lo, gt_lo, gx_hi, gy_hi, gt_hi;
    one_solid_lanes<H, HM, Op, kForced>(lo, op, fx, fy, field, id, inner, c, i0, j, gx_lo, gy_lo, gt_lo);
    one_solid_lanes<H, HM, Op, kForced>(hi, op, fx, fy, field, id, inner >> 4, c + 4, i0 + 4, j, gx_hi, gy_hi,
                                        gt_hi);
    for (int k = 0; k < d2q9::kQ; ++k) f[k] = __builtin_shufflevector(lo[k], hi[k], 0, 1, 2, 3, 4, 5, 6, 7);
    gx = __builtin_shufflevector(gx_lo, gx_hi, 0, 1, 2, 3, 4, 5, 6, 7);
    gy = __builtin_shufflevector(gy_lo, gy_hi, 0, 1, 2, 3, 4, 5, 6, 7);
    gt = __builtin_shufflevector(gt_lo, gt_hi, 0, 1, 2, 3, 4, 5, 6, 7);
  } else {
    one_solid_lanes<V, M, Op, kForced>(f, op, fx, fy, field, id, inner, c, i0, j, gx, gy, gt);
  }
  run.add(field, id, gx, gy, gt);
}

/// psm_collide8() for eight cells whose solids' motions are given per lane (centre (sx, sy), velocity
/// (sux, suy), angular velocity som; cell centres x, row centre y): the solid velocity at each cell centre,
/// U + omega x (x - x_c) as rigid_velocity() makes it, the collision, and each lane's momentum (gx, gy) and
/// its torque gt about its solid's centre. For the runs of several solids.
template <class V, class M, class Op, bool kForced>
[[gnu::always_inline]] inline void psm_lanes_collide8(V* f, const Op& op, double fx, double fy, const V& x,
                                                      double y, const V& sx, const V& sy, const V& sux,
                                                      const V& suy, const V& som, const V& w,
                                                      const M& is_inner, V& gx, V& gy, V& gt) {
  const V usx = sux - som * (y - sy), usy = suy + som * (x - sx);
  V drho, jx, jy;
  detail::density_momentum(f, drho, jx, jy);
  const V rho = 1.0 + drho;
  psm_collide8<V, M, Op, kForced>(f, op, fx, fy, drho, rho, jx, jy, usx, usy, w, is_inner, gx, gy);
  gt = (x - sx) * gy - (y - sy) * gx;
}

/// Eight cells of a run classed kTwoSolidRun (cells i0..i0+7 of local row j, plane offset c): psm_collide8()
/// with each solid lane's velocity from the solid `two` names for it, and no codes read; each solid takes
/// the momentum of its lanes.
template <class V, class M, class Op, bool kForced>
[[gnu::always_inline]] inline void two_solid_collide8(V* f, const Op& op, double fx, double fy,
                                                      SolidField& field, MomentumRun& run,
                                                      const SolidField::TwoSolids& two, std::ptrdiff_t c,
                                                      std::int64_t i0, std::int64_t j) {
  const M is_inner = lanes_of_bits<M>(two.inner);
  const M in_first = lanes_of_bits<M>(two.first_lanes);
  const M in_second = lanes_of_bits<M>(two.second_lanes);
  const std::size_t a = static_cast<std::size_t>(two.first), b = static_cast<std::size_t>(two.second);
  const double y = static_cast<double>(field.ys + j) + 0.5;
  const V x = detail::lane_centres<V>(field, i0);
  const V sx = select(in_first, V{} + field.x[a], V{} + field.x[b]);
  const V sy = select(in_first, V{} + field.y[a], V{} + field.y[b]);
  const V som = select(in_first, V{} + field.omega[a], V{} + field.omega[b]);
  const V sux = select(in_first, V{} + field.ux[a], V{} + field.ux[b]);
  const V suy = select(in_first, V{} + field.uy[a], V{} + field.uy[b]);
  V w;
  load_lanes(&field.weight[static_cast<std::size_t>(c)], w);
  V gx, gy, gt;
  psm_lanes_collide8<V, M, Op, kForced>(f, op, fx, fy, x, y, sx, sy, sux, suy, som, w, is_inner, gx, gy, gt);
  run.add(field, two.first, select(in_first, gx, V{}), select(in_first, gy, V{}), select(in_first, gt, V{}));
  run.add(field, two.second, select(in_second, gx, V{}), select(in_second, gy, V{}),
          select(in_second, gt, V{}));
}

/// Eight cell codes as one GCC vector.
using Codes8 = std::int32_t __attribute__((vector_size(32)));

/// Collides eight cells in lanes of `f` (pre-collision in, post-collision out) with the field: lanes of
/// no solid (and listed lanes) get the fluid collision, partially saturated lanes the rule of
/// partially_saturated_collide() for one slot, interior lanes that of interior_collide(). `c` is the plane
/// offset of lane 0, (i0, j) its local cell; lanes >= `lanes` are padding (their code is taken as none).
/// A lane's populations depend on its own cell and on the path its run takes (a fluid run's
/// Trt::collide() or a solid run's psm_collide8() round differently), so where another decomposition cuts
/// the rows elsewhere they agree to round-off (tests/mpi/test_coupling.cpp); so do the momentum sums.
/// The lanes' solids are taken in vectors (no branch per lane): each lane's solid velocity from its solid's
/// motion, gathered, and the momentum given solid by solid, one masked sum each.
template <class V, class M, class Op, bool kForced>
[[gnu::always_inline]] inline void field_collide8(V* f, const Op& op, double fx, double fy, SolidField& field,
                                                  MomentumRun& run, std::ptrdiff_t c, std::int64_t i0,
                                                  std::int64_t j, int lanes) {
  Codes8 code32;
  V w;
  if (lanes == 8) {
    __builtin_memcpy(&code32, &field.code[static_cast<std::size_t>(c)], sizeof(code32));
    load_lanes(&field.weight[static_cast<std::size_t>(c)], w);
  } else {
    for (int l = 0; l < 8; ++l) {
      code32[l] = l < lanes ? field.code[static_cast<std::size_t>(c + l)] : SolidField::kNone;
      w[l] = l < lanes ? field.weight[static_cast<std::size_t>(c + l)] : 0.0;
    }
  }
  const M code = __builtin_convertvector(code32, M);
  // The solid of each lane (-1: none or listed); w is 0 in fluid and listed lanes and 1 in interior
  // lanes (the field stores it so); interior lanes take eq_s.
  const M is_inner = code <= -3;
  const M id = code >= 0 ? code : (is_inner ? -3 - code : M{} - 1);
  const M is_solid = id >= 0;
  unsigned solid_bits = 0;
  for (int l = 0; l < 8; ++l) solid_bits |= static_cast<unsigned>(is_solid[l] != 0) << l;
  if (solid_bits == 0) {
    op.template collide<kForced>(f, fx, fy);
    return;
  }
  // Each lane's solid's centre and motion (lanes of no solid read solid 0's, unused).
  const M at = is_solid ? id : M{};
  V sx, sy, sux, suy, som;
  for (int l = 0; l < 8; ++l) {
    const std::size_t s = static_cast<std::size_t>(at[l]);
    sx[l] = field.x[s];
    sy[l] = field.y[s];
    sux[l] = field.ux[s];
    suy[l] = field.uy[s];
    som[l] = field.omega[s];
  }
  const double y = static_cast<double>(field.ys + j) + 0.5;
  const V x = detail::lane_centres<V>(field, i0);
  V gx, gy, gt;
  psm_lanes_collide8<V, M, Op, kForced>(f, op, fx, fy, x, y, sx, sy, sux, suy, som, w, is_inner, gx, gy, gt);
  // Each solid of the vector takes the sum of its lanes.
  while (solid_bits != 0) {
    const int l = __builtin_ctz(solid_bits);
    const auto s = id[l];
    const M mine = is_solid & (id == s);
    for (int k = 0; k < 8; ++k) solid_bits &= ~(static_cast<unsigned>(mine[k] != 0) << k);
    run.add(field, static_cast<std::int32_t>(s), select(mine, gx, V{}), select(mine, gy, V{}),
            select(mine, gt, V{}));
  }
}

}  // namespace bplbm::lbm

// Collision operators for D2Q9 with Guo forcing (Guo, Zheng & Shi 2002). Kernel header: no MPI, no
// allocation. Each operator maps the pre-collision populations of one cell to post-collision ones in place.
// Populations are stored shifted by their weights, f~_k = f_k - w_k (so rho = 1 + sum f~): the sums then add
// small numbers, which keeps mass conserved to round-off over long runs. The body force (fx, fy) is in
// lattice units (force per cell volume), and the velocity used in the equilibrium is u = (sum f e + F/2) /
// rho. T is double or a GCC vector of doubles (one lane per cell, see stream_collide.hpp); the same
// operations run in the same order either way, so a cell's result does not depend on which path computed it.
#pragma once

#include <cmath>
#include <cstddef>
#include <type_traits>
#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "bplbm/core/name_table.hpp"
#include "bplbm/lbm/d2q9.hpp"
#include "bplbm/lbm/lanes.hpp"

namespace bplbm::lbm {

/// The collision operators by name (key fluid.collision), in the order of CollisionModel's alternatives
/// (fluid.hpp): Bgk, Trt, Mrt, Rr.
enum class CollisionOperator { kBgk, kTrt, kMrt, kRr };
inline constexpr core::NameTable<CollisionOperator, 4> kCollisionOperators{{
    {"bgk", CollisionOperator::kBgk, "Bhatnagar-Gross-Krook"},
    {"trt", CollisionOperator::kTrt, "two relaxation times"},
    {"mrt", CollisionOperator::kMrt, "Lallemand & Luo 2000"},
    {"rr", CollisionOperator::kRr,
     "recursive-regularized BGK, Malaspinas 2015 / Coreixas et al. 2017; stable as tau -> 1/2"},
}};
static_assert(core::names_are_unique(kCollisionOperators));

/// rho u as the collisions take it, from the populations' momentum j, the force component f (added as f / 2
/// when kForced) and the rho and u made from them. In float it is j (+ f / 2) itself: rho (j / rho) differs
/// from it by a rounding every step, and that bias lowered the viscosity by 14 % at tau - 1/2 = 1.2e-5
/// (Taylor-Green; docs/kernel-notes.md). Double keeps rho u, whose rounding is 1e-16, so that its results
/// stay bit for bit as they were.
template <bool kForced, class T>
[[gnu::always_inline]] inline T momentum_of(const T& j, double f, const T& rho, const T& u) {
  if constexpr (std::is_same_v<T, Float8>) {
    if constexpr (kForced) return j + 0.5 * f;
    return j;
  } else {
    return rho * u;
  }
}

/// BGK, single relaxation time (Bhatnagar, Gross & Krook 1954; Wang et al. 2019, eq. 9). omega = 1 / tau.
struct Bgk {
  double omega;

  template <bool kForced, class T>
  [[gnu::always_inline]] inline void collide(T* f, double fx, double fy) const {
    using namespace d2q9;
    const T drho = f[0] + f[1] + f[2] + f[3] + f[4] + f[5] + f[6] + f[7] + f[8];
    const T rho = 1.0 + drho;
    const T inv_rho = 1.0 / rho;
    T ux = (f[1] - f[3] + f[5] - f[6] - f[7] + f[8]) * inv_rho;
    T uy = (f[2] - f[4] + f[5] + f[6] - f[7] - f[8]) * inv_rho;
    if constexpr (kForced) {
      ux += 0.5 * fx * inv_rho;
      uy += 0.5 * fy * inv_rho;
    }
    const T usq = 1.5 * (ux * ux + uy * uy);
    const double force_scale = 1.0 - 0.5 * omega;
    const T uf = ux * fx + uy * fy;
    // Written out per direction so that the compiler vectorises across cells.
    auto relax = [&](T& fk, double w, T eu, double ef) {
      fk += omega * (w * (drho + rho * (3.0 * eu + 4.5 * eu * eu - usq)) - fk);
      if constexpr (kForced) fk += force_scale * w * (3.0 * (ef - uf) + 9.0 * eu * ef);
    };
    f[0] += omega * (kW0 * (drho - rho * usq) - f[0]);
    if constexpr (kForced) f[0] += force_scale * kW0 * (-3.0 * uf);
    relax(f[1], kW1, ux, fx);
    relax(f[2], kW1, uy, fy);
    relax(f[3], kW1, -ux, -fx);
    relax(f[4], kW1, -uy, -fy);
    relax(f[5], kW2, ux + uy, fx + fy);
    relax(f[6], kW2, uy - ux, fy - fx);
    relax(f[7], kW2, -ux - uy, -fx - fy);
    relax(f[8], kW2, ux - uy, fx - fy);
  }
};

/// TRT, two relaxation times (Ginzburg, Verhaeghe & d'Humières 2008): symmetric parts relax with
/// omega_plus = 1/tau, antisymmetric with omega_minus from the magic parameter
/// Lambda = (1/omega_plus - 1/2)(1/omega_minus - 1/2). Lambda = 3/16 puts bounce-back walls half-way exactly.
struct Trt {
  double omega_plus;
  double omega_minus;

  static Trt from_tau(double tau, double magic) {
    const double tau_minus = 0.5 + magic / (tau - 0.5);
    return Trt{1.0 / tau, 1.0 / tau_minus};
  }

  template <bool kForced, class T>
  [[gnu::always_inline]] inline void collide(T* f, double fx, double fy) const {
    using namespace d2q9;
    const T drho = f[0] + f[1] + f[2] + f[3] + f[4] + f[5] + f[6] + f[7] + f[8];
    const T rho = 1.0 + drho;
    const T inv_rho = 1.0 / rho;
    const T jx = f[1] - f[3] + f[5] - f[6] - f[7] + f[8];
    const T jy = f[2] - f[4] + f[5] + f[6] - f[7] - f[8];
    T ux = jx * inv_rho;
    T uy = jy * inv_rho;
    if constexpr (kForced) {
      ux += 0.5 * fx * inv_rho;
      uy += 0.5 * fy * inv_rho;
    }
    const T usq = 1.5 * (ux * ux + uy * uy);
    const double sp = 1.0 - 0.5 * omega_plus, sm = 1.0 - 0.5 * omega_minus;
    const T uf = ux * fx + uy * fy;
    // The antisymmetric equilibria's rho u (used in float only: momentum_of).
    const T mx = momentum_of<kForced>(jx, fx, rho, ux), my = momentum_of<kForced>(jy, fy, rho, uy);
    // Rest population: purely symmetric.
    f[0] += omega_plus * (kW0 * (drho - rho * usq) - f[0]);
    if constexpr (kForced) f[0] += sp * kW0 * (-3.0 * uf);
    // Pairs (k, opposite k), written out so that the compiler vectorises across cells; em = e . (rho u).
    auto pair = [&](T& fk, T& fo, double w, T eu, T em, double ef) {
      const T eq_plus = w * (drho + rho * (4.5 * eu * eu - usq));
      T eq_minus;
      if constexpr (std::is_same_v<T, Float8>) {
        eq_minus = w * 3.0 * em;
      } else {
        eq_minus = w * rho * 3.0 * eu;
      }
      const T f_plus = 0.5 * (fk + fo), f_minus = 0.5 * (fk - fo);
      T d_plus = omega_plus * (eq_plus - f_plus);
      T d_minus = omega_minus * (eq_minus - f_minus);
      if constexpr (kForced) {
        d_plus += sp * w * (9.0 * eu * ef - 3.0 * uf);
        d_minus += sm * w * 3.0 * ef;
      }
      fk += d_plus + d_minus;
      fo += d_plus - d_minus;
    };
    pair(f[1], f[3], kW1, ux, mx, fx);
    pair(f[2], f[4], kW1, uy, my, fy);
    pair(f[5], f[7], kW2, ux + uy, mx + my, fx + fy);
    pair(f[6], f[8], kW2, uy - ux, my - mx, fy - fx);
  }
};

/// MRT in the moment basis of Lallemand & Luo (2000): m = (rho, e, eps, jx, qx, jy, qy, pxx, pxy), with
/// rates s_e, s_eps (energy and its square), s_q (heat flux) and s_nu = 1/tau (stress). Guo forcing is
/// applied in moment space as (I - S/2) M F. With s_e = s_eps = s_nu and s_q = omega_minus it equals TRT.
struct Mrt {
  double s_e, s_eps, s_q, s_nu;

  template <bool kForced, class T>
  [[gnu::always_inline]] inline void collide(T* f, double fx, double fy) const {
    const T drho = f[0] + f[1] + f[2] + f[3] + f[4] + f[5] + f[6] + f[7] + f[8];
    const T rho = 1.0 + drho;
    const T axis = f[1] + f[2] + f[3] + f[4];
    const T diag = f[5] + f[6] + f[7] + f[8];
    const T e = -4.0 * f[0] - axis + 2.0 * diag;
    const T eps = 4.0 * f[0] - 2.0 * axis + diag;
    const T jx = f[1] - f[3] + f[5] - f[6] - f[7] + f[8];
    const T jy = f[2] - f[4] + f[5] + f[6] - f[7] - f[8];
    const T qx = -2.0 * (f[1] - f[3]) + f[5] - f[6] - f[7] + f[8];
    const T qy = -2.0 * (f[2] - f[4]) + f[5] + f[6] - f[7] - f[8];
    const T pxx = f[1] - f[2] + f[3] - f[4];
    const T pxy = f[5] - f[6] + f[7] - f[8];

    const T inv_rho = 1.0 / rho;
    T ux = jx * inv_rho, uy = jy * inv_rho;
    if constexpr (kForced) {
      ux += 0.5 * fx * inv_rho;
      uy += 0.5 * fy * inv_rho;
    }
    const T u2 = ux * ux + uy * uy;
    // e and eps of the shifted populations: e(f) = e(f~) - 2, eps(f) = eps(f~) + 1.
    T de = -s_e * (e + 2.0 * drho - 3.0 * rho * u2);
    T deps = -s_eps * (eps - drho + 3.0 * rho * u2);
    T dqx = -s_q * (qx + rho * ux);
    T dqy = -s_q * (qy + rho * uy);
    T dpxx = -s_nu * (pxx - rho * (ux * ux - uy * uy));
    T dpxy = -s_nu * (pxy - rho * ux * uy);
    T djx{}, djy{};  // zero
    if constexpr (kForced) {
      const T uf = ux * fx + uy * fy;
      de += (1.0 - 0.5 * s_e) * 6.0 * uf;
      deps += (1.0 - 0.5 * s_eps) * (-6.0 * uf);
      dqx += (1.0 - 0.5 * s_q) * (-fx);
      dqy += (1.0 - 0.5 * s_q) * (-fy);
      dpxx += (1.0 - 0.5 * s_nu) * 2.0 * (ux * fx - uy * fy);
      dpxy += (1.0 - 0.5 * s_nu) * (ux * fy + uy * fx);
      djx = djx + fx;
      djy = djy + fy;
    }
    // f += M^-1 dm, with M^-1 = M^T diag(1/9, 1/36, 1/36, 1/6, 1/12, 1/6, 1/12, 1/4, 1/4).
    const T a = de * (1.0 / 36.0), b = deps * (1.0 / 36.0);
    const T cx = djx * (1.0 / 6.0), cy = djy * (1.0 / 6.0), gx = dqx * (1.0 / 12.0), gy = dqy * (1.0 / 12.0);
    const T p = dpxx * 0.25, s = dpxy * 0.25;
    f[0] += -4.0 * a + 4.0 * b;
    f[1] += -a - 2.0 * b + cx - 2.0 * gx + p;
    f[2] += -a - 2.0 * b + cy - 2.0 * gy - p;
    f[3] += -a - 2.0 * b - cx + 2.0 * gx + p;
    f[4] += -a - 2.0 * b - cy + 2.0 * gy - p;
    f[5] += 2.0 * a + b + cx + gx + cy + gy + s;
    f[6] += 2.0 * a + b - cx - gx + cy + gy - s;
    f[7] += 2.0 * a + b - cx - gx - cy - gy + s;
    f[8] += 2.0 * a + b + cx + gx - cy - gy - s;
  }
};

/// The subgrid models by name (key fluid.les), applied inside an operator that supports them (Rr).
enum class SubgridModel { kNone, kSmagorinsky };
inline constexpr core::NameTable<SubgridModel, 2> kSubgridModels{{
    {"none", SubgridModel::kNone, "no subgrid model: the molecular viscosity only"},
    {"smagorinsky", SubgridModel::kSmagorinsky,
     "Smagorinsky eddy viscosity (C h)^2 |S| from the local non-equilibrium stress, Hou et al. 1996"},
}};
static_assert(core::names_are_unique(kSubgridModels));

/// sqrt of every lane, correctly rounded. GCC's vector types have no sqrt of their own, and a loop of scalar
/// calls is not vectorised where sqrt may set errno; the scalar one is the instruction too, without the
/// errno branch, so that the compiler contracts the code around it alike for one cell and for eight (each
/// lane rounds as the scalar code: tests/unit/test_collision.cpp).
template <class T>
[[gnu::always_inline]] inline T sqrt_lanes(const T& x) {
  if constexpr (std::is_same_v<T, double>) {
#if defined(__SSE2__)
    const __m128d v = _mm_set_sd(x);
    return _mm_cvtsd_f64(_mm_sqrt_sd(v, v));
#else
    return __builtin_sqrt(x);
#endif
  } else {
    T r;
    constexpr int kN = static_cast<int>(sizeof(T) / sizeof(double));
#if defined(__AVX512F__)
    if constexpr (kN == 8) {
      // The masked form with every lane set: the same instruction, without the unmasked intrinsic's
      // undefined pass-through operand (which GCC 12 warns about as maybe-uninitialized).
      const __m512d v = (__m512d)x;
      return (T)_mm512_mask_sqrt_pd(v, 0xFF, v);
    }
#endif
#if defined(__AVX__)
    if constexpr (kN == 8) {
      // Two halves in registers (shuffles, not a round trip through memory).
      using Half = double __attribute__((vector_size(32)));
      const Half lo = __builtin_shufflevector(x, x, 0, 1, 2, 3),
                 hi = __builtin_shufflevector(x, x, 4, 5, 6, 7);
      const Half slo = (Half)_mm256_sqrt_pd((__m256d)lo), shi = (Half)_mm256_sqrt_pd((__m256d)hi);
      return __builtin_shufflevector(slo, shi, 0, 1, 2, 3, 4, 5, 6, 7);
    }
#endif
    for (int l = 0; l < kN; ++l) r[l] = __builtin_sqrt(x[l]);
    return r;
  }
}

/// Recursive-regularized BGK (Malaspinas 2015, arXiv 1505.06900, eqs. 30-33; Coreixas et al. 2017, PRE 96,
/// 033306, section III), written on the nine Hermite coefficients that D2Q9 carries (docs/model.md §3.5).
/// The equilibrium has all of them: a0 = rho, a1 = rho u, a2 = rho u u, a3_xxy = rho ux^2 uy, a3_xyy =
/// rho ux uy^2, a4_xxyy = rho ux^2 uy^2. Only the second-order non-equilibrium A = sum H2 (f - f^eq) is
/// taken from the populations; the third and fourth are rebuilt from it by the Chapman-Enskog recursion
///   A3_xxy = uy A_xx + 2 ux A_xy,  A3_xyy = ux A_yy + 2 uy A_xy,
///   A4_xxyy = uy^2 A_xx + ux^2 A_yy + 4 ux uy A_xy,
/// and all of them relax with one rate omega, so that the populations keep no free (ghost) moments: the
/// reason it stays stable where BGK and TRT blow up as tau -> 1/2 (Wissocq, Coreixas & Boussuge 2020).
/// With `omega_bulk` > 0 the trace A_xx + A_yy relaxes with that rate instead (bulk viscosity
/// cs^2 (1/omega_bulk - 1/2)); omega_bulk = 1 damps the acoustic modes that an under-resolved shear
/// excites (Coreixas et al. 2020, Phil. Trans. R. Soc. A 378, 20190397).
/// Guo forcing enters as its Hermite moments, (1 - omega/2) F at first order (the momentum after the
/// collision is rho u + F/2) and (1 - omega/2)(u F + F u) at second.
///
/// With `les_factor` > 0 the rate is local, Smagorinsky's (Hou et al. 1996; Malaspinas & Sagaut 2012,
/// eq. 22): tau_eff = (tau + sqrt(tau^2 + les_factor |A| / rho)) / 2 with |A| = sqrt(A:A) and
/// les_factor = 18 sqrt(2) C^2, which is nu_t = (C h)^2 |S| with |S| = sqrt(2 S:S) solved together with
/// S = -A / (2 rho cs^2 tau_eff).
struct Rr {
  double omega;
  double les_factor = 0.0;
  double omega_bulk = 0.0;  // 0: the shear rate (local with LES)

  static Rr from_tau(double tau, double smagorinsky_constant, double omega_bulk = 0.0) {
    return Rr{1.0 / tau, 18.0 * 1.4142135623730951 * smagorinsky_constant * smagorinsky_constant, omega_bulk};
  }
  double tau() const { return 1.0 / omega; }

  /// The local relaxation rate: omega, or Smagorinsky's from the non-equilibrium stress (axx, ayy, axy).
  template <class T>
  [[gnu::always_inline]] inline T local_omega(const T& inv_rho, const T& axx, const T& ayy,
                                              const T& axy) const {
    if (les_factor == 0.0) return T{} + omega;
    const double tau0 = 1.0 / omega;
    const T norm = sqrt_lanes(axx * axx + ayy * ayy + 2.0 * (axy * axy));
    const T root = sqrt_lanes(tau0 * tau0 + les_factor * norm * inv_rho);
    return 2.0 / (tau0 + root);
  }

  /// The eddy viscosity (lattice) of a cell from its post-collision non-equilibrium stress (qxx, qyy, qxy)
  /// = the second-order Hermite coefficients after the collision less rho u u: the collision made them
  /// (1 - omega_eff) times the pre-collision ones (the trace (1 - omega_bulk) times), so the pre-collision
  /// stress and tau_eff are found together by fixed-point iteration (converged to round-off in a few
  /// steps while tau_eff - tau << 1/2). A diagnostic for the output (Fluid::eddy_viscosity), unforced.
  double eddy_viscosity(double rho, double qxx, double qyy, double qxy) const {
    if (les_factor == 0.0) return 0.0;
    const double tau0 = 1.0 / omega;
    double w = omega;
    double tau_eff = tau0;
    for (int it = 0; it < 8; ++it) {
      const double keep = 1.0 - w, keep_bulk = omega_bulk > 0.0 ? 1.0 - omega_bulk : keep;
      const double trace = (qxx + qyy) / keep_bulk, deviator = (qxx - qyy) / keep, axy = qxy / keep;
      const double norm = std::sqrt(0.5 * (trace * trace + deviator * deviator) + 2.0 * axy * axy);
      tau_eff = 0.5 * (tau0 + std::sqrt(tau0 * tau0 + les_factor * norm * (1.0 / rho)));
      w = 1.0 / tau_eff;
    }
    return (tau_eff - tau0) / 3.0;
  }

  /// A cell's nine raw moments of the shifted populations: sum f~ (= rho - 1), sum e f~ (px, py) and sum
  /// e_x^a e_y^b f~ for (a, b) = (2, 0), (0, 2), (1, 1), (2, 1), (1, 2), (2, 2). D2Q9 carries exactly these.
  template <class T>
  struct RawMoments {
    T drho, px, py, rxx, ryy, pxy, rxxy, rxyy, rxxyy;
  };

  /// The post-collision raw moments of the (shifted) populations `f`, given rho - 1, rho, 1/rho, the
  /// momentum j and the equilibrium velocity u (= (j + F/2) / rho) made from them by the caller.
  template <bool kForced, class T>
  [[gnu::always_inline]] inline RawMoments<T> post_collision(const T* f, const T& drho, const T& rho,
                                                             const T& inv_rho, const T& jx, const T& jy,
                                                             const T& ux, const T& uy, double fx,
                                                             double fy) const {
    // Second raw moments of the shifted populations (the weights' own are 1/3, 1/3, 0), and the
    // non-equilibrium Hermite coefficients: sum (e_x^2 - 1/3) f - rho ux^2 = m_xx - drho / 3 - rho ux^2.
    const T diag = f[5] + f[6] + f[7] + f[8];
    const T mxx = f[1] + f[3] + diag, myy = f[2] + f[4] + diag;
    const T mxy = f[5] - f[6] + f[7] - f[8];
    const T rux = rho * ux, ruy = rho * uy;
    const T exx = rux * ux, eyy = ruy * uy, exy = rux * uy;  // rho u u
    const T axx = (mxx - drho * (1.0 / 3.0)) - exx;
    const T ayy = (myy - drho * (1.0 / 3.0)) - eyy;
    const T axy = mxy - exy;
    const T w = local_omega(inv_rho, axx, ayy, axy);
    const T wb = omega_bulk > 0.0 ? T{} + omega_bulk : w;
    const T keep = 1.0 - w;  // (1 - omega): the share of the non-equilibrium that survives
    const T keep_bulk = 1.0 - wb;
    // Post-collision Hermite coefficients: the trace of A with the bulk rate, the rest with omega.
    const T trace = keep_bulk * (axx + ayy), deviator = keep * (axx - ayy);
    T pxx = exx + 0.5 * (trace + deviator), pyy = eyy + 0.5 * (trace - deviator), pxy = exy + keep * axy;
    // Momentum after the collision: rho u (momentum_of) + F/2 when forced.
    T px = momentum_of<kForced>(jx, fx, rho, ux), py = momentum_of<kForced>(jy, fy, rho, uy);
    if constexpr (kForced) {
      const T g = 1.0 - 0.5 * w, gb = 1.0 - 0.5 * wb;
      const T gxx = 2.0 * ux * fx, gyy = 2.0 * uy * fy;
      pxx += 0.5 * (gb * (gxx + gyy) + g * (gxx - gyy));
      pyy += 0.5 * (gb * (gxx + gyy) - g * (gxx - gyy));
      pxy += g * (ux * fy + uy * fx);
      px += 0.5 * fx;
      py += 0.5 * fy;
    }
    const T pxxy = exx * uy + keep * (uy * axx + 2.0 * (ux * axy));
    const T pxyy = eyy * ux + keep * (ux * ayy + 2.0 * (uy * axy));
    const T pxxyy = exx * (uy * uy) + keep * ((uy * uy) * axx + (ux * ux) * ayy + 4.0 * ((ux * uy) * axy));
    // Back to raw moments of the shifted populations (M_xx = A_xx + rho/3, M_xxy = A_xxy + jy/3,
    // M_xxyy = A_xxyy + (A_xx + A_yy)/3 + rho/9, less the weights' 1/3, 0 and 1/9).
    const T rxx = pxx + drho * (1.0 / 3.0), ryy = pyy + drho * (1.0 / 3.0);
    const T rxxy = pxxy + py * (1.0 / 3.0), rxyy = pxyy + px * (1.0 / 3.0);
    const T rxxyy = pxxyy + (pxx + pyy) * (1.0 / 3.0) + drho * (1.0 / 9.0);
    return {drho, px, py, rxx, ryy, pxy, rxxy, rxyy, rxxyy};
  }

  /// The shifted populations whose raw moments are `m` (the inverse of the moment map on D2Q9).
  template <class T>
  [[gnu::always_inline]] static inline void populations(T* f, const RawMoments<T>& m) {
    f[0] = m.drho - m.rxx - m.ryy + m.rxxyy;
    const T sx = m.rxx - m.rxxyy, sy = m.ryy - m.rxxyy;  // f1 + f3, f2 + f4
    const T ax = m.px - m.rxyy, ay = m.py - m.rxxy;      // f1 - f3, f2 - f4
    f[1] = 0.5 * (sx + ax);
    f[3] = 0.5 * (sx - ax);
    f[2] = 0.5 * (sy + ay);
    f[4] = 0.5 * (sy - ay);
    const T d_plus = m.rxxyy + m.pxy, d_minus = m.rxxyy - m.pxy;  // f5 + f7 and f6 + f8 are their halves
    const T c_plus = m.rxxy + m.rxyy, c_minus = m.rxxy - m.rxyy;
    f[5] = 0.25 * (d_plus + c_plus);
    f[7] = 0.25 * (d_plus - c_plus);
    f[6] = 0.25 * (d_minus + c_minus);
    f[8] = 0.25 * (d_minus - c_minus);
  }

  template <bool kForced, class T>
  [[gnu::always_inline]] inline void collide(T* f, double fx, double fy) const {
    const T drho = f[0] + f[1] + f[2] + f[3] + f[4] + f[5] + f[6] + f[7] + f[8];
    const T rho = 1.0 + drho;
    const T inv_rho = 1.0 / rho;
    const T jx = f[1] - f[3] + f[5] - f[6] - f[7] + f[8];
    const T jy = f[2] - f[4] + f[5] + f[6] - f[7] - f[8];
    T ux = jx * inv_rho, uy = jy * inv_rho;
    if constexpr (kForced) {
      ux += 0.5 * fx * inv_rho;
      uy += 0.5 * fy * inv_rho;
    }
    populations(f, post_collision<kForced>(f, drho, rho, inv_rho, jx, jy, ux, uy, fx, fy));
  }
};

}  // namespace bplbm::lbm

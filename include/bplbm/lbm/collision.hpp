// Collision operators for D2Q9 with Guo forcing (Guo, Zheng & Shi 2002). Kernel header: no MPI, no
// allocation. Each operator maps the pre-collision populations of one cell to post-collision ones in place.
// Populations are stored shifted by their weights, f~_k = f_k - w_k (so rho = 1 + sum f~): the sums then add
// small numbers, which keeps mass conserved to round-off over long runs. The body force (fx, fy) is in
// lattice units (force per cell volume), and the velocity used in the equilibrium is u = (sum f e + F/2) /
// rho. T is double or a GCC vector of doubles (one lane per cell, see stream_collide.hpp); the same
// operations run in the same order either way, so a cell's result does not depend on which path computed it.
#pragma once

#include "bplbm/core/name_table.hpp"
#include "bplbm/lbm/d2q9.hpp"

namespace bplbm::lbm {

/// The collision operators by name (key fluid.collision), in the order of CollisionModel's alternatives
/// (fluid.hpp): Bgk, Trt, Mrt.
enum class CollisionOperator { kBgk, kTrt, kMrt };
inline constexpr core::NameTable<CollisionOperator, 3> kCollisionOperators{{
    {"bgk", CollisionOperator::kBgk, "Bhatnagar-Gross-Krook"},
    {"trt", CollisionOperator::kTrt, "two relaxation times"},
    {"mrt", CollisionOperator::kMrt, "Lallemand & Luo 2000"},
}};
static_assert(core::names_are_unique(kCollisionOperators));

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
    T ux = (f[1] - f[3] + f[5] - f[6] - f[7] + f[8]) * inv_rho;
    T uy = (f[2] - f[4] + f[5] + f[6] - f[7] - f[8]) * inv_rho;
    if constexpr (kForced) {
      ux += 0.5 * fx * inv_rho;
      uy += 0.5 * fy * inv_rho;
    }
    const T usq = 1.5 * (ux * ux + uy * uy);
    const double sp = 1.0 - 0.5 * omega_plus, sm = 1.0 - 0.5 * omega_minus;
    const T uf = ux * fx + uy * fy;
    // Rest population: purely symmetric.
    f[0] += omega_plus * (kW0 * (drho - rho * usq) - f[0]);
    if constexpr (kForced) f[0] += sp * kW0 * (-3.0 * uf);
    // Pairs (k, opposite k), written out so that the compiler vectorises across cells.
    auto pair = [&](T& fk, T& fo, double w, T eu, double ef) {
      const T eq_plus = w * (drho + rho * (4.5 * eu * eu - usq));
      const T eq_minus = w * rho * 3.0 * eu;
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
    pair(f[1], f[3], kW1, ux, fx);
    pair(f[2], f[4], kW1, uy, fy);
    pair(f[5], f[7], kW2, ux + uy, fx + fy);
    pair(f[6], f[8], kW2, uy - ux, fy - fx);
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

}  // namespace bplbm::lbm

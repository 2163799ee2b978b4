// Partially saturated cells (Noble & Torczynski 1998; Wang et al. 2019, eqs. 12-13; docs/model.md §5): a
// cell covered by solids relaxes as
//   f* = f + (1 - sum_s B_s) Omega^fluid + sum_s B_s Omega^S_s,
//   Omega^S_s,i = f_-i - f_i + f_i^eq(rho, U_s) - f_-i^eq(rho, u),
// and solid s receives the momentum F_s = -B_s sum_i Omega^S_s,i e_i (lattice units). The lattice knows only
// weights and solid velocities per cell; which particle a slot belongs to is the coupling's business.
// Kernel header: no MPI, no allocation.
#pragma once

#include <cstddef>
#include <cstdint>

#include "bplbm/lbm/d2q9.hpp"

namespace bplbm::lbm {

/// One solid's share of a cell.
struct SolidSlot {
  double weight = 0.0;        // B in [0, 1]
  double ux = 0.0, uy = 0.0;  // solid velocity at the cell centre (lattice units)
  std::int32_t solid = -1;    // the coupling's id of the solid
  double fx = 0.0, fy = 0.0;  // out: momentum given to the solid in the last step (lattice units)
};

/// A cell covered by up to kSlots solids; the weights add up to at most 1.
struct SolidCell {
  static constexpr int kSlots = 2;
  std::ptrdiff_t cell = 0;  // plane offset
  int slots = 0;
  /// Deep inside one solid (this cell and its 8 neighbours wholly covered by slot 0's solid, weight 1):
  /// relaxed straight to the equilibrium of its density and the solid's velocity, the solid taking the
  /// momentum difference (interior_collide(); coupling.interior = "equilibrium"; docs/model.md §5.7).
  bool interior = false;
  SolidSlot slot[kSlots];
};

/// The interior rule: f becomes f^eq(rho, U_solid) (stored shifted), rho its own density; the solid
/// receives the momentum the fluid loses, j - rho U_solid (j the streamed-in momentum, sum_k f_k e_k). To
/// first order in the non-equilibrium part this is the momentum of the partially saturated rule at B = 1,
/// 2 j - rho U_solid - rho u (the pressure force on the grain's interior fluid comes through it).
inline void interior_collide(double* f, SolidCell& cell) {
  using namespace d2q9;
  double drho = 0.0, jx = 0.0, jy = 0.0;
  for (int k = 0; k < kQ; ++k) {
    drho += f[k];
    jx += kEx[k] * f[k];
    jy += kEy[k] * f[k];
  }
  const double rho = 1.0 + drho;
  for (int k = 0; k < kQ; ++k) f[k] = equilibrium_shifted(k, rho, cell.slot[0].ux, cell.slot[0].uy);
  cell.slot[0].fx = jx - rho * cell.slot[0].ux;
  cell.slot[0].fy = jy - rho * cell.slot[0].uy;
}

/// Applies the partially saturated cells rule to one cell: `f` holds the pre-collision populations,
/// `fluid` the same after the fluid collision (with forcing); on return `f` holds the post-collision state
/// and each slot its momentum transfer. `ux`, `uy` is the fluid velocity used in the fluid equilibrium.
inline void partially_saturated_collide(double* f, const double* fluid, double rho, double ux, double uy,
                                        SolidCell& cell) {
  using namespace d2q9;
  double total = 0.0;
  for (int s = 0; s < cell.slots; ++s) total += cell.slot[s].weight;
  double omega_s[SolidCell::kSlots][kQ];
  for (int s = 0; s < cell.slots; ++s) {
    const SolidSlot& slot = cell.slot[s];
    for (int k = 0; k < kQ; ++k) {
      const int o = kOpposite[k];
      omega_s[s][k] =
          f[o] - f[k] + equilibrium_shifted(k, rho, slot.ux, slot.uy) - equilibrium_shifted(o, rho, ux, uy);
    }
  }
  for (int k = 0; k < kQ; ++k) {
    double out = f[k] + (1.0 - total) * (fluid[k] - f[k]);
    for (int s = 0; s < cell.slots; ++s) out += cell.slot[s].weight * omega_s[s][k];
    f[k] = out;
  }
  for (int s = 0; s < cell.slots; ++s) {
    double mx = 0.0, my = 0.0;
    for (int k = 0; k < kQ; ++k) {
      mx += kEx[k] * omega_s[s][k];
      my += kEy[k] * omega_s[s][k];
    }
    cell.slot[s].fx = -cell.slot[s].weight * mx;
    cell.slot[s].fy = -cell.slot[s].weight * my;
  }
}

}  // namespace bplbm::lbm

// Analyses of the flow tests (docs/model.md §11.1): the lattice against the exact solution at the end
// of the run. Each returns a run::Analysis over `fluid`, which must outlive it; at_end is collective.
#pragma once

#include <cstdint>
#include <vector>

#include "bplbm/core/units.hpp"
#include "bplbm/lbm/fluid.hpp"
#include "bplbm/run/stage.hpp"

namespace bplbm::analysis {

/// Body-force channel between half-way walls: u(y) = a / (2 nu) y (H - y) (lattice units). Summary:
/// error_linf_rel (max |u - exact| / max exact), u_max_exact_m_s.
struct PoiseuilleParams {
  double force_x = 0.0;     // body force density (lattice)
  double viscosity = 0.0;   // lattice viscosity (tau - 1/2) / 3
  std::int64_t height = 0;  // cells between the walls
};
run::Analysis poiseuille(const lbm::Fluid& fluid, const core::Units& units, PoiseuilleParams p);

/// Pressure-driven channel: the profile of column `column` against plane Poiseuille flow with the mean
/// pressure gradient. Summary: error_linf_rel, u_max_exact_m_s.
struct ChannelParams {
  double gradient_pa_per_m = 0.0;  // (p_left - p_right) / distance between the pressure nodes
  double density = 0.0;            // [kg/m^3]
  double viscosity = 0.0;          // [m^2/s]
  double height_m = 0.0;
  std::int64_t column = 0;
};
run::Analysis channel(const lbm::Fluid& fluid, const core::Units& units, ChannelParams p);

/// Taylor–Green vortex (Taylor & Green 1937): u decays as exp(-2 nu k^2 t). Summary: error_l2_rel,
/// amplitude_ratio (the field's vortex amplitude, least squares, over u0), effective_viscosity_m2_s (the nu
/// that decay gives) and viscosity_ratio = nu_eff / nu.
struct TaylorGreenParams {
  double velocity = 0.0;    // u0 [m/s]
  double viscosity = 0.0;   // [m^2/s]
  double wavenumber = 0.0;  // k = 2 pi / L [1/m]
};
run::Analysis taylor_green(const lbm::Fluid& fluid, const core::Units& units, TaylorGreenParams p);

/// Kinetic energy and enstrophy of a doubly periodic flow (the double shear layer of Minion & Brown 1997,
/// the Taylor-Green vortex): per unit mass and averaged over the domain, E = <|u|^2 / 2> [m^2/s^2] and
/// Z = <w^2 / 2> [1/s^2] with the vorticity w = dv/dx - du/dy by central differences (second order).
/// Series: kinetic_energy_m2_s2, enstrophy_1_s2, kinetic_energy_ratio (E / E(0)). Summary: those at the
/// end, kinetic_energy_initial_m2_s2 and kinetic_energy_max_ratio (the largest E / E(0) at any check:
/// above 1, the operator added energy). The decomposition must be periodic both ways. Collective.
run::Analysis energy(const lbm::Fluid& fluid, const core::Units& units);

/// The vorticity dv/dx - du/dy (lattice units, per time step) of every owned cell, row by row, by central
/// differences over neighbouring cells (from neighbouring ranks at the box edges). Periodic both ways.
/// Collective.
std::vector<double> vorticity(const lbm::Fluid& fluid);

}  // namespace bplbm::analysis

// Analyses of the DEM-only checks (docs/model.md §6.3, §6.5, §11.4): a binary collision against the linear
// oscillator, and a bond pulled to breakage against the bond law. Each returns a run::Analysis over `system`,
// which must outlive it; its tracking stage ("analysis") runs after every DEM step.
#pragma once

#include "bplbm/dem/dem_system.hpp"
#include "bplbm/run/stage.hpp"

namespace bplbm::analysis {

/// Discs 0 and 1 (exactly two) meet once head-on: restitution e = exp(-pi xi / sqrt(1 - xi^2)) and contact
/// time pi / (omega_n sqrt(1 - xi^2)) of the linear oscillator, against the measured ones. `dt` [s]: the
/// DEM step (contact start and end are interpolated within it).
run::Analysis dem_collision(const dem::DemSystem& system, double dt);

/// The bond between discs 0 and 1 (exactly two, one bond), pulled apart: peak force, break separation and
/// mode against the bond law's delta_1, delta_2 and strength (Wang et al. 2019, eq. 6).
run::Analysis bond_tension(const dem::DemSystem& system);

}  // namespace bplbm::analysis

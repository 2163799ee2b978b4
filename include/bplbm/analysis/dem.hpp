// Analyses of the DEM-only checks (docs/model.md §6.3, §6.5, §11.4): a binary collision against the linear
// oscillator, and a bond pulled to breakage against the bond law. Each returns a run::Analysis over `system`,
// which must outlive it; its tracking stage ("analysis") runs after every DEM step. Where the DEM is spread
// over the ranks of `comm` (dem/particle_exchange.hpp), each reading gathers the two discs from their owners
// (one reduction of a few values, collective).
#pragma once

#include <mpi.h>

#include "bplbm/dem/dem_system.hpp"
#include "bplbm/run/stage.hpp"

namespace bplbm::analysis {

/// Discs 0 and 1 (exactly two) meet once head-on: restitution e = exp(-pi xi / sqrt(1 - xi^2)) and contact
/// time pi / (omega_n sqrt(1 - xi^2)) of the linear oscillator, against the measured ones. `dt` [s]: the
/// DEM step (contact start and end are interpolated within it).
run::Analysis dem_collision(const dem::DemSystem& system, double dt, MPI_Comm comm);

/// The bond between discs 0 and 1 (exactly two, one bond), pulled apart: peak force, break separation and
/// mode against the bond law's delta_1, delta_2 and strength (Wang et al. 2019, eq. 6).
run::Analysis bond_tension(const dem::DemSystem& system, MPI_Comm comm);

}  // namespace bplbm::analysis

// Moving particles in a fluid scene (scene.type = "coupled", SPEC §4, §5.1, §6.3): the DEM of [particles],
// [contact], [bond] and [dem], replicated on every rank, coupled both ways to the lattice by the stages of
// coupling::ParticleCoupling, and the settling analysis (analysis.type = "settling").
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "bplbm/core/config.hpp"
#include "bplbm/core/units.hpp"
#include "bplbm/coupling/particle_coupling.hpp"
#include "bplbm/lbm/boundary.hpp"
#include "bplbm/lbm/fluid.hpp"
#include "bplbm/run/simulation.hpp"
#include "bplbm/scenes/dem_scene.hpp"

namespace bplbm::scenes {

/// coupling.outlet: particles whose hydraulic disc comes within `margin` of the segment a-b (the open
/// segment of the outlet side) leave the simulation.
struct Outlet {
  bool active = false;
  dem::Vec2 a{}, b{};
  double margin = 0.0;  // [m]
};

/// The particles removed by the outlet after the last lattice step (ids and masses), and in all.
struct OutletLog {
  std::vector<std::int64_t> last_ids;
  std::vector<double> last_masses;
  std::int64_t removed = 0;
};

/// What a coupled scene reads from the input before the fluid exists.
struct CoupledSetup {
  DemSystemBuild dem;
  coupling::ParticleCouplingParams params;
  Outlet outlet;
  std::vector<std::string> derived, warnings;
};

/// Reads the particle keys and coupling.* of a coupled scene without periodic sides (the DEM walls
/// lie on them). `dt` [s] is the lattice step: the DEM takes ceil(dt / dt_dem) sub-steps of it. Not
/// collective; throws core::InputError with file, line and key.
CoupledSetup read_coupled(const core::Config& cfg, const core::Units& units, double tau, double length_x,
                          double length_y, const lbm::SideSpecs& sides);

struct CoupledParticles {
  std::shared_ptr<dem::DemSystem> system;
  std::shared_ptr<coupling::ParticleCoupling> coupling;
  // "coupling_cover" before and "coupling_dem" after each step; "particle_output" (particles-STEP.h5,
  // particles.xmf, bond_breaks.csv) with every field output
  std::vector<run::StepStage> stages;
  run::StatePart state;               // the DEM in the checkpoints (group "dem")
  run::StatePart coverage_state;      // where each grain's solid fractions were computed (group "coverage")
  std::shared_ptr<OutletLog> outlet;  // "particle_outlet" after each step (coupling.outlet), else null
};

/// Covers the fluid with the particles and returns the coupling stages. Collective; throws
/// core::InputError naming particles.x when a disc covers a pressure or velocity boundary node.
CoupledParticles install_particles(const core::Config& cfg, CoupledSetup setup, lbm::Fluid& fluid,
                                   const core::Units& units);

/// The settling analysis (SPEC §6.3) of particle 0: series columns x_m, y_m, vx_m_s, vy_m_s, omega_rad_s,
/// re (= rho_s |v| D / mu, the reference's form), fx_n, fy_n at every check; summary re_max (over every
/// step), re_max_fluid_density (|v| D / nu at the peak), terminal_velocity_m_s (|v| at re_max),
/// time_re_max_s, re_final, force_balance_final (|fluid force| / buoyant weight), diameter_m and the final
/// position. Adds its tracking stage to `stages` and its running peak to `state` (group "settling"), so that
/// a restart keeps it.
run::Analysis settling_analysis(const core::Config& cfg, const CoupledParticles& particles,
                                std::vector<run::StepStage>& stages, std::vector<run::StatePart>& state);

}  // namespace bplbm::scenes

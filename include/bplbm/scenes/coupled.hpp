// Moving particles in a fluid scene (scene.type = "coupled", docs/model.md §5, §6): the DEM of [particles],
// [contact], [bond] and [dem], replicated on every rank or spread over them (dem.parallel), coupled both ways
// to the lattice by the stages of coupling::ParticleCoupling, and the settling analysis (analysis.type =
// "settling").
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bplbm/analysis/wellbore.hpp"
#include "bplbm/core/config.hpp"
#include "bplbm/core/units.hpp"
#include "bplbm/coupling/particle_coupling.hpp"
#include "bplbm/lbm/boundary.hpp"
#include "bplbm/lbm/fluid.hpp"
#include "bplbm/run/stage.hpp"
#include "bplbm/scenes/dem_scene.hpp"

namespace bplbm::scenes {

/// coupling.outlet: particles whose hydraulic disc comes within `margin` of the segment a-b (the open
/// segment of the outlet side) leave the simulation.
struct Outlet {
  bool active = false;
  dem::Vec2 a{}, b{};
  double margin = 0.0;  // [m]
};

using analysis::OutletLog;

/// What a coupled scene reads from the input before the fluid exists.
struct CoupledSetup {
  DemSystemBuild dem;
  coupling::ParticleCouplingParams params;
  Outlet outlet;
  bool decomposed = false;  // dem.parallel = "decomposed"
  std::vector<std::string> derived, warnings;
};

/// Reads the particle keys and coupling.* of a coupled scene without periodic sides (the DEM walls
/// lie on them). `dt` [s] is the lattice step: the DEM takes ceil(dt / dt_dem) sub-steps of it. Collective
/// only for a sample preparation's stop poll (build_dem_system); throws core::InputError with file, line and
/// key.
CoupledSetup read_coupled(const core::Config& cfg, const core::Units& units, double tau, double length_x,
                          double length_y, const lbm::SideSpecs& sides, MPI_Comm comm);

struct CoupledParticles {
  std::shared_ptr<dem::DemSystem> system;
  std::shared_ptr<coupling::ParticleCoupling> coupling;
  std::shared_ptr<dem::ParticleExchange> exchange;  // dem.parallel = "decomposed"; else null
  std::size_t initial_particles = 0;                // built from input, on all ranks together
  // Decomposed: spreads the particles over the ranks (collective; after the analysis has seen them all).
  std::function<void()> spread;
  run::StageFn outlet;                    // coupling.outlet: grains at the outlet removed; else empty
  std::shared_ptr<OutletLog> outlet_log;  // what the outlet removed (null without one)
  // "particle_output" (particles-STEP.h5, particles.xmf, bond_breaks.csv) with every field output;
  // "coupling_restart" and "particle_output_restart" after a restart
  std::vector<run::Stage> at_output, after_restart;
  // the DEM (group "dem") and where each grain's solid fractions were computed (group "coverage")
  std::vector<run::StatePart> state;
};

/// Covers the fluid with the particles and returns what the time step needs of them; every rank still
/// holds every particle until `spread` is called. Collective; throws
/// core::InputError naming particles.x when a disc covers a pressure or velocity boundary node.
CoupledParticles install_particles(const core::Config& cfg, CoupledSetup setup, lbm::Fluid& fluid,
                                   const core::Units& units);

/// The settling analysis (analysis::settling) of particle 0; throws core::InputError without a particle.
run::Analysis settling_analysis(const core::Config& cfg, const CoupledParticles& particles);

}  // namespace bplbm::scenes

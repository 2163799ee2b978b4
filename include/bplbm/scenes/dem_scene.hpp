// Builds a DEM-only scene (scene.type = "dem") from a validated configuration: particles (from a list or
// the hex-lattice generator), walls, contact and bond laws, time step, run settings and the scene's
// analysis. The DEM is replicated on every rank, or spread over them by owner of the centre with ghosts
// (dem.parallel = "decomposed"; dem/particle_exchange.hpp, run/monitor.hpp).
#pragma once

#include <mpi.h>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bplbm/core/config.hpp"
#include "bplbm/dem/dem_system.hpp"
#include "bplbm/scenes/scene.hpp"

namespace bplbm::scenes {

/// The particle system of a scene: laws, discs, walls and the DEM time step (docs/model.md §6), as DEM-only
/// and coupled scenes read them from [particles], [contact], [bond] and [dem].
struct DemSystemBuild {
  std::unique_ptr<dem::DemSystem> system;
  /// Applied before every DEM step (moving walls: the shrinking cavity); empty if nothing moves.
  std::function<void(dem::DemSystem&)> control;
  double dt = 0.0;           // DEM time step [s] (dem.dt, or dem.time_step_safety x the critical step)
  double dt_critical = 0.0;  // 2 sqrt(m_min / k_max) [s]
  std::vector<std::string> derived;
  std::vector<std::string> warnings;
  /// preparation.type = consolidate: the prepared sample (the system's state at t = 0) and where to write
  /// it (write_prepared_sample).
  std::optional<dem::DemState> sample;
  std::string sample_file;
};

/// Collective: rank 0 writes `build.sample` (if any) to build.sample_file (group dem, read back by
/// particles.generator = "checkpoint"); every rank throws core::IoError if that fails.
void write_prepared_sample(const DemSystemBuild& build, MPI_Comm comm);

/// Every rank builds the same system; collective only in that a sample preparation polls for a stop signal
/// over `comm` (core::InterruptedError on every rank). `walls`: the walls to use (coupled scenes take them
/// from the lattice's sides), or null to read walls.box. `fluid_density` [kg/m^3]: 0 without a fluid, else
/// gravity becomes (1 - rho_f / rho_s) g (buoyancy; the lattice carries no hydrostatic gradient).
/// Throws core::InputError with file, line and key.
DemSystemBuild build_dem_system(const core::Config& config, const std::vector<dem::Wall>* walls,
                                double fluid_density, MPI_Comm comm);

/// Collective (every rank builds the same scene, then spreads it where decomposed). Reads every key a DEM
/// scene needs, throwing
/// core::InputError with file, line and key; rejects given keys without effect (fluid keys among them).
Scene build_dem_scene(const core::Config& config, MPI_Comm comm);

}  // namespace bplbm::scenes

// Builds a runnable scene from a validated configuration. Scenes are data (inputs/*.cfg): the readers here
// turn the input into parameter structs, and build_scene() makes the objects (decomposition, fluid or DEM
// system, monitor) and the run's plan from them; the order of the time step is run::time_step()'s.
#pragma once

#include <mpi.h>

#include <memory>
#include <string>
#include <vector>

#include "bplbm/core/config.hpp"
#include "bplbm/core/units.hpp"
#include "bplbm/dem/dem_system.hpp"
#include "bplbm/lbm/fluid.hpp"
#include "bplbm/parallel/decomposition.hpp"
#include "bplbm/run/monitor.hpp"
#include "bplbm/run/time_loop.hpp"

namespace bplbm::scenes {

/// A scene ready to run: the objects it owns, the monitor and plan of its time loop, and the start-up
/// print-out.
struct Scene {
  std::unique_ptr<parallel::Decomposition> decomposition;  // lattice scenes
  std::unique_ptr<lbm::Fluid> fluid;                       // lattice scenes
  std::shared_ptr<dem::DemSystem> particles;               // DEM-only scenes
  std::unique_ptr<run::Monitor> monitor;
  run::LoopSettings settings;
  run::Plan plan;
  std::string title;                  // the first line of the print-out, after the program and ranks
  std::vector<std::string> derived;   // "name = value unit" lines for the start-up print-out
  std::vector<std::string> warnings;  // values outside the safe range (docs/model.md, stability guard)
};

/// Collective. Reads every key the scene needs (throwing core::InputError with file, line and key for
/// inconsistent values), checks that no given key is left unused, and builds the scene in its initial
/// state: a lattice scene (scene.type = "fluid" or "coupled") or a DEM-only one (scene.type = "dem").
Scene build_scene(const core::Config& config, MPI_Comm comm);

/// Checks that a checkpoint (its stored configuration `saved_config`) continues the same physics as
/// `config`: every key of [scene], [domain], [fluid], [time], [boundary.*], [obstacles], [coupling],
/// [sponge], [particles], [contact], [bond], [dem] and [walls] must have the same value (run, output, initial
/// and analysis keys may differ). Throws core::InputError listing each difference. Not collective (every rank
/// sees the same texts).
void check_restart_compatible(const core::Config& config, const std::string& saved_config,
                              const std::string& checkpoint_path);

}  // namespace bplbm::scenes

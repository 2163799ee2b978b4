// The time step of every scene, written once: time_step() lists its stages in their order, and a scene
// only says which pieces it has. A fluid scene has the lattice stages, a coupled scene adds its particles
// around them, a DEM-only scene has the DEM step alone.
#pragma once

#include <functional>
#include <vector>

#include "bplbm/coupling/particle_coupling.hpp"
#include "bplbm/dem/dem_system.hpp"
#include "bplbm/lbm/fluid.hpp"
#include "bplbm/run/stage.hpp"

namespace bplbm::run {

/// The pieces a scene puts into its time step. Each piece that is set becomes a stage; time_step() alone
/// fixes their order.
struct StepPieces {
  lbm::Fluid* fluid = nullptr;                       // lattice scenes
  Stage obstacles;                                   // prescribed discs moved or grown, and re-covered
  coupling::ParticleCoupling* coupling = nullptr;    // coupled scenes: grains cover cells, forces move grains
  StageFn pressure_schedule;                         // scheduled pressure sides set to the step's stage
  StageFn boundary_ramp;                             // velocity sides ramped up from rest
  dem::DemSystem* dem = nullptr;                     // DEM-only scenes: the system a DEM step advances
  double dem_dt = 0.0;                               // [s]
  std::function<void(dem::DemSystem&)> dem_control;  // before every DEM step (moving walls); may be empty
  StageFn outlet;                                    // grains leaving through the outlet removed
  Stage track;                                       // the analysis' tracking stage
};

/// The ordered stages of one time step. Not collective (the stages it returns are, where they say so).
std::vector<Stage> time_step(const StepPieces& pieces);

}  // namespace bplbm::run

// Preparation of a bonded sample around a cavity (docs/model.md §6.10; Wang et al. 2019, §4): consolidation
// under a confining stress with the cavity held open by a circular constraint, bonding, a gradual shrink of
// the constraint to nothing, and a settling phase. Not collective; deterministic (the same input gives the
// same sample on every rank and machine).
//
// Consolidation is by radius expansion: the walls stay where they are (the sample keeps filling its box)
// and every radius grows or shrinks a little each step, in proportion to the gap between the measured
// mean stress (DemSystem::mean_stress) and the target, by at most kMaxGrowthPerStep. For an isotropic
// target this reaches the state servo-controlled walls would, without moving the fluid domain's sides.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>

#include "bplbm/dem/dem_system.hpp"

namespace bplbm::dem {

struct PreparationParams {
  double confining_stress = 0.0;         // target mean stress [Pa], > 0
  double area = 0.0;                     // area of the sample region [m^2] (box minus cavity), > 0
  std::int64_t consolidation_steps = 0;  // radius-expansion steps
  std::int64_t shrink_steps = 0;         // the constraint's radius goes linearly to 0 over these steps
  std::int64_t settle_steps = 0;         // then without the constraint
  double bond_tolerance = 0.0;           // bonds are created after consolidation (DemSystem::create_bonds)
  bool bond_rest_at_current = false;
  bool bond_after_settling = false;  // unload (shrink each disc by its residual overlap) and bond at the
                                     // end, instead of bonding after consolidation
  std::size_t cavity_wall = 0;       // index of the circle wall of the constraint
  double dt = 0.0;                   // DEM time step [s]
  /// Called with the preparation's step count every kPollInterval steps (and at 0): may throw to stop the
  /// preparation (a signal; run/ and scenes/ decide, the DEM knows no signals). Empty: never called.
  std::function<void(std::int64_t step)> poll;
  static constexpr double kMaxGrowthPerStep = 2e-6;  // largest relative radius change per step
  static constexpr std::int64_t kPollInterval = 1000;
};

struct PreparationReport {
  double stress_reached = 0.0;    // mean stress at the end of consolidation [Pa]
  double mean_overlap = 0.0;      // mean overlap / smaller radius then
  double max_overlap = 0.0;       // largest overlap / smaller radius then
  double radius_scale = 1.0;      // product of the radius changes
  std::size_t bonds = 0;          // bonds created
  std::size_t bonds_broken = 0;   // bonds that failed while the constraint shrank and the sample settled
  double final_stress = 0.0;      // mean stress at the end [Pa]
  double max_speed = 0.0;         // largest particle speed at the end [m/s] (how settled it is)
  double max_displacement = 0.0;  // largest displacement from the end of consolidation [m]
  double unload_shrink = 0.0;     // bond_after_settling: the largest radius reduction of the unloading [m]
};

/// Runs the preparation on `system`, whose walls include the constraint (a circle) at `cavity_wall`; the
/// system's own damping (its MotionParams) dissipates the energy. Throws std::invalid_argument for bad
/// parameters, std::runtime_error when a state becomes non-finite; passes on what params.poll throws.
PreparationReport prepare_sample(DemSystem& system, const PreparationParams& params);

}  // namespace bplbm::dem

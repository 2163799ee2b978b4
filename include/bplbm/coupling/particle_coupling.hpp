// Two-way coupling of moving particles with the fluid (docs/model.md §5.8): before each lattice step the
// discs' cells are re-covered with their current positions and rigid-body velocities (partially saturated
// cells); after it the momentum the cells gave the solids becomes each disc's external force and torque, and
// the DEM advances over the lattice step in `substeps` steps. The DEM is replicated (every rank holds every
// disc, see run/monitor.hpp); the forces are summed over the ranks, so every rank integrates the same forces
// and keeps the same particle state.
#pragma once

#include <vector>

#include "bplbm/core/units.hpp"
#include "bplbm/coupling/coverage.hpp"
#include "bplbm/coupling/field_coverage.hpp"
#include "bplbm/dem/dem_system.hpp"
#include "bplbm/lbm/fluid.hpp"

namespace bplbm::coupling {

struct ParticleCouplingParams {
  double hydraulic_radius_ratio = 1.0;  // the fluid sees a disc of radius ratio * r
  Weighting weighting = Weighting::kLinear;
  double tau = 1.0;                // relaxation time (for the Noble-Torczynski weight)
  int substeps = 1;                // DEM steps per lattice step, dt_dem = dt_lbm / substeps
  double max_overlap_ratio = 0.3;  // stability guard: largest overlap / smaller radius after a lattice step
  // [cells]: a disc's solid fractions are reused while it has moved less than this (FieldCoverage).
  double cover_tolerance = 0.0;
  bool interior_equilibrium = false;  // deep interior cells at equilibrium, taking j - rho U (FieldCoverage)
};

class ParticleCoupling {
 public:
  /// Every particle of `system` is coupled (moving). Covers the fluid's cells at once. Collective.
  ParticleCoupling(lbm::Fluid& fluid, dem::DemSystem& system, const core::Units& units,
                   const ParticleCouplingParams& params);
  ~ParticleCoupling();
  ParticleCoupling(const ParticleCoupling&) = delete;
  ParticleCoupling& operator=(const ParticleCoupling&) = delete;

  /// Covers the fluid's owned cells with the discs as they are now (positions, velocities). Throws
  /// std::invalid_argument when a disc covers a pressure or velocity boundary node. Not collective.
  void cover();
  /// cover() for the time loop: collective where the lattice has pressure or velocity nodes, throwing
  /// core::Error (exit 1) on every rank, naming `step`, when a disc covers one of them.
  void cover_checked(std::int64_t step);
  /// After lattice step `step`: the fluid's force and torque on each disc into fx_ext, fy_ext, torque_ext
  /// [N, N m], then substeps DEM steps. Collective. Throws core::Error with exit code 3 (on every rank: the
  /// forces are reduced and the DEM is replicated) when a fluid force is not finite, or when afterwards a
  /// particle's state is not finite or an overlap exceeds max_overlap_ratio, naming the step and particle.
  void exchange_and_advance(std::int64_t step);

  /// After particles were added or removed between steps: the coverage and the force arrays follow the
  /// system's particles (the next cover() sees them). Not collective.
  void particles_changed();

  /// Where the coverage last computed each disc's fractions (FieldCoverage::cached_positions()), for a
  /// checkpoint; restore_coverage() hands them back at a restart, and the next particles_changed() (the
  /// restart's) computes the fractions there, so that the run goes on as if it had not stopped.
  std::vector<double> coverage_positions() const { return coverage_.cached_positions(); }
  void restore_coverage(std::vector<double> xyr) { restored_ = std::move(xyr); }

  /// The discs as the fluid saw them in the last cover() (lattice units).
  const std::vector<SolidDisc>& discs() const { return discs_; }
  /// Fluid force [N] and torque [N m] on each disc from the last exchange_and_advance().
  const std::vector<SolidForce>& fluid_forces() const { return forces_si_; }
  const FieldCoverage& coverage() const { return coverage_; }
  double dem_time_step() const { return dt_dem_; }

 private:
  void update_discs();

  lbm::Fluid& fluid_;
  dem::DemSystem& system_;
  core::Units units_;
  ParticleCouplingParams params_;
  double dt_dem_;
  bool open_sides_ = false;  // the lattice has Zou-He nodes somewhere (same on every rank)
  lbm::SolidField field_;    // the discs' cells as the lattice reads them (the fluid points at it)
  FieldCoverage coverage_;
  std::vector<lbm::SolidCell> shared_;  // scratch: cells of several discs
  std::vector<double> restored_;  // cached positions from a checkpoint, for the next particles_changed()
  std::vector<SolidDisc> discs_;
  std::vector<SolidForce> forces_si_;
};

}  // namespace bplbm::coupling

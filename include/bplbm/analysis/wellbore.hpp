// The wellbore sand-production analysis (docs/model.md §7; Wang et al. 2019, §4): erosion accounting, bond
// failures and the fluid speed at two probes, at every check and in the summary.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "bplbm/core/units.hpp"
#include "bplbm/dem/dem_system.hpp"
#include "bplbm/lbm/fluid.hpp"
#include "bplbm/run/stage.hpp"

namespace bplbm::analysis {

/// The particles this rank removed at the outlet after the last lattice step (ids, masses and flags), and in
/// all. Where the DEM is decomposed each rank counts the particles it owned; total_removed() adds them up.
struct OutletLog {
  std::vector<std::int64_t> last_ids;
  std::vector<double> last_masses;
  std::vector<std::uint32_t> last_flags;
  std::int64_t removed = 0;
  /// Collective where `decomposed`.
  std::int64_t total_removed(MPI_Comm comm, bool decomposed) const;
};

struct WellboreParams {
  double cx = 0.0, cy = 0.0, radius = 0.0;        // the initial cavity [m]
  double ax = 0.0, ay = 0.0, bx = 0.0, by = 0.0;  // probes A and B [m]
};

/// A particle is eroded once its centre has entered the initial cavity, or when the outlet removes it
/// (`outlet`, may be null); the formation is every particle outside the cavity at t = 0 (none:
/// std::invalid_argument), and erosion_ratio = eroded formation mass / initial formation mass (never
/// decreases). The eroded mass is summed in fixed point (2^-60 of the formation's mass per unit), so that
/// it is the same in any order and on any rank count. An eroded grain carries dem::kMarked. Series columns:
/// pressure_difference_pa (`pressure_difference(t)`, the left minus the right side's pressure held),
/// erosion_ratio, eroded_particles, removed_particles, broken_bonds, probe_a_speed_m_s, probe_b_speed_m_s
/// (|u| of the cell holding each probe). Summary: planned_steps, erosion_ratio, eroded_particles,
/// removed_particles, broken_bonds, intact_bonds, first_break_time_s (NaN: none), the same probes and the
/// formation's mass and count. Its tracking stage ("wellbore_erosion") runs after the coupling and outlet
/// stages on the particles this rank owns; its running state (group "wellbore") survives restarts.
/// `system` holds every particle when this is called (the formation is taken from it); it may be spread
/// over the ranks afterwards (`decomposed`): the checks then add up the ranks' counts (fixed-size
/// reductions). Collective at checks and checkpoints.
run::Analysis wellbore(const WellboreParams& params, std::shared_ptr<dem::DemSystem> system,
                       std::shared_ptr<OutletLog> outlet, const core::Units& units, const lbm::Fluid& fluid,
                       std::function<double(double)> pressure_difference, std::int64_t planned_steps,
                       bool decomposed);

}  // namespace bplbm::analysis

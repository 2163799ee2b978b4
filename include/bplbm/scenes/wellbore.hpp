// The wellbore sand-production analysis (analysis.type = "wellbore", SPEC §6.4, seed §4): erosion
// accounting, bond failures and the fluid speed at two probes, at every check and in the summary.
#pragma once

#include <functional>
#include <vector>

#include "bplbm/core/config.hpp"
#include "bplbm/core/units.hpp"
#include "bplbm/run/simulation.hpp"
#include "bplbm/scenes/coupled.hpp"

namespace bplbm::scenes {

/// The analysis keys (analysis.cavity, probe_a, probe_b), read before the fluid exists. Throws
/// core::InputError with file, line and key.
struct WellboreInput {
  double cx = 0.0, cy = 0.0, radius = 0.0;        // the initial cavity [m]
  double ax = 0.0, ay = 0.0, bx = 0.0, by = 0.0;  // probes A and B [m]
};
WellboreInput read_wellbore_input(const core::Config& cfg);

/// A particle is eroded once its centre has entered the initial cavity analysis.cavity = [x, y, R], or when
/// the outlet (coupling.outlet) removes it; the formation is every particle outside the cavity at t = 0,
/// and erosion_ratio = eroded formation mass / initial formation mass (never decreases). Series columns:
/// pressure_difference_pa (`pressure_difference(t)`, the left minus the right side's pressure held),
/// erosion_ratio, eroded_particles, removed_particles, broken_bonds, probe_a_speed_m_s, probe_b_speed_m_s
/// (|u| of the cell holding analysis.probe_a / probe_b). Summary: planned_steps, erosion_ratio,
/// eroded_particles, removed_particles, broken_bonds, first_break_time_s (NaN: none), the same probes and
/// the formation's mass and count. Adds its tracking stage (after the coupling and outlet stages) and its
/// running state (group "wellbore") for restarts. Collective at checks (the probes are reduced).
run::Analysis wellbore_analysis(const core::Config& cfg, const WellboreInput& in,
                                const CoupledParticles& particles, const core::Units& units,
                                std::function<double(double)> pressure_difference, std::int64_t planned_steps,
                                std::vector<run::StepStage>& stages, std::vector<run::StatePart>& state);

}  // namespace bplbm::scenes

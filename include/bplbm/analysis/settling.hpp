// The settling analysis (docs/model.md §11.3): a disc settling in a closed channel, its particle Reynolds
// number and the force balance on its terminal plateau.
#pragma once

#include <memory>

#include "bplbm/coupling/particle_coupling.hpp"
#include "bplbm/dem/dem_system.hpp"
#include "bplbm/run/stage.hpp"

namespace bplbm::analysis {

struct SettlingParams {
  double viscosity = 0.0;      // fluid kinematic viscosity nu [m^2/s]
  double density_ratio = 0.0;  // rho_s / rho_f
};

/// Particle 0 (there must be one): series columns x_m, y_m, vx_m_s, vy_m_s, omega_rad_s, re
/// (= rho_s |v| D / mu, the reference's form), fx_n, fy_n at every check; summary re_max (over every step),
/// re_max_fluid_density (|v| D / nu at the peak), terminal_velocity_m_s (|v| at re_max), time_re_max_s,
/// re_final, force_balance_final (|fluid force| / buoyant weight), diameter_m and the final position. Its
/// tracking stage ("settling_track") follows the peak; its state (group "settling") keeps it across a
/// restart.
run::Analysis settling(std::shared_ptr<const dem::DemSystem> system,
                       std::shared_ptr<const coupling::ParticleCoupling> coupling,
                       const SettlingParams& params);

}  // namespace bplbm::analysis

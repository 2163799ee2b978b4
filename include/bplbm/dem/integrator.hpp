// Time integration of the discs (docs/model.md §6.1-6.2): m a + c v = F + F_ext + m g_eff, I theta'' + c_rot
// omega = T + T_ext (Wang et al. 2019, eqs. 4-5), by velocity Verlet (Swope et al. 1982) split into kick /
// drift / kick. Velocity-dependent forces (dashpots, the global damping) use the half-step velocity, as usual
// in DEM. Kernel functions: no MPI, no I/O, no allocation.
#pragma once

#include "bplbm/dem/particles.hpp"
#include "bplbm/dem/vec2.hpp"

namespace bplbm::dem {

struct MotionParams {
  Vec2 gravity{};                   // g_eff [m/s^2]
  double damping = 0.0;             // global (background) damping c [N s/m], force -c v, >= 0
  double rotational_damping = 0.0;  // c_rot [N m s], torque -c_rot omega, >= 0

  /// Throws std::invalid_argument naming the offending parameter.
  void validate() const;
};

/// v += h a for every free particle (owned, not fixed), a = (F + F_ext - c v)/m + g and likewise for omega.
void kick(ParticleStore& p, const MotionParams& motion, double h);
/// x += dt v and theta += dt omega for every owned particle, fixed ones included (they move with their
/// prescribed velocities).
void drift(ParticleStore& p, double dt);

/// Critical time step 2 sqrt(m_min / k_max) [s] over the free particles (infinity if there are none). For a
/// pair of equal discs m* = m/2, so the pair's own limit is smaller by sqrt(2): use a safety factor.
double critical_time_step(const ParticleStore& p, double k_max);

}  // namespace bplbm::dem

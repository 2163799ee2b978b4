#include "bplbm/dem/preparation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "bplbm/dem/packing.hpp"

namespace bplbm::dem {

PreparationReport prepare_sample(DemSystem& sys, const PreparationParams& prm) {
  if (!(prm.confining_stress > 0.0) || !(prm.area > 0.0) || !(prm.dt > 0.0) || prm.consolidation_steps < 0 ||
      prm.shrink_steps < 0 || prm.settle_steps < 0)
    throw std::invalid_argument("prepare_sample: stress, area and dt must be positive, step counts >= 0");
  if (prm.cavity_wall >= sys.walls().size() || sys.walls()[prm.cavity_wall].kind != Wall::Kind::kCircle)
    throw std::invalid_argument("prepare_sample: the constraint must be a circle wall");
  PreparationReport rep;
  auto check_finite = [&] {
    if (sys.first_nonfinite_particle() >= 0)
      throw std::runtime_error("sample preparation: a particle state became non-finite (time step?)");
  };

  // Consolidation: the radii follow the stress error, by at most kMaxGrowthPerStep per step.
  // The contact list is kept while the largest radius has changed by less than an eighth of the skin.
  std::int64_t done = 0;  // steps so far, over all phases
  auto poll = [&] {
    if (prm.poll && done % PreparationParams::kPollInterval == 0) prm.poll(done);
    ++done;
  };
  double changed = 0.0;
  for (std::int64_t k = 0; k < prm.consolidation_steps; ++k) {
    poll();
    sys.update_neighbours();
    const double error = (prm.confining_stress - sys.mean_stress(prm.area)) / prm.confining_stress;
    const double factor = 1.0 + PreparationParams::kMaxGrowthPerStep * std::clamp(error, -1.0, 1.0);
    changed += std::abs(factor - 1.0) * sys.particles().max_radius();
    const bool keep = changed < 0.125 * sys.params().skin;
    if (!keep) changed = 0.0;
    sys.scale_radii(factor, keep);
    rep.radius_scale *= factor;
    sys.step(prm.dt);
  }
  check_finite();
  sys.update_neighbours();
  rep.stress_reached = sys.mean_stress(prm.area);
  rep.mean_overlap = sys.mean_relative_overlap();
  rep.max_overlap = sys.max_relative_overlap();

  // Bonds at the consolidated state (or at the end).
  if (sys.params().bond && !prm.bond_after_settling)
    rep.bonds = sys.create_bonds(prm.bond_tolerance, prm.bond_rest_at_current);
  const std::size_t breaks0 = sys.bond_breaks().size();
  const ParticleStore& p = sys.particles();
  const std::vector<double> x0 = p.x, y0 = p.y;

  // The constraint shrinks to nothing, then the sample settles without it.
  const Wall c = sys.walls()[prm.cavity_wall];
  const double r0 = c.radius;
  const double rate = prm.shrink_steps > 0 ? -r0 / (static_cast<double>(prm.shrink_steps) * prm.dt) : 0.0;
  for (std::int64_t k = 0; k < prm.shrink_steps; ++k) {
    const double r = r0 * static_cast<double>(prm.shrink_steps - k) / static_cast<double>(prm.shrink_steps);
    poll();
    sys.set_wall(prm.cavity_wall, Wall::circle(c.p0, r, rate));
    sys.step(prm.dt);
  }
  sys.set_wall(prm.cavity_wall, Wall::circle(c.p0, 0.0));
  for (std::int64_t k = 0; k < prm.settle_steps; ++k) {
    poll();
    sys.step(prm.dt);
  }
  check_finite();
  sys.update_neighbours();
  rep.bonds_broken = sys.bond_breaks().size() - breaks0;
  if (prm.bond_after_settling) {
    // Unload: each disc shrinks by its residual overlap (packing.hpp's shrink_to_touch), so that the bonds
    // join a sample free of stress, then the bonds.
    std::vector<DiscSpec> discs(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      discs[i].x = p.x[i];
      discs[i].y = p.y[i];
      discs[i].radius = p.radius[i];
    }
    rep.unload_shrink = shrink_to_touch(discs, sys.walls());
    std::vector<double> radii(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) radii[i] = discs[i].radius;
    sys.set_radii(radii);
    ParticleStore& q = sys.particles();
    for (std::size_t i = 0; i < q.size(); ++i) q.vx[i] = q.vy[i] = q.omega[i] = 0.0;
    sys.update_neighbours();
    if (sys.params().bond) rep.bonds = sys.create_bonds(prm.bond_tolerance, prm.bond_rest_at_current);
  }
  rep.final_stress = sys.mean_stress(prm.area);
  for (std::size_t i = 0; i < p.size(); ++i) {  // no particle is added or removed here
    rep.max_speed = std::max(rep.max_speed, std::hypot(p.vx[i], p.vy[i]));
    rep.max_displacement = std::max(rep.max_displacement, std::hypot(p.x[i] - x0[i], p.y[i] - y0[i]));
  }
  return rep;
}

}  // namespace bplbm::dem

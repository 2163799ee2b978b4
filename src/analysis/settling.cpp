#include "bplbm/analysis/settling.hpp"

#include <cmath>
#include <memory>

namespace bplbm::analysis {

run::Analysis settling(std::shared_ptr<const dem::DemSystem> sys,
                       std::shared_ptr<const coupling::ParticleCoupling> coupling,
                       const SettlingParams& params) {
  const double nu = params.viscosity, density_ratio = params.density_ratio;
  const dem::ParticleStore& p0 = sys->particles();
  const double diameter = 2.0 * p0.radius[0];
  const dem::Vec2 g_eff = sys->params().motion.gravity;
  const double buoyant_weight = p0.mass[0] * std::hypot(g_eff.x, g_eff.y);  // (m_s - m_f) |g| [N]
  struct Track {
    double re_max = 0.0, speed = 0.0, time = 0.0;
  };
  auto track = std::make_shared<Track>();
  // The particle Reynolds number in the reference's form, rho_s |v| D / mu (see inputs/settling-disc.cfg:
  // with rho_f in its place the reference's 17.3 is not a terminal state of this channel).
  auto re = [=] {
    const dem::ParticleStore& p = sys->particles();
    return density_ratio * std::hypot(p.vx[0], p.vy[0]) * diameter / nu;
  };
  run::Analysis a;
  // After the DEM has moved (runs after the coupling stage): the peak over every step, not only checks.
  a.track = {"settling_track", run::Stage::Kind::kOther, [=](std::int64_t, double time_s) {
               const double r = re();
               if (r > track->re_max) *track = {r, r * nu / (density_ratio * diameter), time_s};
             }};
  a.state.push_back(
      {"settling",
       [track] {
         io::ArrayGroup g;
         g.real_scalars = {{"re_max", track->re_max}, {"speed_m_s", track->speed}, {"time_s", track->time}};
         return g;
       },
       [track](const io::ArrayGroup& g) {
         *track = {g.real_scalar("re_max"), g.real_scalar("speed_m_s"), g.real_scalar("time_s")};
       }});
  a.series_columns = {"x_m", "y_m", "vx_m_s", "vy_m_s", "omega_rad_s", "re", "fx_n", "fy_n"};
  a.at_check = [=](double) {
    const dem::ParticleStore& p = sys->particles();
    const coupling::SolidForce& f = coupling->fluid_forces()[0];
    return std::vector<double>{p.x[0], p.y[0], p.vx[0], p.vy[0], p.omega[0], re(), f.fx, f.fy};
  };
  a.at_end = [=](double, io::Summary& summary) {
    const dem::ParticleStore& p = sys->particles();
    summary.set("re_max", track->re_max);
    // The same peak with the fluid's density, |v| D / nu.
    summary.set("re_max_fluid_density", track->re_max / density_ratio);
    summary.set("density_ratio", density_ratio);
    summary.set("terminal_velocity_m_s", track->speed);
    summary.set("time_re_max_s", track->time);
    summary.set("diameter_m", diameter);
    summary.set("final_x_m", p.x[0]);
    summary.set("final_y_m", p.y[0]);
    summary.set("re_final", re());
    // |fluid force| / (m_s - m_f) |g| at the end: 1 on the terminal plateau.
    const coupling::SolidForce& f = coupling->fluid_forces()[0];
    summary.set("force_balance_final", std::hypot(f.fx, f.fy) / buoyant_weight);
  };
  return a;
}

}  // namespace bplbm::analysis

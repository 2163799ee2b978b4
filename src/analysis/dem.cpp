#include "bplbm/analysis/dem.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>

#include "bplbm/dem/bond_model.hpp"

namespace bplbm::analysis {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

/// Two discs 0 and 1 meet once head-on: restitution and contact time against the linear oscillator.
run::Analysis dem_collision(const dem::DemSystem& system, double dt) {
  const dem::ParticleStore& p = system.particles();
  const dem::DemSystem* sys = &system;
  const dem::ContactParams& c = system.params().contact;
  const double m_star = p.mass[0] * p.mass[1] / (p.mass[0] + p.mass[1]);
  const double xi = c.damping_ratio;
  const double omega_n = std::sqrt(c.k_n / m_star);
  struct State {
    double prev_overlap = kNaN, v_before = kNaN, t_start = kNaN, t_end = kNaN;
    int contacts = 0;
  };
  auto state = std::make_shared<State>();
  auto normal_velocity = [](const dem::ParticleStore& q) {
    const double dx = q.x[1] - q.x[0], dy = q.y[1] - q.y[0], d = std::hypot(dx, dy);
    return ((q.vx[1] - q.vx[0]) * dx + (q.vy[1] - q.vy[0]) * dy) / d;  // < 0 approaching
  };
  auto overlap = [](const dem::ParticleStore& q) {
    return q.radius[0] + q.radius[1] - std::hypot(q.x[1] - q.x[0], q.y[1] - q.y[0]);
  };
  state->prev_overlap = overlap(p);
  state->v_before = normal_velocity(p);
  run::Analysis a;
  a.track = {"analysis", run::Stage::Kind::kOther, [=](std::int64_t, double) {
               const dem::DemSystem& s = *sys;
               const dem::ParticleStore& q = s.particles();
               const double d = overlap(q), d0 = state->prev_overlap;
               const double t = s.time();
               // Start and end of the contact: where the overlap crosses zero, interpolated linearly within
               // the step.
               if (d0 <= 0.0 && d > 0.0) {
                 ++state->contacts;
                 if (state->contacts == 1) state->t_start = t - dt + dt * (-d0) / (d - d0);
               } else if (d0 > 0.0 && d <= 0.0 && state->contacts == 1 && std::isnan(state->t_end)) {
                 state->t_end = t - dt + dt * d0 / (d0 - d);
               }
               if (state->contacts == 0) state->v_before = normal_velocity(q);
               state->prev_overlap = d;
             }};
  a.series_columns = {"overlap_m", "normal_velocity_m_s"};
  a.at_check = [=](double) {
    return std::vector<double>{overlap(sys->particles()), normal_velocity(sys->particles())};
  };
  a.at_end = [=](double, io::Summary& summary) {
    const dem::DemSystem& s = *sys;
    const bool done = state->contacts == 1 && !std::isnan(state->t_end);
    const double e = done ? -normal_velocity(s.particles()) / state->v_before : kNaN;
    summary.set("collisions", static_cast<std::int64_t>(state->contacts));
    summary.set("restitution", e);
    summary.set("restitution_expected", std::exp(-std::numbers::pi * xi / std::sqrt(1.0 - xi * xi)));
    summary.set("damping_ratio", xi);
    // The formulas are those of the linear oscillator (contact.no_tension = false); with the clamp the
    // restitution is higher (Schwager & Poeschel 2007).
    summary.set("formulas_apply", !c.no_tension);
    summary.set("contact_time_s", done ? state->t_end - state->t_start : kNaN);
    summary.set("contact_time_expected_s", std::numbers::pi / (omega_n * std::sqrt(1.0 - xi * xi)));
    summary.set("impact_velocity_m_s", -state->v_before);
  };
  return a;
}

/// The bond between discs 0 and 1, pulled apart: the force-separation curve (Wang et al. 2019, eq. 6).
run::Analysis bond_tension(const dem::DemSystem& system) {
  const dem::DemSystem* sys = &system;
  const dem::BondModel model(*system.params().bond);
  struct State {
    double peak = 0.0, force = 0.0, overlap = 0.0;
  };
  auto state = std::make_shared<State>();
  auto measure = [=](const dem::DemSystem& s) {
    const dem::ParticleStore& q = s.particles();
    const double dx = q.x[1] - q.x[0], dy = q.y[1] - q.y[0], d = std::hypot(dx, dy);
    state->overlap = q.radius[0] + q.radius[1] - d;
    // Tension = minus the normal force on disc 1 (only the bond acts on the pair while it holds).
    state->force = s.bonds().empty() ? 0.0 : -(q.fx[1] * dx + q.fy[1] * dy) / d;
    state->peak = std::max(state->peak, state->force);
  };
  measure(system);
  run::Analysis a;
  a.track = {"analysis", run::Stage::Kind::kOther, [=](std::int64_t, double) { measure(*sys); }};
  a.series_columns = {"overlap_m", "bond_tension_n", "bond_intact"};
  a.at_check = [=](double) {
    return std::vector<double>{state->overlap, state->force, sys->bonds().empty() ? 0.0 : 1.0};
  };
  a.at_end = [=](double, io::Summary& summary) {
    const auto& breaks = sys->bond_breaks();

    summary.set("peak_force_n", state->peak);
    summary.set("critical_bond_force_n", model.params().tensile_strength);
    summary.set("break_separation_m", breaks.empty() ? kNaN : breaks.front().overlap);
    summary.set("break_mode", breaks.empty() ? "none" : dem::bond_break_mode_name(breaks.front().mode));
    summary.set("delta1_m", model.delta_1());
    summary.set("delta2_m", model.delta_2());
  };
  return a;
}

}  // namespace bplbm::analysis

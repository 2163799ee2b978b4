#include "bplbm/analysis/dem.hpp"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>

#include "bplbm/dem/bond_model.hpp"

namespace bplbm::analysis {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Discs 0 and 1 and the bond between them, as every rank sees them.
struct Pair {
  double x[2], y[2], vx[2], vy[2], radius[2], fx[2], fy[2];
  double bonded;  // 1 while the bond holds
  // The first failure of the bond (breaks = 0: none yet).
  double breaks, break_overlap, break_tension;
};

/// Reads the pair from `sys`: directly where every rank holds both discs (replicated); where the DEM is
/// spread over ranks (a halo is set), each value from the rank that owns it, summed over `comm` with zeros
/// from the others (exact: one term is not zero). Collective where spread.
Pair pair_of(const dem::DemSystem& sys, MPI_Comm comm) {
  const dem::ParticleStore& p = sys.particles();
  Pair q{};
  for (int k = 0; k < 2; ++k) {
    const std::ptrdiff_t i = p.index_of(k);
    if (i < 0 || p.is_ghost(static_cast<std::size_t>(i))) continue;
    const auto j = static_cast<std::size_t>(i);
    q.x[k] = p.x[j];
    q.y[k] = p.y[j];
    q.vx[k] = p.vx[j];
    q.vy[k] = p.vy[j];
    q.radius[k] = p.radius[j];
    q.fx[k] = p.fx[j];
    q.fy[k] = p.fy[j];
  }
  // The bond and its failure are held (and recorded) where disc 0, its lower id, is owned.
  const std::ptrdiff_t a = p.index_of(0);
  const bool owner = a >= 0 && !p.is_ghost(static_cast<std::size_t>(a));
  if (owner) {
    q.bonded = sys.bonds().empty() ? 0.0 : 1.0;
    q.breaks = static_cast<double>(sys.bond_breaks().size());
    if (!sys.bond_breaks().empty()) {
      q.break_overlap = sys.bond_breaks().front().overlap;
      q.break_tension = sys.bond_breaks().front().mode == dem::BondBreakMode::kTension ? 1.0 : 0.0;
    }
  }
  if (sys.halo() != nullptr) {
    MPI_Allreduce(MPI_IN_PLACE, &q, sizeof(Pair) / sizeof(double), MPI_DOUBLE, MPI_SUM, comm);
  }
  return q;
}

}  // namespace

/// Two discs 0 and 1 meet once head-on: restitution and contact time against the linear oscillator.
run::Analysis dem_collision(const dem::DemSystem& system, double dt, MPI_Comm comm) {
  const dem::DemSystem* sys = &system;
  const dem::ContactParams& c = system.params().contact;
  const dem::ParticleStore& p = system.particles();
  const double m_star = p.mass[0] * p.mass[1] / (p.mass[0] + p.mass[1]);  // before the particles are spread
  const double xi = c.damping_ratio;
  const double omega_n = std::sqrt(c.k_n / m_star);
  struct State {
    double prev_overlap = kNaN, v_before = kNaN, t_start = kNaN, t_end = kNaN;
    int contacts = 0;
  };
  auto state = std::make_shared<State>();
  auto normal_velocity = [](const Pair& q) {
    const double dx = q.x[1] - q.x[0], dy = q.y[1] - q.y[0], d = std::hypot(dx, dy);
    return ((q.vx[1] - q.vx[0]) * dx + (q.vy[1] - q.vy[0]) * dy) / d;  // < 0 approaching
  };
  auto overlap = [](const Pair& q) {
    return q.radius[0] + q.radius[1] - std::hypot(q.x[1] - q.x[0], q.y[1] - q.y[0]);
  };
  {
    const Pair q0 = pair_of(system, comm);
    state->prev_overlap = overlap(q0);
    state->v_before = normal_velocity(q0);
  }
  run::Analysis a;
  a.track = {"analysis", run::Stage::Kind::kOther, [=](std::int64_t, double) {
               const Pair q = pair_of(*sys, comm);
               const double d = overlap(q), d0 = state->prev_overlap;
               const double t = sys->time();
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
    const Pair q = pair_of(*sys, comm);
    return std::vector<double>{overlap(q), normal_velocity(q)};
  };
  a.at_end = [=](double, io::Summary& summary) {
    const Pair q = pair_of(*sys, comm);
    const bool done = state->contacts == 1 && !std::isnan(state->t_end);
    const double e = done ? -normal_velocity(q) / state->v_before : kNaN;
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
run::Analysis bond_tension(const dem::DemSystem& system, MPI_Comm comm) {
  const dem::DemSystem* sys = &system;
  const dem::BondModel model(*system.params().bond);
  struct State {
    double peak = 0.0, force = 0.0, overlap = 0.0, bonded = 1.0;
  };
  auto state = std::make_shared<State>();
  auto measure = [=](const dem::DemSystem& s) {
    const Pair q = pair_of(s, comm);
    const double dx = q.x[1] - q.x[0], dy = q.y[1] - q.y[0], d = std::hypot(dx, dy);
    state->overlap = q.radius[0] + q.radius[1] - d;
    state->bonded = q.bonded;
    // Tension = minus the normal force on disc 1 (only the bond acts on the pair while it holds).
    state->force = q.bonded == 0.0 ? 0.0 : -(q.fx[1] * dx + q.fy[1] * dy) / d;
    state->peak = std::max(state->peak, state->force);
  };
  measure(system);
  run::Analysis a;
  a.track = {"analysis", run::Stage::Kind::kOther, [=](std::int64_t, double) { measure(*sys); }};
  a.series_columns = {"overlap_m", "bond_tension_n", "bond_intact"};
  a.at_check = [=](double) { return std::vector<double>{state->overlap, state->force, state->bonded}; };
  a.at_end = [=](double, io::Summary& summary) {
    const Pair q = pair_of(*sys, comm);
    const bool broke = q.breaks > 0.0;
    summary.set("peak_force_n", state->peak);
    summary.set("critical_bond_force_n", model.params().tensile_strength);
    summary.set("break_separation_m", broke ? q.break_overlap : kNaN);
    summary.set("break_mode", !broke ? "none" : q.break_tension != 0.0 ? "tension" : "shear");
    summary.set("delta1_m", model.delta_1());
    summary.set("delta2_m", model.delta_2());
  };
  return a;
}

}  // namespace bplbm::analysis

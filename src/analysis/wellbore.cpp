#include "bplbm/analysis/wellbore.hpp"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

namespace bplbm::analysis {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// |u| [m/s] of the cell holding (x, y) [m], from the rank that owns it. Collective.
double probe_speed(const lbm::Fluid& f, const core::Units& u, double x, double y) {
  const parallel::Box& box = f.decomposition().box();
  const std::int64_t i = static_cast<std::int64_t>(std::floor(x / u.h)) - box.xs;
  const std::int64_t j = static_cast<std::int64_t>(std::floor(y / u.h)) - box.ys;
  double v = 0.0;
  if (i >= 0 && i < box.xm && j >= 0 && j < box.ym) {
    const lbm::Moments m = f.moments(i, j);
    v = u.velocity_to_si(std::hypot(m.ux, m.uy));
  }
  double sum = 0.0;
  MPI_Allreduce(&v, &sum, 1, MPI_DOUBLE, MPI_SUM, f.decomposition().comm());
  return sum;
}

}  // namespace

run::Analysis wellbore(const WellboreParams& in, std::shared_ptr<const dem::DemSystem> sys,
                       std::shared_ptr<OutletLog> outlet, const core::Units& units, const lbm::Fluid& fluid,
                       std::function<double(double)> pressure_difference, std::int64_t planned_steps) {
  const lbm::Fluid* fp = &fluid;
  const std::vector<double> pa = {in.ax, in.ay}, pb = {in.bx, in.by};

  // Per id: 0 formation, not eroded; 1 eroded; 2 not formation (inside the cavity at the start).
  struct Track {
    std::vector<std::int8_t> status;
    double formation_mass = 0.0, eroded_mass = 0.0;
    std::int64_t formation_count = 0, eroded_count = 0, removed = 0;
    double first_break_time = kNaN;
  };
  auto track = std::make_shared<Track>();
  const dem::ParticleStore& p0 = sys->particles();
  std::int64_t max_id = -1;
  for (std::size_t i = 0; i < p0.size(); ++i) max_id = std::max(max_id, p0.id[i]);
  track->status.assign(static_cast<std::size_t>(max_id + 1), 2);
  const double cx = in.cx, cy = in.cy, r2 = in.radius * in.radius;
  auto inside = [=](double x, double y) { return (x - cx) * (x - cx) + (y - cy) * (y - cy) < r2; };
  for (std::size_t i = 0; i < p0.size(); ++i) {
    if (inside(p0.x[i], p0.y[i])) continue;
    track->status[static_cast<std::size_t>(p0.id[i])] = 0;
    track->formation_mass += p0.mass[i];
    ++track->formation_count;
  }
  if (track->formation_count == 0) throw std::invalid_argument("every particle lies inside the cavity");

  auto erode = [track](std::int64_t id, double mass) {
    std::int8_t& s = track->status[static_cast<std::size_t>(id)];
    if (s != 0) return;
    s = 1;
    track->eroded_mass += mass;
    ++track->eroded_count;
  };
  run::Analysis a;
  a.track = {"wellbore_erosion", run::Stage::Kind::kOther, [=](std::int64_t, double) {
               if (outlet) {
                 for (std::size_t k = 0; k < outlet->last_ids.size(); ++k)
                   erode(outlet->last_ids[k], outlet->last_masses[k]);
                 track->removed = outlet->removed;
               }
               const dem::ParticleStore& p = sys->particles();
               for (std::size_t i = 0; i < p.size(); ++i)
                 if (inside(p.x[i], p.y[i])) erode(p.id[i], p.mass[i]);
               if (std::isnan(track->first_break_time) && !sys->bond_breaks().empty())
                 track->first_break_time = sys->bond_breaks().front().time;
             }};
  a.state.push_back({"wellbore",
                     [track] {
                       io::ArrayGroup g;
                       std::vector<std::int64_t> status(track->status.begin(), track->status.end());
                       g.ints = {{"status", status}};
                       g.real_scalars = {{"formation_mass", track->formation_mass},
                                         {"eroded_mass", track->eroded_mass},
                                         {"first_break_time_s", track->first_break_time}};
                       g.int_scalars = {{"formation_count", track->formation_count},
                                        {"eroded_count", track->eroded_count},
                                        {"removed", track->removed}};
                       return g;
                     },
                     [track, outlet](const io::ArrayGroup& g) {
                       const std::vector<std::int64_t>& status = g.integer("status");
                       if (status.size() != track->status.size())
                         throw std::invalid_argument(
                             "wellbore: the erosion record has another particle count");
                       track->status.assign(status.begin(), status.end());
                       track->formation_mass = g.real_scalar("formation_mass");
                       track->eroded_mass = g.real_scalar("eroded_mass");
                       track->first_break_time = g.real_scalar("first_break_time_s");
                       track->formation_count = g.int_scalar("formation_count");
                       track->eroded_count = g.int_scalar("eroded_count");
                       track->removed = g.int_scalar("removed");
                       if (outlet) outlet->removed = track->removed;
                     }});

  a.series_columns = {"pressure_difference_pa", "erosion_ratio",     "eroded_particles", "removed_particles",
                      "broken_bonds",           "probe_a_speed_m_s", "probe_b_speed_m_s"};
  auto ratio = [track] { return track->eroded_mass / track->formation_mass; };
  a.at_check = [=](double t) {
    const lbm::Fluid& f = *fp;
    return std::vector<double>{pressure_difference(std::max(0.0, t - units.dt)),
                               ratio(),
                               static_cast<double>(track->eroded_count),
                               static_cast<double>(track->removed),
                               static_cast<double>(sys->bond_breaks().size()),
                               probe_speed(f, units, pa[0], pa[1]),
                               probe_speed(f, units, pb[0], pb[1])};
  };
  a.planned_steps = planned_steps;
  a.at_end = [=](double, io::Summary& summary) {
    const lbm::Fluid& f = *fp;
    summary.set("planned_steps", planned_steps);
    summary.set("erosion_ratio", ratio());
    summary.set("eroded_particles", track->eroded_count);
    summary.set("removed_particles", track->removed);
    summary.set("broken_bonds", static_cast<std::int64_t>(sys->bond_breaks().size()));
    summary.set("intact_bonds", static_cast<std::int64_t>(sys->bonds().size()));
    summary.set("first_break_time_s", track->first_break_time);
    summary.set("formation_particles", track->formation_count);
    summary.set("formation_mass_kg", track->formation_mass);
    summary.set("probe_a_speed_m_s", probe_speed(f, units, pa[0], pa[1]));
    summary.set("probe_b_speed_m_s", probe_speed(f, units, pb[0], pb[1]));
  };
  return a;
}

}  // namespace bplbm::analysis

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
constexpr double kUnit = 0x1p60;  // fixed-point units of the eroded mass per formation mass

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

std::int64_t OutletLog::total_removed(MPI_Comm comm, bool decomposed) const {
  long long n = removed;
  if (decomposed) MPI_Allreduce(MPI_IN_PLACE, &n, 1, MPI_LONG_LONG, MPI_SUM, comm);
  return n;
}

run::Analysis wellbore(const WellboreParams& in, std::shared_ptr<dem::DemSystem> sys,
                       std::shared_ptr<OutletLog> outlet, const core::Units& units, const lbm::Fluid& fluid,
                       std::function<double(double)> pressure_difference, std::int64_t planned_steps,
                       bool decomposed) {
  const lbm::Fluid* fp = &fluid;
  const MPI_Comm comm = fluid.decomposition().comm();
  const std::vector<double> pa = {in.ax, in.ay}, pb = {in.bx, in.by};

  // What this rank has counted (decomposed: of the particles it owned); totals() adds up the ranks.
  struct Track {
    std::vector<std::int8_t> formation;  // per id: 1 outside the cavity at the start
    double formation_mass = 0.0;
    std::int64_t formation_count = 0;
    long long eroded_units = 0, eroded_count = 0;
    double first_break_time = kNaN;
  };
  struct Totals {
    long long eroded_units = 0, eroded_count = 0, removed = 0, breaks = 0;
    double first_break_time = kNaN;
  };
  auto track = std::make_shared<Track>();
  const dem::ParticleStore& p0 = sys->particles();
  std::int64_t max_id = -1;
  for (std::size_t i = 0; i < p0.size(); ++i) max_id = std::max(max_id, p0.id[i]);
  track->formation.assign(static_cast<std::size_t>(max_id + 1), 0);
  const double cx = in.cx, cy = in.cy, r2 = in.radius * in.radius;
  auto inside = [=](double x, double y) { return (x - cx) * (x - cx) + (y - cy) * (y - cy) < r2; };
  for (std::size_t i = 0; i < p0.size(); ++i) {
    if (inside(p0.x[i], p0.y[i])) continue;
    track->formation[static_cast<std::size_t>(p0.id[i])] = 1;
    track->formation_mass += p0.mass[i];
    ++track->formation_count;
  }
  if (track->formation_count == 0) throw std::invalid_argument("every particle lies inside the cavity");

  auto erode = [track](std::int64_t id, double mass) {
    if (track->formation[static_cast<std::size_t>(id)] == 0) return;
    track->eroded_units += std::llround(mass / track->formation_mass * kUnit);
    ++track->eroded_count;
  };
  // The ranks' counts added up (every rank holds them all where the DEM is replicated). Collective.
  auto totals = [=] {
    Totals t;
    long long sums[4] = {track->eroded_units, track->eroded_count, outlet ? outlet->removed : 0,
                         static_cast<long long>(sys->bond_breaks().size())};
    double first = std::isnan(track->first_break_time) ? std::numeric_limits<double>::infinity()
                                                       : track->first_break_time;
    if (decomposed) {
      MPI_Allreduce(MPI_IN_PLACE, sums, 4, MPI_LONG_LONG, MPI_SUM, comm);
      MPI_Allreduce(MPI_IN_PLACE, &first, 1, MPI_DOUBLE, MPI_MIN, comm);
    }
    t.eroded_units = sums[0];
    t.eroded_count = sums[1];
    t.removed = sums[2];
    t.breaks = sums[3];
    t.first_break_time = std::isinf(first) ? kNaN : first;
    return t;
  };
  run::Analysis a;
  a.track = {"wellbore_erosion", run::Stage::Kind::kOther, [=](std::int64_t, double) {
               if (outlet) {
                 for (std::size_t k = 0; k < outlet->last_ids.size(); ++k)
                   if ((outlet->last_flags[k] & dem::kMarked) == 0)
                     erode(outlet->last_ids[k], outlet->last_masses[k]);
               }
               dem::ParticleStore& p = sys->particles();
               for (std::size_t i = 0; i < p.size(); ++i) {
                 if ((p.flags[i] & (dem::kMarked | dem::kGhost)) != 0 || !inside(p.x[i], p.y[i])) continue;
                 p.flags[i] |= dem::kMarked;
                 erode(p.id[i], p.mass[i]);
               }
               if (std::isnan(track->first_break_time) && !sys->bond_breaks().empty())
                 track->first_break_time = sys->bond_breaks().front().time;
             }};
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  a.state.push_back(
      {"wellbore",
       [track, totals] {
         const Totals t = totals();
         io::ArrayGroup g;
         g.ints = {
             {"formation", std::vector<std::int64_t>(track->formation.begin(), track->formation.end())}};
         g.real_scalars = {{"formation_mass", track->formation_mass},
                           {"first_break_time_s", t.first_break_time}};
         g.int_scalars = {{"formation_count", track->formation_count},
                          {"eroded_units", t.eroded_units},
                          {"eroded_count", t.eroded_count},
                          {"removed", t.removed}};
         return g;
       },
       [track, outlet, decomposed, rank](const io::ArrayGroup& g) {
         const std::vector<std::int64_t>& formation = g.integer("formation");
         if (formation.size() != track->formation.size())
           throw std::invalid_argument("wellbore: the erosion record has another particle count");
         track->formation.assign(formation.begin(), formation.end());
         track->formation_mass = g.real_scalar("formation_mass");
         track->first_break_time = g.real_scalar("first_break_time_s");
         track->formation_count = g.int_scalar("formation_count");
         // The totals: on rank 0 where each rank counts its own share from here on.
         const bool mine = !decomposed || rank == 0;
         track->eroded_units = mine ? g.int_scalar("eroded_units") : 0;
         track->eroded_count = mine ? g.int_scalar("eroded_count") : 0;
         if (outlet) outlet->removed = mine ? g.int_scalar("removed") : 0;
       }});

  a.series_columns = {"pressure_difference_pa", "erosion_ratio",     "eroded_particles", "removed_particles",
                      "broken_bonds",           "probe_a_speed_m_s", "probe_b_speed_m_s"};
  auto ratio = [](const Totals& t) { return static_cast<double>(t.eroded_units) / kUnit; };
  a.at_check = [=](double t) {
    const lbm::Fluid& f = *fp;
    const Totals n = totals();
    return std::vector<double>{pressure_difference(std::max(0.0, t - units.dt)),
                               ratio(n),
                               static_cast<double>(n.eroded_count),
                               static_cast<double>(n.removed),
                               static_cast<double>(n.breaks),
                               probe_speed(f, units, pa[0], pa[1]),
                               probe_speed(f, units, pb[0], pb[1])};
  };
  a.planned_steps = planned_steps;
  a.at_end = [=](double, io::Summary& summary) {
    const lbm::Fluid& f = *fp;
    const Totals n = totals();
    // Intact bonds once each: where the first particle is owned.
    long long intact = 0;
    const dem::ParticleStore& p = sys->particles();
    for (const dem::Bond& b : sys->bonds()) {
      const std::ptrdiff_t i = p.index_of(b.id_a);
      intact += i >= 0 && !p.is_ghost(static_cast<std::size_t>(i)) ? 1 : 0;
    }
    if (decomposed) MPI_Allreduce(MPI_IN_PLACE, &intact, 1, MPI_LONG_LONG, MPI_SUM, comm);
    summary.set("planned_steps", planned_steps);
    summary.set("erosion_ratio", ratio(n));
    summary.set("eroded_particles", static_cast<std::int64_t>(n.eroded_count));
    summary.set("removed_particles", static_cast<std::int64_t>(n.removed));
    summary.set("broken_bonds", static_cast<std::int64_t>(n.breaks));
    summary.set("intact_bonds", static_cast<std::int64_t>(intact));
    summary.set("first_break_time_s", n.first_break_time);
    summary.set("formation_particles", track->formation_count);
    summary.set("formation_mass_kg", track->formation_mass);
    summary.set("probe_a_speed_m_s", probe_speed(f, units, pa[0], pa[1]));
    summary.set("probe_b_speed_m_s", probe_speed(f, units, pb[0], pb[1]));
  };
  return a;
}

}  // namespace bplbm::analysis

#include "bplbm/analysis/cylinder.hpp"

#include <mpi.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "bplbm/coupling/coverage.hpp"

namespace bplbm::analysis {
namespace {

// Gauge pressure [Pa] at a probe on the surface of (or near) a disc, along its horizontal axis: cells under
// the partially saturated layer carry no physical pressure, so the value is extrapolated linearly in x from
// the two nearest cell columns on the fluid side (away from the disc centre), interpolated between the two
// rows around the probe's y. Collective.
double sample_pressure(const lbm::Fluid& fluid, const core::Units& units, const coupling::Disc& disc,
                       double x_m, double y_m) {
  const auto& b = fluid.decomposition().box();
  const double gx = x_m / units.h - 0.5, gy = y_m / units.h - 0.5;  // in cell-centre coordinates
  const bool front = x_m / units.h < disc.x;
  // Nearest column centre on the fluid side, then one further out.
  const std::int64_t i1 =
      front ? static_cast<std::int64_t>(std::floor(gx)) : static_cast<std::int64_t>(std::ceil(gx));
  const std::int64_t i2 = front ? i1 - 1 : i1 + 1;
  const double t = (gx - static_cast<double>(i1)) / static_cast<double>(i1 - i2);  // extrapolation weight
  const std::int64_t j0 = static_cast<std::int64_t>(std::floor(gy));
  const double ty = gy - static_cast<double>(j0);
  double p = 0.0;
  for (int dj = 0; dj < 2; ++dj) {
    const std::int64_t j = j0 + dj - b.ys;
    if (j < 0 || j >= b.ym) continue;
    const double wy = dj ? ty : 1.0 - ty;
    for (const auto& [col, wx] : {std::pair{i1, 1.0 + t}, std::pair{i2, -t}}) {
      const std::int64_t i = col - b.xs;
      if (i < 0 || i >= b.xm) continue;
      p += wy * wx * units.gauge_pressure_from_density(fluid.moments(i, j).rho);
    }
  }
  double total = 0.0;
  MPI_Allreduce(&p, &total, 1, MPI_DOUBLE, MPI_SUM, fluid.decomposition().comm());
  return total;
}

// x velocity [lattice] along the horizontal line y (lattice units, cell centres at j + 0.5), one value per
// column, interpolated between the two rows around it. Collective.
std::vector<double> axis_velocity(const lbm::Fluid& fluid, double y) {
  const auto& dec = fluid.decomposition();
  const auto& b = dec.box();
  const double gy = y - 0.5;
  const std::int64_t j0 = static_cast<std::int64_t>(std::floor(gy));
  const double ty = gy - static_cast<double>(j0);
  std::vector<double> local(static_cast<std::size_t>(dec.nx()), 0.0), global(local.size(), 0.0);
  for (int dj = 0; dj < 2; ++dj) {
    const std::int64_t j = j0 + dj - b.ys;
    if (j < 0 || j >= b.ym) continue;
    for (std::int64_t i = 0; i < b.xm; ++i) {
      local[static_cast<std::size_t>(b.xs + i)] += (dj ? ty : 1.0 - ty) * fluid.moments(i, j).ux;
    }
  }
  MPI_Allreduce(local.data(), global.data(), static_cast<int>(local.size()), MPI_DOUBLE, MPI_SUM, dec.comm());
  return global;
}

// Vortex shedding from the lift history: upward zero crossings of cl - mean(cl) in the second half of the
// run (linear interpolation between checks), with a lift amplitude of at least 1e-3 and 2 % of the mean
// drag (a steady wake's lift only jitters with the channel's sound waves: DFG 2D-1 at D/h = 40 moves cl by
// ~1e-3 around 0.01, against cd 5.6; a shedding wake's amplitude is ~0.3 against cd ~1.4). Needs several
// checks per period (run.check_interval).
struct Shedding {
  int periods = 0;
  double period_s = 0.0, cd_mean = 0.0, cl_mean = 0.0, cl_amplitude = 0.0, cd_max = 0.0;
};

Shedding shedding(const std::vector<std::array<double, 3>>& h) {
  Shedding s;
  if (h.size() < 8) return s;
  const std::size_t begin = h.size() / 2;
  double cl_mean = 0.0;
  for (std::size_t k = begin; k < h.size(); ++k) cl_mean += h[k][2];
  cl_mean /= static_cast<double>(h.size() - begin);
  std::vector<double> ups;
  for (std::size_t k = begin + 1; k < h.size(); ++k) {
    const double a = h[k - 1][2] - cl_mean, b = h[k][2] - cl_mean;
    if (a < 0.0 && b >= 0.0) ups.push_back(h[k - 1][0] + (h[k][0] - h[k - 1][0]) * (-a) / (b - a));
  }
  if (ups.size() < 3) return s;
  s.periods = static_cast<int>(ups.size()) - 1;
  s.period_s = (ups.back() - ups.front()) / s.periods;
  // Means and extremes over whole periods.
  double cd = 0.0, cl = 0.0, lo = 1e300, hi = -1e300, cd_hi = -1e300;
  int n = 0;
  for (const auto& row : h) {
    if (row[0] < ups.front() || row[0] > ups.back()) continue;
    cd += row[1];
    cl += row[2];
    lo = std::min(lo, row[2]);
    hi = std::max(hi, row[2]);
    cd_hi = std::max(cd_hi, row[1]);
    ++n;
  }
  s.cd_mean = cd / n;
  s.cl_mean = cl / n;
  s.cl_amplitude = 0.5 * (hi - lo);
  s.cd_max = cd_hi;
  // A steady wake only jitters (round-off, convergence, sound waves): not shedding.
  if (s.cl_amplitude < 1e-3 || s.cl_amplitude < 0.02 * std::abs(s.cd_mean)) return Shedding{};
  return s;
}

}  // namespace

run::Analysis cylinder(const lbm::Fluid& fluid_ref, const core::Units& units, const CylinderParams& in,
                       std::shared_ptr<const std::vector<coupling::SolidDisc>> positions) {
  const double u_ref = in.reference_velocity, viscosity = in.viscosity;
  const bool probes = in.probes;
  const double front_x = in.front_x, front_y = in.front_y, back_x = in.back_x, back_y = in.back_y;
  const lbm::Fluid* fluid_ptr = &fluid_ref;
  const coupling::SolidDisc disc = in.disc;
  const double diameter = in.diameter;
  const double q = 0.5 * units.rho * u_ref * u_ref * diameter;
  // Drag and lift coefficients of the last step (collective).
  auto coefficients = [=](const lbm::Fluid& fluid) {
    const auto& dec = fluid.decomposition();
    const auto forces =
        coupling::solid_forces(fluid.solid_cells(), *positions, dec.box(), fluid.grid(), dec.comm());
    return std::array<double, 2>{units.force_per_depth_to_si(forces[0].fx) / q,
                                 units.force_per_depth_to_si(forces[0].fy) / q};
  };
  run::Analysis a;
  a.series_columns = {"cd", "cl"};
  // (time, cd, cl) at every check, for the shedding analysis at the end (same on every rank).
  auto history = std::make_shared<std::vector<std::array<double, 3>>>();
  a.at_check = [=](double time_s) {
    const auto c = coefficients(*fluid_ptr);
    history->push_back({time_s, c[0], c[1]});
    return std::vector<double>{c[0], c[1]};
  };
  a.at_end = [=](double, io::Summary& summary) {
    const lbm::Fluid& fluid = *fluid_ptr;
    const auto c = coefficients(fluid);
    const Shedding shed = shedding(*history);
    // Steady wake: the mean over the checks of the last quarter of the run, which averages out the sound
    // waves that move the instantaneous value (DFG 2D-1: +-0.2 %); the final step alone where there are
    // fewer than 4 checks there.
    std::array<double, 2> steady = c;
    {
      const double t_end = history->empty() ? 0.0 : history->back()[0];
      const double t_from = 0.75 * t_end;
      double sum_cd = 0.0, sum_cl = 0.0;
      int n = 0;
      for (const auto& row : *history) {
        if (row[0] < t_from) continue;
        sum_cd += row[1];
        sum_cl += row[2];
        ++n;
      }
      if (n >= 4) steady = {sum_cd / n, sum_cl / n};
    }
    summary.set("cd", shed.periods >= 2 ? shed.cd_mean : steady[0]);  // time-mean where the wake sheds
    summary.set("cl", shed.periods >= 2 ? shed.cl_mean : steady[1]);
    summary.set("cd_final", c[0]);
    summary.set("cl_final", c[1]);
    summary.set("drag_n_per_m", c[0] * q);
    summary.set("lift_n_per_m", c[1] * q);
    summary.set("shedding_periods", static_cast<std::int64_t>(shed.periods));
    summary.set("re", u_ref * diameter / viscosity);
    if (shed.periods >= 2) {
      summary.set("strouhal", diameter / (u_ref * shed.period_s));
      summary.set("cl_amplitude", shed.cl_amplitude);
      summary.set("cd_max", shed.cd_max);
    }
    if (probes) {
      summary.set("delta_p", sample_pressure(fluid, units, disc.disc, front_x, front_y) -
                                 sample_pressure(fluid, units, disc.disc, back_x, back_y));
    }
    // Recirculation: behind the rear of the disc u_x on the axis turns negative (within one radius: the
    // first cells may still carry the smeared solid boundary) and then positive again; linear interpolation
    // between cell centres gives the reattachment point.
    const std::vector<double> u = axis_velocity(fluid, disc.disc.y);
    const double rear = disc.disc.x + disc.disc.r;
    const std::size_t first = static_cast<std::size_t>(std::max(0.0, std::ceil(rear - 0.5)));
    std::size_t i = first;
    while (i < u.size() && u[i] >= 0.0 && static_cast<double>(i) + 0.5 < rear + disc.disc.r) ++i;
    double length = 0.0;
    if (i < u.size() && u[i] < 0.0) {
      while (i + 1 < u.size() && u[i + 1] < 0.0) ++i;
      if (i + 1 < u.size()) {
        const double zero = static_cast<double>(i) + 0.5 + (-u[i]) / (u[i + 1] - u[i]);
        length = (zero - rear) * units.h;
      }
    }
    summary.set("recirculation_length", length);
  };
  return a;
}

}  // namespace bplbm::analysis

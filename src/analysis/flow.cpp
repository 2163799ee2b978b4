#include "bplbm/analysis/flow.hpp"

#include <mpi.h>

#include <algorithm>
#include <cmath>

namespace bplbm::analysis {
namespace {

double sum_all(double v, MPI_Comm comm) {
  double r = 0.0;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_SUM, comm);
  return r;
}
double max_all(double v, MPI_Comm comm) {
  double r = 0.0;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_MAX, comm);
  return r;
}

}  // namespace

run::Analysis poiseuille(const lbm::Fluid& fluid, const core::Units& units, PoiseuilleParams p) {
  const lbm::Fluid* f = &fluid;
  run::Analysis a;
  a.at_end = [=](double, io::Summary& summary) {
    const auto& box = f->decomposition().box();
    const double hl = static_cast<double>(p.height);
    double err = 0.0, peak = 0.0;
    for (std::int64_t j = 0; j < box.ym; ++j) {
      const double y = static_cast<double>(box.ys + j) + 0.5;
      const double exact = p.force_x / (2.0 * p.viscosity) * y * (hl - y);
      peak = std::max(peak, std::abs(exact));
      for (std::int64_t i = 0; i < box.xm; ++i) {
        const lbm::Moments m = f->moments(i, j);
        err = std::max(err, std::hypot(m.ux - exact, m.uy));
      }
    }
    const MPI_Comm c = f->decomposition().comm();
    summary.set("error_linf_rel", max_all(err, c) / max_all(peak, c));
    summary.set("u_max_exact_m_s", units.velocity_to_si(max_all(peak, c)));
  };
  return a;
}

run::Analysis channel(const lbm::Fluid& fluid, const core::Units& units, ChannelParams p) {
  const lbm::Fluid* f = &fluid;
  run::Analysis a;
  a.at_end = [=](double, io::Summary& summary) {
    const auto& box = f->decomposition().box();
    double err = 0.0, peak = 0.0;
    if (p.column >= box.xs && p.column < box.xs + box.xm) {
      for (std::int64_t j = 0; j < box.ym; ++j) {
        const double y = (static_cast<double>(box.ys + j) + 0.5) * units.h;
        const double exact = p.gradient_pa_per_m / (2.0 * p.density * p.viscosity) * y * (p.height_m - y);
        const lbm::Moments m = f->moments(p.column - box.xs, j);
        peak = std::max(peak, std::abs(exact));
        err = std::max(err, std::hypot(units.velocity_to_si(m.ux) - exact, units.velocity_to_si(m.uy)));
      }
    }
    const MPI_Comm c = f->decomposition().comm();
    summary.set("error_linf_rel", max_all(err, c) / max_all(peak, c));
    summary.set("u_max_exact_m_s", max_all(peak, c));
  };
  return a;
}

run::Analysis taylor_green(const lbm::Fluid& fluid, const core::Units& units, TaylorGreenParams p) {
  const lbm::Fluid* f = &fluid;
  run::Analysis a;
  a.at_end = [=](double time_s, io::Summary& summary) {
    const auto& box = f->decomposition().box();
    const double k = p.wavenumber, h = units.h;
    const double decay = p.velocity * std::exp(-2.0 * p.viscosity * k * k * time_s);
    double err2 = 0.0, ref2 = 0.0;
    for (std::int64_t j = 0; j < box.ym; ++j) {
      const double y = (static_cast<double>(box.ys + j) + 0.5) * h * k;
      for (std::int64_t i = 0; i < box.xm; ++i) {
        const double x = (static_cast<double>(box.xs + i) + 0.5) * h * k;
        const lbm::Moments m = f->moments(i, j);
        const double ux = -decay * std::cos(x) * std::sin(y), uy = decay * std::sin(x) * std::cos(y);
        const double dx = units.velocity_to_si(m.ux) - ux, dy = units.velocity_to_si(m.uy) - uy;
        err2 += dx * dx + dy * dy;
        ref2 += ux * ux + uy * uy;
      }
    }
    const MPI_Comm c = f->decomposition().comm();
    summary.set("error_l2_rel", std::sqrt(sum_all(err2, c) / sum_all(ref2, c)));
  };
  return a;
}

}  // namespace bplbm::analysis

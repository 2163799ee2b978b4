#include "bplbm/analysis/flow.hpp"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <utility>
#include <vector>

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
    double err2 = 0.0, ref2 = 0.0, proj = 0.0, shape2 = 0.0;
    for (std::int64_t j = 0; j < box.ym; ++j) {
      const double y = (static_cast<double>(box.ys + j) + 0.5) * h * k;
      for (std::int64_t i = 0; i < box.xm; ++i) {
        const double x = (static_cast<double>(box.xs + i) + 0.5) * h * k;
        const lbm::Moments m = f->moments(i, j);
        const double ux = -decay * std::cos(x) * std::sin(y), uy = decay * std::sin(x) * std::cos(y);
        const double dx = units.velocity_to_si(m.ux) - ux, dy = units.velocity_to_si(m.uy) - uy;
        err2 += dx * dx + dy * dy;
        ref2 += ux * ux + uy * uy;
        // The amplitude of the vortex shape in the lattice's field (least squares).
        const double sx = -std::cos(x) * std::sin(y), sy = std::sin(x) * std::cos(y);
        proj += units.velocity_to_si(m.ux) * sx + units.velocity_to_si(m.uy) * sy;
        shape2 += sx * sx + sy * sy;
      }
    }
    const MPI_Comm c = f->decomposition().comm();
    summary.set("error_l2_rel", std::sqrt(sum_all(err2, c) / sum_all(ref2, c)));
    // The viscosity that the amplitude's decay u0 exp(-2 nu_eff k^2 t) gives, against the fluid's.
    const double amplitude = sum_all(proj, c) / sum_all(shape2, c);
    const double nu_eff = -std::log(amplitude / p.velocity) / (2.0 * k * k * time_s);
    summary.set("amplitude_ratio", amplitude / p.velocity);
    summary.set("effective_viscosity_m2_s", nu_eff);
    summary.set("viscosity_ratio", nu_eff / p.viscosity);
  };
  return a;
}

std::vector<double> vorticity(const lbm::Fluid& fluid) {
  const parallel::Decomposition& dec = fluid.decomposition();
  const auto& box = dec.box();
  const std::int64_t xm = box.xm, ym = box.ym, sx = xm + 2;
  // Velocity with a one-cell frame: (i + 1, j + 1) holds owned cell (i, j).
  std::vector<double> ux(static_cast<std::size_t>(sx * (ym + 2))), uy(ux.size());
  auto at = [sx](std::int64_t i, std::int64_t j) { return static_cast<std::size_t>((j + 1) * sx + (i + 1)); };
  for (std::int64_t j = 0; j < ym; ++j) {
    for (std::int64_t i = 0; i < xm; ++i) {
      const lbm::Moments m = fluid.moments(i, j);
      ux[at(i, j)] = m.ux;
      uy[at(i, j)] = m.uy;
    }
  }
  // Faces from the four neighbours (each rank sends its edge column or row, both components).
  const MPI_Comm comm = dec.comm();
  auto exchange = [&](int dx, int dy) {
    const std::int64_t n = dx != 0 ? ym : xm;
    std::vector<double> out(static_cast<std::size_t>(2 * n)), in(out.size());
    for (std::int64_t k = 0; k < n; ++k) {
      // The edge towards (dx, dy) goes to that neighbour; the opposite neighbour's fills our far frame.
      const std::int64_t i = dx > 0 ? xm - 1 : dx < 0 ? 0 : k, j = dy > 0 ? ym - 1 : dy < 0 ? 0 : k;
      out[static_cast<std::size_t>(2 * k)] = ux[at(i, j)];
      out[static_cast<std::size_t>(2 * k + 1)] = uy[at(i, j)];
    }
    MPI_Sendrecv(out.data(), static_cast<int>(out.size()), MPI_DOUBLE, dec.neighbour(dx, dy), 31, in.data(),
                 static_cast<int>(in.size()), MPI_DOUBLE, dec.neighbour(-dx, -dy), 31, comm,
                 MPI_STATUS_IGNORE);
    for (std::int64_t k = 0; k < n; ++k) {
      const std::int64_t i = dx > 0 ? -1 : dx < 0 ? xm : k, j = dy > 0 ? -1 : dy < 0 ? ym : k;
      ux[at(i, j)] = in[static_cast<std::size_t>(2 * k)];
      uy[at(i, j)] = in[static_cast<std::size_t>(2 * k + 1)];
    }
  };
  exchange(1, 0);
  exchange(-1, 0);
  exchange(0, 1);
  exchange(0, -1);
  std::vector<double> w(static_cast<std::size_t>(xm * ym));
  for (std::int64_t j = 0; j < ym; ++j) {
    for (std::int64_t i = 0; i < xm; ++i) {
      const double dvdx = 0.5 * (uy[at(i + 1, j)] - uy[at(i - 1, j)]);
      const double dudy = 0.5 * (ux[at(i, j + 1)] - ux[at(i, j - 1)]);
      w[static_cast<std::size_t>(j * xm + i)] = dvdx - dudy;
    }
  }
  return w;
}

run::Analysis energy(const lbm::Fluid& fluid, const core::Units& units) {
  const lbm::Fluid* f = &fluid;
  const double cells = static_cast<double>(fluid.decomposition().nx() * fluid.decomposition().ny());
  const double to_m2_s2 = units.velocity_to_si(1.0) * units.velocity_to_si(1.0), to_1_s = 1.0 / units.dt;
  // E and Z of the current state, SI.
  auto measure = [=] {
    const auto& box = f->decomposition().box();
    double e = 0.0, z = 0.0;
    for (std::int64_t j = 0; j < box.ym; ++j) {
      for (std::int64_t i = 0; i < box.xm; ++i) {
        const lbm::Moments m = f->moments(i, j);
        e += 0.5 * (m.ux * m.ux + m.uy * m.uy);
      }
    }
    for (double w : vorticity(*f)) z += 0.5 * w * w;
    const MPI_Comm c = f->decomposition().comm();
    return std::pair<double, double>{sum_all(e, c) / cells * to_m2_s2,
                                     sum_all(z, c) / cells * to_1_s * to_1_s};
  };
  struct Track {
    double initial = 0.0, max_ratio = 1.0;
  };
  auto track = std::make_shared<Track>();
  track->initial = measure().first;  // the initial state (a restart takes it from the checkpoint)
  run::Analysis a;
  a.state.push_back({"energy",
                     [track] {
                       io::ArrayGroup g;
                       g.real_scalars = {{"initial", track->initial}, {"max_ratio", track->max_ratio}};
                       return g;
                     },
                     [track](const io::ArrayGroup& g) {
                       *track = {g.real_scalar("initial"), g.real_scalar("max_ratio")};
                     }});
  a.series_columns = {"kinetic_energy_m2_s2", "enstrophy_1_s2", "kinetic_energy_ratio"};
  // E, Z and E / E(0) of the current state, the largest ratio kept.
  auto record = [=] {
    const auto [e, z] = measure();
    const double ratio = track->initial > 0.0 ? e / track->initial : 0.0;
    track->max_ratio = std::max(track->max_ratio, ratio);
    return std::vector<double>{e, z, ratio};
  };
  a.at_check = [=](double) { return record(); };
  a.at_end = [=](double, io::Summary& summary) {
    const std::vector<double> v = record();
    summary.set("kinetic_energy_m2_s2", v[0]);
    summary.set("enstrophy_1_s2", v[1]);
    summary.set("kinetic_energy_ratio", v[2]);
    summary.set("kinetic_energy_initial_m2_s2", track->initial);
    summary.set("kinetic_energy_max_ratio", track->max_ratio);
  };
  return a;
}

}  // namespace bplbm::analysis

#include "bplbm/scenes/obstacles.hpp"

#include <mpi.h>

#include <array>
#include <cmath>
#include <memory>
#include <numbers>
#include <stdexcept>

#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"

namespace bplbm::scenes {
namespace {

using core::Config;
using core::format;

}  // namespace

Obstacles read_obstacles(const Config& cfg, const core::Units& units, double length_x, double length_y,
                         double end_time_s) {
  Obstacles ob;
  const bool any = cfg.given("obstacles.x") || cfg.given("obstacles.y") || cfg.given("obstacles.radius");
  if (!any) {
    for (const char* key : {"obstacles.hydraulic_radius_ratio", "coupling.weighting", "obstacles.velocity_x",
                            "obstacles.grow_time", "obstacles.velocity_y", "obstacles.angular_velocity"}) {
      cfg.explain_unused(key, "no obstacles are given");
    }
    return ob;
  }
  const std::vector<double> x = cfg.real_list("obstacles.x"), y = cfg.real_list("obstacles.y");
  const std::vector<double> r = cfg.real_list("obstacles.radius");
  if (x.size() != r.size())
    cfg.fail("obstacles.x", format("has %zu entries but obstacles.radius %zu", x.size(), r.size()));
  if (y.size() != r.size())
    cfg.fail("obstacles.y", format("has %zu entries but obstacles.radius %zu", y.size(), r.size()));
  if (r.empty()) cfg.fail("obstacles.radius", "is empty");
  const double ratio = cfg.real("obstacles.hydraulic_radius_ratio");
  ob.grow_steps = static_cast<std::int64_t>(std::ceil(cfg.real("obstacles.grow_time") / units.dt - 1e-9));
  ob.weighting = coupling::weighting_from_name(cfg.string("coupling.weighting"));
  // Prescribed motion: optional lists, as long as the radii.
  auto motion = [&](const char* key) {
    if (!cfg.given(key)) return std::vector<double>(r.size(), 0.0);
    std::vector<double> v = cfg.real_list(key);
    if (v.size() != r.size())
      cfg.fail(key, format("has %zu entries but obstacles.radius %zu", v.size(), r.size()));
    return v;
  };
  const std::vector<double> vx = motion("obstacles.velocity_x"), vy = motion("obstacles.velocity_y");
  const std::vector<double> w = motion("obstacles.angular_velocity");
  for (std::size_t n = 0; n < r.size(); ++n) {
    if (x[n] - r[n] < 0.0 || x[n] + r[n] > length_x || y[n] - r[n] < 0.0 || y[n] + r[n] > length_y) {
      cfg.fail("obstacles.x",
               format("obstacle %zu (centre %g, %g m, radius %g m) does not lie inside the domain", n, x[n],
                      y[n], r[n]));
    }
    const bool moves = vx[n] != 0.0 || vy[n] != 0.0;
    if (moves) {
      // The path is straight: both ends must keep a cell away from the sides (no periodic images yet).
      const double xe = x[n] + vx[n] * end_time_s, ye = y[n] + vy[n] * end_time_s, m = r[n] + units.h;
      if (xe - m < 0.0 || xe + m > length_x || ye - m < 0.0 || ye + m > length_y) {
        cfg.fail(
            "obstacles.velocity_x",
            format("obstacle %zu would reach (%g, %g m) at the end of the run, within a cell of the domain's "
                   "sides (moving discs do not cross sides yet)",
                   n, xe, ye));
      }
    }
    ob.discs.push_back({{x[n] / units.h, y[n] / units.h, ratio * r[n] / units.h},
                        units.velocity_to_lattice(vx[n]),
                        units.velocity_to_lattice(vy[n]),
                        w[n] * units.dt});
    ob.moving.push_back(moves);
    ob.radius_m.push_back(r[n]);
  }
  return ob;
}

run::Stage install_obstacles(const Config& cfg, const Obstacles& ob, lbm::Fluid& fluid, double tau,
                             std::shared_ptr<std::vector<coupling::SolidDisc>> positions) {
  if (ob.discs.empty()) return {};
  const MPI_Comm comm = fluid.decomposition().comm();
  auto coverage = std::make_shared<coupling::Coverage>(ob.discs, ob.moving, fluid.decomposition().box(),
                                                       fluid.grid(), ob.weighting, tau);
  std::int64_t dropped = 0;
  auto cells = coverage->cells(ob.discs, &dropped);
  std::int64_t total = 0;
  MPI_Allreduce(&dropped, &total, 1, MPI_INT64_T, MPI_SUM, comm);
  if (total > 0) {
    core::warn_root(format("%lld cell shares dropped: more than %d obstacles overlap one cell",
                           static_cast<long long>(total), lbm::SolidCell::kSlots));
  }
  int bad = 0;
  try {
    fluid.set_solid_cells(std::move(cells));
  } catch (const std::invalid_argument&) {
    bad = 1;
  }
  int any_bad = 0;
  MPI_Allreduce(&bad, &any_bad, 1, MPI_INT, MPI_MAX, comm);
  if (any_bad) cfg.fail("obstacles.x", "an obstacle covers a cell of a pressure or velocity boundary");
  if (positions) *positions = ob.discs;

  bool any_moving = false;
  for (bool m : ob.moving) any_moving = any_moving || m;
  if (ob.grow_steps > 0) {
    if (any_moving) cfg.fail("obstacles.grow_time", "growing discs cannot move as well (not supported yet)");
    // Growing discs: everything is re-covered until the full size is reached (fixed discs included), then
    // the full-size coverage computed above is put back.
    const std::int64_t n = ob.grow_steps;
    const std::vector<coupling::SolidDisc> full = ob.discs;
    const parallel::Box box = fluid.decomposition().box();
    const lbm::LocalGrid grid = fluid.grid();
    const coupling::Weighting w = ob.weighting;
    lbm::Fluid* f = &fluid;
    auto scaled = [=](std::int64_t step) {
      const double s =
          0.5 * (1.0 - std::cos(std::numbers::pi * static_cast<double>(step - 1) / static_cast<double>(n)));
      std::vector<coupling::SolidDisc> d = full;
      for (auto& disc : d) disc.disc.r *= s;
      return d;
    };
    fluid.set_solid_cells(coupling::cover(scaled(1), box, grid, w, tau));
    return {"coupling_grow", run::Stage::Kind::kOther, [=](std::int64_t step, double) {
              if (step <= n) {
                f->set_solid_cells(coupling::cover(scaled(step), box, grid, w, tau));
              } else if (step == n + 1) {
                f->set_solid_cells(coverage->cells(full));
              }
            }};
  }
  if (!any_moving) return {};
  // Before step n (which advances t_{n-1} to t_n) the discs sit at x0 + u t_{n-1}. The paths keep a cell
  // away from open sides (read_obstacles), so no Zou-He node is ever covered.
  auto state = positions ? positions : std::make_shared<std::vector<coupling::SolidDisc>>(ob.discs);
  const std::vector<coupling::SolidDisc> start = ob.discs;
  lbm::Fluid* f = &fluid;
  return {"coupling", run::Stage::Kind::kCompute, [=](std::int64_t step, double) {
            const double t = static_cast<double>(step - 1);  // lattice time at the start of the step
            for (std::size_t d = 0; d < start.size(); ++d) {
              (*state)[d] = start[d];
              (*state)[d].disc.x += start[d].ux * t;
              (*state)[d].disc.y += start[d].uy * t;
            }
            f->set_solid_cells(coverage->cells(*state));
          }};
}

analysis::CylinderParams read_cylinder(const Config& cfg, const Obstacles& ob) {
  if (ob.discs.empty()) cfg.fail("analysis.type", "cylinder needs an obstacle (obstacles.x, .y, .radius)");
  analysis::CylinderParams in;
  in.disc = ob.discs[0];
  in.diameter = 2.0 * ob.radius_m[0];
  in.reference_velocity = cfg.real("analysis.reference_velocity");
  in.viscosity = cfg.real("fluid.viscosity");
  in.probes = cfg.given("analysis.probe_front_x");
  if (in.probes) {
    in.front_x = cfg.real("analysis.probe_front_x");
    in.front_y = cfg.real("analysis.probe_front_y");
    in.back_x = cfg.real("analysis.probe_back_x");
    in.back_y = cfg.real("analysis.probe_back_y");
  }
  return in;
}

}  // namespace bplbm::scenes

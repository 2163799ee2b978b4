#include "bplbm/scenes/coupled.hpp"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "alternatives.hpp"
#include "bplbm/analysis/settling.hpp"
#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"
#include "bplbm/run/dem_state_io.hpp"
#include "bplbm/run/particle_output.hpp"

namespace bplbm::scenes {

using core::Config;
using core::format;

CoupledSetup read_coupled(const Config& cfg, const core::Units& units, double tau, double length_x,
                          double length_y, const lbm::SideSpecs& sides, MPI_Comm comm) {
  CoupledSetup s;
  // The DEM's walls: a box on the lattice's sides (all four: moving discs cross no periodic side), or
  // walls.box inside the domain; the outlet side has a gap along its open segment.
  double b[4] = {0.0, 0.0, length_x, length_y};
  if (cfg.given("walls.box")) {
    const std::vector<double> v = detail::fixed_list(cfg, "walls.box", 4);
    if (!(v[0] >= 0.0 && v[1] >= 0.0 && v[2] <= length_x && v[3] <= length_y && v[2] > v[0] && v[3] > v[1]))
      cfg.fail("walls.box", format("must lie inside the domain [0, 0, %g, %g] with x_min < x_max and y_min < "
                                   "y_max",
                                   length_x, length_y));
    for (int k = 0; k < 4; ++k) b[k] = v[k];
  }
  const std::string outlet = cfg.string("coupling.outlet");
  int outlet_side = -1;
  for (int k = 0; k < 4; ++k)
    if (outlet == lbm::side_name(static_cast<lbm::Side>(k))) outlet_side = k;
  std::vector<dem::Wall> walls = dem::box_walls(b[0], b[1], b[2], b[3]);
  if (outlet_side >= 0) {
    const int k = outlet_side;
    const lbm::SideSpec& sp = sides[k];
    if (sp.type == lbm::SideType::kWall || sp.type == lbm::SideType::kPeriodic)
      cfg.fail("coupling.outlet", format("the %s side has no open segment (boundary.%s.type is %s)",
                                         outlet.c_str(), outlet.c_str(), lbm::side_type_name(sp.type)));
    const double g0 = static_cast<double>(sp.segment_begin) * units.h,
                 g1 = static_cast<double>(sp.segment_end) * units.h;
    const bool vertical = k < 2;
    const double lo = vertical ? b[1] : b[0], hi = vertical ? b[3] : b[2];
    const double across = k == 0 ? b[0] : k == 1 ? b[2] : k == 2 ? b[1] : b[3];  // the side's line
    auto at = [&](double t) { return vertical ? dem::Vec2{across, t} : dem::Vec2{t, across}; };
    // The side's line becomes the segments beside the gap, in its place in the list.
    std::vector<dem::Wall> pieces;
    if (g0 > lo) pieces.push_back(dem::Wall::segment(at(lo), at(std::min(g0, hi))));
    if (g1 < hi) pieces.push_back(dem::Wall::segment(at(std::max(g1, lo)), at(hi)));
    walls.erase(walls.begin() + k);
    walls.insert(walls.begin() + k, pieces.begin(), pieces.end());
    const double side_at = k == 0 ? 0.0 : k == 1 ? length_x : k == 2 ? 0.0 : length_y;
    s.outlet.active = true;
    s.outlet.a = vertical ? dem::Vec2{side_at, g0} : dem::Vec2{g0, side_at};
    s.outlet.b = vertical ? dem::Vec2{side_at, g1} : dem::Vec2{g1, side_at};
    s.outlet.margin = 1.5 * units.h;
    s.derived.push_back(
        format("particle outlet: the %s side's open segment from %g to %g m (DEM wall gap); a "
               "particle within 1.5 cells of it (hydraulic radius) is removed",
               outlet.c_str(), g0, g1));
  }
  s.dem = build_dem_system(cfg, &walls, cfg.real("fluid.density"), comm);
  const dem::ParticleStore& p = s.dem.system->particles();
  const double ratio = cfg.real("coupling.hydraulic_radius_ratio");
  double smallest = p.max_radius();
  // Centres inside; a disc may press on a side (a packing made to touch its box) by up to the overlap the
  // stability guard allows.
  if (cfg.string("dem.parallel") != "replicated")
    cfg.fail("dem.parallel", "coupled scenes run the DEM replicated so far (decomposed: DEM-only scenes)");
  const double allowed = cfg.real("dem.max_overlap");
  const char* key = cfg.string("particles.generator") == "list" ? "particles.x" : "particles.generator";
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double gap = std::min({p.x[i] - b[0], b[2] - p.x[i], p.y[i] - b[1], b[3] - p.y[i]});
    if (gap <= 0.0 || p.radius[i] - gap > allowed * p.radius[i]) {
      cfg.fail(key, format("particle %lld (centre %g, %g m, radius %g m) does not lie inside the DEM walls "
                           "(overlap with a side above dem.max_overlap = %g of its radius)",
                           static_cast<long long>(p.id[i]), p.x[i], p.y[i], p.radius[i], allowed));
    }
    smallest = std::min(smallest, p.radius[i]);
  }
  s.params.hydraulic_radius_ratio = ratio;
  s.params.weighting = coupling::weighting_from_name(cfg.string("coupling.weighting"));
  s.params.tau = tau;
  s.params.max_overlap_ratio = allowed;
  s.params.cover_tolerance = cfg.real("coupling.cover_tolerance");
  s.params.interior_equilibrium = coupling::interior_rule_from_name(cfg.string("coupling.interior")) ==
                                  coupling::InteriorRule::kEquilibrium;
  s.params.substeps = static_cast<int>(std::max(1.0, std::ceil(units.dt / s.dem.dt - 1e-9)));
  s.derived.insert(s.derived.begin(), s.dem.derived.begin(), s.dem.derived.end());
  s.warnings = s.dem.warnings;
  s.derived.push_back(format(
      "coupled DEM: %d sub-steps per lattice step, dt_dem = %.6g s (%.4g of critical); "
      "gravity (1 - rho_f / rho_s) g",
      s.params.substeps, units.dt / s.params.substeps, units.dt / s.params.substeps / s.dem.dt_critical));
  const double cells = 2.0 * ratio * smallest / units.h;
  s.derived.push_back(
      format("moving particles = %zu, cells per smallest hydraulic diameter = %.4g, weighting %s", p.size(),
             cells, coupling::weighting_name(s.params.weighting)));
  if (cells < 10.0)
    s.warnings.push_back(format("only %.3g cells per smallest hydraulic diameter (< 10)", cells));
  return s;
}

CoupledParticles install_particles(const Config& cfg, CoupledSetup setup, lbm::Fluid& fluid,
                                   const core::Units& units) {
  CoupledParticles cp;
  write_prepared_sample(setup.dem, fluid.decomposition().comm());
  cp.system = std::shared_ptr<dem::DemSystem>(std::move(setup.dem.system));
  int bad = 0;
  try {
    cp.coupling = std::make_shared<coupling::ParticleCoupling>(fluid, *cp.system, units, setup.params);
  } catch (const std::invalid_argument&) {
    bad = 1;
  }
  int any_bad = 0;
  MPI_Allreduce(&bad, &any_bad, 1, MPI_INT, MPI_MAX, fluid.decomposition().comm());
  if (any_bad) cfg.fail("particles.x", "a particle covers a cell of a pressure or velocity boundary");
  auto c = cp.coupling;
  // A restart may bring fewer particles than the scene was built with (the outlet removed some).
  cp.after_restart.push_back(
      {"coupling_restart", run::Stage::Kind::kOther, [c](std::int64_t, double) { c->particles_changed(); }});
  if (setup.outlet.active) {
    const Outlet o = setup.outlet;
    const double ratio = setup.params.hydraulic_radius_ratio;
    auto log = std::make_shared<OutletLog>();
    cp.outlet_log = log;
    const std::shared_ptr<dem::DemSystem> sys = cp.system;
    cp.outlet = [=](std::int64_t, double) {
      log->last_ids.clear();
      log->last_masses.clear();
      const dem::ParticleStore& p = sys->particles();
      const dem::Vec2 e = o.b - o.a;
      for (std::size_t i = 0; i < p.size(); ++i) {
        const dem::Vec2 x{p.x[i], p.y[i]};
        const double t = std::clamp(dem::dot(x - o.a, e) / dem::norm2(e), 0.0, 1.0);
        if (dem::norm(x - (o.a + t * e)) < ratio * p.radius[i] + o.margin) {
          log->last_ids.push_back(p.id[i]);
          log->last_masses.push_back(p.mass[i]);
        }
      }
      if (log->last_ids.empty()) return;
      sys->remove_particles(log->last_ids);
      log->removed += static_cast<std::int64_t>(log->last_ids.size());
      c->particles_changed();
    };
    // The count removed so far, for the particle-count guard of a restarted run (with any analysis).
    cp.state.push_back({"outlet",
                        [log] {
                          io::ArrayGroup g;
                          g.int_scalars = {{"removed", log->removed}};
                          return g;
                        },
                        [log](const io::ArrayGroup& g) { log->removed = g.int_scalar("removed"); }});
  }
  cp.state.push_back(run::dem_state_part(cp.system));
  // With coupling.cover_tolerance > 0 a grain's fractions depend on where it was when they were last
  // computed: the checkpoint keeps those positions (by particle id), and a restart recomputes them there.
  {
    const std::shared_ptr<dem::DemSystem> sys = cp.system;
    cp.state.push_back({"coverage",
                        [c, sys]() {
                          io::ArrayGroup g;
                          const dem::ParticleStore& p = sys->particles();
                          g.ints["id"] = std::vector<std::int64_t>(p.id.begin(), p.id.end());
                          g.reals["xyr"] = c->coverage_positions();  // x, y, r per particle (lattice units)
                          return g;
                        },
                        [c, sys](const io::ArrayGroup& g) {
                          const dem::ParticleStore& p = sys->particles();
                          const std::vector<std::int64_t>& id = g.integer("id");
                          std::vector<double> xyr = g.real("xyr");
                          if (id.size() != p.size() || xyr.size() != 3 * p.size() ||
                              !std::equal(id.begin(), id.end(), p.id.begin()))
                            throw std::invalid_argument(
                                g.where + ": the particles differ from the checkpoint's DEM state");
                          c->restore_coverage(std::move(xyr));
                        }});
  }
  // Particles with every field output (same step numbers), bond_breaks.csv kept current.
  auto output = std::make_shared<run::ParticleOutput>(cfg.string("output.dir"), fluid.decomposition().comm());
  const std::shared_ptr<const dem::DemSystem> system = cp.system;
  cp.at_output.push_back({"particle_output", run::Stage::Kind::kOther, [=](std::int64_t step, double t) {
                            output->write(*system, step, t);
                            output->write_breaks(*system);
                          }});
  cp.after_restart.push_back({"particle_output_restart", run::Stage::Kind::kOther,
                              [=](std::int64_t, double t) { output->continue_after_restart(t); }});
  return cp;
}

run::Analysis settling_analysis(const Config& cfg, const CoupledParticles& cp) {
  if (cp.system->particles().size() < 1) cfg.fail("analysis.type", "settling needs a particle");
  const analysis::SettlingParams params{cfg.real("fluid.viscosity"),
                                        cfg.real("particles.density") / cfg.real("fluid.density")};
  return analysis::settling(cp.system, cp.coupling, params);
}

}  // namespace bplbm::scenes

#include "bplbm/scenes/coupled.hpp"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "alternatives.hpp"
#include "bplbm/analysis/settling.hpp"
#include "bplbm/core/agree.hpp"
#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"
#include "bplbm/dem/particle_exchange.hpp"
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
  s.decomposed = cfg.string("dem.parallel") == "decomposed";
  if (const std::string a = cfg.string("analysis.type"); s.decomposed && a != "none" && a != "wellbore")
    cfg.fail("dem.parallel", "analysis.type '" + a +
                                 "' needs the DEM replicated (decomposed: analysis none "
                                 "or wellbore)");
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
  const MPI_Comm comm = fluid.decomposition().comm();
  write_prepared_sample(setup.dem, comm);
  cp.system = std::shared_ptr<dem::DemSystem>(std::move(setup.dem.system));
  cp.initial_particles = cp.system->particles().size();
  const bool decomposed = setup.decomposed;
  if (decomposed) {
    // The lattice's boxes; ghosts reach as far as the DEM's interactions and the coverage of a disc that
    // moves up to half the skin between rebuilds (hydraulic radius + 2 cells + the fractions' tolerance).
    const dem::DemSystem& sys = *cp.system;
    const double cover_reach = setup.params.hydraulic_radius_ratio * sys.particles().max_radius() +
                               (2.0 + setup.params.cover_tolerance) * units.h + sys.params().skin;
    const double reach = std::max(dem::interaction_reach(sys), cover_reach);
    cp.exchange = std::make_shared<dem::ParticleExchange>(
        comm, dem::RankGrid::from_decomposition(fluid.decomposition(), 0.0, 0.0, units.h), reach);
    const dem::RankGrid& g = cp.exchange->grid();
    setup.derived.push_back(
        format("DEM decomposed over the lattice's %d x %d boxes (owner of the centre, "
               "ghosts within %.4g m = %.3g cells; rank 0 gathers for output)",
               g.columns(), g.rows(), reach, reach / units.h));
  }
  int bad = 0;
  try {
    cp.coupling =
        std::make_shared<coupling::ParticleCoupling>(fluid, *cp.system, units, setup.params, cp.exchange);
  } catch (const std::invalid_argument&) {
    bad = 1;
  }
  int any_bad = 0;
  MPI_Allreduce(&bad, &any_bad, 1, MPI_INT, MPI_MAX, comm);
  if (any_bad) cfg.fail("particles.x", "a particle covers a cell of a pressure or velocity boundary");
  auto c = cp.coupling;
  const std::shared_ptr<dem::ParticleExchange> ex = cp.exchange;
  if (ex) {
    const std::shared_ptr<dem::DemSystem> sys = cp.system;
    cp.spread = [ex, sys, c] {
      ex->distribute(*sys, false);
      c->particles_changed();
    };
  }
  // A restart may bring fewer particles than the scene was built with (the outlet removed some).
  cp.after_restart.push_back(
      {"coupling_restart", run::Stage::Kind::kOther, [c](std::int64_t, double) { c->particles_changed(); }});
  if (setup.outlet.active) {
    const Outlet o = setup.outlet;
    const double ratio = setup.params.hydraulic_radius_ratio;
    auto log = std::make_shared<OutletLog>();
    cp.outlet_log = log;
    const std::shared_ptr<dem::DemSystem> sys = cp.system;
    auto gone = std::make_shared<std::vector<std::int64_t>>();
    if (ex) c->defer_step_agreement();
    cp.outlet = [=](std::int64_t, double) {
      // Every rank removes the particles it holds at the outlet, ghosts too (their positions are their
      // owners'), so that no bond is left to a particle gone; each counts those it owned.
      log->last_ids.clear();
      log->last_masses.clear();
      log->last_flags.clear();
      gone->clear();
      const dem::ParticleStore& p = sys->particles();
      const dem::Vec2 e = o.b - o.a;
      for (std::size_t i = 0; i < p.size(); ++i) {
        const dem::Vec2 x{p.x[i], p.y[i]};
        const double t = std::clamp(dem::dot(x - o.a, e) / dem::norm2(e), 0.0, 1.0);
        if (dem::norm(x - (o.a + t * e)) < ratio * p.radius[i] + o.margin) {
          gone->push_back(p.id[i]);
          if (p.is_ghost(i)) continue;
          log->last_ids.push_back(p.id[i]);
          log->last_masses.push_back(p.mass[i]);
          log->last_flags.push_back(p.flags[i]);
        }
      }
      // Bit 0: some rank removes particles; bit 1: some rank's DEM step ended unstable (the coupling's
      // end-of-step checks ride on this reduction: ParticleCoupling::defer_step_agreement()). Positions that
      // are not finite fail the test above: nothing has been removed yet.
      const std::string error = c->take_step_error();
      int flags = (gone->empty() ? 0 : 1) | (error.empty() ? 0 : 2);
      if (ex) MPI_Allreduce(MPI_IN_PLACE, &flags, 1, MPI_INT, MPI_BOR, comm);
      if ((flags & 2) != 0) throw core::UnstableError(core::first_error(comm, error));
      if ((flags & 1) == 0) return;
      if (ex) ex->finish_refresh();  // into the ghosts' places before they change
      sys->remove_particles(*gone);
      log->removed += static_cast<std::int64_t>(log->last_ids.size());
      if (ex) ex->rebuild(*sys);
      c->particles_changed();
    };
    // The count removed so far (all ranks'), for the particle-count guard of a restarted run.
    cp.state.push_back({"outlet",
                        [log, comm, decomposed] {
                          io::ArrayGroup g;
                          g.int_scalars = {{"removed", log->total_removed(comm, decomposed)}};
                          return g;
                        },
                        [log, decomposed](const io::ArrayGroup& g) {
                          log->removed = !decomposed || core::is_root() ? g.int_scalar("removed") : 0;
                        }});
  }
  if (ex) {
    // The whole state from every rank (rank 0's copy is written); a restart reads it on every rank and
    // spreads it again, on any rank count.
    const std::shared_ptr<dem::DemSystem> sys = cp.system;
    cp.state.push_back({"dem", [sys, comm] { return run::dem_state_group(dem::gather_state(*sys, comm)); },
                        [sys, ex](const io::ArrayGroup& g) {
                          sys->restore(run::dem_state_from_group(g));
                          ex->distribute(*sys, true);
                        }});
  } else {
    cp.state.push_back(run::dem_state_part(cp.system));
  }
  // With coupling.cover_tolerance > 0 a grain's fractions depend on where it was when they were last
  // computed: the checkpoint keeps those positions (by particle id), and a restart recomputes them there.
  {
    const std::shared_ptr<dem::DemSystem> sys = cp.system;
    cp.state.push_back(
        {"coverage",
         [c, sys, comm, ex]() {
           io::ArrayGroup g;
           const dem::ParticleStore& p = sys->particles();
           std::vector<double> owned = c->coverage_positions();
           std::vector<std::int64_t> ids = p.id;
           if (ex) dem::gather_owned_rows(*sys, std::vector<double>(owned), 3, comm, ids, owned);
           g.ints["id"] = std::move(ids);
           g.reals["xyr"] = std::move(owned);  // x, y, r per particle (lattice units)
           return g;
         },
         [c, sys, ex](const io::ArrayGroup& g) {
           const dem::ParticleStore& p = sys->particles();
           const std::vector<std::int64_t>& id = g.integer("id");
           const std::vector<double>& xyr = g.real("xyr");
           if (xyr.size() != 3 * id.size() ||
               (!ex && (id.size() != p.size() || !std::equal(id.begin(), id.end(), p.id.begin()))))
             throw std::invalid_argument(g.where + ": the particles differ from the checkpoint's DEM state");
           c->restore_coverage(id, xyr);
         }});
  }
  // Particles with every field output (same step numbers), bond_breaks.csv kept current; decomposed, from
  // the whole state gathered on rank 0.
  auto output = std::make_shared<run::ParticleOutput>(cfg.string("output.dir"), comm);
  const std::shared_ptr<const dem::DemSystem> system = cp.system;
  cp.at_output.push_back({"particle_output", run::Stage::Kind::kOther, [=](std::int64_t step, double t) {
                            const std::unique_ptr<dem::DemSystem> all =
                                ex ? dem::gather_system(*system, comm) : nullptr;
                            const dem::DemSystem& view = all ? *all : *system;
                            output->write(view, step, t);
                            output->write_breaks(view);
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

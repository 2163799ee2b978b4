#include "bplbm/scenes/scene.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>
#include <optional>

#include "alternatives.hpp"
#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"
#include "bplbm/scenes/coupled.hpp"
#include "bplbm/scenes/obstacles.hpp"
#include "bplbm/scenes/schema.hpp"
#include "bplbm/scenes/wellbore.hpp"

namespace bplbm::scenes {
namespace {

using core::Config;
using core::format;

using detail::pick_alternative;

lbm::SideType side_type(const std::string& name) {
  if (name == "periodic") return lbm::SideType::kPeriodic;
  if (name == "wall") return lbm::SideType::kWall;
  if (name == "pressure") return lbm::SideType::kPressure;
  if (name == "velocity") return lbm::SideType::kVelocity;
  if (name == "parabolic") return lbm::SideType::kParabolic;
  return lbm::SideType::kOutflow;
}

struct Geometry {
  std::int64_t nx, ny;
  double h, lx, ly;
};

struct SideInput {
  lbm::SideSpec spec;
  double pressure_pa = 0.0;         // pressure side: the pressure held at the end of the run
  std::vector<double> schedule_pa;  // pressure side: its schedule (empty: constant)
  /// Every pressure the side holds during the run.
  std::vector<double> pressures() const {
    return schedule_pa.empty() ? std::vector<double>{pressure_pa} : schedule_pa;
  }
  double speed_m_s = 0.0;
};

SideInput read_side(const Config& cfg, lbm::Side side, const Geometry& geo, const core::Units& units) {
  const std::string p = std::string("boundary.") + lbm::side_name(side) + ".";
  const std::string type_name = cfg.string(p + "type");
  SideInput in;
  in.spec.type = side_type(type_name);
  const std::string reason = p + "type is '" + type_name + "'";
  for (const char* key : {"pressure", "pressure_schedule", "pressure_scheme", "velocity_x", "velocity_y",
                          "velocity_max", "from", "to"}) {
    cfg.explain_unused(p + key, reason);
  }
  const bool open = in.spec.type != lbm::SideType::kPeriodic && in.spec.type != lbm::SideType::kWall;
  if (!open) return in;

  // Segment: the cells whose centres lie in [from, to].
  const bool along_y = side == lbm::Side::kLeft || side == lbm::Side::kRight;
  const double length = along_y ? geo.ly : geo.lx;
  const std::int64_t cells = along_y ? geo.ny : geo.nx;
  const double from = cfg.given(p + "from") ? cfg.real(p + "from") : 0.0;
  const double to = cfg.given(p + "to") ? cfg.real(p + "to") : length;
  if (from >= to) cfg.fail(p + "to", format("must be greater than %sfrom (%g m)", p.c_str(), from));
  if (to > length * (1.0 + 1e-12)) cfg.fail(p + "to", format("lies beyond the side's length %g m", length));
  in.spec.segment_begin = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::ceil(from / geo.h - 0.5)));
  in.spec.segment_end =
      std::min<std::int64_t>(cells, static_cast<std::int64_t>(std::floor(to / geo.h - 0.5)) + 1);
  if (in.spec.segment_end <= in.spec.segment_begin) {
    cfg.fail(p + "to", format("the segment [%g, %g] m contains no cell centre (h = %g m)", from, to, geo.h));
  }

  if (in.spec.type == lbm::SideType::kPressure)
    in.spec.equilibrium = cfg.string(p + "pressure_scheme") == "equilibrium";
  switch (in.spec.type) {
    case lbm::SideType::kPressure:
      if (cfg.given(p + "pressure_schedule")) {
        cfg.explain_unused(p + "pressure", p + "pressure_schedule is given");
        in.schedule_pa = cfg.real_list(p + "pressure_schedule");
        if (in.schedule_pa.empty()) cfg.fail(p + "pressure_schedule", "needs at least one pressure");
        for (double v : in.schedule_pa) {
          if (units.density_from_gauge_pressure(v) <= 0.0)
            cfg.fail(p + "pressure_schedule", format("%g Pa gives a non-positive lattice density", v));
        }
        in.pressure_pa = in.schedule_pa.back();
        in.spec.density = units.density_from_gauge_pressure(in.schedule_pa.front());
        break;
      }
      in.pressure_pa = cfg.real(p + "pressure");
      in.spec.density = units.density_from_gauge_pressure(in.pressure_pa);
      if (in.spec.density <= 0.0) cfg.fail(p + "pressure", "gives a non-positive lattice density");
      break;
    case lbm::SideType::kVelocity: {
      const double vx = cfg.real(p + "velocity_x"), vy = cfg.real(p + "velocity_y");
      in.spec.velocity_x = units.velocity_to_lattice(vx);
      in.spec.velocity_y = units.velocity_to_lattice(vy);
      in.speed_m_s = std::hypot(vx, vy);
      break;
    }
    case lbm::SideType::kParabolic:
      in.speed_m_s = cfg.real(p + "velocity_max");
      in.spec.velocity_max = units.velocity_to_lattice(in.speed_m_s);
      break;
    default:
      break;
  }
  return in;
}

lbm::CollisionModel read_collision(const Config& cfg, double tau) {
  const std::string name = cfg.string("fluid.collision");
  const std::string reason = "fluid.collision is '" + name + "'";
  for (const char* key : {"fluid.trt_magic", "fluid.mrt_s_e", "fluid.mrt_s_eps", "fluid.mrt_s_q"}) {
    cfg.explain_unused(key, reason);
  }
  if (name == "bgk") return lbm::Bgk{1.0 / tau};
  const double magic = cfg.real("fluid.trt_magic");
  const lbm::Trt trt = lbm::Trt::from_tau(tau, magic);
  if (name == "trt") return trt;
  // s_q: given; else from a given magic parameter (walls half-way for any viscosity); else 1.2. Measured on
  // inputs/paper-cylinder.cfg (tau = 0.5001): the magic rule (s_q -> 0) blows up within 0.01 s, Lallemand &
  // Luo's 1.9 completes with a noisy wake (cd 13.7), 1.2 gives a clean one (cd 2.83, St 0.239).
  if (cfg.given("fluid.mrt_s_q") && cfg.given("fluid.trt_magic")) {
    cfg.fail("fluid.trt_magic", "give either fluid.trt_magic or fluid.mrt_s_q for MRT, not both");
  }
  const double s_q = cfg.given("fluid.mrt_s_q")     ? cfg.real("fluid.mrt_s_q")
                     : cfg.given("fluid.trt_magic") ? trt.omega_minus
                                                    : 1.2;
  return lbm::Mrt{cfg.real("fluid.mrt_s_e"), cfg.real("fluid.mrt_s_eps"), s_q, 1.0 / tau};
}

/// Reduces a sum over ranks.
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

/// The pressure [Pa] a scheduled side holds over the step starting at t: stage k = floor(t / interval)
/// (the last kept), reached linearly over `ramp` [s] from the stage before (gauge 0 before the first).
double held_pressure(const std::vector<double>& pascals, double interval, double ramp, double t) {
  const double k = std::floor(t / interval * (1.0 + 1e-12));
  const std::size_t stage =
      static_cast<std::size_t>(std::min<double>(k, static_cast<double>(pascals.size() - 1)));
  const double into = t - static_cast<double>(stage) * interval;
  if (ramp <= 0.0 || into >= ramp || static_cast<double>(stage) < k) return pascals[stage];
  const double before = stage == 0 ? 0.0 : pascals[stage - 1];
  return before + (pascals[stage] - before) * std::max(0.0, into) / ramp;
}

}  // namespace

Scene build_scene(const Config& cfg, MPI_Comm comm) {
  Scene scene;
  // Keys that only DEM scenes read; and the keys every fluid scene needs (declared optional in the schema
  // because DEM scenes have no lattice), all reported at once.
  // Coupled scenes (moving particles) read the DEM's sections too, and take the DEM walls from the sides.
  const bool coupled = cfg.string("scene.type") == "coupled";
  static constexpr const char* kDemSections[] = {"particles.", "contact.", "bond.",
                                                 "dem.",       "walls.",   "preparation."};
  if (coupled) {
    for (const char* key : {"walls.cavity", "walls.cavity_shrink"})
      cfg.explain_unused(key,
                         "scene.type is 'coupled' (a cavity constraint belongs to the preparation, "
                         "preparation.type = \"consolidate\")");
  } else {
    detail::explain_unused_sections(cfg, input_schema(), kDemSections, "scene.type is 'fluid'");
  }
  {
    std::string missing;
    for (const char* key :
         {"domain.nx", "domain.ny", "domain.length_x", "domain.length_y", "fluid.viscosity",
          "boundary.left.type", "boundary.right.type", "boundary.bottom.type", "boundary.top.type"}) {
      if (!cfg.given(key)) {
        missing += std::string(missing.empty() ? "" : "\n") + cfg.filename() + ": key '" + key +
                   "': required but not given (set it in the file or with --set)";
      }
    }
    if (!missing.empty()) throw core::InputError(missing);
  }
  // Geometry: square cells, h = length / cells.
  Geometry geo{cfg.integer("domain.nx"), cfg.integer("domain.ny"), 0.0, cfg.real("domain.length_x"),
               cfg.real("domain.length_y")};
  geo.h = geo.lx / static_cast<double>(geo.nx);
  const double hy = geo.ly / static_cast<double>(geo.ny);
  if (std::abs(hy - geo.h) > 1e-9 * geo.h) {
    cfg.fail("domain.ny",
             format("cells must be square: length_y / ny = %.9g m but length_x / nx = %.9g m", hy, geo.h));
  }

  // Time step and relaxation time.
  const double nu = cfg.real("fluid.viscosity");
  const double rho0 = cfg.real("fluid.density");
  double tau, dt;
  if (pick_alternative(cfg, "fluid.tau", "time.dt") == "fluid.tau") {
    tau = cfg.real("fluid.tau");
    dt = core::Units::dt_from_tau(tau, nu, geo.h);
  } else {
    dt = cfg.real("time.dt");
    tau = 0.5 + 3.0 * nu * dt / (geo.h * geo.h);
  }
  scene.units = core::Units{geo.h, dt, rho0};
  const core::Units& units = scene.units;
  const double cs2 = units.cs2_si();
  const double h = geo.h;

  lbm::FluidParams params;
  params.collision = read_collision(cfg, tau);
  const double ax = cfg.real("fluid.acceleration_x"), ay = cfg.real("fluid.acceleration_y");
  params.force_x = units.acceleration_to_lattice(ax);  // force density rho a with rho = 1 (lattice)
  params.force_y = units.acceleration_to_lattice(ay);

  // Boundaries.
  lbm::SideSpecs sides;
  std::array<SideInput, 4> side_in;
  for (int s = 0; s < 4; ++s) {
    side_in[s] = read_side(cfg, static_cast<lbm::Side>(s), geo, units);
    sides[s] = side_in[s].spec;
  }
  const bool px = sides[0].type == lbm::SideType::kPeriodic, py = sides[2].type == lbm::SideType::kPeriodic;
  const bool walls_y = sides[2].type == lbm::SideType::kWall && sides[3].type == lbm::SideType::kWall;
  if (px != (sides[1].type == lbm::SideType::kPeriodic)) {
    cfg.fail(sides[0].type == lbm::SideType::kPeriodic ? "boundary.right.type" : "boundary.left.type",
             "left and right must both be periodic or neither");
  }
  if (py != (sides[3].type == lbm::SideType::kPeriodic)) {
    cfg.fail(sides[2].type == lbm::SideType::kPeriodic ? "boundary.top.type" : "boundary.bottom.type",
             "bottom and top must both be periodic or neither");
  }

  // Zou–He nodes reconstruct from the raw populations and would ignore the half-force velocity shift of Guo
  // forcing: refuse the combination rather than give an inconsistent boundary.
  if (ax != 0.0 || ay != 0.0) {
    for (int s = 0; s < 4; ++s) {
      const lbm::SideType t = sides[s].type;
      if (t == lbm::SideType::kPressure || t == lbm::SideType::kVelocity || t == lbm::SideType::kParabolic) {
        cfg.fail(ax != 0.0 ? "fluid.acceleration_x" : "fluid.acceleration_y",
                 format("a body force together with a %s boundary (boundary.%s) is not supported yet",
                        lbm::side_type_name(t), lbm::side_name(static_cast<lbm::Side>(s))));
      }
    }
  }

  // Run settings.
  run::RunSettings& rs = scene.settings;
  detail::read_loop_settings(cfg, dt, rs);
  rs.max_lattice_velocity = cfg.real("run.max_lattice_velocity");

  // Initial state.
  const std::string init = cfg.string("initial.type");
  {
    const std::string reason = "initial.type is '" + init + "'";
    for (const char* key : {"initial.velocity_x", "initial.velocity_y", "initial.velocity",
                            "initial.pressure", "initial.radius", "initial.x", "initial.y"}) {
      cfg.explain_unused(key, reason);
    }
  }
  double expected_speed = 0.0;  // m/s, for the Mach number estimate
  double max_dp = 0.0;          // Pa, for the density variation estimate
  for (const SideInput& s : side_in) expected_speed = std::max(expected_speed, s.speed_m_s);
  for (int a = 0; a < 4; ++a) {
    for (int b = 0; b < 4; ++b) {
      if (sides[a].type == lbm::SideType::kPressure && sides[b].type == lbm::SideType::kPressure) {
        for (double pa : side_in[a].pressures())
          for (double pb : side_in[b].pressures()) max_dp = std::max(max_dp, std::abs(pa - pb));
      }
    }
    if (sides[a].type == lbm::SideType::kPressure)
      for (double pa : side_in[a].pressures()) max_dp = std::max(max_dp, std::abs(pa));
  }
  const double k_tg = 2.0 * std::numbers::pi / geo.lx;
  double u0 = 0.0, pulse_p = 0.0, pulse_r = 1.0, pulse_x = 0.0, pulse_y = 0.0, uix = 0.0, uiy = 0.0;
  if (init == "uniform") {
    uix = cfg.real("initial.velocity_x");
    uiy = cfg.real("initial.velocity_y");
    expected_speed = std::max(expected_speed, std::hypot(uix, uiy));
  } else if (init == "taylor-green") {
    if (!px || !py) cfg.fail("initial.type", "taylor-green needs all four sides periodic");
    if (std::abs(geo.lx - geo.ly) > 1e-12 * geo.lx)
      cfg.fail("initial.type", "taylor-green needs a square domain");
    u0 = cfg.real("initial.velocity");
    expected_speed = std::max(expected_speed, u0);
    max_dp = std::max(max_dp, 0.5 * rho0 * u0 * u0);
  } else if (init == "poiseuille") {
    if (!walls_y) cfg.fail("initial.type", "poiseuille needs wall bottom and top sides");
    u0 = cfg.real("initial.velocity");
    expected_speed = std::max(expected_speed, u0);
  } else if (init == "pulse") {
    pulse_p = cfg.real("initial.pressure");
    pulse_r = cfg.real("initial.radius");
    pulse_x = cfg.real("initial.x");
    pulse_y = cfg.real("initial.y");
    max_dp = std::max(max_dp, std::abs(pulse_p));
  }

  // Channel estimates for the Mach number: Poiseuille peak between walls, driven by force or pressure.
  // With moving particles the pores set the speed: the free-jet (Bernoulli) speed of the largest pressure
  // difference bounds it instead.
  if (coupled) {
    expected_speed = std::max(expected_speed, std::sqrt(2.0 * max_dp / rho0));
  } else if (walls_y) {
    expected_speed = std::max(expected_speed, std::abs(ax) * geo.ly * geo.ly / (8.0 * nu));
    double dp = 0.0;
    for (double pl : side_in[0].pressures())
      for (double pr : side_in[1].pressures()) dp = std::max(dp, std::abs(pl - pr));
    if (sides[0].type == lbm::SideType::kPressure && sides[1].type == lbm::SideType::kPressure) {
      expected_speed = std::max(expected_speed, dp / geo.lx * geo.ly * geo.ly / (8.0 * rho0 * nu));
    }
  }

  // Obstacles (fixed or prescribed-motion discs) or moving particles, and the analysis.
  std::optional<CoupledSetup> coupled_setup;
  Obstacles obstacles;
  if (coupled) {
    static constexpr const char* kObstacleSections[] = {"obstacles."};
    detail::explain_unused_sections(
        cfg, input_schema(), kObstacleSections,
        "scene.type is 'coupled' (obstacles together with particles: not supported yet)");
    for (int s = 0; s < 4; ++s) {
      if (sides[s].type == lbm::SideType::kPeriodic) {
        cfg.fail(std::string("boundary.") + lbm::side_name(static_cast<lbm::Side>(s)) + ".type",
                 "coupled scenes have no periodic sides (the DEM's walls lie on all four sides)");
      }
    }
    coupled_setup = read_coupled(cfg, units, tau, geo.lx, geo.ly, sides);
  } else {
    cfg.explain_unused("coupling.outlet", "scene.type is 'fluid' (no particles)");
    cfg.explain_unused("coupling.cover_tolerance", "scene.type is 'fluid' (no particles)");
    cfg.explain_unused("coupling.interior", "scene.type is 'fluid' (no particles)");
    cfg.explain_unused("coupling.hydraulic_radius_ratio",
                       "scene.type is 'fluid' (obstacles have their own ratio)");
    obstacles = read_obstacles(cfg, units, geo.lx, geo.ly, static_cast<double>(rs.end_step) * dt);
  }
  auto positions = std::make_shared<std::vector<coupling::SolidDisc>>(obstacles.discs);
  const std::string analysis = cfg.string("analysis.type");
  if (analysis != "cylinder") {
    for (const char* key : {"analysis.reference_velocity", "analysis.probe_front_x", "analysis.probe_front_y",
                            "analysis.probe_back_x", "analysis.probe_back_y"}) {
      cfg.explain_unused(key, "analysis.type is '" + analysis + "'");
    }
  }
  if (analysis == "wellbore" && !coupled) {
    cfg.fail("analysis.type", "'wellbore' is an analysis of coupled scenes (scene.type = \"coupled\")");
  }
  WellboreInput wellbore_in;
  if (analysis != "wellbore") {
    for (const char* key : {"analysis.cavity", "analysis.probe_a", "analysis.probe_b"})
      cfg.explain_unused(key, "analysis.type is '" + analysis + "'");
  } else {
    wellbore_in = read_wellbore_input(cfg);
  }
  if (analysis == "settling" && !coupled) {
    cfg.fail("analysis.type", "'settling' is an analysis of coupled scenes (scene.type = \"coupled\")");
  }
  if (analysis == "dem-collision" || analysis == "bond-tension") {
    cfg.fail("analysis.type", "'" + analysis + "' is an analysis of DEM scenes (scene.type = \"dem\")");
  }
  if (analysis == "cylinder") {
    scene.analysis = cylinder_analysis(cfg, obstacles, units, positions);
  } else if (analysis == "poiseuille") {
    if (!walls_y || !px)
      cfg.fail("analysis.type", "poiseuille needs periodic left/right and wall bottom/top sides");
    if (ax == 0.0) cfg.fail("fluid.acceleration_x", "poiseuille needs a non-zero body acceleration along x");
    if (init != "rest") cfg.fail("initial.type", "poiseuille starts from rest");
    // Exact: u(y) = a / (2 nu) y (H - y), walls half-way between the cell layers (lattice units).
    const double al = params.force_x, nul = (tau - 0.5) / 3.0, hl = static_cast<double>(geo.ny);
    scene.analysis.at_end = [=](const lbm::Fluid& f, double, io::Summary& summary) {
      const auto& box = f.decomposition().box();
      double err = 0.0, peak = 0.0;
      for (std::int64_t j = 0; j < box.ym; ++j) {
        const double y = static_cast<double>(box.ys + j) + 0.5;
        const double exact = al / (2.0 * nul) * y * (hl - y);
        peak = std::max(peak, std::abs(exact));
        for (std::int64_t i = 0; i < box.xm; ++i) {
          const lbm::Moments m = f.moments(i, j);
          err = std::max(err, std::hypot(m.ux - exact, m.uy));
        }
      }
      const MPI_Comm c = f.decomposition().comm();
      summary.set("error_linf_rel", max_all(err, c) / max_all(peak, c));
      summary.set("u_max_exact_m_s", units.velocity_to_si(max_all(peak, c)));
    };
  } else if (analysis == "channel") {
    if (!walls_y || sides[0].type != lbm::SideType::kPressure || sides[1].type != lbm::SideType::kPressure) {
      cfg.fail("analysis.type", "channel needs pressure left/right and wall bottom/top sides");
    }
    // Mid-channel profile against plane Poiseuille flow with the mean gradient between the pressure nodes,
    // which sit at the cell centres of the first and last columns (with a schedule: its last stage).
    const double grad =
        (side_in[0].pressure_pa - side_in[1].pressure_pa) / ((static_cast<double>(geo.nx) - 1.0) * h);
    const std::int64_t mid = geo.nx / 2;
    scene.analysis.at_end = [=](const lbm::Fluid& f, double, io::Summary& summary) {
      const auto& box = f.decomposition().box();
      double err = 0.0, peak = 0.0;
      if (mid >= box.xs && mid < box.xs + box.xm) {
        for (std::int64_t j = 0; j < box.ym; ++j) {
          const double y = (static_cast<double>(box.ys + j) + 0.5) * h;
          const double exact = grad / (2.0 * rho0 * nu) * y * (geo.ly - y);
          const lbm::Moments m = f.moments(mid - box.xs, j);
          peak = std::max(peak, std::abs(exact));
          err = std::max(err, std::hypot(units.velocity_to_si(m.ux) - exact, units.velocity_to_si(m.uy)));
        }
      }
      const MPI_Comm c = f.decomposition().comm();
      summary.set("error_linf_rel", max_all(err, c) / max_all(peak, c));
      summary.set("u_max_exact_m_s", max_all(peak, c));
    };
  } else if (analysis == "taylor-green") {
    if (init != "taylor-green")
      cfg.fail("analysis.type", "taylor-green needs initial.type = \"taylor-green\"");
    scene.analysis.at_end = [=](const lbm::Fluid& f, double time_s, io::Summary& summary) {
      const auto& box = f.decomposition().box();
      const double decay = u0 * std::exp(-2.0 * nu * k_tg * k_tg * time_s);
      double err2 = 0.0, ref2 = 0.0;
      for (std::int64_t j = 0; j < box.ym; ++j) {
        const double y = (static_cast<double>(box.ys + j) + 0.5) * h * k_tg;
        for (std::int64_t i = 0; i < box.xm; ++i) {
          const double x = (static_cast<double>(box.xs + i) + 0.5) * h * k_tg;
          const lbm::Moments m = f.moments(i, j);
          const double ux = -decay * std::cos(x) * std::sin(y), uy = decay * std::sin(x) * std::cos(y);
          const double dx = units.velocity_to_si(m.ux) - ux, dy = units.velocity_to_si(m.uy) - uy;
          err2 += dx * dx + dy * dy;
          ref2 += ux * ux + uy * uy;
        }
      }
      const MPI_Comm c = f.decomposition().comm();
      summary.set("error_l2_rel", std::sqrt(sum_all(err2, c) / sum_all(ref2, c)));
    };
  }

  // Derived quantities and safe-range warnings (SPEC §2, §5.5).
  const double nul = (tau - 0.5) / 3.0;
  const double ul = units.velocity_to_lattice(expected_speed);
  const double mach = ul * std::sqrt(3.0);
  const double drho = max_dp / (rho0 * cs2);
  auto& d = scene.derived;
  d.push_back(format("h = %.6g m", h));
  d.push_back(format("dt = %.6g s", dt));
  d.push_back(format("tau = %.8g (%s)", tau, lbm::collision_name(params.collision)));
  if (std::holds_alternative<lbm::Trt>(params.collision)) {
    d.push_back(format("tau_minus = %.8g (magic %.6g)",
                       1.0 / std::get<lbm::Trt>(params.collision).omega_minus, cfg.real("fluid.trt_magic")));
  }
  if (std::holds_alternative<lbm::Mrt>(params.collision)) {
    const auto& m = std::get<lbm::Mrt>(params.collision);
    d.push_back(
        format("mrt rates s_e = %.6g, s_eps = %.6g, s_q = %.6g, s_nu = %.6g", m.s_e, m.s_eps, m.s_q, m.s_nu));
  }
  d.push_back(format("lattice viscosity = %.6g", nul));
  d.push_back(format("speed of sound = %.6g m/s", std::sqrt(cs2)));
  d.push_back(
      format("expected max velocity = %.6g m/s = %.6g lattice, Mach = %.4g", expected_speed, ul, mach));
  d.push_back(format("density variation from pressure differences = %.4g %%", 100.0 * drho));
  d.push_back(format("body force (lattice) = (%.6g, %.6g)", params.force_x, params.force_y));
  if (!obstacles.discs.empty()) {
    double smallest = obstacles.discs[0].disc.r;
    for (const auto& o : obstacles.discs) smallest = std::min(smallest, o.disc.r);
    d.push_back(format("obstacles = %zu, cells per smallest hydraulic diameter = %.4g, weighting %s",
                       obstacles.discs.size(), 2.0 * smallest, cfg.string("coupling.weighting").c_str()));
    if (2.0 * smallest < 10.0) {
      scene.warnings.push_back(
          format("only %.3g cells per smallest hydraulic diameter (< 10)", 2.0 * smallest));
    }
  }
  d.push_back(format("end step = %lld (t = %.6g s)", static_cast<long long>(rs.end_step),
                     static_cast<double>(rs.end_step) * dt));
  if (mach > 0.1)
    scene.warnings.push_back(format("Mach number %.3g > 0.1: compressibility errors grow", mach));
  if (tau - 0.5 < 1e-3 && std::holds_alternative<lbm::Bgk>(params.collision)) {
    scene.warnings.push_back(
        format("tau - 1/2 = %.3g < 1e-3 with BGK: expect instability; use trt or mrt", tau - 0.5));
  }
  if (drho > 0.05) {
    scene.warnings.push_back(
        format("density variation %.3g %% > 5 %%: compressibility errors grow", 100.0 * drho));
  }
  if (ul > rs.max_lattice_velocity) {
    scene.warnings.push_back(format("expected lattice velocity %.3g exceeds run.max_lattice_velocity %.3g",
                                    ul, rs.max_lattice_velocity));
  }

  // Pressure schedules (installed once the fluid exists, below).
  double schedule_interval = 0.0, schedule_ramp = 0.0;
  {
    bool any_schedule = false;
    for (const SideInput& s : side_in) any_schedule = any_schedule || !s.schedule_pa.empty();
    if (!any_schedule) {
      cfg.explain_unused("boundary.schedule_interval", "no boundary.<side>.pressure_schedule is given");
      cfg.explain_unused("boundary.schedule_ramp", "no boundary.<side>.pressure_schedule is given");
    } else {
      schedule_interval = cfg.real("boundary.schedule_interval");
      schedule_ramp = cfg.real("boundary.schedule_ramp");
      if (schedule_ramp >= schedule_interval)
        cfg.fail("boundary.schedule_ramp", "must be shorter than boundary.schedule_interval");
    }
  }
  const double ramp_time = cfg.real("boundary.ramp_time");
  if (ramp_time > 0.0) {
    bool any = false;
    for (const auto& sp : sides)
      any = any || sp.type == lbm::SideType::kVelocity || sp.type == lbm::SideType::kParabolic;
    if (!any) cfg.fail("boundary.ramp_time", "a ramp needs a velocity or parabolic side");
    d.push_back(format("inflow ramp over %.6g s = %lld steps", ramp_time,
                       static_cast<long long>(std::ceil(ramp_time / dt))));
  }
  rs.solid_field = !obstacles.discs.empty() || coupled;
  if (coupled_setup) {
    d.insert(d.end(), coupled_setup->derived.begin(), coupled_setup->derived.end());
    scene.warnings.insert(scene.warnings.end(), coupled_setup->warnings.begin(),
                          coupled_setup->warnings.end());
  }

  // Absorbing layer.
  const std::string sponge_side = cfg.string("sponge.side");
  double sponge_length = 0.0, sponge_strength = 0.0;
  lbm::Sponge sponge;
  if (sponge_side == "none") {
    for (const char* key :
         {"sponge.length", "sponge.strength", "sponge.velocity_x", "sponge.velocity_y", "sponge.pressure"}) {
      cfg.explain_unused(key, "sponge.side is 'none'");
    }
  } else {
    sponge_length = cfg.real("sponge.length");
    sponge_strength = cfg.real("sponge.strength");
    const bool along_x = sponge_side == "left" || sponge_side == "right";
    if (sponge_length > (along_x ? geo.lx : geo.ly))
      cfg.fail("sponge.length", "the layer is wider than the domain");
    sponge.rho = 1.0 + cfg.real("sponge.pressure") / (rho0 * cs2);
    sponge.ux = units.velocity_to_lattice(cfg.real("sponge.velocity_x"));
    sponge.uy = units.velocity_to_lattice(cfg.real("sponge.velocity_y"));
    d.push_back(format("sponge layer along the %s side: %.6g m = %.4g cells, strength %.3g",
                       sponge_side.c_str(), sponge_length, sponge_length / h, sponge_strength));
  }

  // Every key is read by now: reject what has no effect before any work starts.
  cfg.check_all_used();
  rs.config_text = cfg.resolved();

  // Decomposition and fluid.
  scene.decomposition = std::make_unique<parallel::Decomposition>(comm, geo.nx, geo.ny, px, py);
  scene.fluid = std::make_unique<lbm::Fluid>(*scene.decomposition, params, sides);

  if (init == "taylor-green") {
    // Taylor–Green vortex (Taylor & Green 1937), with the non-equilibrium part of the velocity gradient
    // so that the run starts on the Navier–Stokes manifold (Mei et al. 2006).
    const double u0l = units.velocity_to_lattice(u0);
    const double kl = k_tg * h;
    scene.fluid->initialise(
        [=](std::int64_t i, std::int64_t j) {
          const double x = (static_cast<double>(i) + 0.5) * kl, y = (static_cast<double>(j) + 0.5) * kl;
          const double rho = 1.0 - 0.75 * u0l * u0l * (std::cos(2.0 * x) + std::cos(2.0 * y));
          return lbm::Moments{rho, -u0l * std::cos(x) * std::sin(y), u0l * std::sin(x) * std::cos(y)};
        },
        [=](std::int64_t i, std::int64_t j, const lbm::Moments& m, double* f) {
          const double x = (static_cast<double>(i) + 0.5) * kl, y = (static_cast<double>(j) + 0.5) * kl;
          const double dux_dx = u0l * kl * std::sin(x) * std::sin(y);
          const double dux_dy = -u0l * kl * std::cos(x) * std::cos(y);
          const double duy_dx = u0l * kl * std::cos(x) * std::cos(y);
          const double duy_dy = -dux_dx;
          for (int k = 0; k < lbm::d2q9::kQ; ++k) {
            const double ex = lbm::d2q9::kEx[k], ey = lbm::d2q9::kEy[k];
            const double q =
                (ex * ex - 1.0 / 3.0) * dux_dx + ex * ey * (dux_dy + duy_dx) + (ey * ey - 1.0 / 3.0) * duy_dy;
            f[k] += -3.0 * tau * lbm::d2q9::kWeight[k] * m.rho * q;
          }
        });
  } else if (init == "poiseuille") {
    // u(y) = 4 u0 y (H - y) / H^2 with the walls half-way between the cell layers, and the pressure
    // gradient G = 8 mu u0 / H^2 that drives it, anchored at a pressure side (the right one if both are):
    // the flow starts in balance instead of launching a sound wave. Without a pressure side (a body-force
    // channel) the pressure stays uniform.
    const double u0l = units.velocity_to_lattice(u0), hl = static_cast<double>(geo.ny);
    const bool right_p = sides[1].type == lbm::SideType::kPressure;
    const bool left_p = sides[0].type == lbm::SideType::kPressure;
    double anchor_x = 0.0, anchor_p = 0.0, grad = 0.0;  // p(x) = anchor_p + grad (anchor_x - x)
    if (right_p || left_p) {
      grad = 8.0 * rho0 * nu * u0 / (geo.ly * geo.ly);
      anchor_x = right_p ? (static_cast<double>(geo.nx) - 0.5) * h : 0.5 * h;
      anchor_p = side_in[right_p ? 1 : 0].pressures().front();
    }
    scene.fluid->initialise(
        [=](std::int64_t i, std::int64_t j) {
          const double y = static_cast<double>(j) + 0.5;
          const double x = (static_cast<double>(i) + 0.5) * h;
          const double rho = units.density_from_gauge_pressure(anchor_p + grad * (anchor_x - x));
          return lbm::Moments{rho, 4.0 * u0l * y * (hl - y) / (hl * hl), 0.0};
        },
        nullptr);
  } else {
    const double uixl = units.velocity_to_lattice(uix), uiyl = units.velocity_to_lattice(uiy);
    const double drho = pulse_p / (rho0 * cs2);
    const bool pulse = init == "pulse";
    scene.fluid->initialise(
        [=](std::int64_t i, std::int64_t j) {
          double rho = 1.0;
          if (pulse) {
            const double x = (static_cast<double>(i) + 0.5) * h - pulse_x;
            const double y = (static_cast<double>(j) + 0.5) * h - pulse_y;
            rho += drho * std::exp(-(x * x + y * y) / (pulse_r * pulse_r));
          }
          return lbm::Moments{rho, uixl, uiyl};
        },
        nullptr);
  }

  {
    std::vector<run::StepStage> obstacle_stages =
        install_obstacles(cfg, obstacles, *scene.fluid, tau, positions);
    scene.stages.insert(scene.stages.end(), obstacle_stages.begin(), obstacle_stages.end());
  }
  if (coupled_setup) {
    CoupledParticles particles = install_particles(cfg, std::move(*coupled_setup), *scene.fluid, units);
    scene.stages.insert(scene.stages.end(), particles.stages.begin(), particles.stages.end());
    scene.state.push_back(particles.state);
    scene.state.push_back(particles.coverage_state);
    if (analysis == "settling") scene.analysis = settling_analysis(cfg, particles, scene.stages, scene.state);
    if (analysis == "wellbore") {
      // The left minus the right side's pressure at time t (a side without pressure holds 0), and the
      // steps the longest schedule needs.
      const double interval = schedule_interval, ramp = schedule_ramp;
      auto side_pressure = [=](int s, double t) {
        if (sides[s].type != lbm::SideType::kPressure) return 0.0;
        if (side_in[s].schedule_pa.empty()) return side_in[s].pressure_pa;
        return held_pressure(side_in[s].schedule_pa, interval, ramp, t);
      };
      std::size_t stages = 0;
      for (const SideInput& si : side_in) stages = std::max(stages, si.schedule_pa.size());
      const std::int64_t planned =
          stages > 0 ? static_cast<std::int64_t>(std::llround(static_cast<double>(stages) * interval / dt))
                     : rs.end_step;
      scene.analysis = wellbore_analysis(
          cfg, wellbore_in, particles, units,
          [=](double t) { return side_pressure(0, t) - side_pressure(1, t); }, planned, scene.stages,
          scene.state);
      d.push_back(format("wellbore: the whole schedule needs %lld steps (t = %.6g s)",
                         static_cast<long long>(planned), static_cast<double>(planned) * dt));
    }
  }
  if (sponge_side != "none") {
    // Depth into the layer of each owned cell centre, from its inner edge; strength grows quadratically.
    const auto& box = scene.decomposition->box();
    const lbm::LocalGrid& g = scene.fluid->grid();
    for (std::int64_t j = 0; j < box.ym; ++j) {
      for (std::int64_t i = 0; i < box.xm; ++i) {
        const double x = (static_cast<double>(box.xs + i) + 0.5) * h,
                     y = (static_cast<double>(box.ys + j) + 0.5) * h;
        const double from_side = sponge_side == "left"     ? x
                                 : sponge_side == "right"  ? geo.lx - x
                                 : sponge_side == "bottom" ? y
                                                           : geo.ly - y;
        const double depth = sponge_length - from_side;
        if (depth <= 0.0) continue;
        const double r = depth / sponge_length;
        sponge.cells.push_back({g.index(i, j), sponge_strength * r * r});
      }
    }
    scene.fluid->set_sponge(std::move(sponge));
  }
  // Pressure schedules: the pressure nodes of each scheduled side change at every stage boundary. A run
  // (also a restarted one) starts with stage 0's density in the nodes and sets the stage of every step's
  // time before the step.
  std::function<void(run::Analysis&)> add_schedule_columns;
  if (schedule_interval > 0.0) {
    const double interval = schedule_interval;
    std::vector<lbm::Side> sched_sides;
    std::vector<std::vector<double>> pascals;
    for (int s = 0; s < 4; ++s) {
      if (side_in[s].schedule_pa.empty()) continue;
      const lbm::Side side = static_cast<lbm::Side>(s);
      std::string list;
      for (double v : side_in[s].schedule_pa) list += format("%s%g", list.empty() ? "" : ", ", v);
      sched_sides.push_back(side);
      pascals.push_back(side_in[s].schedule_pa);
      d.push_back(format("pressure schedule %s: %s Pa, %.6g s (%lld steps) each", lbm::side_name(side),
                         list.c_str(), interval, static_cast<long long>(std::llround(interval / dt))));
    }
    if (schedule_ramp > 0.0)
      d.push_back(format("pressure schedules: each change made linearly over %.6g s (%lld steps)",
                         schedule_ramp, static_cast<long long>(std::llround(schedule_ramp / dt))));
    lbm::Fluid* fluid = scene.fluid.get();
    auto current = std::make_shared<std::vector<double>>(pascals.size(), std::nan(""));
    const double ramp = schedule_ramp;
    scene.stages.push_back(
        {"pressure_schedule", run::StepStage::When::kBeforeStep, [=](std::int64_t, double t) {
           for (std::size_t k = 0; k < pascals.size(); ++k) {
             const double p = held_pressure(pascals[k], interval, ramp, t);
             if (p == (*current)[k]) continue;
             (*current)[k] = p;
             fluid->set_side_density(sched_sides[k], units.density_from_gauge_pressure(p));
           }
         }});
    // The pressures held, as series columns after the scene's own (added once the analysis is chosen).
    add_schedule_columns = [=](run::Analysis& a) {
      for (lbm::Side side : sched_sides)
        a.series_columns.push_back(std::string("pressure_") + lbm::side_name(side) + "_pa");
      auto inner = a.at_check;
      a.at_check = [=](const lbm::Fluid& f, double t) {
        std::vector<double> row = inner ? inner(f, t) : std::vector<double>{};
        for (std::size_t k = 0; k < pascals.size(); ++k) {
          // The pressure of the step just completed (started at t - dt).
          row.push_back(held_pressure(pascals[k], interval, ramp, std::max(0.0, t - dt)));
        }
        return row;
      };
    };
  }

  if (ramp_time > 0.0) {
    lbm::Fluid* fluid = scene.fluid.get();
    fluid->set_inflow_scale(0.0);
    auto done = std::make_shared<bool>(false);  // full velocity set: nothing left to do
    scene.stages.push_back({"boundary_ramp", run::StepStage::When::kBeforeStep, [=](std::int64_t, double t) {
                              if (*done) return;
                              *done = t >= ramp_time;
                              fluid->set_inflow_scale(
                                  *done ? 1.0 : 0.5 * (1.0 - std::cos(std::numbers::pi * t / ramp_time)));
                            }});
  }
  if (add_schedule_columns) add_schedule_columns(scene.analysis);
  return scene;
}

void check_restart_compatible(const Config& cfg, const std::string& saved_config, const std::string& path) {
  const Config saved = Config::parse(saved_config, path + " (stored configuration)", input_schema(), {});
  std::string differences;
  for (const core::KeySpec& key : input_schema().keys()) {
    const std::string& n = key.name;
    bool physics = false;
    for (const char* section :
         {"scene.", "domain.", "fluid.", "time.", "boundary.", "obstacles.", "coupling.", "sponge.",
          "particles.", "contact.", "bond.", "dem.", "walls.", "preparation."}) {
      physics = physics || n.rfind(section, 0) == 0;
    }
    if (!physics) continue;
    const std::string was = saved.value_text(n), now = cfg.value_text(n);
    if (was == now) continue;
    differences += format("\n  %s: key '%s' is %s in the checkpoint but %s here", path.c_str(), n.c_str(),
                          was.empty() ? "not set" : was.c_str(), now.empty() ? "not set" : now.c_str());
  }
  if (!differences.empty()) {
    throw core::InputError(
        "--restart: the checkpoint was written with other physics; a restart must keep "
        "[scene], [domain], [fluid], [time], [boundary.*], [obstacles], [coupling], [sponge], "
        "[particles], [contact], [bond], [dem], [walls] and [preparation] as they were:" +
        differences);
  }
}

}  // namespace bplbm::scenes

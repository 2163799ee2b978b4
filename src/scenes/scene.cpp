#include "bplbm/scenes/scene.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "alternatives.hpp"
#include "bplbm/analysis/flow.hpp"
#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"
#include "bplbm/core/memory.hpp"
#include "bplbm/run/monitor.hpp"
#include "bplbm/run/time_step.hpp"
#include "bplbm/scenes/balance.hpp"
#include "bplbm/scenes/coupled.hpp"
#include "bplbm/scenes/dem_scene.hpp"
#include "bplbm/scenes/obstacles.hpp"
#include "bplbm/scenes/schema.hpp"
#include "bplbm/scenes/wellbore.hpp"

namespace bplbm::scenes {
namespace {

using core::Config;
using core::format;

using detail::pick_alternative;

// The schema has checked the name against the same table.
lbm::SideType side_type(const std::string& name) {
  return core::value_of(lbm::kSideTypes, name, "boundary type");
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
    in.spec.equilibrium = core::value_of(lbm::kPressureSchemes, cfg.string(p + "pressure_scheme"),
                                         "pressure scheme") == lbm::PressureScheme::kEquilibrium;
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
  for (const char* key : {"fluid.trt_magic", "fluid.mrt_s_e", "fluid.mrt_s_eps", "fluid.mrt_s_q", "fluid.les",
                          "fluid.smagorinsky_constant", "fluid.bulk_rate"}) {
    cfg.explain_unused(key, reason);
  }
  const lbm::CollisionOperator op = core::value_of(lbm::kCollisionOperators, name, "collision operator");
  const lbm::SubgridModel les = core::value_of(lbm::kSubgridModels, cfg.string("fluid.les"), "subgrid model");
  if (les != lbm::SubgridModel::kNone && op != lbm::CollisionOperator::kRr) {
    cfg.fail("fluid.les", "fluid.les = \"" + cfg.string("fluid.les") +
                              "\" needs fluid.collision = \"rr\" (it is \"" + name + "\")");
  }
  if (op == lbm::CollisionOperator::kRr) {
    if (les == lbm::SubgridModel::kNone && cfg.given("fluid.smagorinsky_constant")) {
      cfg.fail("fluid.smagorinsky_constant", "fluid.smagorinsky_constant needs fluid.les = \"smagorinsky\"");
    }
    const double c = les == lbm::SubgridModel::kSmagorinsky ? cfg.real("fluid.smagorinsky_constant") : 0.0;
    return lbm::Rr::from_tau(tau, c, cfg.given("fluid.bulk_rate") ? cfg.real("fluid.bulk_rate") : 0.0);
  }
  if (op == lbm::CollisionOperator::kBgk) return lbm::Bgk{1.0 / tau};
  const double magic = cfg.real("fluid.trt_magic");
  const lbm::Trt trt = lbm::Trt::from_tau(tau, magic);
  if (op == lbm::CollisionOperator::kTrt) return trt;
  // s_q: given; else from a given magic parameter (walls half-way for any viscosity); else 1.2, the value
  // that keeps the paper's cylinder at tau = 0.5001 stable with a clean wake (docs/paper-cylinder.md).
  if (cfg.given("fluid.mrt_s_q") && cfg.given("fluid.trt_magic")) {
    cfg.fail("fluid.trt_magic", "give either fluid.trt_magic or fluid.mrt_s_q for MRT, not both");
  }
  const double s_q = cfg.given("fluid.mrt_s_q")     ? cfg.real("fluid.mrt_s_q")
                     : cfg.given("fluid.trt_magic") ? trt.omega_minus
                                                    : 1.2;
  return lbm::Mrt{cfg.real("fluid.mrt_s_e"), cfg.real("fluid.mrt_s_eps"), s_q, 1.0 / tau};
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

struct TimeInput {
  double nu = 0.0, rho0 = 0.0, tau = 0.0, dt = 0.0;  // [m^2/s], [kg/m^3], -, [s]
};

/// The sides of a lattice scene and how they pair up.
struct SidesInput {
  lbm::SideSpecs specs;
  std::array<SideInput, 4> in;
  bool px = false, py = false, walls_y = false;  // periodic along x, along y; walls at bottom and top
};

struct InitialInput {
  std::string type;
  double u0 = 0.0;  // taylor-green, poiseuille [m/s]
  double pulse_p = 0.0, pulse_r = 1.0, pulse_x = 0.0, pulse_y = 0.0;
  double kappa = 0.0, delta = 0.0;  // double-shear-layer
  double uix = 0.0, uiy = 0.0;      // uniform [m/s]
};

struct ScheduleInput {
  double interval = 0.0, ramp = 0.0;  // [s]; interval 0: no side follows a schedule
};

struct SpongeInput {
  std::string side = "none";
  double length = 0.0, strength = 0.0;
  lbm::Sponge sponge;
};

/// Everything a fluid or coupled scene reads from the input.
struct FluidSceneInput {
  bool coupled = false;
  Geometry geo{};
  TimeInput time;
  core::Units units;
  lbm::FluidParams params;
  double ax = 0.0, ay = 0.0;  // body acceleration [m/s^2]
  SidesInput sides;
  run::LoopSettings loop;
  double max_lattice_velocity = 0.3;
  InitialInput initial;
  double expected_speed = 0.0, max_dp = 0.0;  // [m/s], [Pa]: for the Mach number and density estimates
  std::optional<CoupledSetup> coupled_setup;
  Obstacles obstacles;
  analysis::CylinderParams cylinder;
  std::string analysis;
  analysis::WellboreParams wellbore;
  ScheduleInput schedule;
  double ramp_time = 0.0;  // [s]
  SpongeInput sponge;
  bool balance_grains = false;  // domain.balance = "grains"
  CellCosts balance_costs;
  std::vector<std::string> derived, warnings;
};

/// Keys of the DEM's sections that a fluid scene must not give, the keys every lattice scene needs, and
/// square cells.
Geometry read_geometry(const Config& cfg, bool coupled) {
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
  // Square cells, h = length / cells.
  Geometry geo{cfg.integer("domain.nx"), cfg.integer("domain.ny"), 0.0, cfg.real("domain.length_x"),
               cfg.real("domain.length_y")};
  geo.h = geo.lx / static_cast<double>(geo.nx);
  const double hy = geo.ly / static_cast<double>(geo.ny);
  if (std::abs(hy - geo.h) > 1e-9 * geo.h) {
    cfg.fail("domain.ny",
             format("cells must be square: length_y / ny = %.9g m but length_x / nx = %.9g m", hy, geo.h));
  }
  return geo;
}

/// Time step and relaxation time: from fluid.tau or time.dt, nu = c_s^2 (tau - 1/2) dt.
TimeInput read_time(const Config& cfg, const Geometry& geo) {
  TimeInput t;
  t.nu = cfg.real("fluid.viscosity");
  t.rho0 = cfg.real("fluid.density");
  if (pick_alternative(cfg, "fluid.tau", "time.dt") == "fluid.tau") {
    t.tau = cfg.real("fluid.tau");
    t.dt = core::Units::dt_from_tau(t.tau, t.nu, geo.h);
  } else {
    t.dt = cfg.real("time.dt");
    t.tau = 0.5 + 3.0 * t.nu * t.dt / (geo.h * geo.h);
  }
  return t;
}

SidesInput read_sides(const Config& cfg, const Geometry& geo, const core::Units& units, double ax,
                      double ay) {
  SidesInput s;
  for (int k = 0; k < 4; ++k) {
    s.in[k] = read_side(cfg, static_cast<lbm::Side>(k), geo, units);
    s.specs[k] = s.in[k].spec;
  }
  const auto& sides = s.specs;
  s.px = sides[0].type == lbm::SideType::kPeriodic;
  s.py = sides[2].type == lbm::SideType::kPeriodic;
  s.walls_y = sides[2].type == lbm::SideType::kWall && sides[3].type == lbm::SideType::kWall;
  if (s.px != (sides[1].type == lbm::SideType::kPeriodic)) {
    cfg.fail(sides[0].type == lbm::SideType::kPeriodic ? "boundary.right.type" : "boundary.left.type",
             "left and right must both be periodic or neither");
  }
  if (s.py != (sides[3].type == lbm::SideType::kPeriodic)) {
    cfg.fail(sides[2].type == lbm::SideType::kPeriodic ? "boundary.top.type" : "boundary.bottom.type",
             "bottom and top must both be periodic or neither");
  }
  // Zou–He nodes reconstruct from the raw populations and would ignore the half-force velocity shift of Guo
  // forcing: refuse the combination rather than give an inconsistent boundary.
  if (ax != 0.0 || ay != 0.0) {
    for (int k = 0; k < 4; ++k) {
      const lbm::SideType t = sides[k].type;
      if (t == lbm::SideType::kPressure || t == lbm::SideType::kVelocity || t == lbm::SideType::kParabolic) {
        cfg.fail(ax != 0.0 ? "fluid.acceleration_x" : "fluid.acceleration_y",
                 format("a body force together with a %s boundary (boundary.%s) is not supported yet",
                        lbm::side_type_name(t), lbm::side_name(static_cast<lbm::Side>(k))));
      }
    }
  }
  return s;
}

/// initial.*, and what the initial state adds to the expected speed and pressure differences.
InitialInput read_initial(const Config& cfg, FluidSceneInput& in) {
  InitialInput init;
  init.type = cfg.string("initial.type");
  const std::string reason = "initial.type is '" + init.type + "'";
  for (const char* key :
       {"initial.velocity_x", "initial.velocity_y", "initial.velocity", "initial.pressure", "initial.radius",
        "initial.x", "initial.y", "initial.shear_kappa", "initial.shear_perturbation"}) {
    cfg.explain_unused(key, reason);
  }
  const Geometry& geo = in.geo;
  if (init.type == "uniform") {
    init.uix = cfg.real("initial.velocity_x");
    init.uiy = cfg.real("initial.velocity_y");
    in.expected_speed = std::max(in.expected_speed, std::hypot(init.uix, init.uiy));
  } else if (init.type == "taylor-green") {
    if (!in.sides.px || !in.sides.py) cfg.fail("initial.type", "taylor-green needs all four sides periodic");
    if (std::abs(geo.lx - geo.ly) > 1e-12 * geo.lx)
      cfg.fail("initial.type", "taylor-green needs a square domain");
    init.u0 = cfg.real("initial.velocity");
    in.expected_speed = std::max(in.expected_speed, init.u0);
    in.max_dp = std::max(in.max_dp, 0.5 * in.time.rho0 * init.u0 * init.u0);
  } else if (init.type == "double-shear-layer") {
    if (!in.sides.px || !in.sides.py)
      cfg.fail("initial.type", "double-shear-layer needs all four sides periodic");
    init.u0 = cfg.real("initial.velocity");
    init.kappa = cfg.real("initial.shear_kappa");
    init.delta = cfg.real("initial.shear_perturbation");
    in.expected_speed = std::max(in.expected_speed, init.u0 * std::hypot(1.0, init.delta));
  } else if (init.type == "poiseuille") {
    if (!in.sides.walls_y) cfg.fail("initial.type", "poiseuille needs wall bottom and top sides");
    init.u0 = cfg.real("initial.velocity");
    in.expected_speed = std::max(in.expected_speed, init.u0);
  } else if (init.type == "pulse") {
    init.pulse_p = cfg.real("initial.pressure");
    init.pulse_r = cfg.real("initial.radius");
    init.pulse_x = cfg.real("initial.x");
    init.pulse_y = cfg.real("initial.y");
    in.max_dp = std::max(in.max_dp, std::abs(init.pulse_p));
  }
  return init;
}

/// The sides' contributions to the expected speed and pressure differences (before the initial state's).
void estimate_from_sides(FluidSceneInput& in) {
  const auto& sides = in.sides.specs;
  const auto& side_in = in.sides.in;
  for (const SideInput& s : side_in) in.expected_speed = std::max(in.expected_speed, s.speed_m_s);
  for (int a = 0; a < 4; ++a) {
    for (int b = 0; b < 4; ++b) {
      if (sides[a].type == lbm::SideType::kPressure && sides[b].type == lbm::SideType::kPressure) {
        for (double pa : side_in[a].pressures())
          for (double pb : side_in[b].pressures()) in.max_dp = std::max(in.max_dp, std::abs(pa - pb));
      }
    }
    if (sides[a].type == lbm::SideType::kPressure)
      for (double pa : side_in[a].pressures()) in.max_dp = std::max(in.max_dp, std::abs(pa));
  }
}

/// Channel estimates for the Mach number: Poiseuille peak between walls, driven by force or pressure (the
/// pressure-driven one at most the Bernoulli speed sqrt(2 dp / rho)). With moving particles the pores set the
/// speed: the free-jet (Bernoulli) speed of the largest pressure difference bounds it instead.
void estimate_channel_speed(FluidSceneInput& in) {
  const double rho0 = in.time.rho0, nu = in.time.nu;
  if (in.coupled) {
    in.expected_speed = std::max(in.expected_speed, std::sqrt(2.0 * in.max_dp / rho0));
  } else if (in.sides.walls_y) {
    const Geometry& geo = in.geo;
    in.expected_speed = std::max(in.expected_speed, std::abs(in.ax) * geo.ly * geo.ly / (8.0 * nu));
    double dp = 0.0;
    for (double pl : in.sides.in[0].pressures())
      for (double pr : in.sides.in[1].pressures()) dp = std::max(dp, std::abs(pl - pr));
    if (in.sides.specs[0].type == lbm::SideType::kPressure &&
        in.sides.specs[1].type == lbm::SideType::kPressure) {
      // Bounded by the free-jet speed: no flow driven by a pressure difference exceeds it (a channel of
      // water between obstacles would otherwise estimate Poiseuille speeds of km/s).
      const double poiseuille = dp / geo.lx * geo.ly * geo.ly / (8.0 * rho0 * nu);
      in.expected_speed = std::max(in.expected_speed, std::min(poiseuille, std::sqrt(2.0 * dp / rho0)));
    }
  }
}

/// The solids: moving particles (coupled scenes; the DEM is built and its sample prepared here) or fixed
/// and prescribed discs.
void read_solids(const Config& cfg, FluidSceneInput& in, MPI_Comm comm) {
  if (in.coupled) {
    static constexpr const char* kObstacleSections[] = {"obstacles."};
    detail::explain_unused_sections(
        cfg, input_schema(), kObstacleSections,
        "scene.type is 'coupled' (obstacles together with particles: not supported yet)");
    for (int s = 0; s < 4; ++s) {
      if (in.sides.specs[s].type == lbm::SideType::kPeriodic) {
        cfg.fail(std::string("boundary.") + lbm::side_name(static_cast<lbm::Side>(s)) + ".type",
                 "coupled scenes have no periodic sides (the DEM's walls lie on all four sides)");
      }
    }
    in.coupled_setup = read_coupled(cfg, in.units, in.time.tau, in.geo.lx, in.geo.ly, in.sides.specs, comm);
    return;
  }
  for (const char* key : {"coupling.outlet", "coupling.cover_tolerance", "coupling.interior"})
    cfg.explain_unused(key, "scene.type is 'fluid' (no particles)");
  cfg.explain_unused("coupling.hydraulic_radius_ratio",
                     "scene.type is 'fluid' (obstacles have their own ratio)");
  in.obstacles =
      read_obstacles(cfg, in.units, in.geo.lx, in.geo.ly, static_cast<double>(in.loop.end_step) * in.time.dt);
}

/// analysis.type and its keys; checks that the scene fits the analysis.
void read_analysis(const Config& cfg, FluidSceneInput& in) {
  const std::string& analysis = in.analysis = cfg.string("analysis.type");
  if (analysis != "cylinder") {
    for (const char* key : {"analysis.reference_velocity", "analysis.probe_front_x", "analysis.probe_front_y",
                            "analysis.probe_back_x", "analysis.probe_back_y"}) {
      cfg.explain_unused(key, "analysis.type is '" + analysis + "'");
    }
  }
  if (analysis == "wellbore" && !in.coupled)
    cfg.fail("analysis.type", "'wellbore' is an analysis of coupled scenes (scene.type = \"coupled\")");
  if (analysis != "wellbore") {
    for (const char* key : {"analysis.cavity", "analysis.probe_a", "analysis.probe_b"})
      cfg.explain_unused(key, "analysis.type is '" + analysis + "'");
  } else {
    in.wellbore = read_wellbore_input(cfg);
  }
  if (analysis == "settling" && !in.coupled)
    cfg.fail("analysis.type", "'settling' is an analysis of coupled scenes (scene.type = \"coupled\")");
  if (analysis == "dem-collision" || analysis == "bond-tension")
    cfg.fail("analysis.type", "'" + analysis + "' is an analysis of DEM scenes (scene.type = \"dem\")");
  const SidesInput& s = in.sides;
  if (analysis == "cylinder") {
    in.cylinder = read_cylinder(cfg, in.obstacles);
  } else if (analysis == "poiseuille") {
    if (!s.walls_y || !s.px)
      cfg.fail("analysis.type", "poiseuille needs periodic left/right and wall bottom/top sides");
    if (in.ax == 0.0)
      cfg.fail("fluid.acceleration_x", "poiseuille needs a non-zero body acceleration along x");
    if (in.initial.type != "rest") cfg.fail("initial.type", "poiseuille starts from rest");
  } else if (analysis == "channel") {
    if (!s.walls_y || s.specs[0].type != lbm::SideType::kPressure ||
        s.specs[1].type != lbm::SideType::kPressure)
      cfg.fail("analysis.type", "channel needs pressure left/right and wall bottom/top sides");
  } else if (analysis == "taylor-green") {
    if (in.initial.type != "taylor-green")
      cfg.fail("analysis.type", "taylor-green needs initial.type = \"taylor-green\"");
  } else if (analysis == "energy") {
    if (!s.px || !s.py) cfg.fail("analysis.type", "energy needs all four sides periodic");
  }
}

/// Derived quantities and safe-range warnings for the start-up print-out.
void derive(const Config& cfg, FluidSceneInput& in) {
  const core::Units& units = in.units;
  const double tau = in.time.tau, dt = in.time.dt;
  const lbm::CollisionModel& collision = in.params.collision;
  const double ul = units.velocity_to_lattice(in.expected_speed);
  const double mach = ul * std::sqrt(3.0);
  const double drho = in.max_dp / (in.time.rho0 * units.cs2_si());
  auto& d = in.derived;
  d.push_back(format("h = %.6g m", units.h));
  d.push_back(format("dt = %.6g s", dt));
  d.push_back(format("tau = %.8g (%s)", tau, lbm::collision_name(collision)));
  if (in.params.precision == lbm::Precision::kSingle)
    d.push_back("populations in single precision (f - w stored and computed as float; 72 B per cell update)");
  if (std::holds_alternative<lbm::Trt>(collision)) {
    d.push_back(format("tau_minus = %.8g (magic %.6g)", 1.0 / std::get<lbm::Trt>(collision).omega_minus,
                       cfg.real("fluid.trt_magic")));
  }
  if (std::holds_alternative<lbm::Mrt>(collision)) {
    const auto& m = std::get<lbm::Mrt>(collision);
    d.push_back(
        format("mrt rates s_e = %.6g, s_eps = %.6g, s_q = %.6g, s_nu = %.6g", m.s_e, m.s_eps, m.s_q, m.s_nu));
  }
  d.push_back(format("lattice viscosity = %.6g (tau - 1/2 = %.3g)", (tau - 0.5) / 3.0, tau - 0.5));
  const lbm::Rr* rr = std::get_if<lbm::Rr>(&collision);
  if (rr != nullptr && rr->omega_bulk > 0.0) {
    const double wb = rr->omega_bulk;
    d.push_back(format("bulk rate = %.6g (bulk viscosity %.6g lattice)", wb, (1.0 / wb - 0.5) / 3.0));
  }
  if (rr != nullptr && rr->les_factor > 0.0) {
    // The eddy viscosity (C h)^2 |S| is 0 where the flow is smooth; a shear of the expected speed across
    // one cell, |S| ~ u / h, gives C^2 u (lattice units): the upper end of its range.
    const double c = cfg.real("fluid.smagorinsky_constant");
    const double nu = (tau - 0.5) / 3.0, nu_t = c * c * ul;
    d.push_back(
        format("les smagorinsky C = %.4g: eddy viscosity (lattice) from 0 to ~C^2 u_max = %.3g "
               "(%.3g x molecular) where the expected speed shears across one cell",
               c, nu_t, nu_t / nu));
  }
  d.push_back(format("speed of sound = %.6g m/s", std::sqrt(units.cs2_si())));
  d.push_back(
      format("expected max velocity = %.6g m/s = %.6g lattice, Mach = %.4g", in.expected_speed, ul, mach));
  d.push_back(format("density variation from pressure differences = %.4g %%", 100.0 * drho));
  d.push_back(format("body force (lattice) = (%.6g, %.6g)", in.params.force_x, in.params.force_y));
  if (!in.obstacles.discs.empty()) {
    double smallest = in.obstacles.discs[0].disc.r;
    for (const auto& o : in.obstacles.discs) smallest = std::min(smallest, o.disc.r);
    d.push_back(format("obstacles = %zu, cells per smallest hydraulic diameter = %.4g, weighting %s",
                       in.obstacles.discs.size(), 2.0 * smallest,
                       coupling::weighting_name(in.obstacles.weighting)));
    if (2.0 * smallest < 10.0)
      in.warnings.push_back(format("only %.3g cells per smallest hydraulic diameter (< 10)", 2.0 * smallest));
  }
  d.push_back(format("end step = %lld (t = %.6g s)", static_cast<long long>(in.loop.end_step),
                     static_cast<double>(in.loop.end_step) * dt));
  auto& w = in.warnings;
  if (mach > 0.1) w.push_back(format("Mach number %.3g > 0.1: compressibility errors grow", mach));
  if (tau - 0.5 < 1e-3 && std::holds_alternative<lbm::Bgk>(collision))
    w.push_back(format("tau - 1/2 = %.3g < 1e-3 with BGK: expect instability; use trt or mrt", tau - 0.5));
  if (drho > 0.05)
    w.push_back(format("density variation %.3g %% > 5 %%: compressibility errors grow", 100.0 * drho));
  if (ul > in.max_lattice_velocity) {
    w.push_back(format("expected lattice velocity %.3g exceeds run.max_lattice_velocity %.3g", ul,
                       in.max_lattice_velocity));
  }
}

/// Pressure schedules (boundary.schedule_interval, schedule_ramp) and the inflow ramp (boundary.ramp_time).
void read_schedules(const Config& cfg, FluidSceneInput& in) {
  bool any_schedule = false;
  for (const SideInput& s : in.sides.in) any_schedule = any_schedule || !s.schedule_pa.empty();
  if (!any_schedule) {
    cfg.explain_unused("boundary.schedule_interval", "no boundary.<side>.pressure_schedule is given");
    cfg.explain_unused("boundary.schedule_ramp", "no boundary.<side>.pressure_schedule is given");
  } else {
    in.schedule.interval = cfg.real("boundary.schedule_interval");
    in.schedule.ramp = cfg.real("boundary.schedule_ramp");
    if (in.schedule.ramp >= in.schedule.interval)
      cfg.fail("boundary.schedule_ramp", "must be shorter than boundary.schedule_interval");
  }
  in.ramp_time = cfg.real("boundary.ramp_time");
  if (in.ramp_time > 0.0) {
    bool any = false;
    for (const auto& sp : in.sides.specs)
      any = any || sp.type == lbm::SideType::kVelocity || sp.type == lbm::SideType::kParabolic;
    if (!any) cfg.fail("boundary.ramp_time", "a ramp needs a velocity or parabolic side");
    in.derived.push_back(format("inflow ramp over %.6g s = %lld steps", in.ramp_time,
                                static_cast<long long>(std::ceil(in.ramp_time / in.time.dt))));
  }
}

/// The absorbing layer (sponge.*).
SpongeInput read_sponge(const Config& cfg, FluidSceneInput& in) {
  SpongeInput s;
  s.side = cfg.string("sponge.side");
  if (s.side == "none") {
    for (const char* key :
         {"sponge.length", "sponge.strength", "sponge.velocity_x", "sponge.velocity_y", "sponge.pressure"}) {
      cfg.explain_unused(key, "sponge.side is 'none'");
    }
    return s;
  }
  s.length = cfg.real("sponge.length");
  s.strength = cfg.real("sponge.strength");
  const bool along_x = s.side == "left" || s.side == "right";
  if (s.length > (along_x ? in.geo.lx : in.geo.ly))
    cfg.fail("sponge.length", "the layer is wider than the domain");
  s.sponge.rho = 1.0 + cfg.real("sponge.pressure") / (in.time.rho0 * in.units.cs2_si());
  s.sponge.ux = in.units.velocity_to_lattice(cfg.real("sponge.velocity_x"));
  s.sponge.uy = in.units.velocity_to_lattice(cfg.real("sponge.velocity_y"));
  in.derived.push_back(format("sponge layer along the %s side: %.6g m = %.4g cells, strength %.3g",
                              s.side.c_str(), s.length, s.length / in.geo.h, s.strength));
  return s;
}

/// Reads every key of a fluid or coupled scene, in the order the checks report them (collective only for the
/// stop poll of a sample preparation).
FluidSceneInput read_fluid_scene(const Config& cfg, MPI_Comm comm) {
  FluidSceneInput in;
  in.coupled = cfg.string("scene.type") == "coupled";
  in.geo = read_geometry(cfg, in.coupled);
  in.balance_grains = cfg.string("domain.balance") == "grains";
  if (in.balance_grains && !in.coupled)
    cfg.fail("domain.balance", "'grains' weighs the lattice by its particles: scene.type = \"coupled\" only");
  if (in.balance_grains) {
    in.balance_costs = {cfg.real("domain.balance_edge_cost"), cfg.real("domain.balance_interior_cost")};
  } else {
    for (const char* key : {"domain.balance_edge_cost", "domain.balance_interior_cost"})
      cfg.explain_unused(key, "domain.balance is 'cells'");
  }
  in.time = read_time(cfg, in.geo);
  in.units = core::Units{in.geo.h, in.time.dt, in.time.rho0};
  in.params.collision = read_collision(cfg, in.time.tau);
  in.params.precision = *core::find_by_name(lbm::kPrecisions, cfg.string("fluid.precision"));
  in.ax = cfg.real("fluid.acceleration_x");
  in.ay = cfg.real("fluid.acceleration_y");
  in.params.force_x = in.units.acceleration_to_lattice(in.ax);  // force density rho a with rho = 1 (lattice)
  in.params.force_y = in.units.acceleration_to_lattice(in.ay);
  in.sides = read_sides(cfg, in.geo, in.units, in.ax, in.ay);
  detail::read_loop_settings(cfg, in.time.dt, in.loop);
  in.max_lattice_velocity = cfg.real("run.max_lattice_velocity");
  estimate_from_sides(in);
  in.initial = read_initial(cfg, in);
  estimate_channel_speed(in);
  read_solids(cfg, in, comm);
  read_analysis(cfg, in);
  derive(cfg, in);
  read_schedules(cfg, in);
  if (in.coupled_setup) {
    in.derived.insert(in.derived.end(), in.coupled_setup->derived.begin(), in.coupled_setup->derived.end());
    in.warnings.insert(in.warnings.end(), in.coupled_setup->warnings.begin(),
                       in.coupled_setup->warnings.end());
  }
  in.sponge = read_sponge(cfg, in);
  // Every key is read by now: reject what has no effect before any work starts.
  cfg.check_all_used();
  in.loop.config_text = cfg.resolved();
  return in;
}

/// The initial state of the lattice (initial.type).
void initialise(lbm::Fluid& fluid, const FluidSceneInput& in) {
  const InitialInput& init = in.initial;
  const core::Units units = in.units;
  const double h = in.geo.h, tau = in.time.tau;
  if (init.type == "taylor-green") {
    // Taylor–Green vortex (Taylor & Green 1937), with the non-equilibrium part of the velocity gradient
    // so that the run starts on the Navier–Stokes manifold (Mei et al. 2006).
    const double u0l = units.velocity_to_lattice(init.u0);
    const double kl = 2.0 * std::numbers::pi / in.geo.lx * h;
    fluid.initialise(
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
  } else if (init.type == "double-shear-layer") {
    // Two shear layers at y = L/4 and 3L/4 of opposite sign, perturbed across (Minion & Brown 1997),
    // started from equilibrium at uniform density.
    const double u0l = units.velocity_to_lattice(init.u0), kappa = init.kappa, delta = init.delta;
    const double nx = static_cast<double>(in.geo.nx), ny = static_cast<double>(in.geo.ny);
    fluid.initialise(
        [=](std::int64_t i, std::int64_t j) {
          const double x = (static_cast<double>(i) + 0.5) / nx, y = (static_cast<double>(j) + 0.5) / ny;
          const double ux = u0l * std::tanh(kappa * (y <= 0.5 ? y - 0.25 : 0.75 - y));
          const double uy = delta * u0l * std::sin(2.0 * std::numbers::pi * (x + 0.25));
          return lbm::Moments{1.0, ux, uy};
        },
        {});
  } else if (init.type == "poiseuille") {
    // u(y) = 4 u0 y (H - y) / H^2 with the walls half-way between the cell layers, and the pressure
    // gradient G = 8 mu u0 / H^2 that drives it, anchored at a pressure side (the right one if both are):
    // the flow starts in balance instead of launching a sound wave. Without a pressure side (a body-force
    // channel) the pressure stays uniform.
    const double u0l = units.velocity_to_lattice(init.u0), hl = static_cast<double>(in.geo.ny);
    const bool right_p = in.sides.specs[1].type == lbm::SideType::kPressure;
    const bool left_p = in.sides.specs[0].type == lbm::SideType::kPressure;
    double anchor_x = 0.0, anchor_p = 0.0, grad = 0.0;  // p(x) = anchor_p + grad (anchor_x - x)
    if (right_p || left_p) {
      grad = 8.0 * in.time.rho0 * in.time.nu * init.u0 / (in.geo.ly * in.geo.ly);
      anchor_x = right_p ? (static_cast<double>(in.geo.nx) - 0.5) * h : 0.5 * h;
      anchor_p = in.sides.in[right_p ? 1 : 0].pressures().front();
    }
    fluid.initialise(
        [=](std::int64_t i, std::int64_t j) {
          const double y = static_cast<double>(j) + 0.5;
          const double x = (static_cast<double>(i) + 0.5) * h;
          const double rho = units.density_from_gauge_pressure(anchor_p + grad * (anchor_x - x));
          return lbm::Moments{rho, 4.0 * u0l * y * (hl - y) / (hl * hl), 0.0};
        },
        nullptr);
  } else {
    const double uixl = units.velocity_to_lattice(init.uix), uiyl = units.velocity_to_lattice(init.uiy);
    const double drho = init.pulse_p / (in.time.rho0 * units.cs2_si());
    const bool pulse = init.type == "pulse";
    fluid.initialise(
        [=](std::int64_t i, std::int64_t j) {
          double rho = 1.0;
          if (pulse) {
            const double x = (static_cast<double>(i) + 0.5) * h - init.pulse_x;
            const double y = (static_cast<double>(j) + 0.5) * h - init.pulse_y;
            rho += drho * std::exp(-(x * x + y * y) / (init.pulse_r * init.pulse_r));
          }
          return lbm::Moments{rho, uixl, uiyl};
        },
        nullptr);
  }
}

/// The sponge's cells: depth into the layer of each owned cell centre, from its inner edge; the strength
/// grows quadratically.
void install_sponge(lbm::Fluid& fluid, const FluidSceneInput& in) {
  const SpongeInput& s = in.sponge;
  if (s.side == "none") return;
  lbm::Sponge sponge = s.sponge;
  const auto& box = fluid.decomposition().box();
  const lbm::LocalGrid& g = fluid.grid();
  const double h = in.geo.h;
  for (std::int64_t j = 0; j < box.ym; ++j) {
    for (std::int64_t i = 0; i < box.xm; ++i) {
      const double x = (static_cast<double>(box.xs + i) + 0.5) * h,
                   y = (static_cast<double>(box.ys + j) + 0.5) * h;
      const double from_side = s.side == "left"     ? x
                               : s.side == "right"  ? in.geo.lx - x
                               : s.side == "bottom" ? y
                                                    : in.geo.ly - y;
      const double depth = s.length - from_side;
      if (depth <= 0.0) continue;
      const double r = depth / s.length;
      sponge.cells.push_back({g.index(i, j), s.strength * r * r});
    }
  }
  fluid.set_sponge(std::move(sponge));
}

/// Pressure schedules: the pressure nodes of each scheduled side change at every stage boundary. A run
/// (also a restarted one) starts with stage 0's density in the nodes and sets the stage of every step's
/// time before the step. Adds the pressures held as series columns after the analysis' own.
run::StageFn pressure_schedule(lbm::Fluid& fluid, FluidSceneInput& in, run::Analysis& analysis) {
  if (in.schedule.interval <= 0.0) return {};
  const double interval = in.schedule.interval, ramp = in.schedule.ramp, dt = in.time.dt;
  std::vector<lbm::Side> sides;
  std::vector<std::vector<double>> pascals;
  for (int s = 0; s < 4; ++s) {
    if (in.sides.in[s].schedule_pa.empty()) continue;
    const lbm::Side side = static_cast<lbm::Side>(s);
    std::string list;
    for (double v : in.sides.in[s].schedule_pa) list += format("%s%g", list.empty() ? "" : ", ", v);
    sides.push_back(side);
    pascals.push_back(in.sides.in[s].schedule_pa);
    in.derived.push_back(format("pressure schedule %s: %s Pa, %.6g s (%lld steps) each", lbm::side_name(side),
                                list.c_str(), interval, static_cast<long long>(std::llround(interval / dt))));
  }
  if (ramp > 0.0) {
    in.derived.push_back(format("pressure schedules: each change made linearly over %.6g s (%lld steps)",
                                ramp, static_cast<long long>(std::llround(ramp / dt))));
  }
  for (lbm::Side side : sides)
    analysis.series_columns.push_back(std::string("pressure_") + lbm::side_name(side) + "_pa");
  auto inner = analysis.at_check;
  analysis.at_check = [=](double t) {
    std::vector<double> row = inner ? inner(t) : std::vector<double>{};
    // The pressure of the step just completed (started at t - dt).
    for (const auto& p : pascals) row.push_back(held_pressure(p, interval, ramp, std::max(0.0, t - dt)));
    return row;
  };
  lbm::Fluid* f = &fluid;
  const core::Units units = in.units;
  auto current = std::make_shared<std::vector<double>>(pascals.size(), std::nan(""));
  return [=](std::int64_t, double t) {
    for (std::size_t k = 0; k < pascals.size(); ++k) {
      const double p = held_pressure(pascals[k], interval, ramp, t);
      if (p == (*current)[k]) continue;
      (*current)[k] = p;
      f->set_side_density(sides[k], units.density_from_gauge_pressure(p));
    }
  };
}

/// The inflow ramp: velocity sides raised from rest over boundary.ramp_time as (1 - cos(pi t / T)) / 2.
run::StageFn boundary_ramp(lbm::Fluid& fluid, double ramp_time) {
  if (ramp_time <= 0.0) return {};
  lbm::Fluid* f = &fluid;
  f->set_inflow_scale(0.0);
  auto done = std::make_shared<bool>(false);  // full velocity set: nothing left to do
  return [=](std::int64_t, double t) {
    if (*done) return;
    *done = t >= ramp_time;
    f->set_inflow_scale(*done ? 1.0 : 0.5 * (1.0 - std::cos(std::numbers::pi * t / ramp_time)));
  };
}

/// The wellbore analysis over the coupled particles: the left minus the right side's pressure at time t (a
/// side without pressure holds 0), and the steps the longest schedule needs.
run::Analysis wellbore(const Config& cfg, FluidSceneInput& in, const CoupledParticles& particles,
                       const lbm::Fluid& fluid) {
  const double interval = in.schedule.interval, ramp = in.schedule.ramp, dt = in.time.dt;
  const auto sides = in.sides.specs;
  const auto side_in = in.sides.in;
  auto side_pressure = [=](int s, double t) {
    if (sides[s].type != lbm::SideType::kPressure) return 0.0;
    if (side_in[s].schedule_pa.empty()) return side_in[s].pressure_pa;
    return held_pressure(side_in[s].schedule_pa, interval, ramp, t);
  };
  std::size_t stages = 0;
  for (const SideInput& si : side_in) stages = std::max(stages, si.schedule_pa.size());
  const std::int64_t planned =
      stages > 0 ? static_cast<std::int64_t>(std::llround(static_cast<double>(stages) * interval / dt))
                 : in.loop.end_step;
  in.derived.push_back(format("wellbore: the whole schedule needs %lld steps (t = %.6g s)",
                              static_cast<long long>(planned), static_cast<double>(planned) * dt));
  try {  // every rank holds the same particles (not yet spread): the same outcome everywhere
    return analysis::wellbore(
        in.wellbore, particles.system, particles.outlet_log, in.units, fluid,
        [=](double t) { return side_pressure(0, t) - side_pressure(1, t); }, planned,
        particles.exchange != nullptr);
  } catch (const std::invalid_argument& e) {
    cfg.fail("analysis.cavity", e.what());
  }
}

/// The scene's analysis (analysis.type), over the fluid and, in coupled scenes, the particles.
run::Analysis make_analysis(const Config& cfg, FluidSceneInput& in, const lbm::Fluid& fluid,
                            const CoupledParticles* particles,
                            std::shared_ptr<const std::vector<coupling::SolidDisc>> positions) {
  const std::string& a = in.analysis;
  if (a == "cylinder") return analysis::cylinder(fluid, in.units, in.cylinder, std::move(positions));
  if (a == "poiseuille") {
    return analysis::poiseuille(fluid, in.units, {in.params.force_x, (in.time.tau - 0.5) / 3.0, in.geo.ny});
  }
  if (a == "channel") {
    // Mid-channel profile against plane Poiseuille flow with the mean gradient between the pressure nodes,
    // which sit at the cell centres of the first and last columns (with a schedule: its last stage).
    const double grad = (in.sides.in[0].pressure_pa - in.sides.in[1].pressure_pa) /
                        ((static_cast<double>(in.geo.nx) - 1.0) * in.geo.h);
    return analysis::channel(fluid, in.units, {grad, in.time.rho0, in.time.nu, in.geo.ly, in.geo.nx / 2});
  }
  if (a == "taylor-green") {
    return analysis::taylor_green(fluid, in.units,
                                  {in.initial.u0, in.time.nu, 2.0 * std::numbers::pi / in.geo.lx});
  }
  if (a == "energy") return analysis::energy(fluid, in.units);
  if (particles && a == "settling") return settling_analysis(cfg, *particles);
  if (particles && a == "wellbore") return wellbore(cfg, in, *particles, fluid);
  return {};
}

/// A fluid or coupled scene from what read_fluid_scene() read. Collective.
Scene build_fluid_scene(const Config& cfg, FluidSceneInput in, MPI_Comm comm) {
  Scene scene;
  const bool px = in.sides.px, py = in.sides.py;
  scene.decomposition = std::make_unique<parallel::Decomposition>(comm, in.geo.nx, in.geo.ny, px, py);
  if (in.coupled_setup) {
    // The work of the lattice estimated from the grains at the start; with domain.balance = "grains" the
    // cuts split it evenly instead of the cells (docs/model.md §9).
    const CostMap map(in.geo.nx, in.geo.ny, in.geo.h, in.coupled_setup->dem.system->particles(),
                      in.coupled_setup->params.hydraulic_radius_ratio, in.balance_costs);
    const double equal_cells = map.imbalance(scene.decomposition->all_boxes());
    std::string line = format(
        "balance: %.1f %% of the runs of eight hold a grain's edge, %.1f %% lie inside grains; estimated "
        "work "
        "imbalance (largest box / mean) %.3f with equal cells",
        100.0 * map.edge_runs(), 100.0 * map.interior_runs(), equal_cells);
    if (in.balance_grains) {
      scene.decomposition.reset();  // collective, as the construction
      scene.decomposition =
          std::make_unique<parallel::Decomposition>(comm, in.geo.nx, in.geo.ny, px, py, 8, map.costs());
      line += format(", %.3f balanced by the grains (domain.balance)",
                     map.imbalance(scene.decomposition->all_boxes()));
    }
    in.derived.push_back(line);
  }
  scene.fluid = std::make_unique<lbm::Fluid>(*scene.decomposition, in.params, in.sides.specs);
  lbm::Fluid& fluid = *scene.fluid;
  initialise(fluid, in);
  auto positions = std::make_shared<std::vector<coupling::SolidDisc>>(in.obstacles.discs);
  run::StepPieces pieces;
  pieces.fluid = &fluid;
  pieces.obstacles = install_obstacles(cfg, in.obstacles, fluid, in.time.tau, positions);
  std::optional<CoupledParticles> particles;
  if (in.coupled_setup) {
    particles = install_particles(cfg, std::move(*in.coupled_setup), fluid, in.units);
    pieces.coupling = particles->coupling.get();
    pieces.outlet = particles->outlet;
  }
  run::Plan& plan = scene.plan;
  plan.analysis = make_analysis(cfg, in, fluid, particles ? &*particles : nullptr, positions);
  if (particles) {
    if (particles->spread) particles->spread();  // after the analysis has seen every particle
    const std::shared_ptr<const dem::ParticleExchange> ex = particles->exchange;
    auto at_end = plan.analysis.at_end;
    plan.analysis.at_end = [at_end, ex](double t, io::Summary& summary) {
      if (at_end) at_end(t, summary);
      run::summarise_dem_parallel(ex.get(), summary);
    };
  }
  install_sponge(fluid, in);
  pieces.pressure_schedule = pressure_schedule(fluid, in, plan.analysis);
  pieces.boundary_ramp = boundary_ramp(fluid, in.ramp_time);
  pieces.track = plan.analysis.track;
  plan.step = run::time_step(pieces);
  if (particles) {
    plan.at_output = particles->at_output;
    plan.after_restart = particles->after_restart;
    plan.state = particles->state;
  }
  plan.state.insert(plan.state.end(), plan.analysis.state.begin(), plan.analysis.state.end());
  scene.settings = in.loop;
  const bool solids = !in.obstacles.discs.empty() || in.coupled;
  auto monitor = std::make_unique<run::FluidMonitor>(fluid, in.units, in.loop.output_dir, in.loop.config_text,
                                                     in.max_lattice_velocity, solids);
  if (particles) {
    // Particles held + removed by the outlet = the count built from input (a restart restores both).
    const std::shared_ptr<const dem::DemSystem> sys = particles->system;
    const std::shared_ptr<const OutletLog> log = particles->outlet_log;
    const std::size_t initial = particles->initial_particles;
    const MPI_Comm c = comm;
    const bool decomposed = particles->exchange != nullptr;
    monitor->add_check([sys, log, initial, c, decomposed](std::int64_t step) {
      return run::particle_count_check(*sys, c, initial, log ? log->total_removed(c, decomposed) : 0, step,
                                       decomposed);
    });
  }
  scene.monitor = std::move(monitor);
  scene.title =
      format("process grid %d x %d", scene.decomposition->procs_x(), scene.decomposition->procs_y());
  scene.derived = std::move(in.derived);
  scene.warnings = std::move(in.warnings);
  return scene;
}

}  // namespace

namespace {

/// Bytes as GiB for a message: three significant digits, whole GiB from 1000 up.
std::string gib(double bytes) {
  const double g = bytes / (1024.0 * 1024.0 * 1024.0);
  return g >= 1000.0 ? format("%.0f", g) : format("%.3g", g);
}

/// The peak resident memory per rank of a fluid or coupled scene, in bytes: a fixed part (MPI, PETSc,
/// HDF5, the program), the lattice (two sets of populations, cell types, the coverage of solids and the
/// output's buffers) and the replicated particles. Fitted to the peaks summary.json reports
/// (memory_peak_mib) of channel.cfg at 400 x 100 to 3200 x 800 cells (225 B per cell, 48 MiB) and of
/// wellbore.cfg on 2 ranks (290 B per cell with moving solids; docs/robustness.md).
double memory_estimate(const Config& cfg, int ranks) {
  const double cells =
      static_cast<double>(cfg.integer("domain.nx")) * static_cast<double>(cfg.integer("domain.ny"));
  const bool coupled = cfg.string("scene.type") == "coupled";
  const double particles =
      coupled && cfg.given("particles.count") ? static_cast<double>(cfg.integer("particles.count")) : 0.0;
  // Two sets of nine populations are 144 B of each cell's 225 (290 coupled) in double, 72 B in single.
  const double single = cfg.string("fluid.precision") == "single" ? 72.0 : 0.0;
  return 48.0 * 1024.0 * 1024.0 + cells / ranks * ((coupled ? 290.0 : 225.0) - single) + particles * 1024.0;
}

/// Collective: refuses (exit 2) a lattice whose estimated memory per rank exceeds what each rank may take
/// on its node; returns the estimate and a line for the start-up print-out.
std::pair<double, std::string> check_memory(const Config& cfg, MPI_Comm comm) {
  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  const double need = memory_estimate(cfg, ranks);
  const std::optional<double> available = core::available_bytes_per_rank(comm);
  const std::string cells =
      format("%lld x %lld cells on %d rank(s)", static_cast<long long>(cfg.integer("domain.nx")),
             static_cast<long long>(cfg.integer("domain.ny")), ranks);
  if (available && need > *available)
    cfg.fail("domain.nx",
             format("the lattice (%s) needs about %s GiB per rank, %s GiB available per rank (the smaller "
                    "of MemAvailable and the cgroup limit, shared by the ranks on a node): use more nodes or "
                    "a coarser lattice",
                    cells.c_str(), gib(need).c_str(), gib(*available).c_str()));
  std::string line = "memory: about " + gib(need) + " GiB per rank estimated (" + cells + ")";
  if (available) line += ", " + gib(*available) + " GiB available per rank";
  return {need, line};
}

}  // namespace

Scene build_scene(const Config& cfg, MPI_Comm comm) {
  if (cfg.string("scene.type") == "dem") return build_dem_scene(cfg, comm);
  // Before any preparation or allocation: a lattice that cannot fit is refused at once.
  std::optional<std::pair<double, std::string>> memory;
  if (cfg.given("domain.nx") && cfg.given("domain.ny")) memory = check_memory(cfg, comm);
  FluidSceneInput in = read_fluid_scene(cfg, comm);
  Scene scene = build_fluid_scene(cfg, std::move(in), comm);
  if (memory) {
    scene.settings.memory_estimate_bytes = memory->first;
    scene.derived.push_back(memory->second);
  }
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
    // How the DEM and the lattice are spread over the ranks, not what they compute (the results are the
    // same).
    if (!physics || n == "dem.parallel" || n.rfind("domain.balance", 0) == 0) continue;
    const std::string was = saved.value_text(n), now = cfg.value_text(n);
    if (was == now) continue;
    differences += format("\n  %s: key '%s' is %s in the checkpoint but %s here", path.c_str(), n.c_str(),
                          was.empty() ? "not set" : was.c_str(), now.empty() ? "not set" : now.c_str());
  }
  if (!differences.empty()) {
    throw core::InputError(
        "--restart: the checkpoint was written with other physics; a restart must keep "
        "[scene], [domain], [fluid], [time], [boundary.*], [obstacles], [coupling], [sponge], "
        "[particles], [contact], [bond], [dem] (but dem.parallel), [walls] and [preparation] as they were:" +
        differences);
  }
}

}  // namespace bplbm::scenes

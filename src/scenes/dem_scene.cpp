#include "bplbm/scenes/dem_scene.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "alternatives.hpp"
#include "bplbm/analysis/dem.hpp"
#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"
#include "bplbm/core/stop_request.hpp"
#include "bplbm/dem/packing.hpp"
#include "bplbm/dem/particle_exchange.hpp"
#include "bplbm/dem/preparation.hpp"
#include "bplbm/io/array_group.hpp"
#include "bplbm/io/checkpoint.hpp"
#include "bplbm/parallel/decomposition.hpp"
#include "bplbm/run/dem_state_io.hpp"
#include "bplbm/run/time_step.hpp"
#include "bplbm/scenes/schema.hpp"

namespace bplbm::scenes {
namespace {

using core::Config;
using core::format;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The discs of the `list` generator.
std::vector<dem::DiscSpec> listed_discs(const Config& cfg, double density) {
  const std::vector<double> x = cfg.real_list("particles.x"), y = cfg.real_list("particles.y"),
                            r = cfg.real_list("particles.radius");
  if (r.empty()) cfg.fail("particles.radius", "give at least one disc");
  if (x.size() != r.size() || y.size() != r.size())
    cfg.fail("particles.x", format("particles.x, y and radius must have the same length (%zu, %zu, %zu)",
                                   x.size(), y.size(), r.size()));
  auto optional = [&](const char* key) {
    std::vector<double> v(r.size(), 0.0);
    if (cfg.given(key)) {
      v = cfg.real_list(key);
      if (v.size() != r.size())
        cfg.fail(key, format("must have %zu entries, like particles.radius", r.size()));
    }
    return v;
  };
  const std::vector<double> vx = optional("particles.velocity_x"), vy = optional("particles.velocity_y"),
                            w = optional("particles.angular_velocity"), fixed = optional("particles.fixed");
  std::vector<dem::DiscSpec> discs;
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (fixed[i] != 0.0 && fixed[i] != 1.0) cfg.fail("particles.fixed", "entries must be 0 or 1");
    dem::DiscSpec d;
    d.id = static_cast<std::int64_t>(i);
    d.x = x[i];
    d.y = y[i];
    d.radius = r[i];
    d.density = density;
    d.vx = vx[i];
    d.vy = vy[i];
    d.omega = w[i];
    d.flags = fixed[i] == 1.0 ? dem::kFixed : 0u;
    discs.push_back(d);
  }
  return discs;
}

/// Area of the rectangle [x0, x1] x [y0, y1] outside the circle (cx, cy, r) (midpoint rule, 4000 strips).
double area_outside_circle(double x0, double y0, double x1, double y1, double cx, double cy, double r) {
  const int n = 4000;
  const double w = (x1 - x0) / n;
  double inside = 0.0;
  for (int k = 0; k < n; ++k) {
    const double x = x0 + (k + 0.5) * w, dx = x - cx;
    if (std::abs(dx) >= r) continue;
    const double half = std::sqrt(r * r - dx * dx);
    inside += w * std::max(0.0, std::min(y1, cy + half) - std::max(y0, cy - half));
  }
  return (x1 - x0) * (y1 - y0) - inside;
}

/// preparation.type = consolidate on the just-built `sys` (no bonds yet): a copy with the
/// preparation's damping and the cavity constraint is consolidated, bonded, released and settled; `sys`
/// then takes its particles, bonds and contact histories, and starts at t = 0 with no breaks recorded.
void prepare_in_place(const Config& cfg, const dem::DemParams& params, const std::vector<dem::Wall>& walls,
                      const dem::HexPackingParams& hex, double dt, dem::DemSystem& sys, DemSystemBuild& out,
                      MPI_Comm comm) {
  dem::DemParams prep_params = params;
  prep_params.motion.damping = cfg.real("preparation.damping");
  prep_params.motion.gravity = {};
  dem::DemSystem prep(prep_params);
  prep.particles().reserve(sys.particles().size());
  const dem::ParticleStore& p = sys.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    prep.particles().add(dem::DiscSpec{p.id[i], p.x[i], p.y[i], p.radius[i], cfg.real("particles.density"),
                                       0.0, 0.0, 0.0, 0.0, p.flags[i]});
  }
  for (const dem::Wall& w : walls) prep.add_wall(w);
  prep.add_wall(dem::Wall::circle({hex.hole_x, hex.hole_y}, hex.hole_radius));
  // The sample's area: the walls' box (the particle region where the walls are not a box) minus the cavity.
  double bx0 = hex.x_min, by0 = hex.y_min, bx1 = hex.x_max, by1 = hex.y_max;
  for (const dem::Wall& w : walls) {
    if (w.kind != dem::Wall::Kind::kLine) continue;
    if (w.normal.x > 0.5) bx0 = w.p0.x;
    if (w.normal.x < -0.5) bx1 = w.p0.x;
    if (w.normal.y > 0.5) by0 = w.p0.y;
    if (w.normal.y < -0.5) by1 = w.p0.y;
  }
  dem::PreparationParams pp;
  pp.confining_stress = cfg.real("preparation.confining_stress");
  pp.area = area_outside_circle(bx0, by0, bx1, by1, hex.hole_x, hex.hole_y, hex.hole_radius);
  auto steps = [&](const char* key) {
    return static_cast<std::int64_t>(std::ceil(cfg.real(key) / dt - 1e-9));
  };
  pp.consolidation_steps = steps("preparation.consolidation_time");
  pp.shrink_steps = steps("preparation.shrink_time");
  pp.settle_steps = steps("preparation.settle_time");
  if (params.bond) {
    pp.bond_tolerance = cfg.real("bond.tolerance");
    pp.bond_rest_at_current = cfg.string("bond.rest_state") == "initial";
  }
  pp.bond_after_settling = cfg.string("preparation.bond_after") == "settling";
  pp.cavity_wall = walls.size();
  pp.dt = dt;
  // A signal stops the preparation on every rank together (it is replicated: every rank polls at the same
  // steps), with exit 5 and no checkpoint: mpirun's grace time is far shorter than a full preparation.
  pp.poll = [comm](std::int64_t step) {
    int signal = core::stop_signal();
    MPI_Allreduce(MPI_IN_PLACE, &signal, 1, MPI_INT, MPI_MAX, comm);
    if (signal != 0)
      throw core::InterruptedError(format(
          "%s during the sample preparation (step %lld): stopped before the run's first step, without a "
          "checkpoint (a new run prepares the sample again)",
          core::signal_name(signal), static_cast<long long>(step)));
  };
  dem::PreparationReport rep;
  try {
    rep = dem::prepare_sample(prep, pp);
  } catch (const core::Error&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw core::Error(core::ExitCode::kUnstable, cfg.filename() + ": preparation.type: " + e.what());
  }
  // The sample into the scene's system: its walls are the scene's (the constraint is gone).
  dem::DemState s = prep.state();
  std::erase_if(s.wall_contacts,
                [&](const dem::WallContact& c) { return c.wall >= static_cast<std::int32_t>(walls.size()); });
  for (std::size_t i = 0; i < s.id.size(); ++i) {
    s.fx_ext[i] = s.fy_ext[i] = s.torque_ext[i] = 0.0;
  }
  s.breaks.clear();
  s.step = 0;
  s.time = 0.0;
  sys.restore(s, false);
  out.sample = sys.state();
  out.sample_file = cfg.string("preparation.sample_file");
  if (out.sample_file.empty()) out.sample_file = cfg.string("output.dir") + "/sample.h5";
  const double overlap_limit = 0.005;
  out.derived.push_back(
      format("preparation: consolidated over %lld steps to a mean stress of %.4g Pa (target %.4g Pa, area "
             "%.5g m^2): "
             "radii scaled by %.6f, mean overlap %.3g %% of the smaller radius (max %.3g %%)",
             static_cast<long long>(pp.consolidation_steps), rep.stress_reached, pp.confining_stress, pp.area,
             rep.radius_scale, 100.0 * rep.mean_overlap, 100.0 * rep.max_overlap));
  out.derived.push_back(format(
      "preparation: %zu bonds (%s); constraint shrunk over %lld steps, settled over %lld: %zu bonds broke, "
      "mean "
      "stress then %.4g Pa, largest displacement %.3g m, largest speed %.3g m/s, unloading shrink %.3g m; "
      "sample -> %s",
      rep.bonds, pp.bond_after_settling ? "made after settling" : "made after consolidation",
      static_cast<long long>(pp.shrink_steps), static_cast<long long>(pp.settle_steps), rep.bonds_broken,
      rep.final_stress, rep.max_displacement, rep.max_speed, rep.unload_shrink, out.sample_file.c_str()));
  if (std::abs(rep.stress_reached - pp.confining_stress) > 0.05 * pp.confining_stress)
    out.warnings.push_back(
        format("preparation: the mean stress %.4g Pa is more than 5 %% off the target %.4g Pa "
               "(a longer preparation.consolidation_time)",
               rep.stress_reached, pp.confining_stress));
  if (rep.mean_overlap > overlap_limit)
    out.warnings.push_back(
        format("preparation: mean overlap %.3g %% of the radius exceeds 0.5 %%: "
               "a lower preparation.confining_stress",
               100.0 * rep.mean_overlap));
}

/// The contact law of unbonded pairs and walls ([contact]).
dem::ContactParams read_contact_law(const Config& cfg) {
  dem::ContactParams c;
  c.law = dem::contact_law_from_name(cfg.string("contact.model"));
  c.k_n = cfg.real("contact.k_n");
  c.k_t = cfg.real("contact.k_t");
  c.damping_ratio = cfg.real("contact.damping_ratio");
  c.friction = cfg.real("contact.friction");
  c.no_tension = cfg.boolean("contact.no_tension");
  return c;
}

/// The bond law ([bond]), or nothing for bond.model = "none" (whose other keys then do not apply).
std::optional<dem::BondParams> read_bond_law(const Config& cfg) {
  const std::string name = cfg.string("bond.model");
  if (name == "none") {
    for (const char* key :
         {"bond.k_n", "bond.k_t", "bond.tensile_strength", "bond.shear_strength", "bond.shear_friction",
          "bond.softening_ratio", "bond.damping_ratio", "bond.tolerance", "bond.rest_state"})
      cfg.explain_unused(key, "bond.model is 'none'");
    return std::nullopt;
  }
  dem::BondParams b;
  b.law = dem::bond_law_from_name(name);
  b.k_n = cfg.real("bond.k_n");
  b.k_t = cfg.real("bond.k_t");
  b.tensile_strength = cfg.real("bond.tensile_strength");
  if (cfg.given("bond.shear_strength")) b.shear_strength = cfg.real("bond.shear_strength");
  b.shear_friction = cfg.real("bond.shear_friction");
  b.softening_ratio = cfg.real("bond.softening_ratio");
  b.damping_ratio = cfg.real("bond.damping_ratio");
  return b;
}

/// Gravity and damping ([dem]). With a fluid of density `fluid_density` [kg/m^3] that carries no hydrostatic
/// gradient the discs feel gravity less buoyancy: g_eff = (1 - rho_f / rho_s) g.
dem::MotionParams read_motion(const Config& cfg, double fluid_density) {
  dem::MotionParams m;
  const double buoyancy = 1.0 - fluid_density / cfg.real("particles.density");
  m.gravity = dem::Vec2{buoyancy * cfg.real("dem.gravity_x"), buoyancy * cfg.real("dem.gravity_y")};
  m.damping = cfg.real("dem.damping");
  m.rotational_damping = cfg.real("dem.rotational_damping");
  return m;
}

/// The discs of a scene as particles.generator makes them, and what the later stages need to know of it.
struct DiscInput {
  std::string generator;
  double density = 0.0;          // particles.density [kg/m^3]
  bool keep_file_bonds = false;  // checkpoint with particles.file_bonds = "keep": no new bonds
  bool prepare = false;          // preparation.type = "consolidate"
  std::vector<dem::DiscSpec> discs;
  std::optional<dem::DemState> sample;  // generator checkpoint: the file's state
  dem::HexPackingParams hex;            // generator hex-lattice
  std::int64_t relax_steps = 0;         // generator hex-lattice: overlap relaxation before bonding
};

/// Marks the [particles], [bond] and [preparation] keys that the generator makes irrelevant, and rejects a
/// preparation that does not start from a hex lattice with a hole. `bonds`: a bond law is given.
void explain_generator_keys(const Config& cfg, bool bonds, DiscInput& in) {
  static constexpr const char* kListKeys[] = {"particles.x",          "particles.y",
                                              "particles.radius",     "particles.velocity_x",
                                              "particles.velocity_y", "particles.angular_velocity",
                                              "particles.fixed"};
  static constexpr const char* kHexKeys[] = {
      "particles.count", "particles.radius_min", "particles.radius_max", "particles.region",
      "particles.hole",  "particles.seed",       "particles.relax_steps"};
  const std::string& generator = in.generator;
  const std::string why = "particles.generator is '" + generator + "'";
  if (generator != "list")
    for (const char* key : kListKeys) cfg.explain_unused(key, why);
  if (generator != "hex-lattice")
    for (const char* key : kHexKeys) cfg.explain_unused(key, why);
  if (generator != "checkpoint") {
    cfg.explain_unused("particles.file", why);
    cfg.explain_unused("particles.file_bonds", why);
  }
  in.keep_file_bonds = generator == "checkpoint" && cfg.string("particles.file_bonds") == "keep";
  if (in.keep_file_bonds && bonds) {
    for (const char* key : {"bond.tolerance", "bond.rest_state"})
      cfg.explain_unused(key, "particles.file_bonds is 'keep' (the bonds come from particles.file)");
  }
  in.prepare = cfg.string("preparation.type") == "consolidate";
  if (!in.prepare) {
    for (const char* key : {"preparation.confining_stress", "preparation.damping",
                            "preparation.consolidation_time", "preparation.shrink_time",
                            "preparation.settle_time", "preparation.sample_file", "preparation.bond_after"})
      cfg.explain_unused(key, "preparation.type is 'none'");
  } else {
    if (generator != "hex-lattice")
      cfg.fail("preparation.type",
               "a preparation starts from a generated packing (particles.generator = "
               "\"hex-lattice\"); a prepared sample is read with \"checkpoint\"");
    if (!cfg.given("particles.hole"))
      cfg.fail("preparation.type",
               "the preparation holds the cavity particles.hole open: give particles.hole");
  }
}

/// The discs of the `checkpoint` generator: those of particles.file, with masses from `density`.
void checkpoint_discs(const Config& cfg, double density, DiscInput& in) {
  const std::string file = cfg.string("particles.file");
  try {
    in.sample = run::dem_state_from_group(io::read_array_group(file, "dem"));
  } catch (const core::IoError& e) {
    throw core::IoError(cfg.where("particles.file") + ": key 'particles.file': " + e.what());
  } catch (const std::invalid_argument& e) {
    throw core::IoError(cfg.where("particles.file") + ": key 'particles.file': '" + file + "': " + e.what());
  }
  const dem::DemState& s = *in.sample;
  for (std::size_t i = 0; i < s.id.size(); ++i) {
    const std::uint32_t flags = s.flags[i] & dem::kFixed;  // ghosts do not travel
    in.discs.push_back(dem::DiscSpec{s.id[i], s.x[i], s.y[i], s.radius[i], density, s.vx[i], s.vy[i],
                                     s.omega[i], s.theta[i], flags});
  }
  if (in.discs.empty()) cfg.fail("particles.file", "'" + file + "' holds no particles");
}

/// The discs of the `hex-lattice` generator (before their overlaps are relaxed).
void hex_lattice_discs(const Config& cfg, double density, DiscInput& in) {
  dem::HexPackingParams& hex = in.hex;
  hex.count = cfg.integer("particles.count");
  hex.radius_min = cfg.real("particles.radius_min");
  hex.radius_max = cfg.real("particles.radius_max");
  if (hex.radius_max < hex.radius_min) cfg.fail("particles.radius_max", "must be >= particles.radius_min");
  const std::vector<double> region = detail::fixed_list(cfg, "particles.region", 4);
  hex.x_min = region[0];
  hex.y_min = region[1];
  hex.x_max = region[2];
  hex.y_max = region[3];
  if (!(hex.x_max > hex.x_min && hex.y_max > hex.y_min))
    cfg.fail("particles.region", "needs x_min < x_max and y_min < y_max");
  if (cfg.given("particles.hole")) {
    const std::vector<double> hole = detail::fixed_list(cfg, "particles.hole", 3);
    if (!(hole[2] > 0.0)) cfg.fail("particles.hole", "the radius must be positive");
    hex.hole = true;
    hex.hole_x = hole[0];
    hex.hole_y = hole[1];
    hex.hole_radius = hole[2];
  }
  hex.seed = static_cast<std::uint64_t>(cfg.integer("particles.seed"));
  hex.density = density;
  in.relax_steps = cfg.integer("particles.relax_steps");
  try {
    in.discs = dem::hex_packing(hex);
  } catch (const std::invalid_argument& e) {
    cfg.fail("particles.count", e.what());
  }
}

/// [particles]: the generator's discs, of solid density particles.density.
DiscInput read_discs(const Config& cfg, bool bonds) {
  DiscInput in;
  in.density = cfg.real("particles.density");
  in.generator = cfg.string("particles.generator");
  explain_generator_keys(cfg, bonds, in);
  if (in.generator == "list") {
    in.discs = listed_discs(cfg, in.density);
  } else if (in.generator == "checkpoint") {
    checkpoint_discs(cfg, in.density, in);
  } else {
    hex_lattice_discs(cfg, in.density, in);
  }
  return in;
}

/// The scene's walls: `given_walls` (coupled scenes), else walls.box (none if not given); every disc must
/// lie inside the box.
std::vector<dem::Wall> read_walls(const Config& cfg, const std::vector<dem::Wall>* given_walls,
                                  const std::vector<dem::DiscSpec>& discs) {
  if (given_walls != nullptr) return *given_walls;
  std::vector<dem::Wall> walls;
  if (!cfg.given("walls.box")) return walls;
  const std::vector<double> b = detail::fixed_list(cfg, "walls.box", 4);
  if (!(b[2] > b[0] && b[3] > b[1])) cfg.fail("walls.box", "needs x_min < x_max and y_min < y_max");
  walls = dem::box_walls(b[0], b[1], b[2], b[3]);
  for (const dem::DiscSpec& d : discs) {
    if (d.x <= b[0] || d.x >= b[2] || d.y <= b[1] || d.y >= b[3])
      cfg.fail("walls.box", format("particle %lld (centre %g, %g m) lies outside the box",
                                   static_cast<long long>(d.id), d.x, d.y));
  }
  return walls;
}

/// walls.cavity (DEM scenes only): the cavity's circular constraint, appended to `walls`, and the control
/// that shrinks it over walls.cavity_shrink (empty if it stays or there is none).
std::function<void(dem::DemSystem&)> read_cavity(const Config& cfg, const std::vector<dem::DiscSpec>& discs,
                                                 std::vector<dem::Wall>& walls, DemSystemBuild& out) {
  if (!cfg.given("walls.cavity")) {
    cfg.explain_unused("walls.cavity_shrink", "walls.cavity is not given");
    return {};
  }
  const std::vector<double> c = detail::fixed_list(cfg, "walls.cavity", 3);
  if (!(c[2] > 0.0)) cfg.fail("walls.cavity", "the radius must be positive");
  const dem::Vec2 centre{c[0], c[1]};
  const double r0 = c[2];
  for (const dem::DiscSpec& d : discs) {
    if (std::hypot(d.x - c[0], d.y - c[1]) < r0)
      cfg.fail("walls.cavity", format("particle %lld (centre %g, %g m) lies inside the cavity",
                                      static_cast<long long>(d.id), d.x, d.y));
  }
  walls.push_back(dem::Wall::circle(centre, r0));
  if (!cfg.given("walls.cavity_shrink")) {
    out.derived.push_back(format("cavity wall: centre (%g, %g) m, R = %g m", c[0], c[1], r0));
    return {};
  }
  const std::vector<double> t = detail::fixed_list(cfg, "walls.cavity_shrink", 2);
  if (!(t[0] >= 0.0 && t[1] > t[0])) cfg.fail("walls.cavity_shrink", "needs 0 <= t_start < t_end");
  const std::size_t index = walls.size() - 1;
  const double t0 = t[0], t1 = t[1], rate = -r0 / (t1 - t0);
  auto gone = std::make_shared<bool>(false);
  out.derived.push_back(
      format("cavity wall: centre (%g, %g) m, R = %g m, shrinking to 0 over [%g, %g] s (%.4g m/s)", c[0],
             c[1], r0, t0, t1, -rate));
  return [=](dem::DemSystem& sys) {
    // The radius over the coming step, from its start time.
    const double time = sys.time();
    if (*gone || time < t0) return;
    if (time >= t1) {
      sys.set_wall(index, dem::Wall::circle(centre, 0.0));
      *gone = true;
      return;
    }
    sys.set_wall(index, dem::Wall::circle(centre, r0 * (t1 - time) / (t1 - t0), rate));
  };
}

/// The DEM time step and what it comes from.
struct TimeStep {
  double dt = 0.0, dt_critical = 0.0;  // [s]
  double m_min = 0.0;                  // lightest disc [kg] (kinematic ones included)
  double k_max = 0.0;                  // stiffest law [N/m]
};

/// dem.dt, or dem.time_step_safety x the critical step 2 sqrt(m_min / k_max) of the stiffest law and the
/// lightest disc of mass `m_min` [kg].
TimeStep read_time_step(const Config& cfg, const dem::DemParams& params, double m_min) {
  TimeStep ts;
  ts.m_min = m_min;
  ts.k_max = std::max(params.contact.k_n, params.contact.k_t);
  if (params.bond) ts.k_max = std::max({ts.k_max, params.bond->k_n, params.bond->k_t});
  ts.dt_critical = 2.0 * std::sqrt(m_min / ts.k_max);
  if (cfg.given("dem.dt")) {
    ts.dt = cfg.real("dem.dt");
    cfg.explain_unused("dem.time_step_safety", "dem.dt is given");
    if (ts.dt > ts.dt_critical)
      cfg.fail("dem.dt", format("exceeds the critical time step %.4g s", ts.dt_critical));
  } else {
    ts.dt = cfg.real("dem.time_step_safety") * ts.dt_critical;
  }
  return ts;
}

/// What relaxing a generated lattice did: the largest overlap left (of the smaller radius) and the largest
/// shrink of a disc [m] to make pressed pairs just touch.
struct Relaxation {
  double overlap = 0.0, shrunk = 0.0;
};

/// Relaxes the overlaps of a generated lattice in place (frictionless, no gravity, no bonds), then shrinks
/// each disc so that pressed pairs just touch.
Relaxation relax_lattice(const dem::DemParams& params, const std::vector<dem::Wall>& walls,
                         const TimeStep& ts, DiscInput& in) {
  dem::DemParams relax = params;
  relax.bond.reset();
  relax.contact.k_t = 0.0;
  relax.contact.friction = 0.0;
  relax.contact.no_tension = true;
  relax.motion = dem::MotionParams{};
  dem::DemSystem prep(relax);
  prep.particles().reserve(in.discs.size());
  for (const dem::DiscSpec& d : in.discs) prep.particles().add(d);
  for (const dem::Wall& w : walls) prep.add_wall(w);
  // Steepest descent is stable up to about dt^2 k / m = 0.5: a quarter of the critical step is safe for
  // every disc (the critical step is set by the lightest).
  dem::relax_overlaps(prep, in.relax_steps, 0.25 * ts.dt_critical);
  Relaxation r;
  r.overlap = prep.max_relative_overlap();
  const dem::ParticleStore& q = prep.particles();
  for (std::size_t i = 0; i < in.discs.size(); ++i) {
    in.discs[i].x = q.x[i];
    in.discs[i].y = q.y[i];
  }
  r.shrunk = dem::shrink_to_touch(in.discs, walls);
  return r;
}

/// The scene's system into out.system: relaxed lattice, walls, the checkpoint's bonds and contact histories,
/// then the preparation or the bonding. Throws core::InputError where the DEM rejects the input.
Relaxation assemble_system(const Config& cfg, const dem::DemParams& params,
                           const std::vector<dem::Wall>& walls, const TimeStep& ts, DiscInput& in,
                           DemSystemBuild& out, MPI_Comm comm) {
  Relaxation relaxed;
  try {
    if (in.relax_steps > 0) relaxed = relax_lattice(params, walls, ts, in);
    out.system = std::make_unique<dem::DemSystem>(params);
    dem::DemSystem& sys = *out.system;
    sys.particles().reserve(in.discs.size());
    for (const dem::DiscSpec& d : in.discs) sys.particles().add(d);
    for (const dem::Wall& w : walls) sys.add_wall(w);
    if (in.sample) {
      // The sample's bonds and contact histories on the discs just added (same ids, masses from this
      // scene's density); time, breaks, forces and wall contacts start afresh.
      dem::DemState s = sys.state();
      if (params.bond && in.keep_file_bonds) s.bonds = in.sample->bonds;
      s.pairs = in.sample->pairs;
      s.wall_contacts.clear();
      sys.restore(s, false);
    }
    if (in.prepare) {
      prepare_in_place(cfg, params, walls, in.hex, ts.dt, sys, out, comm);
    } else if (params.bond && !in.keep_file_bonds) {
      sys.create_bonds(cfg.real("bond.tolerance"), cfg.string("bond.rest_state") == "initial");
    }
  } catch (const std::invalid_argument& e) {
    throw core::InputError(cfg.filename() + ": " + e.what());
  }
  return relaxed;
}

/// The start-up lines and warnings of the built system.
void report_system(const Config& cfg, const dem::DemParams& params, const DiscInput& in, double r_min,
                   const Relaxation& relaxed, const TimeStep& ts, DemSystemBuild& out) {
  const dem::DemSystem& sys = *out.system;
  auto& d = out.derived;
  d.push_back(format("particles = %zu (%s), radii %.6g .. %.6g m, depth %.6g m", sys.particles().size(),
                     in.generator.c_str(), r_min, sys.particles().max_radius(), params.depth));
  if (in.generator == "hex-lattice")
    d.push_back(
        format("hex lattice: %lld relaxation steps before bonding, largest overlap then %.3g of the smaller "
               "radius; discs shrunk by up to %.3g m to just touch",
               static_cast<long long>(in.relax_steps), relaxed.overlap, relaxed.shrunk));
  d.push_back(
      format("DEM critical time step 2 sqrt(m_min / k_max) = %.6g s (m_min = %.6g kg, k_max = %.6g N/m)",
             ts.dt_critical, ts.m_min, ts.k_max));
  d.push_back(format("DEM time step = %.6g s (%.4g of critical)", ts.dt, ts.dt / ts.dt_critical));
  d.push_back(format("contact law %s: k_n = %.6g N/m, k_t = %.6g N/m, xi = %.4g, mu = %.4g, no_tension = %s",
                     dem::contact_law_name(params.contact.law), params.contact.k_n, params.contact.k_t,
                     params.contact.damping_ratio, params.contact.friction,
                     params.contact.no_tension ? "true" : "false"));
  if (params.bond) {
    const dem::BondModel bm(*params.bond);
    d.push_back(
        format("bond law %s: K_n = %.6g N/m, F_bn = %.6g N, delta_1 = %.6g m, delta_2 = %.6g m, bonds = %zu",
               dem::bond_law_name(params.bond->law), params.bond->k_n, params.bond->tensile_strength,
               bm.delta_1(), bm.delta_2(), sys.bonds().size()));
  }
  if (params.bond && !in.keep_file_bonds && cfg.string("bond.rest_state") == "touching" &&
      cfg.real("bond.tolerance") > -dem::BondModel(*params.bond).delta_1()) {
    out.warnings.push_back(
        format("bond.tolerance %.3g m exceeds |delta_1| = %.3g m: pairs bonded across such a "
               "gap start beyond the elastic branch (the bond's rest state is touching)",
               cfg.real("bond.tolerance"), -dem::BondModel(*params.bond).delta_1()));
  }
  d.push_back(format("Verlet skin = %.6g m, walls = %zu", params.skin, sys.walls().size()));
  const double overlap0 = sys.max_relative_overlap();
  if (overlap0 > 0.05)
    out.warnings.push_back(format("initial overlaps reach %.3g of the smaller radius", overlap0));
  if (ts.dt > 0.2 * ts.dt_critical)
    out.warnings.push_back(
        format("DEM time step is %.3g of the critical step (> 0.2)", ts.dt / ts.dt_critical));
}

/// The exchange that spreads `sys` over the ranks of `comm` (dem.parallel = "decomposed"): boxes of a DMDA
/// over a grid of about 64 cells along the longer side of the walls' box (or of the particles' extent), which
/// honours -da_processors_x/y; the ghost reach is 2 r_max + skin + the longest a bond gets before it breaks.
std::shared_ptr<dem::ParticleExchange> spread_particles(const dem::DemSystem& sys, MPI_Comm comm) {
  const dem::ParticleStore& p = sys.particles();
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    x0 = std::min(x0, p.x[i] - p.radius[i]);
    y0 = std::min(y0, p.y[i] - p.radius[i]);
    x1 = std::max(x1, p.x[i] + p.radius[i]);
    y1 = std::max(y1, p.y[i] + p.radius[i]);
  }
  for (const dem::Wall& w : sys.walls()) {
    if (w.kind != dem::Wall::Kind::kLine) continue;
    if (w.normal.x > 0.5) x0 = std::min(x0, w.p0.x);
    if (w.normal.x < -0.5) x1 = std::max(x1, w.p0.x);
    if (w.normal.y > 0.5) y0 = std::min(y0, w.p0.y);
    if (w.normal.y < -0.5) y1 = std::max(y1, w.p0.y);
  }
  const double h = std::max(x1 - x0, y1 - y0) / 64.0;
  const auto nx = static_cast<std::int64_t>(std::ceil((x1 - x0) / h));
  const auto ny = static_cast<std::int64_t>(std::ceil((y1 - y0) / h));
  // No lattice kernel here: PETSc's even split (column_align 1).
  const parallel::Decomposition boxes(comm, std::max<std::int64_t>(nx, 1), std::max<std::int64_t>(ny, 1),
                                      false, false, 1);
  const double reach = dem::interaction_reach(sys);
  return std::make_shared<dem::ParticleExchange>(comm, dem::RankGrid::from_decomposition(boxes, x0, y0, h),
                                                 reach);
}

}  // namespace

void write_prepared_sample(const DemSystemBuild& build, MPI_Comm comm) {
  if (!build.sample) return;
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  std::string message;
  if (rank == 0) {
    try {
      const std::filesystem::path path(build.sample_file);
      if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
      io::create_attribute_file(build.sample_file, {{"kind", "bplbm prepared sample"}}, io::ArrayGroup{});
      io::write_array_group(build.sample_file, "dem", run::dem_state_group(*build.sample));
    } catch (const std::exception& e) {
      message = e.what();
    }
  }
  io::share_root_outcome(comm, message);
}

DemSystemBuild build_dem_system(const Config& cfg, const std::vector<dem::Wall>* given_walls,
                                double fluid_density, MPI_Comm comm) {
  DemSystemBuild out;
  dem::DemParams params;
  params.depth = cfg.real("dem.depth");
  params.contact = read_contact_law(cfg);
  params.bond = read_bond_law(cfg);
  params.motion = read_motion(cfg, fluid_density);

  DiscInput in = read_discs(cfg, params.bond.has_value());
  double r_min = std::numeric_limits<double>::infinity(), m_min = r_min;
  for (const dem::DiscSpec& d : in.discs) {
    r_min = std::min(r_min, d.radius);
    m_min = std::min(m_min, in.density * std::numbers::pi * d.radius * d.radius * params.depth);
  }
  params.skin = cfg.real("dem.skin_ratio") * r_min;

  std::vector<dem::Wall> walls = read_walls(cfg, given_walls, in.discs);
  if (given_walls == nullptr) out.control = read_cavity(cfg, in.discs, walls, out);

  const TimeStep ts = read_time_step(cfg, params, m_min);
  const Relaxation relaxed = assemble_system(cfg, params, walls, ts, in, out, comm);
  report_system(cfg, params, in, r_min, relaxed, ts, out);
  out.dt = ts.dt;
  out.dt_critical = ts.dt_critical;
  return out;
}

Scene build_dem_scene(const Config& cfg, MPI_Comm comm) {
  // Replicated: every rank builds the same system (rank 0 writes a prepared sample).
  static constexpr const char* kFluidSections[] = {"domain.", "fluid.",   "time.",      "boundary.",
                                                   "sponge.", "initial.", "obstacles.", "coupling."};
  detail::explain_unused_sections(cfg, input_schema(), kFluidSections, "scene.type is 'dem'");
  for (const char* key : {"run.max_lattice_velocity", "analysis.reference_velocity", "analysis.probe_front_x",
                          "analysis.probe_front_y", "analysis.probe_back_x", "analysis.probe_back_y",
                          "analysis.cavity", "analysis.probe_a", "analysis.probe_b"}) {
    cfg.explain_unused(key, "scene.type is 'dem' (no lattice)");
  }
  DemSystemBuild built = build_dem_system(cfg, nullptr, 0.0, comm);
  write_prepared_sample(built, comm);
  Scene scene;
  scene.particles = std::shared_ptr<dem::DemSystem>(std::move(built.system));
  dem::DemSystem& sys = *scene.particles;
  const double dt = built.dt;
  run::LoopSettings& rs = scene.settings;
  detail::read_loop_settings(cfg, dt, rs);
  const double max_overlap = cfg.real("dem.max_overlap");

  // Analysis.
  const std::string analysis = cfg.string("analysis.type");
  if (analysis == "dem-collision") {
    if (sys.particles().size() != 2) cfg.fail("analysis.type", "dem-collision needs exactly two particles");
    scene.plan.analysis = analysis::dem_collision(sys, dt, comm);
  } else if (analysis == "bond-tension") {
    if (!sys.params().bond) cfg.fail("analysis.type", "bond-tension needs a bond model (bond.model)");
    if (sys.particles().size() != 2 || sys.bonds().size() != 1)
      cfg.fail("analysis.type", "bond-tension needs exactly two particles and one bond between them");
    scene.plan.analysis = analysis::bond_tension(sys, comm);
  } else if (analysis != "none") {
    cfg.fail("analysis.type", "'" + analysis +
                                  "' is an analysis of fluid scenes; dem scenes offer none, "
                                  "dem-collision and bond-tension");
  }

  const bool decomposed = cfg.string("dem.parallel") == "decomposed";

  cfg.check_all_used();
  rs.config_text = cfg.resolved();

  run::StepPieces pieces;
  pieces.dem = &sys;
  pieces.dem_dt = dt;
  pieces.dem_control = built.control;
  pieces.track = scene.plan.analysis.track;
  scene.plan.step = run::time_step(pieces);
  std::shared_ptr<dem::ParticleExchange> exchange;
  std::string mode = "replicated (every rank integrates all particles; rank 0 writes)";
  if (decomposed) {
    exchange = spread_particles(sys, comm);
    const dem::RankGrid& g = exchange->grid();
    mode = format(
        "decomposed over a %d x %d grid of boxes (owner of the centre, ghosts within %.4g m; "
        "rank 0 gathers for output)",
        g.columns(), g.rows(), exchange->reach());
  }
  // The monitor counts the particles before they are spread.
  scene.monitor =
      std::make_unique<run::DemMonitor>(sys, comm, dt, rs.output_dir, rs.config_text, max_overlap, exchange);
  if (exchange) exchange->distribute(sys, false);
  scene.title = decomposed ? "DEM scene (decomposed)" : "DEM scene (replicated on every rank)";

  // Derived quantities and warnings.
  scene.derived = std::move(built.derived);
  scene.warnings = std::move(built.warnings);
  auto& d = scene.derived;
  d.push_back(format("end step = %lld (t = %.6g s)", static_cast<long long>(rs.end_step),
                     static_cast<double>(rs.end_step) * dt));
  d.push_back("DEM parallel mode: " + mode);
  return scene;
}

}  // namespace bplbm::scenes

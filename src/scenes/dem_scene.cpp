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
#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"
#include "bplbm/dem/packing.hpp"
#include "bplbm/dem/preparation.hpp"
#include "bplbm/io/array_group.hpp"
#include "bplbm/io/checkpoint.hpp"
#include "bplbm/run/dem_state_io.hpp"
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

/// Two discs 0 and 1 meet once head-on: restitution and contact time against the linear oscillator.
run::DemAnalysis collision_analysis(const Config& cfg, const dem::DemSystem& system, double dt) {
  const dem::ParticleStore& p = system.particles();
  if (p.size() != 2) cfg.fail("analysis.type", "dem-collision needs exactly two particles");
  const dem::ContactParams& c = system.params().contact;
  const double m_star = p.mass[0] * p.mass[1] / (p.mass[0] + p.mass[1]);
  const double xi = c.damping_ratio;
  const double omega_n = std::sqrt(c.k_n / m_star);
  struct State {
    double prev_overlap = kNaN, v_before = kNaN, t_start = kNaN, t_end = kNaN;
    int contacts = 0;
  };
  auto state = std::make_shared<State>();
  auto normal_velocity = [](const dem::ParticleStore& q) {
    const double dx = q.x[1] - q.x[0], dy = q.y[1] - q.y[0], d = std::hypot(dx, dy);
    return ((q.vx[1] - q.vx[0]) * dx + (q.vy[1] - q.vy[0]) * dy) / d;  // < 0 approaching
  };
  auto overlap = [](const dem::ParticleStore& q) {
    return q.radius[0] + q.radius[1] - std::hypot(q.x[1] - q.x[0], q.y[1] - q.y[0]);
  };
  state->prev_overlap = overlap(p);
  state->v_before = normal_velocity(p);
  run::DemAnalysis a;
  a.after_step = [=](const dem::DemSystem& s) {
    const dem::ParticleStore& q = s.particles();
    const double d = overlap(q), d0 = state->prev_overlap;
    const double t = s.time();
    // Start and end of the contact: where the overlap crosses zero, interpolated linearly within the step.
    if (d0 <= 0.0 && d > 0.0) {
      ++state->contacts;
      if (state->contacts == 1) state->t_start = t - dt + dt * (-d0) / (d - d0);
    } else if (d0 > 0.0 && d <= 0.0 && state->contacts == 1 && std::isnan(state->t_end)) {
      state->t_end = t - dt + dt * d0 / (d0 - d);
    }
    if (state->contacts == 0) state->v_before = normal_velocity(q);
    state->prev_overlap = d;
  };
  a.series_columns = {"overlap_m", "normal_velocity_m_s"};
  a.at_check = [=](const dem::DemSystem& s) {
    return std::vector<double>{overlap(s.particles()), normal_velocity(s.particles())};
  };
  a.at_end = [=](const dem::DemSystem& s, io::Summary& summary) {
    const bool done = state->contacts == 1 && !std::isnan(state->t_end);
    const double e = done ? -normal_velocity(s.particles()) / state->v_before : kNaN;
    summary.set("collisions", static_cast<std::int64_t>(state->contacts));
    summary.set("restitution", e);
    summary.set("restitution_expected", std::exp(-std::numbers::pi * xi / std::sqrt(1.0 - xi * xi)));
    summary.set("damping_ratio", xi);
    // The formulas are those of the linear oscillator (contact.no_tension = false); with the clamp the
    // restitution is higher (Schwager & Poeschel 2007).
    summary.set("formulas_apply", !c.no_tension);
    summary.set("contact_time_s", done ? state->t_end - state->t_start : kNaN);
    summary.set("contact_time_expected_s", std::numbers::pi / (omega_n * std::sqrt(1.0 - xi * xi)));
    summary.set("impact_velocity_m_s", -state->v_before);
  };
  return a;
}

/// The bond between discs 0 and 1, pulled apart: the force-separation curve of seed eq. 6.
run::DemAnalysis tension_analysis(const Config& cfg, const dem::DemSystem& system) {
  const dem::ParticleStore& p = system.particles();
  if (p.size() != 2 || system.bonds().size() != 1)
    cfg.fail("analysis.type", "bond-tension needs exactly two particles and one bond between them");
  const dem::BondModel model(*system.params().bond);
  struct State {
    double peak = 0.0, force = 0.0, overlap = 0.0;
  };
  auto state = std::make_shared<State>();
  auto measure = [=](const dem::DemSystem& s) {
    const dem::ParticleStore& q = s.particles();
    const double dx = q.x[1] - q.x[0], dy = q.y[1] - q.y[0], d = std::hypot(dx, dy);
    state->overlap = q.radius[0] + q.radius[1] - d;
    // Tension = minus the normal force on disc 1 (only the bond acts on the pair while it holds).
    state->force = s.bonds().empty() ? 0.0 : -(q.fx[1] * dx + q.fy[1] * dy) / d;
    state->peak = std::max(state->peak, state->force);
  };
  measure(system);
  run::DemAnalysis a;
  a.after_step = measure;
  a.series_columns = {"overlap_m", "bond_tension_n", "bond_intact"};
  a.at_check = [=](const dem::DemSystem& s) {
    return std::vector<double>{state->overlap, state->force, s.bonds().empty() ? 0.0 : 1.0};
  };
  a.at_end = [=](const dem::DemSystem& s, io::Summary& summary) {
    const auto& breaks = s.bond_breaks();
    summary.set("peak_force_n", state->peak);
    summary.set("critical_bond_force_n", model.params().tensile_strength);
    summary.set("break_separation_m", breaks.empty() ? kNaN : breaks.front().overlap);
    summary.set("break_mode", breaks.empty() ? "none" : dem::bond_break_mode_name(breaks.front().mode));
    summary.set("delta1_m", model.delta_1());
    summary.set("delta2_m", model.delta_2());
  };
  return a;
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

/// preparation.type = consolidate (SPEC §6.4) on the just-built `sys` (no bonds yet): a copy with the
/// preparation's damping and the cavity constraint is consolidated, bonded, released and settled; `sys`
/// then takes its particles, bonds and contact histories, and starts at t = 0 with no breaks recorded.
void prepare_in_place(const Config& cfg, const dem::DemParams& params, const std::vector<dem::Wall>& walls,
                      const dem::HexPackingParams& hex, double dt, dem::DemSystem& sys, DemSystemBuild& out) {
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
  dem::PreparationReport rep;
  try {
    rep = dem::prepare_sample(prep, pp);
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
        format("preparation: mean overlap %.3g %% of the radius exceeds 0.5 %% (SPEC §6.4): "
               "a lower preparation.confining_stress",
               100.0 * rep.mean_overlap));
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
                                double fluid_density) {
  DemSystemBuild out;
  // Laws and motion.
  dem::DemParams params;
  params.depth = cfg.real("dem.depth");
  params.contact.law = dem::contact_law_from_name(cfg.string("contact.model"));
  params.contact.k_n = cfg.real("contact.k_n");
  params.contact.k_t = cfg.real("contact.k_t");
  params.contact.damping_ratio = cfg.real("contact.damping_ratio");
  params.contact.friction = cfg.real("contact.friction");
  params.contact.no_tension = cfg.boolean("contact.no_tension");
  const std::string bond_name = cfg.string("bond.model");
  if (bond_name == "none") {
    for (const char* key :
         {"bond.k_n", "bond.k_t", "bond.tensile_strength", "bond.shear_strength", "bond.shear_friction",
          "bond.softening_ratio", "bond.damping_ratio", "bond.tolerance", "bond.rest_state"})
      cfg.explain_unused(key, "bond.model is 'none'");
  } else {
    dem::BondParams b;
    b.law = dem::bond_law_from_name(bond_name);
    b.k_n = cfg.real("bond.k_n");
    b.k_t = cfg.real("bond.k_t");
    b.tensile_strength = cfg.real("bond.tensile_strength");
    if (cfg.given("bond.shear_strength")) b.shear_strength = cfg.real("bond.shear_strength");
    b.shear_friction = cfg.real("bond.shear_friction");
    b.softening_ratio = cfg.real("bond.softening_ratio");
    b.damping_ratio = cfg.real("bond.damping_ratio");
    params.bond = b;
  }
  // With a fluid that carries no hydrostatic gradient the discs feel gravity less buoyancy (SPEC §5.1):
  // g_eff = (1 - rho_f / rho_s) g.
  const double buoyancy = 1.0 - fluid_density / cfg.real("particles.density");
  params.motion.gravity =
      dem::Vec2{buoyancy * cfg.real("dem.gravity_x"), buoyancy * cfg.real("dem.gravity_y")};
  params.motion.damping = cfg.real("dem.damping");
  params.motion.rotational_damping = cfg.real("dem.rotational_damping");

  // Particles.
  const double density = cfg.real("particles.density");
  const std::string generator = cfg.string("particles.generator");
  static constexpr const char* kListKeys[] = {"particles.x",          "particles.y",
                                              "particles.radius",     "particles.velocity_x",
                                              "particles.velocity_y", "particles.angular_velocity",
                                              "particles.fixed"};
  static constexpr const char* kHexKeys[] = {
      "particles.count", "particles.radius_min", "particles.radius_max", "particles.region",
      "particles.hole",  "particles.seed",       "particles.relax_steps"};
  const std::string why = "particles.generator is '" + generator + "'";
  if (generator != "list")
    for (const char* key : kListKeys) cfg.explain_unused(key, why);
  if (generator != "hex-lattice")
    for (const char* key : kHexKeys) cfg.explain_unused(key, why);
  if (generator != "checkpoint") {
    cfg.explain_unused("particles.file", why);
    cfg.explain_unused("particles.file_bonds", why);
  }
  const bool keep_file_bonds = generator == "checkpoint" && cfg.string("particles.file_bonds") == "keep";
  if (keep_file_bonds && bond_name != "none") {
    for (const char* key : {"bond.tolerance", "bond.rest_state"})
      cfg.explain_unused(key, "particles.file_bonds is 'keep' (the bonds come from particles.file)");
  }
  const bool prepare = cfg.string("preparation.type") == "consolidate";
  if (!prepare) {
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
  std::vector<dem::DiscSpec> discs;
  std::optional<dem::DemState> sample;  // generator checkpoint: the file's state
  dem::HexPackingParams hex;
  std::int64_t relax_steps = 0;
  double relaxed_overlap = 0.0, shrunk = 0.0;
  if (generator == "list") {
    discs = listed_discs(cfg, density);
  } else if (generator == "checkpoint") {
    const std::string file = cfg.string("particles.file");
    try {
      sample = run::dem_state_from_group(io::read_array_group(file, "dem"));
    } catch (const core::IoError& e) {
      throw core::IoError(cfg.where("particles.file") + ": key 'particles.file': " + e.what());
    } catch (const std::invalid_argument& e) {
      throw core::IoError(cfg.where("particles.file") + ": key 'particles.file': '" + file +
                          "': " + e.what());
    }
    for (std::size_t i = 0; i < sample->id.size(); ++i) {
      const std::uint32_t flags = sample->flags[i] & dem::kFixed;  // ghosts do not travel
      discs.push_back(dem::DiscSpec{sample->id[i], sample->x[i], sample->y[i], sample->radius[i], density,
                                    sample->vx[i], sample->vy[i], sample->omega[i], sample->theta[i], flags});
    }
    if (discs.empty()) cfg.fail("particles.file", "'" + file + "' holds no particles");
  } else {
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
    relax_steps = cfg.integer("particles.relax_steps");
    try {
      discs = dem::hex_packing(hex);
    } catch (const std::invalid_argument& e) {
      cfg.fail("particles.count", e.what());
    }
  }
  double r_min = std::numeric_limits<double>::infinity(), m_min = r_min;
  for (const dem::DiscSpec& d : discs) {
    r_min = std::min(r_min, d.radius);
    m_min = std::min(m_min, density * std::numbers::pi * d.radius * d.radius * params.depth);
  }
  params.skin = cfg.real("dem.skin_ratio") * r_min;

  // Walls.
  std::vector<dem::Wall> walls;
  if (given_walls != nullptr) {
    walls = *given_walls;
  } else if (cfg.given("walls.box")) {
    const std::vector<double> b = detail::fixed_list(cfg, "walls.box", 4);
    if (!(b[2] > b[0] && b[3] > b[1])) cfg.fail("walls.box", "needs x_min < x_max and y_min < y_max");
    walls = dem::box_walls(b[0], b[1], b[2], b[3]);
    for (const dem::DiscSpec& d : discs) {
      if (d.x <= b[0] || d.x >= b[2] || d.y <= b[1] || d.y >= b[3])
        cfg.fail("walls.box", format("particle %lld (centre %g, %g m) lies outside the box",
                                     static_cast<long long>(d.id), d.x, d.y));
    }
  }
  // The cavity's circular constraint, optionally shrinking away.
  std::function<void(dem::DemSystem&)> control;
  if (given_walls == nullptr && cfg.given("walls.cavity")) {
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
    if (cfg.given("walls.cavity_shrink")) {
      const std::vector<double> t = detail::fixed_list(cfg, "walls.cavity_shrink", 2);
      if (!(t[0] >= 0.0 && t[1] > t[0])) cfg.fail("walls.cavity_shrink", "needs 0 <= t_start < t_end");
      const std::size_t index = walls.size() - 1;
      const double t0 = t[0], t1 = t[1], rate = -r0 / (t1 - t0);
      auto gone = std::make_shared<bool>(false);
      control = [=](dem::DemSystem& sys) {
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
      out.derived.push_back(
          format("cavity wall: centre (%g, %g) m, R = %g m, shrinking to 0 over [%g, %g] s "
                 "(%.4g m/s)",
                 c[0], c[1], r0, t0, t1, -rate));
    } else {
      out.derived.push_back(format("cavity wall: centre (%g, %g) m, R = %g m", c[0], c[1], r0));
    }
  } else if (given_walls == nullptr) {
    cfg.explain_unused("walls.cavity_shrink", "walls.cavity is not given");
  }
  out.control = control;

  // Time step: from the critical step of the stiffest law and the lightest disc (kinematic ones included).
  double k_max = std::max(params.contact.k_n, params.contact.k_t);
  if (params.bond) k_max = std::max({k_max, params.bond->k_n, params.bond->k_t});
  const double dt_critical = 2.0 * std::sqrt(m_min / k_max);
  double dt;
  if (cfg.given("dem.dt")) {
    dt = cfg.real("dem.dt");
    cfg.explain_unused("dem.time_step_safety", "dem.dt is given");
    if (dt > dt_critical) cfg.fail("dem.dt", format("exceeds the critical time step %.4g s", dt_critical));
  } else {
    dt = cfg.real("dem.time_step_safety") * dt_critical;
  }

  // Build: relax the generated lattice (frictionless, no gravity, no bonds), then the real system.
  try {
    if (relax_steps > 0) {
      dem::DemParams relax = params;
      relax.bond.reset();
      relax.contact.k_t = 0.0;
      relax.contact.friction = 0.0;
      relax.contact.no_tension = true;
      relax.motion = dem::MotionParams{};
      dem::DemSystem prep(relax);
      prep.particles().reserve(discs.size());
      for (const dem::DiscSpec& d : discs) prep.particles().add(d);
      for (const dem::Wall& w : walls) prep.add_wall(w);
      // Steepest descent is stable up to about dt^2 k / m = 0.5: a quarter of the critical step is safe for
      // every disc (the critical step is set by the lightest).
      dem::relax_overlaps(prep, relax_steps, 0.25 * dt_critical);
      relaxed_overlap = prep.max_relative_overlap();
      const dem::ParticleStore& q = prep.particles();
      for (std::size_t i = 0; i < discs.size(); ++i) {
        discs[i].x = q.x[i];
        discs[i].y = q.y[i];
      }
      shrunk = dem::shrink_to_touch(discs, walls);
    }
    out.system = std::make_unique<dem::DemSystem>(params);
    dem::DemSystem& sys = *out.system;
    sys.particles().reserve(discs.size());
    for (const dem::DiscSpec& d : discs) sys.particles().add(d);
    for (const dem::Wall& w : walls) sys.add_wall(w);
    if (sample) {
      // The sample's bonds and contact histories on the discs just added (same ids, masses from this
      // scene's density); time, breaks, forces and wall contacts start afresh.
      dem::DemState s = sys.state();
      if (params.bond && keep_file_bonds) s.bonds = sample->bonds;
      s.pairs = sample->pairs;
      s.wall_contacts.clear();
      sys.restore(s, false);
    }
    if (prepare) {
      prepare_in_place(cfg, params, walls, hex, dt, sys, out);
    } else if (params.bond && !keep_file_bonds) {
      sys.create_bonds(cfg.real("bond.tolerance"), cfg.string("bond.rest_state") == "initial");
    }
  } catch (const std::invalid_argument& e) {
    throw core::InputError(cfg.filename() + ": " + e.what());
  }
  const dem::DemSystem& sys = *out.system;
  auto& d = out.derived;
  d.push_back(format("particles = %zu (%s), radii %.6g .. %.6g m, depth %.6g m", sys.particles().size(),
                     generator.c_str(), r_min, sys.particles().max_radius(), params.depth));
  if (generator == "hex-lattice")
    d.push_back(
        format("hex lattice: %lld relaxation steps before bonding, largest overlap then %.3g of the smaller "
               "radius; discs shrunk by up to %.3g m to just touch",
               static_cast<long long>(relax_steps), relaxed_overlap, shrunk));
  d.push_back(
      format("DEM critical time step 2 sqrt(m_min / k_max) = %.6g s (m_min = %.6g kg, k_max = %.6g N/m)",
             dt_critical, m_min, k_max));
  d.push_back(format("DEM time step = %.6g s (%.4g of critical)", dt, dt / dt_critical));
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
  if (params.bond && !keep_file_bonds && cfg.string("bond.rest_state") == "touching" &&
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
  if (dt > 0.2 * dt_critical)
    out.warnings.push_back(
        format("DEM time step is %.3g of the critical step (> 0.2, SPEC §5.1)", dt / dt_critical));
  out.dt = dt;
  out.dt_critical = dt_critical;
  return out;
}

DemScene build_dem_scene(const Config& cfg, MPI_Comm comm) {
  // Replicated: every rank builds the same system (rank 0 writes a prepared sample).
  DemScene scene;
  static constexpr const char* kFluidSections[] = {"domain.", "fluid.",   "time.",      "boundary.",
                                                   "sponge.", "initial.", "obstacles.", "coupling."};
  detail::explain_unused_sections(cfg, input_schema(), kFluidSections, "scene.type is 'dem'");
  for (const char* key : {"run.max_lattice_velocity", "analysis.reference_velocity", "analysis.probe_front_x",
                          "analysis.probe_front_y", "analysis.probe_back_x", "analysis.probe_back_y",
                          "analysis.cavity", "analysis.probe_a", "analysis.probe_b"}) {
    cfg.explain_unused(key, "scene.type is 'dem' (no lattice)");
  }
  DemSystemBuild built = build_dem_system(cfg, nullptr, 0.0);
  write_prepared_sample(built, comm);
  scene.system = std::move(built.system);
  scene.control = built.control;
  const dem::DemSystem& sys = *scene.system;
  const double dt = built.dt;

  // Run settings.
  run::DemRunSettings& rs = scene.settings;
  rs.dt = dt;
  detail::read_loop_settings(cfg, dt, rs);
  rs.max_overlap_ratio = cfg.real("dem.max_overlap");

  // Analysis.
  const std::string analysis = cfg.string("analysis.type");
  if (analysis == "dem-collision") {
    scene.analysis = collision_analysis(cfg, sys, dt);
  } else if (analysis == "bond-tension") {
    if (!sys.params().bond) cfg.fail("analysis.type", "bond-tension needs a bond model (bond.model)");
    scene.analysis = tension_analysis(cfg, sys);
  } else if (analysis != "none") {
    cfg.fail("analysis.type", "'" + analysis +
                                  "' is an analysis of fluid scenes; dem scenes offer none, "
                                  "dem-collision and bond-tension");
  }

  cfg.check_all_used();
  rs.config_text = cfg.resolved();

  // Derived quantities (SPEC §2) and warnings.
  scene.derived = std::move(built.derived);
  scene.warnings = std::move(built.warnings);
  auto& d = scene.derived;
  d.push_back(format("end step = %lld (t = %.6g s)", static_cast<long long>(rs.end_step),
                     static_cast<double>(rs.end_step) * dt));
  d.push_back("DEM parallel mode: replicated (every rank integrates all particles; rank 0 writes)");
  return scene;
}

}  // namespace bplbm::scenes

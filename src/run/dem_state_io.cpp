#include "bplbm/run/dem_state_io.hpp"

#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_set>
#include <utility>

namespace bplbm::run {
namespace {

template <class T, class F>
std::vector<double> reals_of(const std::vector<T>& v, F get) {
  std::vector<double> out(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) out[k] = get(v[k]);
  return out;
}

template <class T, class F>
std::vector<std::int64_t> ints_of(const std::vector<T>& v, F get) {
  std::vector<std::int64_t> out(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) out[k] = get(v[k]);
  return out;
}

/// The common length of the named arrays of `g`; std::invalid_argument if their lengths differ.
std::size_t common_length(const io::ArrayGroup& g, std::initializer_list<const char*> reals,
                          std::initializer_list<const char*> ints) {
  std::size_t n = 0;
  bool first = true;
  auto check = [&](const char* name, std::size_t size) {
    if (first) n = size;
    first = false;
    if (size != n)
      throw std::invalid_argument(std::string("array '") + name + "' has another length than its group");
  };
  for (const char* r : reals) check(r, g.real(r).size());
  for (const char* i : ints) check(i, g.integer(i).size());
  return n;
}

}  // namespace

io::ArrayGroup dem_state_group(const dem::DemState& s) {
  io::ArrayGroup g;
  g.ints["particle_id"] = s.id;
  g.ints["particle_flags"].assign(s.flags.begin(), s.flags.end());
  const std::pair<const char*, const std::vector<double>*> particle[] = {
      {"particle_x", &s.x},           {"particle_y", &s.y},           {"particle_vx", &s.vx},
      {"particle_vy", &s.vy},         {"particle_theta", &s.theta},   {"particle_omega", &s.omega},
      {"particle_radius", &s.radius}, {"particle_mass", &s.mass},     {"particle_inertia", &s.inertia},
      {"particle_fx", &s.fx},         {"particle_fy", &s.fy},         {"particle_torque", &s.torque},
      {"particle_fx_ext", &s.fx_ext}, {"particle_fy_ext", &s.fy_ext}, {"particle_torque_ext", &s.torque_ext}};
  for (const auto& [name, v] : particle) g.reals[name] = *v;

  g.ints["bond_id_a"] = ints_of(s.bonds, [](const dem::Bond& b) { return b.id_a; });
  g.ints["bond_id_b"] = ints_of(s.bonds, [](const dem::Bond& b) { return b.id_b; });
  g.reals["bond_history_x"] = reals_of(s.bonds, [](const dem::Bond& b) { return b.history.x; });
  g.reals["bond_history_y"] = reals_of(s.bonds, [](const dem::Bond& b) { return b.history.y; });
  g.reals["bond_rest_overlap"] = reals_of(s.bonds, [](const dem::Bond& b) { return b.rest_overlap; });

  using B = dem::BondBreak;
  g.ints["break_step"] = ints_of(s.breaks, [](const B& b) { return b.step; });
  g.ints["break_id_a"] = ints_of(s.breaks, [](const B& b) { return b.id_a; });
  g.ints["break_id_b"] = ints_of(s.breaks, [](const B& b) { return b.id_b; });
  g.ints["break_mode"] = ints_of(s.breaks, [](const B& b) { return static_cast<std::int64_t>(b.mode); });
  g.reals["break_time"] = reals_of(s.breaks, [](const B& b) { return b.time; });
  g.reals["break_x"] = reals_of(s.breaks, [](const B& b) { return b.x; });
  g.reals["break_y"] = reals_of(s.breaks, [](const B& b) { return b.y; });
  g.reals["break_overlap"] = reals_of(s.breaks, [](const B& b) { return b.overlap; });
  g.reals["break_shear_force"] = reals_of(s.breaks, [](const B& b) { return b.shear_force; });

  g.ints["pair_id_a"] = ints_of(s.pairs, [](const dem::ContactPair& c) { return c.id_a; });
  g.ints["pair_id_b"] = ints_of(s.pairs, [](const dem::ContactPair& c) { return c.id_b; });
  g.reals["pair_history_x"] = reals_of(s.pairs, [](const dem::ContactPair& c) { return c.history.x; });
  g.reals["pair_history_y"] = reals_of(s.pairs, [](const dem::ContactPair& c) { return c.history.y; });

  g.ints["wall_particle_id"] = ints_of(s.wall_contacts, [](const dem::WallContact& c) { return c.id; });
  g.ints["wall_index"] =
      ints_of(s.wall_contacts, [](const dem::WallContact& c) { return static_cast<std::int64_t>(c.wall); });
  g.reals["wall_history_x"] =
      reals_of(s.wall_contacts, [](const dem::WallContact& c) { return c.history.x; });
  g.reals["wall_history_y"] =
      reals_of(s.wall_contacts, [](const dem::WallContact& c) { return c.history.y; });

  g.int_scalars["step"] = s.step;
  g.real_scalars["time_s"] = s.time;
  return g;
}

dem::DemState dem_state_from_group(const io::ArrayGroup& g) {
  dem::DemState s;
  common_length(g,
                {"particle_x", "particle_y", "particle_vx", "particle_vy", "particle_theta", "particle_omega",
                 "particle_radius", "particle_mass", "particle_inertia", "particle_fx", "particle_fy",
                 "particle_torque", "particle_fx_ext", "particle_fy_ext", "particle_torque_ext"},
                {"particle_id", "particle_flags"});
  s.id = g.integer("particle_id");
  // Ids are the particles' names everywhere (bonds, contacts, files): non-negative 32-bit and unique.
  std::unordered_set<std::int64_t> seen;
  for (std::size_t k = 0; k < s.id.size(); ++k) {
    if (s.id[k] < 0 || s.id[k] > std::numeric_limits<std::int32_t>::max())
      throw std::invalid_argument("particle_id[" + std::to_string(k) + "] = " + std::to_string(s.id[k]) +
                                  ": particle ids lie in [0, 2^31 - 1]");
    if (!seen.insert(s.id[k]).second)
      throw std::invalid_argument("particle_id " + std::to_string(s.id[k]) + " appears twice");
  }
  for (std::int64_t f : g.integer("particle_flags")) s.flags.push_back(static_cast<std::uint32_t>(f));
  s.x = g.real("particle_x");
  s.y = g.real("particle_y");
  s.vx = g.real("particle_vx");
  s.vy = g.real("particle_vy");
  s.theta = g.real("particle_theta");
  s.omega = g.real("particle_omega");
  s.radius = g.real("particle_radius");
  s.mass = g.real("particle_mass");
  s.inertia = g.real("particle_inertia");
  s.fx = g.real("particle_fx");
  s.fy = g.real("particle_fy");
  s.torque = g.real("particle_torque");
  s.fx_ext = g.real("particle_fx_ext");
  s.fy_ext = g.real("particle_fy_ext");
  s.torque_ext = g.real("particle_torque_ext");

  const std::size_t nb =
      common_length(g, {"bond_history_x", "bond_history_y", "bond_rest_overlap"}, {"bond_id_a", "bond_id_b"});
  s.bonds.resize(nb);
  for (std::size_t k = 0; k < nb; ++k) {
    dem::Bond& b = s.bonds[k];
    b.id_a = g.integer("bond_id_a")[k];
    b.id_b = g.integer("bond_id_b")[k];
    b.history = {g.real("bond_history_x")[k], g.real("bond_history_y")[k]};
    b.rest_overlap = g.real("bond_rest_overlap")[k];
  }

  const std::size_t nk =
      common_length(g, {"break_time", "break_x", "break_y", "break_overlap", "break_shear_force"},
                    {"break_step", "break_id_a", "break_id_b", "break_mode"});
  s.breaks.resize(nk);
  for (std::size_t k = 0; k < nk; ++k) {
    dem::BondBreak& b = s.breaks[k];
    b.step = g.integer("break_step")[k];
    b.id_a = g.integer("break_id_a")[k];
    b.id_b = g.integer("break_id_b")[k];
    const std::int64_t mode = g.integer("break_mode")[k];
    if (mode != static_cast<std::int64_t>(dem::BondBreakMode::kTension) &&
        mode != static_cast<std::int64_t>(dem::BondBreakMode::kShear))
      throw std::invalid_argument("break_mode " + std::to_string(mode) + " is neither tension nor shear");
    b.mode = static_cast<dem::BondBreakMode>(mode);
    b.time = g.real("break_time")[k];
    b.x = g.real("break_x")[k];
    b.y = g.real("break_y")[k];
    b.overlap = g.real("break_overlap")[k];
    b.shear_force = g.real("break_shear_force")[k];
  }

  const std::size_t np = common_length(g, {"pair_history_x", "pair_history_y"}, {"pair_id_a", "pair_id_b"});
  s.pairs.resize(np);
  for (std::size_t k = 0; k < np; ++k) {
    dem::ContactPair& c = s.pairs[k];
    c.id_a = g.integer("pair_id_a")[k];
    c.id_b = g.integer("pair_id_b")[k];
    c.history = {g.real("pair_history_x")[k], g.real("pair_history_y")[k]};
  }

  const std::size_t nw =
      common_length(g, {"wall_history_x", "wall_history_y"}, {"wall_particle_id", "wall_index"});
  s.wall_contacts.resize(nw);
  for (std::size_t k = 0; k < nw; ++k) {
    dem::WallContact& c = s.wall_contacts[k];
    c.id = g.integer("wall_particle_id")[k];
    c.wall = static_cast<std::int32_t>(g.integer("wall_index")[k]);
    c.history = {g.real("wall_history_x")[k], g.real("wall_history_y")[k]};
  }

  s.step = g.int_scalar("step");
  s.time = g.real_scalar("time_s");
  return s;
}

StatePart dem_state_part(std::shared_ptr<dem::DemSystem> system) {
  return StatePart{"dem", [system] { return dem_state_group(system->state()); },
                   [system](const io::ArrayGroup& g) { system->restore(dem_state_from_group(g)); }};
}

}  // namespace bplbm::run

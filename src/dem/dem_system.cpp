#include "bplbm/dem/dem_system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <tuple>

namespace bplbm::dem {

namespace {

bool bond_less(const Bond& l, const Bond& r) { return std::tie(l.id_a, l.id_b) < std::tie(r.id_a, r.id_b); }

const DemParams& validated(const DemParams& params) {
  params.validate();
  return params;
}

}  // namespace

void DemParams::validate() const {
  if (!(depth > 0.0) || !std::isfinite(depth)) throw std::invalid_argument("dem: depth must be positive [m]");
  if (!(skin >= 0.0) || !std::isfinite(skin))
    throw std::invalid_argument("dem: neighbour skin must be set, >= 0 and finite [m]");
  motion.validate();
  contact.validate();
  if (bond) bond->validate();
}

DemSystem::DemSystem(const DemParams& params)
    : params_(validated(params)),
      contact_model_(params.contact),
      particles_(params.depth),
      contacts_(params.skin) {
  if (params_.bond) bond_model_.emplace(*params_.bond);
}

void DemSystem::set_wall(std::size_t index, const Wall& wall) {
  if (index >= walls_.size()) throw std::out_of_range("set_wall: no wall " + std::to_string(index));
  walls_[index] = wall;
  contacts_.invalidate();  // the skin test follows the particles only
}

void DemSystem::add_wall(const Wall& wall) {
  walls_.push_back(wall);
  contacts_.invalidate();
  forces_current_ = false;
}

std::size_t DemSystem::create_bonds(double tolerance, bool rest_at_current) {
  if (!bond_model_) throw std::logic_error("create_bonds: no bond law was given");
  if (!(tolerance >= 0.0) || !std::isfinite(tolerance))
    throw std::invalid_argument("create_bonds: tolerance must be >= 0 and finite [m]");
  const ParticleStore& p = particles_;
  if (p.size() < 2) return 0;
  CellList cells;
  cells.build(p.x, p.y, 2.0 * p.max_radius() + tolerance);
  const std::size_t old_count = bonds_.size();
  cells.for_each_candidate_pair([&](std::int32_t a, std::int32_t b) {
    if (p.is_ghost(a) && p.is_ghost(b)) return;
    const double gap = std::hypot(p.x[b] - p.x[a], p.y[b] - p.y[a]) - p.radius[a] - p.radius[b];
    if (!(gap < tolerance)) return;
    if (p.id[a] > p.id[b]) std::swap(a, b);
    const Bond bond{p.id[a], p.id[b], a, b, {}, rest_at_current ? -gap : 0.0};
    if (!std::binary_search(bonds_.begin(), bonds_.begin() + old_count, bond, bond_less))
      bonds_.push_back(bond);
  });
  std::sort(bonds_.begin(), bonds_.end(), bond_less);
  bond_layout_ = p.layout_version();
  contacts_.invalidate();
  forces_current_ = false;
  return bonds_.size() - old_count;
}

void DemSystem::refresh_bond_indices() {
  for (Bond& b : bonds_) {
    const std::ptrdiff_t a = particles_.index_of(b.id_a), c = particles_.index_of(b.id_b);
    if (a < 0 || c < 0)
      throw std::logic_error("bond " + std::to_string(b.id_a) + "-" + std::to_string(b.id_b) +
                             ": a partner is not held here");
    b.a = static_cast<std::int32_t>(a);
    b.b = static_cast<std::int32_t>(c);
  }
  bond_layout_ = particles_.layout_version();
}

void DemSystem::update_neighbours() {
  if (bond_layout_ != particles_.layout_version()) refresh_bond_indices();
  if (contacts_.needs_rebuild(particles_)) contacts_.rebuild(particles_, walls_, bonds_);
}

bool DemSystem::neighbours_stale() const {
  return bond_layout_ != particles_.layout_version() || contacts_.needs_rebuild(particles_);
}

void DemSystem::compute_forces(double dt_history) {
  ParticleStore& p = particles_;
  std::fill(p.fx.begin(), p.fx.end(), 0.0);
  std::fill(p.fy.begin(), p.fy.end(), 0.0);
  std::fill(p.torque.begin(), p.torque.end(), 0.0);
  Overlap worst;
  auto record = [&](double overlap, double radius, std::int64_t id_a, std::int64_t id_b, std::int32_t wall,
                    double x, double y) {
    const double ratio = overlap / radius;
    if (ratio > worst.ratio) worst = {ratio, id_a, id_b, wall, x, y};
  };

  // Bonds (Wang et al. 2019, eqs. 6-7); failed bonds are compacted out in the same pass and their pair handed
  // to the contact law below, in this same evaluation.
  if (bond_model_) {
    const BondModel& model = *bond_model_;
    std::size_t kept = 0;
    for (std::size_t k = 0; k < bonds_.size(); ++k) {
      Bond& bond = bonds_[k];
      PairKinematics kin = pair_kinematics(p, bond.a, bond.b);
      if (kin.overlap > 0.0)
        record(kin.overlap, std::fmin(p.radius[bond.a], p.radius[bond.b]), bond.id_a, bond.id_b, -1,
               0.5 * (p.x[bond.a] + p.x[bond.b]), 0.5 * (p.y[bond.a] + p.y[bond.b]));
      kin.overlap -= bond.rest_overlap;  // the law sees the bond's own deformation
      const BondResult r = model.compute(kin, bond.history, dt_history);
      if (r.state == BondState::kIntact) {
        apply_pair_force(p, bond.a, bond.b, kin, r.force);
        bonds_[kept++] = bond;
        continue;
      }
      const Vec2 mid = Vec2{p.x[bond.a], p.y[bond.a]} + kin.arm_a * kin.n;
      if (!p.is_ghost(bond.a))
        breaks_.push_back(
            BondBreak{step_, time_, bond.id_a, bond.id_b,
                      r.state == BondState::kBrokenTension ? BondBreakMode::kTension : BondBreakMode::kShear,
                      mid.x, mid.y, kin.overlap, r.shear_force});
      if (ContactPair* c = contacts_.find(bond.id_a, bond.id_b)) c->bonded = false;
    }
    bonds_.resize(kept);
  }

  // Unbonded pairs (linear spring-dashpot, docs/model.md §6.3).
  for (ContactPair& c : contacts_.pairs()) {
    if (c.bonded) continue;
    const double reach = p.radius[c.a] + p.radius[c.b];
    const double dx = p.x[c.b] - p.x[c.a], dy = p.y[c.b] - p.y[c.a];
    if (dx * dx + dy * dy >= reach * reach) {
      c.history = Vec2{};  // open: the tangential spring is released
      continue;
    }
    const PairKinematics kin = pair_kinematics(p, c.a, c.b);
    record(kin.overlap, std::fmin(p.radius[c.a], p.radius[c.b]), c.id_a, c.id_b, -1,
           0.5 * (p.x[c.a] + p.x[c.b]), 0.5 * (p.y[c.a] + p.y[c.b]));
    apply_pair_force(p, c.a, c.b, kin, contact_model_.compute(kin, c.history, dt_history));
  }

  // Walls, with m* = m.
  for (WallContact& c : contacts_.wall_contacts()) {
    const WallPoint wp = wall_point(walls_[c.wall], Vec2{p.x[c.index], p.y[c.index]});
    if (wp.distance >= p.radius[c.index]) {
      c.history = Vec2{};
      continue;
    }
    const PairKinematics kin = wall_kinematics(p, c.index, wp.n, wp.distance, wp.velocity);
    record(kin.overlap, p.radius[c.index], c.id, -1, c.wall, p.x[c.index], p.y[c.index]);
    apply_wall_force(p, c.index, kin, contact_model_.compute(kin, c.history, dt_history));
  }
  force_overlap_ = worst;
  forces_current_ = true;
}

void DemSystem::step(double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) throw std::invalid_argument("DEM step: dt must be positive [s]");
  if (!forces_current_ || bond_layout_ != particles_.layout_version()) {
    update_neighbours();
    compute_forces(0.0);
  }
  kick(particles_, params_.motion, 0.5 * dt);
  drift(particles_, dt);
  ++step_;
  time_ += dt;
  if (halo_ != nullptr) halo_->update(*this);
  update_neighbours();
  compute_forces(dt);
  kick(particles_, params_.motion, 0.5 * dt);
}

DemState DemSystem::state() {
  if (!forces_current_ || bond_layout_ != particles_.layout_version()) {
    update_neighbours();
    compute_forces(0.0);
  }
  const ParticleStore& p = particles_;
  DemState s{p.id,
             p.flags,
             p.x,
             p.y,
             p.vx,
             p.vy,
             p.theta,
             p.omega,
             p.radius,
             p.mass,
             p.inertia,
             p.fx,
             p.fy,
             p.torque,
             p.fx_ext,
             p.fy_ext,
             p.torque_ext,
             bonds_,
             breaks_,
             contacts_.pairs(),
             contacts_.wall_contacts(),
             step_,
             time_};
  return s;
}

void DemSystem::restore(const DemState& s, bool forces_valid) {
  const std::size_t n = s.id.size();
  for (const std::vector<double>* v :
       {&s.x, &s.y, &s.vx, &s.vy, &s.theta, &s.omega, &s.radius, &s.mass, &s.inertia, &s.fx, &s.fy, &s.torque,
        &s.fx_ext, &s.fy_ext, &s.torque_ext}) {
    if (v->size() != n) throw std::invalid_argument("DEM state: particle arrays of different lengths");
  }
  if (s.flags.size() != n) throw std::invalid_argument("DEM state: particle arrays of different lengths");
  if (!s.bonds.empty() && !bond_model_) throw std::invalid_argument("DEM state: bonds but no bond law");
  ParticleStore& p = particles_;
  p.clear();
  p.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    // Density only for add()'s checks; mass and inertia are then set as they were (no round trip).
    const double density = s.mass[i] / (std::numbers::pi * s.radius[i] * s.radius[i] * p.depth());
    p.add(DiscSpec{s.id[i], s.x[i], s.y[i], s.radius[i], density, s.vx[i], s.vy[i], s.omega[i], s.theta[i],
                   s.flags[i]});
    p.mass[i] = s.mass[i];
    p.inertia[i] = s.inertia[i];
    p.fx[i] = s.fx[i];
    p.fy[i] = s.fy[i];
    p.torque[i] = s.torque[i];
    p.fx_ext[i] = s.fx_ext[i];
    p.fy_ext[i] = s.fy_ext[i];
    p.torque_ext[i] = s.torque_ext[i];
  }
  auto index = [&](std::int64_t id, const char* what) {
    const std::ptrdiff_t k = p.index_of(id);
    if (k < 0)
      throw std::invalid_argument(std::string("DEM state: ") + what + " names particle " +
                                  std::to_string(id) + ", which is not in the state");
    return static_cast<std::int32_t>(k);
  };
  bonds_ = s.bonds;
  std::sort(bonds_.begin(), bonds_.end(), bond_less);
  for (Bond& b : bonds_) {
    b.a = index(b.id_a, "a bond");
    b.b = index(b.id_b, "a bond");
  }
  bond_layout_ = p.layout_version();
  breaks_ = s.breaks;
  std::vector<ContactPair> pairs = s.pairs;
  for (ContactPair& c : pairs) {
    c.a = index(c.id_a, "a contact");
    c.b = index(c.id_b, "a contact");
  }
  std::vector<WallContact> walls = s.wall_contacts;
  for (WallContact& c : walls) {
    c.index = index(c.id, "a wall contact");
    if (c.wall < 0 || static_cast<std::size_t>(c.wall) >= walls_.size())
      throw std::invalid_argument("DEM state: a wall contact names wall " + std::to_string(c.wall) + " of " +
                                  std::to_string(walls_.size()));
  }
  contacts_.restore(std::move(pairs), std::move(walls));
  // The stored forces are those of the end of the last step (computed with that step's half-step
  // velocities): the next step kicks with them, as it would have without the restart.
  forces_current_ = forces_valid;
  step_ = s.step;
  time_ = s.time;
}

std::size_t DemSystem::remove_particles(const std::vector<std::int64_t>& ids) {
  std::vector<std::int64_t> gone;
  for (std::int64_t id : ids)
    if (particles_.index_of(id) >= 0) gone.push_back(id);
  if (gone.empty()) return 0;
  std::sort(gone.begin(), gone.end());
  gone.erase(std::unique(gone.begin(), gone.end()), gone.end());
  auto removed = [&](std::int64_t id) { return std::binary_search(gone.begin(), gone.end(), id); };
  std::erase_if(bonds_, [&](const Bond& b) { return removed(b.id_a) || removed(b.id_b); });
  // From the highest index down, so that a swap never moves a particle still to be removed past the scan.
  std::vector<std::size_t> index;
  for (std::int64_t id : gone) index.push_back(static_cast<std::size_t>(particles_.index_of(id)));
  std::sort(index.rbegin(), index.rend());
  for (std::size_t i : index) particles_.swap_remove(i);
  // The pair and wall lists name local indices: keep the histories of the contacts that stay, by id.
  std::vector<ContactPair> pairs;
  for (const ContactPair& c : contacts_.pairs())
    if (!removed(c.id_a) && !removed(c.id_b)) pairs.push_back(c);
  std::vector<WallContact> walls;
  for (const WallContact& c : contacts_.wall_contacts())
    if (!removed(c.id)) walls.push_back(c);
  for (ContactPair& c : pairs) {
    c.a = static_cast<std::int32_t>(particles_.index_of(c.id_a));
    c.b = static_cast<std::int32_t>(particles_.index_of(c.id_b));
  }
  for (WallContact& c : walls) c.index = static_cast<std::int32_t>(particles_.index_of(c.id));
  contacts_.restore(std::move(pairs), std::move(walls));
  refresh_bond_indices();
  forces_current_ = false;
  return gone.size();
}

void DemSystem::resize(std::size_t i, double factor) {
  ParticleStore& p = particles_;
  p.radius[i] *= factor;
  p.mass[i] *= factor * factor;
  p.inertia[i] *= factor * factor * factor * factor;
}

void DemSystem::scale_radii(double factor, bool keep_contacts) {
  if (!(factor > 0.0) || !std::isfinite(factor))
    throw std::invalid_argument("scale_radii: the factor must be positive and finite");
  for (std::size_t i = 0; i < particles_.size(); ++i) resize(i, factor);
  if (!keep_contacts) contacts_.invalidate();
  forces_current_ = false;
}

void DemSystem::set_radii(const std::vector<double>& radii) {
  ParticleStore& p = particles_;
  if (radii.size() != p.size()) throw std::invalid_argument("set_radii: one radius per particle");
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!(radii[i] > 0.0) || !std::isfinite(radii[i]))
      throw std::invalid_argument("set_radii: radii must be positive and finite");
    resize(i, radii[i] / p.radius[i]);
  }
  contacts_.invalidate();
  forces_current_ = false;
}

double DemSystem::mean_stress(double area) const {
  const ParticleStore& p = particles_;
  const double k = params_.contact.k_n;
  double sum = 0.0;
  for (const ContactPair& c : contacts_.pairs()) {
    if (c.bonded) continue;
    const double l = std::hypot(p.x[c.b] - p.x[c.a], p.y[c.b] - p.y[c.a]);
    const double overlap = p.radius[c.a] + p.radius[c.b] - l;
    if (overlap > 0.0) sum += k * overlap * l;
  }
  for (const WallContact& c : contacts_.wall_contacts()) {
    const WallPoint wp = wall_point(walls_[c.wall], Vec2{p.x[c.index], p.y[c.index]});
    const double overlap = p.radius[c.index] - wp.distance;
    if (overlap > 0.0) sum += k * overlap * (p.radius[c.index] - overlap);
  }
  if (params_.bond) {
    for (const Bond& b : bonds_) {
      const double l = std::hypot(p.x[b.b] - p.x[b.a], p.y[b.b] - p.y[b.a]);
      sum += params_.bond->k_n * (p.radius[b.a] + p.radius[b.b] - l - b.rest_overlap) * l;
    }
  }
  return sum / (2.0 * area * params_.depth);
}

double DemSystem::mean_relative_overlap() const {
  const ParticleStore& p = particles_;
  double sum = 0.0;
  std::size_t n = 0;
  for (const ContactPair& c : contacts_.pairs()) {
    const double overlap =
        p.radius[c.a] + p.radius[c.b] - std::hypot(p.x[c.b] - p.x[c.a], p.y[c.b] - p.y[c.a]);
    if (overlap <= 0.0) continue;
    sum += overlap / std::fmin(p.radius[c.a], p.radius[c.b]);
    ++n;
  }
  return n > 0 ? sum / static_cast<double>(n) : 0.0;
}

double DemSystem::critical_time_step() const {
  double k_max = contact_model_.max_stiffness();
  if (bond_model_) k_max = std::fmax(k_max, bond_model_->max_stiffness());
  return dem::critical_time_step(particles_, k_max);
}

double DemSystem::suggested_time_step(double safety) const {
  if (!(safety > 0.0 && safety <= 1.0))
    throw std::invalid_argument("DEM time step: safety must be in (0, 1]");
  return safety * critical_time_step();
}

Energy DemSystem::energy() const {
  const ParticleStore& p = particles_;
  const Vec2 g = params_.motion.gravity;
  Energy e;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.is_ghost(i)) continue;
    e.translational += 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i]);
    e.rotational += 0.5 * p.inertia[i] * p.omega[i] * p.omega[i];
    e.gravitational -= p.mass[i] * (g.x * p.x[i] + g.y * p.y[i]);
  }
  for (const ContactPair& c : contacts_.pairs()) {
    if (c.bonded) continue;
    const double overlap =
        p.radius[c.a] + p.radius[c.b] - std::hypot(p.x[c.b] - p.x[c.a], p.y[c.b] - p.y[c.a]);
    e.contact += contact_model_.elastic_energy(overlap, c.history);
  }
  for (const WallContact& c : contacts_.wall_contacts()) {
    const WallPoint wp = wall_point(walls_[c.wall], Vec2{p.x[c.index], p.y[c.index]});
    e.contact += contact_model_.elastic_energy(p.radius[c.index] - wp.distance, c.history);
  }
  if (bond_model_) {
    for (const Bond& b : bonds_) {
      const double overlap =
          p.radius[b.a] + p.radius[b.b] - std::hypot(p.x[b.b] - p.x[b.a], p.y[b.b] - p.y[b.a]);
      e.bond += bond_model_->elastic_energy(overlap - b.rest_overlap, b.history);
    }
  }
  return e;
}

std::int64_t DemSystem::first_nonfinite_particle() const {
  const ParticleStore& p = particles_;
  std::int64_t bad = -1;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const bool finite = std::isfinite(p.x[i]) && std::isfinite(p.y[i]) && std::isfinite(p.vx[i]) &&
                        std::isfinite(p.vy[i]) && std::isfinite(p.omega[i]);
    if (!finite && (bad < 0 || p.id[i] < bad)) bad = p.id[i];
  }
  return bad;
}

double DemSystem::max_relative_overlap() const { return worst_overlap().ratio; }

DemSystem::Overlap DemSystem::worst_overlap() const {
  const ParticleStore& p = particles_;
  Overlap worst;
  for (const ContactPair& c : contacts_.pairs()) {
    // Most listed pairs are apart: a squared distance clearly beyond the radii skips hypot (the coupled
    // scenes call this every lattice step), and the pairs that touch get the same value as before.
    const double dx = p.x[c.b] - p.x[c.a], dy = p.y[c.b] - p.y[c.a], reach = p.radius[c.a] + p.radius[c.b];
    if (dx * dx + dy * dy > reach * reach * (1.0 + 1e-9)) continue;
    const double overlap = reach - std::hypot(dx, dy);
    const double ratio = overlap / std::fmin(p.radius[c.a], p.radius[c.b]);
    if (ratio > worst.ratio)
      worst = {ratio, c.id_a, c.id_b, -1, 0.5 * (p.x[c.a] + p.x[c.b]), 0.5 * (p.y[c.a] + p.y[c.b])};
  }
  for (const WallContact& c : contacts_.wall_contacts()) {
    const WallPoint wp = wall_point(walls_[c.wall], Vec2{p.x[c.index], p.y[c.index]});
    const double ratio = (p.radius[c.index] - wp.distance) / p.radius[c.index];
    if (ratio > worst.ratio) worst = {ratio, c.id, -1, c.wall, p.x[c.index], p.y[c.index]};
  }
  return worst;
}

std::size_t DemSystem::active_contacts() const {
  const ParticleStore& p = particles_;
  std::size_t count = 0;
  for (const ContactPair& c : contacts_.pairs()) {
    if (c.bonded) continue;
    const double reach = p.radius[c.a] + p.radius[c.b];
    if (std::hypot(p.x[c.b] - p.x[c.a], p.y[c.b] - p.y[c.a]) < reach) ++count;
  }
  for (const WallContact& c : contacts_.wall_contacts())
    if (wall_point(walls_[c.wall], Vec2{p.x[c.index], p.y[c.index]}).distance < p.radius[c.index]) ++count;
  return count;
}

}  // namespace bplbm::dem

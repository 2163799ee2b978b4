// The serial core of the bonded particle model (docs/model.md §6): particles, walls, bonds and contacts, and
// one time step as a list of named stages. Not collective; nothing here knows MPI or the lattice. A
// decomposed run adds a Halo (dem/particle_exchange.hpp) that keeps ghost copies of the neighbours' particles
// current: interactions are keyed by global ids, summed in the order of those ids, and pairs involving ghosts
// are computed like any other (forces on ghosts are simply not integrated here), so that an owned particle
// sees the same sums, bit for bit, however the particles are spread over ranks.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "bplbm/dem/bond_model.hpp"
#include "bplbm/dem/contact_list.hpp"
#include "bplbm/dem/contact_model.hpp"
#include "bplbm/dem/integrator.hpp"
#include "bplbm/dem/particles.hpp"
#include "bplbm/dem/walls.hpp"

namespace bplbm::dem {

struct DemParams {
  double depth = 1.0;  // disc thickness [m]
  double skin = -1.0;  // extra neighbour reach [m], >= 0; must be set
  MotionParams motion{};
  ContactParams contact{};
  std::optional<BondParams> bond{};  // unset: no bonds may be created

  /// Throws std::invalid_argument naming the offending parameter.
  void validate() const;
};

/// The whole evolving state of a DemSystem at a step boundary, as plain arrays (for checkpoints): the
/// particles with their forces (the next half-kick uses them), the bonds with their histories, every bond
/// failure so far, the tangential histories of the listed contacts, and the step count and time. Together
/// with the same parameters and walls, restore() continues bit for bit. Particle arrays are in local order.
struct DemState {
  std::vector<std::int64_t> id;
  std::vector<std::uint32_t> flags;
  std::vector<double> x, y, vx, vy, theta, omega, radius, mass, inertia, fx, fy, torque, fx_ext, fy_ext,
      torque_ext;
  std::vector<Bond> bonds;
  std::vector<BondBreak> breaks;
  std::vector<ContactPair> pairs;
  std::vector<WallContact> wall_contacts;
  std::int64_t step = 0;
  double time = 0.0;
};

/// Energies [J] of the owned particles and of the interactions held here.
struct Energy {
  double translational = 0.0;  // sum m v^2 / 2
  double rotational = 0.0;     // sum I omega^2 / 2
  double contact = 0.0;        // elastic energy of open contacts, particle-particle and particle-wall
  double bond = 0.0;           // elastic energy of intact bonds
  double gravitational = 0.0;  // -sum m g_eff . x (zero level at the origin)
  double kinetic() const { return translational + rotational; }
  double elastic() const { return contact + bond; }
  double total() const { return kinetic() + elastic() + gravitational; }
};

class DemSystem;

/// Keeps the ghosts of a decomposed system current (dem/particle_exchange.hpp). DemSystem::step() calls
/// update() after the drift, before the neighbour list and the forces; it may move particles between ranks
/// and replace the ghosts (restore()), or only refresh the ghosts' positions and velocities.
class Halo {
 public:
  virtual ~Halo() = default;
  virtual void update(DemSystem& sys) = 0;
};

class DemSystem {
 public:
  /// Validates the parameters (throws std::invalid_argument).
  explicit DemSystem(const DemParams& params);

  const DemParams& params() const { return params_; }
  /// Particles may be added or changed between steps; positions changed by hand are seen at the next step.
  ParticleStore& particles() { return particles_; }
  const ParticleStore& particles() const { return particles_; }
  void add_wall(const Wall& wall);
  /// Replaces wall `index` (a moving or shrinking wall, between steps); the contact list is rebuilt at the
  /// next step, keeping the histories. Throws std::out_of_range for a bad index.
  void set_wall(std::size_t index, const Wall& wall);
  const std::vector<Wall>& walls() const { return walls_; }

  /// Bonds every pair not yet bonded whose gap |x_b - x_a| - r_a - r_b is below tolerance [m] (>= 0), ghost
  /// pairs excepted. Returns the number of new bonds. Throws std::logic_error without bond parameters.
  /// `rest_at_current`: each new bond's rest state is the pair's present overlap (no force at creation)
  /// instead of the touching pair.
  std::size_t create_bonds(double tolerance, bool rest_at_current = false);
  const std::vector<Bond>& bonds() const { return bonds_; }
  /// Every bond failure so far, in order.
  const std::vector<BondBreak>& bond_breaks() const { return breaks_; }

  /// One step of dt [s]: kick(dt/2) -> drift(dt) -> [halo] -> neighbours -> forces (zero, bonds, contacts,
  /// walls) -> kick(dt/2), the external force and gravity entering in the kicks.
  void step(double dt);
  /// The halo of a decomposed run (not owned; null: none). With a halo, step() is collective.
  void set_halo(Halo* halo) { halo_ = halo; }
  Halo* halo() const { return halo_; }
  /// True if update_neighbours() would rebuild the contact list (a particle moved more than skin / 2, the
  /// layout or the walls changed).
  bool neighbours_stale() const;
  const ContactList& contact_list() const { return contacts_; }

  // The stages of step(), for callers that interleave their own (ghost exchange, coupling).
  /// Rebuilds the contact list if it is out of date (and refreshes bond indices after a layout change).
  void update_neighbours();
  /// Zeroes the contact accumulators, then adds bond, contact and wall forces, advancing the tangential
  /// histories over dt_history [s] (0 for a force evaluation that is not a step). A bonded pair feels only
  /// its bond. Bonds that fail are removed and recorded with the current step() count and time (appending to
  /// the break list is the loop's only allocation), and the pair meets the contact law in this same
  /// evaluation. A failure is recorded where the bond's first particle (id_a) is owned, so that a bond
  /// computed on two ranks is recorded once.
  void compute_forces(double dt_history);

  /// The state to continue from (see DemState). Computes the forces first if they are not current.
  DemState state();
  /// Replaces particles, bonds, breaks, contact histories, step count and time by `s` (from state() of a
  /// system with the same parameters and walls). Throws std::invalid_argument for inconsistent arrays, a
  /// bond or contact naming a particle not in `s`, or a wall index out of range. `forces_valid` = false: the
  /// stored forces are not used (they are computed before the next step), e.g. for a sample taken into a
  /// scene with other walls or laws.
  void restore(const DemState& s, bool forces_valid = true);

  /// Removes the particles with these ids (ids not held are ignored) with their bonds (not recorded as
  /// breaks) and contacts; the contact list is rebuilt at the next step. Returns how many were removed.
  std::size_t remove_particles(const std::vector<std::int64_t>& ids);
  /// Scales every radius by `factor` > 0 at constant density (mass by factor^2, inertia by factor^4), e.g.
  /// for consolidation by radius expansion. The contact list is rebuilt at the next step, unless
  /// `keep_contacts`: the caller vouches that the radii have grown by less than a quarter of the skin since
  /// the last rebuild (the list's reach stays sufficient).
  void scale_radii(double factor, bool keep_contacts = false);
  /// Sets every radius (one per particle, in local order; each > 0) at constant density.
  void set_radii(const std::vector<double>& radii);
  /// Mean stress -(sigma_xx + sigma_yy) / 2 [Pa], positive in compression, of the elastic normal forces
  /// (linear springs: k_n overlap for contacts and walls, K_n^b (overlap - rest) for bonds) over `area`
  /// [m^2] x depth: (1 / (2 A depth)) sum f_n l, l the centre distance (walls: the centre's distance to
  /// the contact point).
  double mean_stress(double area) const;
  /// Mean overlap / smaller radius over the unbonded touching pairs and bonded pairs in compression (0
  /// if none).
  double mean_relative_overlap() const;

  std::int64_t step_count() const { return step_; }
  double time() const { return time_; }

  /// 2 sqrt(m_min / k_max) [s], k_max over the contact law and the bond law (if set).
  double critical_time_step() const;
  /// safety * critical_time_step(), 0 < safety <= 1 (docs/model.md §6.9; default 0.1).
  double suggested_time_step(double safety = 0.1) const;

  Energy energy() const;
  /// Smallest id of a particle whose position, velocity or angular velocity is not finite; -1 if none
  /// (stability guard, docs/model.md §8).
  std::int64_t first_nonfinite_particle() const;
  /// Largest overlap / smaller radius over contacts and walls (stability guard, docs/model.md §8).
  double max_relative_overlap() const;
  /// The same with where: the pair (id_b = -1: particle id_a on wall `wall`) and the contact point [m].
  struct Overlap {
    double ratio = 0.0;
    std::int64_t id_a = -1, id_b = -1;
    std::int32_t wall = -1;
    double x = 0.0, y = 0.0;
  };
  Overlap worst_overlap() const;
  /// worst_overlap() as the last force evaluation found it, at the positions it saw (after step(): the
  /// step's end), recorded while the forces were made instead of in a pass of its own; the ratio may
  /// differ from worst_overlap()'s by an ulp (a square root where that takes hypot).
  const Overlap& force_overlap() const { return force_overlap_; }
  /// Number of pairs and wall contacts with a positive overlap.
  std::size_t active_contacts() const;

 private:
  void refresh_bond_indices();
  /// Particle i's radius times `factor` at constant density.
  void resize(std::size_t i, double factor);

  DemParams params_;
  ContactModel contact_model_;
  std::optional<BondModel> bond_model_;
  ParticleStore particles_;
  std::vector<Wall> walls_;
  std::vector<Bond> bonds_;  // sorted by (id_a, id_b)
  std::vector<BondBreak> breaks_;
  ContactList contacts_;
  std::uint64_t bond_layout_ = ~std::uint64_t{0};
  bool forces_current_ = false;
  Overlap force_overlap_;  // compute_forces()
  Halo* halo_ = nullptr;
  std::int64_t step_ = 0;
  double time_ = 0.0;
};

}  // namespace bplbm::dem

// Discs of the bonded particle model (docs/model.md §1.2, §6.1), stored as a structure of arrays. SI units
// throughout. A disc has thickness `depth` (default 1 m): its mass is rho_s pi r^2 depth, and every force and
// stiffness in the DEM module refers to the whole disc of that thickness (with depth = 1 m, per metre of
// depth).
//
// Particles are identified by a global id that never changes; the local index (position in the arrays) may
// change when particles are added or removed (later: migration between ranks), and layout_version() tells
// when. Interactions are keyed by global ids so that they survive re-indexing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace bplbm::dem {

/// Bits of ParticleStore::flags.
enum ParticleFlag : std::uint32_t {
  /// A copy of a particle owned elsewhere (another rank): takes part in forces, is not integrated here.
  kGhost = 1u << 0,
  /// Kinematic: moves with its prescribed velocity and angular velocity; forces do not change them.
  kFixed = 1u << 1,
  /// A mark a scene's analysis sets (the wellbore's eroded grains): travels with the particle between ranks
  /// and into checkpoints; the DEM ignores it.
  kMarked = 1u << 2,
};

/// Initial state of one disc.
struct DiscSpec {
  std::int64_t id = 0;
  double x = 0.0, y = 0.0;    // centre [m]
  double radius = 0.0;        // [m]
  double density = 0.0;       // rho_s [kg/m^3]
  double vx = 0.0, vy = 0.0;  // [m/s]
  double omega = 0.0;         // [rad/s], counter-clockwise positive
  double theta = 0.0;         // [rad]
  std::uint32_t flags = 0;
};

/// Structure of arrays of discs. The arrays are public for the kernels; resize them only through add(),
/// swap_remove() and clear(), which keep them the same length and the id index current. Not thread-safe.
class ParticleStore {
 public:
  /// depth [m] > 0; throws std::invalid_argument otherwise.
  explicit ParticleStore(double depth = 1.0);

  double depth() const { return depth_; }
  std::size_t size() const { return id.size(); }
  void reserve(std::size_t n);

  /// Appends a disc and returns its local index: m = rho_s pi r^2 depth, I = m r^2 / 2. Throws
  /// std::invalid_argument for a radius or density that is not positive and finite, or an id already present.
  std::size_t add(const DiscSpec& spec);
  /// Removes particle i by moving the last one into its place (for migration). Changes layout_version().
  void swap_remove(std::size_t i);
  void clear();

  /// Local index of a global id, -1 if not held here.
  std::ptrdiff_t index_of(std::int64_t global_id) const;
  /// Changes whenever a local index may have changed meaning (add, remove, clear).
  std::uint64_t layout_version() const { return layout_version_; }

  bool is_ghost(std::size_t i) const { return (flags[i] & kGhost) != 0; }
  bool is_fixed(std::size_t i) const { return (flags[i] & kFixed) != 0; }
  /// Owned (not a ghost) and free (not fixed): integrated from forces.
  bool is_free(std::size_t i) const { return (flags[i] & (kGhost | kFixed)) == 0; }
  /// Largest radius held (0 when empty).
  double max_radius() const;

  // Per-particle state. Angles and angular velocities are counter-clockwise positive.
  std::vector<std::int64_t> id;
  std::vector<std::uint32_t> flags;
  std::vector<double> x, y;          // centre [m]
  std::vector<double> vx, vy;        // velocity [m/s]
  std::vector<double> theta, omega;  // orientation [rad], angular velocity [rad/s]
  std::vector<double> radius;        // [m]
  std::vector<double> mass;          // [kg]
  std::vector<double> inertia;       // moment of inertia about the centre, m r^2 / 2 [kg m^2]
  /// Contact and bond force [N] and torque [N m], zeroed and summed by the DEM every step.
  std::vector<double> fx, fy, torque;
  /// External force [N] and torque [N m] (fluid, imposed loads): set by others, never cleared by the DEM.
  std::vector<double> fx_ext, fy_ext, torque_ext;

 private:
  double depth_;
  std::uint64_t layout_version_ = 0;
  std::unordered_map<std::int64_t, std::size_t> index_;
};

}  // namespace bplbm::dem

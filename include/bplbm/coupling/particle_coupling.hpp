// Two-way coupling of moving particles with the fluid (docs/model.md §5.8): before each lattice step the
// discs' cells are re-covered with their current positions and rigid-body velocities (partially saturated
// cells); after it the momentum the cells gave the solids becomes each disc's external force and torque, and
// the DEM advances over the lattice step in `substeps` steps.
//
// The DEM is replicated (every rank holds every disc; the per-disc sums are reduced over all ranks) or
// spread by a dem::ParticleExchange (docs/model.md §9): then each rank covers its owned and ghost discs,
// and each ghost's sums go back to its owner along the ghost lists (neighbour messages only). Each cell's
// momentum is rounded to a multiple of 2^-44 (lbm/momentum_rounding.hpp), so the sums are exact in any
// order and the particle state is bitwise the same on any rank count. The coverage keeps one slot per disc
// held, by global id, so that discs arriving, leaving or removed change only their own cells; a ghost that
// arrives brings the place its fractions were last computed (coupling.cover_tolerance) from its owner.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "bplbm/core/units.hpp"
#include "bplbm/coupling/coverage.hpp"
#include "bplbm/coupling/field_coverage.hpp"
#include "bplbm/dem/dem_system.hpp"
#include "bplbm/dem/particle_exchange.hpp"
#include "bplbm/lbm/fluid.hpp"

namespace bplbm::coupling {

struct ParticleCouplingParams {
  double hydraulic_radius_ratio = 1.0;  // the fluid sees a disc of radius ratio * r
  Weighting weighting = Weighting::kLinear;
  double tau = 1.0;                // relaxation time (for the Noble-Torczynski weight)
  int substeps = 1;                // DEM steps per lattice step, dt_dem = dt_lbm / substeps
  double max_overlap_ratio = 0.3;  // stability guard: largest overlap / smaller radius after a lattice step
  // [cells]: a disc's solid fractions are reused while it has moved less than this (FieldCoverage).
  double cover_tolerance = 0.0;
  bool interior_equilibrium = false;  // deep interior cells at equilibrium, taking j - rho U (FieldCoverage)
};

class ParticleCoupling {
 public:
  /// Every particle of `system` is coupled (moving). Covers the fluid's cells at once. Collective.
  /// `exchange`: the system is spread over the ranks by it (null: replicated). It may be distributed after
  /// construction; particles_changed() then follows it.
  ParticleCoupling(lbm::Fluid& fluid, dem::DemSystem& system, const core::Units& units,
                   const ParticleCouplingParams& params,
                   std::shared_ptr<dem::ParticleExchange> exchange = nullptr);
  ~ParticleCoupling();
  ParticleCoupling(const ParticleCoupling&) = delete;
  ParticleCoupling& operator=(const ParticleCoupling&) = delete;

  /// Covers the fluid's owned cells with the discs as they are now (positions, velocities). Throws
  /// std::invalid_argument when a disc covers a pressure or velocity boundary node. Not collective.
  void cover();
  /// cover() for the time loop: collective where the lattice has pressure or velocity nodes, throwing
  /// core::Error (exit 1) on every rank, naming `step`, when a disc covers one of them.
  void cover_checked(std::int64_t step);
  /// After lattice step `step`: the fluid's force and torque on each owned disc into fx_ext, fy_ext,
  /// torque_ext [N, N m], then substeps DEM steps. Collective. Throws core::Error with exit code 3 on every
  /// rank when a fluid force is not finite, or when afterwards a particle's state is not finite or an overlap
  /// exceeds max_overlap_ratio, naming the step and particle.
  void exchange_and_advance(std::int64_t step);
  /// Decomposed runs (nothing otherwise): from now on exchange_and_advance() keeps the result of its
  /// end-of-step checks (a non-finite state, an overlap past the limit) on this rank instead of agreeing it
  /// in a reduction of its own, and the caller agrees take_step_error() in the reduction it makes next,
  /// before the state is used (the outlet's, which every step makes anyway).
  void defer_step_agreement() { defer_agreement_ = exchange_ != nullptr; }
  /// The end-of-step error this rank found in the last exchange_and_advance() ("" if none), once.
  std::string take_step_error() {
    std::string e;
    e.swap(step_error_);
    return e;
  }

  /// After particles were added, removed or spread between steps: the coverage follows the system's
  /// particles by id (the next cover() sees them). After restore_coverage(): every disc's fractions are
  /// computed where the checkpoint says. Collective where decomposed.
  void particles_changed();

  /// Where the coverage last computed each held disc's fractions: x, y, r per particle in local order
  /// (lattice units; r < 0: not yet), for a checkpoint; restore_coverage() hands them back by id at a
  /// restart, and the next particles_changed() (the restart's) computes the fractions there, so that the run
  /// goes on as if it had not stopped.
  std::vector<double> coverage_positions() const;
  void restore_coverage(const std::vector<std::int64_t>& ids, const std::vector<double>& xyr);

  /// Fluid force [N] and torque [N m] on each held disc (local order) from the last exchange_and_advance()
  /// (ghosts: this rank's cells only).
  const std::vector<SolidForce>& fluid_forces() const { return forces_si_; }
  const FieldCoverage& coverage() const { return coverage_; }
  double dem_time_step() const { return dt_dem_; }
  const std::shared_ptr<dem::ParticleExchange>& exchange() const { return exchange_; }

 private:
  /// The held particles' discs into their slots (lattice units, hydraulic radius).
  void update_discs();
  /// Gives every held particle a slot, keeping those of particles still held and freeing the others'.
  /// `forward`: ghosts new here take their fractions' place from the owner (collective).
  void assign_slots(bool forward);
  /// Throws core::Error (exit 3) on every rank if `message` is not empty on some rank (the lowest such
  /// rank's message). Collective where decomposed.
  void agree_unstable(const std::string& message) const;

  lbm::Fluid& fluid_;
  dem::DemSystem& system_;
  core::Units units_;
  ParticleCouplingParams params_;
  std::shared_ptr<dem::ParticleExchange> exchange_;
  double dt_dem_;
  bool open_sides_ = false;       // the lattice has Zou-He nodes somewhere (same on every rank)
  bool defer_agreement_ = false;  // defer_step_agreement()
  std::string step_error_;        // take_step_error()
  lbm::SolidField field_;         // the discs' cells as the lattice reads them (the fluid points at it)
  FieldCoverage coverage_;
  std::vector<lbm::SolidCell> shared_;  // scratch: cells of several discs
  // Slots: per held particle (local order) its slot; per slot the id held (-1: free) and its disc.
  std::vector<std::int32_t> slot_of_;
  std::vector<std::int64_t> id_of_slot_;
  std::vector<std::int32_t> free_slots_;
  std::unordered_map<std::int64_t, std::int32_t> slot_by_id_;
  std::vector<SolidDisc> discs_;
  std::uint64_t layout_ = ~std::uint64_t{0};  // the system's layout the slots follow
  std::uint64_t epoch_ = 0;                   // the exchange's epoch the slots follow
  // Fractions' places from a checkpoint (by id), for the next particles_changed().
  std::unordered_map<std::int64_t, std::array<double, 3>> restored_;
  std::vector<double> sums_, local_;  // scratch: per slot and per held particle, 3 each
  std::vector<SolidForce> forces_si_;
};

}  // namespace bplbm::coupling

// Solid coverage of the lattice and the momentum exchange with the solids (docs/model.md §5): turns discs
// into the lattice's partially saturated cells (weights B and solid velocities per cell), and sums the
// momentum the cells give back into a force and torque per disc.
#pragma once

#include <mpi.h>

#include <map>
#include <string>
#include <vector>

#include "bplbm/core/name_table.hpp"
#include "bplbm/coupling/solid_fraction.hpp"
#include "bplbm/lbm/populations.hpp"
#include "bplbm/lbm/solid_cells.hpp"
#include "bplbm/lbm/solid_field.hpp"
#include "bplbm/parallel/decomposition.hpp"

namespace bplbm::coupling {

/// How a cell's solid fraction epsilon becomes the weight B (key coupling.weighting).
enum class Weighting {
  kNobleTorczynski,  // B = eps (tau - 1/2) / ((1 - eps) + (tau - 1/2)) (Noble & Torczynski 1998)
  kLinear,           // B = eps
};
inline constexpr core::NameTable<Weighting, 2> kWeightings{{
    {"linear", Weighting::kLinear, "B = eps"},
    {"noble-torczynski", Weighting::kNobleTorczynski,
     "B = eps (tau - 1/2) / ((1 - eps) + (tau - 1/2)), Noble & Torczynski 1998, as in Wang et al. 2019; "
     "degenerates as tau -> 1/2"},
}};
static_assert(core::names_are_unique(kWeightings));
/// Throws std::invalid_argument for an unknown name, listing the known ones.
Weighting weighting_from_name(const std::string& name);
const char* weighting_name(Weighting w);  // kWeightings' name
double weight(Weighting w, double epsilon, double tau);

/// What becomes of the cells deep inside a moving disc (key coupling.interior; the `interior` flag of
/// Coverage and FieldCoverage, ParticleCouplingParams::interior_equilibrium).
enum class InteriorRule { kPsm, kEquilibrium };
inline constexpr core::NameTable<InteriorRule, 2> kInteriorRules{{
    {"psm", InteriorRule::kPsm, "partially saturated cells of weight 1, as everywhere else"},
    {"equilibrium", InteriorRule::kEquilibrium,
     "set to the equilibrium of their density and the particle's velocity, the particle taking the "
     "momentum the fluid loses, j - rho U: the partially saturated rule's to first order, without its "
     "collision; docs/model.md §5.7, docs/wellbore.md"},
}};
static_assert(core::names_are_unique(kInteriorRules));
/// Throws std::invalid_argument for an unknown name, listing the known ones.
InteriorRule interior_rule_from_name(const std::string& name);
const char* interior_rule_name(InteriorRule rule);  // kInteriorRules' name

/// A solid disc as the fluid sees it, lattice units: centre, hydraulic radius, velocity, angular velocity.
struct SolidDisc {
  Disc disc;
  double ux = 0.0, uy = 0.0, omega = 0.0;
  /// Orders the shares of a cell with equal fractions (the particle's global id where the solids are
  /// particles), so that a cell does not depend on where its discs sit in the list.
  std::int64_t key = 0;
};

/// covered_cells() clipped to the owned box (global cell indices; empty ranges where they do not meet).
CellRange covered_cells_in(const Disc& disc, const parallel::Box& box);

/// One solid's fraction of a cell.
struct Share {
  double epsilon;
  std::int32_t solid;
};

/// The partially saturated cell at plane offset `offset` from its `n` shares in `list` (sorted here,
/// largest first, ties by solid id; at most lbm::SolidCell::kSlots kept, the rest counted in `lost`;
/// fractions scaled down to add up to at most 1), with the solids' rigid-body velocities at the cell centre.
lbm::SolidCell make_solid_cell(std::ptrdiff_t offset, Share* list, int n, const std::vector<SolidDisc>& discs,
                               const parallel::Box& box, const lbm::LocalGrid& grid, Weighting weighting,
                               double tau, std::int64_t& lost);

/// Coverage of this rank's owned box by fixed and moving discs (docs/model.md §5.6): the solid fractions of
/// the fixed discs are computed once, those of the moving discs at every cells() call. Not collective.
class Coverage {
 public:
  /// `moving[d]` says whether disc d moves (same length as `discs`); fixed discs are covered here.
  /// `tolerance` [cells] >= 0: a moving disc keeps the solid fractions of its last computation while its
  /// centre is within this distance (per axis) of where they were computed and its radius is unchanged
  /// (0: only while it has not moved at all); its solid velocities are always current.
  /// `interior`: the cells deep inside a moving disc (the cell and its 8 neighbours wholly covered, no
  /// other solid there) become lbm::SolidCell::interior cells (interior_collide()) instead of partially
  /// saturated cells of weight 1. Moving grains are covered by FieldCoverage; these two options make the
  /// same cells as a list, the reference its tests compare with.
  Coverage(const std::vector<SolidDisc>& discs, std::vector<bool> moving, const parallel::Box& box,
           const lbm::LocalGrid& grid, Weighting weighting, double tau, double tolerance = 0.0,
           bool interior = false);
  /// The covered cells with every disc as given in `discs` (the fixed ones must not have changed):
  /// see cover().
  std::vector<lbm::SolidCell> cells(const std::vector<SolidDisc>& discs,
                                    std::int64_t* dropped = nullptr) const;
  /// The same into `out` (cleared first; its capacity is reused, so a time loop does not allocate).
  void cells_into(const std::vector<SolidDisc>& discs, std::vector<lbm::SolidCell>& out,
                  std::int64_t* dropped = nullptr) const;

 private:
  using Shares = std::map<std::ptrdiff_t, std::vector<Share>>;  // ordered by cell: independent of disc order
  void add_shares(const SolidDisc& disc, std::int32_t id, Shares& shares) const;
  /// One covered cell from its `n` shares in `list` (sorted here; at most kSlots kept, the rest counted in
  /// `lost`).
  lbm::SolidCell make_cell(std::ptrdiff_t offset, Share* list, int n, const std::vector<SolidDisc>& discs,
                           std::int64_t& lost) const;
  static constexpr int kMaxShares = 16;  // shares gathered per cell before the largest kSlots are kept

  std::vector<bool> moving_;
  parallel::Box box_;
  lbm::LocalGrid grid_;
  Weighting weighting_;
  double tau_;
  std::vector<lbm::SolidCell> fixed_cells_;       // the fixed discs' cells, in cell order
  std::vector<std::int64_t> fixed_lost_;          // shares dropped in each of fixed_cells_
  std::vector<std::vector<Share>> fixed_shares_;  // the shares of each of fixed_cells_
  std::vector<std::int32_t> fixed_index_;         // per plane offset: its entry of fixed_cells_, -1 none

  // Scratch of cells(), kept between calls so that the steady state does not allocate: the moving discs'
  // shares as linked lists per cell.
  struct Link {
    Share share;
    std::int32_t next;
  };
  mutable std::vector<std::int32_t> head_;       // per plane offset: first link, -1 none
  mutable std::vector<std::ptrdiff_t> touched_;  // offsets with a moving share, in the order first touched
  mutable std::vector<Link> links_;
  mutable std::vector<char> fixed_merged_;  // per fixed cell: shared with a moving disc this call

  // The solid fractions of each moving disc in this box, as last computed, and where.
  struct Cached {
    double x = 0.0, y = 0.0, r = -1.0;  // r < 0: none yet
    std::vector<std::pair<std::ptrdiff_t, double>> cells;
    std::vector<std::ptrdiff_t> interior;  // with interior_: the deep interior cells (not in `cells`)
  };
  double tolerance_ = 0.0;
  bool interior_ = false;
  mutable std::vector<std::uint8_t> claims_;  // per plane offset: moving discs whose interior holds it
  mutable std::vector<std::pair<std::ptrdiff_t, std::int32_t>> interior_emit_;  // this call's interior cells
  mutable std::vector<std::int32_t> interior_owner_;  // per plane offset: its interior cell's disc, -1 none
  mutable std::vector<Cached> cache_;
  mutable std::int64_t recomputed_ = 0, reused_ = 0;

 public:
  /// Moving discs whose fractions were computed anew / reused, over all cells() calls.
  std::int64_t recomputed() const { return recomputed_; }
  std::int64_t reused() const { return reused_; }
};

/// Covered cells of this rank's owned box. Fractions of several discs in one cell are kept per slot (at most
/// lbm::SolidCell::kSlots; further ones are dropped and counted in `dropped`) and scaled down so that their
/// sum is at most 1. Not collective.
std::vector<lbm::SolidCell> cover(const std::vector<SolidDisc>& discs, const parallel::Box& box,
                                  const lbm::LocalGrid& grid, Weighting weighting, double tau,
                                  std::int64_t* dropped = nullptr);

/// Force (lattice units, per unit depth) and torque about the disc centre that the fluid exerted in the last
/// step, per disc. Collective: sums over the ranks of `comm`.
struct SolidForce {
  double fx = 0.0, fy = 0.0, torque = 0.0;
};
std::vector<SolidForce> solid_forces(const std::vector<lbm::SolidCell>& cells,
                                     const std::vector<SolidDisc>& discs, const parallel::Box& box,
                                     const lbm::LocalGrid& grid, MPI_Comm comm);
/// The same for moving grains: the momentum the solid field summed in the lattice kernel (field.momentum)
/// plus that of the listed cells `cells`. Collective.
std::vector<SolidForce> solid_forces(const lbm::SolidField& field, const std::vector<lbm::SolidCell>& cells,
                                     const std::vector<SolidDisc>& discs, const parallel::Box& box,
                                     const lbm::LocalGrid& grid, MPI_Comm comm);
/// This rank's part of it, not reduced, into `local`: (fx, fy, torque) per disc, 3 values each, each cell's
/// share rounded (lbm/momentum_rounding.hpp) so that parts add up exactly in any order. Not collective; no
/// allocation once `local` has been as large.
void local_solid_forces(const lbm::SolidField& field, const std::vector<lbm::SolidCell>& cells,
                        const std::vector<SolidDisc>& discs, const parallel::Box& box,
                        const lbm::LocalGrid& grid, std::vector<double>& local);

}  // namespace bplbm::coupling

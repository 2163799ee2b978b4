// Coverage of a rank's owned box by many moving discs as a dense solid field (lbm::SolidField, docs/model.md
// §5.6, §5.9): the per-cell codes and weights are kept between steps and changed only where a disc's solid
// fractions were computed anew; each disc's velocity goes to the field every step and the kernel makes the
// cell velocities from it. Cells covered by two or more discs become SolidCells of the list path, built anew
// every step. The field holds what Coverage::cells() would give for the same discs, tolerance and interior
// rule, cell for cell. Not collective.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "bplbm/coupling/coverage.hpp"
#include "bplbm/lbm/solid_field.hpp"

namespace bplbm::coupling {

class FieldCoverage {
 public:
  /// `solids` discs, all moving. `tolerance` and `interior` as for Coverage. `field` is sized and cleared
  /// here (every cell kNone).
  FieldCoverage(std::size_t solids, const parallel::Box& box, const lbm::LocalGrid& grid, Weighting weighting,
                double tau, double tolerance, bool interior, lbm::SolidField& field);

  /// Slots for `solids` discs (at least as many as now): the new slots are empty.
  void resize(std::size_t solids, lbm::SolidField& field);
  std::size_t solids() const { return cache_.size(); }
  /// Empties slot `d` (its disc left): its cells are freed at once, the field is brought up to date by
  /// the next update().
  void vacate(std::size_t d);
  /// Computes slot `d`'s fractions at (x, y, r) (lattice units; r < 0: none yet), as if update() had last
  /// computed them there: for a disc that arrives with the place its fractions were computed elsewhere.
  void place(std::size_t d, double x, double y, double r);
  /// Where slot `d`'s fractions were last computed (r < 0: not yet, or empty).
  Disc anchor(std::size_t d) const { return {cache_[d].x, cache_[d].y, cache_[d].r}; }

  /// Brings `field` up to date with `discs` (one per slot; a disc of radius < 0 is an empty slot, whose
  /// cells are freed) and puts the cells of
  /// several discs into `shared` (cleared first, in cell order); the field's momentum is zeroed. Shares
  /// beyond lbm::SolidCell::kSlots are dropped and counted in `dropped`.
  void update(const std::vector<SolidDisc>& discs, lbm::SolidField& field,
              std::vector<lbm::SolidCell>& shared, std::int64_t* dropped = nullptr);

  /// Where each disc's fractions were last computed: x, y, r per disc (lattice units; r < 0: not yet).
  std::vector<double> cached_positions() const;
  /// Computes each disc's fractions where `xyr` (from cached_positions()) says, as if update() had
  /// computed them there, so that a restart goes on from the same cached fractions as the run it continues
  /// (with cover_tolerance > 0 they depend on where each disc was when last recomputed).
  void restore_cache(const std::vector<double>& xyr, lbm::SolidField& field);

  /// Discs whose fractions were computed anew / reused, over all update() calls.
  std::int64_t recomputed() const { return recomputed_; }
  std::int64_t reused() const { return reused_; }

 private:
  struct Entry {
    std::ptrdiff_t offset;
    double epsilon;
    bool deep;  // the cell and its 8 neighbours lie wholly inside the disc
  };
  struct Cached {
    double x = 0.0, y = 0.0, r = -1.0;  // r < 0: none yet
    std::vector<Entry> cells;           // in plane order
  };
  void compute(const Disc& disc, std::vector<Entry>& out) const;
  void resolve(lbm::SolidField& field);  // the codes, weights and run classes of the touched cells
  void add(std::ptrdiff_t offset, std::int32_t id, double epsilon, bool deep);
  void remove(std::ptrdiff_t offset, std::int32_t id);
  void touch(std::ptrdiff_t offset);
  /// The fraction of solid `id` in cell `offset`, from its cached position.
  Entry entry_of(std::int32_t id, std::ptrdiff_t offset) const;

  parallel::Box box_;
  lbm::LocalGrid grid_;
  Weighting weighting_;
  double tau_;
  double tolerance_;
  bool interior_;
  // Per plane offset: how many discs cover the cell, the XOR of (id + 1) over them (so the one disc of a
  // cell covered once), and the last disc added with its fraction (reused when that disc is the one).
  std::vector<std::uint16_t> count_;
  std::vector<std::int32_t> key_;
  std::vector<std::int32_t> last_id_;
  std::vector<Entry> last_;
  std::vector<char> dirty_flag_;
  std::vector<std::ptrdiff_t> dirty_;
  std::vector<char> run_dirty_;  // per run of eight (lbm::SolidField::runs)
  std::vector<std::size_t> dirty_runs_;
  std::map<std::ptrdiff_t, std::vector<std::int32_t>> members_;  // cells of two or more discs
  std::vector<Cached> cache_;
  std::vector<Entry> scratch_;  // a recomputed disc's new cells
  std::vector<Share> shares_;   // a shared cell's shares
  std::int64_t recomputed_ = 0, reused_ = 0;
};

}  // namespace bplbm::coupling

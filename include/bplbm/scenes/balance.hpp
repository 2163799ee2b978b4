// The work of a coupled lattice estimated from its grains, for ownership ranges that balance it
// (domain.balance = "grains"; docs/model.md §9).
#pragma once

#include <cstdint>
#include <vector>

#include "bplbm/dem/particles.hpp"
#include "bplbm/parallel/decomposition.hpp"

namespace bplbm::scenes {

/// Cost of a cell relative to a fluid cell's, by the class of its run of eight (the defaults are those of
/// domain.balance_edge_cost and domain.balance_interior_cost).
struct CellCosts {
  double edge = 2.5;      // a run with a grain's edge (a cell partly covered)
  double interior = 1.1;  // a run wholly inside grains
};

/// The estimated work of every run of eight cells of an nx × ny lattice of spacing h [m] (cell (i, j) centred
/// at ((i + 1/2) h, (j + 1/2) h)), for discs seen with radius ratio × r. The field kernel takes a row in runs
/// of eight from column 0 (the boxes start at multiples of 8): a run with a cell partly covered costs
/// `edge` per cell, a run wholly covered `interior`, any other run 1.
class CostMap {
 public:
  CostMap(std::int64_t nx, std::int64_t ny, double h, const dem::ParticleStore& particles, double ratio,
          CellCosts costs);
  /// Per column and per row, for parallel::Decomposition.
  parallel::Costs marginals() const;
  /// marginals() and the work of every run of eight (Costs::runs): the cuts then lower the largest box.
  parallel::Costs costs() const;
  /// The largest box's work over the mean box's: 1 is a perfect balance.
  double imbalance(const std::vector<parallel::Box>& boxes) const;
  /// Fractions of the runs of eight with a grain's edge and wholly inside grains.
  double edge_runs() const { return edge_runs_; }
  double interior_runs() const { return interior_runs_; }

 private:
  double cell(std::int64_t i, std::int64_t j) const {
    return run_cost_[static_cast<std::size_t>(j * runs_x_ + i / 8)];
  }
  std::int64_t nx_, ny_, runs_x_;
  std::vector<float> run_cost_;  // per cell of each run, row by row
  double edge_runs_ = 0.0, interior_runs_ = 0.0;
};

}  // namespace bplbm::scenes

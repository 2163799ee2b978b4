// Linked-cell neighbour search (docs/model.md §6.8): points binned into square cells over their bounding box,
// so that all pairs closer than the cell size are found in O(N) by looking at each cell and its neighbours.
// The binning (build) allocates and belongs to setup or list rebuilds; the visits are allocation-free.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace bplbm::dem {

class CellList {
 public:
  /// Bins the points (x[i], y[i]) into cells of side >= cell_size [m] (> 0) covering their bounding box. The
  /// side grows where needed to keep the number of cells at most about 4 N. Throws std::invalid_argument for
  /// a non-positive cell size, arrays of different lengths or non-finite coordinates.
  void build(std::span<const double> x, std::span<const double> y, double cell_size);

  std::size_t points() const { return cell_of_.size(); }
  int cells_x() const { return nx_; }
  int cells_y() const { return ny_; }
  double cell_size() const { return size_; }

  /// Calls f(a, b) exactly once for every unordered pair of distinct points a, b in the same or in adjacent
  /// cells (which includes every pair closer than cell_size()).
  template <class F>
  void for_each_candidate_pair(F&& f) const {
    // Half stencil: the cell itself and four of its eight neighbours.
    static constexpr int kDi[4] = {1, -1, 0, 1};
    static constexpr int kDj[4] = {0, 1, 1, 1};
    for (int cj = 0; cj < ny_; ++cj) {
      for (int ci = 0; ci < nx_; ++ci) {
        const int c = ci + nx_ * cj;
        for (std::int32_t s = start_[c]; s < start_[c + 1]; ++s) {
          for (std::int32_t t = s + 1; t < start_[c + 1]; ++t) f(items_[s], items_[t]);
        }
        for (int k = 0; k < 4; ++k) {
          const int ni = ci + kDi[k], nj = cj + kDj[k];
          if (ni < 0 || ni >= nx_ || nj >= ny_) continue;
          const int d = ni + nx_ * nj;
          for (std::int32_t s = start_[c]; s < start_[c + 1]; ++s) {
            for (std::int32_t t = start_[d]; t < start_[d + 1]; ++t) f(items_[s], items_[t]);
          }
        }
      }
    }
  }

 private:
  double x0_ = 0.0, y0_ = 0.0, size_ = 1.0;
  int nx_ = 0, ny_ = 0;
  std::vector<std::int32_t> start_;    // first item of each cell, nx*ny + 1 entries
  std::vector<std::int32_t> items_;    // point indices ordered by cell
  std::vector<std::int32_t> cell_of_;  // cell of each point
  std::vector<std::int32_t> cursor_;   // scratch for the counting sort
};

}  // namespace bplbm::dem

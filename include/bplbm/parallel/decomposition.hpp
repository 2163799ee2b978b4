// Block decomposition of a 2D lattice over MPI ranks, through a PETSc DMDA (docs/model.md §9).
// Generic: knows neither fluid nor grains. Only the decomposition and the neighbour ranks are taken from
// PETSc; no PETSc vectors are created, so no halo exchange copies the interior.
#pragma once

#include <mpi.h>

#include <array>
#include <cstdint>
#include <vector>

namespace bplbm::parallel {

/// The box of cells one rank owns, in global cell indices, x fastest.
struct Box {
  std::int64_t xs = 0, ys = 0;  // first owned cell
  std::int64_t xm = 0, ym = 0;  // owned extent
};

/// Neighbour offsets in the order used throughout: index d = (dy + 1) * 3 + (dx + 1), d = 4 is self.
inline constexpr int neighbour_index(int dx, int dy) { return (dy + 1) * 3 + (dx + 1); }

/// Work per column and per row of the lattice (any unit), for ownership ranges that give every rank about the
/// same share of it (the x cuts from the columns' prefix sum, the y cuts from the rows'). An empty vector:
/// every cell costs the same along that axis.
struct Costs {
  std::vector<double> columns;  // nx values, or none
  std::vector<double> rows;     // ny values, or none
  /// Optional, with both of the above: the work of every run of `run` columns of every row (ceil(nx / run)
  /// values per row, row by row). The cuts then start from the marginals' and move, the x cuts and the y
  /// cuts in turn, to lower the largest box's work (refine_cuts()); the x cuts stay at multiples of `run`.
  std::vector<double> runs;
  int run = 8;
};

/// Cuts of a grid of bx × by blocks of work (`work`, row by row) into the boxes of an m × n process grid, as
/// block indices: x_cuts holds m + 1 values from 0 to bx, y_cuts n + 1 from 0 to by. From the cuts given,
/// the x cuts and then the y cuts are chosen in turn, each as the partition that minimises the largest box's
/// work while the other axis's cuts are held (a bottleneck partition, by bisection on the bound and a
/// greedy fill), until neither lowers it. A tensor-product grid (a DMDA's) cannot balance a cost that varies
/// along both axes the way the marginals' cuts assume it does; this finds the best such grid near them.
/// Returns the largest box's work; deterministic (the same on every rank).
double refine_cuts(const std::vector<double>& work, std::int64_t bx, std::int64_t by,
                   std::vector<std::int64_t>& x_cuts, std::vector<std::int64_t>& y_cuts);

class Decomposition {
 public:
  /// Collective. Splits an nx × ny lattice over `comm`; honours -da_processors_x/-da_processors_y when `comm`
  /// is PETSC_COMM_WORLD. Every box starts at a column that is a multiple of `column_align` where the
  /// lattice is wide enough: 8, the lattice kernel's run, makes the fluid bitwise the same on any rank count
  /// (docs/rank-invariance.md); 1 keeps PETSc's even split. With `costs` the cuts split the work evenly
  /// instead of the cells (the same on every rank: the caller computes them alike). Throws core::InputError
  /// when the options do not fit the rank count or the lattice is too small for it.
  Decomposition(MPI_Comm comm, std::int64_t nx, std::int64_t ny, bool periodic_x, bool periodic_y,
                int column_align = 8, const Costs& costs = {});
  ~Decomposition();
  Decomposition(const Decomposition&) = delete;
  Decomposition& operator=(const Decomposition&) = delete;

  MPI_Comm comm() const { return comm_; }
  int rank() const { return rank_; }
  int size() const { return size_; }
  std::int64_t nx() const { return nx_; }
  std::int64_t ny() const { return ny_; }
  bool periodic_x() const { return periodic_x_; }
  bool periodic_y() const { return periodic_y_; }
  const Box& box() const { return box_; }
  int procs_x() const { return px_; }
  int procs_y() const { return py_; }
  /// Rank of the neighbour at offset (dx, dy), or MPI_PROC_NULL at a non-periodic edge. (0, 0) is this rank.
  int neighbour(int dx, int dy) const { return neighbours_[neighbour_index(dx, dy)]; }
  /// Owned boxes of all ranks (same on every rank).
  const std::vector<Box>& all_boxes() const { return all_boxes_; }

 private:
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  std::int64_t nx_, ny_;
  bool periodic_x_, periodic_y_;
  int px_ = 1, py_ = 1;
  Box box_;
  std::array<int, 9> neighbours_{};
  std::vector<Box> all_boxes_;
  void* dm_ = nullptr;  // PETSc DM, kept opaque so this header needs no PETSc
};

}  // namespace bplbm::parallel

#include "bplbm/parallel/decomposition.hpp"

#include <petscdmda.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"

namespace bplbm::parallel {
namespace {

// PETSc errors here are setup failures (not user input): report them as a generic error (exit 1).
void check(PetscErrorCode ierr, const char* what) {
  if (ierr != 0) {
    throw core::Error(core::ExitCode::kOther,
                      std::string("PETSc call failed in domain decomposition: ") + what);
  }
}

/// A PETSc option that is a number of ranks, read as text first so that a value that is not a whole number
/// is invalid input (exit 2) named as such, not PETSc's error report.
void read_count_option(const char* name, PetscInt& value, PetscBool& set) {
  char text[64] = {};
  check(PetscOptionsGetString(nullptr, nullptr, name, text, sizeof text, &set), name);
  if (!set) return;
  const std::string given(text);
  std::size_t used = 0;
  long long n = 0;
  try {
    n = std::stoll(given, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (given.empty() || used != given.size() || n < 1 || n > 1000000000)
    throw core::InputError(std::string("PETSc option ") + name + " '" + given +
                           "': expected a whole number of ranks (>= 1)");
  value = static_cast<PetscInt>(n);
}

/// Cells per part when `n` cells (of `cost` each; empty: 1 each) are cut into `parts`, every cut at the
/// multiple of `align` whose prefix sum of the cost is nearest its share; empty when that leaves a part
/// with no cell (a lattice too narrow for it).
std::vector<PetscInt> balanced_parts(PetscInt n, PetscInt parts, PetscInt align,
                                     const std::vector<double>& cost) {
  std::vector<double> prefix(static_cast<std::size_t>(n) + 1, 0.0);
  for (PetscInt k = 0; k < n; ++k)
    prefix[k + 1] = prefix[k] + (cost.empty() ? 1.0 : cost[static_cast<std::size_t>(k)]);
  std::vector<PetscInt> sizes;
  PetscInt last = 0;
  for (PetscInt i = 1; i <= parts; ++i) {
    PetscInt cut = n;
    if (i < parts) {
      const double share = prefix[n] * static_cast<double>(i) / static_cast<double>(parts);
      // The first multiple of align at or past the share, or the one before it if that is nearer.
      const auto past =
          static_cast<PetscInt>(std::lower_bound(prefix.begin(), prefix.end(), share) - prefix.begin());
      PetscInt above = (past + align - 1) / align * align, below = above - align;
      above = std::min(above, n);
      cut = below > 0 && share - prefix[below] <= prefix[above] - share ? below : above;
    }
    if (cut <= last || cut > n) return {};
    sizes.push_back(cut - last);
    last = cut;
  }
  return sizes;
}

}  // namespace

Decomposition::Decomposition(MPI_Comm comm, std::int64_t nx, std::int64_t ny, bool periodic_x,
                             bool periodic_y, int column_align, const Costs& costs)
    : comm_(comm), nx_(nx), ny_(ny), periodic_x_(periodic_x), periodic_y_(periodic_y) {
  MPI_Comm_rank(comm, &rank_);
  MPI_Comm_size(comm, &size_);
  if (nx < 2 || ny < 2) throw core::InputError("domain.nx and domain.ny must be at least 2 cells");

  // PETSc's own check for too many ranks per axis aborts with a long message; give the user ours first.
  // The -da_processors_* options describe the run on PETSC_COMM_WORLD; a decomposition of another
  // communicator (e.g. a one-rank reference run inside a test) takes PETSc's default grid.
  int compare = MPI_UNEQUAL;
  MPI_Comm_compare(comm, PETSC_COMM_WORLD, &compare);
  const bool use_options = compare == MPI_IDENT || compare == MPI_CONGRUENT;
  PetscInt opt_px = PETSC_DECIDE, opt_py = PETSC_DECIDE;
  PetscBool set_x = PETSC_FALSE, set_y = PETSC_FALSE;
  if (use_options) {
    read_count_option("-da_processors_x", opt_px, set_x);
    read_count_option("-da_processors_y", opt_py, set_y);
  }
  if ((set_x && (opt_px < 1 || size_ % opt_px != 0)) || (set_y && (opt_py < 1 || size_ % opt_py != 0)) ||
      (set_x && set_y && opt_px * opt_py != size_)) {
    auto count = [](PetscBool set, PetscInt n) { return set ? std::to_string(n) : std::string("any"); };
    throw core::InputError("process grid -da_processors_x " + count(set_x, opt_px) + " x -da_processors_y " +
                           count(set_y, opt_py) + " does not fit " + std::to_string(size_) + " rank(s)");
  }
  if ((set_x && opt_px > nx) || (set_y && opt_py > ny) || static_cast<std::int64_t>(size_) > nx * ny) {
    throw core::InputError(core::format("the %lld x %lld lattice is too small for %d ranks",
                                        static_cast<long long>(nx), static_cast<long long>(ny), size_));
  }

  DM da = nullptr;
  const DMBoundaryType bx = periodic_x ? DM_BOUNDARY_PERIODIC : DM_BOUNDARY_NONE;
  const DMBoundaryType by = periodic_y ? DM_BOUNDARY_PERIODIC : DM_BOUNDARY_NONE;
  check(DMDACreate2d(comm, bx, by, DMDA_STENCIL_BOX, static_cast<PetscInt>(nx), static_cast<PetscInt>(ny),
                     PETSC_DECIDE, PETSC_DECIDE, 1, 1, nullptr, nullptr, &da),
        "DMDACreate2d");
  if (use_options) check(DMSetFromOptions(da), "DMSetFromOptions");
  check(DMSetUp(da), "DMSetUp");

  // The field kernel takes a row in runs of 8 cells from the box's first column, and a cell near a grain
  // rounds by its place in the run (docs/rank-invariance.md). Cutting the columns at multiples of 8 puts
  // every cell at the same place on every rank count, so the fluid is bitwise the 1-rank fluid. PETSc
  // chose the process grid above (honouring -da_processors_*); the ranges move (by at most column_align / 2
  // columns per cut for equal costs), and only where the lattice is wide enough.
  if (costs.columns.size() != (costs.columns.empty() ? 0 : static_cast<std::size_t>(nx)) ||
      costs.rows.size() != (costs.rows.empty() ? 0 : static_cast<std::size_t>(ny)))
    throw std::invalid_argument("Decomposition: costs need one value per column and per row");
  if (column_align > 1 || !costs.columns.empty() || !costs.rows.empty()) {
    PetscInt m = 0, n = 0;
    check(DMDAGetInfo(da, nullptr, nullptr, nullptr, nullptr, &m, &n, nullptr, nullptr, nullptr, nullptr,
                      nullptr, nullptr, nullptr),
          "DMDAGetInfo");
    const PetscInt *lx = nullptr, *ly = nullptr;
    check(DMDAGetOwnershipRanges(da, &lx, &ly, nullptr), "DMDAGetOwnershipRanges");
    std::vector<PetscInt> x_parts =
        balanced_parts(static_cast<PetscInt>(nx), m, std::max(column_align, 1), costs.columns);
    if (x_parts.empty()) x_parts = balanced_parts(static_cast<PetscInt>(nx), m, 1, costs.columns);
    if (x_parts.empty()) x_parts.assign(lx, lx + m);
    std::vector<PetscInt> y_parts = costs.rows.empty()
                                        ? std::vector<PetscInt>()
                                        : balanced_parts(static_cast<PetscInt>(ny), n, 1, costs.rows);
    if (y_parts.empty()) y_parts.assign(ly, ly + n);
    if (!std::equal(x_parts.begin(), x_parts.end(), lx) || !std::equal(y_parts.begin(), y_parts.end(), ly)) {
      check(DMDestroy(&da), "DMDestroy");
      check(DMDACreate2d(comm, bx, by, DMDA_STENCIL_BOX, static_cast<PetscInt>(nx), static_cast<PetscInt>(ny),
                         m, n, 1, 1, x_parts.data(), y_parts.data(), &da),
            "DMDACreate2d with chosen ownership ranges");
      check(DMSetUp(da), "DMSetUp");
    }
  }
  dm_ = da;

  PetscInt xs, ys, xm, ym;
  check(DMDAGetCorners(da, &xs, &ys, nullptr, &xm, &ym, nullptr), "DMDAGetCorners");
  box_ = Box{xs, ys, xm, ym};
  PetscInt m, n;
  check(DMDAGetInfo(da, nullptr, nullptr, nullptr, nullptr, &m, &n, nullptr, nullptr, nullptr, nullptr,
                    nullptr, nullptr, nullptr),
        "DMDAGetInfo");
  px_ = static_cast<int>(m);
  py_ = static_cast<int>(n);

  // DMDAGetNeighbors lists the 3 x 3 block row by row from (-1, -1), x fastest, -1 where there is none.
  const PetscMPIInt* nb = nullptr;
  check(DMDAGetNeighbors(da, &nb), "DMDAGetNeighbors");
  for (int d = 0; d < 9; ++d) neighbours_[d] = nb[d] < 0 ? MPI_PROC_NULL : nb[d];

  std::int64_t mine[4] = {box_.xs, box_.ys, box_.xm, box_.ym};
  std::vector<std::int64_t> all(4 * static_cast<std::size_t>(size_));
  MPI_Allgather(mine, 4, MPI_INT64_T, all.data(), 4, MPI_INT64_T, comm);
  all_boxes_.resize(static_cast<std::size_t>(size_));
  for (int r = 0; r < size_; ++r) {
    all_boxes_[r] = Box{all[4 * r], all[4 * r + 1], all[4 * r + 2], all[4 * r + 3]};
  }
}

Decomposition::~Decomposition() {
  if (dm_ != nullptr) {
    DM da = static_cast<DM>(dm_);
    DMDestroy(&da);
  }
}

}  // namespace bplbm::parallel

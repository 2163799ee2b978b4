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

/// The largest group sum of items 0..K-1 (each `parts` values, item k's at values[k * parts]) split at
/// `cuts`, component by component.
double bottleneck(const std::vector<double>& values, std::size_t parts,
                  const std::vector<std::int64_t>& cuts) {
  double worst = 0.0;
  std::vector<double> sum(parts);
  for (std::size_t g = 0; g + 1 < cuts.size(); ++g) {
    std::fill(sum.begin(), sum.end(), 0.0);
    for (std::int64_t k = cuts[g]; k < cuts[g + 1]; ++k)
      for (std::size_t p = 0; p < parts; ++p) sum[p] += values[static_cast<std::size_t>(k) * parts + p];
    for (const double v : sum) worst = std::max(worst, v);
  }
  return worst;
}

/// Cuts of items 0..K-1 into `groups` contiguous non-empty groups, each group's sum at most `bound` in every
/// component, filled greedily (a cut where the next item would pass the bound, or where every item left must
/// be a group of its own); empty when the bound cannot be met.
std::vector<std::int64_t> fill_groups(const std::vector<double>& values, std::size_t parts,
                                      std::int64_t items, std::int64_t groups, double bound) {
  std::vector<std::int64_t> cuts{0};
  std::vector<double> sum(parts, 0.0);
  for (std::int64_t k = 0; k < items; ++k) {
    const double* v = &values[static_cast<std::size_t>(k) * parts];
    bool over = false;
    for (std::size_t p = 0; p < parts; ++p) {
      if (v[p] > bound) return {};
      over = over || sum[p] + v[p] > bound;
    }
    const bool must = items - k == groups - static_cast<std::int64_t>(cuts.size());
    if (k > cuts.back() && (over || must)) {
      cuts.push_back(k);
      if (static_cast<std::int64_t>(cuts.size()) > groups) return {};
      std::fill(sum.begin(), sum.end(), 0.0);
    }
    for (std::size_t p = 0; p < parts; ++p) sum[p] += v[p];
  }
  cuts.push_back(items);
  if (static_cast<std::int64_t>(cuts.size()) != groups + 1) return {};
  return cuts;
}

/// The bottleneck partition of the items into `groups`, replacing `cuts` where it is lower; returns the
/// largest group sum of the cuts kept.
double best_groups(const std::vector<double>& values, std::size_t parts, std::vector<std::int64_t>& cuts) {
  const auto items = static_cast<std::int64_t>(values.size() / parts);
  const auto groups = static_cast<std::int64_t>(cuts.size()) - 1;
  const double current = bottleneck(values, parts, cuts);
  double lo = 0.0, hi = current;
  std::vector<std::int64_t> best;
  for (int it = 0; it < 64 && hi - lo > 1e-12 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    std::vector<std::int64_t> trial = fill_groups(values, parts, items, groups, mid);
    if (trial.empty()) {
      lo = mid;
    } else {
      hi = mid;
      best = std::move(trial);
    }
  }
  if (best.empty()) return current;
  const double found = bottleneck(values, parts, best);
  if (!(found < current)) return current;
  cuts = std::move(best);
  return found;
}

}  // namespace

double refine_cuts(const std::vector<double>& work, std::int64_t bx, std::int64_t by,
                   std::vector<std::int64_t>& x_cuts, std::vector<std::int64_t>& y_cuts) {
  if (work.size() != static_cast<std::size_t>(bx * by) || x_cuts.size() < 2 || y_cuts.size() < 2)
    throw std::invalid_argument("refine_cuts: a block map of bx * by values and at least one part per axis");
  const std::size_t m = x_cuts.size() - 1, n = y_cuts.size() - 1;
  // Items of the x partition: block columns, each with its work in every part of the y cuts; and the same
  // the other way round.
  auto x_items = [&] {
    std::vector<double> v(static_cast<std::size_t>(bx) * n, 0.0);
    for (std::size_t b = 0; b < n; ++b)
      for (std::int64_t j = y_cuts[b]; j < y_cuts[b + 1]; ++j)
        for (std::int64_t i = 0; i < bx; ++i)
          v[static_cast<std::size_t>(i) * n + b] += work[static_cast<std::size_t>(j * bx + i)];
    return v;
  };
  auto y_items = [&] {
    std::vector<double> v(static_cast<std::size_t>(by) * m, 0.0);
    for (std::int64_t j = 0; j < by; ++j)
      for (std::size_t a = 0; a < m; ++a)
        for (std::int64_t i = x_cuts[a]; i < x_cuts[a + 1]; ++i)
          v[static_cast<std::size_t>(j) * m + a] += work[static_cast<std::size_t>(j * bx + i)];
    return v;
  };
  double worst = bottleneck(x_items(), n, x_cuts);
  for (int round = 0; round < 16; ++round) {
    const double before = worst;
    worst = best_groups(x_items(), n, x_cuts);
    worst = best_groups(y_items(), m, y_cuts);
    if (!(worst < before)) break;
  }
  return worst;
}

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
    const PetscInt petsc_m = m, petsc_n = n;  // PETSc's grid; lx and ly are its ranges
    const PetscInt *lx = nullptr, *ly = nullptr;
    check(DMDAGetOwnershipRanges(da, &lx, &ly, nullptr), "DMDAGetOwnershipRanges");
    const int run = costs.run;
    const std::int64_t runs_x = run > 0 ? (nx + run - 1) / run : 0;
    const bool have_runs = !costs.runs.empty() && run == column_align &&
                           costs.runs.size() == static_cast<std::size_t>(runs_x * ny);
    struct Plan {
      std::vector<PetscInt> x_parts, y_parts;
      double largest = 0.0;  // the largest box's estimated work (with the runs' costs), else 0
    };
    // The ranges of an gx × gy grid: the cuts from the marginals (PETSc's even split where there are none or
    // the lattice is too narrow for them), then, with the runs' costs, the tensor cuts of the least largest
    // box.
    auto plan = [&](PetscInt gx, PetscInt gy) {
      Plan p;
      p.x_parts = balanced_parts(static_cast<PetscInt>(nx), gx, std::max(column_align, 1), costs.columns);
      if (p.x_parts.empty()) p.x_parts = balanced_parts(static_cast<PetscInt>(nx), gx, 1, costs.columns);
      if (p.x_parts.empty() && gx == petsc_m) p.x_parts.assign(lx, lx + petsc_m);
      p.y_parts = costs.rows.empty() ? std::vector<PetscInt>()
                                     : balanced_parts(static_cast<PetscInt>(ny), gy, 1, costs.rows);
      if (p.y_parts.empty())
        p.y_parts = gy == petsc_n ? std::vector<PetscInt>(ly, ly + petsc_n)
                                  : balanced_parts(static_cast<PetscInt>(ny), gy, 1, {});
      if (!have_runs || p.x_parts.empty() || p.y_parts.empty() || runs_x < gx) return p;
      std::vector<std::int64_t> xc{0}, yc{0};
      bool aligned = true;
      for (const PetscInt w : p.x_parts) {
        xc.push_back(xc.back() + w);
        aligned = aligned && (xc.back() % run == 0 || xc.back() == nx);
      }
      for (const PetscInt h : p.y_parts) yc.push_back(yc.back() + h);
      if (!aligned) return p;
      for (std::int64_t& c : xc) c = (c + run - 1) / run;
      p.largest = refine_cuts(costs.runs, runs_x, static_cast<std::int64_t>(ny), xc, yc);
      for (std::size_t a = 0; a < p.x_parts.size(); ++a)
        p.x_parts[a] = static_cast<PetscInt>(std::min<std::int64_t>(xc[a + 1] * run, nx) - xc[a] * run);
      for (std::size_t b = 0; b < p.y_parts.size(); ++b)
        p.y_parts[b] = static_cast<PetscInt>(yc[b + 1] - yc[b]);
      return p;
    };
    Plan chosen = plan(m, n);  // PETSc's grid always has parts (its own ranges at worst)
    // Unless the options fix the process grid: the grid whose largest box, with its halo counted as a
    // fluid cell's work per cell, is lightest, where it beats PETSc's by more than 1 %. A tensor grid cannot
    // follow a cost that varies along both axes, as the wellbore's cavity does; strips along one axis can,
    // at the price of a longer halo per rank (docs/wellbore.md, "Balanced decomposition").
    auto score = [&](const Plan& p, PetscInt gx, PetscInt gy) {
      const double halo = (gx > 1 ? 2.0 * static_cast<double>(ny) / static_cast<double>(gy) : 0.0) +
                          (gy > 1 ? 2.0 * static_cast<double>(nx) / static_cast<double>(gx) : 0.0);
      return p.largest + halo;
    };
    if (have_runs && chosen.largest > 0.0 && !set_x && !set_y) {
      const double petsc_score = score(chosen, m, n);
      double best = petsc_score;
      for (PetscInt gx = 1; gx <= size_; ++gx) {
        if (size_ % gx != 0 || gx == petsc_m) continue;
        const PetscInt gy = size_ / gx;
        if (gx > runs_x || gy > ny) continue;
        Plan other = plan(gx, gy);
        const double other_score = score(other, gx, gy);
        if (other.largest > 0.0 && other_score < 0.99 * petsc_score && other_score < best) {
          best = other_score;
          chosen = std::move(other);
          m = gx;
          n = gy;
        }
      }
    }
    const bool same_grid = m == petsc_m;  // then the parts have PETSc's lengths m and n
    if (!same_grid || !std::equal(chosen.x_parts.begin(), chosen.x_parts.end(), lx) ||
        !std::equal(chosen.y_parts.begin(), chosen.y_parts.end(), ly)) {
      check(DMDestroy(&da), "DMDestroy");
      check(DMDACreate2d(comm, bx, by, DMDA_STENCIL_BOX, static_cast<PetscInt>(nx), static_cast<PetscInt>(ny),
                         m, n, 1, 1, chosen.x_parts.data(), chosen.y_parts.data(), &da),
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

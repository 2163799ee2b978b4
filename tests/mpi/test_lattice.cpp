// Parallel lattice: the fields of a run on all ranks equal, bit for bit, those of the same run on one rank
// (docs/model.md §9), for periodic, wall, Zou–He and outflow boundaries; the halo sends only boundary
// populations.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <vector>

#include "bplbm/lbm/fluid.hpp"
#include "bplbm/parallel/decomposition.hpp"
#include "gather_moments.hpp"

namespace {

using namespace bplbm;

struct Case {
  std::int64_t nx, ny;
  lbm::SideSpecs sides;
  lbm::FluidParams params;
};

// Runs `steps` steps on `comm` and returns (rho, ux, uy) of every global cell, on every rank.
std::vector<double> run(const Case& c, MPI_Comm comm, int steps) {
  const bool px = c.sides[0].type == lbm::SideType::kPeriodic,
             py = c.sides[2].type == lbm::SideType::kPeriodic;
  parallel::Decomposition dec(comm, c.nx, c.ny, px, py);
  lbm::Fluid fluid(dec, c.params, c.sides);
  const double kx = 2.0 * M_PI / static_cast<double>(c.nx), ky = 2.0 * M_PI / static_cast<double>(c.ny);
  fluid.initialise(
      [&](std::int64_t i, std::int64_t j) {
        const double x = (static_cast<double>(i) + 0.5) * kx, y = (static_cast<double>(j) + 0.5) * ky;
        return lbm::Moments{1.0 + 0.01 * std::sin(x + 2.0 * y), 0.03 * std::cos(x) * std::sin(y),
                            -0.02 * std::sin(x) * std::cos(y)};
      },
      nullptr);
  for (int s = 0; s < steps; ++s) {
    fluid.exchange_halo();
    fluid.fill_boundaries();
    fluid.stream_collide();
  }
  return test_support::gather_moments(fluid, c.nx, c.ny, comm);
}

void expect_bitwise_equal(const Case& c, int steps) {
  const std::vector<double> parallel_run = run(c, MPI_COMM_WORLD, steps);
  const std::vector<double> serial_run = run(c, MPI_COMM_SELF, steps);
  std::size_t differ = 0;
  for (std::size_t n = 0; n < serial_run.size(); ++n) {
    if (parallel_run[n] != serial_run[n]) ++differ;  // bitwise
  }
  EXPECT_EQ(differ, 0u);
  for (double v : serial_run) ASSERT_TRUE(std::isfinite(v));
}

lbm::SideSpec side(lbm::SideType t) {
  lbm::SideSpec s;
  s.type = t;
  return s;
}

/// An open side on cells [begin, end) of its length.
lbm::SideSpec segment(lbm::SideType t, std::int64_t begin, std::int64_t end) {
  lbm::SideSpec s = side(t);
  s.segment_begin = begin;
  s.segment_end = end;
  return s;
}

/// The pressure inlet on the left (density 1.002) and the outflow on the right of the 26 x 18 open cases.
lbm::SideSpec pressure_left() {
  lbm::SideSpec s = segment(lbm::SideType::kPressure, 3, 14);
  s.density = 1.002;
  return s;
}
lbm::SideSpec outflow_right() { return segment(lbm::SideType::kOutflow, 2, 17); }

TEST(Lattice, PeriodicRunIsDecompositionInvariant) {
  Case c{23, 17, {}, {}};
  for (auto& s : c.sides) s = side(lbm::SideType::kPeriodic);
  for (lbm::CollisionModel op :
       {lbm::CollisionModel{lbm::Bgk{1.0 / 0.7}}, lbm::CollisionModel{lbm::Trt::from_tau(0.6, 0.1875)},
        lbm::CollisionModel{lbm::Mrt{1.64, 1.54, 1.9, 1.0 / 0.6}},
        lbm::CollisionModel{lbm::Rr::from_tau(0.50001, 0.0)},
        lbm::CollisionModel{lbm::Rr::from_tau(0.6, 0.17)}}) {
    c.params.collision = op;
    expect_bitwise_equal(c, 40);
  }
}

TEST(Lattice, ForcedChannelWithWallsIsDecompositionInvariant) {
  Case c{19, 21, {}, {}};
  c.sides = {side(lbm::SideType::kPeriodic), side(lbm::SideType::kPeriodic), side(lbm::SideType::kWall),
             side(lbm::SideType::kWall)};
  c.params.collision = lbm::Trt::from_tau(0.8, 0.1875);
  c.params.force_x = 1e-5;
  c.params.force_y = -2e-6;
  expect_bitwise_equal(c, 40);
}

TEST(Lattice, OpenBoundariesAreDecompositionInvariant) {
  // Pressure inlet on a segment of the left side, parabolic inlet at the bottom, outflow right, wall top.
  Case c{26, 18, {}, {}};
  lbm::SideSpec bottom = segment(lbm::SideType::kParabolic, 4, 20);
  bottom.velocity_max = 0.02;
  c.sides = {pressure_left(), outflow_right(), bottom, side(lbm::SideType::kWall)};
  c.params.collision = lbm::Mrt{1.64, 1.54, 1.9, 1.0 / 0.7};
  expect_bitwise_equal(c, 60);
}

// Single precision (fluid.precision = "single"): the same kernels on float storage are decomposition
// invariant too, on every boundary kind, and stay within the float rounding of the double run.
TEST(Lattice, SinglePrecisionIsDecompositionInvariantAndCloseToDouble) {
  Case periodic{23, 17, {}, {}};
  for (auto& s : periodic.sides) s = side(lbm::SideType::kPeriodic);
  periodic.params.collision = lbm::Rr::from_tau(0.50001, 0.17);
  Case open{26, 18, {}, {}};
  open.sides = {pressure_left(), outflow_right(), side(lbm::SideType::kWall), side(lbm::SideType::kWall)};
  open.params.collision = lbm::Trt::from_tau(0.6, 0.1875);
  open.params.force_x = 1e-5;
  for (Case c : {periodic, open}) {
    const std::vector<double> in_double = run(c, MPI_COMM_SELF, 60);
    c.params.precision = lbm::Precision::kSingle;
    expect_bitwise_equal(c, 60);
    const std::vector<double> in_single = run(c, MPI_COMM_SELF, 60);
    // Moments of order 1 (rho - 1 ~ 0.01, u ~ 0.03): float keeps about 7 digits of f - w.
    double worst = 0.0;
    bool same = true;
    for (std::size_t n = 0; n < in_double.size(); ++n) {
      worst = std::fmax(worst, std::fabs(in_single[n] - in_double[n]));
      same = same && in_single[n] == in_double[n];
    }
    EXPECT_LT(worst, 1e-6);
    EXPECT_FALSE(same);  // it did run in single precision
  }
}

// The field kernel's runs of eight are counted from a box's first column (docs/rank-invariance.md): every box
// starts at a multiple of 8 where the lattice is wide enough, within 4 columns of the even split, and a
// lattice too narrow for that still gets every column owned once.
TEST(Lattice, BoxesStartAtMultiplesOfEightColumns) {
  for (std::int64_t nx : {300, 2000, 40, 10}) {
    parallel::Decomposition dec(MPI_COMM_WORLD, nx, 5, false, false);
    std::int64_t owned = 0;
    for (const parallel::Box& b : dec.all_boxes()) owned += b.xm * b.ym;
    EXPECT_EQ(owned, nx * 5) << "nx " << nx;
    if (nx / dec.procs_x() < 8) continue;
    for (const parallel::Box& b : dec.all_boxes()) {
      EXPECT_EQ(b.xs % 8, 0) << "nx " << nx;
      const int column = static_cast<int>(std::llround(static_cast<double>(b.xs) * dec.procs_x() / nx));
      EXPECT_LE(std::abs(static_cast<double>(b.xs) - static_cast<double>(column) * nx / dec.procs_x()), 4.0)
          << "nx " << nx;
    }
  }
}

// With costs the cuts split the work, not the cells: columns left of x = 150 cost 3, rows below y = 100 cost
// 2. Every x cut is the multiple of 8 nearest its share of the columns' work (within half a step of 8 of the
// costliest columns), every y cut within one row's cost of its share.
TEST(Lattice, CostsMoveTheCutsToEqualWork) {
  const std::int64_t nx = 300, ny = 200;
  parallel::Costs costs;
  for (std::int64_t i = 0; i < nx; ++i) costs.columns.push_back(i < 150 ? 3.0 : 1.0);
  for (std::int64_t j = 0; j < ny; ++j) costs.rows.push_back(j < 100 ? 2.0 : 1.0);
  parallel::Decomposition dec(MPI_COMM_WORLD, nx, ny, false, false, 8, costs);
  auto prefix = [](const std::vector<double>& c, std::int64_t k) {
    double s = 0.0;
    for (std::int64_t i = 0; i < k; ++i) s += c[static_cast<std::size_t>(i)];
    return s;
  };
  const double total_x = prefix(costs.columns, nx), total_y = prefix(costs.rows, ny);
  std::int64_t owned = 0;
  for (const parallel::Box& b : dec.all_boxes()) {
    owned += b.xm * b.ym;
    EXPECT_EQ(b.xs % 8, 0);
    const double column = std::round(prefix(costs.columns, b.xs) / total_x * dec.procs_x());
    EXPECT_LE(std::abs(prefix(costs.columns, b.xs) - column * total_x / dec.procs_x()), 4.0 * 3.0);
    const double row = std::round(prefix(costs.rows, b.ys) / total_y * dec.procs_y());
    EXPECT_LE(std::abs(prefix(costs.rows, b.ys) - row * total_y / dec.procs_y()), 2.0);
  }
  EXPECT_EQ(owned, nx * ny);
  if (dec.procs_x() == 2) {
    for (const parallel::Box& b : dec.all_boxes()) {
      if (b.xs > 0) {
        EXPECT_EQ(b.xs, 96);  // half the work (300) at column 100: 96 and 104 tie, the lower
      }
    }
  }
}

// With the runs' costs the cuts are the tensor cuts of the least largest box and, the options not fixing it,
// the process grid may change: on a 128 x 128 lattice whose lower left and upper right quarters cost 3 per
// cell and the others 1, every column and every row costs the same, so the marginals' cuts of a 2 x 2 grid
// halve both axes and their largest box is 1.5 x the mean; strips are balanced. On any rank count the
// largest box is within 2 % of the mean, and the x cuts stay at multiples of 8.
TEST(Lattice, RunCostsBalanceTheLargestBox) {
  const std::int64_t nx = 128, ny = 128, runs_x = nx / 8;
  parallel::Costs costs;
  costs.columns.assign(nx, 0.0);
  costs.rows.assign(ny, 0.0);
  costs.runs.assign(static_cast<std::size_t>(runs_x * ny), 0.0);
  auto cell = [&](std::int64_t i, std::int64_t j) { return (i < nx / 2) == (j < ny / 2) ? 3.0 : 1.0; };
  for (std::int64_t j = 0; j < ny; ++j) {
    for (std::int64_t i = 0; i < nx; ++i) {
      costs.columns[static_cast<std::size_t>(i)] += cell(i, j);
      costs.rows[static_cast<std::size_t>(j)] += cell(i, j);
      costs.runs[static_cast<std::size_t>(j * runs_x + i / 8)] += cell(i, j);
    }
  }
  parallel::Decomposition dec(MPI_COMM_WORLD, nx, ny, false, false, 8, costs);
  double total = 0.0, largest = 0.0;
  std::int64_t owned = 0;
  for (const parallel::Box& b : dec.all_boxes()) {
    EXPECT_EQ(b.xs % 8, 0);
    double work = 0.0;
    for (std::int64_t j = b.ys; j < b.ys + b.ym; ++j)
      for (std::int64_t i = b.xs; i < b.xs + b.xm; ++i) work += cell(i, j);
    total += work;
    largest = std::max(largest, work);
    owned += b.xm * b.ym;
  }
  EXPECT_EQ(owned, nx * ny);
  const double imbalance = largest * static_cast<double>(dec.all_boxes().size()) / total;
  if (dec.rank() == 0)
    std::printf("[ measured ] %d x %d: largest box / mean %.4f\n", dec.procs_x(), dec.procs_y(), imbalance);
  EXPECT_LE(imbalance, 1.02) << dec.procs_x() << " x " << dec.procs_y();
}

TEST(Lattice, HaloSendsOnlyBoundaryPopulations) {
  parallel::Decomposition dec(MPI_COMM_WORLD, 40, 30, true, true);
  lbm::Fluid fluid(dec, lbm::FluidParams{},
                   {side(lbm::SideType::kPeriodic), side(lbm::SideType::kPeriodic),
                    side(lbm::SideType::kPeriodic), side(lbm::SideType::kPeriodic)});
  const auto& b = dec.box();
  // 3 populations per edge cell on each of 4 edges, 1 per corner.
  const std::size_t expected = sizeof(double) * static_cast<std::size_t>(3 * (2 * b.xm + 2 * b.ym) + 4);
  EXPECT_EQ(fluid.halo_bytes(), expected);
}

}  // namespace

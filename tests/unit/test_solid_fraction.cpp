// Solid fraction of cells covered by a disc: exact geometry against closed forms and sub-sampling.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "bplbm/coupling/solid_fraction.hpp"

namespace {

using namespace bplbm::coupling;
constexpr double kPi = std::numbers::pi;

TEST(SolidFraction, SummedOverCellsEqualsTheDiscArea) {
  // A sub-sampled fraction would be allowed 1e-3 (docs/model.md §5.5); the exact integral gives round-off.
  std::mt19937 gen(2024);
  std::uniform_real_distribution<double> offset(0.0, 1.0);
  for (double r = 2.0; r <= 40.0; r += 0.75) {
    for (int trial = 0; trial < 5; ++trial) {
      const Disc disc{100.0 + offset(gen), -50.0 + offset(gen), r};
      double sum = 0.0;
      for_each_covered_cell(disc, [&](std::int64_t, std::int64_t, double eps) {
        ASSERT_GT(eps, 0.0);
        ASSERT_LE(eps, 1.0 + 1e-15);
        sum += eps;
      });
      EXPECT_NEAR(sum / (kPi * r * r), 1.0, 1e-12) << "r = " << r;
    }
  }
}

TEST(SolidFraction, QuarterAndHalfDiscs) {
  const Disc disc{0.0, 0.0, 3.0};
  EXPECT_NEAR(rectangle_disc_area(0.0, 3.0, 0.0, 3.0, disc), kPi * 9.0 / 4.0, 1e-13);
  EXPECT_NEAR(rectangle_disc_area(-5.0, 5.0, 0.0, 5.0, disc), kPi * 9.0 / 2.0, 1e-13);
  EXPECT_NEAR(rectangle_disc_area(-5.0, 5.0, -5.0, 5.0, disc), kPi * 9.0, 1e-13);
  // A strip |y| < 1: 2 (r^2 asin(1/r) + sqrt(r^2 - 1)).
  EXPECT_NEAR(rectangle_disc_area(-5.0, 5.0, -1.0, 1.0, disc),
              2.0 * (9.0 * std::asin(1.0 / 3.0) + std::sqrt(8.0)), 1e-13);
  EXPECT_EQ(rectangle_disc_area(3.0, 4.0, 0.0, 1.0, disc), 0.0);
  EXPECT_EQ(rectangle_disc_area(1.0, 1.0, 0.0, 1.0, disc), 0.0);
}

TEST(SolidFraction, InteriorCellsAreFullAndFarCellsEmpty) {
  const Disc disc{10.3, 7.8, 5.2};
  EXPECT_DOUBLE_EQ(cell_solid_fraction(10, 7, disc), 1.0);
  EXPECT_EQ(cell_solid_fraction(20, 7, disc), 0.0);
  EXPECT_EQ(cell_solid_fraction(10, 14, disc), 0.0);
}

TEST(SolidFraction, EachCellMatchesSubSampling) {
  // Midpoint sub-sampling with 400 x 400 points per cell: error of order 1e-5 on boundary cells.
  const Disc disc{3.37, 4.61, 2.9};
  const CellRange range = covered_cells(disc);
  const int n = 400;
  for (std::int64_t j = range.j0; j < range.j1; ++j) {
    for (std::int64_t i = range.i0; i < range.i1; ++i) {
      int inside = 0;
      for (int b = 0; b < n; ++b) {
        for (int a = 0; a < n; ++a) {
          const double x = static_cast<double>(i) + (a + 0.5) / n - disc.x;
          const double y = static_cast<double>(j) + (b + 0.5) / n - disc.y;
          if (x * x + y * y < disc.r * disc.r) ++inside;
        }
      }
      EXPECT_NEAR(cell_solid_fraction(i, j, disc), static_cast<double>(inside) / (n * n), 1e-4)
          << "cell " << i << ", " << j;
    }
  }
}

}  // namespace

#include "bplbm/coupling/coverage.hpp"

namespace {

// coupling.interior = "equilibrium": the deep interior cells of a moving disc are flagged (weight 1, its
// velocity), the rest are the same partially saturated cells as without; a second disc overlapping the
// interior turns those cells back into ordinary shares.
TEST(Coverage, InteriorCellsAreFlaggedAndTheRestUnchanged) {
  using namespace bplbm::coupling;
  const bplbm::lbm::LocalGrid g = bplbm::lbm::LocalGrid::make(64, 64);
  const bplbm::parallel::Box box{0, 0, 64, 64};
  std::vector<SolidDisc> discs = {{{30.3, 31.7, 12.4}, 0.01, -0.02, 0.001}};
  const Coverage plain(discs, {true}, box, g, Weighting::kLinear, 0.8);
  const Coverage inner(discs, {true}, box, g, Weighting::kLinear, 0.8, 0.0, true);
  const auto a = plain.cells(discs), b = inner.cells(discs);
  ASSERT_EQ(a.size(), b.size());
  std::map<std::ptrdiff_t, const bplbm::lbm::SolidCell*> by_cell;
  for (const auto& c : a) by_cell[c.cell] = &c;
  int interior = 0;
  for (const auto& c : b) {
    ASSERT_EQ(by_cell.count(c.cell), 1u);
    const auto& ref = *by_cell[c.cell];
    EXPECT_EQ(c.slots, ref.slots);
    EXPECT_EQ(c.slot[0].weight, ref.slot[0].weight);
    EXPECT_EQ(c.slot[0].ux, ref.slot[0].ux);
    EXPECT_EQ(c.slot[0].uy, ref.slot[0].uy);
    if (c.interior) {
      ++interior;
      EXPECT_EQ(c.slot[0].weight, 1.0);
      const double x = static_cast<double>(g.column(c.cell)) + 0.5,
                   y = static_cast<double>(g.row(c.cell)) + 0.5;
      EXPECT_LE(std::hypot(x - 30.3, y - 31.7), 12.4 - 1.5 * std::sqrt(2.0));
    }
  }
  // Cells whose centre lies within r - 1.5 sqrt 2 = 10.28 of the centre: about pi 10.28^2 = 332.
  EXPECT_NEAR(interior, 332, 15);
  // A second disc reaching into the first one's interior: no cell is flagged where it has a share.
  discs.push_back({{30.3, 48.0, 12.0}, 0.0, 0.0, 0.0});
  const Coverage two(discs, {true, true}, box, g, Weighting::kLinear, 0.8, 0.0, true);
  for (const auto& c : two.cells(discs)) {
    if (c.interior) {
      EXPECT_EQ(c.slots, 1);
    }
    if (c.slots == 2) {
      EXPECT_FALSE(c.interior);
    }
  }
}

}  // namespace

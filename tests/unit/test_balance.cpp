// The work estimate behind domain.balance = "grains" (scenes/balance.hpp): each run of eight cells costs by
// its class, and the marginals and box sums add the same costs.
#include <gtest/gtest.h>

#include <numeric>

#include "bplbm/scenes/balance.hpp"

namespace {

using namespace bplbm;

dem::ParticleStore one_disc(double x, double y, double r) {
  dem::ParticleStore p;
  dem::DiscSpec d;
  d.id = 1, d.x = x, d.y = y, d.radius = r, d.density = 1000.0;
  p.add(d);
  return p;
}

// A disc of radius 10 cells centred at (32, 32) on a 64 x 64 lattice (h = 1 m): along row 32 the cells
// 22.5 ... 41.5 are covered, so the runs 16-23 and 40-47 hold its edge and 24-39 lie inside it.
TEST(Balance, RunsCostByTheirClass) {
  const scenes::CellCosts costs{3.0, 0.5};
  const scenes::CostMap map(64, 64, 1.0, one_disc(32.0, 32.0, 10.0), 1.0, costs);
  const parallel::Costs m = map.marginals();
  ASSERT_EQ(m.columns.size(), 64u);
  ASSERT_EQ(m.rows.size(), 64u);
  // Row 32: 8 x 3 + 16 x 0.5 + 8 x 3 + 32 x 1.
  EXPECT_DOUBLE_EQ(m.rows[32], 8 * 3.0 + 16 * 0.5 + 8 * 3.0 + 32 * 1.0);
  // Rows far from the disc are fluid.
  EXPECT_DOUBLE_EQ(m.rows[0], 64.0);
  EXPECT_DOUBLE_EQ(m.rows[50], 64.0);
  const double by_columns = std::accumulate(m.columns.begin(), m.columns.end(), 0.0);
  const double by_rows = std::accumulate(m.rows.begin(), m.rows.end(), 0.0);
  EXPECT_DOUBLE_EQ(by_columns, by_rows);
  // The runs counted: total = cells + (edge - 1) 8 edge runs + (interior - 1) 8 interior runs.
  const double runs = 8.0 * 64.0;
  EXPECT_NEAR(by_rows,
              64.0 * 64.0 + 2.0 * 8.0 * runs * map.edge_runs() - 0.5 * 8.0 * runs * map.interior_runs(),
              1e-9);
  EXPECT_GT(map.interior_runs(), 0.0);
  // One box, or two halves of a lattice symmetric about x = 32: balanced.
  EXPECT_DOUBLE_EQ(map.imbalance({parallel::Box{0, 0, 64, 64}}), 1.0);
  EXPECT_DOUBLE_EQ(map.imbalance({parallel::Box{0, 0, 32, 64}, parallel::Box{32, 0, 32, 64}}), 1.0);
  // The half without the disc's centre row band costs less: the lower box (rows 0-15) is all fluid.
  const double lower = 16.0 * 64.0, upper = by_rows - lower;
  EXPECT_DOUBLE_EQ(map.imbalance({parallel::Box{0, 0, 64, 16}, parallel::Box{0, 16, 64, 48}}),
                   std::max(lower, upper) * 2.0 / by_rows);
}

// The hydraulic radius ratio shrinks what the fluid sees: a disc of radius 10 seen at 0.5 leaves row 32's
// cells beyond 5 cells from the centre fluid.
TEST(Balance, TheFluidSeesTheHydraulicRadius) {
  const scenes::CostMap map(64, 64, 1.0, one_disc(32.0, 32.0, 10.0), 0.5, scenes::CellCosts{3.0, 1.0});
  const parallel::Costs m = map.marginals();
  // Cells 26.5 ... 36.5 partly or wholly covered: the runs 24-31 and 32-39 hold the edge.
  EXPECT_DOUBLE_EQ(m.rows[32], 16 * 3.0 + 48 * 1.0);
  EXPECT_DOUBLE_EQ(m.rows[20], 64.0);
}

}  // namespace

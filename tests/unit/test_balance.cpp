// The work estimate behind domain.balance = "grains" (scenes/balance.hpp): each run of eight cells costs by
// its class, and the marginals and box sums add the same costs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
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

// refine_cuts() (parallel/decomposition.hpp) on a wellbore-like block map (work 1, a half-disc cavity of
// no work at the middle of the right side, a ring of grain edges costing 2.5 around it): from even cuts to
// the tensor-product cuts with the least largest box, against every cut placement tried (2 x 2 and 2 x 4).
std::vector<double> wellbore_blocks(std::int64_t b) {
  std::vector<double> w(static_cast<std::size_t>(b * b), 1.0);
  for (std::int64_t j = 0; j < b; ++j) {
    for (std::int64_t i = 0; i < b; ++i) {
      const double r = std::hypot(i + 0.5 - b, j + 0.5 - 0.5 * b) / b;
      if (r < 0.22)
        w[static_cast<std::size_t>(j * b + i)] = 0.0;
      else if (r < 0.30)
        w[static_cast<std::size_t>(j * b + i)] = 2.5;
    }
  }
  return w;
}

// The largest box's work from a summed-area table (s[(j) * (b + 1) + i] = work of blocks below j, left of i).
double largest_box(const std::vector<double>& s, std::int64_t b, const std::vector<std::int64_t>& xc,
                   const std::vector<std::int64_t>& yc) {
  auto at = [&](std::int64_t i, std::int64_t j) { return s[static_cast<std::size_t>(j * (b + 1) + i)]; };
  double worst = 0.0;
  for (std::size_t a = 0; a + 1 < xc.size(); ++a)
    for (std::size_t c = 0; c + 1 < yc.size(); ++c)
      worst = std::max(
          worst, at(xc[a + 1], yc[c + 1]) - at(xc[a], yc[c + 1]) - at(xc[a + 1], yc[c]) + at(xc[a], yc[c]));
  return worst;
}

TEST(RefineCuts, FindsTheTensorCutsWithTheLeastLargestBox) {
  const std::int64_t b = 64;
  const std::vector<double> w = wellbore_blocks(b);
  const double mean_total = std::accumulate(w.begin(), w.end(), 0.0);
  std::vector<double> sat(static_cast<std::size_t>((b + 1) * (b + 1)), 0.0);
  for (std::int64_t j = 0; j < b; ++j)
    for (std::int64_t i = 0; i < b; ++i)
      sat[static_cast<std::size_t>((j + 1) * (b + 1) + i + 1)] =
          w[static_cast<std::size_t>(j * b + i)] + sat[static_cast<std::size_t>(j * (b + 1) + i + 1)] +
          sat[static_cast<std::size_t>((j + 1) * (b + 1) + i)] -
          sat[static_cast<std::size_t>(j * (b + 1) + i)];
  for (const int n : {2, 4}) {
    std::vector<std::int64_t> xc{0, b / 2, b}, yc{0};
    for (int k = 1; k <= n; ++k) yc.push_back(b * k / n);
    const double even = largest_box(sat, b, xc, yc);
    const double refined = parallel::refine_cuts(w, b, b, xc, yc);
    EXPECT_NEAR(refined, largest_box(sat, b, xc, yc), 1e-9 * refined);
    // Every placement of the one x cut and the n - 1 y cuts (in order, boxes not empty).
    double best = even;
    std::vector<std::int64_t> y(static_cast<std::size_t>(n) + 1, 0);
    y[static_cast<std::size_t>(n)] = b;
    auto place = [&](auto&& self, int k, std::int64_t from) -> void {
      if (k == n) {
        for (std::int64_t x = 1; x < b; ++x) best = std::min(best, largest_box(sat, b, {0, x, b}, y));
        return;
      }
      for (std::int64_t c = from; c <= b - (n - k); ++c) {
        y[static_cast<std::size_t>(k)] = c;
        self(self, k + 1, c + 1);
      }
    };
    place(place, 1, 1);
    const double mean = mean_total / (2.0 * n);
    std::printf("[ measured ] 2 x %d: largest box / mean %.4f with even cuts, %.4f refined, %.4f the best\n",
                n, even / mean, refined / mean, best / mean);
    EXPECT_LT(refined, even);
    EXPECT_NEAR(refined, best, 1e-9 * best);
  }
}

}  // namespace

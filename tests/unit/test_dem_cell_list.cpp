// Neighbour search (docs/model.md §6.8): the linked-cell list and the contact list find exactly the pairs
// that a brute-force search finds, once each, and keep tangential history across rebuilds and re-indexing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "bplbm/dem/cell_list.hpp"
#include "bplbm/dem/contact_list.hpp"
#include "bplbm/dem/dem_system.hpp"

namespace {

using namespace bplbm::dem;
using PairSet = std::set<std::pair<std::int64_t, std::int64_t>>;

ParticleStore random_packing(int n, unsigned seed, double spread) {
  ParticleStore p;
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> pos(0.0, spread), radius(0.005, 0.02);
  for (int i = 0; i < n; ++i)
    p.add({.id = 1000 - 3 * i, .x = pos(gen), .y = pos(gen) - 0.3, .radius = radius(gen), .density = 1000.0});
  return p;
}

PairSet brute_force(const ParticleStore& p, double skin) {
  PairSet pairs;
  for (std::size_t a = 0; a < p.size(); ++a) {
    for (std::size_t b = a + 1; b < p.size(); ++b) {
      const double reach = p.radius[a] + p.radius[b] + skin;
      if (std::pow(p.x[b] - p.x[a], 2) + std::pow(p.y[b] - p.y[a], 2) < reach * reach)
        pairs.insert(std::minmax(p.id[a], p.id[b]));
    }
  }
  return pairs;
}

TEST(DemCellList, SamePairsAsBruteForce) {
  const double skin = 0.003;
  for (double spread : {1.0, 0.3, 20.0}) {  // sparse, dense (overlapping), and very sparse (cells grow)
    const ParticleStore p = random_packing(600, 11, spread);
    const PairSet expected = brute_force(p, skin);
    CellList cells;
    cells.build(p.x, p.y, 2.0 * p.max_radius() + skin);
    EXPECT_GE(cells.cell_size(), 2.0 * p.max_radius() + skin);
    EXPECT_LE(static_cast<double>(cells.cells_x()) * cells.cells_y(), 4.0 * 600 + 16);
    PairSet found;
    std::size_t visits = 0;
    cells.for_each_candidate_pair([&](std::int32_t a, std::int32_t b) {
      ASSERT_NE(a, b);
      const double reach = p.radius[a] + p.radius[b] + skin;
      if (std::pow(p.x[b] - p.x[a], 2) + std::pow(p.y[b] - p.y[a], 2) < reach * reach) {
        ++visits;
        found.insert(std::minmax(p.id[a], p.id[b]));
      }
    });
    EXPECT_EQ(found, expected) << "spread " << spread;
    EXPECT_EQ(visits, expected.size());  // each pair once
    // The contact list holds the same pairs, sorted by ids.
    ContactList list(skin);
    list.rebuild(p, {}, {});
    PairSet listed;
    for (const ContactPair& c : list.pairs()) {
      ASSERT_LT(c.id_a, c.id_b);
      listed.insert({c.id_a, c.id_b});
    }
    EXPECT_EQ(listed, expected);
    EXPECT_TRUE(std::is_sorted(list.pairs().begin(), list.pairs().end(), [](const auto& l, const auto& r) {
      return std::pair{l.id_a, l.id_b} < std::pair{r.id_a, r.id_b};
    }));
    std::printf("[ measured ] spread %.1f m: %zu pairs, %d x %d cells\n", spread, expected.size(),
                cells.cells_x(), cells.cells_y());
  }
}

TEST(DemCellList, HistorySurvivesRebuildAndReindexing) {
  DemParams params;
  params.skin = 1e-3;
  params.contact = ContactParams{.k_n = 5e7, .k_t = 5e7, .damping_ratio = 0.0, .friction = 0.5};
  DemSystem dem(params);
  auto& p = dem.particles();
  p.add({.id = 7, .x = 0.5, .y = 0.5, .radius = 0.01, .density = 1000.0});  // far away, removed later
  p.add({.id = 5, .x = 0.0, .y = 0.0, .radius = 0.01, .density = 1000.0, .flags = kFixed});
  p.add({.id = 3, .x = 0.0199, .y = 0.0, .radius = 0.01, .density = 1000.0, .vy = 1e-4, .flags = kFixed});
  const double dt = 1e-5;
  for (int s = 0; s < 10; ++s) dem.step(dt);
  // Tangential force on the moving disc -k_t s, s = v t (below the Coulomb cap); the normal n turns by
  // y / d, so take the component along t = perp(n).
  auto tangential_force = [&](std::size_t i) {
    const double d = std::hypot(p.x[i], p.y[i]);
    return (-p.y[i] * p.fx[i] + p.x[i] * p.fy[i]) / d;
  };
  EXPECT_NEAR(tangential_force(2) / (-5e7 * 1e-4 * 10 * dt), 1.0, 1e-9);
  p.swap_remove(0);  // ids 5 and 3 change local index
  ASSERT_EQ(p.index_of(3), 0);
  dem.step(dt);
  EXPECT_NEAR(tangential_force(0) / (-5e7 * 1e-4 * 11 * dt), 1.0, 1e-9);
}

}  // namespace

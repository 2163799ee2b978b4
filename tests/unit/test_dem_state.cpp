// A DEM checkpoint continues bit for bit: state() of a running system restored into a fresh one (with the
// same parameters and walls), also through the checkpoint group's arrays, gives the same particles, bonds,
// breaks and contact histories after further steps.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "bplbm/dem/dem_system.hpp"
#include "bplbm/run/dem_state_io.hpp"

namespace {

using namespace bplbm::dem;

DemParams params() {
  DemParams p;
  p.skin = 5e-4;
  p.motion.gravity = {0.0, -9.81};
  p.contact = ContactParams{.k_n = 5e7, .k_t = 5e7, .damping_ratio = 0.3, .friction = 0.3};
  // Bonds weak enough that some break when the packing lands on the floor, before and after the checkpoint.
  p.bond = BondParams{.k_n = 2e7, .k_t = 1e7, .tensile_strength = 10.0, .damping_ratio = 0.2};
  return p;
}

void add_walls(DemSystem& dem, double L) {
  dem.add_wall(Wall::line({0.0, 0.0}, {1.0, 0.0}));
  dem.add_wall(Wall::line({L, 0.0}, {-1.0, 0.0}));
  dem.add_wall(Wall::line({0.0, 0.0}, {0.0, 1.0}));
  dem.add_wall(Wall::line({0.0, L}, {0.0, -1.0}));
}

// 8 x 8 bonded discs of radius 7.5 mm with random velocities, dropped in a box of walls.
DemSystem packing() {
  const double pitch = 0.015, L = 0.2;
  DemSystem dem(params());
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::int64_t id = 100;
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i)
      dem.particles().add({.id = id++,
                           .x = 0.04 + (i + 0.5) * pitch,
                           .y = 0.008 + j * pitch,
                           .radius = 0.5 * pitch,
                           .density = 2650.0,
                           .vx = 0.01 * unit(gen),
                           .vy = 0.01 * unit(gen) - 0.5,
                           .omega = 1.0 * unit(gen)});
  add_walls(dem, L);
  dem.create_bonds(1e-9);
  return dem;
}

void expect_same(const DemSystem& a, const DemSystem& b) {
  const ParticleStore &p = a.particles(), &q = b.particles();
  ASSERT_EQ(p.size(), q.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::ptrdiff_t k = q.index_of(p.id[i]);
    ASSERT_GE(k, 0);
    EXPECT_EQ(p.x[i], q.x[k]);
    EXPECT_EQ(p.y[i], q.y[k]);
    EXPECT_EQ(p.vx[i], q.vx[k]);
    EXPECT_EQ(p.vy[i], q.vy[k]);
    EXPECT_EQ(p.omega[i], q.omega[k]);
    EXPECT_EQ(p.theta[i], q.theta[k]);
    EXPECT_EQ(p.fx[i], q.fx[k]);
    EXPECT_EQ(p.torque[i], q.torque[k]);
  }
  ASSERT_EQ(a.bonds().size(), b.bonds().size());
  for (std::size_t k = 0; k < a.bonds().size(); ++k) {
    EXPECT_EQ(a.bonds()[k].id_a, b.bonds()[k].id_a);
    EXPECT_EQ(a.bonds()[k].history.x, b.bonds()[k].history.x);
  }
  ASSERT_EQ(a.bond_breaks().size(), b.bond_breaks().size());
  for (std::size_t k = 0; k < a.bond_breaks().size(); ++k) {
    EXPECT_EQ(a.bond_breaks()[k].step, b.bond_breaks()[k].step);
    EXPECT_EQ(a.bond_breaks()[k].id_b, b.bond_breaks()[k].id_b);
    EXPECT_EQ(a.bond_breaks()[k].overlap, b.bond_breaks()[k].overlap);
  }
  EXPECT_EQ(a.step_count(), b.step_count());
  EXPECT_EQ(a.time(), b.time());
  EXPECT_EQ(a.energy().total(), b.energy().total());
}

TEST(DemState, RestoreContinuesBitForBit) {
  DemSystem a = packing();
  const double dt = 0.1 * a.critical_time_step();
  for (int s = 0; s < 3000; ++s) a.step(dt);
  const std::size_t breaks_before = a.bond_breaks().size();
  const DemState saved = a.state();
  ASSERT_GT(a.active_contacts(), 0u);

  DemSystem b(params());  // no particles: everything comes from the state
  add_walls(b, 0.2);
  b.restore(saved);
  DemSystem c(params());  // through the checkpoint group's arrays
  add_walls(c, 0.2);
  c.restore(bplbm::run::dem_state_from_group(bplbm::run::dem_state_group(saved)));
  for (int s = 0; s < 3000; ++s) {
    a.step(dt);
    b.step(dt);
    c.step(dt);
  }
  // The run exercises what a checkpoint must carry: breaks before and after it, open contacts.
  EXPECT_GT(breaks_before, 0u);
  EXPECT_GT(a.bond_breaks().size(), breaks_before);
  EXPECT_GT(a.active_contacts(), 0u);
  expect_same(a, b);
  expect_same(a, c);
}

TEST(DemState, RefusesInconsistentState) {
  DemSystem a = packing();
  DemState s = a.state();
  DemSystem b(params());
  add_walls(b, 0.2);
  DemState short_x = s;
  short_x.x.pop_back();
  EXPECT_THROW(b.restore(short_x), std::invalid_argument);
  DemState stray_bond = s;
  stray_bond.bonds.front().id_b = 99999;
  EXPECT_THROW(b.restore(stray_bond), std::invalid_argument);
  DemState bad_wall = s;
  if (!bad_wall.wall_contacts.empty()) {
    bad_wall.wall_contacts.front().wall = 7;
    EXPECT_THROW(b.restore(bad_wall), std::invalid_argument);
  }
  bplbm::io::ArrayGroup g = bplbm::run::dem_state_group(s);
  g.reals["bond_history_x"].pop_back();
  EXPECT_THROW(bplbm::run::dem_state_from_group(g), std::invalid_argument);
}

}  // namespace

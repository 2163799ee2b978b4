// Energy conservation without damping (docs/model.md §6.2). Velocity Verlet is symplectic: for smooth forces
// the energy only oscillates, by O((omega dt)^2) of the oscillating part, and does not drift. A contact force
// has a kink where the overlap changes sign, so each collision leaves an error of O((omega dt)^2) of the
// pair's energy, of either sign; in a colliding packing these add up as a random walk. The tests below
// measure each effect.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "bplbm/dem/dem_system.hpp"

namespace {

using namespace bplbm::dem;

struct EnergyHistory {
  double max_deviation;  // max |E(t) - E(0)| / E(0)
  double drift;          // (mean over the last tenth - mean over the first tenth) / E(0)
  std::size_t onsets;    // contacts opening, a lower bound (sampled every 10 steps)
  std::size_t breaks;
};

// n x n discs on a grid of pitch 15 mm in a box of walls. Unbonded: radii 4-6 mm, velocity components uniform
// in
// [-speed, speed] m/s and spins in [-100, 100] rad/s (spin does nothing without friction). Bonded: touching
// 7.5 mm discs, elastic bonds, speed 0.05 m/s and 5 rad/s.
EnergyHistory run_box(int n, bool bonded, double speed, int steps, unsigned seed) {
  const double pitch = 0.015, L = pitch * n;
  DemParams params;
  params.skin = 5e-4;
  params.contact = ContactParams{.k_n = 5e7, .k_t = 5e7, .damping_ratio = 0.0, .friction = 0.0};
  if (bonded) params.bond = BondParams{.k_n = 2e7, .k_t = 1e7, .tensile_strength = 1e9, .damping_ratio = 0.0};
  DemSystem dem(params);
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> radius(0.004, 0.006), unit(-1.0, 1.0);
  std::int64_t id = 0;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double r = bonded ? 0.5 * pitch : radius(gen);
      dem.particles().add({.id = id++,
                           .x = (i + 0.5) * pitch,
                           .y = (j + 0.5) * pitch,
                           .radius = r,
                           .density = 2650.0,
                           .vx = speed * unit(gen),
                           .vy = speed * unit(gen),
                           .omega = (bonded ? 5.0 : 100.0) * unit(gen)});
    }
  }
  dem.add_wall(Wall::line({0.0, 0.0}, {1.0, 0.0}));
  dem.add_wall(Wall::line({L, 0.0}, {-1.0, 0.0}));
  dem.add_wall(Wall::line({0.0, 0.0}, {0.0, 1.0}));
  dem.add_wall(Wall::line({0.0, L}, {0.0, -1.0}));
  if (bonded) {
    EXPECT_EQ(dem.create_bonds(1e-9), static_cast<std::size_t>(2 * n * (n - 1)));
  }
  const double dt = 0.02 * dem.critical_time_step();
  dem.step(dt);
  const double e0 = dem.energy().total();
  std::vector<double> dev;
  EnergyHistory h{0.0, 0.0, 0, 0};
  std::size_t open_before = dem.active_contacts();
  for (int s = 1; s < steps; ++s) {
    dem.step(dt);
    if (s % 10 == 0) {
      dev.push_back(dem.energy().total() / e0 - 1.0);
      h.max_deviation = std::max(h.max_deviation, std::abs(dev.back()));
      const std::size_t open = dem.active_contacts();
      if (open > open_before) h.onsets += open - open_before;
      open_before = open;
    }
  }
  const std::size_t w = dev.size() / 10;
  h.drift =
      (std::accumulate(dev.end() - w, dev.end(), 0.0) - std::accumulate(dev.begin(), dev.begin() + w, 0.0)) /
      w;
  h.breaks = dem.bond_breaks().size();
  return h;
}

TEST(DemEnergy, UndampedPackingConservesEnergy) {
  // 100 discs, 1e5 steps at 0.02 of the critical step, some 10^2 collisions. Over 8 seeds the largest
  // deviation was 5.3e-5; at 1 m/s (4x the collisions) it reaches 1-2.4e-4, the random walk above.
  const EnergyHistory h = run_box(10, /*bonded=*/false, 0.25, 100000, 1);
  EXPECT_LT(h.max_deviation, 1e-4);
  EXPECT_GT(h.onsets, 100u);
  std::printf("[ measured ] 100 discs, 1e5 steps: max |dE|/E %.3e, drift %.3e, >= %zu contact onsets\n",
              h.max_deviation, h.drift, h.onsets);
}

TEST(DemEnergy, UndampedBondedLatticeHasNoDrift) {
  // 64 discs, 112 elastic bonds, in contact with the walls: the energy oscillates by O((omega dt)^2)
  // (measured 4.8e-4, halving dt divides it by 4) around a constant. The drift estimate carries part of
  // that oscillation: 1.8e-5 in the Release build (-march=native), 1.2e-4 in the sanitized one (-O2).
  const EnergyHistory h = run_box(8, /*bonded=*/true, 0.05, 100000, 7);
  EXPECT_LT(std::abs(h.drift), 2.5e-4);
  EXPECT_LT(h.max_deviation, 1e-3);
  EXPECT_EQ(h.breaks, 0u);
  std::printf("[ measured ] bonded 8x8 lattice, 1e5 steps: drift %.3e, max |dE|/E %.3e\n", h.drift,
              h.max_deviation);
}

// Kinetic energy after one elastic (xi = 0) collision of equal discs, |e^2 - 1|: an O((omega dt)^2) error of
// either sign. Its size depends on where the contact starts and ends within a step, so take the rms over 16
// onset phases, and the largest such rms over 8 steps in [dt, 1.875 dt] (the envelope).
double collision_energy_error(double dt_over_critical) {
  double envelope = 0.0;
  for (int m = 0; m < 8; ++m) {
    double sum2 = 0.0;
    const int phases = 16;
    for (int k = 0; k < phases; ++k) {
      DemParams params;
      params.skin = 1e-4;
      params.contact = ContactParams{.k_n = 5e7, .k_t = 5e7, .damping_ratio = 0.0, .friction = 0.0};
      DemSystem dem(params);
      const double r = 0.005, v0 = 0.5;
      dem.particles().add({.id = 1, .x = 0.0, .y = 0.0, .radius = r, .density = 2650.0, .vx = v0});
      dem.particles().add(
          {.id = 2, .x = 2.0 * r + 1e-6, .y = 0.0, .radius = r, .density = 2650.0, .vx = -v0});
      const double dt = dt_over_critical * (1.0 + m / 8.0) * dem.critical_time_step();
      dem.particles().x[1] += (k + 0.5) / phases * 2.0 * v0 * dt;
      while (dem.time() < 4e-4) dem.step(dt);  // contact time 1.5e-4 s
      const double e = (dem.particles().vx[1] - dem.particles().vx[0]) / (2.0 * v0);
      sum2 += std::pow(e * e - 1.0, 2) / phases;
    }
    envelope = std::max(envelope, std::sqrt(sum2));
  }
  return envelope;
}

TEST(DemEnergy, CollisionEnergyErrorIsSecondOrderInDt) {
  // Measured 1.5e-3 and 3.5e-4 (order 2.1); 4.5e-3 at 0.04 and 1.0e-4 at 0.005.
  const double coarse = collision_energy_error(0.02), fine = collision_energy_error(0.01);
  EXPECT_LT(coarse, 2e-3);
  EXPECT_NEAR(std::log2(coarse / fine), 2.0, 0.5);
  std::printf(
      "[ measured ] per-collision |e^2 - 1| envelope: %.3e at 0.02 dt_crit, %.3e at 0.01 (order %.2f)\n",
      coarse, fine, std::log2(coarse / fine));
}

}  // namespace

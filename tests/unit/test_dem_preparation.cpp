// Sample preparation and particle removal (docs/model.md §6.10, §7.3): removing particles keeps the rest of
// the system consistent; the mean stress of a pair is k_n delta l / (2 A depth); radius expansion reaches its
// target stress; the bond's tangential dashpot damps a shearing pair.
#include <gtest/gtest.h>

#include <cmath>

#include "bplbm/dem/dem_system.hpp"
#include "bplbm/dem/packing.hpp"
#include "bplbm/dem/preparation.hpp"

namespace {

using namespace bplbm::dem;

constexpr double kR = 0.01, kDensity = 2000.0, kK = 1e6;

DemParams params(bool bonds) {
  DemParams p;
  p.skin = 2e-3;
  p.contact = ContactParams{.k_n = kK, .k_t = kK, .damping_ratio = 0.3, .friction = 0.3};
  if (bonds) {
    BondParams b;
    b.k_n = kK;
    b.k_t = kK;
    b.tensile_strength = 100.0;
    b.damping_ratio = 0.5;
    p.bond = b;
  }
  return p;
}

TEST(RemoveParticles, TheRestKeepsItsBondsAndSteps) {
  DemSystem dem(params(true));
  for (int i = 0; i < 4; ++i)
    dem.particles().add({.id = i, .x = 2.0 * kR * i, .radius = kR, .density = kDensity});
  ASSERT_EQ(dem.create_bonds(1e-6), 3u);
  dem.particles().vx[3] = 0.1;
  const double dt = 0.05 * dem.critical_time_step();
  for (int s = 0; s < 100; ++s) dem.step(dt);
  EXPECT_EQ(dem.remove_particles({1, 7}), 1u);  // 7 is not held: ignored
  ASSERT_EQ(dem.particles().size(), 3u);
  EXPECT_LT(dem.particles().index_of(1), 0);
  ASSERT_EQ(dem.bonds().size(), 1u);  // 0-1 and 1-2 went with particle 1
  EXPECT_EQ(dem.bonds()[0].id_a, 2);
  EXPECT_EQ(dem.bonds()[0].id_b, 3);
  EXPECT_TRUE(dem.bond_breaks().empty());  // a removal is not a failure
  for (int s = 0; s < 1000; ++s) dem.step(dt);
  EXPECT_EQ(dem.first_nonfinite_particle(), -1);
  // Particle 0 is alone now; 2 and 3 stay bonded (the bond holds them within its elastic range).
  const ParticleStore& p = dem.particles();
  const std::size_t a = p.index_of(2), b = p.index_of(3);
  EXPECT_NEAR(std::hypot(p.x[b] - p.x[a], p.y[b] - p.y[a]), 2.0 * kR, 1e-4);
  EXPECT_EQ(dem.bonds().size(), 1u);
}

TEST(MeanStress, OnePairPressedTogether) {
  DemSystem dem(params(false));
  const double delta = 1e-4, area = 0.5;
  dem.particles().add({.id = 0, .x = 0.0, .radius = kR, .density = kDensity});
  dem.particles().add({.id = 1, .x = 2.0 * kR - delta, .radius = kR, .density = kDensity});
  dem.update_neighbours();
  EXPECT_NEAR(dem.mean_stress(area), kK * delta * (2.0 * kR - delta) / (2.0 * area), 1e-9);
  EXPECT_NEAR(dem.mean_relative_overlap(), delta / kR, 1e-12);
  const double m0 = dem.particles().mass[0];
  dem.scale_radii(1.01);
  EXPECT_NEAR(dem.particles().radius[0], 1.01 * kR, 1e-15);
  EXPECT_NEAR(dem.particles().mass[0], 1.01 * 1.01 * m0, 1e-15);
}

TEST(Preparation, ConsolidatesToTheTargetAndBonds) {
  HexPackingParams hex;
  hex.count = 600;
  hex.radius_min = 0.008;
  hex.radius_max = 0.012;
  hex.density = kDensity;
  hex.x_max = 0.5;
  hex.y_max = 0.5;
  hex.hole = true;
  hex.hole_x = 0.5;
  hex.hole_y = 0.25;
  hex.hole_radius = 0.1;
  std::vector<DiscSpec> discs = hex_packing(hex);
  const std::vector<Wall> walls = {Wall::line({0.0, 0.0}, {1.0, 0.0}), Wall::line({0.5, 0.0}, {-1.0, 0.0}),
                                   Wall::line({0.0, 0.0}, {0.0, 1.0}), Wall::line({0.0, 0.5}, {0.0, -1.0})};
  DemParams p = params(true);
  p.skin = 0.2 * hex.radius_min;
  p.motion.damping = 20.0;
  {
    // As the scenes do: relax the lattice's overlaps (frictionless), then shrink the discs to touch.
    DemParams q = p;
    q.bond.reset();
    q.contact.k_t = 0.0;
    q.contact.friction = 0.0;
    q.motion = MotionParams{};
    DemSystem relax(q);
    for (const DiscSpec& d : discs) relax.particles().add(d);
    for (const Wall& w : walls) relax.add_wall(w);
    relax_overlaps(relax, 2000, 0.25 * relax.critical_time_step());
    for (std::size_t i = 0; i < discs.size(); ++i) {
      discs[i].x = relax.particles().x[i];
      discs[i].y = relax.particles().y[i];
    }
  }
  shrink_to_touch(discs, walls);
  DemSystem dem(p);
  for (const DiscSpec& d : discs) dem.particles().add(d);
  for (const Wall& w : walls) dem.add_wall(w);
  dem.add_wall(Wall::circle({0.5, 0.25}, 0.1));
  PreparationParams pp;
  pp.confining_stress = 2e3;
  pp.area = 0.25 - 0.5 * M_PI * 0.01;
  pp.dt = 0.1 * dem.critical_time_step();
  pp.consolidation_steps = 20000;
  pp.shrink_steps = 2000;
  pp.settle_steps = 2000;
  pp.bond_tolerance = 1e-5;
  pp.bond_after_settling = true;
  pp.cavity_wall = 4;
  const PreparationReport r = prepare_sample(dem, pp);
  EXPECT_NEAR(r.stress_reached / pp.confining_stress, 1.0, 0.05);
  EXPECT_GT(r.radius_scale, 1.0);
  EXPECT_GT(r.bonds, 100u);
  EXPECT_EQ(dem.walls()[4].radius, 0.0);  // the constraint is gone
  // Unloaded before bonding: no pair overlaps, so the bonds start without force.
  EXPECT_LT(r.final_stress, 1e-6 * pp.confining_stress);
}

TEST(BondDamping, TheTangentialDashpotDampsShear) {
  // A bonded pair, one disc sliding past the other: the sliding velocity at the contact oscillates (the
  // tangential spring against the discs' inertia); the tangential dashpot takes the oscillation out.
  auto spin_oscillation = [](double xi) {
    DemParams p = params(true);
    p.bond->damping_ratio = xi;
    DemSystem dem(p);
    dem.particles().add({.id = 0, .radius = kR, .density = kDensity});
    dem.particles().add({.id = 1, .x = 2.0 * kR, .radius = kR, .density = kDensity, .vy = 0.01});
    dem.create_bonds(1e-6);
    const double dt = 0.02 * dem.critical_time_step();
    double largest = 0.0;
    for (int s = 0; s < 20000; ++s) {
      dem.step(dt);
      if (s < 18000) continue;
      // Sliding velocity at the contact: the relative tangential velocity less the spins' share.
      const ParticleStore& q = dem.particles();
      const double dx = q.x[1] - q.x[0], dy = q.y[1] - q.y[0], d = std::hypot(dx, dy);
      const double tx = -dy / d, ty = dx / d;
      const double slide =
          (q.vx[1] - q.vx[0]) * tx + (q.vy[1] - q.vy[0]) * ty - kR * (q.omega[0] + q.omega[1]);
      largest = std::max(largest, std::abs(slide));
    }
    EXPECT_EQ(dem.bonds().size(), 1u);
    return largest;
  };
  const double undamped = spin_oscillation(0.0), damped = spin_oscillation(0.5);
  EXPECT_GT(undamped, 1e-3);  // of the order of the initial 0.01 m/s
  EXPECT_LT(damped, 1e-6 * undamped);
}

}  // namespace

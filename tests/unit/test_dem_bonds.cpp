// Bonds (docs/model.md §6.5-6.6): a pair pulled apart traces the linear-softening law and breaks at delta_2,
// a sheared pair breaks at F_bt, a chain of N bonds has stiffness K/N, and a broken pair falls back to the
// contact law.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "bplbm/dem/dem_system.hpp"

namespace {

using namespace bplbm::dem;

constexpr double kR = 0.01, kRho = 2650.0;

// Values of Wang et al. (2019): K = 2e7 N/m, F_bn = 5 N, xi = 0.5; K_t = 1e7 N/m.
DemParams bonded_params() {
  DemParams params;
  params.skin = 1e-4;
  params.contact = ContactParams{.k_n = 5e7, .k_t = 5e7, .damping_ratio = 0.5, .friction = 0.1};
  params.bond = BondParams{
      .k_n = 2e7, .k_t = 1e7, .tensile_strength = 5.0, .softening_ratio = 2.0, .damping_ratio = 0.5};
  return params;
}

// Particle 1 fixed at the origin; particle 2 touching it on the +x side, moving with (vx, vy), also
// kinematic.
DemSystem bonded_pair(const DemParams& params, double vx, double vy) {
  DemSystem dem(params);
  dem.particles().add({.id = 1, .x = 0.0, .y = 0.0, .radius = kR, .density = kRho, .flags = kFixed});
  dem.particles().add(
      {.id = 2, .x = 2.0 * kR, .y = 0.0, .radius = kR, .density = kRho, .vx = vx, .vy = vy, .flags = kFixed});
  EXPECT_EQ(dem.create_bonds(1e-9), 1u);
  return dem;
}

TEST(DemBond, PulledApartTracesTheSofteningLawAndBreaksAtDelta2) {
  const DemParams params = bonded_params();
  const double v = 1e-6;  // slow: the dashpot adds 2 xi sqrt(m* K) v = 2.9e-3 N (0.06 % of F_bn)
  DemSystem dem = bonded_pair(params, v, 0.0);
  const BondModel model(*params.bond);
  const double delta_2 = model.delta_2();
  ASSERT_NEAR(delta_2, -5e-7, 1e-20);
  const double dt = 1e-5;  // 0.1 mm/s would need 0.05 s; this is 50000 steps to delta_2
  double peak = 0.0, worst_curve = 0.0;
  for (int s = 0; s < 60000 && dem.bond_breaks().empty(); ++s) {
    dem.step(dt);
    const auto& p = dem.particles();
    if (dem.bonds().empty()) break;
    const double tension = -p.fx[1];  // on the moving disc, towards the fixed one
    peak = std::max(peak, tension);
    const double delta = 2.0 * kR - p.x[1];
    worst_curve = std::max(worst_curve, std::abs(tension + model.normal_force(delta)));
  }
  ASSERT_EQ(dem.bond_breaks().size(), 1u);
  const BondBreak& b = dem.bond_breaks()[0];
  EXPECT_EQ(b.mode, BondBreakMode::kTension);
  EXPECT_EQ(b.id_a, 1);
  EXPECT_EQ(b.id_b, 2);
  EXPECT_NEAR(peak / 5.0, 1.0, 1e-2);
  EXPECT_NEAR(b.overlap / delta_2, 1.0, 1e-2);
  EXPECT_NEAR(b.x, kR - 0.5 * b.overlap, 1e-15);  // middle of the gap
  EXPECT_NEAR(b.time, b.step * dt, 1e-9);
  EXPECT_LT(worst_curve, 0.01 * 5.0);  // F(delta) along the whole path, dashpot included
  // Broken for good: pulling on does nothing, and the pair is only a (open) contact now.
  for (int s = 0; s < 100; ++s) dem.step(dt);
  EXPECT_EQ(dem.particles().fx[1], 0.0);
  EXPECT_EQ(dem.bond_breaks().size(), 1u);
  std::printf(
      "[ measured ] peak %.6f N (F_bn 5, %+.2e), break delta %.6e m (delta_2 %.6e, %+.2e), max |F - "
      "F(delta)| %.3e N\n",
      peak, peak / 5.0 - 1.0, b.overlap, delta_2, b.overlap / delta_2 - 1.0, worst_curve);
}

TEST(DemBond, ShearedBreaksAtTheShearStrength) {
  DemParams params = bonded_params();
  params.bond->shear_strength = 3.0;  // F_bt [N], distinct from F_bn
  const double dt = 1e-5, v = 1e-6;
  DemSystem dem = bonded_pair(params, 0.0, v);
  double peak = 0.0;
  for (int s = 0; s < 60000 && dem.bond_breaks().empty(); ++s) {
    dem.step(dt);
    if (!dem.bonds().empty()) peak = std::max(peak, std::abs(dem.particles().fy[1]));
  }
  ASSERT_EQ(dem.bond_breaks().size(), 1u);
  const BondBreak& b = dem.bond_breaks()[0];
  EXPECT_EQ(b.mode, BondBreakMode::kShear);
  EXPECT_NEAR(peak / 3.0, 1.0, 1e-2);
  EXPECT_NEAR(b.shear_force / 3.0, 1.0, 1e-2);
  EXPECT_GT(b.shear_force, 3.0);
  // Tangential elongation at failure: F_bt / K_t = 3e-7 m, reached after 0.3 s.
  EXPECT_NEAR(b.time / (3.0 / 1e7 / v), 1.0, 1e-2);
  std::printf("[ measured ] shear peak %.6f N (F_bt 3, %+.2e), |F_t| at break %.6f N, t %.6f s\n", peak,
              peak / 3.0 - 1.0, b.shear_force, b.time);
  // F_bt defaults to F_bn.
  EXPECT_EQ(bonded_params().bond->shear_strength_value(), 5.0);
}

TEST(DemBond, BrokenPairInteractsThroughTheContactLaw) {
  DemParams params = bonded_params();
  params.bond->shear_strength = 1e-3;                // breaks in shear at once
  DemSystem dem = bonded_pair(params, -1e-3, 1e-3);  // pushed together and sheared
  const double dt = 1e-6;
  for (int s = 0; s < 20; ++s) dem.step(dt);
  ASSERT_EQ(dem.bond_breaks().size(), 1u);
  EXPECT_EQ(dem.bond_breaks()[0].mode, BondBreakMode::kShear);
  const auto& p = dem.particles();
  const double delta = 2.0 * kR - std::hypot(p.x[1], p.y[1]);
  ASSERT_GT(delta, 0.0);
  // Normal force now k_n delta + dashpot, with the contact's k_n = 5e7 rather than the bond's 2e7.
  const double m_star = 0.5 * p.mass[0];
  const double rate = 1e-3 * p.x[1] / std::hypot(p.x[1], p.y[1]) - 1e-3 * p.y[1] / std::hypot(p.x[1], p.y[1]);
  const double fn_expected = 5e7 * delta + 2.0 * 0.5 * std::sqrt(m_star * 5e7) * rate;
  const double fn = (p.fx[1] * p.x[1] + p.fy[1] * p.y[1]) / std::hypot(p.x[1], p.y[1]);
  EXPECT_NEAR(fn / fn_expected, 1.0, 1e-9);
  EXPECT_EQ(dem.active_contacts(), 1u);
}

// N bonds (N + 1 touching discs on the x axis), disc 0 fixed, a static pull F at disc N: stiffness K / N.
double chain_stiffness(int n_bonds, double pull) {
  DemParams params = bonded_params();
  // The pair dashpots damp the chain's lowest mode weakly; a background damping settles it.
  const double m = kRho * std::numbers::pi * kR * kR;
  params.motion.damping = 2.0 * std::sqrt(m * 2e7) / n_bonds;
  DemSystem dem(params);
  for (int k = 0; k <= n_bonds; ++k) {
    dem.particles().add({.id = k,
                         .x = 2.0 * kR * k,
                         .y = 0.0,
                         .radius = kR,
                         .density = kRho,
                         .flags = k == 0 ? std::uint32_t{kFixed} : 0u});
  }
  EXPECT_EQ(dem.create_bonds(1e-9), static_cast<std::size_t>(n_bonds));
  const std::size_t last = dem.particles().size() - 1;
  const double x0 = dem.particles().x[last];
  dem.particles().fx_ext[last] = pull;
  const double dt = dem.suggested_time_step(0.1);
  for (int s = 0; s < 200000; ++s) dem.step(dt);
  return pull / (dem.particles().x[last] - x0);
}

TEST(DemBond, ChainOfNBondsHasStiffnessKOverN) {
  for (int n : {1, 4, 10}) {
    const double k = chain_stiffness(n, 0.5);  // 0.5 N, a tenth of F_bn: elastic branch
    EXPECT_NEAR(k / (2e7 / n), 1.0, 1e-6) << "N = " << n;
    std::printf("[ measured ] chain N %d: K_eff %.9e N/m, K/N %.9e, %+.2e\n", n, k, 2e7 / n,
                k / (2e7 / n) - 1.0);
  }
}

TEST(DemBond, CreateBondsUsesTheGapTolerance) {
  DemSystem dem(bonded_params());
  dem.particles().add({.id = 10, .x = 0.0, .y = 0.0, .radius = kR, .density = kRho});
  dem.particles().add(
      {.id = 11, .x = 2.0 * kR + 0.5e-3, .y = 0.0, .radius = kR, .density = kRho});  // gap 0.5 mm
  dem.particles().add({.id = 12, .x = 0.0, .y = 2.0 * kR + 2e-3, .radius = kR, .density = kRho});  // gap 2 mm
  dem.particles().add(
      {.id = 13, .x = -2.0 * kR + 1e-4, .y = 0.0, .radius = kR, .density = kRho});  // overlapping
  EXPECT_EQ(dem.create_bonds(1e-3), 2u);
  EXPECT_EQ(dem.create_bonds(1e-3), 0u);  // no duplicates
  EXPECT_EQ(dem.create_bonds(3e-3), 1u);  // 10-12
  ASSERT_EQ(dem.bonds().size(), 3u);
  EXPECT_EQ(dem.bonds()[0].id_a, 10);
  EXPECT_EQ(dem.bonds()[0].id_b, 11);
  EXPECT_EQ(dem.bonds()[2].id_b, 13);
  DemSystem unbonded(DemParams{.skin = 1e-4, .contact = bonded_params().contact});
  EXPECT_THROW(unbonded.create_bonds(1e-3), std::logic_error);
}

}  // namespace

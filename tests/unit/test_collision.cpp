// Collision operators and Zou–He reconstruction: conservation, fixed points and equivalences, to round-off.
#include <gtest/gtest.h>

#include <random>

#include "bplbm/lbm/boundary.hpp"
#include "bplbm/lbm/collision.hpp"
#include "bplbm/lbm/stream_collide.hpp"

namespace {

using namespace bplbm::lbm;

// A near-equilibrium random state (stored shifted, f - w).
std::array<double, 9> random_state(std::mt19937& gen, double rho, double ux, double uy) {
  std::uniform_real_distribution<double> noise(-1e-3, 1e-3);
  std::array<double, 9> f;
  for (int k = 0; k < 9; ++k)
    f[k] = d2q9::equilibrium_shifted(k, rho, ux, uy) + noise(gen) * d2q9::kWeight[k];
  return f;
}

void moments(const std::array<double, 9>& f, double& rho, double& jx, double& jy) {
  rho = 1.0;
  jx = jy = 0.0;
  for (int k = 0; k < 9; ++k) {
    rho += f[k];
    jx += d2q9::kEx[k] * f[k];
    jy += d2q9::kEy[k] * f[k];
  }
}

template <class Op>
void expect_conserves(const Op& op) {
  std::mt19937 gen(42);
  for (int trial = 0; trial < 100; ++trial) {
    auto f = random_state(gen, 1.02, 0.05, -0.03);
    double r0, x0, y0, r1, x1, y1;
    moments(f, r0, x0, y0);
    op.template collide<false>(f.data(), 0.0, 0.0);
    moments(f, r1, x1, y1);
    EXPECT_NEAR(r1, r0, 1e-15);
    EXPECT_NEAR(x1, x0, 1e-15);
    EXPECT_NEAR(y1, y0, 1e-15);
    // Forced: the momentum grows by exactly the force, mass stays.
    auto g = random_state(gen, 0.98, -0.02, 0.04);
    moments(g, r0, x0, y0);
    op.template collide<true>(g.data(), 1e-4, -2e-4);
    moments(g, r1, x1, y1);
    EXPECT_NEAR(r1, r0, 1e-15);
    EXPECT_NEAR(x1 - x0, 1e-4, 1e-15);
    EXPECT_NEAR(y1 - y0, -2e-4, 1e-15);
  }
}

template <class Op>
void expect_equilibrium_fixed(const Op& op) {
  std::array<double, 9> f;
  for (int k = 0; k < 9; ++k) f[k] = d2q9::equilibrium_shifted(k, 1.01, 0.04, 0.02);
  const auto before = f;
  op.template collide<false>(f.data(), 0.0, 0.0);
  // MRT's epsilon equilibrium matches the second-order f^eq only to O(u^4): allow for it.
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(f[k], before[k], 1e-6) << "k = " << k;
}

TEST(Collision, BgkConservesMassAndMomentum) { expect_conserves(Bgk{1.0 / 0.7}); }
TEST(Collision, TrtConservesMassAndMomentum) { expect_conserves(Trt::from_tau(0.51, 0.1875)); }
TEST(Collision, MrtConservesMassAndMomentum) { expect_conserves(Mrt{1.64, 1.54, 1.9, 1.0 / 0.6}); }
TEST(Collision, RrConservesMassAndMomentum) {
  expect_conserves(Rr::from_tau(0.50001, 0.0));
  expect_conserves(Rr::from_tau(0.50001, 0.17));
  expect_conserves(Rr::from_tau(0.50001, 0.17, 1.0));
}

// The bulk rate relaxes the trace of the stress apart: with rate 1 a pure trace (A_xx = A_yy) is removed in
// one collision while a pure deviator (A_xx = -A_yy) keeps its (1 - omega) share.
TEST(Collision, RrBulkRateRelaxesTheTraceApart) {
  const Rr op = Rr::from_tau(0.6, 0.0, 1.0);
  for (const double sign : {1.0, -1.0}) {
    const double axx = 1e-3, ayy = sign * 1e-3;
    std::array<double, 9> f;
    for (int k = 0; k < 9; ++k) {
      const double ex = d2q9::kEx[k], ey = d2q9::kEy[k];
      f[k] = d2q9::kWeight[k] * 4.5 * ((ex * ex - 1.0 / 3.0) * axx + (ey * ey - 1.0 / 3.0) * ayy);
    }
    op.collide<false>(f.data(), 0.0, 0.0);
    const double mxx = f[1] + f[3] + f[5] + f[6] + f[7] + f[8], drho = f[0] + mxx + f[2] + f[4];
    const double after = mxx - drho / 3.0;  // A_xx after (u = 0)
    EXPECT_NEAR(after, sign > 0 ? 0.0 : (1.0 - 1.0 / 0.6) * axx, 1e-18);
  }
}

TEST(Collision, EquilibriumIsAFixedPoint) {
  expect_equilibrium_fixed(Bgk{1.0 / 0.8});
  expect_equilibrium_fixed(Trt::from_tau(0.8, 0.25));
  expect_equilibrium_fixed(Mrt{1.2, 1.3, 1.4, 1.0 / 0.8});
}

// Rr's equilibrium carries the third- and fourth-order Hermite terms (rho ux^2 uy, ..., rho ux^2 uy^2), so
// the second-order f^eq is not its fixed point; what one collision makes of it is.
TEST(Collision, RrEquilibriumIsAFixedPoint) {
  for (const Rr& op : {Rr::from_tau(0.8, 0.0), Rr::from_tau(0.50001, 0.2)}) {
    std::array<double, 9> f;
    for (int k = 0; k < 9; ++k) f[k] = d2q9::equilibrium_shifted(k, 1.01, 0.04, 0.02);
    op.collide<false>(f.data(), 0.0, 0.0);
    const auto once = f;
    op.collide<false>(f.data(), 0.0, 0.0);
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(f[k], once[k], 1e-17) << "k = " << k;
  }
}

// A regularized state at rest (equilibrium plus a non-equilibrium that is a second-order Hermite term) is
// relaxed by Rr exactly as BGK relaxes it: the third- and fourth-order terms by which they differ are
// products with u.
TEST(Collision, RrIsBgkOnARegularizedStateAtRest) {
  const double tau = 0.6, ux = 0.0, uy = 0.0, rho = 1.001;
  const double axx = 2e-4, ayy = -1e-4, axy = 3e-4;  // a second-order Hermite non-equilibrium
  std::array<double, 9> a, b;
  for (int k = 0; k < 9; ++k) {
    const double ex = d2q9::kEx[k], ey = d2q9::kEy[k];
    const double h = (ex * ex - 1.0 / 3.0) * axx + (ey * ey - 1.0 / 3.0) * ayy + 2.0 * ex * ey * axy;
    a[k] = b[k] = d2q9::equilibrium_shifted(k, rho, ux, uy) + d2q9::kWeight[k] * 4.5 * h;
  }
  Bgk{1.0 / tau}.collide<false>(a.data(), 0.0, 0.0);
  Rr::from_tau(tau, 0.0).collide<false>(b.data(), 0.0, 0.0);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(a[k], b[k], 1e-17) << "k = " << k;
}

// Smagorinsky in Rr: the local tau solves tau_eff (tau_eff - tau) = les_factor |A| / (4 rho), so a state
// with a known non-equilibrium stress A relaxes it by exactly (1 - 1/tau_eff).
TEST(Collision, RrSmagorinskyRelaxesWithTheEddyTau) {
  const double tau = 0.50002, c = 0.15, rho = 1.0, axy = 2e-3;
  std::array<double, 9> f;
  for (int k = 0; k < 9; ++k)
    f[k] = d2q9::kWeight[k] * 4.5 * 2.0 * d2q9::kEx[k] * d2q9::kEy[k] * axy;  // u = 0, A_xy only
  const Rr op = Rr::from_tau(tau, c);
  op.collide<false>(f.data(), 0.0, 0.0);
  const double after = f[5] - f[6] + f[7] - f[8];  // A_xy after (u = 0)
  const double norm = std::sqrt(2.0) * axy;
  const double tau_eff = 0.5 * (tau + std::sqrt(tau * tau + 18.0 * std::sqrt(2.0) * c * c * norm / rho));
  EXPECT_NEAR(after, (1.0 - 1.0 / tau_eff) * axy, 1e-17);
  EXPECT_GT(tau_eff - tau, 5e-4);  // the eddy viscosity is what relaxes this stress
  // nu_t = cs^2 (tau_eff - tau) equals (C h)^2 |S|, |S| = |A| / (sqrt(2) rho cs^2 tau_eff).
  const double nu_t = (tau_eff - tau) / 3.0;
  EXPECT_NEAR(nu_t, c * c * norm / (std::sqrt(2.0) * rho * tau_eff / 3.0), 1e-15);
}

TEST(Collision, TrtWithEqualRatesIsBgk) {
  std::mt19937 gen(1);
  for (int trial = 0; trial < 20; ++trial) {
    auto a = random_state(gen, 1.0, 0.03, 0.01), b = a;
    Bgk{1.0 / 0.9}.collide<true>(a.data(), 2e-5, 1e-5);
    Trt{1.0 / 0.9, 1.0 / 0.9}.collide<true>(b.data(), 2e-5, 1e-5);
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(a[k], b[k], 1e-16);
  }
}

TEST(Collision, MrtWithEvenAndOddRatesIsTrt) {
  // MRT with s_e = s_eps = s_nu = omega+ and s_q = omega- relaxes exactly like TRT, forcing included.
  const Trt trt = Trt::from_tau(0.65, 0.1875);
  const Mrt mrt{trt.omega_plus, trt.omega_plus, trt.omega_minus, trt.omega_plus};
  std::mt19937 gen(7);
  for (int trial = 0; trial < 20; ++trial) {
    auto a = random_state(gen, 1.03, -0.04, 0.02), b = a;
    trt.collide<true>(a.data(), -3e-5, 4e-5);
    mrt.collide<true>(b.data(), -3e-5, 4e-5);
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(a[k], b[k], 1e-16);
  }
}

TEST(ZouHe, EquilibriumPressureNodeIsTheEquilibriumOfItsDensityAndNormalVelocity) {
  std::mt19937 gen(5);
  for (Side side : {Side::kLeft, Side::kRight, Side::kBottom, Side::kTop}) {
    auto f = random_state(gen, 1.0, 0.02, 0.01), z = f;
    ZouHeNode zh{0, side, true, false, 0.997, 0.0, 0.0};
    reconstruct_zou_he(zh, z.data());  // the Zou-He velocity of the same known populations
    double rho_z, jx_z, jy_z;
    moments(z, rho_z, jx_z, jy_z);
    ZouHeNode eq{0, side, true, true, 0.997, 0.0, 0.0};
    EXPECT_TRUE(reconstruct_zou_he(eq, f.data()));
    double rho, jx, jy;
    moments(f, rho, jx, jy);
    EXPECT_NEAR(rho, 0.997, 1e-15) << side_name(side);
    EXPECT_NEAR(jx, jx_z, 1e-15) << side_name(side);
    EXPECT_NEAR(jy, jy_z, 1e-15) << side_name(side);
    for (int k = 0; k < 9; ++k)
      EXPECT_NEAR(f[k], bplbm::lbm::d2q9::equilibrium_shifted(k, rho, jx / rho, jy / rho), 1e-15);
  }
}

TEST(ZouHe, PressureNodeTakesItsDensityAndVelocityNodeItsVelocity) {
  std::mt19937 gen(3);
  for (Side side : {Side::kLeft, Side::kRight, Side::kBottom, Side::kTop}) {
    auto f = random_state(gen, 1.0, 0.02, 0.01);
    ZouHeNode p{0, side, true, false, 1.004, 0.0, 0.0};
    reconstruct_zou_he(p, f.data());
    double rho, jx, jy;
    moments(f, rho, jx, jy);
    EXPECT_NEAR(rho, 1.004, 1e-15) << side_name(side);
    // Tangential velocity is zero at a pressure node.
    const bool vertical = side == Side::kLeft || side == Side::kRight;
    EXPECT_NEAR(vertical ? jy : jx, 0.0, 1e-15) << side_name(side);

    auto g = random_state(gen, 1.0, 0.02, 0.01);
    ZouHeNode v{0, side, false, false, 0.0, 0.03, -0.01};
    reconstruct_zou_he(v, g.data());
    moments(g, rho, jx, jy);
    EXPECT_NEAR(jx / rho, 0.03, 1e-15) << side_name(side);
    EXPECT_NEAR(jy / rho, -0.01, 1e-15) << side_name(side);
  }
}

}  // namespace

namespace {

// Every lane of the eight-cell code gives what the one-cell code gives, to round-off: Rr with and without the
// subgrid model and the bulk rate, forced and not. (Not bitwise: the compiler may contract a * b + c
// differently in the two instantiations, which is why the bulk kernel collides every cell as a lane.)
TEST(Collision, RrLanesRoundAsTheScalarCode) {
  std::mt19937 gen(11);
  for (const Rr& op :
       {Rr::from_tau(0.50001, 0.0), Rr::from_tau(0.6, 0.17), Rr::from_tau(0.50001, 0.15, 1.0)}) {
    std::array<std::array<double, 9>, 8> cells;
    for (auto& c : cells) c = random_state(gen, 1.01, 0.03, -0.02);
    Vec8 v[9];
    for (int k = 0; k < 9; ++k)
      for (int l = 0; l < 8; ++l) v[k][l] = cells[static_cast<std::size_t>(l)][static_cast<std::size_t>(k)];
    Vec8 u[9];
    for (int k = 0; k < 9; ++k) u[k] = v[k];
    auto plain = cells;
    op.collide<true>(v, 1e-5, -2e-5);
    op.collide<false>(u, 0.0, 0.0);
    for (int l = 0; l < 8; ++l) {
      auto& c = cells[static_cast<std::size_t>(l)];
      auto& p = plain[static_cast<std::size_t>(l)];
      op.collide<true>(c.data(), 1e-5, -2e-5);
      op.collide<false>(p.data(), 0.0, 0.0);
      for (int k = 0; k < 9; ++k) {
        EXPECT_NEAR(v[k][l], c[static_cast<std::size_t>(k)], 1e-16) << "forced, lane " << l << " k " << k;
        EXPECT_NEAR(u[k][l], p[static_cast<std::size_t>(k)], 1e-16) << "lane " << l << " k " << k;
      }
    }
  }
}

}  // namespace

namespace {

// Eight cells as lanes of the double and of the float kernel (lanes.hpp), from the same stored floats.
struct BothLanes {
  Vec8 d[9];
  Float8 f[9];
  explicit BothLanes(const std::array<std::array<double, 9>, 8>& cells) {
    for (int k = 0; k < 9; ++k)
      for (int l = 0; l < 8; ++l) {
        const float stored =
            static_cast<float>(cells[static_cast<std::size_t>(l)][static_cast<std::size_t>(k)]);
        d[k][l] = stored;
        f[k][l] = stored;
      }
  }
  // The largest difference of the two post-collision states, and of their densities (sum f~).
  void differences(double& population, double& density) const {
    population = density = 0.0;
    for (int l = 0; l < 8; ++l) {
      double sd = 0.0, sf = 0.0;
      for (int k = 0; k < 9; ++k) {
        population = std::fmax(population, std::fabs(d[k][l] - f[k][l]));
        sd += d[k][l];
        sf += f[k][l];
      }
      density = std::fmax(density, std::fabs(sd - sf));
    }
  }
};

// The float lanes follow the double code to float rounding of the shifted populations (|f~| ~ 3e-3 here:
// 2e-10 each), rho - 1 (their sum) included: far below the ~1e-7 by which rho - 1 differs from cell to cell
// in the wellbore's pressure-driven flows, where rounding of rho itself (6e-8) would not be.
TEST(Collision, FloatLanesFollowTheDoubleCodeToFloatRounding) {
  std::mt19937 gen(5);
  std::array<std::array<double, 9>, 8> cells;
  for (auto& c : cells) c = random_state(gen, 1.0 + 7e-5, 0.01, -0.005);
  const Trt trt = Trt::from_tau(0.6, 0.25);
  const Rr rr = Rr::from_tau(0.500012, 0.1);
  double population = 0.0, density = 0.0;
  {
    BothLanes s(cells);
    trt.collide<true>(s.d, 1e-6, -2e-6);
    trt.collide<true>(s.f, 1e-6, -2e-6);
    s.differences(population, density);
    EXPECT_LT(population, 3e-9) << "trt";
    EXPECT_LT(density, 2e-9) << "trt";
  }
  {
    BothLanes s(cells);
    rr.collide<false>(s.d, 0.0, 0.0);
    rr.collide<false>(s.f, 0.0, 0.0);
    s.differences(population, density);
    EXPECT_LT(population, 3e-9) << "rr + Smagorinsky";
    EXPECT_LT(density, 2e-9) << "rr + Smagorinsky";
  }
}

// A grain's deep interior in float: the equilibrium at the solid's velocity keeps each cell's rho - 1 to
// float rounding of the populations (|f~| ~ 1e-4 here: ~1e-11), not of 1 + (rho - 1), which keeps only
// rho - 1's first digits (6e-8 of ~3e-4).
TEST(Collision, FloatInteriorKeepsTheDensityOfEachCell) {
  std::mt19937 gen(9);
  std::array<std::array<double, 9>, 8> cells;
  for (auto& c : cells) c = random_state(gen, 1.0 + 7e-5, 0.001, 0.0);
  SolidField field;
  field.x = {3.0};
  field.y = {0.5};
  field.ux = {1e-4};
  field.uy = {-2e-4};
  field.omega = {1e-5};
  field.momentum.assign(3, 0.0);
  BothLanes s(cells);
  double before[8];
  for (int l = 0; l < 8; ++l) {
    before[l] = 0.0;
    for (int k = 0; k < 9; ++k) before[l] += s.f[k][l];
  }
  MomentumRun run;
  interior_collide8(s.d, field, run, 0, 0, 0);
  interior_collide8(s.f, field, run, 0, 0, 0);
  double population = 0.0, density = 0.0;
  s.differences(population, density);
  EXPECT_LT(density, 2e-10);
  EXPECT_LT(population, 2e-10);
  for (int l = 0; l < 8; ++l) {
    double after = 0.0;
    for (int k = 0; k < 9; ++k) after += s.f[k][l];
    EXPECT_NEAR(after, before[l], 2e-10) << "lane " << l;
  }
}

}  // namespace

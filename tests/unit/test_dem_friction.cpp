// Coulomb friction (docs/model.md §6.4): a disc launched along a wall under gravity slides with deceleration
// mu g while friction spins it up, until it rolls at 2/3 of its launch speed (I = m r^2 / 2).
#include <gtest/gtest.h>

#include <cmath>

#include "bplbm/dem/dem_system.hpp"

namespace {

using namespace bplbm::dem;

TEST(DemFriction, SlidingDiscDeceleratesAtMuG) {
  const double r = 0.01, g = 9.81, mu = 0.3, v0 = 1.0, k_n = 5e7;
  DemParams params;
  params.skin = 1e-4;
  params.motion.gravity = {0.0, -g};
  params.contact = ContactParams{.k_n = k_n, .k_t = k_n, .damping_ratio = 0.5, .friction = mu};
  DemSystem dem(params);
  dem.add_wall(Wall::line({0.0, 0.0}, {0.0, 1.0}));
  dem.particles().add({.id = 1, .x = 0.0, .y = r, .radius = r, .density = 2650.0, .vx = v0});
  dem.particles().y[0] = r - dem.particles().mass[0] * g / k_n;  // resting overlap m g / k_n
  const double dt = 0.05 * dem.critical_time_step();
  // Sliding lasts v0 / (3 mu g) = 0.113 s: the slip velocity v - omega r falls at mu g + mu g m r^2 / I.
  const double t_slide = v0 / (3.0 * mu * g);
  auto run_to = [&](double t) {
    while (dem.time() < t) dem.step(dt);
    return std::pair{dem.time(), dem.particles().vx[0]};
  };
  const auto [t1, v1] = run_to(0.1 * t_slide);
  const auto [t2, v2] = run_to(0.9 * t_slide);
  const double deceleration = -(v2 - v1) / (t2 - t1);
  EXPECT_NEAR(deceleration / (mu * g), 1.0, 1e-2);
  // Rolling afterwards: v = 2 v0 / 3 and omega = -v / r (averaged over the stick-slip ripple of the spring).
  run_to(2.0 * t_slide);
  double v_mean = 0.0, w_mean = 0.0;
  const int samples = 20000;
  for (int s = 0; s < samples; ++s) {
    dem.step(dt);
    v_mean += dem.particles().vx[0] / samples;
    w_mean += dem.particles().omega[0] / samples;
  }
  EXPECT_NEAR(v_mean / (2.0 * v0 / 3.0), 1.0, 1e-2);
  EXPECT_NEAR(-w_mean * r / v_mean, 1.0, 1e-2);
  std::printf("[ measured ] deceleration %.6f m/s^2 (mu g %.6f, %+.2e); rolling v %.6f (2/3 v0, %+.2e)\n",
              deceleration, mu * g, deceleration / (mu * g) - 1.0, v_mean, v_mean / (2.0 * v0 / 3.0) - 1.0);
}

}  // namespace

// Circular walls (the wellbore cavity's constraint, docs/model.md §6.7, §6.10): a disc resting on the outside
// of a circle under gravity overlaps it by m g / k_n; when the circle shrinks the disc follows it down; when
// it grows at a steady rate the dashpot sees the surface's own velocity, so the disc carried along still
// overlaps by m g / k_n.
#include <gtest/gtest.h>

#include <cmath>

#include "bplbm/dem/dem_system.hpp"

namespace {

using namespace bplbm::dem;

constexpr double kR0 = 0.1, kRadius = 0.01, kDensity = 2650.0, kG = 9.81, kKn = 1e6;

DemSystem disc_on_circle(double radius) {
  DemParams params;
  params.skin = 1e-3;
  params.motion.gravity = {0.0, -kG};
  params.contact = ContactParams{.k_n = kKn, .k_t = kKn, .damping_ratio = 0.7, .friction = 0.5};
  DemSystem dem(params);
  dem.particles().add({.id = 0, .x = 0.0, .y = radius + kRadius, .radius = kRadius, .density = kDensity});
  dem.add_wall(Wall::circle({0.0, 0.0}, radius));
  return dem;
}

double expected_overlap(const DemSystem& dem) { return dem.particles().mass[0] * kG / kKn; }

TEST(CircleWall, DiscRestsOnTheOutside) {
  DemSystem dem = disc_on_circle(kR0);
  const double dt = 0.05 * dem.critical_time_step();
  for (int s = 0; s < 40000; ++s) dem.step(dt);
  const double overlap = kR0 + kRadius - dem.particles().y[0];
  EXPECT_NEAR(overlap / expected_overlap(dem), 1.0, 1e-3);
  EXPECT_NEAR(dem.particles().x[0], 0.0, 1e-12);
}

TEST(CircleWall, ShrinkingCircleLetsTheDiscDown) {
  DemSystem dem = disc_on_circle(kR0);
  const double dt = 0.05 * dem.critical_time_step();
  const double rate = -0.01;  // m/s
  const int shrink_steps = 20000;
  double radius = kR0;
  for (int s = 0; s < shrink_steps + 40000; ++s) {
    if (s < shrink_steps) {
      radius += rate * dt;
      dem.set_wall(0, Wall::circle({0.0, 0.0}, radius, rate));
    } else if (s == shrink_steps) {
      dem.set_wall(0, Wall::circle({0.0, 0.0}, radius, 0.0));
    }
    dem.step(dt);
  }
  ASSERT_LT(radius, kR0 - 0.005);
  const double overlap = radius + kRadius - dem.particles().y[0];
  EXPECT_NEAR(overlap / expected_overlap(dem), 1.0, 1e-3);
}

TEST(CircleWall, DashpotSeesTheSurfaceVelocity) {
  DemSystem dem = disc_on_circle(kR0);
  const double dt = 0.05 * dem.critical_time_step();
  const double rate = 0.02;  // growing: the surface pushes the disc up at a steady 2 cm/s
  double radius = kR0;
  for (int s = 0; s < 40000; ++s) {
    radius += rate * dt;
    dem.set_wall(0, Wall::circle({0.0, 0.0}, radius, rate));
    dem.step(dt);
  }
  // Carried along at the surface's speed: no relative normal velocity, so the spring alone holds the
  // weight (seen from a wall at rest the overlap would shrink at 2 cm/s, and the dashpot term c_n v, about
  // 3 m g here, would have to be made up by the spring).
  EXPECT_NEAR(dem.particles().vy[0], rate, 1e-6);
  const double overlap = radius + kRadius - dem.particles().y[0];
  EXPECT_NEAR(overlap / expected_overlap(dem), 1.0, 2e-3);
}

TEST(CircleWall, RejectsBadGeometry) {
  EXPECT_THROW(Wall::circle({0.0, 0.0}, -1.0), std::invalid_argument);
  EXPECT_THROW(Wall::circle({NAN, 0.0}, 1.0), std::invalid_argument);
}

}  // namespace

// Binary normal collision of two equal discs under the linear spring-dashpot law (docs/model.md §6.3):
// restitution and contact time against the damped linear oscillator, with and without the no-tension clamp.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "bplbm/dem/dem_system.hpp"

namespace {

using namespace bplbm::dem;
constexpr double kPi = std::numbers::pi;

struct Collision {
  double restitution;   // -(relative normal velocity after) / (before)
  double contact_time;  // time with a non-zero contact force [s]
  double omega_n;       // sqrt(k_n / m*) [rad/s]
  double momentum_error;
};

// Discs r = 1 cm, rho_s = 2650 kg/m^3 on the x axis approaching at +-v0, k_n = 5e7 N/m (Wang et al. 2019),
// no friction.
Collision collide(double xi, bool no_tension) {
  const double r = 0.01, rho = 2650.0, v0 = 0.1, k_n = 5e7;
  DemParams params;
  params.skin = 1e-4;
  params.contact =
      ContactParams{.k_n = k_n, .k_t = k_n, .damping_ratio = xi, .friction = 0.5, .no_tension = no_tension};
  DemSystem dem(params);
  dem.particles().add({.id = 1, .x = 0.0, .y = 0.0, .radius = r, .density = rho, .vx = v0});
  dem.particles().add({.id = 2, .x = 2.0 * r + 2e-6, .y = 0.0, .radius = r, .density = rho, .vx = -v0});
  const double m = dem.particles().mass[0];
  const double omega_n = std::sqrt(k_n / (0.5 * m));
  const double t_c = kPi / (omega_n * std::sqrt(1.0 - xi * xi));
  const double dt = t_c / 1000.0;
  int in_contact = 0;
  for (int s = 0; s < 3000; ++s) {
    dem.step(dt);
    if (dem.particles().fx[1] != 0.0) ++in_contact;
  }
  const auto& p = dem.particles();
  return Collision{(p.vx[1] - p.vx[0]) / (2.0 * v0), in_contact * dt, omega_n,
                   std::abs(m * (p.vx[0] + p.vx[1])) / (m * v0)};
}

// Linear oscillator: e = exp(-pi xi / sqrt(1 - xi^2)), t_c = pi / (omega_n sqrt(1 - xi^2)).
void expect_linear_oscillator(double xi) {
  const Collision c = collide(xi, /*no_tension=*/false);
  const double e = std::exp(-kPi * xi / std::sqrt(1.0 - xi * xi));
  const double t_c = kPi / (c.omega_n * std::sqrt(1.0 - xi * xi));
  EXPECT_NEAR(c.restitution / e, 1.0, 5e-3) << "xi = " << xi;
  EXPECT_NEAR(c.contact_time / t_c, 1.0, 1e-2) << "xi = " << xi;
  EXPECT_LT(c.momentum_error, 1e-12);
  std::printf("[ measured ] xi %.2f  e %.6f (exact %.6f, %+.2e)  t_c %.6e s (exact %.6e, %+.2e)\n", xi,
              c.restitution, e, c.restitution / e - 1.0, c.contact_time, t_c, c.contact_time / t_c - 1.0);
}

TEST(DemCollision, RestitutionAndContactTimeOfTheLinearOscillator) {
  expect_linear_oscillator(0.5);  // the damping ratio of Wang et al. (2019)
  expect_linear_oscillator(0.2);
  expect_linear_oscillator(0.0);
}

// With F_n clamped at 0 the contact ends when k delta + c delta' = 0, i.e. at omega_d t* = pi -
// atan(2 xi sqrt(1 - xi^2) / (1 - 2 xi^2)) (xi < 1/sqrt 2), and e = exp(-xi omega_n t*) |cos(omega_d t*) -
// xi / sqrt(1 - xi^2) sin(omega_d t*)| (Schwager & Poeschel 2007).
TEST(DemCollision, NoTensionClampEndsTheContactWhenTheForceVanishes) {
  for (double xi : {0.5, 0.2}) {
    const Collision c = collide(xi, /*no_tension=*/true);
    const double s = std::sqrt(1.0 - xi * xi), omega_d = c.omega_n * s;
    const double phase = kPi - std::atan(2.0 * xi * s / (1.0 - 2.0 * xi * xi));
    const double t_star = phase / omega_d;
    const double e =
        std::exp(-xi * c.omega_n * t_star) * std::abs(std::cos(phase) - xi / s * std::sin(phase));
    EXPECT_NEAR(c.restitution / e, 1.0, 5e-3) << "xi = " << xi;
    EXPECT_NEAR(c.contact_time / t_star, 1.0, 1e-2) << "xi = " << xi;
    std::printf(
        "[ measured ] clamped xi %.2f  e %.6f (exact %.6f, %+.2e; unclamped formula %.6f)  t_c %+.2e\n", xi,
        c.restitution, e, c.restitution / e - 1.0, std::exp(-kPi * xi / s), c.contact_time / t_star - 1.0);
  }
}

TEST(DemCollision, LawsAreChosenByName) {
  EXPECT_EQ(contact_law_from_name("linear-spring-dashpot"), ContactLaw::kLinearSpringDashpot);
  EXPECT_STREQ(contact_law_name(ContactLaw::kLinearSpringDashpot), "linear-spring-dashpot");
  EXPECT_THROW(contact_law_from_name("hertz"), std::invalid_argument);
  EXPECT_EQ(bond_law_from_name("linear-softening"), BondLaw::kLinearSoftening);
  EXPECT_THROW(bond_law_from_name("linear"), std::invalid_argument);
  EXPECT_THROW(ContactModel(ContactParams{.k_n = -1.0}), std::invalid_argument);
  EXPECT_THROW(DemSystem(DemParams{}), std::invalid_argument);  // skin not set
}

// The stability guard's worst overlap recorded by the force evaluation (force_overlap(), what the coupled
// scenes check every lattice step) against the pass over the contact list (worst_overlap()), at the step's
// end: the same pair and the same ratio to round-off, whether the worst is a bond, a contact or a wall.
TEST(DemCollision, TheForceEvaluationsWorstOverlapIsTheContactListsAtTheStepsEnd) {
  struct Case {
    const char* worst;
    double bond_gap, contact_gap, wall_gap;  // centre distance - radii sum (negative: overlap) [m]
    std::int64_t id_a, id_b;
    std::int32_t wall;
  };
  const Case cases[] = {{"bond", -8e-4, -3e-4, -2e-4, 0, 1, -1},
                        {"contact", -2e-4, -9e-4, -3e-4, 2, 3, -1},
                        {"wall", -2e-4, -3e-4, -7e-4, 4, -1, 0}};
  for (const Case& c : cases) {
    DemParams params;
    params.skin = 1e-4;
    params.contact = ContactParams{.k_n = 5e7, .k_t = 5e7, .damping_ratio = 0.5, .friction = 0.1};
    params.bond = BondParams{.k_n = 2e7, .k_t = 2e7, .tensile_strength = 5.0, .damping_ratio = 0.5};
    DemSystem dem(params);
    const double r = 0.01, rho = 3000.0;
    dem.particles().add({.id = 0, .x = 0.1, .y = 0.1, .radius = r, .density = rho});
    dem.particles().add({.id = 1, .x = 0.1 + 2 * r + c.bond_gap, .y = 0.1, .radius = r, .density = rho});
    ASSERT_EQ(dem.create_bonds(1e-5, /*rest_at_current=*/true), 1u);  // the bond at rest where it is
    dem.particles().add({.id = 2, .x = 0.2, .y = 0.1, .radius = r, .density = rho, .vx = 0.01});
    dem.particles().add(
        {.id = 3, .x = 0.2 + 1.8 * r + c.contact_gap, .y = 0.1, .radius = 0.8 * r, .density = rho});
    dem.particles().add({.id = 4, .x = 0.3, .y = r + c.wall_gap, .radius = r, .density = rho});
    dem.add_wall(Wall::line({0.0, 0.0}, {0.0, 1.0}));  // the floor y = 0
    for (int s = 0; s < 5; ++s) dem.step(1e-6);
    const DemSystem::Overlap listed = dem.worst_overlap(), recorded = dem.force_overlap();
    EXPECT_EQ(recorded.id_a, c.id_a) << c.worst;
    EXPECT_EQ(recorded.id_b, c.id_b) << c.worst;
    EXPECT_EQ(recorded.wall, c.wall) << c.worst;
    EXPECT_EQ(listed.id_a, recorded.id_a) << c.worst;
    EXPECT_EQ(listed.id_b, recorded.id_b) << c.worst;
    EXPECT_GT(recorded.ratio, 0.01) << c.worst;
    EXPECT_NEAR(recorded.ratio, listed.ratio, 1e-12 * listed.ratio) << c.worst;
    EXPECT_NEAR(recorded.x, listed.x, 1e-15) << c.worst;
    EXPECT_NEAR(recorded.y, listed.y, 1e-15) << c.worst;
  }
}

}  // namespace

// Fluid-solid momentum exchange through partially saturated cells (docs/model.md §5), on any rank count: a
// fixed disc straddling subdomain edges feels drag along the flow, the fluid loses exactly the momentum the
// disc gains, B = 0 leaves the fluid untouched, and fields and forces do not depend on the decomposition.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "bplbm/coupling/coverage.hpp"
#include "bplbm/coupling/field_coverage.hpp"
#include "bplbm/lbm/fluid.hpp"
#include "bplbm/parallel/decomposition.hpp"
#include "gather_moments.hpp"

namespace {

using namespace bplbm;

constexpr std::int64_t kNx = 40, kNy = 30;
constexpr double kTau = 0.7;

struct Result {
  std::vector<double> fields;                          // rho, ux, uy of every global cell
  std::vector<coupling::SolidForce> forces;            // of the last step
  double momentum_before = 0.0, momentum_after = 0.0;  // x momentum of the fluid around the last step
};

// The fluid's momentum (x, y) summed over all ranks.
std::array<double, 2> fluid_momentum(const lbm::Fluid& fluid, MPI_Comm comm) {
  const auto& b = fluid.decomposition().box();
  std::array<double, 2> p = {0.0, 0.0};
  for (std::int64_t j = 0; j < b.ym; ++j) {
    for (std::int64_t i = 0; i < b.xm; ++i) {
      const lbm::Moments m = fluid.moments(i, j);
      p[0] += m.rho * m.ux;
      p[1] += m.rho * m.uy;
    }
  }
  MPI_Allreduce(MPI_IN_PLACE, p.data(), 2, MPI_DOUBLE, MPI_SUM, comm);
  return p;
}

// A periodic lattice of kNx x kNy cells with body force (force_x, 0), TRT unless `op` says otherwise.
lbm::Fluid periodic_fluid(const parallel::Decomposition& dec, double force_x = 0.0,
                          const lbm::CollisionModel& op = lbm::Trt::from_tau(kTau, 0.1875)) {
  lbm::SideSpecs sides;
  for (auto& s : sides) s.type = lbm::SideType::kPeriodic;
  lbm::FluidParams params;
  params.collision = op;
  params.force_x = force_x;
  return lbm::Fluid(dec, params, sides);
}

Result run(MPI_Comm comm, int steps, coupling::Weighting weighting, bool with_solids,
           bool zero_weights = false) {
  parallel::Decomposition dec(comm, kNx, kNy, true, true);
  lbm::Fluid fluid = periodic_fluid(dec);
  fluid.initialise([](std::int64_t, std::int64_t) { return lbm::Moments{1.0, 0.02, 0.0}; }, nullptr);
  // A fixed disc at the centre (over the subdomain edges of most grids) and a slowly spinning one.
  std::vector<coupling::SolidDisc> discs = {{{20.3, 15.1, 6.4}, 0.0, 0.0, 0.0},
                                            {{7.0, 7.5, 3.2}, 0.0, 0.0, 0.002}};
  if (with_solids) {
    auto cells = coupling::cover(discs, dec.box(), fluid.grid(), weighting, kTau);
    if (zero_weights) {
      for (auto& c : cells)
        for (int s = 0; s < c.slots; ++s) c.slot[s].weight = 0.0;
    }
    fluid.set_solid_cells(std::move(cells));
  }
  Result r;
  for (int s = 0; s < steps; ++s) {
    if (s == steps - 1) r.momentum_before = fluid_momentum(fluid, comm)[0];
    fluid.exchange_halo();
    fluid.fill_boundaries();
    fluid.stream_collide();
  }
  r.momentum_after = fluid_momentum(fluid, comm)[0];
  r.forces = coupling::solid_forces(fluid.solid_cells(), discs, dec.box(), fluid.grid(), comm);
  r.fields = test_support::gather_moments(fluid, kNx, kNy, comm);
  return r;
}

TEST(Coupling, FixedDiscFeelsDragAndTheFluidLosesWhatTheDiscGains) {
  for (auto w : {coupling::Weighting::kLinear, coupling::Weighting::kNobleTorczynski}) {
    const Result r = run(MPI_COMM_WORLD, 50, w, true);
    EXPECT_GT(r.forces[0].fx, 0.0);  // drag along the flow
    const double gained = r.forces[0].fx + r.forces[1].fx;
    const double lost = r.momentum_before - r.momentum_after;
    // Exact but for the rounding of each covered cell's momentum to 2^-44 (lbm/momentum_rounding.hpp): at
    // most 2^-45 per cell.
    const double rounding = static_cast<double>(kNx * kNy) * 0x1.0p-45;
    EXPECT_NEAR(lost, gained, 1e-12 * std::abs(gained) + rounding);
  }
}

TEST(Coupling, ZeroWeightLeavesTheFluidAlone) {
  const Result with = run(MPI_COMM_WORLD, 30, coupling::Weighting::kLinear, true, true);
  const Result without = run(MPI_COMM_WORLD, 30, coupling::Weighting::kLinear, false);
  EXPECT_EQ(with.fields, without.fields);
  for (const auto& f : with.forces) {
    EXPECT_EQ(f.fx, 0.0);
    EXPECT_EQ(f.fy, 0.0);
    EXPECT_EQ(f.torque, 0.0);
  }
}

TEST(Coupling, FieldsAndForcesDoNotDependOnTheDecomposition) {
  const Result parallel_run = run(MPI_COMM_WORLD, 60, coupling::Weighting::kLinear, true);
  const Result serial_run = run(MPI_COMM_SELF, 60, coupling::Weighting::kLinear, true);
  EXPECT_EQ(parallel_run.fields, serial_run.fields);  // bitwise
  for (std::size_t d = 0; d < serial_run.forces.size(); ++d) {
    EXPECT_NEAR(parallel_run.forces[d].fx, serial_run.forces[d].fx,
                1e-12 * std::abs(serial_run.forces[d].fx));
    EXPECT_NEAR(parallel_run.forces[d].fy, serial_run.forces[d].fy,
                1e-12 * std::abs(serial_run.forces[0].fx));
    EXPECT_NEAR(parallel_run.forces[d].torque, serial_run.forces[d].torque,
                1e-12 * std::abs(serial_run.forces[0].fx) * 10.0);
  }
}

// Moving discs, two of them overlapping (cells of two solids, the list path), one spinning, one crossing
// subdomain edges, with a body force: the dense field must give what the SolidCell list gives.
std::vector<coupling::SolidDisc> moving_discs(int step) {
  const double t = static_cast<double>(step);
  return {{{20.3 + 0.013 * t, 15.1, 6.4}, 0.013, 0.0, 0.0},
          {{9.0, 8.5 - 0.021 * t, 3.2}, 0.0, -0.021, 0.002},
          {{12.0, 8.0 + 0.007 * t, 2.9}, 0.0, 0.007, -0.001},
          {{31.0 - 0.004 * t, 24.0, 5.7}, -0.004, 0.0, 0.0005}};
}

Result run_moving(MPI_Comm comm, int steps, bool field, double tolerance, bool interior,
                  const lbm::CollisionModel& op = lbm::Trt::from_tau(kTau, 0.1875)) {
  parallel::Decomposition dec(comm, kNx, kNy, true, true);
  lbm::Fluid fluid = periodic_fluid(dec, 1e-5, op);
  fluid.initialise([](std::int64_t, std::int64_t) { return lbm::Moments{1.0, 0.02, 0.01}; }, nullptr);
  const auto w = coupling::Weighting::kNobleTorczynski;
  std::vector<coupling::SolidDisc> discs = moving_discs(0);
  coupling::Coverage list(discs, std::vector<bool>(discs.size(), true), dec.box(), fluid.grid(), w, kTau,
                          tolerance, interior);
  lbm::SolidField solid_field;
  coupling::FieldCoverage dense(discs.size(), dec.box(), fluid.grid(), w, kTau, tolerance, interior,
                                solid_field);
  if (field) fluid.set_solid_field(&solid_field);
  Result r;
  for (int s = 0; s < steps; ++s) {
    discs = moving_discs(s);
    if (field) {
      std::vector<lbm::SolidCell> shared;
      dense.update(discs, solid_field, shared);
      fluid.set_solid_cells(std::move(shared));
    } else {
      fluid.set_solid_cells(list.cells(discs));
    }
    fluid.exchange_halo();
    fluid.fill_boundaries();
    fluid.stream_collide();
  }
  r.forces =
      field ? coupling::solid_forces(solid_field, fluid.solid_cells(), discs, dec.box(), fluid.grid(), comm)
            : coupling::solid_forces(fluid.solid_cells(), discs, dec.box(), fluid.grid(), comm);
  r.fields = test_support::gather_moments(fluid, kNx, kNy, comm);
  if (field) fluid.set_solid_field(nullptr);
  return r;
}

TEST(Coupling, DenseFieldGivesWhatTheCellListGives) {
  for (const double tolerance : {0.0, 0.05}) {
    for (const bool interior : {false, true}) {
      const Result a = run_moving(MPI_COMM_WORLD, 40, false, tolerance, interior);
      const Result b = run_moving(MPI_COMM_WORLD, 40, true, tolerance, interior);
      // The same rule, made by opposite pairs with the TRT collision fused and the blend folded into
      // per-lane coefficients (solid_field.hpp): equal to round-off, not bitwise.
      ASSERT_EQ(a.fields.size(), b.fields.size());
      for (std::size_t q = 0; q < a.fields.size(); ++q)
        ASSERT_NEAR(a.fields[q], b.fields[q], 1e-13) << "tolerance " << tolerance << " interior " << interior;
      for (std::size_t d = 0; d < a.forces.size(); ++d) {
        const double scale = std::abs(a.forces[d].fx) + std::abs(a.forces[d].fy);
        EXPECT_GT(scale, 0.0);
        EXPECT_NEAR(a.forces[d].fx, b.forces[d].fx, 1e-12 * scale);
        EXPECT_NEAR(a.forces[d].fy, b.forces[d].fy, 1e-12 * scale);
        EXPECT_NEAR(a.forces[d].torque, b.forces[d].torque, 1e-11 * scale * 10.0);
      }
    }
  }
}

// The recursive-regularized operator with a Smagorinsky model and the bulk rate 1 (the water wellbore's),
// at tau - 1/2 = 1e-5: the field path (raw-moment blend) against the list path.
TEST(Coupling, RrDenseFieldGivesWhatTheCellListGives) {
  // The field path blends rr's and the solid rule's raw moments (solid_field.hpp), the list path the
  // populations of rr's collision and of the rule: equal to round-off. With and without the subgrid model
  // and the bulk rate.
  for (const lbm::Rr& op : {lbm::Rr::from_tau(0.50001, 0.15, 1.0), lbm::Rr::from_tau(0.50001, 0.0)}) {
    const lbm::CollisionModel rr = op;
    const Result a = run_moving(MPI_COMM_WORLD, 40, false, 0.05, true, rr);
    const Result b = run_moving(MPI_COMM_WORLD, 40, true, 0.05, true, rr);
    ASSERT_EQ(a.fields.size(), b.fields.size());
    for (std::size_t q = 0; q < a.fields.size(); ++q)
      ASSERT_NEAR(a.fields[q], b.fields[q], 1e-13) << "les factor " << op.les_factor;
    for (std::size_t d = 0; d < a.forces.size(); ++d) {
      const double scale = std::abs(a.forces[d].fx) + std::abs(a.forces[d].fy);
      EXPECT_GT(scale, 0.0);
      EXPECT_NEAR(a.forces[d].fx, b.forces[d].fx, 1e-12 * scale);
      EXPECT_NEAR(a.forces[d].fy, b.forces[d].fy, 1e-12 * scale);
      EXPECT_NEAR(a.forces[d].torque, b.forces[d].torque, 1e-10 * scale);
    }
  }
}

TEST(Coupling, DenseFieldDoesNotDependOnTheDecomposition) {
  const Result parallel_run = run_moving(MPI_COMM_WORLD, 40, true, 0.0, false);
  const Result serial_run = run_moving(MPI_COMM_SELF, 40, true, 0.0, false);
  // A fluid cell beside a grain is collided by Trt::collide() in a fluid-only run of eight and by the fused
  // collision of psm_collide8() in a run with the grain's edge; the two round differently. The boxes start
  // at columns that are multiples of 8, so every cell is in the same run on every rank count: bitwise.
  ASSERT_EQ(parallel_run.fields.size(), serial_run.fields.size());
  std::size_t differ = 0;
  for (std::size_t q = 0; q < serial_run.fields.size(); ++q)
    differ += parallel_run.fields[q] != serial_run.fields[q];
  EXPECT_EQ(differ, 0u);
}

// Moving discs (deep interiors at equilibrium), no body force: what the fluid loses in a step, the discs
// gain, in x and y.
void expect_moving_discs_conserve_momentum(const lbm::CollisionModel& op) {
  parallel::Decomposition dec(MPI_COMM_WORLD, kNx, kNy, true, true);
  lbm::Fluid fluid = periodic_fluid(dec, 0.0, op);
  fluid.initialise(
      [](std::int64_t i, std::int64_t) {
        return lbm::Moments{1.0 + 1e-3 * static_cast<double>(i % 7), 0.02, 0.01};
      },
      nullptr);
  std::vector<coupling::SolidDisc> discs = moving_discs(0);
  lbm::SolidField field;
  coupling::FieldCoverage dense(discs.size(), dec.box(), fluid.grid(), coupling::Weighting::kNobleTorczynski,
                                kTau, 0.0, true, field);
  fluid.set_solid_field(&field);
  for (int s = 0; s < 20; ++s) {
    discs = moving_discs(s);
    std::vector<lbm::SolidCell> shared;
    dense.update(discs, field, shared);
    fluid.set_solid_cells(std::move(shared));
    const std::array<double, 2> before = fluid_momentum(fluid, dec.comm());
    fluid.exchange_halo();
    fluid.fill_boundaries();
    fluid.stream_collide();
    const std::array<double, 2> after = fluid_momentum(fluid, dec.comm());
    double gx = 0.0, gy = 0.0;
    for (const coupling::SolidForce& f :
         coupling::solid_forces(field, fluid.solid_cells(), discs, dec.box(), fluid.grid(), dec.comm())) {
      gx += f.fx;
      gy += f.fy;
    }
    EXPECT_GT(std::abs(gx) + std::abs(gy), 1e-6);
    EXPECT_NEAR(before[0] - after[0], gx, 1e-12);
    EXPECT_NEAR(before[1] - after[1], gy, 1e-12);
  }
  fluid.set_solid_field(nullptr);
}

TEST(Coupling, DenseFieldConservesMomentumWithEquilibriumInteriors) {
  expect_moving_discs_conserve_momentum(lbm::Trt::from_tau(kTau, 0.1875));
  expect_moving_discs_conserve_momentum(lbm::Rr::from_tau(0.50001, 0.15, 1.0));
}

TEST(Coupling, DenseFieldRestoredFromCachedPositionsEqualsTheOriginal) {
  // With a tolerance the field depends on where each disc was last recomputed; a coverage restored from
  // those positions (a restart) must give the same field as the run it continues.
  parallel::Decomposition dec(MPI_COMM_WORLD, kNx, kNy, true, true);
  lbm::Fluid fluid = periodic_fluid(dec);
  const auto w = coupling::Weighting::kNobleTorczynski;
  lbm::SolidField a, b;
  coupling::FieldCoverage original(4, dec.box(), fluid.grid(), w, kTau, 0.05, true, a);
  std::vector<lbm::SolidCell> shared_a, shared_b;
  for (int s = 0; s < 12; ++s) original.update(moving_discs(s), a, shared_a);
  EXPECT_GT(original.reused(), 0);
  coupling::FieldCoverage restored(4, dec.box(), fluid.grid(), w, kTau, 0.05, true, b);
  restored.restore_cache(original.cached_positions(), b);
  original.update(moving_discs(12), a, shared_a);
  restored.update(moving_discs(12), b, shared_b);
  EXPECT_EQ(a.code, b.code);
  EXPECT_EQ(a.weight, b.weight);
  EXPECT_EQ(a.runs, b.runs);
  ASSERT_EQ(shared_a.size(), shared_b.size());
  for (std::size_t k = 0; k < shared_a.size(); ++k) {
    EXPECT_EQ(shared_a[k].cell, shared_b[k].cell);
    EXPECT_EQ(shared_a[k].slot[0].weight, shared_b[k].slot[0].weight);
  }
  // Recomputed at the current positions instead (no restore), the field differs.
  lbm::SolidField c;
  coupling::FieldCoverage fresh(4, dec.box(), fluid.grid(), w, kTau, 0.05, true, c);
  std::vector<lbm::SolidCell> shared_c;
  fresh.update(moving_discs(12), c, shared_c);
  double local = 0.0;
  for (std::size_t k = 0; k < a.weight.size(); ++k) local += std::abs(a.weight[k] - c.weight[k]);
  double total = 0.0;
  MPI_Allreduce(&local, &total, 1, MPI_DOUBLE, MPI_SUM, dec.comm());
  EXPECT_GT(total, 0.0);
}

TEST(Coupling, SlotsVacatedAndPlacedGiveTheFieldOfTheDiscsHeld) {
  // What the particle coupling does when grains migrate: a disc leaves (its slot is vacated) and the others
  // arrive in a coverage with their fractions' places from elsewhere (place); the field is then that of a
  // coverage that held those discs all along.
  parallel::Decomposition dec(MPI_COMM_WORLD, kNx, kNy, true, true);
  lbm::Fluid fluid = periodic_fluid(dec);
  const auto w = coupling::Weighting::kNobleTorczynski;
  lbm::SolidField a, b;
  coupling::FieldCoverage original(4, dec.box(), fluid.grid(), w, kTau, 0.05, true, a);
  std::vector<lbm::SolidCell> shared_a, shared_b;
  for (int s = 0; s < 12; ++s) original.update(moving_discs(s), a, shared_a);
  coupling::FieldCoverage slots(0, dec.box(), fluid.grid(), w, kTau, 0.05, true, b);
  slots.resize(5, b);
  std::vector<coupling::SolidDisc> five = moving_discs(3);
  five.push_back({{16.0, 16.0, 4.0}, 0.0, 0.0, 0.0});  // a disc that then leaves
  slots.update(five, b, shared_b);
  slots.vacate(4);
  for (std::size_t d = 0; d < 4; ++d) {
    const coupling::Disc at = original.anchor(d);
    slots.place(d, at.x, at.y, at.r);
  }
  five = moving_discs(12);
  five.push_back({{0.0, 0.0, -1.0}, 0.0, 0.0, 0.0});  // empty slot
  original.update(moving_discs(12), a, shared_a);
  slots.update(five, b, shared_b);
  EXPECT_EQ(a.code, b.code);
  EXPECT_EQ(a.weight, b.weight);
  EXPECT_EQ(a.runs, b.runs);
  ASSERT_EQ(shared_a.size(), shared_b.size());
  for (std::size_t k = 0; k < shared_a.size(); ++k) {
    EXPECT_EQ(shared_a[k].cell, shared_b[k].cell);
    EXPECT_EQ(shared_a[k].slots, shared_b[k].slots);
    EXPECT_EQ(shared_a[k].slot[0].weight, shared_b[k].slot[0].weight);
  }
}

TEST(Coupling, RunClassesFollowTheCellCodes) {
  // Each run of eight owned cells is classed by its codes: no solid, one solid's deep interior, one
  // solid's edge (with its interior lanes), two solids (named in SolidField::pairs) or more; the kernel
  // trusts the class instead of the codes, so a wrong class would collide cells by the wrong rule.
  parallel::Decomposition dec(MPI_COMM_WORLD, kNx, kNy, true, true);
  lbm::Fluid fluid = periodic_fluid(dec);
  lbm::SolidField field;
  coupling::FieldCoverage coverage(4, dec.box(), fluid.grid(), coupling::Weighting::kNobleTorczynski, kTau,
                                   0.05, true, field);
  std::vector<lbm::SolidCell> shared;
  using F = lbm::SolidField;
  long seen[4] = {0, 0, 0, 0};  // fluid, interior, one solid, several
  long two_seen = 0;            // of the several: runs of two solids (two_solid_collide8())
  for (int s = 0; s < 12; ++s) {
    std::vector<coupling::SolidDisc> discs = moving_discs(s);
    discs[0].disc.r = 9.5;  // wide enough for runs of eight interior cells
    coverage.update(discs, field, shared);
    const lbm::LocalGrid& g = fluid.grid();
    for (std::int64_t j = 0; j < g.ym; ++j) {
      for (std::int64_t r = 0; r < field.runs_per_row; ++r) {
        std::vector<std::int32_t> distinct;  // the solids of the run, in lane order
        unsigned lanes[2] = {0, 0};          // the lanes of the first two
        unsigned inner = 0;
        bool one_interior = true;
        const std::int32_t first = field.code[static_cast<std::size_t>(g.index(8 * r, j))];
        for (int l = 0; l < 8; ++l) {
          const std::int32_t code = field.code[static_cast<std::size_t>(g.index(8 * r + l, j))];
          one_interior = one_interior && code <= -3 && code == first;
          if (code <= -3) inner |= 1u << l;
          if (code >= 0 || code <= -3) {
            const std::int32_t id = code >= 0 ? code : F::interior_id(code);
            auto it = std::find(distinct.begin(), distinct.end(), id);
            if (it == distinct.end()) it = distinct.insert(distinct.end(), id);
            const auto k = static_cast<std::size_t>(it - distinct.begin());
            if (k < 2) lanes[k] |= 1u << l;
          }
        }
        const std::int32_t run = field.runs[static_cast<std::size_t>(j * field.runs_per_row + r)];
        if (distinct.empty()) {
          EXPECT_EQ(run, F::kFluidRun);
          ++seen[0];
        } else if (one_interior) {
          EXPECT_EQ(run, first);
          ++seen[1];
        } else if (distinct.size() == 1) {
          ASSERT_GE(run, 0);
          EXPECT_EQ(F::run_solid(run), distinct[0]);
          EXPECT_EQ(F::run_inner(run), inner);
          ++seen[2];
        } else {
          if (distinct.size() == 2) {
            ASSERT_EQ(run, F::kTwoSolidRun);
            const F::TwoSolids& two = field.pairs[static_cast<std::size_t>(j * field.runs_per_row + r)];
            EXPECT_EQ(two.first, distinct[0]);
            EXPECT_EQ(two.second, distinct[1]);
            EXPECT_EQ(two.first_lanes, lanes[0]);
            EXPECT_EQ(two.second_lanes, lanes[1]);
            EXPECT_EQ(two.inner, inner);
            ++two_seen;
          } else {
            EXPECT_EQ(run, F::kMixedRun);
          }
          ++seen[3];
        }
      }
    }
  }
  MPI_Allreduce(MPI_IN_PLACE, seen, 4, MPI_LONG, MPI_SUM, dec.comm());
  for (long n : seen) EXPECT_GT(n, 0) << seen[0] << " " << seen[1] << " " << seen[2] << " " << seen[3];
  MPI_Allreduce(MPI_IN_PLACE, &two_seen, 1, MPI_LONG, MPI_SUM, dec.comm());
  EXPECT_GT(two_seen, 0);
}

}  // namespace

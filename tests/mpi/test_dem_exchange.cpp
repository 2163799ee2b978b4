// Particles spread over ranks (docs/model.md §9): owners, ghosts and migration give, on any rank count and
// process grid, the one-rank run bit for bit. Every rank runs the one-rank system itself as the reference
// and compares the particles it owns (every per-particle array, forces included) and the bond failures it
// records; the counts are summed over ranks so that no particle is lost or doubled.
#include <gtest/gtest.h>
#include <mpi.h>
#include <petscsys.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "bplbm/core/error.hpp"
#include "bplbm/dem/bond_model.hpp"
#include "bplbm/dem/dem_system.hpp"
#include "bplbm/dem/particle_exchange.hpp"
#include "bplbm/parallel/decomposition.hpp"
#include "bplbm/run/monitor.hpp"

namespace {

using namespace bplbm;
using dem::DemSystem;

constexpr double kSide = 1.0;          // the box [0, 1] x [0, 1] m
constexpr std::int64_t kCells = 20;    // coarse grid the decomposition splits (0.05 m cells)
constexpr double kRadiusMax = 0.0105;  // [m]

dem::DemParams block_params() {
  dem::DemParams params;
  params.skin = 0.3 * 0.009;
  params.contact = dem::ContactParams{.k_n = 5e7, .k_t = 5e7, .damping_ratio = 0.5, .friction = 0.3};
  params.bond = dem::BondParams{
      .k_n = 2e7, .k_t = 2e7, .tensile_strength = 20.0, .softening_ratio = 2.0, .damping_ratio = 0.0};
  return params;
}

/// The ghost reach of a system of these laws: 2 r_max + skin + the longest a bond gets (|delta_2| past its
/// rest state, which lies within the bonding tolerance).
double reach_of(const dem::DemParams& params, double tolerance) {
  return 2.0 * kRadiusMax + params.skin + std::abs(dem::BondModel(*params.bond).delta_2()) + tolerance;
}

/// A bonded triangular block of discs with radii 0.0098 .. 0.0105 m filling the box, drifting at 0.3 m/s in x
/// and in y with a random jitter of 4 mm/s (fixed seed): the undamped bonds stretch and soften, a few break
/// near step 500 and every bond by step 1500 in a cascade, after which the grains collide and scatter, and
/// cross the ranks' boxes all the while. The same on every rank.
DemSystem bonded_block(double& dt) {
  DemSystem sys(block_params());
  std::uint64_t state = 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  const double pitch = 0.0205, row = pitch * std::sqrt(3.0) / 2.0;
  std::int64_t id = 0;
  for (int j = 0; 0.03 + j * row < 0.97; ++j) {
    for (int i = 0; 0.03 + i * pitch + (j % 2) * 0.5 * pitch < 0.97; ++i) {
      dem::DiscSpec d;
      d.id = id++;
      d.x = 0.03 + i * pitch + (j % 2) * 0.5 * pitch;
      d.y = 0.03 + j * row;
      d.radius = 0.0098 + 0.0007 * uniform();
      d.density = 2650.0;
      d.vx = 0.3 + 0.008 * (uniform() - 0.5);
      d.vy = 0.3 + 0.008 * (uniform() - 0.5);
      sys.particles().add(d);
    }
  }
  for (const dem::Wall& w : dem::box_walls(0.0, 0.0, kSide, kSide)) sys.add_wall(w);
  sys.create_bonds(1e-3, true);
  dt = sys.suggested_time_step(0.1);
  return sys;
}

dem::RankGrid grid_of_world() {
  const parallel::Decomposition d(PETSC_COMM_WORLD, kCells, kCells, false, false);
  return dem::RankGrid::from_decomposition(d, 0.0, 0.0, kSide / static_cast<double>(kCells));
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Number of owned particles of `sys` whose every array differs from `ref`'s particle of the same id.
long mismatches(const DemSystem& sys, const DemSystem& ref) {
  const dem::ParticleStore& p = sys.particles();
  const dem::ParticleStore& q = ref.particles();
  long bad = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.is_ghost(i)) continue;
    const std::ptrdiff_t k = q.index_of(p.id[i]);
    if (k < 0) {
      ++bad;
      continue;
    }
    const auto j = static_cast<std::size_t>(k);
    const std::vector<double> dem::ParticleStore::*arrays[] = {
        &dem::ParticleStore::x,      &dem::ParticleStore::y,      &dem::ParticleStore::vx,
        &dem::ParticleStore::vy,     &dem::ParticleStore::theta,  &dem::ParticleStore::omega,
        &dem::ParticleStore::radius, &dem::ParticleStore::mass,   &dem::ParticleStore::fx,
        &dem::ParticleStore::fy,     &dem::ParticleStore::torque, &dem::ParticleStore::inertia};
    for (const auto a : arrays) {
      if (!same_bits((p.*a)[i], (q.*a)[j])) {
        ++bad;
        break;
      }
    }
  }
  return bad;
}

long sum(long v) {
  MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
  return v;
}

long owned_count(const DemSystem& sys) {
  long n = 0;
  for (std::size_t i = 0; i < sys.particles().size(); ++i) n += sys.particles().is_ghost(i) ? 0 : 1;
  return n;
}

/// Bond failures recorded here that the one-rank run did not record at the same step, bit for bit.
long foreign_breaks(const DemSystem& sys, const DemSystem& ref) {
  long bad = 0;
  for (const dem::BondBreak& b : sys.bond_breaks()) {
    bool found = false;
    for (const dem::BondBreak& r : ref.bond_breaks()) {
      if (r.id_a == b.id_a && r.id_b == b.id_b) {
        found = r.step == b.step && r.mode == b.mode && same_bits(r.x, b.x) && same_bits(r.y, b.y) &&
                same_bits(r.overlap, b.overlap) && same_bits(r.shear_force, b.shear_force);
        break;
      }
    }
    bad += found ? 0 : 1;
  }
  return bad;
}

TEST(ParticleExchange, BondedBlockIsBitwiseTheOneRankRun) {
  double dt = 0.0;
  DemSystem ref = bonded_block(dt);
  DemSystem sys = bonded_block(dt);
  const long total = static_cast<long>(ref.particles().size());
  dem::ParticleExchange exchange(MPI_COMM_WORLD, grid_of_world(), reach_of(sys.params(), 1e-3));
  exchange.distribute(sys);
  EXPECT_EQ(sum(owned_count(sys)), total);
  for (int step = 1; step <= 2000; ++step) {
    ref.step(dt);
    sys.step(dt);
    if (step % 1000 == 0) {
      EXPECT_EQ(sum(mismatches(sys, ref)), 0) << "step " << step;
      EXPECT_EQ(sum(owned_count(sys)), total) << "step " << step;
    }
  }
  // The run tested something: bonds broke, and with several ranks grains changed owner.
  const long breaks = sum(static_cast<long>(sys.bond_breaks().size()));
  EXPECT_EQ(breaks, static_cast<long>(ref.bond_breaks().size()));
  EXPECT_GT(breaks, 20);
  EXPECT_EQ(sum(foreign_breaks(sys, ref)), 0);
  // Gathered, the state is the one-rank run's, in the same order (what outputs and checkpoints are made of).
  const dem::DemState all = dem::gather_state(sys, MPI_COMM_WORLD);
  int me = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &me);
  if (me == 0) {
    const dem::DemState one = ref.state();
    EXPECT_EQ(all.id, one.id);
    EXPECT_EQ(std::memcmp(all.x.data(), one.x.data(), one.x.size() * sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(all.fx.data(), one.fx.data(), one.fx.size() * sizeof(double)), 0);
    EXPECT_EQ(all.bonds.size(), one.bonds.size());
    ASSERT_EQ(all.breaks.size(), one.breaks.size());
    for (std::size_t k = 0; k < one.breaks.size(); ++k) {
      EXPECT_EQ(all.breaks[k].step, one.breaks[k].step);
      EXPECT_EQ(all.breaks[k].id_a, one.breaks[k].id_a);
      EXPECT_EQ(all.breaks[k].id_b, one.breaks[k].id_b);
    }
    EXPECT_EQ(all.pairs.size(), one.pairs.size());
  }
  int size = 1, rank = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (size > 1) {
    EXPECT_GT(exchange.stats().reneighbours, 1);  // one rank has nothing to exchange
  }
  const long migrated = sum(static_cast<long>(exchange.stats().migrated));
  if (rank == 0)
    std::printf(
        "%ld particles, %ld bond failures, %ld migrations, %lld rebuilds of the ghosts in 2000 steps\n",
        total, breaks, migrated, static_cast<long long>(exchange.stats().reneighbours));
  if (size > 1) {
    EXPECT_GT(migrated, 0);
  }
}

/// Forward and reverse communication along the ghost lists (what the fluid coupling uses): after forward()
/// every ghost holds its owner's values; after reverse_sum() every owner holds its own value plus one per
/// ghost copy of it on other ranks, which the ranks' counts of their ghosts confirm.
TEST(ParticleExchange, ForwardAndReverseFollowTheGhostLists) {
  double dt = 0.0;
  DemSystem sys = bonded_block(dt);
  const std::size_t total = sys.particles().size();
  dem::ParticleExchange exchange(MPI_COMM_WORLD, grid_of_world(), reach_of(sys.params(), 1e-3));
  exchange.distribute(sys);
  for (int step = 0; step < 300; ++step) sys.step(dt);  // some migration first
  const dem::ParticleStore& p = sys.particles();
  std::vector<double> v(2 * p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    v[2 * i] = p.is_ghost(i) ? -1.0 : 2.0 * static_cast<double>(p.id[i]);
    v[2 * i + 1] = p.is_ghost(i) ? -1.0 : 0.5 + static_cast<double>(p.id[i]);
  }
  exchange.forward(v, 2);
  long wrong = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    wrong += v[2 * i] == 2.0 * static_cast<double>(p.id[i]) ? 0 : 1;
    wrong += v[2 * i + 1] == 0.5 + static_cast<double>(p.id[i]) ? 0 : 1;
  }
  EXPECT_EQ(sum(wrong), 0);
  // Reverse: each copy adds 1 to its owner.
  std::vector<double> ones(p.size(), 1.0);
  exchange.reverse_sum(ones, 1);
  std::vector<long> copies(total, 0), owned(total, 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto id = static_cast<std::size_t>(p.id[i]);
    if (p.is_ghost(i)) {
      ++copies[id];
    } else {
      owned[id] = static_cast<long>(ones[i]) - 1;
    }
  }
  MPI_Allreduce(MPI_IN_PLACE, copies.data(), static_cast<int>(total), MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, owned.data(), static_cast<int>(total), MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
  EXPECT_EQ(copies, owned);
  long ghosts = 0;
  for (long c : copies) ghosts += c;
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size > 1) {
    EXPECT_GT(ghosts, 0);
  }
}

/// The work handed to reverse_sum() and refresh() runs once, between the sends and the receives' use: the
/// owned entries it sets are summed with the ghosts' contributions as if they had been set before.
TEST(ParticleExchange, WorkOverlappedWithTheMessagesRunsOnceAndKeepsTheSums) {
  double dt = 0.0;
  DemSystem sys = bonded_block(dt);
  dem::ParticleExchange exchange(MPI_COMM_WORLD, grid_of_world(), reach_of(sys.params(), 1e-3));
  exchange.distribute(sys);
  for (int step = 0; step < 100; ++step) sys.step(dt);
  const dem::ParticleStore& p = sys.particles();
  std::vector<double> before(p.size()), overlapped(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    before[i] = p.is_ghost(i) ? 0.25 : static_cast<double>(p.id[i]);
    overlapped[i] = p.is_ghost(i) ? 0.25 : -1.0;
  }
  exchange.reverse_sum(before, 1);
  int calls = 0;
  exchange.reverse_sum(overlapped, 1, [&] {
    ++calls;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (!p.is_ghost(i)) overlapped[i] = static_cast<double>(p.id[i]);
  });
  EXPECT_EQ(calls, 1);
  long wrong = 0;
  for (std::size_t i = 0; i < p.size(); ++i) wrong += before[i] == overlapped[i] ? 0 : 1;
  EXPECT_EQ(sum(wrong), 0);
  int refreshed = 0;
  exchange.refresh(sys, [&] { ++refreshed; });
  EXPECT_EQ(refreshed, 1);
}

/// A refresh started at a step's end (start_refresh()) leaves the ghosts as they were until it is finished,
/// then gives them their owners' motion; any other call of the exchange finishes it first.
TEST(ParticleExchange, AStartedRefreshReachesTheGhostsWhenFinished) {
  double dt = 0.0;
  DemSystem sys = bonded_block(dt);
  dem::ParticleExchange exchange(MPI_COMM_WORLD, grid_of_world(), reach_of(sys.params(), 1e-3));
  exchange.distribute(sys);
  for (int step = 0; step < 100; ++step) sys.step(dt);
  dem::ParticleStore& p = sys.particles();
  auto mark = [&](double offset) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.is_ghost(i)) continue;
      p.vx[i] = offset + static_cast<double>(p.id[i]);
      p.omega[i] = -offset - static_cast<double>(p.id[i]);
    }
  };
  auto ghosts_marked = [&](double offset) {
    long marked = 0, ghosts = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (!p.is_ghost(i)) continue;
      ++ghosts;
      const double id = static_cast<double>(p.id[i]);
      marked += p.vx[i] == offset + id && p.omega[i] == -offset - id ? 1 : 0;
    }
    return std::pair<long, long>{sum(marked), sum(ghosts)};
  };
  mark(1000.0);
  exchange.start_refresh(sys);
  EXPECT_EQ(ghosts_marked(1000.0).first, 0);  // not yet taken
  exchange.finish_refresh();
  const auto [marked, ghosts] = ghosts_marked(1000.0);
  EXPECT_EQ(marked, ghosts);
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size > 1) {
    EXPECT_GT(ghosts, 0);
  }
  exchange.finish_refresh();  // nothing pending: nothing happens
  // Left pending, it is finished by the next exchange (here forward()) before that one's messages.
  mark(2000.0);
  exchange.start_refresh(sys);
  std::vector<double> v(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) v[i] = p.is_ghost(i) ? -1.0 : static_cast<double>(p.id[i]);
  exchange.forward(v, 1);
  long wrong = 0;
  for (std::size_t i = 0; i < p.size(); ++i) wrong += v[i] == static_cast<double>(p.id[i]) ? 0 : 1;
  EXPECT_EQ(sum(wrong), 0);
  EXPECT_EQ(ghosts_marked(2000.0).first, ghosts);
}

/// A particle removed by hand on one rank, with no rebuild after it: that rank's ghost lists no longer
/// follow its particles, so the next step rebuilds on every rank (its refresh still sent and received,
/// blank) instead of refreshing by stale indices, and no rank waits for a message that never comes.
TEST(ParticleExchange, AParticleRemovedByHandOnOneRankRebuildsEveryRank) {
  double dt = 0.0;
  DemSystem sys = bonded_block(dt);
  const long total = static_cast<long>(sys.particles().size());
  dem::ParticleExchange exchange(MPI_COMM_WORLD, grid_of_world(), reach_of(sys.params(), 1e-3));
  exchange.distribute(sys);
  for (int step = 0; step < 50; ++step) sys.step(dt);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const std::uint64_t epoch = exchange.epoch();
  if (rank == 0) {
    // The owned particle farthest from every other rank's box: its bonds and contacts are all here.
    const dem::ParticleStore& p = sys.particles();
    std::int64_t id = -1;
    double best = -1.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.is_ghost(i)) continue;
      double d = 1e9;
      for (int r = 1; r < size; ++r) d = std::min(d, exchange.grid().distance(r, p.x[i], p.y[i]));
      if (d > best) {
        best = d;
        id = p.id[i];
      }
    }
    ASSERT_GT(best, 2.0 * exchange.reach());
    ASSERT_EQ(sys.remove_particles({id}), 1u);
  }
  for (int step = 0; step < 20; ++step) sys.step(dt);
  EXPECT_EQ(sum(owned_count(sys)), total - 1);
  if (size > 1) {
    EXPECT_GT(exchange.epoch(), epoch);  // rebuilt
  }
}

/// An error one rank found between collectives is raised on every rank by the next update(), with that
/// rank's message, at no collective of its own.
TEST(ParticleExchange, AnErrorRaisedAtTheNextUpdateStopsEveryRank) {
  double dt = 0.0;
  DemSystem sys = bonded_block(dt);
  dem::ParticleExchange exchange(MPI_COMM_WORLD, grid_of_world(), reach_of(sys.params(), 1e-3));
  exchange.distribute(sys);
  sys.step(dt);  // nothing pending: no error
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (rank == size - 1) exchange.raise_at_next_update("the fluid force on particle 7 is not finite");
  std::string message;
  try {
    sys.step(dt);
  } catch (const core::UnstableError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("the fluid force on particle 7 is not finite"), std::string::npos) << message;
  // Raised once: the run could go on (a caller that catches it) without raising it again.
  EXPECT_NO_THROW(sys.step(dt));
}

/// Two grains bonded across the first cut of the grid (x, else y), pulled apart by opposite forces of 45 N
/// (the bond holds 50 N): the bond stretches past delta_1, softens and breaks while the grains have
/// different owners; the break step and the force history are the one-rank run's.
TEST(ParticleExchange, BondAcrossRanksSoftensAndBreaksAsOnOneRank) {
  const dem::RankGrid grid = grid_of_world();
  const bool across_x = grid.columns() > 1;
  if (!across_x && grid.rows() == 1) GTEST_SKIP() << "one box: no cut to straddle";
  const double cut = across_x ? grid.x_cuts()[0] : grid.y_cuts()[0];
  const double other = 0.5 * (across_x ? (grid.rows() > 1 ? grid.y_cuts()[0] : kSide)
                                       : (grid.columns() > 1 ? grid.x_cuts()[0] : kSide));
  dem::DemParams params = block_params();
  params.bond->tensile_strength = 50.0;
  auto make = [&] {
    DemSystem s(params);
    const double r = 0.01, half = 0.0099, pull = 45.0;
    dem::DiscSpec a{0, cut - half, other, r, 2650.0, 0.0, 0.0, 0.0, 0.0, 0};
    dem::DiscSpec b{1, cut + half, other, r, 2650.0, 0.0, 0.0, 0.0, 0.0, 0};
    if (!across_x) {
      std::swap(a.x, a.y);
      std::swap(b.x, b.y);
    }
    s.particles().add(a);
    s.particles().add(b);
    (across_x ? s.particles().fx_ext : s.particles().fy_ext) = {-pull, pull};
    s.create_bonds(1e-3, true);
    return s;
  };
  DemSystem ref = make(), sys = make();
  const double dt = ref.suggested_time_step(0.1);
  dem::ParticleExchange exchange(MPI_COMM_WORLD, grid, reach_of(params, 1e-3));
  exchange.distribute(sys);
  long force_mismatch = 0, steps = 0;
  bool softened = false;
  while (ref.bond_breaks().empty() && steps < 2000) {
    ref.step(dt);
    sys.step(dt);
    ++steps;
    force_mismatch += mismatches(sys, ref);
    if (!ref.bonds().empty()) {
      const dem::ParticleStore& q = ref.particles();
      const double delta = 0.02 - std::hypot(q.x[1] - q.x[0], q.y[1] - q.y[0]) - ref.bonds()[0].rest_overlap;
      softened = softened || delta < dem::BondModel(*params.bond).delta_1();
    }
  }
  ASSERT_EQ(ref.bond_breaks().size(), 1u);
  EXPECT_TRUE(softened);
  EXPECT_EQ(sum(force_mismatch), 0);
  const dem::ParticleStore& q = ref.particles();
  EXPECT_NE(grid.owner(q.x[0], q.y[0]), grid.owner(q.x[1], q.y[1]));
  const long recorded = sum(static_cast<long>(sys.bond_breaks().size()));
  EXPECT_EQ(recorded, 1);
  EXPECT_EQ(sum(foreign_breaks(sys, ref)), 0);
}

/// A grain that jumps past the neighbour ranks stops the run on every rank (exit 3), never a silent loss.
TEST(ParticleExchange, AGrainThatOutrunsTheReachStopsEveryRank) {
  const dem::RankGrid grid = grid_of_world();
  double dt = 0.0;
  DemSystem sys = bonded_block(dt);
  const double reach = reach_of(sys.params(), 1e-3);
  int far = -1;
  for (int r = 1; r < grid.size() && far < 0; ++r)
    if (grid.box_distance(0, r) > reach) far = r;
  if (far < 0) GTEST_SKIP() << "every box is within reach of every other";
  dem::ParticleExchange exchange(MPI_COMM_WORLD, grid, reach);
  exchange.distribute(sys);
  // Rank 0 moves its first owned grain into the far rank's box (its centre: a point of that box).
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (rank == 0) {
    dem::ParticleStore& p = sys.particles();
    for (double y = 0.01; y < kSide; y += 0.01) {
      for (double x = 0.01; x < kSide; x += 0.01) {
        if (grid.owner(x, y) != far) continue;
        p.x[0] = x;
        p.y[0] = y;
        y = kSide;
        break;
      }
    }
  }
  EXPECT_THROW(exchange.rebuild(sys), core::UnstableError);
}

/// The particle-count guard of DEM and coupled scenes (docs/model.md §8): held + removed = initial on every
/// rank, else exit 1 naming the step, also when only one rank lost a particle.
TEST(ParticleCountCheck, HeldPlusRemovedMustEqualTheStart) {
  double dt = 0.0;
  DemSystem sys = bonded_block(dt);
  const std::size_t initial = sys.particles().size();
  EXPECT_TRUE(run::particle_count_check(sys, MPI_COMM_WORLD, initial, 0, 3).failure.empty());
  sys.remove_particles({5, 6});
  EXPECT_TRUE(run::particle_count_check(sys, MPI_COMM_WORLD, initial, 2, 4).failure.empty());
  const run::CheckResult lost = run::particle_count_check(sys, MPI_COMM_WORLD, initial, 0, 7);
  EXPECT_NE(lost.failure.find("particle count changed at step 7"), std::string::npos) << lost.failure;
  EXPECT_FALSE(lost.unstable);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (rank == size - 1) sys.remove_particles({7});
  const run::CheckResult one = run::particle_count_check(sys, MPI_COMM_WORLD, initial, size > 1 ? 2 : 3, 9);
  EXPECT_EQ(one.failure.empty(), size == 1) << one.failure;
}

}  // namespace

// Particles spread over ranks (docs/model.md §9): the rank whose box holds a particle's centre owns it,
// and every rank holds ghost copies of the particles within `reach` of its box. As in LAMMPS (Plimpton
// 1995, "exchange" and "borders" on reneighbouring steps, "forward communication" between them), particles
// change owner and the ghost lists are rebuilt only when the contact list must be rebuilt anyway (some
// particle moved half the Verlet skin); between those steps the owners send their ghosts' positions and
// velocities, in a fixed order, to the neighbour ranks only. Bonds and contact histories travel with their
// particle. Owned particles see the same pairs as on one rank, summed in the same order of global ids
// (dem/dem_system.hpp), so their state is bitwise that of a one-rank run.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bplbm/dem/dem_system.hpp"

namespace bplbm::parallel {
class Decomposition;
}

namespace bplbm::dem {

/// The ranks' boxes in metres: a px x py grid of boxes, column fastest, split at the interior cuts; the
/// outer boxes reach to infinity, so that every point has exactly one owner.
class RankGrid {
 public:
  /// `x_cuts` (px - 1 values) and `y_cuts` (py - 1), increasing; `ranks`: px * py ranks, column fastest,
  /// each of 0 .. px py - 1 once. Throws std::invalid_argument otherwise.
  RankGrid(std::vector<double> x_cuts, std::vector<double> y_cuts, std::vector<int> ranks);
  /// The boxes of a lattice decomposition whose cell (i, j) covers [x0 + i h, x0 + (i + 1) h) x [y0 + j h,
  /// ...).
  static RankGrid from_decomposition(const parallel::Decomposition& d, double x0, double y0, double h);

  int size() const { return static_cast<int>(ranks_.size()); }
  int columns() const { return static_cast<int>(x_cuts_.size()) + 1; }
  int rows() const { return static_cast<int>(y_cuts_.size()) + 1; }
  const std::vector<double>& x_cuts() const { return x_cuts_; }
  const std::vector<double>& y_cuts() const { return y_cuts_; }
  /// The rank whose box holds (x, y) (a point on a cut belongs to the box above it).
  int owner(double x, double y) const;
  /// Distance [m] from (x, y) to `rank`'s box (0 inside).
  double distance(int rank, double x, double y) const;
  /// Distance [m] between the boxes of ranks a and b (0 if they touch).
  double box_distance(int a, int b) const;

 private:
  struct Span {
    double lo, hi;
  };
  Span column_span(int column) const;
  Span row_span(int row) const;

  std::vector<double> x_cuts_, y_cuts_;
  std::vector<int> ranks_;               // rank of (column, row), column fastest
  std::vector<int> column_of_, row_of_;  // by rank
};

/// What the exchange has done so far, for the benchmarks' communication report.
struct ExchangeStats {
  std::int64_t updates = 0;       // calls of update()
  std::int64_t reneighbours = 0;  // of which migrated and rebuilt the ghosts
  std::int64_t migrated = 0;      // particles sent to a new owner
  std::int64_t messages = 0;      // point-to-point messages sent
  std::int64_t bytes = 0;         // bytes sent in them
  double seconds = 0.0;           // wall time spent in update() and rebuild()
};

class ParticleExchange final : public Halo {
 public:
  /// `reach` [m] > 0: ghosts are sent to every rank whose box lies within reach of the particle. It must
  /// cover every interaction an owned particle can have until the next rebuild: 2 r_max + the Verlet skin +
  /// the longest a bond gets before it breaks (and the fluid coverage's reach in coupled runs). Not
  /// collective; throws std::invalid_argument if the grid does not match the communicator.
  ParticleExchange(MPI_Comm comm, RankGrid grid, double reach);
  ~ParticleExchange() override;
  ParticleExchange(const ParticleExchange&) = delete;
  ParticleExchange& operator=(const ParticleExchange&) = delete;

  /// Collective. From a system that holds every particle on every rank (as built from input or read from a
  /// checkpoint): keeps what this rank owns and its ghosts, the bonds and contacts of owned particles, and
  /// the bond failures whose first particle is owned (rank 0 keeps those of particles gone). Attaches itself
  /// as the system's halo. `forces_valid`: the system's forces are those of the end of its last step (a
  /// checkpoint's), which the next step's first kick uses.
  void distribute(DemSystem& sys, bool forces_valid = false);
  /// Collective, each step after the drift (DemSystem::step): migrates and rebuilds the ghosts if some rank's
  /// contact list is stale, else refreshes the ghosts. Throws core::UnstableError on every rank if a particle
  /// left for a rank that is not a neighbour, or a bond's partner is beyond the reach.
  void update(DemSystem& sys) override;
  /// Collective: migrates and rebuilds the ghosts now (after particles were removed or changed by hand).
  void rebuild(DemSystem& sys);
  /// Collective: sends the owned particles' positions and velocities to their ghosts now (after the last
  /// kick of a step, so that the ghosts' velocities are those of the step's end too). `meanwhile` runs
  /// while the messages travel: it may read the particles (the ghosts' positions are already those sent,
  /// their velocities not yet) but not change them.
  void refresh(DemSystem& sys, const std::function<void()>& meanwhile = {}) {
    start_refresh(sys);
    if (meanwhile) meanwhile();
    finish_refresh();
  }
  /// Collective, but it only posts the messages of refresh(): the ghosts take the values sent at
  /// finish_refresh(), which every other call of this exchange makes first. Until then the ghosts' values
  /// are those before the messages (their velocities before the step's last kick), and `sys` must not
  /// change its layout. The coupled step starts it at its end and finishes it before the next cover, so
  /// that the messages travel while the outputs and the analysis run.
  void start_refresh(DemSystem& sys);
  /// Not collective: completes the refresh that start_refresh() posted (nothing if none is pending).
  void finish_refresh();
  /// Not collective: an error this rank found between two collectives (e.g. a non-finite external force
  /// set before a step), raised on every rank by the next update(): its allreduce of the stale flag carries
  /// it (the lowest such rank's message), so that finding it costs no collective of its own.
  void raise_at_next_update(std::string error) {
    if (pending_error_.empty()) pending_error_ = std::move(error);
  }

  // Communication of per-particle values along the ghost lists (LAMMPS' forward and reverse
  // communication): `values` holds `width` doubles per local particle, in local order.
  /// Collective: each ghost's values become its owner's.
  void forward(std::vector<double>& values, int width);
  /// Collective: each ghost's values are added to its owner's (the ghosts' entries are left as they are).
  /// The owner adds the contributions in the order of its neighbours. The ghosts' entries are sent first;
  /// `meanwhile` runs while they travel and may set the owned particles' entries (not the ghosts').
  void reverse_sum(std::vector<double>& values, int width, const std::function<void()>& meanwhile = {});
  /// Counts the rebuilds of the ghost lists (distribute(), rebuild() and the reneighbouring steps of
  /// update()): the same on every rank; local indices keep their meaning while it does not change.
  std::uint64_t epoch() const { return epoch_; }

  const RankGrid& grid() const { return grid_; }
  double reach() const { return reach_; }
  /// Ranks whose box lies within reach of this rank's box, increasing.
  const std::vector<int>& neighbours() const { return neighbours_; }
  const ExchangeStats& stats() const { return stats_; }

 private:
  struct Ghosts {
    std::vector<std::int32_t> send;  // local indices of owned particles whose copies go to this neighbour
    std::int32_t recv_begin = 0, recv_end = 0;  // local index range of the ghosts it sends
  };
  /// Sends owned particles that left this box to their new owners, then rebuilds the ghosts.
  void migrate(DemSystem& sys, bool forces_valid);
  /// From the owned particles `next` (with the bond failures to keep) and candidate interactions: fetches
  /// the ghosts, keeps the interactions of owned particles once each, and restores the system to that.
  void build_ghosts(DemSystem& sys, DemState next, std::vector<Bond> bonds, std::vector<ContactPair> pairs,
                    std::vector<WallContact> walls, bool forces_valid);
  /// start_refresh()'s messages; `valid` false sends blank messages of the sizes the lists fix and takes
  /// nothing from those received (this rank's particles no longer follow the lists).
  void post_refresh(DemSystem& sys, bool valid);
  /// Sends `out[k]` to neighbours_[k] and returns what each sent here (one message each way per neighbour).
  /// The answer is recv_buffers_, valid until the next call.
  const std::vector<std::vector<char>>& swap(const std::vector<std::vector<char>>& out, int tag);
  /// Posts one send of `out[k]` to each neighbours_[k] into requests[k] (counted in the stats).
  void post_sends(const std::vector<std::vector<char>>& out, int tag, MPI_Request* requests);
  /// The first half of swap_known(): posts the receives of `expect[k]` bytes into recv_buffers_, then the
  /// sends of `out[k]` (which must stay unchanged until wait_known()).
  void post_known(const std::vector<std::vector<char>>& out, const std::vector<std::size_t>& expect, int tag);
  /// The second half: waits for the messages of post_known() and returns recv_buffers_.
  const std::vector<std::vector<char>>& wait_known(const std::vector<std::size_t>& expect);
  /// As swap(), where `expect[k]` bytes come from neighbours_[k] (the ghost lists fix them): the receives
  /// are posted before the sends and `meanwhile` runs before the wait.
  const std::vector<std::vector<char>>& swap_known(const std::vector<std::vector<char>>& out,
                                                   const std::vector<std::size_t>& expect, int tag,
                                                   const std::function<void()>& meanwhile);
  /// Throws core::UnstableError on every rank if `error` is not empty on some rank (the lowest such rank's
  /// message).
  void agree(const std::string& error) const;

  MPI_Comm comm_;
  int rank_ = 0;
  RankGrid grid_;
  double reach_;
  std::vector<int> neighbours_;
  std::vector<Ghosts> ghosts_;  // by neighbour
  std::vector<std::vector<char>> send_buffers_, recv_buffers_;
  std::vector<std::size_t> expect_;
  std::vector<MPI_Request> requests_;
  std::vector<MPI_Status> statuses_;
  std::string pending_error_;            // raise_at_next_update()
  ParticleStore* refreshing_ = nullptr;  // start_refresh()'s particles while its messages travel
  bool refresh_valid_ = true;            // post_refresh()'s `valid`
  std::uint64_t lists_layout_ = 0;       // the particles' layout_version() the ghost lists were built for
  ExchangeStats stats_;
  std::uint64_t epoch_ = 0;
};

/// Collective: the whole state of a system spread by a ParticleExchange, on `root` (empty elsewhere), as a
/// one-rank run holds it: owned particles in id order, every bond, listed pair and wall contact once (in id
/// order), the failures in the order they happened (by step, then by ids). Particle outputs, series and
/// checkpoints are made from it.
DemState gather_state(const DemSystem& sys, MPI_Comm comm, int root = 0);
/// Collective: gather_state() restored into a system with the same parameters and walls, on `root` (null
/// elsewhere), for outputs made as on one rank.
std::unique_ptr<DemSystem> gather_system(const DemSystem& sys, MPI_Comm comm, int root = 0);

/// Collective: `width` values per owned particle of `sys` (`rows` holds `width` per particle held, ghosts
/// included, in the store's order), on `root` in id order with the ids (both empty elsewhere): per-particle
/// data kept outside the system (e.g. the fluid coverage's positions) gathered as gather_state() gathers
/// the particles.
void gather_owned_rows(const DemSystem& sys, const std::vector<double>& rows, int width, MPI_Comm comm,
                       std::vector<std::int64_t>& ids, std::vector<double>& values, int root = 0);

/// The ghost reach a system's own interactions need: 2 r_max + the Verlet skin + the longest a bond of
/// it gets before it breaks [m].
double interaction_reach(const DemSystem& sys);

}  // namespace bplbm::dem

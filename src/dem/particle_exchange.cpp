#include "bplbm/dem/particle_exchange.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <set>
#include <stdexcept>
#include <tuple>
#include <type_traits>
#include <unordered_map>

#include "bplbm/core/agree.hpp"
#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"
#include "bplbm/parallel/decomposition.hpp"

namespace bplbm::dem {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kTagMigrants = 7101, kTagGhosts = 7102, kTagRefresh = 7103, kTagForward = 7104,
              kTagReverse = 7105;

/// One particle as it travels: the whole per-particle state of ParticleStore.
struct Record {
  std::int64_t id;
  std::uint32_t flags;
  std::uint32_t unused;
  double x, y, vx, vy, theta, omega, radius, mass, inertia, fx, fy, torque, fx_ext, fy_ext, torque_ext;
};
static_assert(std::is_trivially_copyable_v<Record> && std::is_trivially_copyable_v<Bond> &&
              std::is_trivially_copyable_v<BondBreak> && std::is_trivially_copyable_v<ContactPair> &&
              std::is_trivially_copyable_v<WallContact>);

/// What a ghost refresh sends per particle.
struct Motion {
  double x, y, vx, vy, theta, omega;
};

Record record_of(const ParticleStore& p, std::size_t i) {
  return Record{p.id[i], p.flags[i], 0u,          p.x[i],      p.y[i],      p.vx[i],
                p.vy[i], p.theta[i], p.omega[i],  p.radius[i], p.mass[i],   p.inertia[i],
                p.fx[i], p.fy[i],    p.torque[i], p.fx_ext[i], p.fy_ext[i], p.torque_ext[i]};
}

void append(DemState& s, const Record& r, std::uint32_t flags) {
  s.id.push_back(r.id);
  s.flags.push_back(flags);
  s.x.push_back(r.x);
  s.y.push_back(r.y);
  s.vx.push_back(r.vx);
  s.vy.push_back(r.vy);
  s.theta.push_back(r.theta);
  s.omega.push_back(r.omega);
  s.radius.push_back(r.radius);
  s.mass.push_back(r.mass);
  s.inertia.push_back(r.inertia);
  s.fx.push_back(r.fx);
  s.fy.push_back(r.fy);
  s.torque.push_back(r.torque);
  s.fx_ext.push_back(r.fx_ext);
  s.fy_ext.push_back(r.fy_ext);
  s.torque_ext.push_back(r.torque_ext);
}

Record record_of(const DemState& s, std::size_t i) {
  return Record{s.id[i], s.flags[i], 0u,          s.x[i],      s.y[i],      s.vx[i],
                s.vy[i], s.theta[i], s.omega[i],  s.radius[i], s.mass[i],   s.inertia[i],
                s.fx[i], s.fy[i],    s.torque[i], s.fx_ext[i], s.fy_ext[i], s.torque_ext[i]};
}

template <class T>
void put(std::vector<char>& buf, const T& v) {
  const std::size_t at = buf.size();
  buf.resize(at + sizeof(T));
  std::memcpy(buf.data() + at, &v, sizeof(T));
}

/// Reads trivially copyable values from a received message.
class Reader {
 public:
  explicit Reader(const std::vector<char>& buf) : buf_(buf) {}
  template <class T>
  T get() {
    if (at_ + sizeof(T) > buf_.size()) throw std::logic_error("particle exchange: short message");
    T v;
    std::memcpy(&v, buf_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  bool done() const { return at_ == buf_.size(); }

 private:
  const std::vector<char>& buf_;
  std::size_t at_ = 0;
};

/// A migrant's message part: the particle, then its bonds, pairs and wall contacts.
struct Migrant {
  Record particle;
  std::vector<Bond> bonds;
  std::vector<ContactPair> pairs;
  std::vector<WallContact> walls;
};

void put_migrants(std::vector<char>& buf, const std::vector<Migrant>& migrants) {
  put(buf, static_cast<std::int64_t>(migrants.size()));
  for (const Migrant& m : migrants) {
    put(buf, m.particle);
    put(buf, static_cast<std::int64_t>(m.bonds.size()));
    for (const Bond& b : m.bonds) put(buf, b);
    put(buf, static_cast<std::int64_t>(m.pairs.size()));
    for (const ContactPair& c : m.pairs) put(buf, c);
    put(buf, static_cast<std::int64_t>(m.walls.size()));
    for (const WallContact& c : m.walls) put(buf, c);
  }
}

template <class T>
std::vector<T> get_list(Reader& r) {
  const auto n = r.get<std::int64_t>();
  std::vector<T> v;
  v.reserve(static_cast<std::size_t>(n));
  for (std::int64_t k = 0; k < n; ++k) v.push_back(r.get<T>());
  return v;
}

std::vector<Migrant> get_migrants(const std::vector<char>& buf) {
  Reader r(buf);
  const auto n = r.get<std::int64_t>();
  std::vector<Migrant> out(static_cast<std::size_t>(n));
  for (Migrant& m : out) {
    m.particle = r.get<Record>();
    m.bonds = get_list<Bond>(r);
    m.pairs = get_list<ContactPair>(r);
    m.walls = get_list<WallContact>(r);
  }
  if (!r.done()) throw std::logic_error("particle exchange: long migrant message");
  return out;
}

/// Order and equality of id-keyed interactions (Bond, ContactPair): by (id_a, id_b).
struct ByIds {
  template <class T>
  bool operator()(const T& l, const T& r) const {
    return std::tie(l.id_a, l.id_b) < std::tie(r.id_a, r.id_b);
  }
};
/// Sorts `list` by ids and keeps the first of each (copies of one interaction from two ranks are equal).
template <class T>
void sort_unique_by_ids(std::vector<T>& list) {
  std::stable_sort(list.begin(), list.end(), ByIds{});
  list.erase(std::unique(list.begin(), list.end(),
                         [](const T& l, const T& r) { return l.id_a == r.id_a && l.id_b == r.id_b; }),
             list.end());
}

bool sorted_cuts(const std::vector<double>& cuts) {
  for (std::size_t k = 0; k < cuts.size(); ++k) {
    if (!std::isfinite(cuts[k])) return false;
    if (k > 0 && !(cuts[k] > cuts[k - 1])) return false;
  }
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------------------------- RankGrid

RankGrid::RankGrid(std::vector<double> x_cuts, std::vector<double> y_cuts, std::vector<int> ranks)
    : x_cuts_(std::move(x_cuts)), y_cuts_(std::move(y_cuts)), ranks_(std::move(ranks)) {
  if (!sorted_cuts(x_cuts_) || !sorted_cuts(y_cuts_))
    throw std::invalid_argument("rank grid: the cuts must be finite and increasing");
  const std::size_t n = static_cast<std::size_t>(columns()) * static_cast<std::size_t>(rows());
  if (ranks_.size() != n) throw std::invalid_argument("rank grid: one rank per box");
  column_of_.assign(n, -1);
  row_of_.assign(n, -1);
  for (std::size_t k = 0; k < n; ++k) {
    const int r = ranks_[k];
    if (r < 0 || static_cast<std::size_t>(r) >= n || column_of_[r] >= 0)
      throw std::invalid_argument("rank grid: every rank 0 .. N-1 once");
    column_of_[r] = static_cast<int>(k % static_cast<std::size_t>(columns()));
    row_of_[r] = static_cast<int>(k / static_cast<std::size_t>(columns()));
  }
}

RankGrid RankGrid::from_decomposition(const parallel::Decomposition& d, double x0, double y0, double h) {
  std::set<std::int64_t> xs, ys;
  for (const parallel::Box& b : d.all_boxes()) {
    xs.insert(b.xs);
    ys.insert(b.ys);
  }
  std::vector<double> x_cuts, y_cuts;
  for (std::int64_t v : xs)
    if (v > 0) x_cuts.push_back(x0 + static_cast<double>(v) * h);
  for (std::int64_t v : ys)
    if (v > 0) y_cuts.push_back(y0 + static_cast<double>(v) * h);
  const std::vector<std::int64_t> col(xs.begin(), xs.end()), row(ys.begin(), ys.end());
  std::vector<int> ranks(col.size() * row.size(), -1);
  const std::vector<parallel::Box>& boxes = d.all_boxes();
  for (std::size_t r = 0; r < boxes.size(); ++r) {
    const auto i = std::lower_bound(col.begin(), col.end(), boxes[r].xs) - col.begin();
    const auto j = std::lower_bound(row.begin(), row.end(), boxes[r].ys) - row.begin();
    ranks[static_cast<std::size_t>(j) * col.size() + static_cast<std::size_t>(i)] = static_cast<int>(r);
  }
  return RankGrid(std::move(x_cuts), std::move(y_cuts), std::move(ranks));
}

int RankGrid::owner(double x, double y) const {
  const auto i = std::upper_bound(x_cuts_.begin(), x_cuts_.end(), x) - x_cuts_.begin();
  const auto j = std::upper_bound(y_cuts_.begin(), y_cuts_.end(), y) - y_cuts_.begin();
  return ranks_[static_cast<std::size_t>(j) * static_cast<std::size_t>(columns()) +
                static_cast<std::size_t>(i)];
}

RankGrid::Span RankGrid::column_span(int column) const {
  return Span{column == 0 ? -kInf : x_cuts_[column - 1], column == columns() - 1 ? kInf : x_cuts_[column]};
}

RankGrid::Span RankGrid::row_span(int row) const {
  return Span{row == 0 ? -kInf : y_cuts_[row - 1], row == rows() - 1 ? kInf : y_cuts_[row]};
}

double RankGrid::distance(int rank, double x, double y) const {
  const Span cx = column_span(column_of_[rank]), cy = row_span(row_of_[rank]);
  const double dx = std::fmax(0.0, std::fmax(cx.lo - x, x - cx.hi));
  const double dy = std::fmax(0.0, std::fmax(cy.lo - y, y - cy.hi));
  return std::hypot(dx, dy);
}

double RankGrid::box_distance(int a, int b) const {
  auto gap = [](Span u, Span v) { return std::fmax(0.0, std::fmax(u.lo - v.hi, v.lo - u.hi)); };
  return std::hypot(gap(column_span(column_of_[a]), column_span(column_of_[b])),
                    gap(row_span(row_of_[a]), row_span(row_of_[b])));
}

// ------------------------------------------------------------------------------------- ParticleExchange

ParticleExchange::ParticleExchange(MPI_Comm comm, RankGrid grid, double reach)
    : comm_(comm), grid_(std::move(grid)), reach_(reach) {
  int size = 0;
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size);
  if (grid_.size() != size)
    throw std::invalid_argument(
        core::format("particle exchange: a grid of %d boxes for %d ranks", grid_.size(), size));
  if (!(reach_ > 0.0) || !std::isfinite(reach_))
    throw std::invalid_argument("particle exchange: the ghost reach must be positive and finite [m]");
  for (int r = 0; r < size; ++r)
    if (r != rank_ && grid_.box_distance(rank_, r) <= reach_) neighbours_.push_back(r);
  ghosts_.resize(neighbours_.size());
  send_buffers_.resize(neighbours_.size());
}

void ParticleExchange::agree(const std::string& error) const {
  if (std::string message = core::first_error(comm_, error); !message.empty())
    throw core::UnstableError(message);
}

void ParticleExchange::post_sends(const std::vector<std::vector<char>>& out, int tag, MPI_Request* requests) {
  for (std::size_t k = 0; k < neighbours_.size(); ++k) {
    MPI_Isend(out[k].data(), static_cast<int>(out[k].size()), MPI_BYTE, neighbours_[k], tag, comm_,
              &requests[k]);
    ++stats_.messages;
    stats_.bytes += static_cast<std::int64_t>(out[k].size());
  }
}

const std::vector<std::vector<char>>& ParticleExchange::swap(const std::vector<std::vector<char>>& out,
                                                             int tag) {
  const std::size_t n = neighbours_.size();
  std::vector<MPI_Request> requests(n, MPI_REQUEST_NULL);
  post_sends(out, tag, requests.data());
  std::vector<std::vector<char>>& in = recv_buffers_;  // reused: no allocation once they are large enough
  in.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    MPI_Status status;
    MPI_Probe(neighbours_[k], tag, comm_, &status);
    int count = 0;
    MPI_Get_count(&status, MPI_BYTE, &count);
    in[k].resize(static_cast<std::size_t>(count));
    MPI_Recv(in[k].data(), count, MPI_BYTE, neighbours_[k], tag, comm_, MPI_STATUS_IGNORE);
  }
  MPI_Waitall(static_cast<int>(n), requests.data(), MPI_STATUSES_IGNORE);
  return in;
}

void ParticleExchange::post_known(const std::vector<std::vector<char>>& out,
                                  const std::vector<std::size_t>& expect, int tag) {
  // The receives are posted first, so that an early message lands in place.
  const std::size_t n = neighbours_.size();
  requests_.assign(2 * n, MPI_REQUEST_NULL);
  std::vector<std::vector<char>>& in = recv_buffers_;
  in.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    in[k].resize(expect[k]);
    MPI_Irecv(in[k].data(), static_cast<int>(expect[k]), MPI_BYTE, neighbours_[k], tag, comm_,
              &requests_[n + k]);
  }
  post_sends(out, tag, requests_.data());
}

const std::vector<std::vector<char>>& ParticleExchange::wait_known(const std::vector<std::size_t>& expect) {
  const std::size_t n = neighbours_.size();
  statuses_.resize(2 * n);
  MPI_Waitall(static_cast<int>(2 * n), requests_.data(), statuses_.data());
  for (std::size_t k = 0; k < n; ++k) {
    int count = 0;
    MPI_Get_count(&statuses_[n + k], MPI_BYTE, &count);
    if (static_cast<std::size_t>(count) != expect[k])
      throw std::logic_error("particle exchange: a message of the wrong length from a neighbour");
  }
  return recv_buffers_;
}

const std::vector<std::vector<char>>& ParticleExchange::swap_known(const std::vector<std::vector<char>>& out,
                                                                   const std::vector<std::size_t>& expect,
                                                                   int tag,
                                                                   const std::function<void()>& meanwhile) {
  post_known(out, expect, tag);
  if (meanwhile) meanwhile();  // hides the messages' latency
  return wait_known(expect);
}

ParticleExchange::~ParticleExchange() {
  // A refresh still travelling (the run ended or stopped between start_refresh() and the next step):
  // its buffers must outlive the requests.
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (refreshing_ != nullptr && finalized == 0)
    MPI_Waitall(static_cast<int>(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE);
}

void ParticleExchange::distribute(DemSystem& sys, bool forces_valid) {
  finish_refresh();
  // Every rank holds every particle: keep the owned ones (no messages), then fetch the ghosts.
  const double started = MPI_Wtime();
  const ParticleStore& p = sys.particles();
  std::vector<char> owned(p.size(), 0);
  for (std::size_t i = 0; i < p.size(); ++i) owned[i] = grid_.owner(p.x[i], p.y[i]) == rank_ ? 1 : 0;
  DemState next;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (owned[i] != 0) append(next, record_of(p, i), p.flags[i] & ~std::uint32_t{kGhost});
  std::vector<Bond> bonds = sys.bonds();
  std::vector<ContactPair> pairs = sys.contact_list().pairs();
  std::vector<WallContact> walls;
  for (const WallContact& c : sys.contact_list().wall_contacts())
    if (owned[static_cast<std::size_t>(c.index)] != 0) walls.push_back(c);
  std::vector<BondBreak> breaks;
  for (const BondBreak& b : sys.bond_breaks()) {
    const std::ptrdiff_t a = p.index_of(b.id_a);
    if (a < 0 ? rank_ == 0 : owned[static_cast<std::size_t>(a)] != 0) breaks.push_back(b);
  }
  next.breaks = std::move(breaks);
  build_ghosts(sys, std::move(next), std::move(bonds), std::move(pairs), std::move(walls), forces_valid);
  sys.set_halo(this);
  stats_.seconds += MPI_Wtime() - started;
}

void ParticleExchange::update(DemSystem& sys) {
  finish_refresh();
  ++stats_.updates;
  std::string pending;
  pending.swap(pending_error_);
  if (grid_.size() == 1) {  // one rank: nothing to exchange, every particle stays owned
    if (!pending.empty()) throw core::UnstableError(pending);
    return;
  }
  const double started = MPI_Wtime();
  // Bit 0: some rank's contact list is stale; bit 1: some rank has an error to raise (the lowest rank's).
  int flags = (sys.neighbours_stale() ? 1 : 0) | (pending.empty() ? 0 : 2);
  // The ghosts' refresh travels while the flags are reduced (one message latency instead of two); on a
  // reneighbouring step, which migrate() rebuilds the ghosts in, it was sent for nothing. Particles changed
  // by hand since the lists were built make this rank's flag stale (a rebuild for every rank): it still
  // sends and receives the messages its neighbours expect, but blank (every rank's finish must find its
  // messages).
  const bool followed = sys.particles().layout_version() == lists_layout_;
  if (!followed) flags |= 1;
  post_refresh(sys, followed);
  MPI_Allreduce(MPI_IN_PLACE, &flags, 1, MPI_INT, MPI_BOR, comm_);
  finish_refresh();
  if ((flags & 2) != 0) agree(pending);
  if ((flags & 1) != 0) migrate(sys, true);
  stats_.seconds += MPI_Wtime() - started;
}

void ParticleExchange::rebuild(DemSystem& sys) {
  finish_refresh();
  const double started = MPI_Wtime();
  migrate(sys, false);
  stats_.seconds += MPI_Wtime() - started;
}

void ParticleExchange::migrate(DemSystem& sys, bool forces_valid) {
  ++stats_.reneighbours;
  const ParticleStore& p = sys.particles();
  // Owned particles whose centre left this box go to the rank that owns them now.
  std::unordered_map<std::int64_t, std::size_t> leaving;  // id -> neighbour slot
  std::string error;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.is_ghost(i)) continue;
    const int owner = grid_.owner(p.x[i], p.y[i]);
    if (owner == rank_) continue;
    const auto slot = std::lower_bound(neighbours_.begin(), neighbours_.end(), owner);
    if (slot == neighbours_.end() || *slot != owner) {
      if (error.empty())
        error = core::format(
            "DEM: particle %lld moved to (%.6g, %.6g) m, in the box of rank %d, which is beyond the ghost "
            "reach %.4g m of rank %d (a particle that fast is an instability: a smaller dem.dt)",
            static_cast<long long>(p.id[i]), p.x[i], p.y[i], owner, reach_, rank_);
      continue;
    }
    leaving.emplace(p.id[i], static_cast<std::size_t>(slot - neighbours_.begin()));
  }
  agree(error);

  std::vector<std::vector<Migrant>> out_migrants(neighbours_.size());
  std::unordered_map<std::int64_t, Migrant*> migrant_of;
  DemState next;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.is_ghost(i)) continue;
    const auto it = leaving.find(p.id[i]);
    if (it == leaving.end()) {
      append(next, record_of(p, i), p.flags[i]);
      continue;
    }
    out_migrants[it->second].push_back(Migrant{record_of(p, i), {}, {}, {}});
  }
  for (std::vector<Migrant>& list : out_migrants)
    for (Migrant& m : list) migrant_of.emplace(m.particle.id, &m);
  auto travelling = [&](std::int64_t id) {
    const auto it = migrant_of.find(id);
    return it == migrant_of.end() ? nullptr : it->second;
  };
  for (const Bond& b : sys.bonds()) {
    if (Migrant* m = travelling(b.id_a)) m->bonds.push_back(b);
    if (Migrant* m = travelling(b.id_b)) m->bonds.push_back(b);
  }
  for (const ContactPair& c : sys.contact_list().pairs()) {
    if (Migrant* m = travelling(c.id_a)) m->pairs.push_back(c);
    if (Migrant* m = travelling(c.id_b)) m->pairs.push_back(c);
  }
  std::vector<WallContact> walls;
  for (const WallContact& c : sys.contact_list().wall_contacts()) {
    if (p.is_ghost(static_cast<std::size_t>(c.index))) continue;
    if (Migrant* m = travelling(c.id)) {
      m->walls.push_back(c);
    } else {
      walls.push_back(c);
    }
  }
  for (std::size_t k = 0; k < neighbours_.size(); ++k) {
    send_buffers_[k].clear();
    put_migrants(send_buffers_[k], out_migrants[k]);
    stats_.migrated += static_cast<std::int64_t>(out_migrants[k].size());
  }
  const std::vector<std::vector<char>>& in = swap(send_buffers_, kTagMigrants);

  std::vector<Bond> bonds = sys.bonds();
  std::vector<ContactPair> pairs = sys.contact_list().pairs();
  for (const std::vector<char>& buf : in) {
    for (Migrant& m : get_migrants(buf)) {
      append(next, m.particle, m.particle.flags & ~std::uint32_t{kGhost});
      bonds.insert(bonds.end(), m.bonds.begin(), m.bonds.end());
      pairs.insert(pairs.end(), m.pairs.begin(), m.pairs.end());
      walls.insert(walls.end(), m.walls.begin(), m.walls.end());
    }
  }
  next.breaks = sys.bond_breaks();
  build_ghosts(sys, std::move(next), std::move(bonds), std::move(pairs), std::move(walls), forces_valid);
}

void ParticleExchange::build_ghosts(DemSystem& sys, DemState next, std::vector<Bond> bonds,
                                    std::vector<ContactPair> pairs, std::vector<WallContact> walls,
                                    bool forces_valid) {
  ++epoch_;
  // Copies of the owned particles to every neighbour within reach, in owned order.
  const std::size_t owned = next.id.size();
  for (std::size_t k = 0; k < neighbours_.size(); ++k) {
    ghosts_[k].send.clear();
    send_buffers_[k].clear();
    for (std::size_t i = 0; i < owned; ++i) {
      if (grid_.distance(neighbours_[k], next.x[i], next.y[i]) > reach_) continue;
      ghosts_[k].send.push_back(static_cast<std::int32_t>(i));
      put(send_buffers_[k], record_of(next, i));
    }
  }
  const std::vector<std::vector<char>>& in = swap(send_buffers_, kTagGhosts);
  for (std::size_t k = 0; k < neighbours_.size(); ++k) {
    ghosts_[k].recv_begin = static_cast<std::int32_t>(next.id.size());
    if (in[k].size() % sizeof(Record) != 0) throw std::logic_error("particle exchange: bad ghost message");
    Reader r(in[k]);
    while (!r.done()) {
      const Record g = r.get<Record>();
      append(next, g, g.flags | kGhost);
    }
    ghosts_[k].recv_end = static_cast<std::int32_t>(next.id.size());
  }

  // The interactions of owned particles, once each; every partner must be held.
  std::unordered_map<std::int64_t, bool> held;  // id -> owned
  held.reserve(next.id.size());
  for (std::size_t i = 0; i < next.id.size(); ++i) held.emplace(next.id[i], i < owned);
  auto owned_id = [&](std::int64_t id) {
    const auto it = held.find(id);
    return it != held.end() && it->second;
  };
  auto is_held = [&](std::int64_t id) { return held.count(id) != 0; };
  std::string error;
  std::erase_if(bonds, [&](const Bond& b) {
    if (!owned_id(b.id_a) && !owned_id(b.id_b)) return true;
    if ((!is_held(b.id_a) || !is_held(b.id_b)) && error.empty())
      error = core::format(
          "DEM: the partners of bond %lld-%lld are further apart than the ghost reach %.4g m (rank %d): an "
          "instability, or a bond longer than its breaking length",
          static_cast<long long>(b.id_a), static_cast<long long>(b.id_b), reach_, rank_);
    return false;
  });
  agree(error);
  sort_unique_by_ids(bonds);
  std::erase_if(pairs, [&](const ContactPair& c) {
    return !(owned_id(c.id_a) || owned_id(c.id_b)) || !is_held(c.id_a) || !is_held(c.id_b);
  });
  sort_unique_by_ids(pairs);
  next.bonds = std::move(bonds);
  next.pairs = std::move(pairs);
  next.wall_contacts = std::move(walls);
  next.step = sys.step_count();
  next.time = sys.time();
  std::string refused;
  try {
    sys.restore(next, forces_valid);
  } catch (const std::invalid_argument& e) {  // a bug, not an input: still every rank stops together
    refused =
        core::format("DEM: rank %d could not take its particles after the exchange: %s", rank_, e.what());
  }
  agree(refused);
  lists_layout_ = sys.particles().layout_version();
}

void ParticleExchange::start_refresh(DemSystem& sys) {
  if (grid_.size() > 1 && sys.particles().layout_version() != lists_layout_)
    throw std::logic_error("particle exchange: a ghost refresh of particles changed since the last rebuild");
  post_refresh(sys, true);
}

void ParticleExchange::post_refresh(DemSystem& sys, bool valid) {
  finish_refresh();
  if (grid_.size() == 1) return;
  const ParticleStore& p = sys.particles();
  for (std::size_t k = 0; k < neighbours_.size(); ++k) {
    std::vector<char>& buf = send_buffers_[k];
    buf.assign(ghosts_[k].send.size() * sizeof(Motion), 0);
    if (!valid) continue;  // the lists' indices may be out of date
    char* at = buf.data();
    for (const std::int32_t i : ghosts_[k].send) {
      const Motion m{p.x[i], p.y[i], p.vx[i], p.vy[i], p.theta[i], p.omega[i]};
      std::memcpy(at, &m, sizeof m);
      at += sizeof m;
    }
  }
  expect_.resize(neighbours_.size());
  for (std::size_t k = 0; k < neighbours_.size(); ++k)
    expect_[k] = static_cast<std::size_t>(ghosts_[k].recv_end - ghosts_[k].recv_begin) * sizeof(Motion);
  post_known(send_buffers_, expect_, kTagRefresh);
  refreshing_ = &sys.particles();
  refresh_valid_ = valid;
}

void ParticleExchange::finish_refresh() {
  if (refreshing_ == nullptr) return;
  ParticleStore& p = *refreshing_;
  refreshing_ = nullptr;
  const std::vector<std::vector<char>>& in = wait_known(expect_);
  if (!refresh_valid_) return;  // blank: this rank's particles do not follow the lists (update())
  // The lists change only in a rebuild, which finishes a pending refresh first.
  if (p.layout_version() != lists_layout_)
    throw std::logic_error("particle exchange: the particles changed while a ghost refresh travelled");
  for (std::size_t k = 0; k < neighbours_.size(); ++k) {
    const char* at = in[k].data();
    for (std::int32_t i = ghosts_[k].recv_begin; i < ghosts_[k].recv_end; ++i) {
      Motion m;
      std::memcpy(&m, at, sizeof m);
      at += sizeof m;
      p.x[i] = m.x;
      p.y[i] = m.y;
      p.vx[i] = m.vx;
      p.vy[i] = m.vy;
      p.theta[i] = m.theta;
      p.omega[i] = m.omega;
    }
  }
}

void ParticleExchange::forward(std::vector<double>& values, int width) {
  finish_refresh();
  if (grid_.size() == 1) return;
  const std::size_t w = static_cast<std::size_t>(width);
  for (std::size_t k = 0; k < neighbours_.size(); ++k) {
    std::vector<char>& buf = send_buffers_[k];
    buf.resize(ghosts_[k].send.size() * w * sizeof(double));
    char* at = buf.data();
    for (const std::int32_t i : ghosts_[k].send) {
      std::memcpy(at, values.data() + static_cast<std::size_t>(i) * w, w * sizeof(double));
      at += w * sizeof(double);
    }
  }
  const std::vector<std::vector<char>>& in = swap(send_buffers_, kTagForward);
  for (std::size_t k = 0; k < neighbours_.size(); ++k) {
    const std::size_t count = static_cast<std::size_t>(ghosts_[k].recv_end - ghosts_[k].recv_begin);
    if (in[k].size() != count * w * sizeof(double))
      throw std::logic_error("particle exchange: a forward message of the wrong length");
    if (count > 0)
      std::memcpy(values.data() + static_cast<std::size_t>(ghosts_[k].recv_begin) * w, in[k].data(),
                  in[k].size());
  }
}

void ParticleExchange::reverse_sum(std::vector<double>& values, int width,
                                   const std::function<void()>& meanwhile) {
  finish_refresh();
  if (grid_.size() == 1) {
    if (meanwhile) meanwhile();
    return;
  }
  const std::size_t w = static_cast<std::size_t>(width);
  for (std::size_t k = 0; k < neighbours_.size(); ++k) {
    const std::size_t begin = static_cast<std::size_t>(ghosts_[k].recv_begin) * w;
    const std::size_t end = static_cast<std::size_t>(ghosts_[k].recv_end) * w;
    std::vector<char>& buf = send_buffers_[k];
    buf.resize((end - begin) * sizeof(double));
    if (end > begin) std::memcpy(buf.data(), values.data() + begin, buf.size());
  }
  expect_.resize(neighbours_.size());
  for (std::size_t k = 0; k < neighbours_.size(); ++k)
    expect_[k] = ghosts_[k].send.size() * w * sizeof(double);
  const std::vector<std::vector<char>>& in = swap_known(send_buffers_, expect_, kTagReverse, meanwhile);
  for (std::size_t k = 0; k < neighbours_.size(); ++k) {
    const char* at = in[k].data();
    for (const std::int32_t i : ghosts_[k].send) {
      double* out = values.data() + static_cast<std::size_t>(i) * w;
      for (std::size_t c = 0; c < w; ++c) {
        double v;
        std::memcpy(&v, at, sizeof v);
        at += sizeof v;
        out[c] += v;
      }
    }
  }
}

// ----------------------------------------------------------------------------------------- gather_state

namespace {

/// Gathers every rank's bytes on root, in rank order (empty elsewhere).
std::vector<char> gather_bytes(const std::vector<char>& mine, MPI_Comm comm, int root) {
  int rank = 0, size = 0;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  int count = static_cast<int>(mine.size());
  std::vector<int> counts(rank == root ? static_cast<std::size_t>(size) : 0), offsets(counts.size(), 0);
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, root, comm);
  std::vector<char> all;
  if (rank == root) {
    for (std::size_t r = 1; r < counts.size(); ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
    all.resize(static_cast<std::size_t>(offsets.back() + counts.back()));
  }
  MPI_Gatherv(mine.data(), count, MPI_BYTE, all.data(), counts.data(), offsets.data(), MPI_BYTE, root, comm);
  return all;
}

}  // namespace

DemState gather_state(const DemSystem& sys, MPI_Comm comm, int root) {
  const ParticleStore& p = sys.particles();
  std::vector<char> mine;
  std::int64_t n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) n += p.is_ghost(i) ? 0 : 1;
  put(mine, n);
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.is_ghost(i)) put(mine, record_of(p, i));
  // Each interaction from the rank that owns its first particle, so that it comes once.
  auto first_owned = [&](std::int32_t a) { return !p.is_ghost(static_cast<std::size_t>(a)); };
  std::vector<Bond> bonds;
  for (const Bond& b : sys.bonds())
    if (first_owned(b.a)) bonds.push_back(b);
  std::vector<ContactPair> pairs;
  for (const ContactPair& c : sys.contact_list().pairs())
    if (first_owned(c.a)) pairs.push_back(c);
  auto put_all = [&](const auto& list) {
    put(mine, static_cast<std::int64_t>(list.size()));
    for (const auto& e : list) put(mine, e);
  };
  put_all(bonds);
  put_all(pairs);
  put_all(sys.contact_list().wall_contacts());
  put_all(sys.bond_breaks());
  const std::vector<char> all = gather_bytes(mine, comm, root);
  DemState s;
  s.step = sys.step_count();
  s.time = sys.time();
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  if (rank != root) return s;
  std::vector<Record> records;
  Reader r(all);
  while (!r.done()) {
    const auto count = r.get<std::int64_t>();
    for (std::int64_t k = 0; k < count; ++k) records.push_back(r.get<Record>());
    for (const Bond& b : get_list<Bond>(r)) s.bonds.push_back(b);
    for (const ContactPair& c : get_list<ContactPair>(r)) s.pairs.push_back(c);
    for (const WallContact& c : get_list<WallContact>(r)) s.wall_contacts.push_back(c);
    for (const BondBreak& b : get_list<BondBreak>(r)) s.breaks.push_back(b);
  }
  std::sort(records.begin(), records.end(), [](const Record& a, const Record& b) { return a.id < b.id; });
  for (const Record& rec : records) append(s, rec, rec.flags & ~std::uint32_t{kGhost});
  std::sort(s.bonds.begin(), s.bonds.end(), ByIds{});
  std::sort(s.pairs.begin(), s.pairs.end(), ByIds{});
  std::sort(s.wall_contacts.begin(), s.wall_contacts.end(), [](const WallContact& a, const WallContact& b) {
    return std::tie(a.id, a.wall) < std::tie(b.id, b.wall);
  });
  std::stable_sort(s.breaks.begin(), s.breaks.end(), [](const BondBreak& a, const BondBreak& b) {
    return std::tie(a.step, a.id_a, a.id_b) < std::tie(b.step, b.id_a, b.id_b);
  });
  return s;
}

void gather_owned_rows(const DemSystem& sys, const std::vector<double>& rows, int width, MPI_Comm comm,
                       std::vector<std::int64_t>& ids, std::vector<double>& values, int root) {
  const ParticleStore& p = sys.particles();
  const auto w = static_cast<std::size_t>(width);
  if (rows.size() != w * p.size())
    throw std::invalid_argument("gather_owned_rows: one row per particle held");
  std::vector<char> mine;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.is_ghost(i)) continue;
    put(mine, p.id[i]);
    for (std::size_t c = 0; c < w; ++c) put(mine, rows[w * i + c]);
  }
  const std::vector<char> all = gather_bytes(mine, comm, root);
  std::vector<std::pair<std::int64_t, std::size_t>> order;  // (id, first value in `read`)
  std::vector<double> read;
  Reader r(all);
  while (!r.done()) {
    order.emplace_back(r.get<std::int64_t>(), read.size());
    for (std::size_t c = 0; c < w; ++c) read.push_back(r.get<double>());
  }
  std::sort(order.begin(), order.end());
  ids.clear();
  values.clear();
  for (const auto& [id, at] : order) {
    ids.push_back(id);
    values.insert(values.end(), read.begin() + static_cast<std::ptrdiff_t>(at),
                  read.begin() + static_cast<std::ptrdiff_t>(at + w));
  }
}

std::unique_ptr<DemSystem> gather_system(const DemSystem& sys, MPI_Comm comm, int root) {
  DemState all = gather_state(sys, comm, root);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  if (rank != root) return nullptr;
  auto view = std::make_unique<DemSystem>(sys.params());
  for (const Wall& w : sys.walls()) view->add_wall(w);
  view->restore(all, true);
  return view;
}

double interaction_reach(const DemSystem& sys) {
  double bond_reach = 0.0;
  if (sys.params().bond) {
    const double delta_2 = std::abs(BondModel(*sys.params().bond).delta_2());
    for (const Bond& b : sys.bonds()) bond_reach = std::max(bond_reach, delta_2 - b.rest_overlap);
  }
  return 2.0 * sys.particles().max_radius() + sys.params().skin + bond_reach;
}

}  // namespace bplbm::dem

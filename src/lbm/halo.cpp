#include "bplbm/lbm/halo.hpp"

#include <stdexcept>
#include <type_traits>

#include "bplbm/lbm/d2q9.hpp"

namespace bplbm::lbm {
namespace {

// Cells of a strip: the owned edge facing (dx, dy) (ghost = false) or the ghost strip beyond it
// (ghost = true).
std::vector<std::ptrdiff_t> strip(const LocalGrid& g, int dx, int dy, bool ghost) {
  const std::int64_t out = ghost ? 1 : 0;
  const std::int64_t ix = dx > 0 ? g.xm - 1 + out : -out;  // column when dx != 0
  const std::int64_t jy = dy > 0 ? g.ym - 1 + out : -out;  // row when dy != 0
  std::vector<std::ptrdiff_t> cells;
  if (dx != 0 && dy != 0) {
    cells.push_back(g.index(ix, jy));
  } else if (dx != 0) {
    for (std::int64_t j = 0; j < g.ym; ++j) cells.push_back(g.index(ix, j));
  } else {
    for (std::int64_t i = 0; i < g.xm; ++i) cells.push_back(g.index(i, jy));
  }
  return cells;
}

// Directions whose velocity points along (dx, dy): 3 for an edge, 1 for a corner.
std::vector<int> pops_towards(int dx, int dy) {
  std::vector<int> pops;
  for (int k = 1; k < d2q9::kQ; ++k) {
    const bool along_x = dx == 0 || d2q9::kEx[k] == dx;
    const bool along_y = dy == 0 || d2q9::kEy[k] == dy;
    if (along_x && along_y) pops.push_back(k);
  }
  return pops;
}

// A column strip touches one cache line per cell, a plane's row apart: the lines are hinted this many
// cells ahead, which hardware prefetching does not do across such strides (docs/kernel-notes.md).
constexpr std::size_t kStripPrefetch = 16;

/// out[n] = plane[cells[n]], advancing out.
template <class T>
void gather(const T* plane, const std::vector<std::ptrdiff_t>& cells, T*& out) {
  const std::size_t n = cells.size();
  for (std::size_t m = 0; m < n; ++m) {
    if (m + kStripPrefetch < n) __builtin_prefetch(plane + cells[m + kStripPrefetch], 0, 0);
    *out++ = plane[cells[m]];
  }
}

/// plane[cells[n]] = in[n], advancing in.
template <class T>
void scatter(const T*& in, const std::vector<std::ptrdiff_t>& cells, T* plane) {
  const std::size_t n = cells.size();
  for (std::size_t m = 0; m < n; ++m) {
    if (m + kStripPrefetch < n) __builtin_prefetch(plane + cells[m + kStripPrefetch], 1, 0);
    plane[cells[m]] = *in++;
  }
}

}  // namespace

PopulationHalo::PopulationHalo(const parallel::Decomposition& dec, const LocalGrid& g, Precision precision)
    : precision_(precision) {
  const MPI_Datatype type = precision == Precision::kSingle ? MPI_FLOAT : MPI_DOUBLE;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      if (dx == 0 && dy == 0) continue;
      const int rank = dec.neighbour(dx, dy);
      if (rank == MPI_PROC_NULL) continue;
      Link link;
      link.direction = parallel::neighbour_index(dx, dy);
      link.rank = rank;
      link.send_pops = pops_towards(dx, dy);    // what leaves through my edge towards the neighbour
      link.recv_pops = pops_towards(-dx, -dy);  // what the neighbour's edge sends into my ghost strip
      link.send_cells = strip(g, dx, dy, false);
      link.recv_cells = strip(g, dx, dy, true);
      link.send_buffer.resize(link.send_pops.size() * link.send_cells.size() * value_bytes());
      link.recv_buffer.resize(link.recv_pops.size() * link.recv_cells.size() * value_bytes());
      links_.push_back(std::move(link));
    }
  }
  // Tags name the direction of travel, so that two links to the same rank (small periodic grids) stay apart.
  for (Link& link : links_) {
    const int send_tag = link.direction;
    const int recv_tag = 8 - link.direction;  // the neighbour sends towards (-dx, -dy)
    MPI_Recv_init(link.recv_buffer.data(), static_cast<int>(link.recv_buffer.size() / value_bytes()), type,
                  link.rank, recv_tag, dec.comm(), &link.recv_request);
    MPI_Send_init(link.send_buffer.data(), static_cast<int>(link.send_buffer.size() / value_bytes()), type,
                  link.rank, send_tag, dec.comm(), &link.send_request);
  }
  for (Link& link : links_) requests_.push_back(link.recv_request);
  for (Link& link : links_) requests_.push_back(link.send_request);
}

PopulationHalo::~PopulationHalo() {
  for (MPI_Request& r : requests_) {
    if (r != MPI_REQUEST_NULL) MPI_Request_free(&r);
  }
}

template <class T>
void PopulationHalo::exchange(const PlanesOf<T>& planes) {
  if ((precision_ == Precision::kSingle) != std::is_same_v<T, float>)
    throw std::logic_error("PopulationHalo: populations of another precision than the halo's");
  if (links_.empty()) return;
  const std::size_t n = links_.size();
  MPI_Startall(static_cast<int>(n), requests_.data());  // receives first
  for (Link& link : links_) {
    T* out = reinterpret_cast<T*>(link.send_buffer.data());
    for (int k : link.send_pops) gather(planes[k], link.send_cells, out);
  }
  MPI_Startall(static_cast<int>(n), requests_.data() + n);
  MPI_Waitall(static_cast<int>(n), requests_.data(), MPI_STATUSES_IGNORE);
  for (Link& link : links_) {
    const T* in = reinterpret_cast<const T*>(link.recv_buffer.data());
    for (int k : link.recv_pops) scatter(in, link.recv_cells, planes[k]);
  }
  MPI_Waitall(static_cast<int>(n), requests_.data() + n, MPI_STATUSES_IGNORE);
}

std::size_t PopulationHalo::bytes_per_exchange() const {
  std::size_t bytes = 0;
  for (const Link& link : links_) bytes += link.send_buffer.size();
  return bytes;
}

template void PopulationHalo::exchange(const PlanesOf<double>&);
template void PopulationHalo::exchange(const PlanesOf<float>&);

}  // namespace bplbm::lbm

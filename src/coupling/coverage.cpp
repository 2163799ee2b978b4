#include "bplbm/coupling/coverage.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>

#include "bplbm/lbm/momentum_rounding.hpp"

namespace bplbm::coupling {

Weighting weighting_from_name(const std::string& name) {
  return core::value_of(kWeightings, name, "coupling weighting");
}

const char* weighting_name(Weighting w) { return core::name_of(kWeightings, w); }

InteriorRule interior_rule_from_name(const std::string& name) {
  return core::value_of(kInteriorRules, name, "interior rule");
}

const char* interior_rule_name(InteriorRule rule) { return core::name_of(kInteriorRules, rule); }

double weight(Weighting w, double epsilon, double tau) {
  if (w == Weighting::kLinear) return epsilon;
  const double t = tau - 0.5;  // Noble & Torczynski (1998); Wang et al. (2019), with eq. 12
  return epsilon * t / ((1.0 - epsilon) + t);
}

Coverage::Coverage(const std::vector<SolidDisc>& discs, std::vector<bool> moving, const parallel::Box& box,
                   const lbm::LocalGrid& grid, Weighting weighting, double tau, double tolerance,
                   bool interior)
    : moving_(std::move(moving)),
      box_(box),
      grid_(grid),
      weighting_(weighting),
      tau_(tau),
      tolerance_(tolerance),
      interior_(interior),
      cache_(discs.size()) {
  if (moving_.size() != discs.size()) throw std::invalid_argument("Coverage: one moving flag per disc");
  if (!(tolerance >= 0.0)) throw std::invalid_argument("Coverage: the tolerance must be >= 0");
  Shares fixed;  // ordered by cell
  for (std::size_t d = 0; d < discs.size(); ++d) {
    if (!moving_[d]) add_shares(discs[d], static_cast<std::int32_t>(d), fixed);
  }
  // The fixed discs' cells, ready to use wherever no moving disc shares them.
  fixed_cells_.reserve(fixed.size());
  fixed_index_.assign(static_cast<std::size_t>(grid_.plane), -1);
  for (auto& [offset, list] : fixed) {
    std::int64_t lost = 0;
    fixed_index_[static_cast<std::size_t>(offset)] = static_cast<std::int32_t>(fixed_cells_.size());
    fixed_cells_.push_back(make_cell(offset, list.data(), static_cast<int>(list.size()), discs, lost));
    fixed_lost_.push_back(lost);
    fixed_shares_.push_back(std::move(list));
  }
  head_.assign(static_cast<std::size_t>(grid_.plane), -1);
  fixed_merged_.assign(fixed_cells_.size(), 0);
  if (interior_) claims_.assign(static_cast<std::size_t>(grid_.plane), 0);
  interior_owner_.assign(static_cast<std::size_t>(grid_.plane), -1);
}

void Coverage::add_shares(const SolidDisc& disc, std::int32_t id, Shares& shares) const {
  for_each_covered_cell(disc.disc, [&](std::int64_t gi, std::int64_t gj, double eps) {
    const std::int64_t i = gi - box_.xs, j = gj - box_.ys;
    if (i < 0 || j < 0 || i >= box_.xm || j >= box_.ym) return;
    shares[grid_.index(i, j)].push_back({eps, id});
  });
}

CellRange covered_cells_in(const Disc& disc, const parallel::Box& box) {
  const CellRange r = covered_cells(disc);
  return {std::max(r.i0, box.xs), std::min(r.i1, box.xs + box.xm), std::max(r.j0, box.ys),
          std::min(r.j1, box.ys + box.ym)};
}

lbm::SolidCell make_solid_cell(std::ptrdiff_t offset, Share* list, int n, const std::vector<SolidDisc>& discs,
                               const parallel::Box& box, const lbm::LocalGrid& grid, Weighting weighting,
                               double tau, std::int64_t& lost) {
  // Largest share first, ties by key, then by place in the list: the result does not depend on the order
  // shares were added, nor (for distinct keys) on where the discs sit in the list.
  std::sort(list, list + n, [&discs](const Share& a, const Share& b) {
    if (a.epsilon != b.epsilon) return a.epsilon > b.epsilon;
    const std::int64_t ka = discs[static_cast<std::size_t>(a.solid)].key,
                       kb = discs[static_cast<std::size_t>(b.solid)].key;
    return ka != kb ? ka < kb : a.solid < b.solid;
  });
  if (n > lbm::SolidCell::kSlots) {
    lost += n - lbm::SolidCell::kSlots;
    n = lbm::SolidCell::kSlots;
  }
  double sum = 0.0;
  for (int k = 0; k < n; ++k) sum += list[k].epsilon;
  const double scale = sum > 1.0 ? 1.0 / sum : 1.0;
  lbm::SolidCell cell;
  cell.cell = offset;
  const std::int64_t j = grid.row(offset), i = grid.column(offset);
  const double x = static_cast<double>(box.xs + i) + 0.5, y = static_cast<double>(box.ys + j) + 0.5;
  for (int k = 0; k < n; ++k) {
    const Share& s = list[k];
    const SolidDisc& d = discs[static_cast<std::size_t>(s.solid)];
    lbm::SolidSlot& slot = cell.slot[cell.slots++];
    slot.weight = weight(weighting, s.epsilon * scale, tau);
    slot.solid = s.solid;
    // Rigid-body velocity at the cell centre: U + omega x (x - x_c).
    slot.ux = d.ux - d.omega * (y - d.disc.y);
    slot.uy = d.uy + d.omega * (x - d.disc.x);
  }
  return cell;
}

lbm::SolidCell Coverage::make_cell(std::ptrdiff_t offset, Share* list, int n,
                                   const std::vector<SolidDisc>& discs, std::int64_t& lost) const {
  return make_solid_cell(offset, list, n, discs, box_, grid_, weighting_, tau_, lost);
}

std::vector<lbm::SolidCell> Coverage::cells(const std::vector<SolidDisc>& discs,
                                            std::int64_t* dropped) const {
  std::vector<lbm::SolidCell> out;
  cells_into(discs, out, dropped);
  return out;
}

void Coverage::cells_into(const std::vector<SolidDisc>& discs, std::vector<lbm::SolidCell>& cells,
                          std::int64_t* dropped) const {
  if (discs.size() != moving_.size()) throw std::invalid_argument("Coverage::cells: disc count changed");
  // The moving discs' shares, linked per cell (cells in the order first touched: disc order, then rows).
  links_.clear();
  touched_.clear();
  for (std::size_t d = 0; d < discs.size(); ++d) {
    if (!moving_[d]) continue;
    const std::int32_t id = static_cast<std::int32_t>(d);
    const Disc& disc = discs[d].disc;
    Cached& c = cache_[d];
    if (!(c.r == disc.r && std::abs(disc.x - c.x) <= tolerance_ && std::abs(disc.y - c.y) <= tolerance_)) {
      // Anew, over the part of the disc's bounding box in this rank's box only.
      ++recomputed_;
      c.x = disc.x;
      c.y = disc.y;
      c.r = disc.r;
      c.cells.clear();
      c.interior.clear();
      const CellRange range = covered_cells_in(disc, box_);
      for (std::int64_t gj = range.j0; gj < range.j1; ++gj) {
        for (std::int64_t gi = range.i0; gi < range.i1; ++gi) {
          const std::ptrdiff_t offset = grid_.index(gi - box_.xs, gj - box_.ys);
          if (interior_ && cell_deep_inside(gi, gj, disc)) {
            c.interior.push_back(offset);
            continue;
          }
          const double eps = cell_solid_fraction(gi, gj, disc);
          if (eps > 0.0) c.cells.emplace_back(offset, eps);
        }
      }
    } else {
      ++reused_;
    }
    for (const auto& [offset, eps] : c.cells) {
      std::int32_t& head = head_[static_cast<std::size_t>(offset)];
      if (head < 0) touched_.push_back(offset);
      links_.push_back({{eps, id}, head});
      head = static_cast<std::int32_t>(links_.size() - 1);
    }
  }
  // Deep interior cells: an interior cell of one disc only, where no other share lies, is emitted as it is;
  // where discs overlap that deep (or a fixed disc is there) it becomes an ordinary share of weight 1.
  interior_emit_.clear();
  if (interior_) {
    for (std::size_t d = 0; d < discs.size(); ++d)
      if (moving_[d])
        for (std::ptrdiff_t offset : cache_[d].interior) ++claims_[static_cast<std::size_t>(offset)];
    for (std::size_t d = 0; d < discs.size(); ++d) {
      if (!moving_[d]) continue;
      const std::int32_t id = static_cast<std::int32_t>(d);
      for (std::ptrdiff_t offset : cache_[d].interior) {
        const std::size_t o = static_cast<std::size_t>(offset);
        if (claims_[o] == 1 && head_[o] < 0 && fixed_index_[o] < 0) {
          interior_emit_.emplace_back(offset, id);
          continue;
        }
        std::int32_t& head = head_[o];
        if (head < 0) touched_.push_back(offset);
        links_.push_back({{1.0, id}, head});
        head = static_cast<std::int32_t>(links_.size() - 1);
      }
    }
    for (std::size_t d = 0; d < discs.size(); ++d)
      if (moving_[d])
        for (std::ptrdiff_t offset : cache_[d].interior) claims_[static_cast<std::size_t>(offset)] = 0;
  }
  for (std::ptrdiff_t offset : touched_) {
    const std::int32_t k = fixed_index_[static_cast<std::size_t>(offset)];
    if (k >= 0) fixed_merged_[static_cast<std::size_t>(k)] = 1;
  }
  // Fixed-only cells as they are (in cell order), then the cells with a moving share, built anew from all
  // their shares.
  std::int64_t lost = 0;
  cells.clear();
  cells.reserve(fixed_cells_.size() + touched_.size() + interior_emit_.size());
  for (std::size_t k = 0; k < fixed_cells_.size(); ++k) {
    if (fixed_merged_[k]) continue;
    cells.push_back(fixed_cells_[k]);
    lost += fixed_lost_[k];
  }
  Share buffer[kMaxShares];
  auto shared_cell = [&](std::ptrdiff_t offset) {
    int n = 0;
    std::int32_t& head = head_[static_cast<std::size_t>(offset)];
    for (std::int32_t l = head; l >= 0; l = links_[static_cast<std::size_t>(l)].next) {
      if (n < kMaxShares) {
        buffer[n++] = links_[static_cast<std::size_t>(l)].share;
      } else {
        ++lost;
      }
    }
    head = -1;  // ready for the next call
    const std::int32_t k = fixed_index_[static_cast<std::size_t>(offset)];
    if (k >= 0) {
      fixed_merged_[static_cast<std::size_t>(k)] = 0;
      for (const Share& share : fixed_shares_[static_cast<std::size_t>(k)]) {
        if (n < kMaxShares) {
          buffer[n++] = share;
        } else {
          ++lost;
        }
      }
    }
    cells.push_back(make_cell(offset, buffer, n, discs, lost));
  };
  auto interior_cell = [&](std::ptrdiff_t offset, std::int32_t id) {
    Share share{1.0, id};
    lbm::SolidCell cell = make_cell(offset, &share, 1, discs, lost);
    cell.interior = true;
    cells.push_back(cell);
  };
  const std::size_t moving_cells = touched_.size() + interior_emit_.size();
  if (moving_cells * 8 < static_cast<std::size_t>(box_.xm * box_.ym)) {
    // Few covered cells: in the order first touched.
    for (std::ptrdiff_t offset : touched_) shared_cell(offset);
    for (const auto& [offset, id] : interior_emit_) interior_cell(offset, id);
  } else {
    // Many (a packing): in memory order, found by a scan of the box, so that the lattice's pass over the
    // covered cells streams through the populations instead of jumping disc by disc.
    for (const auto& [offset, id] : interior_emit_) interior_owner_[static_cast<std::size_t>(offset)] = id;
    for (std::int64_t j = 0; j < box_.ym; ++j) {
      const std::ptrdiff_t row = grid_.index(0, j);
      for (std::int64_t i = 0; i < box_.xm; ++i) {
        const std::ptrdiff_t offset = row + static_cast<std::ptrdiff_t>(i);
        const std::size_t o = static_cast<std::size_t>(offset);
        if (head_[o] >= 0) {
          shared_cell(offset);
        } else if (interior_owner_[o] >= 0) {
          interior_cell(offset, interior_owner_[o]);
          interior_owner_[o] = -1;
        }
      }
    }
  }
  if (dropped != nullptr) *dropped = lost;
}

std::vector<lbm::SolidCell> cover(const std::vector<SolidDisc>& discs, const parallel::Box& box,
                                  const lbm::LocalGrid& grid, Weighting weighting, double tau,
                                  std::int64_t* dropped) {
  return Coverage(discs, std::vector<bool>(discs.size(), false), box, grid, weighting, tau)
      .cells(discs, dropped);
}

namespace {

// Each slot's momentum, and its torque about the disc centre, added into `local` (3 per disc).
void add_solid_forces(const std::vector<lbm::SolidCell>& cells, const std::vector<SolidDisc>& discs,
                      const parallel::Box& box, const lbm::LocalGrid& grid, std::vector<double>& local) {
  for (const lbm::SolidCell& cell : cells) {
    const std::int64_t j = grid.row(cell.cell), i = grid.column(cell.cell);
    const double x = static_cast<double>(box.xs + i) + 0.5, y = static_cast<double>(box.ys + j) + 0.5;
    for (int s = 0; s < cell.slots; ++s) {
      const lbm::SolidSlot& slot = cell.slot[s];
      const Disc& d = discs[static_cast<std::size_t>(slot.solid)].disc;
      double* out = &local[3 * static_cast<std::size_t>(slot.solid)];
      // Rounded as the lattice kernel rounds the field path's cells, so that the sums are exact.
      out[0] += lbm::rounded_momentum(slot.fx);
      out[1] += lbm::rounded_momentum(slot.fy);
      out[2] += lbm::rounded_momentum((x - d.x) * slot.fy - (y - d.y) * slot.fx);
    }
  }
}

std::vector<SolidForce> reduced(std::vector<double>& local, MPI_Comm comm) {
  MPI_Allreduce(MPI_IN_PLACE, local.data(), static_cast<int>(local.size()), MPI_DOUBLE, MPI_SUM, comm);
  std::vector<SolidForce> forces(local.size() / 3);
  for (std::size_t d = 0; d < forces.size(); ++d)
    forces[d] = {local[3 * d], local[3 * d + 1], local[3 * d + 2]};
  return forces;
}

}  // namespace

std::vector<SolidForce> solid_forces(const std::vector<lbm::SolidCell>& cells,
                                     const std::vector<SolidDisc>& discs, const parallel::Box& box,
                                     const lbm::LocalGrid& grid, MPI_Comm comm) {
  std::vector<double> local(3 * discs.size(), 0.0);
  add_solid_forces(cells, discs, box, grid, local);
  return reduced(local, comm);
}

void local_solid_forces(const lbm::SolidField& field, const std::vector<lbm::SolidCell>& cells,
                        const std::vector<SolidDisc>& discs, const parallel::Box& box,
                        const lbm::LocalGrid& grid, std::vector<double>& local) {
  if (field.momentum.size() != 3 * discs.size())
    throw std::invalid_argument("solid_forces: the solid field has another number of solids");
  local.assign(field.momentum.begin(), field.momentum.end());
  add_solid_forces(cells, discs, box, grid, local);
}

std::vector<SolidForce> solid_forces(const lbm::SolidField& field, const std::vector<lbm::SolidCell>& cells,
                                     const std::vector<SolidDisc>& discs, const parallel::Box& box,
                                     const lbm::LocalGrid& grid, MPI_Comm comm) {
  std::vector<double> local;
  local_solid_forces(field, cells, discs, box, grid, local);
  return reduced(local, comm);
}

}  // namespace bplbm::coupling

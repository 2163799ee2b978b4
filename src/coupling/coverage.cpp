#include "bplbm/coupling/coverage.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>

namespace bplbm::coupling {

Weighting weighting_from_name(const std::string& name) {
  if (name == "noble-torczynski") return Weighting::kNobleTorczynski;
  if (name == "linear") return Weighting::kLinear;
  throw std::invalid_argument("unknown coupling weighting '" + name + "'");
}

double weight(Weighting w, double epsilon, double tau) {
  if (w == Weighting::kLinear) return epsilon;
  const double t = tau - 0.5;  // Noble & Torczynski (1998), seed eq. 13
  return epsilon * t / ((1.0 - epsilon) + t);
}

std::vector<lbm::SolidCell> cover(const std::vector<SolidDisc>& discs, const parallel::Box& box,
                                  const lbm::LocalGrid& grid, Weighting weighting, double tau,
                                  std::int64_t* dropped) {
  struct Share {
    double epsilon;
    std::int32_t solid;
  };
  // Ordered by cell so that the result does not depend on the order of the discs.
  std::map<std::ptrdiff_t, std::vector<Share>> shares;
  for (std::size_t d = 0; d < discs.size(); ++d) {
    for_each_covered_cell(discs[d].disc, [&](std::int64_t gi, std::int64_t gj, double eps) {
      const std::int64_t i = gi - box.xs, j = gj - box.ys;
      if (i < 0 || j < 0 || i >= box.xm || j >= box.ym) return;
      shares[grid.index(i, j)].push_back({eps, static_cast<std::int32_t>(d)});
    });
  }
  std::int64_t lost = 0;
  std::vector<lbm::SolidCell> cells;
  cells.reserve(shares.size());
  for (auto& [offset, list] : shares) {
    std::stable_sort(list.begin(), list.end(), [](const Share& a, const Share& b) { return a.epsilon > b.epsilon; });
    if (static_cast<int>(list.size()) > lbm::SolidCell::kSlots) {
      lost += static_cast<std::int64_t>(list.size()) - lbm::SolidCell::kSlots;
      list.resize(lbm::SolidCell::kSlots);
    }
    double sum = 0.0;
    for (const Share& s : list) sum += s.epsilon;
    const double scale = sum > 1.0 ? 1.0 / sum : 1.0;
    lbm::SolidCell cell;
    cell.cell = offset;
    const std::int64_t j = offset / grid.stride - 1, i = offset % grid.stride - lbm::LocalGrid::kPad;
    const double x = static_cast<double>(box.xs + i) + 0.5, y = static_cast<double>(box.ys + j) + 0.5;
    for (const Share& s : list) {
      const SolidDisc& d = discs[static_cast<std::size_t>(s.solid)];
      lbm::SolidSlot& slot = cell.slot[cell.slots++];
      slot.weight = weight(weighting, s.epsilon * scale, tau);
      slot.solid = s.solid;
      // Rigid-body velocity at the cell centre: U + omega x (x - x_c).
      slot.ux = d.ux - d.omega * (y - d.disc.y);
      slot.uy = d.uy + d.omega * (x - d.disc.x);
    }
    cells.push_back(cell);
  }
  if (dropped != nullptr) *dropped = lost;
  return cells;
}

std::vector<SolidForce> solid_forces(const std::vector<lbm::SolidCell>& cells, const std::vector<SolidDisc>& discs,
                                     const parallel::Box& box, const lbm::LocalGrid& grid, MPI_Comm comm) {
  std::vector<double> local(3 * discs.size(), 0.0);
  for (const lbm::SolidCell& cell : cells) {
    const std::int64_t j = cell.cell / grid.stride - 1, i = cell.cell % grid.stride - lbm::LocalGrid::kPad;
    const double x = static_cast<double>(box.xs + i) + 0.5, y = static_cast<double>(box.ys + j) + 0.5;
    for (int s = 0; s < cell.slots; ++s) {
      const lbm::SolidSlot& slot = cell.slot[s];
      const Disc& d = discs[static_cast<std::size_t>(slot.solid)].disc;
      double* out = &local[3 * static_cast<std::size_t>(slot.solid)];
      out[0] += slot.fx;
      out[1] += slot.fy;
      out[2] += (x - d.x) * slot.fy - (y - d.y) * slot.fx;
    }
  }
  std::vector<double> global(local.size(), 0.0);
  MPI_Allreduce(local.data(), global.data(), static_cast<int>(local.size()), MPI_DOUBLE, MPI_SUM, comm);
  std::vector<SolidForce> forces(discs.size());
  for (std::size_t d = 0; d < discs.size(); ++d) forces[d] = {global[3 * d], global[3 * d + 1], global[3 * d + 2]};
  return forces;
}

}  // namespace bplbm::coupling

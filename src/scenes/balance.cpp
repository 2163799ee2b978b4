#include "bplbm/scenes/balance.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace bplbm::scenes {
namespace {

enum : std::uint8_t { kFluid = 0, kInterior = 1, kEdge = 2 };

}  // namespace

CostMap::CostMap(std::int64_t nx, std::int64_t ny, double h, const dem::ParticleStore& particles,
                 double ratio, CellCosts costs)
    : nx_(nx), ny_(ny), runs_x_((nx + 7) / 8) {
  // Each cell's class: partly covered by some disc (edge), wholly covered by one (interior), or fluid.
  std::vector<std::uint8_t> cls(static_cast<std::size_t>(nx * ny), kFluid);
  for (std::size_t p = 0; p < particles.size(); ++p) {
    const double cx = particles.x[p] / h, cy = particles.y[p] / h, r = ratio * particles.radius[p] / h;
    const auto i0 = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(cx - r - 1.0)));
    const auto i1 = std::min<std::int64_t>(nx - 1, static_cast<std::int64_t>(std::ceil(cx + r + 1.0)));
    const auto j0 = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(cy - r - 1.0)));
    const auto j1 = std::min<std::int64_t>(ny - 1, static_cast<std::int64_t>(std::ceil(cy + r + 1.0)));
    for (std::int64_t j = j0; j <= j1; ++j) {
      const double dy = std::abs(static_cast<double>(j) + 0.5 - cy);
      for (std::int64_t i = i0; i <= i1; ++i) {
        const double dx = std::abs(static_cast<double>(i) + 0.5 - cx);
        const double near = std::hypot(std::max(dx - 0.5, 0.0), std::max(dy - 0.5, 0.0));
        const double far = std::hypot(dx + 0.5, dy + 0.5);
        std::uint8_t& c = cls[static_cast<std::size_t>(j * nx + i)];
        if (far <= r) {
          c = std::max<std::uint8_t>(c, kInterior);
        } else if (near < r) {
          c = kEdge;
        }
      }
    }
  }
  run_cost_.assign(static_cast<std::size_t>(runs_x_ * ny), 1.0F);
  std::int64_t edges = 0, interiors = 0;
  for (std::int64_t j = 0; j < ny; ++j) {
    for (std::int64_t k = 0; k < runs_x_; ++k) {
      std::uint8_t lo = kEdge, hi = kFluid;
      for (std::int64_t i = 8 * k; i < std::min(nx, 8 * k + 8); ++i) {
        lo = std::min(lo, cls[static_cast<std::size_t>(j * nx + i)]);
        hi = std::max(hi, cls[static_cast<std::size_t>(j * nx + i)]);
      }
      float& cost = run_cost_[static_cast<std::size_t>(j * runs_x_ + k)];
      if (hi == kEdge || (hi == kInterior && lo == kFluid)) {
        cost = static_cast<float>(costs.edge);
        ++edges;
      } else if (lo == kInterior) {
        cost = static_cast<float>(costs.interior);
        ++interiors;
      }
    }
  }
  const double runs = static_cast<double>(runs_x_ * ny);
  edge_runs_ = static_cast<double>(edges) / runs;
  interior_runs_ = static_cast<double>(interiors) / runs;
}

parallel::Costs CostMap::marginals() const {
  parallel::Costs c;
  c.columns.assign(static_cast<std::size_t>(nx_), 0.0);
  c.rows.assign(static_cast<std::size_t>(ny_), 0.0);
  for (std::int64_t j = 0; j < ny_; ++j) {
    for (std::int64_t i = 0; i < nx_; ++i) {
      c.columns[static_cast<std::size_t>(i)] += cell(i, j);
      c.rows[static_cast<std::size_t>(j)] += cell(i, j);
    }
  }
  return c;
}

parallel::Costs CostMap::costs() const {
  parallel::Costs c = marginals();
  c.run = 8;
  c.runs.resize(run_cost_.size());
  for (std::int64_t j = 0; j < ny_; ++j) {
    for (std::int64_t k = 0; k < runs_x_; ++k) {
      const auto cells = static_cast<double>(std::min<std::int64_t>(8, nx_ - 8 * k));
      const auto at = static_cast<std::size_t>(j * runs_x_ + k);
      c.runs[at] = cells * run_cost_[at];
    }
  }
  return c;
}

double CostMap::imbalance(const std::vector<parallel::Box>& boxes) const {
  double largest = 0.0, total = 0.0;
  for (const parallel::Box& b : boxes) {
    double work = 0.0;
    for (std::int64_t j = b.ys; j < b.ys + b.ym; ++j)
      for (std::int64_t i = b.xs; i < b.xs + b.xm; ++i) work += cell(i, j);
    largest = std::max(largest, work);
    total += work;
  }
  return boxes.empty() || total <= 0.0 ? 1.0 : largest * static_cast<double>(boxes.size()) / total;
}

}  // namespace bplbm::scenes

// Solid fraction of lattice cells covered by a disc (docs/model.md §5.5): the exact area of cell ∩ disc, from
// the closed-form integral of the disc's chord length over x. Used by the partially saturated cells coupling
// (Noble & Torczynski 1998). Kernel header: no MPI, no allocation.
#pragma once

#include <cstdint>

namespace bplbm::coupling {

/// A disc in lattice units (cell (i, j) spans [i, i + 1] x [j, j + 1]).
struct Disc {
  double x, y;  // centre
  double r;     // radius (for the fluid: the hydraulic radius)
};

/// Exact area of the rectangle [x0, x1] x [y0, y1] inside the disc (0 for an empty rectangle).
double rectangle_disc_area(double x0, double x1, double y0, double y1, const Disc& disc);

/// Solid fraction of cell (i, j): area of the unit cell inside the disc, in [0, 1]. Cells wholly inside
/// (farthest corner within r) are 1 and cells wholly outside (nearest point at r or more) 0 without the
/// integral.
inline double cell_solid_fraction(std::int64_t i, std::int64_t j, const Disc& disc) {
  const double x = static_cast<double>(i), y = static_cast<double>(j);
  const double dx0 = x - disc.x, dx1 = x + 1.0 - disc.x, dy0 = y - disc.y, dy1 = y + 1.0 - disc.y;
  const double r2 = disc.r * disc.r;
  const double fx = dx0 * dx0 > dx1 * dx1 ? dx0 : dx1, fy = dy0 * dy0 > dy1 * dy1 ? dy0 : dy1;
  if (fx * fx + fy * fy <= r2) return 1.0;
  const double nx = dx0 > 0.0 ? dx0 : (dx1 < 0.0 ? dx1 : 0.0), ny = dy0 > 0.0 ? dy0 : (dy1 < 0.0 ? dy1 : 0.0);
  if (nx * nx + ny * ny >= r2) return 0.0;
  return rectangle_disc_area(x, x + 1.0, y, y + 1.0, disc);
}

/// Whether cell (i, j) and its 8 neighbours lie wholly inside the disc: centre distance + 1.5 sqrt 2 <= r
/// (the "deep interior" of coupling.interior).
inline bool cell_deep_inside(std::int64_t i, std::int64_t j, const Disc& disc) {
  const double deep = disc.r - 1.5 * 1.4142135623730951;
  const double dx = static_cast<double>(i) + 0.5 - disc.x, dy = static_cast<double>(j) + 0.5 - disc.y;
  return deep > 0.0 && dx * dx + dy * dy <= deep * deep;
}

/// Cells whose solid fraction can be non-zero: [i0, i1) x [j0, j1), the disc's bounding box in cells.
struct CellRange {
  std::int64_t i0, i1, j0, j1;
};
CellRange covered_cells(const Disc& disc);

/// Calls f(i, j, epsilon) for every cell of the bounding box with epsilon > 0.
template <class F>
void for_each_covered_cell(const Disc& disc, F&& f) {
  const CellRange range = covered_cells(disc);
  for (std::int64_t j = range.j0; j < range.j1; ++j) {
    for (std::int64_t i = range.i0; i < range.i1; ++i) {
      const double epsilon = cell_solid_fraction(i, j, disc);
      if (epsilon > 0.0) f(i, j, epsilon);
    }
  }
}

}  // namespace bplbm::coupling

#include "bplbm/coupling/solid_fraction.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace bplbm::coupling {
namespace {

// Half chord h(x) = sqrt(r^2 - x^2) of a disc centred at the origin, and its antiderivative
// H(x) = (x h(x) + r^2 asin(x / r)) / 2 on [-r, r].
double half_chord(double x, double r) { return std::sqrt(std::max(0.0, r * r - x * x)); }
double half_chord_integral(double x, double r) {
  const double s = std::clamp(x / r, -1.0, 1.0);
  return 0.5 * (x * half_chord(x, r) + r * r * std::asin(s));
}

}  // namespace

double rectangle_disc_area(double x0, double x1, double y0, double y1, const Disc& disc) {
  const double r = disc.r;
  if (!(r > 0.0)) return 0.0;
  // Centre the disc at the origin.
  x0 -= disc.x;
  x1 -= disc.x;
  y0 -= disc.y;
  y1 -= disc.y;
  const double a = std::max(x0, -r), b = std::min(x1, r);
  if (a >= b || y0 >= y1 || y0 >= r || y1 <= -r) return 0.0;

  // Over x, the covered length is min(y1, h) - max(y0, -h); it changes form where h = |y0| or |y1|.
  std::array<double, 6> cuts{a, b, a, a, a, a};
  int n = 2;
  for (double y : {y0, y1}) {
    if (std::abs(y) < r) {
      const double xc = half_chord(y, r);
      cuts[n++] = std::clamp(-xc, a, b);
      cuts[n++] = std::clamp(xc, a, b);
    }
  }
  for (int k = 1; k < n; ++k) {  // insertion sort of at most six values
    for (int m = k; m > 0 && cuts[m] < cuts[m - 1]; --m) std::swap(cuts[m], cuts[m - 1]);
  }

  double area = 0.0;
  for (int k = 0; k + 1 < n; ++k) {
    const double u = cuts[k], v = cuts[k + 1];
    if (v <= u) continue;
    const double hm = half_chord(0.5 * (u + v), r);
    const bool top_is_edge = (y1 < hm), bottom_is_edge = (y0 > -hm);
    const double top = top_is_edge ? y1 : hm, bottom = bottom_is_edge ? y0 : -hm;
    if (top <= bottom) continue;
    const double chord = half_chord_integral(v, r) - half_chord_integral(u, r);
    const double upper = top_is_edge ? y1 * (v - u) : chord;
    const double lower = bottom_is_edge ? y0 * (v - u) : -chord;
    area += upper - lower;
  }
  return std::max(0.0, area);
}

CellRange covered_cells(const Disc& disc) {
  return CellRange{static_cast<std::int64_t>(std::floor(disc.x - disc.r)),
                   static_cast<std::int64_t>(std::floor(disc.x + disc.r)) + 1,
                   static_cast<std::int64_t>(std::floor(disc.y - disc.r)),
                   static_cast<std::int64_t>(std::floor(disc.y + disc.r)) + 1};
}

}  // namespace bplbm::coupling

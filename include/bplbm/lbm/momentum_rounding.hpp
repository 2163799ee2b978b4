// Momentum contributions rounded so that their sums are exact (docs/model.md §9): the solid field's kernel
// and the list path of the coupling round each cell's value before adding it. Kernel header: no MPI, no I/O,
// no allocation; works on doubles and on GCC vectors of doubles.
#pragma once

namespace bplbm::lbm {

/// A cell's momentum (or torque) rounded to a multiple of 2^-44 lattice units before it is summed: sums of
/// such values are exact while they stay below 2^9 in magnitude, so a solid's total does not depend on the
/// order of its cells (lanes, runs, rows cut by ranks, the reduction over ranks), and forces are bitwise
/// the same on any decomposition (docs/model.md §9). The rounding, (x + C) - C with C = 1.5 * 2^8, is exact
/// for |x| < 2^7 and costs two additions; it moves a cell's value by at most 2^-45.
inline constexpr double kMomentumRounding = 384.0;  // 1.5 * 2^8: the quantum is 2^(8 - 52) = 2^-44
template <class V>
[[gnu::always_inline]] inline V rounded_momentum(const V& x) {
  const V c = V{} + kMomentumRounding;
  return (x + c) - c;
}

}  // namespace bplbm::lbm

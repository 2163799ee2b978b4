// Fused stream-collide kernels (pull scheme). Kernel header: no MPI, no I/O, no allocation.
//
// Bytes per cell update: 9 populations read + 9 written = 144 B in double precision; this is the model
// behind the roofline MLUPS = STREAM-copy bandwidth / 144 B (SPEC §8).
#pragma once

#include <cstdint>

#include "bplbm/lbm/d2q9.hpp"
#include "bplbm/lbm/populations.hpp"

namespace bplbm::lbm {

/// Gathers the populations streaming into cell `c` from the post-collision state `src` (pull).
inline void pull(const ConstPlanes& src, std::ptrdiff_t c, std::ptrdiff_t stride, double* f) {
  for (int k = 0; k < d2q9::kQ; ++k) f[k] = src[k][c - d2q9::kEx[k] - d2q9::kEy[k] * stride];
}

/// Streams and collides rows j0 <= j < j1 of the owned box: dst(x) = collide(src(x - e_k)).
template <class Op, bool kForced>
void stream_collide_rows(const ConstPlanes& src, const Planes& dst, const LocalGrid& g, std::int64_t j0,
                         std::int64_t j1, const Op& op, double fx, double fy) {
  const std::ptrdiff_t s = g.stride;
  const double* __restrict s0 = src[0];
  const double* __restrict s1 = src[1] - 1;
  const double* __restrict s2 = src[2] - s;
  const double* __restrict s3 = src[3] + 1;
  const double* __restrict s4 = src[4] + s;
  const double* __restrict s5 = src[5] - 1 - s;
  const double* __restrict s6 = src[6] + 1 - s;
  const double* __restrict s7 = src[7] + 1 + s;
  const double* __restrict s8 = src[8] - 1 + s;
  double* __restrict d0 = dst[0];
  double* __restrict d1 = dst[1];
  double* __restrict d2 = dst[2];
  double* __restrict d3 = dst[3];
  double* __restrict d4 = dst[4];
  double* __restrict d5 = dst[5];
  double* __restrict d6 = dst[6];
  double* __restrict d7 = dst[7];
  double* __restrict d8 = dst[8];
  for (std::int64_t j = j0; j < j1; ++j) {
    const std::ptrdiff_t row = g.index(0, j);
#pragma GCC ivdep
    for (std::ptrdiff_t c = row; c < row + g.xm; ++c) {
      double f[9] = {s0[c], s1[c], s2[c], s3[c], s4[c], s5[c], s6[c], s7[c], s8[c]};
      op.template collide<kForced>(f, fx, fy);
      d0[c] = f[0];
      d1[c] = f[1];
      d2[c] = f[2];
      d3[c] = f[3];
      d4[c] = f[4];
      d5[c] = f[5];
      d6[c] = f[6];
      d7[c] = f[7];
      d8[c] = f[8];
    }
  }
}

/// Collides the owned cells in place without streaming (used once, to turn an initial pre-collision
/// state into the post-collision state the time loop expects).
template <class Op, bool kForced>
void collide_in_place(const Planes& p, const LocalGrid& g, const Op& op, double fx, double fy) {
  for (std::int64_t j = 0; j < g.ym; ++j) {
    for (std::int64_t i = 0; i < g.xm; ++i) {
      const std::ptrdiff_t c = g.index(i, j);
      double f[9];
      for (int k = 0; k < 9; ++k) f[k] = p[k][c];
      op.template collide<kForced>(f, fx, fy);
      for (int k = 0; k < 9; ++k) p[k][c] = f[k];
    }
  }
}

}  // namespace bplbm::lbm

// Fused stream-collide kernels (pull scheme). Kernel header: no MPI, no I/O, no allocation.
//
// Bytes per cell update: 9 populations read + 9 written = 144 B in double precision; this is the model
// behind the roofline MLUPS = STREAM-copy bandwidth / 144 B (SPEC §8). Where the CPU has AVX-512 the
// vector stores bypass the cache (rows are 64-byte aligned), so, unlike STREAM copy, no line is read before
// it is written: real traffic is the counted 144 B, not 216 B, and the ratio to STREAM can exceed 1.
#pragma once

#include <array>
#include <cstdint>
#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "bplbm/lbm/d2q9.hpp"
#include "bplbm/lbm/populations.hpp"
#include "bplbm/lbm/solid_field.hpp"

namespace bplbm::lbm {

/// Plane offsets of the pull: population k of cell c comes from c + offset[k] = c - e_k.
inline std::array<std::ptrdiff_t, d2q9::kQ> pull_offsets(std::ptrdiff_t stride) {
  std::array<std::ptrdiff_t, d2q9::kQ> offset;
  for (int k = 0; k < d2q9::kQ; ++k) offset[k] = -d2q9::kEx[k] - d2q9::kEy[k] * stride;
  return offset;
}

/// Gathers the populations streaming into cell `c` from the post-collision state `src` (pull).
inline void pull(const ConstPlanes& src, std::ptrdiff_t c, std::ptrdiff_t stride, double* f) {
  const auto offset = pull_offsets(stride);
  for (int k = 0; k < d2q9::kQ; ++k) f[k] = src[k][c + offset[k]];
}

/// Eight doubles as one GCC vector: the kernel computes eight cells per operation (AVX-512 with
/// -march=native, split into narrower instructions elsewhere). The collision code is the same template for
/// double and Vec8, and GCC contracts its a * b + c into FMAs (C++'s default -ffp-contract=fast) alike in
/// both instantiations, so each lane rounds exactly like the scalar code and results do not depend on where
/// a row is cut into vectors (regression decomposition_bitwise checks it on 1-4 ranks).
using Vec8 = double __attribute__((vector_size(64)));
inline constexpr int kLanes = 8;
/// Software prefetch distance, in cells: the collision keeps the core busy long enough that hardware
/// prefetching alone leaves memory idle; prefetching 2 KiB ahead in every stream measured 15-20 % faster.
inline constexpr std::ptrdiff_t kPrefetchCells = 256;

inline Vec8 load8(const double* p) {
  Vec8 v;
  __builtin_memcpy(&v, p, sizeof(v));
  return v;
}
inline void store8(double* p, const Vec8& v) { __builtin_memcpy(p, &v, sizeof(v)); }
/// Store to a 64-byte aligned address that bypasses the cache (no read of the line before it is written).
inline void stream8(double* p, const Vec8& v) {
#if defined(__AVX512F__)
  _mm512_stream_pd(p, reinterpret_cast<const __m512d&>(v));
#else
  store8(p, v);
#endif
}

/// Gathers the populations streaming into the eight cells from plane offset c (pull), and hints the
/// cache lines kPrefetchCells ahead in every stream.
[[gnu::always_inline]] inline void pull8(const ConstPlanes& src, std::ptrdiff_t c,
                                         const std::array<std::ptrdiff_t, d2q9::kQ>& offset, Vec8* f) {
  for (int k = 0; k < d2q9::kQ; ++k) {
    f[k] = load8(src[k] + c + offset[k]);
    __builtin_prefetch(src[k] + c + offset[k] + kPrefetchCells, 0, 0);  // a hint: never faults
  }
}

/// Streams and collides rows j0 <= j < j1 of the owned box: dst(x) = collide(src(x - e_k)).
template <class Op, bool kForced>
void stream_collide_rows(const ConstPlanes& src, const Planes& dst, const LocalGrid& g, std::int64_t j0,
                         std::int64_t j1, const Op& op, double fx, double fy) {
  const auto offset = pull_offsets(g.stride);
  for (std::int64_t j = j0; j < j1; ++j) {
    const std::ptrdiff_t row = g.index(0, j), end = row + g.xm;
    std::ptrdiff_t c = row;
    for (; c + kLanes <= end; c += kLanes) {
      Vec8 f[9];
      pull8(src, c, offset, f);
      op.template collide<kForced>(f, fx, fy);
      for (int k = 0; k < 9; ++k) stream8(dst[k] + c, f[k]);
    }
    for (; c < end; ++c) {
      double f[9];
      for (int k = 0; k < 9; ++k) f[k] = src[k][c + offset[k]];
      op.template collide<kForced>(f, fx, fy);
      for (int k = 0; k < 9; ++k) dst[k][c] = f[k];
    }
  }
#if defined(__AVX512F__)
  _mm_sfence();  // streaming stores are weakly ordered
#endif
}

using Mask8 = std::int64_t __attribute__((vector_size(64)));

/// stream_collide_rows() with a solid field: every cell collides by field_collide8() (the row's last
/// cells, fewer than eight, padded into one vector, so every cell runs the same arithmetic wherever a
/// subdomain cuts the rows).
template <class Op, bool kForced>
void stream_collide_rows_field(const ConstPlanes& src, const Planes& dst, const LocalGrid& g, std::int64_t j0,
                               std::int64_t j1, const Op& op, double fx, double fy, SolidField& field) {
  const auto offset = pull_offsets(g.stride);
  for (std::int64_t j = j0; j < j1; ++j) {
    const std::ptrdiff_t row = g.index(0, j), end = row + g.xm;
    MomentumRun<Vec8> run;
    std::ptrdiff_t c = row;
    const std::int32_t* runs = field.runs.data() + j * field.runs_per_row;
    for (; c + kLanes <= end; c += kLanes) {
      const std::int32_t run_class = runs[(c - row) / kLanes];
      if (run_class == SolidField::kMixedRun)
        __builtin_prefetch(field.code.data() + c + kPrefetchCells, 0, 0);
      if (run_class >= 0 || run_class == SolidField::kMixedRun)
        __builtin_prefetch(field.weight.data() + c + kPrefetchCells, 0, 0);
      Vec8 f[9];
      pull8(src, c, offset, f);
      if (run_class == SolidField::kFluidRun) {  // as stream_collide_rows()
        op.template collide<kForced>(f, fx, fy);
      } else if (run_class >= 0) {  // one solid's edge
        one_solid_collide8<Vec8, Mask8, Op, kForced>(f, op, fx, fy, field, run, c, c - row, j, run_class);
      } else if (run_class == SolidField::kMixedRun) {
        field_collide8<Vec8, Mask8, Op, kForced>(f, op, fx, fy, field, run, c, c - row, j, kLanes);
      } else {  // one solid's deep interior
        interior_collide8(f, field, run, SolidField::interior_id(run_class), c - row, j);
      }
      for (int k = 0; k < 9; ++k) stream8(dst[k] + c, f[k]);
    }
    if (c < end) {
      const int n = static_cast<int>(end - c);
      Vec8 f[9];
      for (int k = 0; k < 9; ++k) {
        f[k] = Vec8{};
        for (int l = 0; l < n; ++l) f[k][l] = src[k][c + l + offset[k]];
      }
      field_collide8<Vec8, Mask8, Op, kForced>(f, op, fx, fy, field, run, c, c - row, j, n);
      for (int k = 0; k < 9; ++k)
        for (int l = 0; l < n; ++l) dst[k][c + l] = f[k][l];
    }
    run.flush(field);
  }
#if defined(__AVX512F__)
  _mm_sfence();  // streaming stores are weakly ordered
#endif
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

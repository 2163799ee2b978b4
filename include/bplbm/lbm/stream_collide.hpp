// Fused stream-collide kernels (pull scheme). Kernel header: no MPI, no I/O, no allocation.
//
// Bytes per cell update: 9 populations read + 9 written = 144 B in double precision (72 B in single, where
// the populations are stored and computed as float: lanes.hpp); this is the model behind the roofline MLUPS =
// STREAM-copy bandwidth / 144 B (README, "Performance"). Where the CPU has AVX-512 the vector stores bypass
// the cache (rows are 64-byte aligned), so, unlike STREAM copy, no line is read before it is written: real
// traffic is the counted 144 B, not 216 B, and the ratio to STREAM can exceed 1.
#pragma once

#include <array>
#include <cstdint>
#include <vector>
#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "bplbm/lbm/d2q9.hpp"
#include "bplbm/lbm/lanes.hpp"
#include "bplbm/lbm/populations.hpp"
#include "bplbm/lbm/solid_field.hpp"
#include "bplbm/lbm/zou_he.hpp"

namespace bplbm::lbm {

/// Plane offsets of the pull: population k of cell c comes from c + offset[k] = c - e_k.
inline std::array<std::ptrdiff_t, d2q9::kQ> pull_offsets(std::ptrdiff_t stride) {
  std::array<std::ptrdiff_t, d2q9::kQ> offset;
  for (int k = 0; k < d2q9::kQ; ++k) offset[k] = -d2q9::kEx[k] - d2q9::kEy[k] * stride;
  return offset;
}

/// Gathers the populations streaming into cell `c` from the post-collision state `src` (pull).
template <class T>
inline void pull(const ConstPlanesOf<T>& src, std::ptrdiff_t c, std::ptrdiff_t stride, double* f) {
  const auto offset = pull_offsets(stride);
  for (int k = 0; k < d2q9::kQ; ++k) f[k] = src[k][c + offset[k]];
}

// The kernels compute eight cells per operation (lanes.hpp: Vec8 in double, Float8 in single). The collision
// code is the same template for one cell and for eight, but GCC may contract its a * b + c into FMAs (C++'s
// default -ffp-contract=fast) differently in the two instantiations, so every bulk cell, the row's last ones
// included, is collided as a lane: a cell's lane within its vector does not change how it rounds, and
// results do not depend on where a decomposition cuts the rows (regression decomposition_bitwise checks it
// on 1-4 ranks).

/// Software prefetch distance, in cells of T: 2 KiB ahead in every stream (256 cells in double, 512 in
/// single). The collision keeps the core busy long enough that hardware prefetching alone leaves memory
/// idle (docs/kernel-notes.md).
template <class T>
inline constexpr std::ptrdiff_t kPrefetchCellsOf = 2048 / static_cast<std::ptrdiff_t>(sizeof(T));

inline Vec8 load8(const double* p) {
  Vec8 v;
  __builtin_memcpy(&v, p, sizeof(v));
  return v;
}
inline Float8 load8(const float* p) {
  Float8 v;
  __builtin_memcpy(&v.v, p, sizeof(v.v));
  return v;
}
/// Store to an aligned address (64 bytes in double, 32 in single) that bypasses the cache (no read of the
/// line before it is written).
inline void stream8(double* p, const Vec8& v) {
#if defined(__AVX512F__)
  _mm512_stream_pd(p, reinterpret_cast<const __m512d&>(v));
#else
  __builtin_memcpy(p, &v, sizeof(v));
#endif
}
inline void stream8(float* p, const Float8& v) {
#if defined(__AVX512F__)
  _mm256_stream_ps(p, reinterpret_cast<const __m256&>(v.v));
#else
  __builtin_memcpy(p, &v.v, sizeof(v.v));
#endif
}

/// Gathers the populations streaming into the eight cells from plane offset c (pull), and hints the
/// cache lines kPrefetchCellsOf<T> ahead in every stream.
template <class T, class V>
[[gnu::always_inline]] inline void pull8(const ConstPlanesOf<T>& src, std::ptrdiff_t c,
                                         const std::array<std::ptrdiff_t, d2q9::kQ>& offset, V* f) {
  for (int k = 0; k < d2q9::kQ; ++k) {
    f[k] = load8(src[k] + c + offset[k]);
    __builtin_prefetch(src[k] + c + offset[k] + kPrefetchCellsOf<T>, 0, 0);  // a hint: never faults
  }
}

/// pull8() for the n < 8 cells from plane offset c (a row's last ones), the other lanes zero (a state at
/// rest: rho = 1, u = 0).
template <class T, class V>
inline void pull_partial8(const ConstPlanesOf<T>& src, std::ptrdiff_t c, int n,
                          const std::array<std::ptrdiff_t, d2q9::kQ>& offset, V* f) {
  for (int k = 0; k < d2q9::kQ; ++k) {
    f[k] = V{};
    for (int l = 0; l < n; ++l) f[k][l] = src[k][c + l + offset[k]];
  }
}
/// Stores the first n lanes of f at plane offset c.
template <class T, class V>
inline void store_partial8(const PlanesOf<T>& dst, std::ptrdiff_t c, int n, const V* f) {
  for (int k = 0; k < d2q9::kQ; ++k)
    for (int l = 0; l < n; ++l) dst[k][c + l] = static_cast<T>(f[k][l]);
}

/// A Zou-He node's own update, from `src` into f: its pulled populations, reconstruct_zou_he(),
/// then the collision unless that set them. Not inlined: one compiled copy for every kernel that calls it,
/// so that a node's result does not depend on which path of which kernel reached it (the compiler may
/// contract a * b + c differently in different inlined copies).
template <class Op, bool kForced, class T>
[[gnu::noinline]] void node_update(const ZouHeNode& node, const ConstPlanesOf<T>& src, std::ptrdiff_t stride,
                                   const Op& op, double fx, double fy, double* f) {
  pull(src, node.cell, stride, f);
  if (!reconstruct_zou_he(node, f)) op.template collide<kForced>(f, fx, fy);
}

/// The open-boundary nodes of the owned box (BoundaryConditions::zou_he_nodes(), in cell order), taken by
/// the kernels as they reach them: a node's lane is set to node_update() before the vector is stored,
/// while its populations are still in the cache; a separate pass after the bulk finds every node's lines
/// evicted (docs/kernel-notes.md).
struct NodeCursor {
  const ZouHeNode* next = nullptr;
  const ZouHeNode* end = nullptr;
  /// The first node at or after plane offset c.
  NodeCursor(const std::vector<ZouHeNode>& nodes, std::ptrdiff_t c)
      : next(nodes.data()), end(nodes.data() + nodes.size()) {
    while (next != end && next->cell < c) ++next;
  }
  /// Whether one of cells c..c+lanes-1 is a node.
  bool at(std::ptrdiff_t c, int lanes) const { return next != end && next->cell < c + lanes; }
  /// Sets the lanes of `f` (cells c..c+lanes-1, collided) that are nodes to their node_update(). The
  /// caller tests at() first (a call in the common path would change how the compiler rounds it).
  template <class Op, bool kForced, class V, class T>
  void set(const ConstPlanesOf<T>& src, std::ptrdiff_t c, int lanes, std::ptrdiff_t stride, const Op& op,
           double fx, double fy, V* f) {
    for (; at(c, lanes); ++next) {
      double g[d2q9::kQ];
      node_update<Op, kForced, T>(*next, src, stride, op, fx, fy, g);
      const std::ptrdiff_t l = next->cell - c;
      for (int k = 0; k < d2q9::kQ; ++k) f[k][l] = g[k];
    }
  }
};

/// Streams and collides rows j0 <= j < j1 of the owned box: dst(x) = collide(src(x - e_k)), the nodes
/// updated as NodeCursor::set() does.
template <class Op, bool kForced, class T>
void stream_collide_rows(const ConstPlanesOf<T>& src, const PlanesOf<T>& dst, const LocalGrid& g,
                         std::int64_t j0, std::int64_t j1, const Op& op, double fx, double fy,
                         const std::vector<ZouHeNode>& nodes) {
  using V = typename LanesOf<T>::V;
  const auto offset = pull_offsets(g.stride);
  NodeCursor node(nodes, g.index(0, j0));
  for (std::int64_t j = j0; j < j1; ++j) {
    const std::ptrdiff_t row = g.index(0, j), end = row + g.xm;
    std::ptrdiff_t c = row;
    for (; c + kLanes <= end; c += kLanes) {
      V f[9];
      pull8(src, c, offset, f);
      op.template collide<kForced>(f, fx, fy);
      if (node.at(c, kLanes)) node.set<Op, kForced>(src, c, kLanes, g.stride, op, fx, fy, f);
      for (int k = 0; k < 9; ++k) stream8(dst[k] + c, f[k]);
    }
    if (c < end) {
      // The row's last cells, fewer than eight, padded into one vector: every bulk cell is collided by the
      // same vector code, so that where a decomposition cuts the rows does not change how a cell rounds
      // (the compiler may contract a * b + c differently in the one-cell and eight-cell instantiations).
      const int n = static_cast<int>(end - c);
      V f[9];
      pull_partial8(src, c, n, offset, f);
      op.template collide<kForced>(f, fx, fy);
      if (node.at(c, n)) node.set<Op, kForced>(src, c, n, g.stride, op, fx, fy, f);
      store_partial8(dst, c, n, f);
    }
  }
#if defined(__AVX512F__)
  _mm_sfence();  // streaming stores are weakly ordered
#endif
}

/// stream_collide_rows() with a solid field, run by run of eight cells (SolidField::runs): a stretch of
/// fluid runs as stream_collide_rows() does, one solid's edge by one_solid_collide8(), its deep interior
/// by interior_collide8(), runs of two solids by two_solid_collide8(), of more by field_collide8(); the row's
/// last cells, fewer than eight, padded into one vector of field_collide8(). The nodes as NodeCursor::set()
/// does.
template <class Op, bool kForced, class T>
void stream_collide_rows_field(const ConstPlanesOf<T>& src, const PlanesOf<T>& dst, const LocalGrid& g,
                               std::int64_t j0, std::int64_t j1, const Op& op, double fx, double fy,
                               SolidField& field, const std::vector<ZouHeNode>& nodes) {
  using V = typename LanesOf<T>::V;
  using M = typename LanesOf<T>::M;
  const auto offset = pull_offsets(g.stride);
  NodeCursor node(nodes, g.index(0, j0));
  for (std::int64_t j = j0; j < j1; ++j) {
    const std::ptrdiff_t row = g.index(0, j), end = row + g.xm;
    MomentumRun run;
    const std::int32_t* runs = field.runs.data() + j * field.runs_per_row;
    const std::ptrdiff_t full = g.xm / kLanes;
    for (std::ptrdiff_t r = 0; r < full;) {
      if (runs[r] == SolidField::kFluidRun) {  // a stretch of fluid runs, as stream_collide_rows()
        do {
          const std::ptrdiff_t c = row + r * kLanes;
          // The weights are hinted at every run, as one more stream, so that a grain's edge does not wait
          // on its weight line from memory (docs/kernel-notes.md).
          __builtin_prefetch(field.weight.data() + c + kPrefetchCellsOf<double>, 0, 0);
          V f[9];
          pull8(src, c, offset, f);
          op.template collide<kForced>(f, fx, fy);
          if (node.at(c, kLanes)) node.set<Op, kForced>(src, c, kLanes, g.stride, op, fx, fy, f);
          for (int k = 0; k < 9; ++k) stream8(dst[k] + c, f[k]);
        } while (++r < full && runs[r] == SolidField::kFluidRun);
        continue;
      }
      const std::int32_t run_class = runs[r];
      const std::ptrdiff_t c = row + r * kLanes;
      if (run_class == SolidField::kMixedRun)
        __builtin_prefetch(field.code.data() + c + kPrefetchCellsOf<double>, 0, 0);
      __builtin_prefetch(field.weight.data() + c + kPrefetchCellsOf<double>, 0, 0);
      V f[9];
      pull8(src, c, offset, f);
      if (run_class >= 0) {  // one solid's edge
        one_solid_collide8<V, M, Op, kForced>(f, op, fx, fy, field, run, c, c - row, j, run_class);
      } else if (run_class == SolidField::kTwoSolidRun) {
        const SolidField::TwoSolids& two = field.pairs[static_cast<std::size_t>(j * field.runs_per_row + r)];
        two_solid_collide8<V, M, Op, kForced>(f, op, fx, fy, field, run, two, c, c - row, j);
      } else if (run_class == SolidField::kMixedRun) {
        field_collide8<V, M, Op, kForced>(f, op, fx, fy, field, run, c, c - row, j, kLanes);
      } else {  // one solid's deep interior
        interior_collide8(f, field, run, SolidField::interior_id(run_class), c - row, j);
      }
      if (node.at(c, kLanes)) node.set<Op, kForced>(src, c, kLanes, g.stride, op, fx, fy, f);
      for (int k = 0; k < 9; ++k) stream8(dst[k] + c, f[k]);
      ++r;
    }
    const std::ptrdiff_t c = row + full * kLanes;
    if (c < end) {
      const int n = static_cast<int>(end - c);
      V f[9];
      pull_partial8(src, c, n, offset, f);
      field_collide8<V, M, Op, kForced>(f, op, fx, fy, field, run, c, c - row, j, n);
      if (node.at(c, n)) node.set<Op, kForced>(src, c, n, g.stride, op, fx, fy, f);
      store_partial8(dst, c, n, f);
    }
    run.flush(field);
  }
#if defined(__AVX512F__)
  _mm_sfence();  // streaming stores are weakly ordered
#endif
}

/// Collides the owned cells in place without streaming (used once, to turn an initial pre-collision
/// state into the post-collision state the time loop expects).
template <class Op, bool kForced, class T>
void collide_in_place(const PlanesOf<T>& p, const LocalGrid& g, const Op& op, double fx, double fy) {
  for (std::int64_t j = 0; j < g.ym; ++j) {
    for (std::int64_t i = 0; i < g.xm; ++i) {
      const std::ptrdiff_t c = g.index(i, j);
      double f[9];
      for (int k = 0; k < 9; ++k) f[k] = p[k][c];
      op.template collide<kForced>(f, fx, fy);
      for (int k = 0; k < 9; ++k) p[k][c] = static_cast<T>(f[k]);
    }
  }
}

}  // namespace bplbm::lbm

// The vector types of the bulk kernels: eight cells per operation, one lane per cell. Kernel header: no MPI,
// no I/O, no allocation.
//
// In double precision the lanes are a GCC vector of eight doubles (Vec8: one AVX-512 register, two AVX2
// ones). In single precision (fluid.precision = "single") the populations are stored as float and the
// arithmetic is float too: Float8, eight floats in one 256-bit register, which on a CPU whose vector units
// are 256 bits wide (AVX2, and AVX-512 that splits each 512-bit operation in two) does twice the lanes of
// an operation on doubles, square roots and divisions included. Float8 wraps the GCC vector so that the
// collision templates, written with double coefficients (omega, the lattice weights, 1.0 / 3.0), take it
// unchanged: each coefficient is rounded to float where it meets the lanes (GCC's own vectors refuse a double
// scalar beside float lanes). The stored values are f - w (populations.hpp), so float arithmetic rounds
// numbers of the size of the departures from rest, not of the weights (docs/model.md §2.2).
#pragma once

#include <cstdint>
#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace bplbm::lbm {

/// Eight doubles as one GCC vector (AVX-512 with -march=native, split into narrower instructions elsewhere).
using Vec8 = double __attribute__((vector_size(64)));
/// The lane masks of Vec8 (a comparison's result: all bits set where true).
using Mask8 = std::int64_t __attribute__((vector_size(64)));
/// Eight floats as one GCC vector: the stored form of eight cells' population in single precision.
using Vec8f = float __attribute__((vector_size(32)));
/// The lane masks of Float8.
using Mask8f = std::int32_t __attribute__((vector_size(32)));
inline constexpr int kLanes = 8;

/// Eight cells' values in float arithmetic. Its operators are those of the GCC vector inside, with a double
/// scalar rounded to float first.
struct Float8 {
  Vec8f v;

  [[gnu::always_inline]] float& operator[](int l) { return v[l]; }  // GCC: a reference to the lane
  [[gnu::always_inline]] float operator[](int l) const { return v[l]; }
  [[gnu::always_inline]] friend Float8 operator-(const Float8& a) { return {-a.v}; }
#define BPLBM_FLOAT8_OPERATOR(op)                                                      \
  [[gnu::always_inline]] friend Float8 operator op(const Float8& a, const Float8& b) { \
    return {a.v op b.v};                                                               \
  }                                                                                    \
  [[gnu::always_inline]] friend Float8 operator op(const Float8& a, double b) {        \
    return {a.v op static_cast<float>(b)};                                             \
  }                                                                                    \
  [[gnu::always_inline]] friend Float8 operator op(double a, const Float8& b) {        \
    return {static_cast<float>(a) op b.v};                                             \
  }                                                                                    \
  [[gnu::always_inline]] Float8& operator op##=(const Float8& b) {                     \
    v = v op b.v;                                                                      \
    return *this;                                                                      \
  }                                                                                    \
  [[gnu::always_inline]] Float8& operator op##=(double b) {                            \
    v = v op static_cast<float>(b);                                                    \
    return *this;                                                                      \
  }
  BPLBM_FLOAT8_OPERATOR(+)
  BPLBM_FLOAT8_OPERATOR(-)
  BPLBM_FLOAT8_OPERATOR(*)
  BPLBM_FLOAT8_OPERATOR(/)
#undef BPLBM_FLOAT8_OPERATOR
};

/// The arithmetic lanes of a stored type: double -> Vec8 (mask Mask8), float -> Float8 (mask Mask8f).
template <class T>
struct LanesOf;
template <>
struct LanesOf<double> {
  using V = Vec8;
  using M = Mask8;
};
template <>
struct LanesOf<float> {
  using V = Float8;
  using M = Mask8f;
};

/// The number of lanes of a vector type: a GCC vector of doubles (eight or four) or Float8.
template <class V>
inline constexpr int kLanesOf = static_cast<int>(sizeof(V) / sizeof(double));
template <>
inline constexpr int kLanesOf<Float8> = 8;

/// Lane-wise choice: where `m` is set a, elsewhere b.
template <class M, class V>
[[gnu::always_inline]] inline V select(const M& m, const V& a, const V& b) {
  return m ? a : b;
}
template <>
[[gnu::always_inline]] inline Float8 select(const Mask8f& m, const Float8& a, const Float8& b) {
  return {m ? a.v : b.v};
}

/// Each lane's square root, correctly rounded.
[[gnu::always_inline]] inline Float8 sqrt_lanes(const Float8& x) {
#if defined(__AVX__)
  return {(Vec8f)_mm256_sqrt_ps((__m256)x.v)};
#else
  Float8 r;
  for (int l = 0; l < 8; ++l) r[l] = __builtin_sqrtf(x.v[l]);
  return r;
#endif
}

/// A vector's lanes from as many doubles in memory (the solid field's weights): a GCC vector of doubles
/// (eight, or four for the halves of an edge on AVX2: one_solid_collide8), or Float8, rounded.
template <class V>
[[gnu::always_inline]] inline void load_lanes(const double* p, V& out) {
  __builtin_memcpy(&out, p, sizeof(out));
}
[[gnu::always_inline]] inline void load_lanes(const double* p, Float8& out) {
  Vec8 d;
  __builtin_memcpy(&d, p, sizeof(d));
  out.v = __builtin_convertvector(d, Vec8f);
}

/// While it lives, float and double results below the smallest normal number are flushed to zero and such
/// inputs read as zero (MXCSR's FTZ and DAZ bits); restored after. The float kernel runs under it: a
/// fluid near rest has departures whose products fall below float's 1.2e-38, and the CPU takes a slow,
/// microcoded path for every subnormal (docs/kernel-notes.md). Double never comes near 2.2e-308 here.
class FlushSubnormals {
 public:
#if defined(__SSE2__)
  FlushSubnormals() : saved_(_mm_getcsr()) { _mm_setcsr(saved_ | 0x8040u); }
  ~FlushSubnormals() { _mm_setcsr(saved_); }
#endif
  FlushSubnormals(const FlushSubnormals&) = delete;
  FlushSubnormals& operator=(const FlushSubnormals&) = delete;

 private:
  [[maybe_unused]] unsigned saved_ = 0;
};

/// The lanes as doubles (the solids' momentum is summed in double: MomentumRun).
[[gnu::always_inline]] inline Vec8 as_doubles(const Vec8& x) { return x; }
[[gnu::always_inline]] inline Vec8 as_doubles(const Float8& x) { return __builtin_convertvector(x.v, Vec8); }

}  // namespace bplbm::lbm

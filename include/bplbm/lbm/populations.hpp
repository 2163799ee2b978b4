// Storage of the D2Q9 populations of one rank: structure of arrays, one plane per direction, x fastest,
// with a one-cell halo all round. Two copies (A-B pattern): the current post-collision state and the
// buffer the next step writes into. Stored values are f_k - w_k (see collision.hpp), in double or in single
// precision (fluid.precision; the bulk kernel computes in the stored precision: lanes.hpp, docs/model.md
// §2.2).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <type_traits>

#include "bplbm/core/name_table.hpp"
#include "bplbm/lbm/d2q9.hpp"

namespace bplbm::lbm {

/// Local geometry of the padded planes: owned cell (i, j), 0 <= i < xm, 0 <= j < ym, sits at
/// index(i, j) = (j + 1) * stride + (i + kPad); i = -1, xm and j = -1, ym are the halo. Owned rows start on
/// a multiple of 8 values (kPad = 8, stride a multiple of 8: 64 bytes in double, 32 in single) so that the
/// kernel's stores of eight cells are aligned.
struct LocalGrid {
  static constexpr std::ptrdiff_t kPad = 8;
  std::int64_t xm = 0, ym = 0;
  std::ptrdiff_t stride = 0;  // >= xm + kPad + 1, multiple of 8
  std::ptrdiff_t plane = 0;   // plane size in doubles (multiple of 8)

  static LocalGrid make(std::int64_t xm, std::int64_t ym) {
    LocalGrid g;
    g.xm = xm;
    g.ym = ym;
    g.stride = (static_cast<std::ptrdiff_t>(xm) + kPad + 1 + 7) / 8 * 8;
    g.plane = g.stride * static_cast<std::ptrdiff_t>(ym + 2);
    return g;
  }
  std::ptrdiff_t index(std::int64_t i, std::int64_t j) const {
    return static_cast<std::ptrdiff_t>(j + 1) * stride + static_cast<std::ptrdiff_t>(i) + kPad;
  }
  /// Owned cell (i, j) of a plane offset made by index().
  std::int64_t row(std::ptrdiff_t offset) const { return static_cast<std::int64_t>(offset / stride) - 1; }
  std::int64_t column(std::ptrdiff_t offset) const {
    return static_cast<std::int64_t>(offset % stride - kPad);
  }
};

/// The precision the populations are stored in (fluid.precision), by name.
enum class Precision { kDouble, kSingle };
inline constexpr core::NameTable<Precision, 2> kPrecisions{{
    {"double", Precision::kDouble, "8-byte populations: 144 B per cell update"},
    {"single", Precision::kSingle,
     "4-byte populations stored as f - w, computed in float: 72 B per cell update (docs/model.md §2.2)"},
}};
static_assert(core::names_are_unique(kPrecisions));

template <class T>
using PlanesOf = std::array<T*, d2q9::kQ>;
template <class T>
using ConstPlanesOf = std::array<const T*, d2q9::kQ>;
/// The stored type of a PlanesOf<T> or ConstPlanesOf<T>: T.
template <class P>
using PlaneValue = std::remove_const_t<std::remove_pointer_t<typename P::value_type>>;

/// Two sets of nine 64-byte aligned planes of T (double or float). Owns its memory (RAII); first touch
/// happens on the owning rank.
template <class T>
class PopulationsOf {
 public:
  static_assert(std::is_same_v<T, double> || std::is_same_v<T, float>);
  explicit PopulationsOf(const LocalGrid& grid);
  const LocalGrid& grid() const { return grid_; }
  /// The current (post-collision) state.
  const PlanesOf<T>& current() const { return planes_[current_]; }
  /// The buffer the next stream-collide writes into.
  const PlanesOf<T>& next() const { return planes_[1 - current_]; }
  void swap() { current_ = 1 - current_; }

 private:
  struct FreeDeleter {
    void operator()(T* p) const;
  };
  LocalGrid grid_;
  std::unique_ptr<T[], FreeDeleter> memory_;
  std::array<PlanesOf<T>, 2> planes_{};
  int current_ = 0;
};

extern template class PopulationsOf<double>;
extern template class PopulationsOf<float>;

}  // namespace bplbm::lbm

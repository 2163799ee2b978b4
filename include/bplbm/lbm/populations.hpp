// Storage of the D2Q9 populations of one rank: structure of arrays, one plane per direction, x fastest,
// with a one-cell halo all round. Two copies (A-B pattern): the current post-collision state and the
// buffer the next step writes into. Stored values are f_k - w_k (see collision.hpp).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "bplbm/lbm/d2q9.hpp"

namespace bplbm::lbm {

/// Local geometry of the padded planes: owned cell (i, j), 0 <= i < xm, 0 <= j < ym, sits at
/// index(i, j) = (j + 1) * stride + (i + kPad); i = -1, xm and j = -1, ym are the halo. Owned rows start on
/// a 64-byte boundary (kPad = 8 doubles, stride a multiple of 8) so that the kernel's stores are aligned.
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

using Planes = std::array<double*, d2q9::kQ>;
using ConstPlanes = std::array<const double*, d2q9::kQ>;

/// Two sets of nine 64-byte aligned planes. Owns its memory (RAII); first touch happens on the owning rank.
class Populations {
 public:
  explicit Populations(const LocalGrid& grid);
  const LocalGrid& grid() const { return grid_; }
  /// The current (post-collision) state.
  const Planes& current() const { return planes_[current_]; }
  /// The buffer the next stream-collide writes into.
  const Planes& next() const { return planes_[1 - current_]; }
  void swap() { current_ = 1 - current_; }

 private:
  struct FreeDeleter {
    void operator()(double* p) const;
  };
  LocalGrid grid_;
  std::unique_ptr<double[], FreeDeleter> memory_;
  std::array<Planes, 2> planes_{};
  int current_ = 0;
};

}  // namespace bplbm::lbm

#include "bplbm/lbm/populations.hpp"

#include <sys/mman.h>

#include <cstdlib>
#include <new>

namespace bplbm::lbm {

template <class T>
void PopulationsOf<T>::FreeDeleter::operator()(T* p) const {
  std::free(p);
}

template <class T>
PopulationsOf<T>::PopulationsOf(const LocalGrid& grid) : grid_(grid) {
  const std::size_t values = static_cast<std::size_t>(grid.plane) * 2 * d2q9::kQ;
  // 18 planes are streamed at once: 2 MiB pages keep their TLB misses away (Linux transparent huge pages,
  // asked for with madvise; where they are off this is an ordinary allocation).
  constexpr std::size_t kHugePage = std::size_t{2} << 20;
  const std::size_t bytes = (values * sizeof(T) + kHugePage - 1) / kHugePage * kHugePage;
  void* raw = std::aligned_alloc(kHugePage, bytes);
  if (raw == nullptr) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
  madvise(raw, bytes, MADV_HUGEPAGE);  // a hint: failure only means small pages
#endif
  memory_.reset(static_cast<T*>(raw));
  T* base = memory_.get();
  for (std::size_t n = 0; n < values; ++n) base[n] = T{0};  // first touch on this rank
  for (int b = 0; b < 2; ++b) {
    for (int k = 0; k < d2q9::kQ; ++k)
      planes_[b][k] = base + (static_cast<std::ptrdiff_t>(b) * d2q9::kQ + k) * grid.plane;
  }
}

template class PopulationsOf<double>;
template class PopulationsOf<float>;

}  // namespace bplbm::lbm

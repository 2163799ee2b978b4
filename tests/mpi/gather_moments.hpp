// Test helper for the MPI tests: the moments of a whole lattice, on every rank.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <vector>

#include "bplbm/lbm/fluid.hpp"

namespace bplbm::test_support {

/// (rho, ux, uy) of every global cell of the nx x ny lattice of `fluid`, on every rank of `comm`. Each cell
/// is written by exactly one rank; the sum with zeros elsewhere is exact.
inline std::vector<double> gather_moments(const lbm::Fluid& fluid, std::int64_t nx, std::int64_t ny,
                                          MPI_Comm comm) {
  const auto& b = fluid.decomposition().box();
  std::vector<double> local(static_cast<std::size_t>(3 * nx * ny), 0.0);
  for (std::int64_t j = 0; j < b.ym; ++j) {
    for (std::int64_t i = 0; i < b.xm; ++i) {
      const lbm::Moments m = fluid.moments(i, j);
      const std::size_t g = static_cast<std::size_t>(3 * ((b.ys + j) * nx + b.xs + i));
      local[g] = m.rho;
      local[g + 1] = m.ux;
      local[g + 2] = m.uy;
    }
  }
  std::vector<double> global(local.size());
  MPI_Allreduce(local.data(), global.data(), static_cast<int>(local.size()), MPI_DOUBLE, MPI_SUM, comm);
  return global;
}

}  // namespace bplbm::test_support

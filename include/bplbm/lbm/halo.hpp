// Halo exchange of populations between neighbouring ranks (docs/model.md §9): only the populations that
// stream into a neighbour's ghost layer are sent (3 per edge cell, 1 per corner), through persistent MPI
// requests. Nothing of the interior is copied.
#pragma once

#include <mpi.h>

#include <vector>

#include "bplbm/lbm/populations.hpp"
#include "bplbm/parallel/decomposition.hpp"

namespace bplbm::lbm {

class PopulationHalo {
 public:
  /// Collective over the decomposition's communicator. Sets up buffers and persistent requests for
  /// populations stored in `precision`.
  PopulationHalo(const parallel::Decomposition& decomposition, const LocalGrid& grid,
                 Precision precision = Precision::kDouble);
  ~PopulationHalo();
  PopulationHalo(const PopulationHalo&) = delete;
  PopulationHalo& operator=(const PopulationHalo&) = delete;

  /// Fills the ghost cells of `planes` (the post-collision state) with the populations that neighbours'
  /// edge cells stream inwards. Collective with the neighbours.
  /// T must be the precision's type (std::logic_error otherwise).
  template <class T>
  void exchange(const PlanesOf<T>& planes);
  /// Bytes sent per exchange by this rank.
  std::size_t bytes_per_exchange() const;

 private:
  struct Link {
    int direction = 0;  // neighbour index (dy + 1) * 3 + (dx + 1)
    int rank = MPI_PROC_NULL;
    std::vector<int> send_pops, recv_pops;
    std::vector<std::ptrdiff_t> send_cells, recv_cells;   // plane offsets
    std::vector<unsigned char> send_buffer, recv_buffer;  // values of the precision's type
    MPI_Request send_request = MPI_REQUEST_NULL, recv_request = MPI_REQUEST_NULL;
  };
  std::size_t value_bytes() const {
    return precision_ == Precision::kSingle ? sizeof(float) : sizeof(double);
  }

  Precision precision_;
  std::vector<Link> links_;
  std::vector<MPI_Request> requests_;
};

}  // namespace bplbm::lbm

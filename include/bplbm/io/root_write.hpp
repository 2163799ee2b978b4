// Writes that rank 0 alone performs (series rows, XDMF indexes, particle files, bond breaks, summary.json,
// the replicated groups of checkpoints) with their outcome shared, so that a failure on rank 0 is the same
// error on every rank at once and no rank waits in a collective for one that has failed; and the fault
// hook that makes such writes fail in tests.
#pragma once

#include <mpi.h>

#include <string>

#include "bplbm/core/error.hpp"

namespace bplbm::io {

/// Collective: rank 0's outcome of an I/O step that only it performed (`message` empty: success) reaches
/// every rank; on failure every rank throws core::IoError(message).
void share_root_outcome(MPI_Comm comm, std::string message);

/// Collective: rank 0's error (`code` 0: none) reaches every rank, which all throw core::Error(code,
/// message).
void share_root_error(MPI_Comm comm, int code, std::string message);

/// Collective: runs `write` on rank 0 of `comm` only; a core::Error it throws there (exit 4 for an I/O
/// failure, exit 2 for a file that does not fit the run) is thrown on every rank with its code and message.
template <class Write>
void on_root(MPI_Comm comm, Write&& write) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  int code = 0;
  std::string message;
  if (rank == 0) {
    try {
      write();
    } catch (const core::Error& e) {
      code = static_cast<int>(e.code());
      message = e.what();
    }
  }
  share_root_error(comm, code, std::move(message));
}

/// For tests only: the environment variable BPLBM_FAULT = "KIND:N[,KIND:N ...]" makes the N-th write of
/// KIND in this process (counted from 1) fail as a full disk would: fault_point throws core::IoError
/// "cannot write 'PATH': No space left on device (BPLBM_FAULT)". KIND is one of series, xdmf, particles,
/// bond_breaks, summary, checkpoint; every writer of that kind calls fault_point(KIND, path) first.
/// A malformed BPLBM_FAULT is reported as an IoError at the first write.
void fault_point(const char* kind, const std::string& path);

}  // namespace bplbm::io

// Agreement on an error that some ranks found and others did not, so that every rank throws the same error
// at the same point (core/error.hpp: errors are thrown collectively).
#pragma once

#include <mpi.h>

#include <string>

namespace bplbm::core {

/// Collective over `comm`: the `error` of the lowest rank whose `error` is not empty, on every rank, or
/// empty on every rank when none has one. One integer allreduce, and two broadcasts when some rank has one.
std::string first_error(MPI_Comm comm, const std::string& error);

}  // namespace bplbm::core

// The memory a run may use on its node and the memory it has used (Linux: /proc and the cgroup), for the
// start-up estimate that refuses a run that cannot fit and for summary.json.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <optional>

namespace bplbm::core {

/// Bytes this process may still take: the smaller of the node's MemAvailable (/proc/meminfo) and what the
/// cgroup's limit leaves (memory.max less memory.current, cgroup v2; memory.limit_in_bytes less
/// memory.usage_in_bytes, v1), or none where neither can be read.
std::optional<double> available_bytes();

/// Collective: available_bytes() divided by the number of ranks on this rank's node (MPI_COMM_TYPE_SHARED),
/// the smallest over `comm`; none where some rank cannot tell.
std::optional<double> available_bytes_per_rank(MPI_Comm comm);

/// The peak resident memory of this process so far (VmHWM of /proc/self/status), or none.
std::optional<double> peak_resident_bytes();

}  // namespace bplbm::core

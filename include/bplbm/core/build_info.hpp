// What this program was built from and with, and the libraries it runs on: printed by --version, stored in
// summary.json, in every HDF5 file (attribute provenance) and in checkpoints (a restart from another build
// says so).
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace bplbm::core {

struct BuildInfo {
  std::string version;     // the project's version (CMakeLists.txt)
  std::string git_commit;  // "unknown" outside a git checkout
  bool git_dirty = false;  // tracked files differed from the commit when it was built
  std::string compiler;    // e.g. "GNU 12.2.0"
  std::string build_type;  // CMAKE_BUILD_TYPE
  int vector_bits = 0;     // SIMD register width the kernels were compiled for (512, 256, 128 or 0)
};

/// The build's own record (compile time).
const BuildInfo& build_info();

/// The provenance of a run: the build's record and the versions of the libraries given (name, version),
/// as ordered key/value pairs (summary.json's keys) and as one line.
struct Provenance {
  std::vector<std::pair<std::string, std::string>> entries;  // version, git_commit, git_dirty, ...
  std::string line() const;                                  // "bplbm-mpi 0.1.0, commit ..., ..."
};
Provenance make_provenance(const std::vector<std::pair<std::string, std::string>>& libraries);

}  // namespace bplbm::core

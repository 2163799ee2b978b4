// A run's claim on its output directory: created and checked before anything is written, locked against a
// second run, cleared of a killed run's temporaries, and (for a run that starts at step 0) refused or
// cleared when it holds another run's results (inputs/README.md, "Output directories").
#pragma once

#include <mpi.h>

#include <string>

#include "bplbm/core/build_info.hpp"

namespace bplbm::run {

/// Name of the lock file inside the output directory.
inline constexpr const char* kLockFile = "bplbm.lock";

class OutputDir {
 public:
  /// Collective. Rank 0 creates `dir`, checks that it can write there, takes the lock DIR/bplbm.lock
  /// (host, pid, start time and scheduler job id) and removes the temporaries (NAME.tmp) a killed run left.
  /// A lock held by a live process, or by one on another host, refuses the run with core::InputError
  /// (exit 2) naming that run; one whose process is gone from this host, or that belongs to this scheduler
  /// job (a requeue: SLURM_JOB_ID or PBS_JOBID), is taken over. `where` (the key's file and line) starts
  /// the messages. core::IoError when the directory cannot be created or written. Every rank throws alike.
  static OutputDir claim(MPI_Comm comm, const std::string& dir, const std::string& where);

  /// Rank 0 removes the lock (not collective; never throws).
  ~OutputDir();
  OutputDir(OutputDir&& other) noexcept;
  OutputDir& operator=(OutputDir&&) = delete;
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  /// Collective, for a run that starts at step 0: if the directory holds another run's results
  /// (series.csv, bond_breaks.csv, *.xmf, fields-*.h5, particles-*.h5, checkpoint-*.h5), refuses with
  /// core::InputError (exit 2) naming them, unless `overwrite`, which removes them and summary.json first.
  /// Other files (a prepared sample, anything else) are never touched.
  void start_fresh(bool overwrite) const;

  const std::string& path() const { return dir_; }
  /// Whether this process holds the lock (rank 0 of a claimed directory).
  bool locked() const { return locked_; }

 private:
  OutputDir(MPI_Comm comm, std::string dir, std::string where, bool locked)
      : comm_(comm), dir_(std::move(dir)), where_(std::move(where)), locked_(locked) {}
  MPI_Comm comm_;
  std::string dir_, where_;
  bool locked_ = false;
};

/// Rank 0 of the world: writes DIR/summary.json with status "error" (or "io_error" for exit 4), the exit
/// code and the message, for a run that failed before its time loop could write one, so that no earlier
/// run's summary stays. Only where DIR exists and no other run holds its lock (`ours`: this run holds it).
/// Never throws (a failure is warned about).
void write_failure_summary(const std::string& dir, bool ours, int exit_code, const std::string& message,
                           const core::Provenance& provenance);

}  // namespace bplbm::run

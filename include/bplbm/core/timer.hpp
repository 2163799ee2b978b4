// Named stage timers: a time step is a list of named stages, each timed here (STYLE.md §4).
#pragma once

#include <mpi.h>

#include <string>
#include <vector>

namespace bplbm::core {

/// Accumulates wall time per named stage on this rank. Not thread-safe; not collective except max_over()
/// and min_over().
class StageTimers {
 public:
  /// Returns the index of a stage, creating it on first use (call in setup, not in the time loop).
  int stage(const std::string& name);
  void start(int stage) { started_[stage] = MPI_Wtime(); }
  void stop(int stage) { seconds_[stage] += MPI_Wtime() - started_[stage]; }
  const std::vector<std::string>& names() const { return names_; }
  /// Seconds accumulated so far by one stage on this rank.
  double seconds(int stage) const { return seconds_[stage]; }
  /// Seconds per stage, maximum over the ranks of `comm` (collective).
  std::vector<double> max_over(MPI_Comm comm) const;
  /// Each stage's smallest time over the ranks (the rank that waited least: about the stage's own cost where
  /// the others wait in it for the slowest). Collective.
  std::vector<double> min_over(MPI_Comm comm) const;

 private:
  std::vector<std::string> names_;
  std::vector<double> seconds_;
  std::vector<double> started_;
};

/// RAII guard timing one stage.
class ScopedStage {
 public:
  ScopedStage(StageTimers& timers, int stage) : timers_(timers), stage_(stage) { timers_.start(stage_); }
  ~ScopedStage() { timers_.stop(stage_); }
  ScopedStage(const ScopedStage&) = delete;
  ScopedStage& operator=(const ScopedStage&) = delete;

 private:
  StageTimers& timers_;
  int stage_;
};

}  // namespace bplbm::core

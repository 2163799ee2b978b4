// The time loop of every scene: runs the ordered stages of the time step (run::time_step) to the end step,
// with the checks of its Monitor at a fixed interval (stability guard, invariants: on failure the last state
// and summary.json are written, then the error is thrown), series.csv, the progress line, outputs,
// checkpoints, restarts and summary.json (the time of every stage, the work imbalance over the stages of
// kind kCompute).
#pragma once

#include <mpi.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "bplbm/core/build_info.hpp"
#include "bplbm/core/timer.hpp"
#include "bplbm/io/checkpoint.hpp"
#include "bplbm/io/series.hpp"
#include "bplbm/io/summary.hpp"
#include "bplbm/run/monitor.hpp"
#include "bplbm/run/stage.hpp"

namespace bplbm::run {

/// [run] and [output] settings.
struct LoopSettings {
  std::int64_t end_step = 0;
  std::int64_t check_interval = 100;
  double progress_interval_s = 10.0;
  std::string output_dir;
  std::int64_t output_interval = 0;         // steps between outputs; 0 = none
  bool write_final = true;                  // an output of the last step
  std::int64_t checkpoint_interval = 0;     // steps between OUTPUT_DIR/checkpoint-<step>.h5; 0 = none
  double checkpoint_wall_interval_s = 0.0;  // wall-clock seconds between checkpoints as well; 0 = none
  std::int64_t checkpoint_keep = 0;         // newest checkpoints kept (older ones removed); 0 = all
  double wall_limit_s = 0.0;                // stop with a checkpoint after this much wall clock; 0 = none
  /// Profiling: an MPI_Barrier before every stage of the step, timed as stage "sync", so that each stage's
  /// time is its own work and communication and the wait for the slowest rank is in "sync".
  bool timer_sync = false;
  /// MPI_Wtime() when the program started (the driver sets it), from which run.wall_limit and
  /// summary.json's wall_s count; none: the time loop's construction.
  std::optional<double> program_start;
  core::Provenance provenance;         // the build and its libraries, for summary.json (the driver sets it)
  double memory_estimate_bytes = 0.0;  // the start-up estimate per rank (summary.json; 0 = none)
  std::string config_text;             // resolved configuration, stored in outputs and checkpoints
};

/// Everything a scene puts into its run besides the monitor: the step's stages (from run::time_step), the
/// stages run with every output and once after a restart, the state kept in checkpoints and the analysis.
struct Plan {
  std::vector<Stage> step;
  std::vector<Stage> at_output;      // run with `step` = the output's step
  std::vector<Stage> after_restart;  // run once, with the checkpoint's step
  std::vector<StatePart> state;
  Analysis analysis;
};

class TimeLoop {
 public:
  TimeLoop(Monitor& monitor, LoopSettings settings, Plan plan);

  /// The stages in the order the loop runs them: the step's, then "check" and "io", then those at outputs
  /// and after restarts (the names of summary.json's time_<name>_s). Rank 0 prints them with print_stages().
  const std::vector<std::string>& stage_names() const { return timers_.names(); }
  void print_stages() const;

  /// Collective. Continues from a checkpoint (written on any rank count) whose header the caller has read
  /// and checked. Throws core::InputError (lattice size, step beyond run.steps) or core::IoError (missing
  /// or inconsistent state).
  void restart_from(const std::string& path, const io::CheckpointHeader& header);
  /// Collective. Runs to settings.end_step. Throws core::UnstableError (exit 3) or core::Error (exit 1,
  /// an invariant broken) after writing the last state and summary.json; core::InterruptedError (exit 5)
  /// after a checkpoint, the fields and summary.json when a stop signal was caught on any rank
  /// (core::stop_signal) or settings.wall_limit_s has passed.
  void run();
  /// Collective. Writes summary.json with the run's figures and the given status (used on failure too).
  void write_summary(const std::string& status, int exit_code, const std::string& message);
  bool summary_written() const { return summary_written_; }
  std::int64_t step() const { return step_; }

 private:
  /// `sync`: with settings.timer_sync, a timed barrier before each stage (the time step's stages only).
  void run_stages(const std::vector<Stage>& stages, const std::vector<int>& ids, std::int64_t step,
                  bool sync = false);
  void write_summary_file(const std::string& status, int exit_code, const std::string& message, int ranks,
                          double work_max, double work_sum, const std::vector<double>& stage,
                          const std::vector<double>& stage_min);  // rank 0
  void write_output(bool failed = false, bool unstable = false);
  void write_checkpoint();
  void check_and_record(bool check_step);
  std::int64_t stop_poll_interval() const;
  /// Collective, at the poll steps: why the run must stop ("" = go on), and whether a checkpoint is due by
  /// the wall clock.
  std::pair<std::string, bool> poll();
  void remove_old_checkpoints();  // collective; keeps the newest settings.checkpoint_keep
  [[noreturn]] void interrupt(const std::string& reason, bool output_written, bool checkpoint_written);
  void progress(bool force);
  void stop_loop_clock();  // the time loop's wall and output time so far (for summary.json's rates)
  double compute_seconds() const { return loop_seconds_ - loop_io_seconds_; }

  Monitor& monitor_;
  LoopSettings settings_;
  Plan plan_;
  core::StageTimers timers_;
  std::vector<int> step_ids_, output_ids_, restart_ids_;
  int stage_check_ = 0, stage_io_ = 0, stage_sync_ = -1;
  std::int64_t step_ = 0, start_step_ = 0, last_output_step_ = -1;
  bool restarted_ = false, summary_written_ = false;
  double last_checkpoint_wall_ = 0.0;
  double program_start_ = 0.0, loop_start_ = 0.0, loop_seconds_ = 0.0, loop_io_seconds_ = 0.0,
         io_before_loop_ = 0.0, last_progress_ = -1e300;
  io::Summary summary_;
  io::SeriesCsv series_;
};

}  // namespace bplbm::run

// The time loop: the one place where a step is assembled from named, timed stages (STYLE.md §4):
//   halo -> boundary -> collide_stream -> [check] -> [io]
// plus the stability guard (SPEC §5.5), progress line, series.csv, field output, checkpoints and
// summary.json.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "bplbm/core/timer.hpp"
#include "bplbm/core/units.hpp"
#include "bplbm/io/checkpoint.hpp"
#include "bplbm/io/series.hpp"
#include "bplbm/io/summary.hpp"
#include "bplbm/io/xdmf.hpp"
#include "bplbm/lbm/fluid.hpp"

namespace bplbm::run {

struct RunSettings {
  std::int64_t end_step = 0;
  std::int64_t check_interval = 100;
  double max_lattice_velocity = 0.3;
  double progress_interval_s = 10.0;
  std::string output_dir;
  std::int64_t output_interval = 0;
  std::int64_t checkpoint_interval = 0;
  bool write_final = true;
  bool solid_field = false;  // write the field solid_weight (the scene has solids; same on every rank)
  std::string config_text;   // resolved configuration, stored in outputs and checkpoints
};

/// The scene's own results: computed collectively at the end of the run and added to summary.json, and
/// optionally at every check as extra series.csv columns.
struct Analysis {
  std::function<void(const lbm::Fluid&, double time_s, io::Summary&)> at_end;
  std::vector<std::string> series_columns;
  std::function<std::vector<double>(const lbm::Fluid&, double time_s)> at_check;  // one value per column
};

/// A scene's own piece of the time step (a boundary ramp, moving solids), timed under its name. `run` gets
/// the step being computed and its time (before) or the step just completed and its time (after, at an
/// output: with every field output, also the last state of an unstable run; after a restart: once, with
/// the checkpoint's step).
struct StepStage {
  enum class When { kBeforeStep, kAfterStep, kAtOutput, kAfterRestart };
  std::string name;
  When when = When::kBeforeStep;
  std::function<void(std::int64_t step, double time_s)> run;
};

/// Replicated state a scene adds to every checkpoint (the DEM, a running analysis), as HDF5 group `name`:
/// `save` is called on every rank at a checkpoint (rank 0's copy is written), `load` on every rank at a
/// restart with the group read back. `load` throws std::invalid_argument for an inconsistent group.
struct StatePart {
  std::string name;
  std::function<io::ArrayGroup()> save;
  std::function<void(const io::ArrayGroup&)> load;
};

class Simulation {
 public:
  Simulation(lbm::Fluid& fluid, const core::Units& units, RunSettings settings, Analysis analysis,
             std::vector<StepStage> stages = {}, std::vector<StatePart> state = {});

  /// Collective. Continues from a checkpoint written on any rank count, whose header the caller has read
  /// (io::read_checkpoint_header) and checked, with the scene's StateParts; throws core::IoError (also for a
  /// missing or inconsistent state group) or core::InputError (lattice size differs).
  void restart_from(const std::string& checkpoint_path, const io::CheckpointHeader& header);
  /// Collective. Runs to settings.end_step. Throws core::UnstableError (after writing the last state and
  /// summary.json) when the stability guard fires.
  void run();
  /// Collective. Writes summary.json with the run's figures and the given status (used on failure too).
  void write_summary(const std::string& status, int exit_code, const std::string& message);

  std::int64_t step() const { return step_; }
  double time_s() const { return static_cast<double>(step_) * units_.dt; }

 private:
  struct Check {
    double mass = 0.0, mass_deviation = 0.0, max_speed = 0.0, elapsed = 0.0;
    std::int64_t bad_cell = -1;
    double bad_rho = 0.0, bad_speed = 0.0;
  };
  Check check();
  /// `unstable`: the state failed the stability guard; non-finite values are written as 0 and the field
  /// `finite` marks them.
  void write_fields(bool unstable = false);
  void run_stages(StepStage::When when, std::int64_t step);
  void write_checkpoint();
  void progress(const Check& c, bool force);
  double drift(const Check& c) const;

  lbm::Fluid& fluid_;
  core::Units units_;
  RunSettings settings_;
  Analysis analysis_;
  core::StageTimers timers_;
  int stage_halo_, stage_boundary_, stage_collide_, stage_check_, stage_io_;
  std::vector<StepStage> stages_;
  std::vector<int> stage_ids_;  // timer of each of stages_
  std::vector<StatePart> state_;
  std::int64_t step_ = 0, start_step_ = 0;
  double initial_mass_ = 0.0, initial_deviation_ = 0.0, last_drift_ = 0.0, last_max_speed_ = 0.0;
  double loop_start_ = 0.0, loop_seconds_ = 0.0, loop_io_seconds_ = 0.0, program_start_ = 0.0,
         last_progress_ = -1e300;
  std::int64_t last_field_step_ = -1;
  io::Summary summary_;
  io::SeriesCsv series_;
  std::unique_ptr<io::XdmfSeries> xdmf_;
  bool restarted_ = false;
};

}  // namespace bplbm::run

// What the time loop advances and watches. A Monitor checks the state (stability guard, invariants), writes
// its output, checkpoints and restores it, and gives its series columns, progress text and summary keys:
// FluidMonitor for the lattice (fluid and coupled scenes), DemMonitor for the particles of DEM-only scenes.
// The loop itself (run::TimeLoop) is the same for both.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "bplbm/core/error.hpp"
#include "bplbm/core/units.hpp"
#include "bplbm/dem/dem_system.hpp"
#include "bplbm/dem/particle_exchange.hpp"
#include "bplbm/io/array_group.hpp"
#include "bplbm/io/checkpoint.hpp"
#include "bplbm/io/summary.hpp"
#include "bplbm/io/xdmf.hpp"
#include "bplbm/lbm/fluid.hpp"
#include "bplbm/run/particle_output.hpp"

namespace bplbm::run {

/// The outcome of a check: `failure` empty when the state is sound; else the message, and whether the
/// state is numerically unstable (exit 3) or broke an invariant (exit 1).
struct CheckResult {
  std::string failure;
  bool unstable = false;
};

/// Collective. The particle-count guard (docs/model.md §8): the particles held (the same on every rank where
/// the DEM is replicated; the owned ones summed over the ranks where it is `decomposed`) plus `removed` (by
/// an outlet) must equal `initial`. Returns the failure (exit 1) naming the step and the counts, or an
/// empty result.
CheckResult particle_count_check(const dem::DemSystem& system, MPI_Comm comm, std::size_t initial,
                                 std::int64_t removed, std::int64_t step, bool decomposed = false);

class Monitor {
 public:
  virtual ~Monitor() = default;
  virtual MPI_Comm comm() const = 0;
  /// Time [s] reached after `step` steps.
  virtual double time_s(std::int64_t step) const = 0;
  /// Lattice size for the checkpoint header (0 x 0 without a lattice).
  virtual std::pair<std::int64_t, std::int64_t> lattice() const = 0;
  /// series.csv columns after step and time_s, and their values at the last check.
  virtual std::vector<std::string> columns() const = 0;
  virtual std::vector<double> values() const = 0;
  /// Collective: the stability guard and invariants at `step`.
  virtual CheckResult check(std::int64_t step) = 0;
  /// Collective: the output of `step`; `failed`: the last state of a failed run (`unstable` if the guard
  /// fired), written for inspection.
  virtual void write(std::int64_t step, bool failed, bool unstable) = 0;
  /// Collective. After every check's series row; before the loop; after the loop.
  virtual void after_check() {}
  virtual void begin() {}
  virtual void finish() {}
  /// Collective: writes a checkpoint of the monitored state and `groups` to `path`.
  virtual void write_checkpoint(const std::string& path, const io::CheckpointHeader& header,
                                const std::vector<std::pair<std::string, io::ArrayGroup>>& groups) = 0;
  /// Collective. validate_restart: the checkpoint fits (before anything is read); read_restart: loads the
  /// monitored state; restarted: after every scene state part is loaded.
  virtual void validate_restart(const std::string& /*path*/, const io::CheckpointHeader& /*header*/) {}
  virtual void read_restart(const std::string& path, const io::CheckpointHeader& header) = 0;
  virtual void restarted() {}
  /// Progress line pieces: the speed over `steps` steps in `seconds`, and the state after the ETA.
  virtual std::string rate(double seconds, std::int64_t steps) const = 0;
  virtual std::string state_text() const = 0;
  /// Rank 0: the monitor's keys of summary.json; `compute_s`: the loop without its output.
  virtual void summarise(io::Summary& summary, double compute_s, std::int64_t steps) const = 0;
};

/// The lattice of a fluid or coupled scene: mass drift and max |u| at every check (guard: a non-finite or
/// non-positive density or |u| above the limit, exit 3), fields-STEP.h5 + fields.xmf, populations in the
/// checkpoints.
class FluidMonitor : public Monitor {
 public:
  /// `solid_field`: write the field solid_weight (the scene has solids). Collective (measures the mass).
  FluidMonitor(lbm::Fluid& fluid, const core::Units& units, std::string output_dir, std::string config_text,
               double max_lattice_velocity, bool solid_field);
  MPI_Comm comm() const override { return fluid_.decomposition().comm(); }
  double time_s(std::int64_t step) const override { return static_cast<double>(step) * units_.dt; }
  std::pair<std::int64_t, std::int64_t> lattice() const override;
  std::vector<std::string> columns() const override;
  std::vector<double> values() const override;
  CheckResult check(std::int64_t step) override;
  void write(std::int64_t step, bool failed, bool unstable) override;
  void write_checkpoint(const std::string& path, const io::CheckpointHeader& header,
                        const std::vector<std::pair<std::string, io::ArrayGroup>>& groups) override;
  void validate_restart(const std::string& path, const io::CheckpointHeader& header) override;
  void read_restart(const std::string& path, const io::CheckpointHeader& header) override;
  void restarted() override;
  std::string rate(double seconds, std::int64_t steps) const override;
  std::string state_text() const override;
  void summarise(io::Summary& summary, double compute_s, std::int64_t steps) const override;
  /// A further collective check, run after the lattice's own when that passes (the particle count of a
  /// coupled scene).
  void add_check(std::function<CheckResult(std::int64_t step)> check) { checks_.push_back(std::move(check)); }

 private:
  struct Measure {
    double mass_deviation = 0.0, max_speed = 0.0;
    std::int64_t bad_cell = -1;
    double bad_rho = 0.0, bad_speed = 0.0;
  };
  Measure measure() const;
  double drift() const { return (last_.mass_deviation - initial_deviation_) / initial_mass_; }

  lbm::Fluid& fluid_;
  core::Units units_;
  std::string dir_, config_text_;
  double max_lattice_velocity_;
  bool solid_field_;
  double initial_mass_ = 0.0, initial_deviation_ = 0.0;
  std::optional<std::pair<double, double>> saved_reference_;  // from a checkpoint, until restarted()
  Measure last_;
  bool restarted_ = false;
  std::unique_ptr<io::XdmfSeries> xdmf_;
  std::vector<std::function<CheckResult(std::int64_t)>> checks_;
};

/// summary.json's "dem_parallel" ("replicated" where `exchange` is null, else "decomposed") and, decomposed,
/// rank 0's share of the particle exchange (docs/model.md §9): dem_exchange_s, _rebuilds, _migrated,
/// _neighbours, _messages_per_dem_step and _bytes_per_dem_step. DEM-only and coupled scenes alike.
void summarise_dem_parallel(const dem::ParticleExchange* exchange, io::Summary& summary);

/// The particles of a DEM-only scene: particle count (exit 1 if it changes), non-finite state and largest
/// overlap (exit 3), particles-STEP.h5 + particles.xmf and bond_breaks.csv, the DEM state in the checkpoints
/// (group "dem"). The DEM is replicated on every rank, or spread by `exchange` (dem/particle_exchange.hpp):
/// then every check, output and checkpoint gathers the whole state on rank 0 first (dem::gather_state), so
/// that series, files and checkpoints are those of a one-rank run, and a restart reads the checkpoint on
/// every rank and spreads it again (on any rank count).
class DemMonitor : public Monitor {
 public:
  DemMonitor(dem::DemSystem& system, MPI_Comm comm, double dt, std::string output_dir,
             std::string config_text, double max_overlap_ratio,
             std::shared_ptr<dem::ParticleExchange> exchange = nullptr);
  MPI_Comm comm() const override { return comm_; }
  double time_s(std::int64_t) const override { return system_.time(); }
  std::pair<std::int64_t, std::int64_t> lattice() const override { return {0, 0}; }
  std::vector<std::string> columns() const override;
  std::vector<double> values() const override;
  CheckResult check(std::int64_t step) override;
  void write(std::int64_t step, bool failed, bool unstable) override;
  void after_check() override { output_.write_breaks(view()); }
  void begin() override;
  void finish() override;
  void write_checkpoint(const std::string& path, const io::CheckpointHeader& header,
                        const std::vector<std::pair<std::string, io::ArrayGroup>>& groups) override;
  void read_restart(const std::string& path, const io::CheckpointHeader& header) override;
  std::string rate(double seconds, std::int64_t steps) const override;
  std::string state_text() const override;
  void summarise(io::Summary& summary, double compute_s, std::int64_t steps) const override;

 private:
  /// What outputs and series are made of: the system, or (decomposed, on rank 0) its gathered state.
  const dem::DemSystem& view() const { return view_ ? *view_ : system_; }
  /// Collective where decomposed: gathers the whole state into view_ on rank 0.
  void gather();

  dem::DemSystem& system_;
  std::shared_ptr<dem::ParticleExchange> exchange_;
  std::unique_ptr<dem::DemSystem> view_;
  MPI_Comm comm_;
  double dt_;
  std::string dir_, config_text_;
  double max_overlap_ratio_;
  std::size_t initial_particles_ = 0, initial_bonds_ = 0;
  double last_max_overlap_ = 0.0;
  ParticleOutput output_;
};

}  // namespace bplbm::run

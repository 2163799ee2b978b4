// The pieces a run is made of: named, timed stages of the time step, the state a scene adds to every
// checkpoint, and the scene's analysis. Scenes fill these; run::time_step() puts the stages in order and
// run::TimeLoop runs them (STYLE.md: "a time step is an ordered list of small named pieces").
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "bplbm/io/array_group.hpp"
#include "bplbm/io/summary.hpp"

namespace bplbm::run {

/// `step` is the step being computed (1 for the first step of a run from t = 0) and `time_s` = step x dt,
/// the time it reaches.
using StageFn = std::function<void(std::int64_t step, double time_s)>;

/// One named piece of a time step (or of an output, or of a restart), timed under its name.
struct Stage {
  enum class Kind {
    kCompute,   // local work without communication: counts as this rank's work in the load imbalance
    kExchange,  // communicates with other ranks (waits for them)
    kOther,     // bookkeeping
  };
  std::string name;
  Kind kind = Kind::kOther;
  StageFn run;  // empty: the stage is absent
  explicit operator bool() const { return static_cast<bool>(run); }
};

/// State a scene adds to every checkpoint (the DEM, a running analysis) as HDF5 group `name`: `save` is
/// called on every rank at a checkpoint (rank 0's copy is written), `load` on every rank at a restart with
/// the group read back. `load` throws std::invalid_argument for an inconsistent group.
struct StatePart {
  std::string name;
  std::function<io::ArrayGroup()> save;
  std::function<void(const io::ArrayGroup&)> load;
};

/// A scene's own results, one interface for every analysis: extra series.csv columns at every check, the
/// scene's keys in summary.json at the end, a tracking stage at the end of every step (peaks, erosion) and
/// the running values it keeps in checkpoints. at_check and at_end are collective.
struct Analysis {
  std::vector<std::string> series_columns;
  std::function<std::vector<double>(double time_s)> at_check;  // one value per column
  std::function<void(double time_s, io::Summary&)> at_end;
  Stage track;  // the last stage of every step when set
  std::vector<StatePart> state;
  /// The steps of the scene's whole schedule when a run may cover only part of it (0: none): the time loop
  /// then prints and records the whole schedule's projected wall time at this run's speed.
  std::int64_t planned_steps = 0;
};

}  // namespace bplbm::run

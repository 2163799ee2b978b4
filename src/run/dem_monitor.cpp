#include <limits>
#include <stdexcept>

#include "bplbm/core/log.hpp"
#include "bplbm/run/dem_state_io.hpp"
#include "bplbm/run/monitor.hpp"

namespace bplbm::run {

DemMonitor::DemMonitor(dem::DemSystem& system, MPI_Comm comm, double dt, std::string output_dir,
                       std::string config_text, double max_overlap_ratio,
                       std::shared_ptr<dem::ParticleExchange> exchange)
    : system_(system),
      exchange_(std::move(exchange)),
      comm_(comm),
      dt_(dt),
      dir_(std::move(output_dir)),
      config_text_(std::move(config_text)),
      max_overlap_ratio_(max_overlap_ratio),
      initial_particles_(system.particles().size()),
      initial_bonds_(system.bonds().size()),
      output_(dir_, comm_) {}

std::vector<std::string> DemMonitor::columns() const {
  return {
      "particles",        "bonds", "broken_bonds", "active_contacts", "kinetic_energy_j", "elastic_energy_j",
      "max_overlap_ratio"};
}

std::vector<double> DemMonitor::values() const {
  const dem::Energy e = view().energy();
  return {static_cast<double>(view().particles().size()),
          static_cast<double>(view().bonds().size()),
          static_cast<double>(view().bond_breaks().size()),
          static_cast<double>(view().active_contacts()),
          e.kinetic(),
          e.elastic(),
          last_max_overlap_};
}

CheckResult particle_count_check(const dem::DemSystem& system, MPI_Comm comm, std::size_t initial,
                                 std::int64_t removed, std::int64_t step, bool decomposed) {
  const dem::ParticleStore& p = system.particles();
  long long held = 0;
  for (std::size_t i = 0; i < p.size(); ++i) held += p.is_ghost(i) ? 0 : 1;
  if (decomposed) MPI_Allreduce(MPI_IN_PLACE, &held, 1, MPI_LONG_LONG, MPI_SUM, comm);
  // Largest and (negated) smallest over the ranks: equal where every rank holds the same count.
  long long count[2] = {held, -held};
  MPI_Allreduce(MPI_IN_PLACE, count, 2, MPI_LONG_LONG, MPI_MAX, comm);
  if (count[0] == -count[1] && count[0] + removed == static_cast<long long>(initial)) return {};
  return {core::format(
              "particle count changed at step %lld: %lld .. %lld particles on the ranks + %lld removed "
              "by the outlet, %zu at the start (no particle may vanish)",
              static_cast<long long>(step), -count[1], count[0], static_cast<long long>(removed), initial),
          false};
}

void DemMonitor::gather() {
  if (!exchange_) return;
  view_ = dem::gather_system(system_, comm_);
}

CheckResult DemMonitor::check(std::int64_t step) {
  gather();
  // Particle count: as at the start (DEM-only scenes have no outlet).
  CheckResult counted =
      particle_count_check(system_, comm_, initial_particles_, 0, step, exchange_ != nullptr);
  // Stability guard: first non-finite particle by id, largest overlap.
  const std::int64_t first = system_.first_nonfinite_particle();
  long long bad = first < 0 ? std::numeric_limits<long long>::max() : static_cast<long long>(first);
  MPI_Allreduce(MPI_IN_PLACE, &bad, 1, MPI_LONG_LONG, MPI_MIN, comm_);
  double overlap = system_.max_relative_overlap();
  MPI_Allreduce(MPI_IN_PLACE, &overlap, 1, MPI_DOUBLE, MPI_MAX, comm_);
  last_max_overlap_ = overlap;
  if (!counted.failure.empty()) return counted;
  if (bad != std::numeric_limits<long long>::max()) {
    return {core::format("numerical instability at step %lld (t = %.6g s): particle %lld has a non-finite "
                         "position or velocity",
                         static_cast<long long>(step), system_.time(), bad),
            true};
  }
  if (!(overlap <= max_overlap_ratio_)) {
    return {
        core::format("numerical instability at step %lld (t = %.6g s): an overlap reaches %.3g of the "
                     "smaller radius (limit dem.max_overlap = %.3g); reduce dem.time_step_safety or the load",
                     static_cast<long long>(step), system_.time(), overlap, max_overlap_ratio_),
        true};
  }
  return {};
}

void DemMonitor::write(std::int64_t step, bool failed, bool unstable) {
  gather();
  if (!failed || unstable) output_.write(view(), step, system_.time());
  if (failed) output_.write_breaks(view());
}

void DemMonitor::begin() {
  gather();
  output_.write_breaks(view());  // header only, so the file exists even without breaks
}

void DemMonitor::finish() {
  gather();
  output_.write_breaks(view());
}

void DemMonitor::write_checkpoint(const std::string& path, const io::CheckpointHeader& header,
                                  const std::vector<std::pair<std::string, io::ArrayGroup>>& groups) {
  // Every rank holds the same state (or rank 0 the gathered one); rank 0 writes it and tells the others how
  // it went.
  gather();
  std::string message;
  if (core::is_root()) {
    try {
      const dem::DemState state = view_ ? view_->state() : system_.state();
      std::vector<std::pair<std::string, io::ArrayGroup>> all = {{"dem", dem_state_group(state)}};
      all.insert(all.end(), groups.begin(), groups.end());
      io::write_replicated_checkpoint(path, header, all);
    } catch (const core::IoError& e) {
      message = e.what();
    }
  }
  io::share_root_outcome(comm_, std::move(message));
}

void DemMonitor::read_restart(const std::string& path, const io::CheckpointHeader& header) {
  const io::ArrayGroup group = io::read_array_group(path, "dem");  // every rank reads it
  try {
    system_.restore(dem_state_from_group(group));
  } catch (const std::invalid_argument& e) {
    throw core::IoError(group.where + ": " + e.what());
  }
  if (system_.step_count() != header.step)
    throw core::IoError(group.where + ": DEM step differs from the checkpoint's step attribute");
  if (exchange_) exchange_->distribute(system_, true);
  output_.continue_after_restart(system_.time());
}

std::string DemMonitor::rate(double seconds, std::int64_t steps) const {
  const double n = static_cast<double>(view().particles().size());
  const double done = static_cast<double>(steps);
  return core::format("%.1f ns/particle-step", done > 0.0 && n > 0.0 ? seconds / (done * n) * 1e9 : 0.0);
}

std::string DemMonitor::state_text() const {
  return core::format("broken bonds %zu  max overlap %.3g r", view().bond_breaks().size(), last_max_overlap_);
}

void DemMonitor::summarise(io::Summary& summary, double compute_s, std::int64_t steps) const {
  const dem::ParticleStore& p = view().particles();
  std::size_t tension = 0;
  for (const dem::BondBreak& b : view().bond_breaks())
    tension += b.mode == dem::BondBreakMode::kTension ? 1 : 0;
  summary.set("scene_type", "dem");
  summary.set("cells", std::int64_t{0});
  summary.set("particles", p.size());
  summary.set("dt_s", dt_);
  summary.set("mlups", 0.0);
  summary.set("mass_drift", 0.0);
  summary.set("ns_per_particle_step",
              steps > 0 && !p.id.empty()
                  ? compute_s / (static_cast<double>(steps) * static_cast<double>(p.size())) * 1e9
                  : 0.0);
  summary.set("bonds_initial", initial_bonds_);
  summary.set("bonds", view().bonds().size());
  summary.set("broken_bonds", view().bond_breaks().size());
  summary.set("broken_bonds_tension", tension);
  summary.set("broken_bonds_shear", view().bond_breaks().size() - tension);
  summary.set("active_contacts", view().active_contacts());
  summary.set("max_overlap_ratio", last_max_overlap_);
  summary.set("kinetic_energy_j", view().energy().kinetic());
  summarise_dem_parallel(exchange_.get(), summary);
}

void summarise_dem_parallel(const dem::ParticleExchange* exchange, io::Summary& summary) {
  summary.set("dem_parallel", exchange ? "decomposed" : "replicated");
  if (!exchange) return;
  const dem::ExchangeStats& x = exchange->stats();  // update() runs once per DEM step
  const double per_step = x.updates > 0 ? 1.0 / static_cast<double>(x.updates) : 0.0;
  summary.set("dem_exchange_s", x.seconds);
  summary.set("dem_exchange_rebuilds", x.reneighbours);
  summary.set("dem_exchange_migrated", x.migrated);
  summary.set("dem_exchange_neighbours", exchange->neighbours().size());
  summary.set("dem_exchange_messages_per_dem_step", static_cast<double>(x.messages) * per_step);
  summary.set("dem_exchange_bytes_per_dem_step", static_cast<double>(x.bytes) * per_step);
}

}  // namespace bplbm::run

#include "bplbm/run/simulation.hpp"

#include <mpi.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"
#include "bplbm/io/checkpoint.hpp"
#include "bplbm/io/field_file.hpp"

namespace bplbm::run {
namespace {

io::Box io_box(const lbm::Fluid& fluid) {
  const auto& d = fluid.decomposition();
  const auto& b = d.box();
  return io::Box{d.nx(), d.ny(), b.xs, b.ys, b.xm, b.ym};
}

const std::vector<std::string> kSeriesColumns = {"step", "time_s", "mass_drift", "max_speed_m_s",
                                                 "max_speed_lattice"};

}  // namespace

Simulation::Simulation(lbm::Fluid& fluid, const core::Units& units, RunSettings settings, Analysis analysis,
                       std::vector<StepStage> stages, std::vector<StatePart> state)
    : fluid_(fluid),
      units_(units),
      settings_(std::move(settings)),
      analysis_(std::move(analysis)),
      stages_(std::move(stages)),
      state_(std::move(state)) {
  program_start_ = MPI_Wtime();
  stage_halo_ = timers_.stage("halo");
  stage_boundary_ = timers_.stage("boundary");
  stage_collide_ = timers_.stage("collide_stream");
  stage_check_ = timers_.stage("check");
  stage_io_ = timers_.stage("io");
  for (const StepStage& s : stages_) stage_ids_.push_back(timers_.stage(s.name));
  const Check c = check();
  initial_mass_ = c.mass;
  initial_deviation_ = c.mass_deviation;
  last_drift_ = 0.0;
  last_max_speed_ = c.max_speed;
}

void Simulation::restart_from(const std::string& path, const io::CheckpointHeader& header) {
  if (header.nx != fluid_.decomposition().nx() || header.ny != fluid_.decomposition().ny()) {
    throw core::InputError(
        core::format("%s: checkpoint lattice is %lld x %lld but the input asks for %lld x %lld", path.c_str(),
                     static_cast<long long>(header.nx), static_cast<long long>(header.ny),
                     static_cast<long long>(fluid_.decomposition().nx()),
                     static_cast<long long>(fluid_.decomposition().ny())));
  }
  if (header.step > settings_.end_step) {
    throw core::InputError(core::format("%s: checkpoint is at step %lld, beyond run.steps = %lld",
                                        path.c_str(), static_cast<long long>(header.step),
                                        static_cast<long long>(settings_.end_step)));
  }
  const lbm::LocalGrid& g = fluid_.grid();
  const lbm::Planes& p = fluid_.current();
  std::array<io::LocalFieldMut, 9> fields;
  for (int k = 0; k < 9; ++k) fields[k] = io::LocalFieldMut{p[k] + g.index(0, 0), g.stride};
  io::read_checkpoint_populations(fluid_.decomposition().comm(), path, io_box(fluid_), fields);
  for (const StatePart& part : state_) {
    // Every rank reads the same group, so a failure is the same on every rank.
    const io::ArrayGroup group = io::read_array_group(path, part.name);
    try {
      part.load(group);
    } catch (const std::invalid_argument& e) {
      throw core::IoError(group.where + ": " + e.what());
    }
  }
  step_ = start_step_ = header.step;
  restarted_ = true;
  run_stages(StepStage::When::kAfterRestart, step_);
  const Check c = check();  // mass drift is measured from the restart
  initial_mass_ = c.mass;
  initial_deviation_ = c.mass_deviation;
  core::print_root(core::format("restarted from %s at step %lld (t = %.6g s)", path.c_str(),
                                static_cast<long long>(step_), time_s()));
}

Simulation::Check Simulation::check() {
  core::ScopedStage timed(timers_, stage_check_);
  const lbm::FieldStats s = fluid_.stats(settings_.max_lattice_velocity);
  const MPI_Comm comm = fluid_.decomposition().comm();
  Check c;
  double deviation = 0.0;
  MPI_Allreduce(&s.mass_deviation, &deviation, 1, MPI_DOUBLE, MPI_SUM, comm);
  c.mass = static_cast<double>(fluid_.decomposition().nx() * fluid_.decomposition().ny()) + deviation;
  c.mass_deviation = deviation;
  double local_max[2] = {s.max_speed, MPI_Wtime() - program_start_};
  double global_max[2];
  MPI_Allreduce(local_max, global_max, 2, MPI_DOUBLE, MPI_MAX, comm);
  c.max_speed = global_max[0];
  c.elapsed = global_max[1];
  const std::int64_t mine = s.bad_cell < 0 ? std::numeric_limits<std::int64_t>::max() : s.bad_cell;
  std::int64_t first = 0;
  MPI_Allreduce(&mine, &first, 1, MPI_INT64_T, MPI_MIN, comm);
  if (first != std::numeric_limits<std::int64_t>::max()) {
    c.bad_cell = first;
    double vals[2] = {mine == first ? s.bad_rho : 0.0, mine == first ? s.bad_speed : 0.0};
    double sum[2];
    MPI_Allreduce(vals, sum, 2, MPI_DOUBLE, MPI_SUM, comm);
    c.bad_rho = sum[0];
    c.bad_speed = sum[1];
  }
  return c;
}

double Simulation::drift(const Check& c) const {
  return (c.mass_deviation - initial_deviation_) / initial_mass_;
}

void Simulation::progress(const Check& c, bool force) {
  if (!force && c.elapsed - last_progress_ < settings_.progress_interval_s) return;
  last_progress_ = c.elapsed;
  const double loop = MPI_Wtime() - loop_start_;
  const double done = static_cast<double>(step_ - start_step_);
  const double cells = static_cast<double>(fluid_.decomposition().nx() * fluid_.decomposition().ny());
  const double mlups = loop > 0.0 ? cells * done / loop / 1e6 : 0.0;
  const double left = static_cast<double>(settings_.end_step - step_);
  const double eta = done > 0.0 ? loop / done * left : 0.0;
  const double percent =
      settings_.end_step > 0 ? 100.0 * static_cast<double>(step_) / settings_.end_step : 100.0;
  core::print_root(
      core::format("step %lld/%lld  t = %.6g s  %5.1f %%  %.1f MLUPS  ETA %.0f s  max|u| = %.4g (lattice)"
                   "  mass drift = %.3g",
                   static_cast<long long>(step_), static_cast<long long>(settings_.end_step), time_s(),
                   percent, mlups, eta, c.max_speed, drift(c)));
}

void Simulation::run_stages(StepStage::When when, std::int64_t step) {
  for (std::size_t k = 0; k < stages_.size(); ++k) {
    if (stages_[k].when != when) continue;
    core::ScopedStage t(timers_, stage_ids_[k]);
    stages_[k].run(step, static_cast<double>(step) * units_.dt);
  }
}

void Simulation::write_fields(bool unstable) {
  core::ScopedStage timed(timers_, stage_io_);
  const lbm::Fluid& f = fluid_;
  const auto& b = f.decomposition().box();
  const std::size_t n = static_cast<std::size_t>(b.xm * b.ym);
  std::vector<double> density(n), pressure(n), ux(n), uy(n);
  std::vector<std::int32_t> type(n), finite(unstable ? n : 0);
  const bool has_solids = settings_.solid_field;
  std::vector<double> solid(has_solids ? n : 0, 0.0);  // sum of the solid weights B per cell
  if (has_solids) {
    if (f.solid_field() != nullptr)
      for (std::int64_t j = 0; j < b.ym; ++j)
        for (std::int64_t i = 0; i < b.xm; ++i)
          solid[static_cast<std::size_t>(j * b.xm + i)] = f.solid_weight(i, j);
    for (const lbm::SolidCell& sc : f.solid_cells()) {
      const std::int64_t i = f.grid().column(sc.cell), j = f.grid().row(sc.cell);
      double w = 0.0;
      for (int s = 0; s < sc.slots; ++s) w += sc.slot[s].weight;
      solid[static_cast<std::size_t>(j * b.xm + i)] = w;
    }
  }
  for (std::int64_t j = 0; j < b.ym; ++j) {
    for (std::int64_t i = 0; i < b.xm; ++i) {
      const std::size_t c = static_cast<std::size_t>(j * b.xm + i);
      lbm::Moments m = f.moments(i, j);
      if (unstable) {
        const bool ok = std::isfinite(m.rho) && std::isfinite(m.ux) && std::isfinite(m.uy);
        finite[c] = ok ? 1 : 0;
        if (!ok) m = lbm::Moments{0.0, 0.0, 0.0};
      }
      density[c] = m.rho * units_.rho;
      pressure[c] = units_.gauge_pressure_from_density(m.rho);
      ux[c] = units_.velocity_to_si(m.ux);
      uy[c] = units_.velocity_to_si(m.uy);
      type[c] = f.boundaries().cell_type(i, j);
    }
  }
  const std::string name = core::format("fields-%08lld.h5", static_cast<long long>(step_));
  const std::string path = settings_.output_dir + "/" + name;
  {
    io::FieldFile file = io::FieldFile::create(f.decomposition().comm(), path, io_box(f));
    const std::ptrdiff_t s = b.xm;
    file.write_scalar("density", io::LocalField{density.data(), s});
    file.write_scalar("pressure", io::LocalField{pressure.data(), s});
    file.write_vector2("velocity", io::LocalField{ux.data(), s}, io::LocalField{uy.data(), s});
    file.write_int32("cell_type", type.data(), s);
    if (has_solids) {
      file.write_scalar("solid_weight", io::LocalField{solid.data(), s});
      file.set_attribute("solid_weight", "meaning",
                         "sum of the solid weights B of the cell (coupling.weighting)");
    }
    if (unstable) {
      file.write_int32("finite", finite.data(), s);
      file.set_attribute("finite", "meaning",
                         "0 where the state is NaN or Inf (written as 0 in the other fields)");
    }
    file.set_attribute("density", "unit", "kg/m^3");
    file.set_attribute("pressure", "unit", "Pa (gauge)");
    file.set_attribute("velocity", "unit", "m/s");
    file.set_attribute("cell_type", "meaning",
                       "0 fluid, 1 next to a wall, 2 pressure node, 3 velocity node, 4 outflow");
    file.set_attribute("/", "step", step_);
    file.set_attribute("/", "time_s", time_s());
    file.set_attribute("/", "h_m", units_.h);
    file.set_attribute("/", "dt_s", units_.dt);
    file.set_attribute("/", "config", settings_.config_text);
    file.close();
  }
  if (core::is_root()) {
    if (!xdmf_) {
      xdmf_ = std::make_unique<io::XdmfSeries>(settings_.output_dir + "/fields.xmf", f.decomposition().nx(),
                                               f.decomposition().ny(), units_.h);
      if (restarted_) xdmf_->load_existing(time_s());  // keep the outputs before the restart
    }
    std::vector<io::XdmfField> attributes = {{"density", "density", false},
                                             {"pressure", "pressure", false},
                                             {"velocity", "velocity", true},
                                             {"cell_type", "cell_type", false, true}};
    if (has_solids) attributes.push_back({"solid_weight", "solid_weight", false});
    if (unstable) attributes.push_back({"finite", "finite", false, true});
    xdmf_->add(time_s(), name, attributes);
  }
  run_stages(StepStage::When::kAtOutput, step_);
  last_field_step_ = step_;
}

void Simulation::write_checkpoint() {
  core::ScopedStage timed(timers_, stage_io_);
  const lbm::LocalGrid& g = fluid_.grid();
  const lbm::Planes& p = fluid_.current();
  std::array<io::LocalField, 9> fields;
  for (int k = 0; k < 9; ++k) fields[k] = io::LocalField{p[k] + g.index(0, 0), g.stride};
  const io::CheckpointHeader header{step_, time_s(), settings_.config_text, fluid_.decomposition().nx(),
                                    fluid_.decomposition().ny()};
  const std::string path = io::checkpoint_path(settings_.output_dir, step_);
  std::vector<std::pair<std::string, io::ArrayGroup>> groups;
  for (const StatePart& part : state_) groups.emplace_back(part.name, part.save());
  io::write_checkpoint(fluid_.decomposition().comm(), path, io_box(fluid_), header, fields, groups);
}

void Simulation::run() {
  if (core::is_root()) {
    const std::string path = settings_.output_dir + "/series.csv";
    std::vector<std::string> columns = kSeriesColumns;
    columns.insert(columns.end(), analysis_.series_columns.begin(), analysis_.series_columns.end());
    if (restarted_) {
      series_.open_append(path, columns, static_cast<double>(step_));
    } else {
      series_.open(path, columns);
    }
  }
  if (settings_.output_interval > 0 && !restarted_) write_fields();
  loop_start_ = MPI_Wtime();
  const double io_before_loop = timers_.seconds(stage_io_);
  while (step_ < settings_.end_step) {
    run_stages(StepStage::When::kBeforeStep, step_ + 1);
    {
      core::ScopedStage t(timers_, stage_halo_);
      fluid_.exchange_halo();
    }
    {
      core::ScopedStage t(timers_, stage_boundary_);
      fluid_.fill_boundaries();
    }
    {
      core::ScopedStage t(timers_, stage_collide_);
      fluid_.stream_collide();
    }
    ++step_;
    run_stages(StepStage::When::kAfterStep, step_);
    const bool last = step_ == settings_.end_step;
    const bool fields_now = (settings_.output_interval > 0 && step_ % settings_.output_interval == 0) ||
                            (last && settings_.write_final);
    const bool checkpoint_now =
        settings_.checkpoint_interval > 0 && step_ % settings_.checkpoint_interval == 0;
    const bool check_step = step_ % settings_.check_interval == 0 || last;
    // Every output is checked first, so that no unstable state is written as a regular output.
    if (check_step || fields_now || checkpoint_now) {
      const Check c = check();
      if (check_step) {
        last_drift_ = drift(c);
        last_max_speed_ = c.max_speed;
        std::vector<double> extra;
        if (analysis_.at_check) extra = analysis_.at_check(fluid_, time_s());  // collective
        if (core::is_root()) {
          std::vector<double> row = {static_cast<double>(step_), time_s(), drift(c),
                                     units_.velocity_to_si(c.max_speed), c.max_speed};
          row.insert(row.end(), extra.begin(), extra.end());
          series_.row(row);
        }
      }
      if (c.bad_cell >= 0) {
        const std::int64_t nx = fluid_.decomposition().nx();
        const std::string msg = core::format(
            "numerical instability at step %lld (t = %.6g s): cell (%lld, %lld) has density %.6g and |u| = "
            "%.6g "
            "(lattice; limit run.max_lattice_velocity = %.3g)",
            static_cast<long long>(step_), time_s(), static_cast<long long>(c.bad_cell % nx),
            static_cast<long long>(c.bad_cell / nx), c.bad_rho * units_.rho, c.bad_speed,
            settings_.max_lattice_velocity);
        loop_seconds_ = MPI_Wtime() - loop_start_;
        loop_io_seconds_ = timers_.seconds(stage_io_) - io_before_loop;
        write_fields(true);
        write_summary("unstable", static_cast<int>(core::ExitCode::kUnstable), msg);
        throw core::UnstableError(msg);
      }
      if (check_step) progress(c, false);
    }
    if (settings_.output_interval > 0 && step_ % settings_.output_interval == 0) write_fields();
    if (checkpoint_now) write_checkpoint();
  }
  loop_seconds_ = MPI_Wtime() - loop_start_;
  loop_io_seconds_ = timers_.seconds(stage_io_) - io_before_loop;
  if (settings_.write_final && last_field_step_ != step_) write_fields();
  Check final_check = check();
  progress(final_check, true);
  if (analysis_.at_end) analysis_.at_end(fluid_, time_s(), summary_);
  write_summary("ok", 0, "done");
}

void Simulation::write_summary(const std::string& status, int exit_code, const std::string& message) {
  const MPI_Comm comm = fluid_.decomposition().comm();
  const std::vector<double> stage = timers_.max_over(comm);
  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  // Load balance (SPEC §8): the work of this rank is the time of its local compute stages (no
  // communication inside): collide_stream, boundary and the coverage of moving solids.
  double work = 0.0;
  for (std::size_t s = 0; s < timers_.names().size(); ++s) {
    const std::string& n = timers_.names()[s];
    if (n == "collide_stream" || n == "boundary" || n == "coupling_cover" || n == "coupling")
      work += timers_.seconds(static_cast<int>(s));
  }
  double work_max = 0.0, work_sum = 0.0;
  MPI_Allreduce(&work, &work_max, 1, MPI_DOUBLE, MPI_MAX, comm);
  MPI_Allreduce(&work, &work_sum, 1, MPI_DOUBLE, MPI_SUM, comm);
  if (!core::is_root()) return;
  summary_.set("work_max_s", work_max);
  summary_.set("work_mean_s", work_sum / ranks);
  summary_.set("load_imbalance", work_sum > 0.0 ? work_max / (work_sum / ranks) : 1.0);
  const auto& d = fluid_.decomposition();
  const std::int64_t cells = d.nx() * d.ny();
  const std::int64_t steps = step_ - start_step_;
  // MLUPS of the time loop without its output (the io time inside the loop on this rank: the first and the
  // final fields, written before and after it, are not part of it).
  const double compute_s = loop_seconds_ - loop_io_seconds_;
  summary_.set("status", status);
  summary_.set("exit_code", static_cast<std::int64_t>(exit_code));
  summary_.set("message", message);
  summary_.set("ranks", static_cast<std::int64_t>(ranks));
  summary_.set("process_grid", core::format("%d x %d", d.procs_x(), d.procs_y()));
  summary_.set("cells", cells);
  summary_.set("steps", steps);
  summary_.set("final_step", step_);
  summary_.set("time_s", time_s());
  summary_.set("wall_s", MPI_Wtime() - program_start_);
  summary_.set("loop_s", loop_seconds_);
  summary_.set("mlups", compute_s > 0.0
                            ? static_cast<double>(cells) * static_cast<double>(steps) / compute_s / 1e6
                            : 0.0);
  summary_.set("mass_drift", last_drift_);
  summary_.set("max_speed_m_s", units_.velocity_to_si(last_max_speed_));
  summary_.set("halo_bytes_per_step_rank0", static_cast<std::int64_t>(fluid_.halo_bytes()));
  for (std::size_t s = 0; s < stage.size(); ++s) summary_.set("time_" + timers_.names()[s] + "_s", stage[s]);
  summary_.write(settings_.output_dir + "/summary.json");
}

}  // namespace bplbm::run

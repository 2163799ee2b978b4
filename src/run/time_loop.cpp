#include "bplbm/run/time_loop.hpp"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"
#include "bplbm/core/memory.hpp"
#include "bplbm/core/stop_request.hpp"
#include "bplbm/io/root_write.hpp"

namespace bplbm::run {

TimeLoop::TimeLoop(Monitor& monitor, LoopSettings settings, Plan plan)
    : monitor_(monitor), settings_(std::move(settings)), plan_(std::move(plan)) {
  program_start_ = settings_.program_start.value_or(MPI_Wtime());
  for (const Stage& s : plan_.step) step_ids_.push_back(timers_.stage(s.name));
  stage_check_ = timers_.stage("check");
  stage_io_ = timers_.stage("io");
  for (const Stage& s : plan_.at_output) output_ids_.push_back(timers_.stage(s.name));
  for (const Stage& s : plan_.after_restart) restart_ids_.push_back(timers_.stage(s.name));
  if (settings_.timer_sync) stage_sync_ = timers_.stage("sync");
}

void TimeLoop::print_stages() const {
  auto list = [](const std::vector<Stage>& stages) {
    std::string text;
    for (const Stage& s : stages) text += (text.empty() ? "" : ", ") + s.name;
    return text.empty() ? std::string("none") : text;
  };
  core::print_root("# time step (stages in order; * = local compute, counted in the load imbalance)");
  for (std::size_t k = 0; k < plan_.step.size(); ++k) {
    const Stage& s = plan_.step[k];
    core::print_root(
        core::format("  %2zu. %s%s", k + 1, s.name.c_str(), s.kind == Stage::Kind::kCompute ? " *" : ""));
  }
  core::print_root("  at every check: check; with every output and checkpoint: io");
  core::print_root("  with every output: " + list(plan_.at_output));
  core::print_root("  after a restart: " + list(plan_.after_restart));
}

void TimeLoop::run_stages(const std::vector<Stage>& stages, const std::vector<int>& ids, std::int64_t step,
                          bool sync) {
  const double t = monitor_.time_s(step);
  sync = sync && stage_sync_ >= 0;
  for (std::size_t k = 0; k < stages.size(); ++k) {
    if (sync) {
      core::ScopedStage waited(timers_, stage_sync_);
      MPI_Barrier(monitor_.comm());
    }
    core::ScopedStage timed(timers_, ids[k]);
    stages[k].run(step, t);
  }
}

void TimeLoop::restart_from(const std::string& path, const io::CheckpointHeader& header) {
  monitor_.validate_restart(path, header);
  if (header.step > settings_.end_step) {
    throw core::InputError(core::format("%s: checkpoint is at step %lld, beyond run.steps = %lld",
                                        path.c_str(), static_cast<long long>(header.step),
                                        static_cast<long long>(settings_.end_step)));
  }
  monitor_.read_restart(path, header);
  for (const StatePart& part : plan_.state) {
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
  run_stages(plan_.after_restart, restart_ids_, step_);
  monitor_.restarted();
  core::print_root(core::format("restarted from %s at step %lld (t = %.6g s)", path.c_str(),
                                static_cast<long long>(step_), monitor_.time_s(step_)));
}

void TimeLoop::write_output(bool failed, bool unstable) {
  {
    core::ScopedStage timed(timers_, stage_io_);
    monitor_.write(step_, failed, unstable);
  }
  run_stages(plan_.at_output, output_ids_, step_);
  last_output_step_ = step_;
}

void TimeLoop::write_checkpoint() {
  core::ScopedStage timed(timers_, stage_io_);
  const auto [nx, ny] = monitor_.lattice();
  const io::CheckpointHeader header{step_, monitor_.time_s(step_), settings_.config_text, nx,
                                    ny,    io::provenance()};
  std::vector<std::pair<std::string, io::ArrayGroup>> groups;
  for (const StatePart& part : plan_.state) groups.emplace_back(part.name, part.save());
  monitor_.write_checkpoint(io::checkpoint_path(settings_.output_dir, step_), header, groups);
  last_checkpoint_wall_ = MPI_Wtime();
  remove_old_checkpoints();
}

void TimeLoop::check_and_record(bool check_step) {
  CheckResult result;
  {
    core::ScopedStage timed(timers_, stage_check_);
    result = monitor_.check(step_);
  }
  if (check_step) {
    // The row of a failing check is written too: the series shows what went wrong.
    std::vector<double> extra;
    if (plan_.analysis.at_check) extra = plan_.analysis.at_check(monitor_.time_s(step_));  // collective
    io::on_root(monitor_.comm(), [&] {  // every rank learns whether the row was written
      std::vector<double> row = {static_cast<double>(step_), monitor_.time_s(step_)};
      const std::vector<double> own = monitor_.values();
      row.insert(row.end(), own.begin(), own.end());
      row.insert(row.end(), extra.begin(), extra.end());
      series_.row(row);
    });
  }
  if (!result.failure.empty()) {
    stop_loop_clock();
    write_output(true, result.unstable);
    if (result.unstable) {
      write_summary("unstable", static_cast<int>(core::ExitCode::kUnstable), result.failure);
      throw core::UnstableError(result.failure);
    }
    write_summary("error", static_cast<int>(core::ExitCode::kOther), result.failure);
    throw core::Error(core::ExitCode::kOther, result.failure);
  }
  if (check_step) {
    monitor_.after_check();
    progress(false);
  }
}

void TimeLoop::progress(bool force) {
  double elapsed = MPI_Wtime() - program_start_;
  MPI_Allreduce(MPI_IN_PLACE, &elapsed, 1, MPI_DOUBLE, MPI_MAX, monitor_.comm());
  if (!force && elapsed - last_progress_ < settings_.progress_interval_s) return;
  last_progress_ = elapsed;
  const double loop = MPI_Wtime() - loop_start_;
  const std::int64_t done = step_ - start_step_;
  const double left = static_cast<double>(settings_.end_step - step_);
  const double eta = done > 0 ? loop / static_cast<double>(done) * left : 0.0;
  const double percent = settings_.end_step > 0
                             ? 100.0 * static_cast<double>(step_) / static_cast<double>(settings_.end_step)
                             : 100.0;
  core::print_root(core::format("step %lld/%lld  t = %.6g s  %5.1f %%  %s  ETA %.0f s  %s",
                                static_cast<long long>(step_), static_cast<long long>(settings_.end_step),
                                monitor_.time_s(step_), percent, monitor_.rate(loop, done).c_str(), eta,
                                monitor_.state_text().c_str()));
}

void TimeLoop::run() {
  io::on_root(monitor_.comm(), [&] {
    const std::string path = settings_.output_dir + "/series.csv";
    std::vector<std::string> columns = {"step", "time_s"};
    const std::vector<std::string> own = monitor_.columns();
    columns.insert(columns.end(), own.begin(), own.end());
    columns.insert(columns.end(), plan_.analysis.series_columns.begin(), plan_.analysis.series_columns.end());
    if (restarted_) {
      series_.open_append(path, columns, static_cast<double>(step_));
    } else {
      series_.open(path, columns);
    }
  });
  monitor_.begin();
  const std::int64_t poll_interval = stop_poll_interval();
  if (settings_.output_interval > 0 && !restarted_) write_output();
  loop_start_ = last_checkpoint_wall_ = MPI_Wtime();
  io_before_loop_ = timers_.seconds(stage_io_);
  while (step_ < settings_.end_step) {
    try {
      run_stages(plan_.step, step_ids_, step_ + 1, true);
    } catch (const core::Error& e) {
      // An instability found inside the step (the coupled DEM: a non-finite state, an overlap beyond the
      // limit; found alike on every rank) leaves the state it reached, as the stability guard does.
      if (e.code() != core::ExitCode::kUnstable) throw;
      ++step_;
      stop_loop_clock();
      write_output(true, true);
      write_summary("unstable", static_cast<int>(core::ExitCode::kUnstable), e.what());
      throw;
    }
    ++step_;
    const bool last = step_ == settings_.end_step;
    const bool output_now = (settings_.output_interval > 0 && step_ % settings_.output_interval == 0) ||
                            (last && settings_.write_final);
    const bool checkpoint_now =
        settings_.checkpoint_interval > 0 && step_ % settings_.checkpoint_interval == 0;
    const bool check_step = step_ % settings_.check_interval == 0 || last;
    // Every output is checked first, so that no failed state is written as a regular output.
    if (check_step || output_now || checkpoint_now) check_and_record(check_step);
    if (output_now) write_output();
    if (checkpoint_now) write_checkpoint();
    if (!last && step_ % poll_interval == 0) {
      const auto [reason, checkpoint_due] = poll();
      if (!reason.empty()) interrupt(reason, output_now, checkpoint_now);
      if (checkpoint_due && !checkpoint_now) {
        check_and_record(false);  // a failing state is reported, not checkpointed
        write_checkpoint();
      }
    }
  }
  stop_loop_clock();
  if (settings_.write_final && last_output_step_ != step_) write_output();
  monitor_.finish();
  progress(true);
  const std::int64_t done = step_ - start_step_;
  if (plan_.analysis.planned_steps > 0 && done > 0) {
    // At this run's speed (the time loop without its output), the whole schedule would take:
    const double hours = compute_seconds() / static_cast<double>(done) *
                         static_cast<double>(plan_.analysis.planned_steps) / 3600.0;
    summary_.set("projected_whole_run_h", hours);
    core::print_root(core::format("projected whole schedule: %.3g h at this run's speed (%lld planned steps)",
                                  hours, static_cast<long long>(plan_.analysis.planned_steps)));
  }
  if (plan_.analysis.at_end) plan_.analysis.at_end(monitor_.time_s(step_), summary_);
  write_summary("ok", 0, "done");
}

void TimeLoop::stop_loop_clock() {
  loop_seconds_ = MPI_Wtime() - loop_start_;
  loop_io_seconds_ = timers_.seconds(stage_io_) - io_before_loop_;
}

std::int64_t TimeLoop::stop_poll_interval() const {
  // The ranks agree on stopping by a reduction: every step where a rank's step is long (about 10^6 cell
  // updates or more), every power of two of steps below that, so that it costs little against the step
  // and a stop comes within a fraction of a second.
  const auto [nx, ny] = monitor_.lattice();
  int ranks = 1;
  MPI_Comm_size(monitor_.comm(), &ranks);
  const double cells = static_cast<double>(nx) * static_cast<double>(ny) / ranks;
  std::int64_t poll = 1;
  while (poll < 1024 && static_cast<double>(2 * poll) * cells <= 1e6) poll *= 2;
  return poll;
}

std::pair<std::string, bool> TimeLoop::poll() {
  const double now = MPI_Wtime();
  int flags[3] = {core::stop_signal(), 0, 0};
  if (settings_.wall_limit_s > 0.0 && now - program_start_ >= settings_.wall_limit_s) flags[1] = 1;
  if (settings_.checkpoint_wall_interval_s > 0.0 &&
      now - last_checkpoint_wall_ >= settings_.checkpoint_wall_interval_s)
    flags[2] = 1;
  MPI_Allreduce(MPI_IN_PLACE, flags, 3, MPI_INT, MPI_MAX, monitor_.comm());
  if (flags[0] != 0) return {std::string("caught ") + core::signal_name(flags[0]), false};
  if (flags[1] != 0)
    return {core::format("run.wall_limit (%.6g s of wall clock) reached", settings_.wall_limit_s), false};
  return {"", flags[2] != 0};
}

void TimeLoop::remove_old_checkpoints() {
  if (settings_.checkpoint_keep <= 0) return;
  io::on_root(monitor_.comm(), [&] {
    std::vector<std::pair<long long, std::filesystem::path>> found;
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(settings_.output_dir, ec)) {
      if (const auto step = io::checkpoint_step_of(entry.path().filename().string()))
        found.emplace_back(*step, entry.path());
    }
    std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (std::size_t k = static_cast<std::size_t>(settings_.checkpoint_keep); k < found.size(); ++k)
      std::filesystem::remove(found[k].second, ec);
  });
}

void TimeLoop::interrupt(const std::string& reason, bool output_written, bool checkpoint_written) {
  check_and_record(false);  // a failing state is reported as such (exit 3 or 1), not checkpointed
  stop_loop_clock();
  if (!checkpoint_written) write_checkpoint();
  if (!output_written) write_output();
  progress(true);
  const std::string message =
      core::format("%s: stopped at step %lld (t = %.6g s) with %s; continue with --restart latest",
                   reason.c_str(), static_cast<long long>(step_), monitor_.time_s(step_),
                   io::checkpoint_path(settings_.output_dir, step_).c_str());
  write_summary("interrupted", static_cast<int>(core::ExitCode::kInterrupted), message);
  throw core::InterruptedError(message);
}

void TimeLoop::write_summary(const std::string& status, int exit_code, const std::string& message) {
  summary_written_ = true;
  const MPI_Comm comm = monitor_.comm();
  const std::vector<double> stage = timers_.max_over(comm);
  const std::vector<double> stage_min = timers_.min_over(comm);
  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  // Load balance: the work of this rank is the time of its local compute stages (no communication inside).
  double work = 0.0;
  for (std::size_t k = 0; k < plan_.step.size(); ++k)
    if (plan_.step[k].kind == Stage::Kind::kCompute) work += timers_.seconds(step_ids_[k]);
  double work_max = 0.0, work_sum = 0.0;
  MPI_Allreduce(&work, &work_max, 1, MPI_DOUBLE, MPI_MAX, comm);
  MPI_Allreduce(&work, &work_sum, 1, MPI_DOUBLE, MPI_SUM, comm);
  double peak = core::peak_resident_bytes().value_or(0.0);
  MPI_Allreduce(MPI_IN_PLACE, &peak, 1, MPI_DOUBLE, MPI_MAX, comm);
  if (peak > 0.0) summary_.set("memory_peak_mib", peak / (1024.0 * 1024.0));
  if (settings_.memory_estimate_bytes > 0.0)
    summary_.set("memory_estimate_mib", settings_.memory_estimate_bytes / (1024.0 * 1024.0));
  io::on_root(comm, [&] {
    write_summary_file(status, exit_code, message, ranks, work_max, work_sum, stage, stage_min);
  });
}

void TimeLoop::write_summary_file(const std::string& status, int exit_code, const std::string& message,
                                  int ranks, double work_max, double work_sum,
                                  const std::vector<double>& stage, const std::vector<double>& stage_min) {
  const std::int64_t steps = step_ - start_step_;
  summary_.set("work_max_s", work_max);
  summary_.set("work_mean_s", work_sum / ranks);
  summary_.set("load_imbalance", work_sum > 0.0 ? work_max / (work_sum / ranks) : 1.0);
  summary_.set("status", status);
  summary_.set("exit_code", static_cast<std::int64_t>(exit_code));
  summary_.set("message", message);
  for (const auto& [key, value] : settings_.provenance.entries) summary_.set(key, value);
  summary_.set("ranks", static_cast<std::int64_t>(ranks));
  summary_.set("steps", steps);
  summary_.set("final_step", step_);
  summary_.set("time_s", monitor_.time_s(step_));
  summary_.set("wall_s", MPI_Wtime() - program_start_);
  summary_.set("loop_s", loop_seconds_);
  // The rates of the time loop without its output (the io time inside the loop: the first and the final
  // outputs, written before and after it, are not part of it).
  monitor_.summarise(summary_, compute_seconds(), steps);
  // Each stage's time, the largest over the ranks; where ranks > 1 also the smallest (a stage that
  // communicates holds the wait of the faster ranks for the slowest: its smallest time is about its cost).
  for (std::size_t s = 0; s < stage.size(); ++s) {
    summary_.set("time_" + timers_.names()[s] + "_s", stage[s]);
    if (ranks > 1) summary_.set("min_time_" + timers_.names()[s] + "_s", stage_min[s]);
  }
  summary_.write(settings_.output_dir + "/summary.json");
}

}  // namespace bplbm::run

// The output directory's lock, temporaries, fresh start and failure summary (see output_dir.hpp).
#include "bplbm/run/output_dir.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <vector>

#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"
#include "bplbm/io/root_write.hpp"
#include "bplbm/io/summary.hpp"

namespace bplbm::run {
namespace fs = std::filesystem;
namespace {

std::string host_name() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0) return "unknown";
  return name;
}

std::string job_id() {
  for (const char* var : {"SLURM_JOB_ID", "PBS_JOBID"})
    if (const char* v = std::getenv(var); v != nullptr && *v != '\0') return v;
  return "";
}

std::string now_text() {
  const std::time_t t = std::time(nullptr);
  char text[32] = {};
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return text;
}

/// What a lock file says: key=value lines host, pid, started, job.
struct LockInfo {
  std::string host, pid, started, job;
  std::string text() const {
    return "host " + host + ", pid " + pid + ", started " + started + (job.empty() ? "" : ", job " + job);
  }
};

LockInfo read_lock(const std::string& path) {
  LockInfo info;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    if (key == "host") info.host = value;
    if (key == "pid") info.pid = value;
    if (key == "started") info.started = value;
    if (key == "job") info.job = value;
  }
  return info;
}

/// Whether the run that wrote `info` may be gone or is this job's earlier self: its process is not alive on
/// this host, or it has this scheduler job's id.
bool may_take_over(const LockInfo& info) {
  const std::string job = job_id();
  if (!job.empty() && info.job == job) return true;
  if (info.host != host_name()) return false;
  char* end = nullptr;
  const long pid = std::strtol(info.pid.c_str(), &end, 10);
  if (info.pid.empty() || *end != '\0' || pid <= 0) return false;
  if (pid == static_cast<long>(getpid())) return true;
  if (kill(static_cast<pid_t>(pid), 0) != 0) return errno == ESRCH;
  // A killed process lingers as a zombie until it is reaped: it holds nothing any more.
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const std::size_t close = text.rfind(')');
  return close != std::string::npos && close + 2 < text.size() &&
         (text[close + 2] == 'Z' || text[close + 2] == 'X');
}

/// Creates the lock file exclusively; false if it exists. IoError on another failure.
bool create_lock(const std::string& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
  if (fd < 0) {
    if (errno == EEXIST) return false;
    throw core::IoError("cannot create the lock file '" + path + "': " + std::strerror(errno));
  }
  const std::string text = "host=" + host_name() + "\npid=" + std::to_string(getpid()) +
                           "\nstarted=" + now_text() + "\njob=" + job_id() + "\n";
  const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  const int write_errno = errno;
  ::close(fd);
  if (!ok) {
    ::unlink(path.c_str());
    throw core::IoError("cannot write the lock file '" + path + "': " + std::strerror(write_errno));
  }
  return true;
}

/// Rank 0's part of claim(); core::InputError (busy) or core::IoError (not writable) on failure.
void claim_on_root(const std::string& dir, const std::string& where) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw core::IoError(where + ": key 'output.dir': cannot create '" + dir + "': " + ec.message());
  const std::string lock = dir + "/" + kLockFile;
  try {
    if (!create_lock(lock)) {
      const LockInfo other = read_lock(lock);
      if (!may_take_over(other))
        throw core::InputError(
            where + ": key 'output.dir': '" + dir + "' is in use by another run (" + other.text() +
            "; lock file " + lock +
            "): wait for it to end, choose another output.dir, or remove the lock file if that run is "
            "gone");
      core::print_root("taking over " + lock + " of a run that is gone (" + other.text() + ")");
      fs::remove(lock, ec);
      if (!create_lock(lock))
        throw core::InputError(where + ": key 'output.dir': '" + dir +
                               "' was just taken by another run (lock file " + lock + ")");
    }
  } catch (const core::IoError& e) {
    throw core::IoError(where + ": key 'output.dir': '" + dir + "' is not writable: " + e.what());
  }
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file(ec) || name.size() < 5 || name.compare(name.size() - 4, 4, ".tmp") != 0)
      continue;
    if (fs::remove(entry.path(), ec))
      core::print_root("removed " + entry.path().string() + " (left by an interrupted write)");
  }
}

bool has_suffix(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/// A run's result files (what a fresh start refuses to mix with, and --overwrite removes).
bool is_result(const std::string& name) {
  if (name == "series.csv" || name == "bond_breaks.csv" || has_suffix(name, ".xmf")) return true;
  for (const char* head : {"fields-", "particles-", "checkpoint-"})
    if (name.rfind(head, 0) == 0 && has_suffix(name, ".h5")) return true;
  return false;
}

}  // namespace

OutputDir OutputDir::claim(MPI_Comm comm, const std::string& dir, const std::string& where) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  bool locked = false;
  io::on_root(comm, [&] {
    claim_on_root(dir, where);
    locked = true;
  });
  return OutputDir(comm, dir, where, locked);
}

OutputDir::OutputDir(OutputDir&& other) noexcept
    : comm_(other.comm_),
      dir_(std::move(other.dir_)),
      where_(std::move(other.where_)),
      locked_(other.locked_) {
  other.locked_ = false;
}

OutputDir::~OutputDir() {
  if (!locked_) return;
  std::error_code ec;
  fs::remove(dir_ + "/" + kLockFile, ec);
}

void OutputDir::start_fresh(bool overwrite) const {
  io::on_root(comm_, [&] {
    std::vector<std::string> found;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(dir_, ec))
      if (is_result(entry.path().filename().string())) found.push_back(entry.path().filename().string());
    if (!found.empty() && !overwrite) {
      std::sort(found.begin(), found.end());
      std::string list;
      for (std::size_t k = 0; k < found.size() && k < 4; ++k) list += (k ? ", " : "") + found[k];
      if (found.size() > 4) list += core::format(" and %zu more", found.size() - 4);
      throw core::InputError(where_ + ": key 'output.dir': '" + dir_ + "' holds another run's results (" +
                             list +
                             "): choose another output.dir, continue that run with --restart latest, or "
                             "replace it with --overwrite (output.overwrite = true)");
    }
    for (const std::string& name : found) fs::remove(dir_ + "/" + name, ec);
    if (!found.empty()) {
      fs::remove(dir_ + "/summary.json", ec);
      core::print_root(core::format("--overwrite: removed the %zu result files of the run before in %s",
                                    found.size(), dir_.c_str()));
    }
  });
}

void write_failure_summary(const std::string& dir, bool ours, int exit_code, const std::string& message,
                           const core::Provenance& provenance) {
  if (!core::is_root() || dir.empty()) return;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  if (!ours && fs::exists(dir + "/" + kLockFile, ec)) return;  // another run's directory: not ours to write
  io::Summary summary;
  summary.set("status", exit_code == static_cast<int>(core::ExitCode::kIoFailure)     ? "io_error"
                        : exit_code == static_cast<int>(core::ExitCode::kInterrupted) ? "interrupted"
                                                                                      : "error");
  summary.set("exit_code", static_cast<std::int64_t>(exit_code));
  summary.set("message", message);
  for (const auto& [key, value] : provenance.entries) summary.set(key, value);
  try {
    summary.write(dir + "/summary.json");
  } catch (const core::IoError& e) {
    core::warn_root(std::string("no summary.json: ") + e.what());
  }
}

}  // namespace bplbm::run

// bplbm-mpi: mpirun -np N bplbm-mpi FILE.cfg [--set section.key=value ...] [--restart CHECKPOINT.h5 | latest]
// [--overwrite] [--wall-limit SECONDS] [PETSc options]
//
// Thin driver: parse the command line and the input, build the scene, run its time loop.
#include <mpi.h>
#include <petscsys.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "bplbm/core/build_info.hpp"
#include "bplbm/core/config.hpp"
#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"
#include "bplbm/core/stop_request.hpp"
#include "bplbm/io/checkpoint.hpp"
#include "bplbm/run/output_dir.hpp"
#include "bplbm/run/time_loop.hpp"
#include "bplbm/scenes/scene.hpp"
#include "bplbm/scenes/schema.hpp"

namespace {

using namespace bplbm;

const char* kUsage =
    "usage: mpirun -np N bplbm-mpi FILE.cfg [--set section.key=value ...] [--restart CHECKPOINT.h5 | "
    "latest]\n"
    "                                      [--resume] [--overwrite] [--wall-limit SECONDS] [PETSc options]\n"
    "       bplbm-mpi --help | --help-keys | --version\n"
    "--restart latest (or --resume) continues from the newest checkpoint in output.dir that matches the\n"
    "input, or starts afresh there if it holds none. --wall-limit sets run.wall_limit. SIGTERM, SIGINT and\n"
    "SIGUSR1 stop the run at the next step with a checkpoint (exit 5). --overwrite sets output.overwrite (a\n"
    "run from step 0 replaces another run's results in output.dir instead of being refused).\n"
    "PETSc options (one leading '-') come after FILE.cfg; each takes the next argument as its value unless\n"
    "that argument starts with '-'.\n"
    "Input keys are documented in inputs/README.md (bplbm-mpi --help-keys prints the table).\n";

struct CommandLine {
  std::string input;
  std::vector<core::Override> overrides;
  std::string restart;
  bool help = false, help_keys = false, version = false;
  std::string error;              // first problem found
  std::vector<char*> petsc_args;  // argv[0] and the PETSc options
};

CommandLine parse_command_line(int argc, char** argv) {
  CommandLine cl;
  cl.petsc_args.push_back(argv[0]);
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto value_of = [&](const char* name) -> std::string {
      if (a + 1 >= argc) {
        if (cl.error.empty()) cl.error = std::string(name) + " needs a value";
        return "";
      }
      return argv[++a];
    };
    if (arg == "--help" || arg == "-h") {
      cl.help = true;
    } else if (arg == "--help-keys") {
      cl.help_keys = true;
    } else if (arg == "--version") {
      cl.version = true;
    } else if (arg == "--set") {
      const int index = a;
      const std::string v = value_of("--set");
      if (!v.empty()) {
        try {
          cl.overrides.push_back(core::parse_set_argument(v, index));
        } catch (const core::InputError& e) {
          if (cl.error.empty()) cl.error = e.what();
        }
      }
    } else if (arg.rfind("--set=", 0) == 0) {
      try {
        cl.overrides.push_back(core::parse_set_argument(arg.substr(6), a));
      } catch (const core::InputError& e) {
        if (cl.error.empty()) cl.error = e.what();
      }
    } else if (arg == "--restart") {
      cl.restart = value_of("--restart");
    } else if (arg == "--resume") {
      cl.restart = "latest";
    } else if (arg == "--overwrite") {
      cl.overrides.push_back(core::Override{"output.overwrite", "true", a});
    } else if (arg == "--wall-limit") {
      const int index = a;
      const std::string v = value_of("--wall-limit");
      if (!v.empty()) {
        try {
          cl.overrides.push_back(core::parse_set_argument("run.wall_limit=" + v, index));
        } catch (const core::InputError& e) {
          if (cl.error.empty()) cl.error = e.what();
        }
      }
    } else if (arg.rfind("--", 0) == 0) {
      if (cl.error.empty()) cl.error = "unknown option '" + arg + "'";
    } else if (arg.rfind("-", 0) == 0 && arg.size() > 1) {
      // A PETSc option: after the input file, with the next argument as its value unless it starts with '-'.
      if (cl.input.empty()) {
        if (cl.error.empty())
          cl.error = "PETSc option '" + arg + "' before the input file (it goes after FILE.cfg)";
        continue;
      }
      cl.petsc_args.push_back(argv[a]);
      if (a + 1 < argc && argv[a + 1][0] != '-') cl.petsc_args.push_back(argv[++a]);
    } else if (cl.input.empty()) {
      cl.input = arg;
    } else if (cl.error.empty()) {
      cl.error = "more than one input file given ('" + cl.input + "' and '" + arg + "')";
    }
  }
  if (cl.error.empty() && cl.input.empty() && !cl.help && !cl.help_keys && !cl.version)
    cl.error = "no input file given";
  return cl;
}

/// Rank 0 reads the input file and broadcasts it, so that every rank parses the same bytes. Collective.
std::string read_input(const std::string& path) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  std::string text;
  long long size = -1;
  std::string why;
  if (rank == 0) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) {
      why = "is a directory";
    } else {
      std::ifstream in(path, std::ios::binary);
      if (!in) {
        why = std::filesystem::exists(path, ec) ? "cannot be read" : "does not exist";
      } else {
        std::ostringstream ss;
        ss << in.rdbuf();
        text = ss.str();
        size = static_cast<long long>(text.size());
      }
    }
  }
  MPI_Bcast(&size, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
  if (size < 0) {
    int n = static_cast<int>(why.size());
    MPI_Bcast(&n, 1, MPI_INT, 0, MPI_COMM_WORLD);
    why.resize(static_cast<std::size_t>(n));
    MPI_Bcast(why.data(), n, MPI_CHAR, 0, MPI_COMM_WORLD);
    throw core::IoError("input file '" + path + "' " + why);
  }
  text.resize(static_cast<std::size_t>(size));
  MPI_Bcast(text.data(), static_cast<int>(size), MPI_CHAR, 0, MPI_COMM_WORLD);
  return text;
}

/// The checkpoint a run continues from, with its header.
struct Restart {
  std::string path;
  io::CheckpointHeader header;
};

/// Opens checkpoint `path`, reads its header, checks that the input may continue it and verifies every
/// dataset against its digest. Collective; throws core::IoError (not a whole checkpoint of this format) or
/// core::InputError (other physics) on every rank alike.
Restart open_restart(const core::Config& cfg, const std::string& path) {
  Restart r{path, io::read_checkpoint_header(MPI_COMM_WORLD, path)};
  scenes::check_restart_compatible(cfg, r.header.config_text, path);
  io::verify_checkpoint(MPI_COMM_WORLD, path);
  if (r.header.provenance != io::provenance())
    core::print_root("note: " + path + " was written by another build (" +
                     (r.header.provenance.empty() ? "unrecorded" : r.header.provenance) +
                     "); this build: " + io::provenance());
  return r;
}

/// The newest checkpoint-<step>.h5 in `dir` that is whole and whose configuration the input may continue, or
/// none. Rank 0 lists the directory; the checkpoints are opened collectively, so one is skipped (and said
/// so) on every rank alike. Collective.
std::optional<Restart> latest_checkpoint(const core::Config& cfg, const std::string& dir) {
  std::string listing;  // one path per line, newest first
  if (core::is_root()) {
    std::vector<std::pair<long long, std::string>> found;
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
      if (const auto step = io::checkpoint_step_of(entry.path().filename().string()))
        found.emplace_back(*step, entry.path().string());
    }
    std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (const auto& [step, path] : found) listing += path + "\n";
  }
  int n = static_cast<int>(listing.size());
  MPI_Bcast(&n, 1, MPI_INT, 0, MPI_COMM_WORLD);
  listing.resize(static_cast<std::size_t>(n));
  MPI_Bcast(listing.data(), n, MPI_CHAR, 0, MPI_COMM_WORLD);
  std::istringstream lines(listing);
  for (std::string path; std::getline(lines, path);) {
    try {
      return open_restart(cfg, path);
    } catch (const core::Error& e) {
      core::warn_root("--restart latest: skipping " + path + ": " + e.what());
    }
  }
  return std::nullopt;
}

/// The checkpoint named by --restart (a path, or "latest": the newest in output.dir), opened and checked
/// before any preparation or output, or none. Collective.
std::optional<Restart> find_restart(const core::Config& cfg, const std::string& restart) {
  if (restart.empty()) return std::nullopt;
  if (restart != "latest") return open_restart(cfg, restart);
  const std::string dir = cfg.string("output.dir");
  std::optional<Restart> found = latest_checkpoint(cfg, dir);
  core::print_root(found ? "--restart latest: continuing from " + found->path
                         : "--restart latest: no checkpoint in " + dir +
                               " to continue from; starting at step 0");
  return found;
}

/// Rank 0: the start-up print-out (header, resolved configuration, derived quantities, warnings).
void print_startup(const std::string& header, const std::string& input, const std::string& config_text,
                   const std::vector<std::string>& derived, const std::vector<std::string>& warnings) {
  core::print_root(header);
  core::print_root("# resolved configuration (" + input + ")");
  core::print_root(config_text);
  core::print_root("# derived quantities");
  for (const std::string& line : derived) core::print_root("  " + line);
  for (const std::string& w : warnings) core::warn_root(w);
}

/// The first part of a library's version text (up to its first comma).
std::string first_part(const char* text) {
  const std::string s(text);
  return s.substr(0, s.find(','));
}

/// This build and the MPI, PETSc and HDF5 libraries it runs on.
core::Provenance provenance() {
  char mpi[MPI_MAX_LIBRARY_VERSION_STRING] = {};
  int length = 0;
  MPI_Get_library_version(mpi, &length);
  char petsc[256] = {};
  PetscGetVersion(petsc, sizeof petsc);
  return core::make_provenance({{"mpi_library", first_part(mpi)},
                                {"petsc_version", first_part(petsc)},
                                {"hdf5_version", io::hdf5_library_version()}});
}

int run_program(const CommandLine& cl, double program_start) {
  if (!cl.error.empty()) throw core::InputError(cl.error + "\n" + kUsage);
  const core::Provenance build = provenance();
  io::set_provenance(build.line());
  if (cl.version) {
    core::print_root("bplbm-mpi " + core::build_info().version);
    for (const auto& [key, value] : build.entries)
      core::print_root(core::format("  %-14s %s", key.c_str(), value.c_str()));
    return 0;
  }
  if (cl.help) {
    core::print_root(kUsage);
    return 0;
  }
  if (cl.help_keys) {
    core::print_root(scenes::input_schema().markdown_table());
    return 0;
  }
  const std::string text = read_input(cl.input);
  // Until the loop writes its own, a failure leaves summary.json saying so (where the directory is known),
  // so that no earlier run's summary stays.
  std::string dir = core::Config::peek_string(text, cl.overrides, "output.dir").value_or("");
  std::optional<run::OutputDir> out;
  std::optional<scenes::Scene> scene;
  std::optional<run::TimeLoop> loop;  // refers to the scene's monitor
  try {
    const core::Config cfg = core::Config::parse(text, cl.input, scenes::input_schema(), cl.overrides);
    dir = cfg.string("output.dir");
    const bool overwrite = cfg.boolean("output.overwrite");
    // A directory that is busy or holds another run's results is refused without touching it.
    const std::string claimed = std::exchange(dir, "");
    out.emplace(run::OutputDir::claim(MPI_COMM_WORLD, claimed, cfg.where("output.dir")));
    // The restart's checkpoint is found, opened and verified before any preparation or output.
    const std::optional<Restart> restart = find_restart(cfg, cl.restart);
    if (!restart) out->start_fresh(overwrite);
    dir = claimed;
    scene.emplace(scenes::build_scene(cfg, MPI_COMM_WORLD));
    int ranks = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    print_startup(
        core::format("bplbm-mpi %s (%s) on %d rank(s), %s", core::build_info().version.c_str(),
                     core::build_info().git_commit.substr(0, 12).c_str(), ranks, scene->title.c_str()),
        cl.input, scene->settings.config_text, scene->derived, scene->warnings);
    scene->settings.program_start = program_start;
    scene->settings.provenance = build;
    loop.emplace(*scene->monitor, scene->settings, std::move(scene->plan));
    loop->print_stages();
    if (restart) loop->restart_from(restart->path, restart->header);
    loop->run();
  } catch (const core::Error& e) {
    if (loop && !loop->summary_written()) {
      const core::ExitCode c = e.code();
      loop->write_summary(c == core::ExitCode::kIoFailure  ? "io_error"
                          : c == core::ExitCode::kUnstable ? "unstable"
                                                           : "error",
                          static_cast<int>(c), e.what());
    } else if (!loop) {
      run::write_failure_summary(dir, out && out->locked(), static_cast<int>(e.code()), e.what(), build);
    }
    throw;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CommandLine cl = parse_command_line(argc, argv);
  int pargc = static_cast<int>(cl.petsc_args.size());
  cl.petsc_args.push_back(nullptr);
  char** pargv = cl.petsc_args.data();
  if (PetscInitialize(&pargc, &pargv, nullptr, nullptr) != 0) {
    std::fprintf(stderr, "error: PETSc initialisation failed\n");
    return 1;
  }
  const double program_start = MPI_Wtime();
  core::install_stop_handlers();  // after PETSc's own handlers, which they replace for these signals
  int code = 0;
  try {
    code = run_program(cl, program_start);
  } catch (const core::Error& e) {
    // Errors of type core::Error are raised on every rank alike (collective), so all ranks leave together.
    if (core::is_root())
      std::fprintf(stderr, "%s: %s\n", e.code() == core::ExitCode::kInterrupted ? "interrupted" : "error",
                   e.what());
    code = static_cast<int>(e.code());
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "error: out of memory\n");
    MPI_Abort(MPI_COMM_WORLD, 1);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: internal: %s\n", e.what());
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  PetscFinalize();
  return code;
}

// Errors and exit codes of the interface contract (inputs/README.md, "Rules").
#pragma once

#include <stdexcept>
#include <string>

namespace bplbm::core {

/// Process exit codes (inputs/README.md, "Rules").
enum class ExitCode : int {
  kDone = 0,
  kOther = 1,
  kInvalidInput = 2,
  kUnstable = 3,
  kIoFailure = 4,
  kInterrupted = 5,
};

/// Base of all errors the program reports to the user. Thrown collectively: every rank throws the same
/// error for the same reason (input is parsed on every rank; numerical checks are reduced first), so the
/// driver can finalise MPI cleanly instead of aborting one rank.
class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

/// Invalid input: bad syntax, unknown key, wrong type, out of range, inconsistent values (exit 2).
class InputError : public Error {
 public:
  explicit InputError(const std::string& message) : Error(ExitCode::kInvalidInput, message) {}
};

/// I/O failure: missing input file, output directory that cannot be created, HDF5 write error (exit 4).
class IoError : public Error {
 public:
  explicit IoError(const std::string& message) : Error(ExitCode::kIoFailure, message) {}
};

/// Numerical instability found by the stability guard (exit 3).
class UnstableError : public Error {
 public:
  explicit UnstableError(const std::string& message) : Error(ExitCode::kUnstable, message) {}
};

/// A run stopped by a signal (SIGTERM, SIGINT, SIGUSR1) or by run.wall_limit after writing its checkpoint
/// (exit 5).
class InterruptedError : public Error {
 public:
  explicit InterruptedError(const std::string& message) : Error(ExitCode::kInterrupted, message) {}
};

}  // namespace bplbm::core

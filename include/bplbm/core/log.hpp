// Rank-0 console output. Not collective: every rank may call, only rank 0 of the world prints.
#pragma once

#include <string>

namespace bplbm::core {

/// True on rank 0 of MPI_COMM_WORLD.
bool is_root();
/// Prints a line (a newline is appended) on rank 0 only, flushing stdout.
void print_root(const std::string& line);
/// Prints a warning line "warning: ..." on rank 0 only, to stderr.
void warn_root(const std::string& line);
/// printf-style formatting into a std::string.
std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace bplbm::core

// Shared outcomes of rank-0 writes and the test fault hook (see root_write.hpp).
#include "bplbm/io/root_write.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>

namespace bplbm::io {

void share_root_outcome(MPI_Comm comm, std::string message) {
  int length = static_cast<int>(message.size());
  MPI_Bcast(&length, 1, MPI_INT, 0, comm);
  if (length == 0) return;
  message.resize(static_cast<std::size_t>(length));
  MPI_Bcast(message.data(), length, MPI_CHAR, 0, comm);
  throw core::IoError(message);
}

void share_root_error(MPI_Comm comm, int code, std::string message) {
  int head[2] = {code, static_cast<int>(message.size())};
  MPI_Bcast(head, 2, MPI_INT, 0, comm);
  if (head[0] == 0) return;
  message.resize(static_cast<std::size_t>(head[1]));
  MPI_Bcast(message.data(), head[1], MPI_CHAR, 0, comm);
  throw core::Error(static_cast<core::ExitCode>(head[0]), message);
}

void fault_point(const char* kind, const std::string& path) {
  static const char* const spec = std::getenv("BPLBM_FAULT");
  if (spec == nullptr || *spec == '\0') return;
  static std::map<std::string, long> counts;  // writes of each kind so far
  static std::map<std::string, long> fail_at;
  static bool parsed = false;
  if (!parsed) {
    parsed = true;
    std::istringstream in(spec);
    for (std::string item; std::getline(in, item, ',');) {
      const std::size_t colon = item.find(':');
      char* end = nullptr;
      const long n = colon == std::string::npos ? 0 : std::strtol(item.c_str() + colon + 1, &end, 10);
      if (n <= 0 || *end != '\0')
        throw core::IoError(std::string("BPLBM_FAULT '") + spec + "': expected KIND:N[,KIND:N ...]");
      fail_at[item.substr(0, colon)] = n;
    }
  }
  const auto it = fail_at.find(kind);
  if (it == fail_at.end()) return;
  if (++counts[kind] == it->second)
    throw core::IoError("cannot write '" + path + "': " + std::strerror(ENOSPC) + " (BPLBM_FAULT " + kind +
                        ":" + std::to_string(it->second) + ")");
}

}  // namespace bplbm::io

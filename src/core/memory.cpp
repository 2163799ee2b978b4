// Available and peak memory from Linux's /proc and cgroup files (see memory.hpp).
#include "bplbm/core/memory.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>

namespace bplbm::core {
namespace {

/// The value (in kB) of "KEY: value kB" in a /proc file, as bytes.
std::optional<double> proc_kib(const char* path, const std::string& key) {
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(key + ":", 0) != 0) continue;
    std::istringstream fields(line.substr(key.size() + 1));
    double kib = 0.0;
    if (fields >> kib) return kib * 1024.0;
  }
  return std::nullopt;
}

/// A file holding one number of bytes ("max" or an unreadable file: none).
std::optional<double> number_in(const char* path) {
  std::ifstream in(path);
  std::string text;
  if (!(in >> text) || text == "max") return std::nullopt;
  try {
    return std::stod(text);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

/// What the cgroup's limit leaves, if there is a limit (a v1 "no limit" is a huge number).
std::optional<double> cgroup_left() {
  if (const auto limit = number_in("/sys/fs/cgroup/memory.max")) {
    return *limit - number_in("/sys/fs/cgroup/memory.current").value_or(0.0);
  }
  if (const auto limit = number_in("/sys/fs/cgroup/memory/memory.limit_in_bytes"); limit && *limit < 1e18) {
    return *limit - number_in("/sys/fs/cgroup/memory/memory.usage_in_bytes").value_or(0.0);
  }
  return std::nullopt;
}

}  // namespace

std::optional<double> available_bytes() {
  const std::optional<double> node = proc_kib("/proc/meminfo", "MemAvailable");
  const std::optional<double> group = cgroup_left();
  if (node && group) return std::min(*node, *group);
  return node ? node : group;
}

std::optional<double> available_bytes_per_rank(MPI_Comm comm) {
  MPI_Comm node = MPI_COMM_NULL;
  MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  int on_node = 1;
  MPI_Comm_size(node, &on_node);
  MPI_Comm_free(&node);
  const std::optional<double> here = available_bytes();
  double value = here ? *here / on_node : -1.0;
  double least = 0.0;
  MPI_Allreduce(&value, &least, 1, MPI_DOUBLE, MPI_MIN, comm);
  if (least < 0.0) return std::nullopt;
  return least;
}

std::optional<double> peak_resident_bytes() { return proc_kib("/proc/self/status", "VmHWM"); }

}  // namespace bplbm::core

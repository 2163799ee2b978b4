// Whole-file text helpers shared by the unit and MPI tests.
#pragma once

#include <fstream>
#include <sstream>
#include <string>

namespace bplbm::testing {

/// The bytes of `path` ("" if it cannot be read).
inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Writes `text` to `path`, replacing it.
inline void spit(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

}  // namespace bplbm::testing

// The build's record (see build_info.hpp). The commit comes from the generated source of
// cmake/build-info.cmake; version, compiler and build type from compile definitions.
#include "bplbm/core/build_info.hpp"

namespace bplbm::core {
namespace generated {
extern const char* const kGitCommit;
extern const bool kGitDirty;
}  // namespace generated

const BuildInfo& build_info() {
  static const BuildInfo info = [] {
    BuildInfo b;
    b.version = BPLBM_VERSION;
    b.git_commit = generated::kGitCommit;
    b.git_dirty = generated::kGitDirty;
    b.compiler = BPLBM_COMPILER;
    b.build_type = BPLBM_BUILD_TYPE;
#if defined(__AVX512F__)
    b.vector_bits = 512;
#elif defined(__AVX2__) || defined(__AVX__)
    b.vector_bits = 256;
#elif defined(__SSE2__) || defined(__ARM_NEON)
    b.vector_bits = 128;
#endif
    return b;
  }();
  return info;
}

std::string Provenance::line() const {
  std::string text;
  for (const auto& [key, value] : entries) text += (text.empty() ? "" : ", ") + key + " " + value;
  return text;
}

Provenance make_provenance(const std::vector<std::pair<std::string, std::string>>& libraries) {
  const BuildInfo& b = build_info();
  Provenance p;
  p.entries = {{"version", b.version},
               {"git_commit", b.git_commit + (b.git_dirty ? "-dirty" : "")},
               {"compiler", b.compiler},
               {"build_type", b.build_type},
               {"vector_bits", std::to_string(b.vector_bits)}};
  p.entries.insert(p.entries.end(), libraries.begin(), libraries.end());
  return p;
}

}  // namespace bplbm::core

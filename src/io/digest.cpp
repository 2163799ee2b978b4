// Order-independent digests and durable renames (see digest.hpp).
#include "bplbm/io/digest.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "bplbm/core/error.hpp"

namespace bplbm::io {
namespace {

/// The splitmix64 output function (Steele, Lea & Flood 2014): a bijection of 64-bit words.
std::uint64_t mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

void sync_path(const std::string& path, int flags, const char* what) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0)
    throw core::IoError(std::string("cannot open ") + what + " '" + path +
                        "' to sync it: " + std::strerror(errno));
  const int status = ::fsync(fd);
  const int sync_errno = errno;
  ::close(fd);
  if (status != 0)
    throw core::IoError(std::string("cannot sync ") + what + " '" + path + "': " + std::strerror(sync_errno));
}

}  // namespace

std::uint64_t digest_term(std::uint64_t index, std::uint64_t bits) {
  return mix(bits ^ mix(index + 0x9e3779b97f4a7c15ULL));
}

std::uint64_t digest_add(std::uint64_t sum, const double* values, std::size_t n, std::uint64_t first_index) {
  for (std::size_t k = 0; k < n; ++k) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &values[k], sizeof bits);
    sum += digest_term(first_index + k, bits);
  }
  return sum;
}

std::uint64_t digest_add(std::uint64_t sum, const std::int64_t* values, std::size_t n,
                         std::uint64_t first_index) {
  for (std::size_t k = 0; k < n; ++k)
    sum += digest_term(first_index + k, static_cast<std::uint64_t>(values[k]));
  return sum;
}

std::uint64_t name_index(const std::string& name) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char c : name) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

std::int64_t digest_to_attribute(std::uint64_t digest) {
  std::int64_t v = 0;
  std::memcpy(&v, &digest, sizeof v);
  return v;
}

std::uint64_t digest_from_attribute(std::int64_t value) {
  std::uint64_t d = 0;
  std::memcpy(&d, &value, sizeof d);
  return d;
}

void sync_file(const std::string& path) { sync_path(path, O_RDONLY, "file"); }

void sync_directory(const std::string& path) { sync_path(path, O_RDONLY | O_DIRECTORY, "directory"); }

void durable_rename(const std::string& from, const std::string& to) {
  if (std::rename(from.c_str(), to.c_str()) != 0)
    throw core::IoError("cannot rename '" + from + "' to '" + to + "': " + std::strerror(errno));
  const std::filesystem::path parent = std::filesystem::path(to).parent_path();
  sync_directory(parent.empty() ? std::string(".") : parent.string());
}

}  // namespace bplbm::io

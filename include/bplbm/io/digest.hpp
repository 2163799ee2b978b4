// Digests of stored arrays that do not depend on how the array was split among ranks, and durable renames:
// what makes a checkpoint one can trust (inputs/README.md, "Checkpoints").
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace bplbm::io {

/// Name of the int64 attribute that holds a dataset's (or a group's scalars') digest.
inline constexpr const char* kDigestAttribute = "bplbm_digest";

/// One element's share of a digest: the splitmix64 finaliser (Steele, Lea & Flood 2014) of the element's
/// bits xor a hash of its index. For a fixed index it is a bijection of the bits, so changing any element
/// changes its term.
std::uint64_t digest_term(std::uint64_t index, std::uint64_t bits);

/// The digest of an array is the sum modulo 2^64 of its elements' terms (element k of the whole array has
/// index k). A sum does not depend on the order of its terms, so the digest of a dataset written from N
/// ranks' boxes equals the one computed from M ranks' reads, and the ranks' partial sums are reduced with
/// MPI_SUM on MPI_UINT64_T. digest_add adds the terms of values[0..n) with indices first_index + k.
std::uint64_t digest_add(std::uint64_t sum, const double* values, std::size_t n, std::uint64_t first_index);
std::uint64_t digest_add(std::uint64_t sum, const std::int64_t* values, std::size_t n,
                         std::uint64_t first_index);

/// A name's index for the digest of named scalars (64-bit FNV-1a of its bytes).
std::uint64_t name_index(const std::string& name);

/// The digest as stored in an int64 attribute, and back (the same 64 bits).
std::int64_t digest_to_attribute(std::uint64_t digest);
std::uint64_t digest_from_attribute(std::int64_t value);

/// fsync of a file (opened read-only) and of a directory, so that a rename into place survives a crash of
/// the machine as well as of the process. core::IoError naming the path on failure.
void sync_file(const std::string& path);
void sync_directory(const std::string& path);

/// rename(from, to), then sync_directory of to's directory. core::IoError naming both on failure.
void durable_rename(const std::string& from, const std::string& to);

}  // namespace bplbm::io

// Named one-dimensional arrays and scalars as one HDF5 group of an existing file, written and read
// serially (not collective): the replicated state that travels in a checkpoint beside the parallel
// populations (the DEM, a scene's running analysis).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace bplbm::io {

struct ArrayGroup {
  std::map<std::string, std::vector<double>> reals;
  std::map<std::string, std::vector<std::int64_t>> ints;
  std::map<std::string, double> real_scalars;       // stored as attributes of the group
  std::map<std::string, std::int64_t> int_scalars;  // stored as attributes of the group

  /// The named array or scalar; core::IoError naming `where` (the file and group) when it is missing.
  const std::vector<double>& real(const std::string& name) const;
  const std::vector<std::int64_t>& integer(const std::string& name) const;
  double real_scalar(const std::string& name) const;
  std::int64_t int_scalar(const std::string& name) const;
  std::string where;  // set by read_array_group: "FILE, group NAME"
};

/// Adds group `name` (e.g. "dem") holding `group` to the existing HDF5 file `path`, which no other
/// process may have open. Every dataset carries its digest (io/digest.hpp) as attribute bplbm_digest, and
/// the group the digest of its scalars. Throws core::IoError naming the path and operation.
void write_array_group(const std::string& path, const std::string& name, const ArrayGroup& group);

/// Creates (truncating) the HDF5 file `path` with root attributes: the strings and the integers and reals
/// of `root` (its arrays are ignored). Not collective. Throws core::IoError.
void create_attribute_file(const std::string& path, const std::map<std::string, std::string>& strings,
                           const ArrayGroup& root);

/// True if the HDF5 file `path` has a group `name`. Throws core::IoError if the file cannot be opened.
bool has_array_group(const std::string& path, const std::string& name);

/// Reads group `name` of `path` (every dataset and attribute in it). Many processes may read one file at
/// once. Throws core::IoError if the file or group cannot be read, or (naming the dataset) if data does not
/// match its digest; without one (files written before digests) the data is taken as it is, unless
/// `require_digests`.
ArrayGroup read_array_group(const std::string& path, const std::string& name, bool require_digests = false);

/// The names of the groups at the root of the HDF5 file `path`. Throws core::IoError.
std::vector<std::string> array_group_names(const std::string& path);

}  // namespace bplbm::io

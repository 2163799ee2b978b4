// Serial HDF5 groups of named arrays (see array_group.hpp).
#include "bplbm/io/array_group.hpp"

#include <hdf5.h>

#include <cstring>

#include "bplbm/core/error.hpp"
#include "bplbm/io/digest.hpp"
#include "bplbm/io/hdf5.hpp"

namespace bplbm::io {
namespace {

using hdf5::Handle;
using hdf5::Kind;

void write_digest(hid_t object, std::uint64_t digest, const std::string& path, const std::string& what) {
  const std::int64_t value = digest_to_attribute(digest);
  hdf5::write_scalar_attribute(object, kDigestAttribute, H5T_STD_I64LE, H5T_NATIVE_INT64, &value, path,
                               "digest of " + what);
}

template <class T>
void write_arrays(hid_t group, const std::string& path, const std::map<std::string, std::vector<T>>& arrays,
                  hid_t type) {
  for (const auto& [name, v] : arrays) {
    const Handle set = hdf5::write_dataset(group, name, type, v.size(), 0, v.data(), path);
    write_digest(set.get(), digest_add(0, v.data(), v.size(), 0), path, "dataset " + name);
  }
}

/// The digest of a group's scalars: each value's term indexed by its name (reals by their bits).
std::uint64_t scalars_digest(const ArrayGroup& g) {
  std::uint64_t sum = 0;
  for (const auto& [name, v] : g.real_scalars) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    sum += digest_term(name_index(name), bits);
  }
  for (const auto& [name, v] : g.int_scalars)
    sum += digest_term(name_index(name), static_cast<std::uint64_t>(v));
  return sum;
}

template <class T>
void write_scalars(hid_t object, const std::string& path, const std::map<std::string, T>& scalars,
                   hid_t type) {
  for (const auto& [name, v] : scalars)
    hdf5::write_scalar_attribute(object, name, type, type, &v, path, "attribute " + name);
}

#if H5_VERSION_GE(1, 12, 0)
using LinkInfo = H5L_info2_t;
#define BPLBM_H5LITERATE H5Literate2
#else
using LinkInfo = H5L_info_t;
#define BPLBM_H5LITERATE H5Literate
#endif

/// What the iteration callbacks fill: the group, and the first object that does not match its digest (or
/// lacks one where digests are required).
struct Reading {
  ArrayGroup group;
  bool require_digests = false;
  std::string damaged;
};

/// The digest attribute of `object`, if it has one (-1: it could not be read).
int read_digest(hid_t object, std::uint64_t& digest) {
  const htri_t has = H5Aexists(object, kDigestAttribute);
  if (has <= 0) return has < 0 ? -1 : 0;
  const Handle attr(H5Aopen(object, kDigestAttribute, H5P_DEFAULT), Kind::kAttribute);
  std::int64_t value = 0;
  if (!attr.valid() || H5Aread(attr.get(), H5T_NATIVE_INT64, &value) < 0) return -1;
  digest = digest_from_attribute(value);
  return 1;
}

/// Reads `n` values of `set` as `mem_type` into `out` and checks them against the set's digest (an HDF5
/// iteration callback's status).
template <class T>
herr_t read_values(hid_t set, const char* name, hid_t mem_type, hsize_t n, std::vector<T>& out, Reading& r) {
  out.resize(n);
  if (n > 0 && H5Dread(set, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) return -1;
  std::uint64_t stored = 0;
  const int has = read_digest(set, stored);
  if (has < 0) return -1;
  if ((has == 0 && r.require_digests) || (has == 1 && stored != digest_add(0, out.data(), out.size(), 0))) {
    r.damaged =
        std::string("dataset '") + name + (has == 0 ? "' has no digest" : "' does not match its digest");
    return -1;
  }
  return 0;
}

/// H5Literate callback: one dataset of the group into the Reading `data` (-1 stops the iteration).
herr_t read_dataset(hid_t group, const char* name, const LinkInfo*, void* data) {
  Reading& r = *static_cast<Reading*>(data);
  ArrayGroup& out = r.group;
  const Handle set(H5Dopen2(group, name, H5P_DEFAULT), Kind::kDataset);
  if (!set.valid()) return -1;
  const Handle space(H5Dget_space(set.get()), Kind::kDataspace);
  const Handle type(H5Dget_type(set.get()), Kind::kDatatype);
  hsize_t n = 0;
  if (!space.valid() || !type.valid() || H5Sget_simple_extent_ndims(space.get()) != 1 ||
      H5Sget_simple_extent_dims(space.get(), &n, nullptr) < 0)
    return -1;
  switch (H5Tget_class(type.get())) {
    case H5T_FLOAT:
      return read_values(set.get(), name, H5T_NATIVE_DOUBLE, n, out.reals[name], r);
    case H5T_INTEGER:
      return read_values(set.get(), name, H5T_NATIVE_INT64, n, out.ints[name], r);
    default:
      return -1;
  }
}

/// H5Aiterate2 callback: one scalar attribute of the group into the Reading `data` (the digest is read
/// apart).
herr_t read_attribute(hid_t group, const char* name, const H5A_info_t*, void* data) {
  if (std::strcmp(name, kDigestAttribute) == 0) return 0;
  ArrayGroup& out = static_cast<Reading*>(data)->group;
  const Handle attr(H5Aopen(group, name, H5P_DEFAULT), Kind::kAttribute);
  if (!attr.valid()) return -1;
  const Handle type(H5Aget_type(attr.get()), Kind::kDatatype);
  switch (H5Tget_class(type.get())) {
    case H5T_FLOAT:
      return H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &out.real_scalars[name]);
    case H5T_INTEGER:
      return H5Aread(attr.get(), H5T_NATIVE_INT64, &out.int_scalars[name]);
    default:
      return -1;
  }
}

template <class Map>
const typename Map::mapped_type& lookup(const Map& map, const std::string& name, const std::string& where,
                                        const char* what) {
  const auto it = map.find(name);
  if (it == map.end()) throw core::IoError(where + ": no " + what + " '" + name + "'");
  return it->second;
}

}  // namespace

const std::vector<double>& ArrayGroup::real(const std::string& name) const {
  return lookup(reals, name, where, "real array");
}
const std::vector<std::int64_t>& ArrayGroup::integer(const std::string& name) const {
  return lookup(ints, name, where, "integer array");
}
double ArrayGroup::real_scalar(const std::string& name) const {
  return lookup(real_scalars, name, where, "real value");
}
std::int64_t ArrayGroup::int_scalar(const std::string& name) const {
  return lookup(int_scalars, name, where, "integer value");
}

void write_array_group(const std::string& path, const std::string& name, const ArrayGroup& g) {
  Handle file = hdf5::open_file(path, H5F_ACC_RDWR, H5P_DEFAULT, "open for writing");
  {
    const Handle group =
        hdf5::make(H5Gcreate2(file.get(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), Kind::kGroup,
                   path, "create group " + name);
    write_arrays(group.get(), path, g.reals, H5T_NATIVE_DOUBLE);
    write_arrays(group.get(), path, g.ints, H5T_NATIVE_INT64);
    write_scalars(group.get(), path, g.real_scalars, H5T_NATIVE_DOUBLE);
    write_scalars(group.get(), path, g.int_scalars, H5T_NATIVE_INT64);
    write_digest(group.get(), scalars_digest(g), path, "the scalars of group " + name);
  }
  hdf5::check(file.close(), path, "close the file");
}

void create_attribute_file(const std::string& path, const std::map<std::string, std::string>& strings,
                           const ArrayGroup& root) {
  Handle file = hdf5::create_file(path, H5P_DEFAULT, "create the file");
  for (const auto& [k, v] : strings) hdf5::write_text_attribute(file.get(), k, v, path, "attribute " + k);
  write_scalars(file.get(), path, root.real_scalars, H5T_NATIVE_DOUBLE);
  write_scalars(file.get(), path, root.int_scalars, H5T_NATIVE_INT64);
  hdf5::check(file.close(), path, "close the file");
}

bool has_array_group(const std::string& path, const std::string& name) {
  const Handle file = hdf5::open_file(path, H5F_ACC_RDONLY, H5P_DEFAULT, "open for reading");
  return H5Lexists(file.get(), name.c_str(), H5P_DEFAULT) > 0;
}

ArrayGroup read_array_group(const std::string& path, const std::string& name, bool require_digests) {
  const Handle file = hdf5::open_file(path, H5F_ACC_RDONLY, H5P_DEFAULT, "open for reading");
  if (H5Lexists(file.get(), name.c_str(), H5P_DEFAULT) <= 0)
    throw core::IoError("HDF5 file '" + path + "' has no group '" + name + "'");
  const Handle group =
      hdf5::make(H5Gopen2(file.get(), name.c_str(), H5P_DEFAULT), Kind::kGroup, path, "open group " + name);
  Reading r;
  r.require_digests = require_digests;
  r.group.where = "HDF5 file '" + path + "', group '" + name + "'";
  auto damaged = [&] { return core::IoError(r.group.where + ": " + r.damaged + " (the file is damaged)"); };
  if (BPLBM_H5LITERATE(group.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, read_dataset, &r) < 0) {
    if (!r.damaged.empty()) throw damaged();
    hdf5::fail(path, "read the datasets of group " + name);
  }
  if (H5Aiterate2(group.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, read_attribute, &r) < 0)
    hdf5::fail(path, "read the attributes of group " + name);
  std::uint64_t stored = 0;
  const int has = read_digest(group.get(), stored);
  if (has < 0) hdf5::fail(path, "read the digest of group " + name);
  if (has == 0 && require_digests) r.damaged = "its scalars have no digest";
  if (has == 1 && stored != scalars_digest(r.group)) r.damaged = "its scalars do not match their digest";
  if (!r.damaged.empty()) throw damaged();
  return std::move(r.group);
}

std::vector<std::string> array_group_names(const std::string& path) {
  const Handle file = hdf5::open_file(path, H5F_ACC_RDONLY, H5P_DEFAULT, "open for reading");
  std::vector<std::string> names;
  auto collect = [](hid_t root, const char* name, const LinkInfo*, void* data) -> herr_t {
    H5O_info_t info;
#if H5_VERSION_GE(1, 12, 0)
    if (H5Oget_info_by_name3(root, name, &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) return -1;
#else
    if (H5Oget_info_by_name2(root, name, &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) return -1;
#endif
    if (info.type == H5O_TYPE_GROUP) static_cast<std::vector<std::string>*>(data)->push_back(name);
    return 0;
  };
  if (BPLBM_H5LITERATE(file.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, collect, &names) < 0)
    hdf5::fail(path, "list the groups");
  return names;
}

}  // namespace bplbm::io

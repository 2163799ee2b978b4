// Serial HDF5 groups of named arrays (see array_group.hpp).
#include "bplbm/io/array_group.hpp"

#include <hdf5.h>

#include "bplbm/core/error.hpp"
#include "bplbm/io/hdf5.hpp"

namespace bplbm::io {
namespace {

using hdf5::Handle;
using hdf5::Kind;

template <class T>
void write_arrays(hid_t group, const std::string& path, const std::map<std::string, std::vector<T>>& arrays,
                  hid_t type) {
  for (const auto& [name, v] : arrays) hdf5::write_dataset(group, name, type, v.size(), 0, v.data(), path);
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

/// Reads `n` values of `set` as `mem_type` into out[name] (an HDF5 iteration callback's status).
template <class T>
herr_t read_values(hid_t set, hid_t mem_type, hsize_t n, std::vector<T>& out) {
  out.resize(n);
  return n > 0 ? H5Dread(set, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) : 0;
}

/// H5Literate callback: one dataset of the group into the ArrayGroup `data` (-1 stops the iteration).
herr_t read_dataset(hid_t group, const char* name, const LinkInfo*, void* data) {
  ArrayGroup& out = *static_cast<ArrayGroup*>(data);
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
      return read_values(set.get(), H5T_NATIVE_DOUBLE, n, out.reals[name]);
    case H5T_INTEGER:
      return read_values(set.get(), H5T_NATIVE_INT64, n, out.ints[name]);
    default:
      return -1;
  }
}

/// H5Aiterate2 callback: one scalar attribute of the group into the ArrayGroup `data`.
herr_t read_attribute(hid_t group, const char* name, const H5A_info_t*, void* data) {
  ArrayGroup& out = *static_cast<ArrayGroup*>(data);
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

ArrayGroup read_array_group(const std::string& path, const std::string& name) {
  const Handle file = hdf5::open_file(path, H5F_ACC_RDONLY, H5P_DEFAULT, "open for reading");
  if (H5Lexists(file.get(), name.c_str(), H5P_DEFAULT) <= 0)
    throw core::IoError("HDF5 file '" + path + "' has no group '" + name + "'");
  const Handle group =
      hdf5::make(H5Gopen2(file.get(), name.c_str(), H5P_DEFAULT), Kind::kGroup, path, "open group " + name);
  ArrayGroup g;
  g.where = "HDF5 file '" + path + "', group '" + name + "'";
  if (BPLBM_H5LITERATE(group.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, read_dataset, &g) < 0)
    hdf5::fail(path, "read the datasets of group " + name);
  if (H5Aiterate2(group.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, read_attribute, &g) < 0)
    hdf5::fail(path, "read the attributes of group " + name);
  return g;
}

}  // namespace bplbm::io

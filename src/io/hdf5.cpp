// HDF5 handles, checked calls and error silencing (see hdf5.hpp).
#include "bplbm/io/hdf5.hpp"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <iterator>
#include <string>
#include <type_traits>

#include "bplbm/core/error.hpp"
#include "bplbm/io/field_file.hpp"

namespace bplbm::io {
namespace {
std::string& provenance_text() {
  static std::string text;
  return text;
}
}  // namespace

void set_provenance(const std::string& line) { provenance_text() = line; }
const std::string& provenance() { return provenance_text(); }

std::string hdf5_library_version() {
  unsigned major = 0, minor = 0, release = 0;
  H5get_libversion(&major, &minor, &release);
  return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(release);
}

}  // namespace bplbm::io

namespace bplbm::io::hdf5 {

static_assert(std::is_same_v<hid_t, Id>, "hdf5::Id must be hid_t");
static_assert(std::is_same_v<herr_t, Status> && std::is_same_v<htri_t, Status>,
              "hdf5::Status must be herr_t and htri_t");

namespace {

herr_t innermost_error(unsigned n, const H5E_error2_t* err, void* data) {
  if (n == 0 && err->desc != nullptr) *static_cast<std::string*>(data) = err->desc;
  return 0;
}

/// The H5*close of each Kind, in the enumeration's order.
constexpr herr_t (*kClosers[])(hid_t) = {H5Fclose, H5Gclose, H5Dclose, H5Sclose,
                                         H5Tclose, H5Aclose, H5Pclose, H5Oclose};
static_assert(std::size(kClosers) == static_cast<std::size_t>(Kind::kObject) + 1, "one closer per Kind");

}  // namespace

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    close();
    id_ = std::exchange(other.id_, -1);
    kind_ = other.kind_;
  }
  return *this;
}

Status Handle::close() noexcept {
  if (id_ < 0) return 0;
  const hid_t id = std::exchange(id_, -1);
  return kClosers[static_cast<std::size_t>(kind_)](id);
}

void silence_errors() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

void fail(const std::string& path, const std::string& op) {
  std::string detail;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_error, &detail);
  H5Eclear2(H5E_DEFAULT);
  throw core::IoError("HDF5 file '" + path + "': cannot " + op + (detail.empty() ? "" : " (" + detail + ")"));
}

void check(Status status, const std::string& path, const std::string& op) {
  if (status < 0) fail(path, op);
}

bool check_bool(Status tri, const std::string& path, const std::string& op) {
  check(tri, path, op);
  return tri > 0;
}

Handle make(Id id, Kind kind, const std::string& path, const std::string& op) {
  if (id < 0) fail(path, op);
  return Handle(id, kind);
}

Handle create_file(const std::string& path, Id fapl, const std::string& op) {
  silence_errors();
  Handle file = make(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), Kind::kFile, path, op);
  if (!io::provenance().empty())
    write_text_attribute(file.get(), "provenance", io::provenance(), path, "attribute provenance");
  return file;
}

Handle open_file(const std::string& path, unsigned flags, Id fapl, const std::string& op) {
  silence_errors();
  return make(H5Fopen(path.c_str(), flags, fapl), Kind::kFile, path, op);
}

void write_scalar_attribute(Id object, const std::string& name, Id file_type, Id mem_type, const void* value,
                            const std::string& path, const std::string& what) {
  const Handle space = make(H5Screate(H5S_SCALAR), Kind::kDataspace, path, "create scalar dataspace");
  const Handle attr = make(H5Acreate2(object, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                           Kind::kAttribute, path, "create " + what);
  check(H5Awrite(attr.get(), mem_type, value), path, "write " + what);
}

void write_text_attribute(Id object, const std::string& name, const std::string& value,
                          const std::string& path, const std::string& what) {
  const Handle type = make(H5Tcopy(H5T_C_S1), Kind::kDatatype, path, "copy string type");
  check(H5Tset_size(type.get(), std::max<std::size_t>(value.size(), 1)), path, "set string size");
  const std::string bytes = value.empty() ? std::string(1, '\0') : value;
  write_scalar_attribute(object, name, type.get(), type.get(), bytes.data(), path, what);
}

Handle write_dataset(Id where, const std::string& name, Id type, std::uint64_t rows, std::uint64_t columns,
                     const void* data, const std::string& path) {
  const std::array<hsize_t, 2> dims{rows, columns};
  const Handle space = make(H5Screate_simple(columns > 0 ? 2 : 1, dims.data(), nullptr), Kind::kDataspace,
                            path, "create the dataspace of " + name);
  Handle set = make(H5Dcreate2(where, name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                    Kind::kDataset, path, "write dataset " + name);
  if (rows > 0)
    check(H5Dwrite(set.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), path, "write dataset " + name);
  return set;
}

}  // namespace bplbm::io::hdf5

// Parallel HDF5 field files: MPI-IO driver, collective metadata and collective raw-data transfers.
#include "bplbm/io/field_file.hpp"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <stdexcept>
#include <utility>
#include <vector>

#include "bplbm/core/error.hpp"
#include "bplbm/io/hdf5.hpp"

namespace bplbm::io {
namespace {

using core::IoError;
using hdf5::check;
using hdf5::fail;
using hdf5::Handle;
using hdf5::Kind;
using hdf5::make;

/// Collective sanity check of the decomposition; throws the same std::invalid_argument on all ranks.
void check_box(MPI_Comm comm, const Box& b) {
  const bool bad = b.nx < 0 || b.ny < 0 || b.xs < 0 || b.ys < 0 || b.xm < 0 || b.ym < 0 ||
                   b.xs + b.xm > b.nx || b.ys + b.ym > b.ny;
  std::int64_t sums[2] = {b.xm * b.ym, bad ? 1 : 0};
  std::int64_t maxs[4] = {b.nx, -b.nx, b.ny, -b.ny};
  MPI_Allreduce(MPI_IN_PLACE, sums, 2, MPI_INT64_T, MPI_SUM, comm);
  MPI_Allreduce(MPI_IN_PLACE, maxs, 4, MPI_INT64_T, MPI_MAX, comm);
  if (sums[1] != 0) throw std::invalid_argument("FieldFile: a rank's box lies outside the lattice");
  if (maxs[0] != -maxs[1] || maxs[2] != -maxs[3])
    throw std::invalid_argument("FieldFile: ranks disagree on the lattice size");
  if (sums[0] != b.nx * b.ny)
    throw std::invalid_argument("FieldFile: rank boxes do not tile the lattice (areas sum to " +
                                std::to_string(sums[0]) + ", lattice has " + std::to_string(b.nx * b.ny) +
                                " cells)");
}

Handle file_access(MPI_Comm comm, const std::string& path) {
  Handle fapl = make(H5Pcreate(H5P_FILE_ACCESS), Kind::kPropertyList, path, "create file access list");
  check(H5Pset_fapl_mpio(fapl.get(), comm, MPI_INFO_NULL), path, "select the MPI-IO driver");
  // Metadata is read by one rank and broadcast, and written collectively: scales to many ranks.
  check(H5Pset_all_coll_metadata_ops(fapl.get(), true), path, "set collective metadata reads");
  check(H5Pset_coll_metadata_write(fapl.get(), true), path, "set collective metadata writes");
  return fapl;
}

Handle collective_transfer(const std::string& path) {
  Handle dxpl = make(H5Pcreate(H5P_DATASET_XFER), Kind::kPropertyList, path, "create transfer list");
  check(H5Pset_dxpl_mpio(dxpl.get(), H5FD_MPIO_COLLECTIVE), path, "set collective transfers");
  return dxpl;
}

/// Selects this rank's box (all components) in `fspace` and returns the matching contiguous memory space.
Handle select_box(hid_t fspace, const Box& b, hsize_t ncomp, const std::string& path) {
  const hsize_t count = static_cast<hsize_t>(b.xm * b.ym) * ncomp;
  Handle mspace = make(H5Screate_simple(1, std::array<hsize_t, 1>{count > 0 ? count : 1}.data(), nullptr),
                       Kind::kDataspace, path, "create memory dataspace");
  if (count == 0) {  // still takes part in the collective transfer
    check(H5Sselect_none(fspace), path, "select nothing in file");
    check(H5Sselect_none(mspace.get()), path, "select nothing in memory");
    return mspace;
  }
  const std::array<hsize_t, 3> start{static_cast<hsize_t>(b.ys), static_cast<hsize_t>(b.xs), 0};
  const std::array<hsize_t, 3> extent{static_cast<hsize_t>(b.ym), static_cast<hsize_t>(b.xm), ncomp};
  check(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, extent.data(), nullptr), path,
        "select the rank's hyperslab");
  return mspace;
}

std::string shape_text(const hsize_t* dims, int ndims) {
  std::string s = "(";
  for (int k = 0; k < ndims; ++k) {
    if (k) s += ", ";
    s += std::to_string(dims[k]);
  }
  return s + ")";
}

/// Creates dataset `name` of shape (ny, nx[, ncomp]) and writes every rank's packed box collectively.
void write_packed(hid_t file, const std::string& path, const Box& b, const std::string& name, hsize_t ncomp,
                  hid_t file_type, hid_t mem_type, const void* packed) {
  const std::string what = "dataset '" + name + "'";
  const std::array<hsize_t, 3> dims{static_cast<hsize_t>(b.ny), static_cast<hsize_t>(b.nx), ncomp};
  Handle fspace = make(H5Screate_simple(ncomp == 1 ? 2 : 3, dims.data(), nullptr), Kind::kDataspace, path,
                       "create dataspace of " + what);
  Handle lcpl = make(H5Pcreate(H5P_LINK_CREATE), Kind::kPropertyList, path, "create link list");
  check(H5Pset_create_intermediate_group(lcpl.get(), 1), path, "allow intermediate groups");
  Handle dcpl = make(H5Pcreate(H5P_DATASET_CREATE), Kind::kPropertyList, path, "create dataset list");
  check(H5Pset_layout(dcpl.get(), H5D_CONTIGUOUS), path, "set contiguous layout");
  check(H5Pset_alloc_time(dcpl.get(), H5D_ALLOC_TIME_EARLY), path, "set allocation time");
  check(H5Pset_fill_time(dcpl.get(), H5D_FILL_TIME_NEVER), path, "disable fill values");
  Handle dset =
      make(H5Dcreate2(file, name.c_str(), file_type, fspace.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT),
           Kind::kDataset, path, "create " + what + " (exists already?)");
  Handle mspace = select_box(fspace.get(), b, ncomp, path);
  Handle dxpl = collective_transfer(path);
  check(H5Dwrite(dset.get(), mem_type, mspace.get(), fspace.get(), dxpl.get(), packed), path,
        "write " + what);
}

/// Elements of a packed box; never 0, so that empty ranks still pass HDF5 a valid buffer.
std::size_t buffer_size(const Box& b, std::int64_t ncomp) {
  return static_cast<std::size_t>(std::max<std::int64_t>(b.xm * b.ym * ncomp, 1));
}

template <class T>
std::vector<T> pack(const Box& b, const T* data, std::ptrdiff_t stride) {
  std::vector<T> out(buffer_size(b, 1));
  for (std::int64_t j = 0; j < b.ym; ++j)
    for (std::int64_t i = 0; i < b.xm; ++i) out[j * b.xm + i] = data[j * stride + i];
  return out;
}

void check_stride(const Box& b, std::ptrdiff_t stride, const void* data) {
  if (b.xm * b.ym > 0 && (stride < b.xm || data == nullptr))
    throw std::invalid_argument("FieldFile: row_stride < xm or null data");
}

/// Opens attribute `name` of `object`; IoError if the object or the attribute is missing.
Handle open_attribute(hid_t file, const std::string& path, const std::string& object,
                      const std::string& name) {
  const std::string what = "attribute '" + name + "' of '" + object + "'";
  if (!hdf5::check_bool(H5Aexists_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT), path,
                        "look up " + what + " (no such object?)"))
    throw IoError("HDF5 file '" + path + "': " + what + " not found");
  Handle attr = make(H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT),
                     Kind::kAttribute, path, "open " + what);
  Handle space = make(H5Aget_space(attr.get()), Kind::kDataspace, path, "get dataspace of " + what);
  if (H5Sget_simple_extent_npoints(space.get()) != 1)
    throw IoError("HDF5 file '" + path + "': " + what + " is not a single value");
  return attr;
}

H5T_class_t attribute_class(hid_t attr, const std::string& path) {
  Handle type = make(H5Aget_type(attr), Kind::kDatatype, path, "get attribute type");
  return H5Tget_class(type.get());
}

/// Replaces attribute `name` of `object` by a scalar of `file_type`, written from `value` as `mem_type`.
void put_attribute(hid_t file, const std::string& path, const std::string& object, const std::string& name,
                   hid_t file_type, hid_t mem_type, const void* value) {
  const std::string what = "attribute '" + name + "' of '" + object + "'";
  Handle obj =
      make(H5Oopen(file, object.c_str(), H5P_DEFAULT), Kind::kObject, path, "open object '" + object + "'");
  if (hdf5::check_bool(H5Aexists(obj.get(), name.c_str()), path, "look up " + what))
    check(H5Adelete(obj.get(), name.c_str()), path, "replace " + what);
  hdf5::write_scalar_attribute(obj.get(), name, file_type, mem_type, value, path, what);
}

Handle utf8_string_type(const std::string& path) {
  Handle type = make(H5Tcopy(H5T_C_S1), Kind::kDatatype, path, "copy string type");
  check(H5Tset_size(type.get(), H5T_VARIABLE), path, "set string size");
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), path, "set string encoding");
  return type;
}

}  // namespace

FieldFile FieldFile::create(MPI_Comm comm, const std::string& path, const Box& box) {
  hdf5::silence_errors();
  check_box(comm, box);
  const Handle fapl = file_access(comm, path);
  return FieldFile(path, box, hdf5::create_file(path, fapl.get(), "create file"));
}

FieldFile FieldFile::open(MPI_Comm comm, const std::string& path, const Box& box) {
  hdf5::silence_errors();
  check_box(comm, box);
  const Handle fapl = file_access(comm, path);
  return FieldFile(path, box, hdf5::open_file(path, H5F_ACC_RDONLY, fapl.get(), "open file for reading"));
}

void FieldFile::close() {
  require_open();
  check(file_.close(), path_, "close file");
}

void FieldFile::require_open() const {
  if (!file_.valid()) throw std::logic_error("FieldFile: file '" + path_ + "' is closed");
}

void FieldFile::write_scalar(const std::string& name, LocalField f) {
  require_open();
  check_stride(box_, f.row_stride, f.data);
  const std::vector<double> packed = pack(box_, f.data, f.row_stride);
  write_packed(file_.get(), path_, box_, name, 1, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, packed.data());
}

void FieldFile::write_vector2(const std::string& name, LocalField x, LocalField y) {
  require_open();
  check_stride(box_, x.row_stride, x.data);
  check_stride(box_, y.row_stride, y.data);
  std::vector<double> packed(buffer_size(box_, 3));
  for (std::int64_t j = 0; j < box_.ym; ++j)
    for (std::int64_t i = 0; i < box_.xm; ++i) {
      double* out = &packed[3 * (j * box_.xm + i)];
      out[0] = x.data[j * x.row_stride + i];
      out[1] = y.data[j * y.row_stride + i];
      out[2] = 0.0;
    }
  write_packed(file_.get(), path_, box_, name, 3, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, packed.data());
}

void FieldFile::write_int32(const std::string& name, const std::int32_t* data, std::ptrdiff_t row_stride) {
  require_open();
  check_stride(box_, row_stride, data);
  const std::vector<std::int32_t> packed = pack(box_, data, row_stride);
  write_packed(file_.get(), path_, box_, name, 1, H5T_STD_I32LE, H5T_NATIVE_INT32, packed.data());
}

void FieldFile::read_scalar(const std::string& name, LocalFieldMut f) const {
  require_open();
  check_stride(box_, f.row_stride, f.data);
  const std::string what = "dataset '" + name + "'";
  if (!has_dataset(name)) throw IoError("HDF5 file '" + path_ + "': " + what + " not found");
  Handle dset = make(H5Dopen2(file_.get(), name.c_str(), H5P_DEFAULT), Kind::kDataset, path_, "open " + what);
  Handle fspace = make(H5Dget_space(dset.get()), Kind::kDataspace, path_, "get dataspace of " + what);
  std::array<hsize_t, H5S_MAX_RANK> dims{};
  const int ndims = H5Sget_simple_extent_dims(fspace.get(), dims.data(), nullptr);
  if (ndims < 0) fail(path_, "get shape of " + what);
  if (ndims != 2 || dims[0] != static_cast<hsize_t>(box_.ny) || dims[1] != static_cast<hsize_t>(box_.nx))
    throw IoError("HDF5 file '" + path_ + "': " + what + " has shape " + shape_text(dims.data(), ndims) +
                  ", expected (" + std::to_string(box_.ny) + ", " + std::to_string(box_.nx) + ")");
  {
    Handle type = make(H5Dget_type(dset.get()), Kind::kDatatype, path_, "get type of " + what);
    const H5T_class_t cls = H5Tget_class(type.get());
    if (cls != H5T_FLOAT && cls != H5T_INTEGER)
      throw IoError("HDF5 file '" + path_ + "': " + what + " is not numeric");
  }
  Handle mspace = select_box(fspace.get(), box_, 1, path_);
  Handle dxpl = collective_transfer(path_);
  std::vector<double> packed(buffer_size(box_, 1));
  check(H5Dread(dset.get(), H5T_NATIVE_DOUBLE, mspace.get(), fspace.get(), dxpl.get(), packed.data()), path_,
        "read " + what);
  for (std::int64_t j = 0; j < box_.ym; ++j)
    for (std::int64_t i = 0; i < box_.xm; ++i) f.data[j * f.row_stride + i] = packed[j * box_.xm + i];
}

bool FieldFile::has_dataset(const std::string& name) const {
  require_open();
  // H5Lexists needs every intermediate group to exist: test the path one component at a time.
  std::size_t pos = 0;
  while (true) {
    pos = name.find('/', pos + 1);
    const std::string prefix = name.substr(0, pos);
    if (!prefix.empty() && prefix != "/") {
      if (!hdf5::check_bool(H5Lexists(file_.get(), prefix.c_str(), H5P_DEFAULT), path_,
                            "look up '" + prefix + "'"))
        return false;
    }
    if (pos == std::string::npos) return true;
  }
}

void FieldFile::set_attribute(const std::string& object, const std::string& name, double value) {
  require_open();
  put_attribute(file_.get(), path_, object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}

void FieldFile::set_attribute(const std::string& object, const std::string& name, std::int64_t value) {
  require_open();
  put_attribute(file_.get(), path_, object, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}

void FieldFile::set_attribute(const std::string& object, const std::string& name, const std::string& value) {
  require_open();
  if (value.find('\0') != std::string::npos)
    throw std::invalid_argument("FieldFile: string attribute '" + name + "' contains a NUL character");
  Handle type = utf8_string_type(path_);
  const char* text = value.c_str();
  put_attribute(file_.get(), path_, object, name, type.get(), type.get(), &text);
}

double FieldFile::attribute_real(const std::string& object, const std::string& name) const {
  require_open();
  Handle attr = open_attribute(file_.get(), path_, object, name);
  const H5T_class_t cls = attribute_class(attr.get(), path_);
  if (cls != H5T_FLOAT && cls != H5T_INTEGER)
    throw IoError("HDF5 file '" + path_ + "': attribute '" + name + "' of '" + object + "' is not a number");
  double value = 0;
  check(H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &value), path_, "read attribute '" + name + "'");
  return value;
}

std::int64_t FieldFile::attribute_int(const std::string& object, const std::string& name) const {
  require_open();
  Handle attr = open_attribute(file_.get(), path_, object, name);
  if (attribute_class(attr.get(), path_) != H5T_INTEGER)
    throw IoError("HDF5 file '" + path_ + "': attribute '" + name + "' of '" + object +
                  "' is not an integer");
  std::int64_t value = 0;
  check(H5Aread(attr.get(), H5T_NATIVE_INT64, &value), path_, "read attribute '" + name + "'");
  return value;
}

std::string FieldFile::attribute_string(const std::string& object, const std::string& name) const {
  require_open();
  const std::string what = "attribute '" + name + "' of '" + object + "'";
  Handle attr = open_attribute(file_.get(), path_, object, name);
  Handle ftype = make(H5Aget_type(attr.get()), Kind::kDatatype, path_, "get type of " + what);
  if (H5Tget_class(ftype.get()) != H5T_STRING)
    throw IoError("HDF5 file '" + path_ + "': " + what + " is not a string");
  if (hdf5::check_bool(H5Tis_variable_str(ftype.get()), path_, "inspect type of " + what)) {
    Handle mtype = utf8_string_type(path_);
    check(H5Tset_cset(mtype.get(), H5Tget_cset(ftype.get())), path_, "set string encoding");
    char* text = nullptr;
    check(H5Aread(attr.get(), mtype.get(), &text), path_, "read " + what);
    std::string value = text != nullptr ? text : "";
    H5free_memory(text);
    return value;
  }
  const std::size_t size = H5Tget_size(ftype.get());
  std::string buffer(size, '\0');
  check(H5Aread(attr.get(), ftype.get(), buffer.data()), path_, "read " + what);
  return buffer.substr(0, buffer.find('\0'));
}

bool FieldFile::has_attribute(const std::string& object, const std::string& name) const {
  require_open();
  return hdf5::check_bool(H5Aexists_by_name(file_.get(), object.c_str(), name.c_str(), H5P_DEFAULT), path_,
                          "look up attribute '" + name + "' of '" + object + "' (no such object?)");
}

}  // namespace bplbm::io

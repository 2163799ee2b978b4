// Parallel HDF5 files of 2D lattice fields on a block decomposition (MPI-IO driver, collective transfers).
#pragma once

#include <mpi.h>

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

#include "bplbm/io/hdf5.hpp"

namespace bplbm::io {

/// The line every HDF5 file this process creates carries as root attribute "provenance" (the build and
/// the libraries: core::Provenance::line()); set once at start, before any file is written (empty: none).
void set_provenance(const std::string& line);
const std::string& provenance();
/// The HDF5 library's version, "MAJOR.MINOR.RELEASE".
std::string hdf5_library_version();

/// Global lattice size and the box this rank owns (x fastest). Cell (i, j) of the global lattice has centre
/// ((i + 0.5) h, (j + 0.5) h) in metres. A rank may own an empty box (xm == 0 or ym == 0).
struct Box {
  std::int64_t nx, ny;
  std::int64_t xs, ys, xm, ym;
};

/// A rank's owned part of a field: element (i, j), 0 <= i < xm, 0 <= j < ym, at data[j * row_stride + i]
/// (the owned box inside a padded array with halo, so row_stride >= xm).
struct LocalField {
  const double* data;
  std::ptrdiff_t row_stride;
};
struct LocalFieldMut {
  double* data;
  std::ptrdiff_t row_stride;
};

/// One HDF5 file holding 2D fields of the whole lattice. Every member is collective over `comm` (all ranks
/// call it in the same order with the same names and attribute values) and every failure throws
/// core::IoError on all ranks, naming the path and the operation. Datasets are stored row-major with shape
/// (ny, nx), contiguous, little-endian, so files written on N ranks read on any M ranks and in h5py as
/// f[name][j, i]. Boxes must tile the lattice (checked: same nx, ny everywhere, areas sum to nx * ny,
/// else std::invalid_argument on all ranks). `comm` must outlive the object.
class FieldFile {
 public:
  /// Creates (truncates) `path`.
  static FieldFile create(MPI_Comm comm, const std::string& path, const Box& box);
  /// Opens `path` read-only. A box with nx = ny = 0 on every rank opens a file for its attributes only.
  static FieldFile open(MPI_Comm comm, const std::string& path, const Box& box);

  ~FieldFile() = default;  // closes, ignoring errors; call close() to see them
  FieldFile(FieldFile&& other) noexcept = default;
  FieldFile& operator=(FieldFile&& other) noexcept = default;
  FieldFile(const FieldFile&) = delete;
  FieldFile& operator=(const FieldFile&) = delete;

  /// Closes the file now (flushes metadata); IoError on failure. Further calls other than the destructor,
  /// moves, is_open() and box() are errors (std::logic_error).
  void close();
  bool is_open() const { return file_.valid(); }

  /// Dataset shape (ny, nx), double. Creating an existing name is an IoError.
  void write_scalar(const std::string& name, LocalField f);
  /// Dataset shape (ny, nx, 3), double, z = 0 (ParaView wants 3 components).
  void write_vector2(const std::string& name, LocalField x, LocalField y);
  /// Dataset shape (ny, nx), int32; element (i, j) of the owned box at data[j * row_stride + i].
  void write_int32(const std::string& name, const std::int32_t* data, std::ptrdiff_t row_stride);
  /// Reads dataset `name` into the owned box; IoError if missing or its shape differs from (ny, nx).
  void read_scalar(const std::string& name, LocalFieldMut f) const;
  /// Whether a dataset (or other link) `name` exists.
  bool has_dataset(const std::string& name) const;

  /// Scalar attributes on `object` ("/" or a dataset name); an existing attribute is replaced. Strings are
  /// variable-length UTF-8 (no size limit; h5py reads them as str) and must not contain '\0'.
  void set_attribute(const std::string& object, const std::string& name, double value);
  void set_attribute(const std::string& object, const std::string& name, std::int64_t value);
  void set_attribute(const std::string& object, const std::string& name, const std::string& value);
  void set_attribute(const std::string& object, const std::string& name, const char* value) {
    set_attribute(object, name, std::string(value));
  }
  /// Any other integer type (int, long long, std::size_t, ...) is stored as std::int64_t.
  template <std::integral T>
  requires(!std::same_as<T, bool> &&
           !std::same_as<T, std::int64_t>) void set_attribute(const std::string& object,
                                                              const std::string& name, T value) {
    set_attribute(object, name, static_cast<std::int64_t>(value));
  }
  /// IoError if missing or of the wrong kind (real accepts integer attributes; string accepts fixed- and
  /// variable-length strings).
  double attribute_real(const std::string& object, const std::string& name) const;
  std::int64_t attribute_int(const std::string& object, const std::string& name) const;
  std::string attribute_string(const std::string& object, const std::string& name) const;
  bool has_attribute(const std::string& object, const std::string& name) const;

  const Box& box() const { return box_; }
  const std::string& path() const { return path_; }

 private:
  FieldFile(std::string path, const Box& box, hdf5::Handle file)
      : path_(std::move(path)), box_(box), file_(std::move(file)) {}
  void require_open() const;

  std::string path_;
  Box box_{};
  hdf5::Handle file_;
};

}  // namespace bplbm::io

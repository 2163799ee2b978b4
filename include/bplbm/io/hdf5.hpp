// The io module's one way of calling HDF5: a handle that owns an identifier and closes it with the H5*close
// of its kind, checked calls that turn a failure into core::IoError naming the file and the dataset or
// attribute (with HDF5's innermost reason), and the one switch that silences HDF5's own error printing.
// Used by the io .cpp files only. Free of <hdf5.h>, so that a class holding a Handle (FieldFile) keeps HDF5
// out of its header.
#pragma once

#include <cstdint>
#include <string>
#include <utility>

namespace bplbm::io::hdf5 {

using Id = std::int64_t;  // hid_t (hdf5.cpp asserts that the two are the same type)
using Status = int;       // herr_t and htri_t

/// What an identifier is: decides the call that closes it.
enum class Kind { kFile, kGroup, kDataset, kDataspace, kDatatype, kAttribute, kPropertyList, kObject };

/// Owns one HDF5 identifier (none when id < 0). Move-only; the destructor closes it and ignores errors,
/// close() reports them.
class Handle {
 public:
  Handle() = default;
  Handle(Id id, Kind kind) noexcept : id_(id), kind_(kind) {}
  ~Handle() { close(); }
  Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, -1)), kind_(other.kind_) {}
  Handle& operator=(Handle&& other) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  Id get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  /// Closes the identifier now and lets go of it; returns the H5*close status (0 when there was none).
  Status close() noexcept;

 private:
  Id id_ = -1;
  Kind kind_ = Kind::kFile;
};

/// Turns HDF5's automatic printing of its error stack off, for the whole process (idempotent): failures
/// are reported by the calls below instead. open_file() and create_file() call it.
void silence_errors();

/// Throws core::IoError "HDF5 file 'PATH': cannot OP (REASON)", REASON being the innermost message on
/// HDF5's error stack (left out if there is none); the stack is cleared.
[[noreturn]] void fail(const std::string& path, const std::string& op);
/// fail(path, op) if `status` (an herr_t) is negative.
void check(Status status, const std::string& path, const std::string& op);
/// An htri_t as a bool; fail(path, op) if it is negative.
bool check_bool(Status tri, const std::string& path, const std::string& op);
/// Takes ownership of `id`; fail(path, op) if it is negative.
Handle make(Id id, Kind kind, const std::string& path, const std::string& op);

/// H5Fcreate (truncating) and H5Fopen with file access list `fapl` (H5P_DEFAULT: serial), checked. A
/// created file gets the root attribute "provenance" (io::set_provenance) where one is set; with an MPI-IO
/// `fapl` the call is collective, as H5Fcreate is.
Handle create_file(const std::string& path, Id fapl, const std::string& op);
Handle open_file(const std::string& path, unsigned flags, Id fapl, const std::string& op);

/// Creates scalar attribute `name` of `object` (it must not exist) with `file_type` and writes `value`,
/// read as `mem_type`. Failures say "create WHAT" or "write WHAT".
void write_scalar_attribute(Id object, const std::string& name, Id file_type, Id mem_type, const void* value,
                            const std::string& path, const std::string& what);
/// A fixed-length string attribute of max(size, 1) bytes (an empty value is one NUL), not NUL-terminated.
void write_text_attribute(Id object, const std::string& name, const std::string& value,
                          const std::string& path, const std::string& what);
/// Creates dataset `name` in `where`, shape (rows) or with columns > 0 (rows, columns), of `type` in the file
/// and in memory, and writes `data` serially (nothing when rows == 0). Returns the open dataset.
Handle write_dataset(Id where, const std::string& name, Id type, std::uint64_t rows, std::uint64_t columns,
                     const void* data, const std::string& path);

}  // namespace bplbm::io::hdf5

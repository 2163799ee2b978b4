// XDMF 3 indexes of a run's outputs (for ParaView / VisIt): temporal collections of the field files
// (XdmfSeries) and of the particle files (ParticleXdmfSeries). Both are written by one XDMF writer and read
// back, on a restart, by its reader (xdmf.cpp). Rank 0 only; not collective.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace bplbm::io {

/// One field of an output: XDMF attribute `name`, HDF5 dataset `dataset` (shape (ny, nx) double, or
/// (ny, nx, 3) double when `vector`, or (ny, nx) int32 when `int32`, as FieldFile::write_int32 makes).
struct XdmfField {
  std::string name;
  std::string dataset;
  bool vector;
  bool int32 = false;
};

/// XDMF temporal collection of field files (rank 0 only; not collective). Cells are written as a
/// one-node-thick 3DCoRectMesh (dimensions "1 ny nx") whose nodes are the cell centres (Origin 0, h/2, h/2;
/// Spacing h, h, h), so that ParaView shows it in the x-y plane; every field is Center="Node" with its 2D
/// dataset shape "ny nx" (vectors "ny nx 3").
class XdmfSeries {
 public:
  XdmfSeries(std::string xmf_path, std::int64_t nx, std::int64_t ny, double h_m);

  /// Adds one output (time in s, HDF5 file name relative to the .xmf's directory) and rewrites the whole .xmf
  /// atomically (write to tmp, rename) so an interrupted run still leaves a valid index. IoError on failure.
  void add(double time_s, const std::string& h5_file, const std::vector<XdmfField>& fields);

  /// Restart: reloads the outputs of an existing .xmf written by this class with time <= max_time_s (later
  /// ones are dropped; the next add() rewrites the file). Returns how many were kept; 0 if the file does not
  /// exist. IoError if it cannot be read or parsed.
  std::size_t load_existing(double max_time_s);

  std::size_t size() const { return outputs_.size(); }
  const std::string& path() const { return path_; }

 private:
  struct Output {
    double time_s;
    std::string h5_file;
    std::vector<XdmfField> fields;
  };
  std::string render() const;

  std::string path_;
  std::int64_t nx_, ny_;
  double h_;
  std::vector<Output> outputs_;
};

/// XDMF index of particle files (write_particle_file): the grains as Polyvertex points (collection
/// "particles"), the bonds as two-node Polylines (collection "bonds", present once an output has bonds).
/// Rewritten atomically after every add().
class ParticleXdmfSeries {
 public:
  explicit ParticleXdmfSeries(std::string xmf_path) : path_(std::move(xmf_path)) {}
  /// Adds one output (h5 file name relative to the .xmf's directory) with n particles and m bonds.
  /// IoError on failure (the output is then not added).
  void add(double time_s, const std::string& h5_file, std::size_t particles, std::size_t bonds);
  std::size_t size() const { return outputs_.size(); }
  /// Reads the existing index (if any) and keeps its outputs up to max_time_s (a restart continues the
  /// series). Returns how many were kept. Throws core::IoError for an index this class did not write.
  std::size_t load_existing(double max_time_s);

 private:
  struct Output {
    double time_s;
    std::string h5_file;
    std::size_t particles, bonds;
  };
  std::string render() const;
  std::string path_;
  std::vector<Output> outputs_;
};

}  // namespace bplbm::io

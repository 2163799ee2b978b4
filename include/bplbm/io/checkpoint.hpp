// Checkpoints: populations and run state, readable on any rank count.
#pragma once

#include <mpi.h>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "bplbm/io/array_group.hpp"
#include "bplbm/io/field_file.hpp"
#include "bplbm/io/root_write.hpp"

namespace bplbm::io {

/// Version of the checkpoint layout, stored as attribute format_version and raised at every change of it;
/// files of another version are refused naming both. 2: every dataset carries its digest (io/digest.hpp).
inline constexpr std::int64_t kCheckpointFormatVersion = 2;

/// Checkpoint: everything needed to continue bit for bit on any rank count.
struct CheckpointHeader {
  std::int64_t step;
  double time_s;
  std::string config_text;
  std::int64_t nx, ny;
  std::string provenance;  // the writing build's (attribute provenance; empty where it has none)
};

/// Writes populations f_0..f_8 (each a LocalField of the owned box) as datasets "f0".."f8" (ny, nx) plus
/// root attributes step, time_s, config (the resolved config text), nx, ny, format_version and
/// format = "bplbm-checkpoint", each dataset with its digest (attribute bplbm_digest, independent of the
/// rank count). Collective. The file is written as `path + ".tmp"`, read back and checked against its
/// digests (verify_checkpoint), synced to disk and renamed when complete (the directory synced too), so an
/// interrupted write leaves any previous checkpoint at `path` intact and a renamed one is whole. header.nx,
/// header.ny must equal box.nx, box.ny (else std::invalid_argument). `groups` (the same on every rank:
/// replicated state such as the DEM) are added by rank 0 as HDF5 groups of the given names (read them with
/// read_array_group). IoError on failure (on all ranks).
void write_checkpoint(MPI_Comm comm, const std::string& path, const Box& box, const CheckpointHeader& header,
                      const std::array<LocalField, 9>& populations,
                      const std::vector<std::pair<std::string, ArrayGroup>>& groups = {});

/// A checkpoint without a lattice (DEM scenes): a serial HDF5 file with the header attributes (nx = ny = 0)
/// and `groups`, written as `path + ".tmp"`, verified, synced and renamed. Not collective: one rank writes.
/// IoError on failure.
void write_replicated_checkpoint(const std::string& path, const CheckpointHeader& header,
                                 const std::vector<std::pair<std::string, ArrayGroup>>& groups);

/// DIR/checkpoint-<step>.h5, the name every scene's checkpoints have.
std::string checkpoint_path(const std::string& dir, std::int64_t step);
/// The step of a file named checkpoint-<step>.h5 (digits only), or none.
std::optional<std::int64_t> checkpoint_step_of(const std::string& file_name);

/// Reads the header only (collective; every rank gets it). IoError if not a bplbm checkpoint of this
/// format_version.
CheckpointHeader read_checkpoint_header(MPI_Comm comm, const std::string& path);

/// Collective: reads the whole checkpoint (the ranks share the populations by bands of rows; rank 0 reads
/// the groups) and checks every dataset against its digest. IoError on every rank, naming the file and the
/// dataset, if one is missing, unreadable or does not match.
void verify_checkpoint(MPI_Comm comm, const std::string& path);

/// Reads populations into the owned box of this rank (any decomposition). IoError on missing data / size
/// mismatch (the file's nx, ny against box.nx, box.ny).
void read_checkpoint_populations(MPI_Comm comm, const std::string& path, const Box& box,
                                 const std::array<LocalFieldMut, 9>& populations);

}  // namespace bplbm::io

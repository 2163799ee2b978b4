// Checkpoints as field files: nine population datasets and the run state as root attributes.
#include "bplbm/io/checkpoint.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "bplbm/core/error.hpp"
#include "bplbm/io/digest.hpp"
#include "bplbm/io/root_write.hpp"

namespace bplbm::io {
namespace {

constexpr const char* kFormat = "bplbm-checkpoint";

std::string population_name(int q) {
  std::string name = "f";
  return name += std::to_string(q);
}

/// Opens `path` and checks it is a checkpoint this code understands.
FieldFile open_checkpoint(MPI_Comm comm, const std::string& path, const Box& box) {
  FieldFile file = FieldFile::open(comm, path, box);
  if (!file.has_attribute("/", "format") || file.attribute_string("/", "format") != kFormat)
    throw core::IoError("'" + path + "' is not a bplbm checkpoint (no format = \"" + kFormat +
                        "\" attribute)");
  const std::int64_t version = file.attribute_int("/", "format_version");
  if (version != kCheckpointFormatVersion)
    throw core::IoError("checkpoint '" + path + "' has format_version " + std::to_string(version) +
                        ", this build reads format_version " + std::to_string(kCheckpointFormatVersion) +
                        (version < kCheckpointFormatVersion ? " (it was written by an older build)" : ""));
  return file;
}

/// The digest of this rank's box of a field (element (i, j) of the lattice has index j nx + i), summed
/// over `comm`.
std::uint64_t field_digest(MPI_Comm comm, const Box& b, const double* data, std::ptrdiff_t stride) {
  std::uint64_t sum = 0;
  for (std::int64_t j = 0; j < b.ym; ++j)
    sum = digest_add(sum, data + j * stride, static_cast<std::size_t>(b.xm),
                     static_cast<std::uint64_t>((b.ys + j) * b.nx + b.xs));
  MPI_Allreduce(MPI_IN_PLACE, &sum, 1, MPI_UINT64_T, MPI_SUM, comm);
  return sum;
}

}  // namespace

void write_checkpoint(MPI_Comm comm, const std::string& path, const Box& box, const CheckpointHeader& header,
                      const std::array<LocalField, 9>& populations,
                      const std::vector<std::pair<std::string, ArrayGroup>>& groups) {
  if (header.nx != box.nx || header.ny != box.ny)
    throw std::invalid_argument("write_checkpoint: header lattice size differs from the box's");
  const std::string tmp = path + ".tmp";
  {
    FieldFile file = FieldFile::create(comm, tmp, box);
    file.set_attribute("/", "format", kFormat);
    file.set_attribute("/", "format_version", kCheckpointFormatVersion);
    file.set_attribute("/", "step", header.step);
    file.set_attribute("/", "time_s", header.time_s);
    file.set_attribute("/", "config", header.config_text);
    file.set_attribute("/", "nx", header.nx);
    file.set_attribute("/", "ny", header.ny);
    for (int q = 0; q < 9; ++q) {
      const std::string name = population_name(q);
      file.write_scalar(name, populations[q]);
      const std::uint64_t digest = field_digest(comm, box, populations[q].data, populations[q].row_stride);
      file.set_attribute(name, kDigestAttribute, digest_to_attribute(digest));
    }
    file.close();
  }
  // Rank 0 adds the replicated groups once every rank's data is in place; the whole file is read back and
  // checked against its digests, synced to disk and renamed into place. All ranks learn each outcome.
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  MPI_Barrier(comm);  // every rank has closed its parallel handle
  auto on_root = [&](auto&& step) {
    std::string message;
    if (rank == 0) {
      try {
        step();
      } catch (const core::IoError& e) {
        message = e.what();
        std::remove(tmp.c_str());
      }
    }
    share_root_outcome(comm, std::move(message));
  };
  on_root([&] {
    fault_point("checkpoint", path);
    for (const auto& [name, group] : groups) write_array_group(tmp, name, group);
  });
  verify_checkpoint(comm, tmp);
  on_root([&] {
    sync_file(tmp);
    durable_rename(tmp, path);
  });
}

std::string checkpoint_path(const std::string& dir, std::int64_t step) {
  return dir + "/checkpoint-" + std::to_string(step) + ".h5";
}

std::optional<std::int64_t> checkpoint_step_of(const std::string& name) {
  const std::string head = "checkpoint-", tail = ".h5";
  if (name.size() <= head.size() + tail.size() || name.rfind(head, 0) != 0 ||
      name.compare(name.size() - tail.size(), tail.size(), tail) != 0)
    return std::nullopt;
  const std::string digits = name.substr(head.size(), name.size() - head.size() - tail.size());
  if (digits.size() > 18 || digits.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
  return std::stoll(digits);
}

void write_replicated_checkpoint(const std::string& path, const CheckpointHeader& header,
                                 const std::vector<std::pair<std::string, ArrayGroup>>& groups) {
  const std::string tmp = path + ".tmp";
  ArrayGroup root;
  root.int_scalars = {
      {"format_version", kCheckpointFormatVersion}, {"step", header.step}, {"nx", 0}, {"ny", 0}};
  root.real_scalars = {{"time_s", header.time_s}};
  try {
    fault_point("checkpoint", path);
    create_attribute_file(tmp, {{"format", kFormat}, {"config", header.config_text}}, root);
    for (const auto& [name, group] : groups) write_array_group(tmp, name, group);
    verify_checkpoint(MPI_COMM_SELF, tmp);
    sync_file(tmp);
    durable_rename(tmp, path);
  } catch (const core::IoError&) {
    std::remove(tmp.c_str());
    throw;
  }
}

void verify_checkpoint(MPI_Comm comm, const std::string& path) {
  const CheckpointHeader header = read_checkpoint_header(comm, path);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  if (header.nx < 0 || header.ny < 0)
    throw core::IoError("checkpoint '" + path + "' has a negative lattice size");
  if (header.nx > 0 && header.ny > 0) {
    // Every rank reads a band of whole rows.
    const std::int64_t y0 = header.ny * rank / ranks, y1 = header.ny * (rank + 1) / ranks;
    const Box rows{header.nx, header.ny, 0, y0, header.nx, y1 - y0};
    const FieldFile file = FieldFile::open(comm, path, rows);
    std::vector<double> band(static_cast<std::size_t>(std::max<std::int64_t>(rows.xm * rows.ym, 1)));
    for (int q = 0; q < 9; ++q) {
      const std::string name = population_name(q);
      if (!file.has_dataset(name) || !file.has_attribute(name, kDigestAttribute))
        throw core::IoError("checkpoint '" + path + "': dataset '" + name + "' or its digest is missing");
      file.read_scalar(name, LocalFieldMut{band.data(), rows.xm});
      const std::uint64_t stored = digest_from_attribute(file.attribute_int(name, kDigestAttribute));
      if (field_digest(comm, rows, band.data(), rows.xm) != stored)
        throw core::IoError("checkpoint '" + path + "': dataset '" + name +
                            "' does not match its digest (the file is damaged)");
    }
  }
  // Rank 0 reads every replicated group with its digests.
  std::string message;
  if (rank == 0) {
    try {
      for (const std::string& name : array_group_names(path)) read_array_group(path, name, true);
    } catch (const core::IoError& e) {
      message = std::string("checkpoint: ") + e.what();
    }
  }
  share_root_outcome(comm, std::move(message));
}

CheckpointHeader read_checkpoint_header(MPI_Comm comm, const std::string& path) {
  const FieldFile file = open_checkpoint(comm, path, Box{0, 0, 0, 0, 0, 0});
  CheckpointHeader header;
  header.step = file.attribute_int("/", "step");
  header.time_s = file.attribute_real("/", "time_s");
  header.config_text = file.attribute_string("/", "config");
  header.nx = file.attribute_int("/", "nx");
  header.ny = file.attribute_int("/", "ny");
  if (file.has_attribute("/", "provenance")) header.provenance = file.attribute_string("/", "provenance");
  return header;
}

void read_checkpoint_populations(MPI_Comm comm, const std::string& path, const Box& box,
                                 const std::array<LocalFieldMut, 9>& populations) {
  const FieldFile file = open_checkpoint(comm, path, box);
  const std::int64_t nx = file.attribute_int("/", "nx");
  const std::int64_t ny = file.attribute_int("/", "ny");
  if (nx != box.nx || ny != box.ny)
    throw core::IoError("checkpoint '" + path + "' holds a " + std::to_string(nx) + " x " +
                        std::to_string(ny) + " lattice, expected " + std::to_string(box.nx) + " x " +
                        std::to_string(box.ny));
  for (int q = 0; q < 9; ++q) file.read_scalar(population_name(q), populations[q]);
}

}  // namespace bplbm::io

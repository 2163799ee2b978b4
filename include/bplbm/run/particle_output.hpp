// Particle outputs of a replicated DEM (DEM and coupled scenes): particles-STEP.h5 with the grains, their
// forces and the bonds (intact and broken), the XDMF index particles.xmf, and bond_breaks.csv with every
// failure so far. Rank 0 writes; every call is collective over `comm` (the ranks learn rank 0's outcome:
// an I/O failure is core::IoError on every rank).
#pragma once

#include <mpi.h>

#include <cstdint>
#include <memory>
#include <string>

#include "bplbm/dem/dem_system.hpp"
#include "bplbm/io/particle_file.hpp"
#include "bplbm/io/xdmf.hpp"

namespace bplbm::run {

class ParticleOutput {
 public:
  ParticleOutput(std::string output_dir, MPI_Comm comm) : dir_(std::move(output_dir)), comm_(comm) {}

  /// After a restart at time_s: keeps the outputs of particles.xmf up to that time (the earlier part of the
  /// run), so that the index goes on listing them.
  void continue_after_restart(double time_s);
  /// particles-STEP.h5 (STEP with 8 digits: the lattice step in coupled scenes, the DEM step otherwise),
  /// rows in id order; adds it to particles.xmf. Throws core::IoError.
  void write(const dem::DemSystem& system, std::int64_t step, double time_s);
  /// Rewrites bond_breaks.csv if breaks were added since the last call (the first call writes the header
  /// even without breaks). Throws core::IoError.
  void write_breaks(const dem::DemSystem& system);

 private:
  void write_on_root(const dem::DemSystem& system, std::int64_t step, double time_s);
  void write_breaks_on_root(const dem::DemSystem& system);

  std::string dir_;
  MPI_Comm comm_;
  std::unique_ptr<io::ParticleXdmfSeries> xdmf_;
  std::size_t breaks_written_ = 0;
  bool breaks_file_ = false;
};

}  // namespace bplbm::run

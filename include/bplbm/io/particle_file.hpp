// Particle and bond outputs of DEM scenes: one serial HDF5 file per output, written by one rank. Their XDMF
// index, which ParaView draws as points and lines, is ParticleXdmfSeries (xdmf.hpp). Not collective: the
// caller writes from one rank (replicated DEM: every rank holds the same particles, rank 0 writes).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bplbm/io/xdmf.hpp"

namespace bplbm::io {

/// One output's particles (n entries each, in one fixed order, e.g. by id) and bonds (m entries each).
struct ParticleFrame {
  std::vector<std::int64_t> id;
  std::vector<double> x, y, vx, vy, omega, radius, fx, fy;  // m, m/s, rad/s, m, N (contacts and bonds)
  std::vector<double> fx_ext, fy_ext;                       // N: the fluid's force (coupled), imposed loads
  /// Bonds: pair ids, local indices of the two partners into the particle arrays (for the XDMF lines),
  /// elastic normal force [N] (positive in compression, 0 once broken) and state (0 intact, 1 broken in
  /// tension, 2 broken in shear).
  std::vector<std::int64_t> bond_a, bond_b, bond_index_a, bond_index_b;
  std::vector<double> bond_normal_force;
  std::vector<std::int32_t> bond_state;
};

/// Writes `frame` to a new HDF5 file `path` (truncating) with datasets id (n), point_index (n, the row
/// numbers), position (n, 3; z = 0), velocity (n, 3), angular_velocity (n), radius (n), force (n, 3),
/// external_force (n, 3), and where m > 0 bond_pairs (m, 2, ids), bond_lines (m, 2, indices),
/// bond_normal_force (m), bond_state (m), plus root attributes step and time_s. Units are attributes of the
/// datasets. Throws core::IoError naming the path and operation.
void write_particle_file(const std::string& path, const ParticleFrame& frame, std::int64_t step,
                         double time_s);

}  // namespace bplbm::io

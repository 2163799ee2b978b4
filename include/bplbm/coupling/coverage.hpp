// Solid coverage of the lattice and the momentum exchange with the solids (SPEC §4): turns discs into the
// lattice's partially saturated cells (weights B and solid velocities per cell), and sums the momentum the
// cells give back into a force and torque per disc.
#pragma once

#include <mpi.h>

#include <string>
#include <vector>

#include "bplbm/coupling/solid_fraction.hpp"
#include "bplbm/lbm/populations.hpp"
#include "bplbm/lbm/solid_cells.hpp"
#include "bplbm/parallel/decomposition.hpp"

namespace bplbm::coupling {

/// How a cell's solid fraction epsilon becomes the weight B (key coupling.weighting).
enum class Weighting {
  kNobleTorczynski,  // B = eps (tau - 1/2) / ((1 - eps) + (tau - 1/2)), the seed's form
  kLinear,           // B = eps
};
Weighting weighting_from_name(const std::string& name);  // "noble-torczynski" | "linear"
double weight(Weighting w, double epsilon, double tau);

/// A solid disc as the fluid sees it, lattice units: centre, hydraulic radius, velocity, angular velocity.
struct SolidDisc {
  Disc disc;
  double ux = 0.0, uy = 0.0, omega = 0.0;
};

/// Covered cells of this rank's owned box. Fractions of several discs in one cell are kept per slot (at most
/// lbm::SolidCell::kSlots; further ones are dropped and counted in `dropped`) and scaled down so that their
/// sum is at most 1. Not collective.
std::vector<lbm::SolidCell> cover(const std::vector<SolidDisc>& discs, const parallel::Box& box,
                                  const lbm::LocalGrid& grid, Weighting weighting, double tau,
                                  std::int64_t* dropped = nullptr);

/// Force (lattice units, per unit depth) and torque about the disc centre that the fluid exerted in the last
/// step, per disc. Collective: sums over the ranks of `comm`.
struct SolidForce {
  double fx = 0.0, fy = 0.0, torque = 0.0;
};
std::vector<SolidForce> solid_forces(const std::vector<lbm::SolidCell>& cells, const std::vector<SolidDisc>& discs,
                                     const parallel::Box& box, const lbm::LocalGrid& grid, MPI_Comm comm);

}  // namespace bplbm::coupling
